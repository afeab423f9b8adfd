"""``simplecar train``: config, run folder, determinism, resume after SIGKILL, the shipped model."""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import assert_seeded_episodes

from agents import cli
from agents.atomic import atomic_open
from agents.evaluate import evaluate
from agents.rl_zoo.export import rl_zoo_hyperparams
from agents.sb3.config import PPOConfig, TrainConfig
from agents.sb3.inference import PPOPolicy
from agents.sb3.run import (
    EvalHistory,
    checkpoint_at,
    latest_checkpoint,
    list_checkpoints,
    vecnormalize_path,
)
from agents.sb3.train import EVAL_SEED, train
from simplecar_env.config import EnvConfig

ROOT = Path(__file__).resolve().parents[2]
PPO_YAML = ROOT / "configs" / "ppo.yaml"
RL_ZOO_YML = ROOT / "configs" / "rl_zoo" / "ppo.yml"
PRETRAINED = ROOT / "agents" / "pretrained"

# A run small enough for a test: rollouts of 8 × 64 = 512 transitions.
TINY = {
    "total_timesteps": 4096,
    "n_envs": 8,
    "ppo.n_steps": 64,
    "ppo.batch_size": 256,
    "ppo.n_epochs": 2,
    "eval_freq": 1024,
    "n_eval_episodes": 16,
    "checkpoint_freq": 1024,
    "progress_bar": False,
}


# The same with VecNormalize (and so the plain MlpPolicy), to exercise the statistics' paths.
NORMALIZED = {**TINY, "normalize": True, "policy.mirror": False}


def tiny(**changes: object) -> TrainConfig:
    return TrainConfig().override({**TINY, **changes})


def set_flags(updates: dict[str, object]) -> list[str]:
    return [a for k, v in updates.items() for a in ("--set", f"{k}={yaml.safe_dump(v).strip()}")]


def parameters(model_path: Path) -> dict[str, np.ndarray]:
    policy = PPOPolicy.load(model_path)
    return {k: v.numpy().copy() for k, v in policy.policy.state_dict().items()}


def cli_train(run_dir: Path, updates: dict[str, object]) -> Path:
    argv = ["train", "--config", str(PPO_YAML), "--run-dir", str(run_dir), *set_flags(updates)]
    assert cli.main(argv) == 0
    return run_dir


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny training with VecNormalize through the CLI, shared by the run-folder tests."""
    return cli_train(tmp_path_factory.mktemp("runs") / "smoke", NORMALIZED)


@pytest.fixture(scope="module")
def mirror_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny training of configs/ppo.yaml as shipped (MirrorPolicy, no VecNormalize)."""
    return cli_train(tmp_path_factory.mktemp("runs") / "mirror", TINY)


# ---------------------------------------------------------------------------------------
# Config


def test_ppo_fields_are_ppo_arguments():
    from stable_baselines3 import PPO

    accepted = set(inspect.signature(PPO).parameters)
    fields = {f.name for f in dataclasses.fields(PPOConfig)} - {"lr_schedule"}
    assert fields <= accepted, fields - accepted
    assert set(PPOConfig().algorithm_kwargs()) == fields


@pytest.mark.parametrize(
    ("updates", "message"),
    [
        ({"sed": 1}, r"unknown TrainConfig key\(s\) \['sed'\]"),
        ({"ppo": {"learning_rte": 1.0}}, r"\['ppo.learning_rte'\]"),
        ({"policy": {"layers": [8]}}, r"\['policy.layers'\]"),
        ({"seed": -1}, r"^seed must be in \[0, 4294967295\], got -1"),
        ({"n_envs": 0}, r"^n_envs must be in \[1, 65536\], got 0"),
        ({"total_timesteps": 1.5}, r"^total_timesteps must be an int"),
        ({"ppo": {"gamma": 1.5}}, r"^ppo.gamma must be in"),
        ({"ppo": {"learning_rate": "3e-4"}}, r"write 3.0e-4"),
        ({"ppo": {"lr_schedule": "cosine"}}, r"^ppo.lr_schedule must be one of"),
        ({"ppo": {"batch_size": 500}}, r"^ppo.batch_size \(500\) must divide"),
        ({"policy": {"activation": "elu"}}, r"^policy.activation must be one of"),
        ({"policy": {"net_arch": []}}, r"^policy.net_arch must be a non-empty list"),
        ({"normalize": "yes"}, r"^normalize must be true or false"),
        ({"normalize": False, "normalize_reward": True}, r"normalize_reward: true needs"),
        ({"normalize": True}, r"^policy.mirror: true needs normalize: false"),
        ({"policy": {"obs_scale": [1.0] * 9}}, r"^policy.obs_scale has 9 entries; SimpleCar-v0's"),
        ({"policy": {"obs_scale": [1.0] * 7 + [0.0]}}, r"^policy.obs_scale\[\] must be > 0"),
        ({"device": "tpu"}, r"^device must be one of"),
        ({"env": {"goal_radius": -1.0}}, r"^env: EnvConfig.goal_radius"),
        ({"env": {"goal_radus": 30.0}}, r"^env: unknown EnvConfig key"),
    ],
)
def test_bad_config_is_refused_naming_the_field(updates, message):
    with pytest.raises(ValueError, match=message):
        TrainConfig.from_dict(updates)


def test_yaml_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("ppo:\n  n_epochs: 0\n")
    with pytest.raises(ValueError, match=re.escape(str(path)) + r": ppo.n_epochs must be >= 1"):
        TrainConfig.from_yaml(path)
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        TrainConfig.from_yaml(tmp_path / "missing.yaml")


def test_override_takes_dotted_keys_and_refuses_unknown_ones():
    cfg = TrainConfig().override({"ppo.learning_rate": 1.0e-4, "policy.net_arch": [32], "seed": 5})
    assert (cfg.ppo.learning_rate, cfg.policy.net_arch, cfg.seed) == (1.0e-4, (32,), 5)
    assert cfg.ppo.n_steps == TrainConfig().ppo.n_steps
    with pytest.raises(ValueError, match="unknown key 'ppo.lr'"):
        TrainConfig().override({"ppo.lr": 1.0})
    with pytest.raises(ValueError, match="seed is not a section"):
        TrainConfig().override({"seed.x": 1})


def test_yaml_round_trip_and_resolved_env():
    cfg = TrainConfig(env={"goal_radius": 30.0})
    resolved = cfg.resolved()
    assert resolved.env["goal_radius"] == 30.0 and "car" in resolved.env
    assert TrainConfig.from_dict(yaml.safe_load(resolved.to_yaml())) == resolved
    assert resolved.env_config() == cfg.env_config()


def test_flags_override_the_config_file(tmp_path):
    from agents.sb3.train import add_arguments, prepare

    parser = cli.build_parser("train")
    args = parser.parse_args(
        ["train", "--config", str(PPO_YAML), "--seed", "7", "--n-envs", "8", "--total-timesteps",
         "1000", "--set", "ppo.n_steps=64", "--no-progress-bar", "--run-dir", str(tmp_path / "r")]
    )  # fmt: skip
    cfg, run_dir, resume = prepare(args)
    assert (cfg.seed, cfg.n_envs, cfg.total_timesteps, cfg.ppo.n_steps) == (7, 8, 1000, 64)
    assert cfg.progress_bar is False and not resume and run_dir == tmp_path / "r"
    assert cfg.ppo.learning_rate == TrainConfig.from_yaml(PPO_YAML).ppo.learning_rate
    own = argparse.ArgumentParser()
    add_arguments(own)
    assert not any(a.type is bool for a in own._actions)  # BooleanOptionalAction instead
    assert any(isinstance(a, argparse.BooleanOptionalAction) for a in own._actions)
    for bad, message in (
        (["--resume", str(tmp_path), "--seed", "1"], "drop --seed"),
        (["--set", "seed"], "KEY=VALUE"),
    ):
        with pytest.raises(ValueError, match=message):
            prepare(parser.parse_args(["train", *bad]))


def test_rl_zoo_config_is_the_builtin_default_in_rl_zoos_terms():
    from agents.rl_zoo.ppo import hyperparams

    entry = yaml.safe_load(RL_ZOO_YML.read_text())
    # the file to edit is the module rl-zoo imports; its other tasks' entries, and SAC's and
    # TQC's: tests/sb3/test_rl_zoo_entries.py
    assert entry == hyperparams and list(hyperparams)[0] == "SimpleCar-v0"
    zoo, config = entry["SimpleCar-v0"], TrainConfig()  # what configs/ppo.yaml is written from
    ours = rl_zoo_hyperparams(config)
    # Only how the rollout is cut differs (fewer envs, for -optimize; see the file's comments):
    # its size and everything else agree.
    shape = {"n_envs", "n_steps"}
    assert list(zoo) == list(ours)
    assert {k: v for k, v in zoo.items() if k not in shape} == {
        k: v for k, v in ours.items() if k not in shape
    }
    assert zoo["n_envs"] * zoo["n_steps"] == config.rollout_size
    assert zoo["n_envs"] == 8 < config.n_envs


def test_mirror_is_a_symmetry_of_the_env():
    """What MirrorPolicy relies on: S, A map trajectories onto trajectories, same rewards."""
    from agents.sb3.networks import mirror_action, mirror_observation
    from simplecar_env import SimpleCarEnv

    rng = np.random.default_rng(1)
    env, twin = SimpleCarEnv(), SimpleCarEnv()
    start = np.array([30.0, -50.0, 0.7, 120.0, -1.5])
    turned = start + [0.0, 0.0, np.pi, -240.0, 0.0]  # θ + π, −v
    obs, _ = env.reset(options={"start": start, "goal": [200.0, 150.0]})
    obs_t, _ = twin.reset(options={"start": turned, "goal": [200.0, 150.0]})
    for _ in range(60):
        assert np.allclose(obs_t, mirror_observation(obs), atol=1e-3)
        action = rng.uniform(-1, 1, 2)
        obs, reward, term, trunc, _ = env.step(action)
        obs_t, reward_t, term_t, trunc_t, _ = twin.step(mirror_action(action))
        assert np.isclose(reward, reward_t, atol=1e-9) and (term, trunc) == (term_t, trunc_t)
        assert np.allclose(env.state[:2], twin.state[:2], atol=1e-9)
        if term:
            break


# ---------------------------------------------------------------------------------------
# Run-folder plumbing


def test_atomic_open_leaves_the_old_file_when_the_write_fails(tmp_path):
    path = tmp_path / "f.bin"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_open(path) as fh:
        fh.write(b"half")
        raise RuntimeError
    assert path.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["f.bin"]


def test_vecnormalize_path_pairs_each_model_with_its_statistics(tmp_path):
    assert vecnormalize_path(tmp_path / "model.zip").name == "vecnormalize.npz"
    assert vecnormalize_path(tmp_path / "best_model.zip").name == "best_vecnormalize.npz"
    ckpt = checkpoint_at(tmp_path, 4096)
    assert vecnormalize_path(ckpt.model) == ckpt.vecnormalize
    assert ckpt.vecnormalize.name == "rl_model_vecnormalize_4096_steps.npz"
    assert vecnormalize_path(tmp_path / "other.zip").name == "vecnormalize.npz"
    assert vecnormalize_path(tmp_path / "model.zip", ".pkl").name == "vecnormalize.pkl"


def test_eval_history_round_trip_and_truncation(tmp_path):
    history = EvalHistory([0, 10], [[1.0, 2.0], [3.0, 4.0]], [[5, 6], [7, 8]], [[0, 1], [1, 1]])
    history.save(tmp_path / "e.npz")
    loaded = EvalHistory.load(tmp_path / "e.npz")
    assert loaded == EvalHistory([0, 10], [[1.0, 2.0], [3.0, 4.0]], [[5, 6], [7, 8]],
                                 [[False, True], [True, True]])  # fmt: skip
    assert loaded.until(5).timesteps == [0]
    assert np.allclose(loaded.mean_times_to_goal(0.5), [3.0, 3.75])
    (tmp_path / "bad.npz").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="bad.npz"):
        EvalHistory.load(tmp_path / "bad.npz")


# ---------------------------------------------------------------------------------------
# Training


def test_smoke_run_writes_the_whole_run_folder(smoke_run):
    for name in (
        "config.yaml",
        "command.txt",
        "model.zip",
        "vecnormalize.npz",
        "best_model.zip",
        "best_vecnormalize.npz",
        "evaluations.npz",
        "learning_curve.png",
    ):
        assert (smoke_run / name).is_file(), name
    assert not list(smoke_run.rglob("*.tmp")) and not list(smoke_run.rglob("*.pkl"))
    cfg = TrainConfig.from_yaml(smoke_run / "config.yaml")
    assert cfg == TrainConfig().override(NORMALIZED).resolved()
    command = (smoke_run / "command.txt").read_text().splitlines()
    assert command[0].startswith("# ") and "stable-baselines3" in command[0]
    assert command[1].startswith("simplecar train --config") and "--run-dir" in command[1]
    assert [c.timesteps for c in list_checkpoints(smoke_run)] == [0, 1024, 2048, 3072, 4096]
    assert all(c.vecnormalize.is_file() for c in list_checkpoints(smoke_run))
    history = EvalHistory.load(smoke_run / "evaluations.npz")
    assert history.timesteps == [0, 1024, 2048, 3072, 4096]
    assert np.shape(history.successes) == np.shape(history.results) == (5, 16)
    assert (smoke_run / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_smoke_run_logs_eval_success_rate_to_tensorboard(smoke_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (tb_dir,) = (smoke_run / "tb").iterdir()
    events = EventAccumulator(str(tb_dir))
    events.Reload()
    success = events.Scalars("eval/success_rate")
    assert [e.step for e in success] == [0, 1024, 2048, 3072, 4096]
    history = EvalHistory.load(smoke_run / "evaluations.npz")
    assert np.allclose([e.value for e in success], history.success_rates)
    assert "rollout/ep_rew_mean" in events.Tags()["scalars"]


def test_trained_model_loads_and_predicts(smoke_run):
    policy = PPOPolicy.load(smoke_run)
    assert policy.num_timesteps == 4096 and policy.normalizer is not None
    obs = np.zeros((5, 8), dtype=np.float32)
    action, _ = policy.predict(obs)
    assert action.shape == (5, 2) and np.all(np.abs(action) <= 1.0)
    assert_seeded_episodes(evaluate(policy, 20, seed=0), 20)
    best = PPOPolicy.load(smoke_run / "best_model.zip")
    assert best.normalizer is not None
    assert (smoke_run / "model.zip").stat().st_size < 1_000_000


def test_shipped_config_trains_a_mirror_policy_without_statistics(mirror_run):
    from agents.sb3.networks import MirrorPolicy, mirror_action, mirror_observation

    for name in ("config.yaml", "model.zip", "best_model.zip", "evaluations.npz"):
        assert (mirror_run / name).is_file(), name
    assert not list(mirror_run.rglob("*vecnormalize*"))
    policy = PPOPolicy.load(mirror_run)
    assert isinstance(policy.policy, MirrorPolicy) and policy.normalizer is None
    assert policy.num_timesteps == 4096
    obs = np.random.default_rng(0).uniform(-1, 1, (64, 8)).astype(np.float32) * [
        [400, 400, 1, 1, 200, 4, 600, 600]
    ]
    obs = obs.astype(np.float32)
    action, _ = policy.predict(obs)
    mirrored, _ = policy.predict(mirror_observation(obs))
    assert np.allclose(mirrored, mirror_action(action), atol=1e-6)
    assert_seeded_episodes(evaluate(policy, 20, seed=5), 20)


def test_missing_or_corrupt_files_are_named(smoke_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(smoke_run, run)
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=re.escape(str(tmp_path / "empty" / "model.zip"))):
        PPOPolicy.load(tmp_path / "empty")
    (run / "vecnormalize.npz").unlink()
    with pytest.raises(FileNotFoundError, match=re.escape(str(run / "vecnormalize.npz"))):
        PPOPolicy.load(run)  # the manifest's config says normalize: true
    (run / "best_vecnormalize.npz").write_bytes(b"not an npz")
    with pytest.raises(ValueError, match=re.escape(str(run / "best_vecnormalize.npz"))):
        PPOPolicy.load(run / "best_model.zip")
    (run / "model.zip").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match=re.escape(str(run / "model.zip"))):
        PPOPolicy.load(run)
    for steps in (4096, 3072, 2048, 1024, 0):  # no checkpoint left that loads
        checkpoint_at(run, steps).model.write_bytes(b"\0" * 100)
    with pytest.raises(ValueError, match=r"no usable checkpoint.*rl_model_4096_steps.zip"):
        train(TrainConfig.from_yaml(run / "config.yaml").override({"total_timesteps": 8192}),
              run, resume=True)  # fmt: skip


def test_same_seed_same_parameters_other_seed_other_parameters(tmp_path):
    cfg = tiny(total_timesteps=1024, eval_freq=10_000, n_eval_episodes=4)
    assert cfg.policy.mirror  # the shipped kind of run
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        train(cfg.override({"seed": seed}), tmp_path / name)
    a, b, c = (parameters(tmp_path / n / "model.zip") for n in "abc")
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a)


@pytest.mark.slow
def test_resume_continues_the_timestep_count(smoke_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(smoke_run, run)
    argv = ["train", "--resume", str(run), "--total-timesteps", "6144", "--no-progress-bar"]
    assert cli.main(argv) == 0
    assert PPOPolicy.load(run).num_timesteps == 6144
    steps = [c.timesteps for c in list_checkpoints(run)]
    assert steps == [0, 1024, 2048, 3072, 4096, 5120, 6144]
    history = EvalHistory.load(run / "evaluations.npz")
    assert history.timesteps == [0, 1024, 2048, 3072, 4096, 5120, 6144]
    assert [p.name for p in (run / "tb").iterdir()] == ["PPO_1"]  # one continued curve
    assert TrainConfig.from_yaml(run / "config.yaml").total_timesteps == 6144
    commands = [ln for ln in (run / "command.txt").read_text().splitlines() if ln[:1] != "#"]
    assert (
        commands[-1] == f"simplecar train --resume {run} --total-timesteps 6144 --no-progress-bar"
    )
    # Done is done; a changed config is refused.
    assert cli.main(["train", "--resume", str(run)]) == 2
    with pytest.raises(ValueError, match=r"\['n_envs'\] differ"):
        train(TrainConfig.from_yaml(run / "config.yaml").override({"n_envs": 16}), run,
              resume=True)  # fmt: skip


def test_resume_needs_a_checkpoint(smoke_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(smoke_run, run)
    shutil.rmtree(run / "checkpoints")
    with pytest.raises(FileNotFoundError, match="no checkpoint to resume from"):
        latest_checkpoint(run, normalize=True)
    assert cli.main(["train", "--resume", str(run), "--total-timesteps", "8192"]) == 2


@pytest.mark.slow
def test_sigkill_loses_at_most_one_checkpoint_interval(tmp_path):
    run = tmp_path / "run"
    interval = 1024
    flags = set_flags({**NORMALIZED, "verbose": 1, "eval_freq": 10**6, "checkpoint_freq": interval})
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    base = [sys.executable, "-m", "agents.sb3.train"]
    log = tmp_path / "first.log"
    with log.open("w") as out:
        proc = subprocess.Popen(
            [*base, "--total-timesteps", "10000000", "--run-dir", str(run), *flags],
            cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 120
            while len(list_checkpoints(run)) < 4:  # 0, 1024, 2048, 3072
                assert proc.poll() is None, log.read_text()
                assert time.monotonic() < deadline, "no checkpoints within 120 s"
                time.sleep(0.05)
            time.sleep(0.3)  # kill somewhere between checkpoints
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    reached = max(int(n) for n in re.findall(r"total_timesteps\s*\|\s*(\d+)", log.read_text()))
    newest = latest_checkpoint(run, normalize=True).timesteps
    assert [c.timesteps for c in list_checkpoints(run)] == list(range(0, newest + 1, interval))
    assert 0 <= reached - newest <= interval

    target = newest + 2 * interval
    done = subprocess.run(
        [*base, "--resume", str(run), "--total-timesteps", str(target), "--no-progress-bar"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"done: {target:,} timesteps" in done.stdout
    assert PPOPolicy.load(run).num_timesteps == target
    steps = [c.timesteps for c in list_checkpoints(run)]
    assert steps[-3:] == [newest, newest + interval, target]
    assert not list(run.rglob("*.tmp"))


# ---------------------------------------------------------------------------------------
# The shipped model


@pytest.mark.slow
def test_pretrained_model_is_small_and_reaches_every_goal():
    files = sorted(p.name for p in PRETRAINED.iterdir() if p.is_file() and p.name[0] != ".")
    # MirrorPolicy scales observations itself: no VecNormalize statistics to ship.
    assert {"model.zip", "config.yaml"} <= set(files) and not any(
        "vecnormalize" in f for f in files
    )
    assert sum((PRETRAINED / f).stat().st_size for f in files) < 1_000_000
    # Trained from configs/ppo.yaml as it stands, selected on seeds off the test block.
    assert (
        TrainConfig.from_yaml(PRETRAINED / "config.yaml").resolved()  # keys added since: defaults
        == TrainConfig.from_yaml(PPO_YAML).resolved()
    )
    cfg = TrainConfig.from_yaml(PRETRAINED / "config.yaml")
    selected_on = set(range(EVAL_SEED, EVAL_SEED + cfg.n_eval_episodes))
    assert not selected_on & {*range(1000), *range(100_000, 101_000)}
    policy = PPOPolicy.load(PRETRAINED)
    for seed in (0, 100_000):  # the test block and an unseen one
        result = evaluate(policy, 1000, seed=seed)
        # Regression guards from measurements: 100 % at 2.626 s and 2.594 s (the control law:
        # 2.936 s and 2.905 s). 2.7 s leaves about 3 %, where torch's float drift moves a
        # deterministic policy's mean by ~1e-4 s; a model no better than the law fails it.
        assert result.success_rate >= 0.995, seed
        assert result.mean_time_to_goal < 2.7, seed


def test_set_reaches_the_env_fields_of_a_config_whose_env_is_null():
    base = TrainConfig.from_yaml(PPO_YAML)
    assert base.env is None
    cfg = base.override({"env.randomize.mass": [0.5, 2.0], "env.goal_radius": 30})
    env = cfg.env_config()
    assert env.randomize.mass == (0.5, 2.0) and env.goal_radius == 30.0
    assert env.replace(randomize={"mass": [1, 1]}, goal_radius=20) == EnvConfig()
    with pytest.raises(ValueError, match="section 'env.randomize' has"):
        base.override({"env.randomize.weight": [1, 2]})


def test_set_env_fields_keep_the_new_tasks_defaults_and_reach_partial_envs():
    base = TrainConfig.from_yaml(PPO_YAML)
    tour = base.override({"task": "SimpleCarTour-v0", "env.action_delay": 1}).env_config()
    assert tour.max_episode_steps == 800 and tour.action_delay == 1  # Tour's, not 400
    obstacles = base.override({"task": "SimpleCarObstacles-v0", "env.num_rays": 8})
    assert obstacles.env_config().num_rays == 8
    robust = TrainConfig.from_yaml(PPO_YAML.parent / "ppo_robust.yaml")  # env: a partial map
    cfg = robust.override({"env.action_delay": 1, "env.randomize.max_torque": [0.5, 2]})
    env = cfg.env_config()
    assert env.action_delay == 1 and env.randomize.mass == (0.4, 2.5)
    assert env.randomize.max_torque == (0.5, 2.0) and env.max_episode_steps == 400
