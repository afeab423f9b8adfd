"""SAC and TQC (+ HER) through ``simplecar train``: config, features, buffers as data, resume,
the safe loader, compare beside the law and PPO, rl-zoo, and the shipped SAC + HER model."""

from __future__ import annotations

import argparse
import base64
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from helpers import assert_seeded_episodes, require_installed

import simplecar_env  # noqa: F401  (registers the envs)
from agents import cli
from agents.evaluate import OnGoalTask, evaluate
from agents.evaluation.specs import parse_policy_spec
from agents.rl_zoo.export import rl_zoo_off_policy_hyperparams
from agents.sb3.buffer_io import load_buffer, restore_buffer, save_buffer
from agents.sb3.config import TrainConfig, sac_her_config
from agents.sb3.inference import PPOPolicy
from agents.sb3.model_io import MANIFEST, UntrustedFileError
from agents.sb3.networks import GoalFeatures
from agents.sb3.run import list_checkpoints
from agents.sb3.train import train
from agents.sb3.vec_env import SimpleCarVecEnv

ROOT = Path(__file__).resolve().parents[2]
SAC_HER_YAML = ROOT / "configs" / "sac_her.yaml"
SHIPPED_GOAL = ROOT / "agents" / "pretrained" / "goal"
GOAL = "SimpleCarGoal-v0"

# A run small enough for a test: 1,200 steps, updates from step 400 (the longest episode: HER
# samples finished episodes only) on a small network.
TINY = {
    "total_timesteps": 1200,
    "n_envs": 1,  # and SB3's update per step: the shipped 32 cars need 12,800 steps to start
    "sac.gradient_steps": 1,
    "sac.batch_size": 64,
    "sac.learning_starts": 400,
    "sac.buffer_size": 5000,
    "policy.net_arch": [32, 32],
    "eval_freq": 400,
    "n_eval_episodes": 8,
    "checkpoint_freq": 400,
    "progress_bar": False,
}


def tiny(**changes: object) -> TrainConfig:
    return sac_her_config().override({**TINY, **changes})


@pytest.fixture(scope="module")
def her_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny SAC + HER run of configs/sac_her.yaml through the CLI."""
    run_dir = tmp_path_factory.mktemp("runs") / "her"
    flags = [a for k, v in TINY.items() for a in ("--set", f"{k}={yaml.safe_dump(v).strip()}")]
    argv = ["train", "--config", str(SAC_HER_YAML), "--run-dir", str(run_dir), *flags]
    assert cli.main(argv) == 0
    return run_dir


# ---------------------------------------------------------------------------------------
# Config


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"algo": "ppo", "her.enabled": True}, "her.enabled: true needs algo sac or tqc"),
        ({"task": "SimpleCar-v0"}, "her.enabled: true needs a goal-conditioned task"),
        ({"policy.mirror": True}, "policy.mirror: true is PPO's on a Box task"),
        ({"her.enabled": False, "normalize": True}, "normalize: true is PPO's on a Box task"),
        ({"sac.ent_coef": "autox"}, "sac.ent_coef must be a positive number, 'auto'"),
        ({"sac.ent_coef": "auto_"}, "sac.ent_coef must be"),
        ({"sac.ent_coef": "auto_inf"}, "sac.ent_coef must be"),
        ({"sac.ent_coef": "auto_0.1_5"}, "sac.ent_coef must be"),
        ({"sac.ent_coef": -0.1}, "sac.ent_coef"),
        ({"sac.buffer_size": 300, "sac.batch_size": 64}, "needs sac.buffer_size >= n_envs"),
        ({"policy.obs_scale": [1.0] * 12}, "observation\\['observation'\\] has 8"),
        ({"sac.batch_size": 500, "sac.buffer_size": 450}, "must not exceed sac.buffer_size"),
        ({"n_envs": 64}, "needs sac.learning_starts >= n_envs · max_episode_steps \\(64 · 400"),
        ({"sac.n_quantiles": 2}, "top_quantiles_to_drop_per_net \\(2\\) must be below"),
        ({"her.goal_selection_strategy": "past"}, "her.goal_selection_strategy"),
        ({"algo": "ddpg"}, "algo must be one of"),
        ({"policy.net_arch": [1024] * 8, "sac.n_critics": 8}, "over the 256 MiB a model file"),
        (
            {"task": "SimpleCar-v0", "her.enabled": False, "policy.mirror": True},
            "policy.mirror: true is PPO's on a Box task",
        ),
        (
            {"task": "SimpleCar-v0", "her.enabled": False, "normalize": True},
            "normalize: true is PPO's on a Box task",
        ),
    ],
)
def test_bad_settings_are_refused_naming_the_field(changes, message):
    with pytest.raises(ValueError, match=message):
        sac_her_config().override(changes)


def test_a_run_config_missing_a_sac_or_her_key_is_refused(her_run, tmp_path):
    from agents.sb3.run import load_run_config

    for section, key in (("sac", "tau"), ("her", "n_sampled_goal")):
        run = tmp_path / section
        run.mkdir()
        data = yaml.safe_load((her_run / "config.yaml").read_text())
        del data[section][key]
        (run / "config.yaml").write_text(yaml.safe_dump(data))
        with pytest.raises(ValueError, match=f"missing {section}.{key}"):
            load_run_config(run)


def test_ppo_on_a_goal_task_refuses_the_mirror_and_normalisation():
    base = TrainConfig().override({"task": GOAL, "policy.mirror": False})
    with pytest.raises(ValueError, match="policy.mirror: true is PPO's on a Box task"):
        base.override({"policy.mirror": True})
    with pytest.raises(ValueError, match="normalize: true is PPO's on a Box task"):
        base.override({"normalize": True})


def test_the_cli_flags_set_the_algorithm_and_her_and_resume_refuses_them(her_run):
    from agents.sb3.train import add_arguments, prepare

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--config", str(SAC_HER_YAML), "--algo", "tqc", "--her",
                              "--set", "her.enabled=false", "--run-dir", "/tmp/none"])  # fmt: skip
    cfg, _, resume = prepare(args)
    assert cfg.algo == "tqc" and cfg.her.enabled and not resume  # --her wins over --set
    args = parser.parse_args(["--config", str(SAC_HER_YAML), "--set", "her.enabled=false",
                              "--run-dir", "/tmp/none"])  # fmt: skip
    assert not prepare(args)[0].her.enabled
    for flag in (["--algo", "sac"], ["--her"]):
        args = parser.parse_args(["--resume", str(her_run), *flag])
        with pytest.raises(ValueError, match=f"drop {flag[0]}"):
            prepare(args)


@pytest.mark.slow
def test_sac_her_trains_on_the_arrive_goal_task_with_its_speed_goal(tmp_path):
    cfg = tiny(task="SimpleCarArriveGoal-v0", total_timesteps=500, eval_freq=250,
               checkpoint_freq=250)  # fmt: skip
    train(cfg, tmp_path / "run")
    policy = PPOPolicy.load(tmp_path / "run")
    extractor = policy.policy.actor.features_extractor
    assert isinstance(extractor, GoalFeatures) and extractor.features_dim == 9
    assert_seeded_episodes(evaluate(policy, episodes=4, task="SimpleCarArriveGoal-v0"), 4)


def test_sac_without_her_and_ppo_on_a_goal_task_are_valid():
    assert not sac_her_config().override({"her.enabled": False}).her.enabled
    ppo = TrainConfig().override({"task": GOAL, "policy.mirror": False})
    assert ppo.goal_conditioned and ppo.algo == "ppo"
    sac_box = sac_her_config().override({"task": "SimpleCar-v0", "her.enabled": False})
    assert not sac_box.goal_conditioned


# ---------------------------------------------------------------------------------------
# GoalFeatures: the goal offset from the goals given, so a relabelled goal is seen as a goal


@pytest.mark.parametrize("env_id", [GOAL, "SimpleCarArriveGoal-v0"])
def test_goal_features_see_a_relabelled_goal_as_the_env_would(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=3)
    start = env.unwrapped.state.copy()
    features = GoalFeatures(env.observation_space)
    size = obs["desired_goal"].shape[0]
    for goal in ([120.0, -40.0], [-300.0, 250.0], [0.0, 310.0]):
        other, _ = env.reset(options={"start": start, "goal": goal})
        relabelled = {**obs, "desired_goal": other["desired_goal"]}
        got = features({k: th.as_tensor(v)[None] for k, v in relabelled.items()})
        want = features({k: th.as_tensor(v)[None] for k, v in other.items()})
        assert th.allclose(got, want, rtol=1e-5, atol=1e-6)
        # and it is the env's own goal offset, scaled: the observation's entries 6, 7
        scaled = other["observation"][6:8] / env.observation_space["observation"].high[6:8]
        np.testing.assert_allclose(got[0, 6:8].numpy(), scaled, rtol=1e-5, atol=1e-6)
    assert features.features_dim == 8 + (size - 2)


def test_goal_features_refuse_a_box_space_and_bad_divisors():
    env = gym.make(GOAL)
    with pytest.raises(ValueError, match="goal-conditioned Dict"):
        GoalFeatures(env.observation_space["observation"])
    with pytest.raises(ValueError, match="finite, positive divisors"):
        GoalFeatures(env.observation_space, divisors=[1.0] * 7 + [0.0])


# ---------------------------------------------------------------------------------------
# Replay buffers as data


def _her_model(n_envs: int = 2, buffer_size: int = 2000):
    from stable_baselines3 import SAC, HerReplayBuffer

    env = SimpleCarVecEnv(n_envs, task=GOAL)
    env.seed(0)
    return SAC(
        "MultiInputPolicy", env, buffer_size=buffer_size, learning_starts=800, batch_size=32,
        policy_kwargs={"net_arch": [16]}, replay_buffer_class=HerReplayBuffer, seed=0,
    )  # fmt: skip


def test_a_her_buffer_round_trips_as_data_and_refuses_what_is_not_its_own(tmp_path):
    model = _her_model()
    model.learn(1000)  # finished episodes and one under way per car
    buffer = model.replay_buffer
    path = tmp_path / "buffer.npz"
    save_buffer(buffer, path)
    with np.load(path, allow_pickle=False) as data:  # plain arrays only
        assert "observations/desired_goal" in data.files and "infos" not in data.files
    fresh = _her_model().replay_buffer
    restore_buffer(fresh, load_buffer(path), path)
    assert (fresh.pos, fresh.full) == (buffer.pos, buffer.full) == (1000 // 2, False)
    n = buffer.pos
    for key in ("observation", "achieved_goal", "desired_goal"):
        np.testing.assert_array_equal(fresh.observations[key][:n], buffer.observations[key][:n])
    np.testing.assert_array_equal(fresh.rewards[:n], buffer.rewards[:n])
    # The episodes under way end at the checkpoint; the finished ones keep their lengths.
    done = buffer.ep_length[:n] > 0
    np.testing.assert_array_equal(fresh.ep_length[:n][done], buffer.ep_length[:n][done])
    assert (fresh._current_ep_start == fresh.pos).all()
    assert fresh.sample(16).rewards.shape == (16, 1)  # HER samples from it

    arrays = load_buffer(path)
    for damage, message in [
        (lambda a: a.pop("actions"), "it holds"),
        (lambda a: a.update(rewards=a["rewards"][:-1]), "rewards is"),
        (lambda a: a.update(rewards=np.full_like(a["rewards"], np.nan)), "non-finite"),
        (lambda a: a.update({"class": np.array("DictReplayBuffer")}), "it is a"),
        (lambda a: a.update(pos=np.array(10**6)), "outside the buffer"),
        (lambda a: a.update(ep_start=a["ep_start"] - 10**6), "ep_start or ep_length out of range"),
    ]:
        bad = {k: v.copy() for k, v in arrays.items()}
        damage(bad)
        with pytest.raises(ValueError, match=message):
            restore_buffer(_her_model().replay_buffer, bad, path)
    with pytest.raises(ValueError, match="does not fit"):  # another capacity
        restore_buffer(_her_model(buffer_size=300).replay_buffer, arrays, path)
    # HER's bookkeeping must describe episodes in the filled rows, or it samples empty ones.
    pos = int(arrays["pos"])
    for damage, message in [
        (lambda a: a.update(ep_length=np.full_like(a["ep_length"], 900)), "runs past the filled"),
        (lambda a: a.update(ep_start=np.full_like(a["ep_start"], pos - 1)), "outside the episode"
         "|runs past"),
        (lambda a: a.update(_current_ep_start=np.full_like(a["_current_ep_start"], pos + 1)),
         "_current_ep_start"),
        (lambda a: a.update(dones=a["dones"] * 7), "dones must be 0 or 1"),
        (lambda a: a.update(actions=a["actions"] * 1e30), "actions must lie in"),
    ]:  # fmt: skip
        bad = {k: v.copy() for k, v in arrays.items()}
        damage(bad)
        with pytest.raises(ValueError, match=message):
            restore_buffer(_her_model().replay_buffer, bad, path)
    (tmp_path / "pickled.npz").write_bytes(pickle.dumps({"format": "x"}))
    with pytest.raises(ValueError, match="corrupt"):
        load_buffer(tmp_path / "pickled.npz")
    with open(tmp_path / "objects.npz", "wb") as fh:
        np.savez(fh, format=np.array("simplecar-replay-buffer/1"), x=np.array([{}], dtype=object))
    with pytest.raises(ValueError, match="corrupt"):  # allow_pickle=False
        load_buffer(tmp_path / "objects.npz")


def test_her_reaches_compute_reward_on_the_native_vector_env_with_several_cars():
    env = SimpleCarVecEnv(3, task=GOAL)
    goals = np.zeros((5, 2), np.float32)
    (reward,) = env.env_method("compute_reward", goals, goals + 100, [{}] * 5, indices=[0])
    assert reward.shape == (5,) and (reward == -1).all()
    with pytest.raises(ValueError, match="acts on all 3 envs"):
        env.env_method("reset", indices=[0])


# ---------------------------------------------------------------------------------------
# Training, resume, loading


def test_a_sac_her_run_trains_into_a_run_folder_with_buffers_beside_checkpoints(her_run):
    saved = yaml.safe_load((her_run / "config.yaml").read_text())
    assert saved["algo"] == "sac" and saved["her"]["enabled"] is True
    checkpoints = list_checkpoints(her_run)
    assert [c.timesteps for c in checkpoints] == [0, 400, 800, 1200]
    # Buffers are large: only the newest two are kept.
    assert [c.replay_buffer.is_file() for c in checkpoints] == [False, False, True, True]
    with np.load(her_run / "evaluations.npz") as data:
        assert list(data["timesteps"]) == [0, 400, 800, 1200]
    assert (her_run / "tb" / "SAC_1").is_dir()
    policy = PPOPolicy.load(her_run)
    assert policy.algo == "sac" and policy.task == GOAL and policy.num_timesteps == 1200
    obs, _ = gym.make(GOAL).reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)


@pytest.mark.slow
def test_the_same_config_and_seed_train_the_same_sac_her_parameters(tmp_path):
    cfg = tiny(total_timesteps=500, eval_freq=10**6, checkpoint_freq=10**6)
    a, b = train(cfg, tmp_path / "a"), train(cfg, tmp_path / "b")
    assert a.num_timesteps == b.num_timesteps == 500
    pa = PPOPolicy.load(tmp_path / "a").policy.state_dict()
    pb = PPOPolicy.load(tmp_path / "b").policy.state_dict()
    assert all(th.equal(pa[k], pb[k]) for k in pa)


@pytest.mark.slow
def test_resume_goes_on_with_the_buffer_and_entropy_and_falls_back_without_one(her_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(her_run, run)
    (run / "model.zip").unlink()  # as if killed after the last checkpoint's buffer
    newest = list_checkpoints(run)[-1]
    newest.model.unlink()
    newest.replay_buffer.unlink()
    notes: list[str] = []
    result = train(tiny(total_timesteps=1600), run, resume=True, say=notes.append)
    assert result.start_timesteps == 800 and result.num_timesteps == 1600
    buffer = load_buffer(list_checkpoints(run)[-1].replay_buffer)
    assert int(buffer["pos"]) == 1600  # the 800 steps it resumed with, and 800 more
    # Now the newest checkpoint without its buffer: a note, and the one before it.
    newest = list_checkpoints(run)[-1]
    newest.replay_buffer.unlink()
    (run / "model.zip").unlink()
    notes.clear()
    result = train(tiny(total_timesteps=2000), run, resume=True, say=notes.append)
    assert any("unusable" in n and "replay buffer not found" in n for n in notes)
    assert result.start_timesteps == 1200 and result.num_timesteps == 2000
    # A buffer whose contents are damaged falls back the same way.
    newest = list_checkpoints(run)[-1]
    arrays = load_buffer(newest.replay_buffer)
    arrays["rewards"][3] = np.nan
    with open(newest.replay_buffer, "wb") as fh:
        np.savez(fh, **arrays)
    (run / "model.zip").unlink()
    notes.clear()
    result = train(tiny(total_timesteps=2400), run, resume=True, say=notes.append)
    assert any("unusable" in n and "non-finite" in n for n in notes)
    assert result.start_timesteps == 1600
    # Only the newest two buffers are kept, and none without its checkpoint.
    buffers = sorted(p.name for p in (run / "checkpoints").glob("*replay_buffer*"))
    assert buffers == ["rl_model_replay_buffer_2000_steps.npz",
                       "rl_model_replay_buffer_2400_steps.npz"]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [{}, {"algo": "tqc"}, {"sac.ent_coef": 0.05}],
    ids=["sac-her", "tqc-her", "fixed-entropy"],
)
def test_resume_restores_the_entropy_buffer_and_gradient_steps(tmp_path, changes):
    from agents.sb3.algorithms import algorithm_class, algorithm_kwargs
    from agents.sb3.model_io import load_manifest, load_parameters
    from agents.sb3.resume import load_checkpoint, plan_resume
    from agents.sb3.train import _make_env

    cfg = tiny(total_timesteps=800, eval_freq=10**6, checkpoint_freq=200, **changes)
    train(cfg, tmp_path / "whole")
    train(cfg.override({"total_timesteps": 600}), tmp_path / "cut")
    cut = load_manifest(tmp_path / "cut" / "model.zip").n_updates
    assert cut > 0  # 200 steps past learning_starts
    saved = load_parameters(tmp_path / "cut" / "model.zip", algo=cfg.algo)["pytorch_variables"]
    name = "ent_coef_tensor" if "sac.ent_coef" in changes else "log_ent_coef"
    assert set(saved) == {name}

    plan = plan_resume(tmp_path / "cut", cfg)
    model = load_checkpoint(
        plan, _make_env(cfg, cfg.n_envs, 0), cfg,
        lambda env: algorithm_class(cfg.algo)(env=env, **algorithm_kwargs(cfg)),
    )  # fmt: skip
    assert th.equal(getattr(model, name).detach(), saved[name])
    assert (model.num_timesteps, model._n_updates, model.replay_buffer.pos) == (600, cut, 600)

    train(cfg, tmp_path / "cut", resume=True)  # and on to the end: the same step count
    whole = load_manifest(tmp_path / "whole" / "model.zip").n_updates
    assert load_manifest(tmp_path / "cut" / "model.zip").n_updates == whole > cut


def test_loading_an_off_policy_model_runs_no_code_from_the_file(her_run, tmp_path):
    class Payload:
        def __reduce__(self):
            return (os.mkdir, (str(marker),))

    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.zip"
    with zipfile.ZipFile(her_run / "model.zip") as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    blob = base64.b64encode(pickle.dumps(Payload())).decode()
    for key in ("observation_space", "replay_buffer_class", "policy_class"):
        data[key] = {":type:": "<class 'x'>", ":serialized:": blob}
    entries["data"] = json.dumps(data).encode()

    def write(without: tuple[str, ...] = ()) -> None:
        with zipfile.ZipFile(evil, "w") as archive:
            for name, content in entries.items():
                if name not in without:
                    archive.writestr(name, content)

    write()
    policy = PPOPolicy.load(evil)  # the manifest, the allowlist and weights-only tensors
    assert policy.algo == "sac"
    write(without=(MANIFEST,))
    with pytest.raises(UntrustedFileError, match="--trust-pickle"):
        PPOPolicy.load(evil)
    assert not marker.exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("changes", "algo"),
    [
        ({"algo": "tqc"}, "tqc"),
        ({"her.enabled": False}, "sac"),
        ({"algo": "sac", "task": "SimpleCar-v0", "her.enabled": False}, "sac"),
    ],
)
def test_tqc_sac_without_her_and_sac_on_a_box_task_train_and_load(tmp_path, changes, algo):
    cfg = tiny(total_timesteps=500, eval_freq=250, checkpoint_freq=250, **changes)
    result = train(cfg, tmp_path / "run")
    assert result.num_timesteps == 500
    policy = PPOPolicy.load(tmp_path / "run")
    assert policy.algo == algo and policy.task == cfg.task
    assert_seeded_episodes(evaluate(policy, episodes=4, task=cfg.task), 4)


def test_ppo_trains_on_a_goal_task_through_goal_features(tmp_path):
    cfg = TrainConfig().override(
        {"task": GOAL, "policy.mirror": False, "total_timesteps": 1024, "n_envs": 8,
         "ppo.n_steps": 64, "ppo.batch_size": 256, "ppo.n_epochs": 1, "eval_freq": 1024,
         "n_eval_episodes": 4, "checkpoint_freq": 1024, "progress_bar": False}
    )  # fmt: skip
    train(cfg, tmp_path / "run")
    policy = PPOPolicy.load(tmp_path / "run")
    assert type(policy.policy).__name__ == "GoalPolicy"
    assert_seeded_episodes(evaluate(policy, episodes=4, task=GOAL), 4)


# ---------------------------------------------------------------------------------------
# Specs and compare: SAC beside the law and PPO on the same seeded goals


def test_specs_name_the_off_policy_kinds_and_refuse_what_does_not_ship(her_run):
    assert parse_policy_spec("sac", GOAL).shipped
    assert parse_policy_spec("sac", GOAL).label == "SAC + HER"
    with pytest.raises(ValueError, match="no TQC model ships for SimpleCarGoal-v0"):
        parse_policy_spec("tqc", GOAL)
    with pytest.raises(ValueError, match="no SAC model ships for SimpleCar-v0"):
        parse_policy_spec("sac", "SimpleCar-v0")
    spec = parse_policy_spec(f"tqc:{her_run}", GOAL)
    with pytest.raises(ValueError, match=f"this is a SAC model, not TQC; pass it as sac:{her_run}"):
        spec.load()
    with pytest.raises(ValueError, match="trained on SimpleCarGoal-v0, not SimpleCar-v0"):
        parse_policy_spec(f"sac:{her_run}", "SimpleCar-v0").load()
    # A Box task's policies drive its goal form from obs["observation"].
    assert isinstance(parse_policy_spec("ppo", GOAL).load(), OnGoalTask)
    assert isinstance(parse_policy_spec("controller", GOAL).load(), OnGoalTask)


def test_the_law_and_ppo_drive_the_goal_task_exactly_as_its_box_task():
    for spec in ("controller", "ppo"):
        on_goal = evaluate(parse_policy_spec(spec, GOAL).load(), episodes=50, task=GOAL)
        on_box = evaluate(parse_policy_spec(spec).load(), episodes=50)
        np.testing.assert_array_equal(on_goal.steps, on_box.steps)
        np.testing.assert_array_equal(on_goal.success, on_box.success)
        np.testing.assert_array_equal(on_goal.goals, on_box.goals)


@pytest.mark.slow
def test_compare_on_the_goal_task_sets_sac_beside_the_law_and_ppo(her_run, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["compare", "--task", GOAL, "--policy", "controller", "--policy", "ppo", "--policy",
            f"sac:{her_run}", "--episodes", "20", "--out", str(out), "--no-gif"]  # fmt: skip
    assert cli.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["task"] == GOAL
    kinds = {p["spec"]: p["kind"] for p in summary["policies"].values()}
    assert kinds == {"controller:critically_damped": "controller", "ppo": "ppo",
                     f"sac:{her_run}": "sac"}  # fmt: skip
    assert summary["policies"][f"sac:{her_run}"]["model"] == str(her_run / "model.zip")
    # The Box task's PPO was trained on the config the goal task shares with it: no note.
    assert "another env config" not in capsys.readouterr().out


def test_record_renders_sac_and_the_law_on_the_goal_task(her_run, tmp_path, capsys):
    out = tmp_path / "goal.gif"
    argv = ["record", "--task", GOAL, "--policy", f"sac:{her_run}", "--policy", "controller",
            "--episodes", "1", "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    assert out.stat().st_size > 1000
    assert "critically_damped: goal in" in capsys.readouterr().out


def test_benchmark_refuses_a_goal_task_naming_compare():
    assert cli.main(["benchmark", "--task", GOAL]) == 2


# ---------------------------------------------------------------------------------------
# rl-zoo


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_rl_zoo_files_are_the_modules_and_the_configs(algo):
    import importlib

    hyperparams = importlib.import_module(f"agents.rl_zoo.{algo}").hyperparams
    entry = yaml.safe_load((ROOT / "configs" / "rl_zoo" / f"{algo}.yml").read_text())
    assert entry == hyperparams == {GOAL: hyperparams[GOAL]}
    config = sac_her_config().override({"algo": algo})
    assert entry[GOAL] == rl_zoo_off_policy_hyperparams(config)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_rl_zoo_trains_the_her_entries(tmp_path, algo):
    require_installed("rl_zoo3")  # not imported here: it patches Gymnasium's TimeLimit
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", GOAL,
        "--gym-packages", "simplecar_env", "--conf-file", f"agents.rl_zoo.{algo}",
        "-n", "1200", "--seed", "0", "--eval-freq", "-1",
        "--hyperparams", "learning_starts:400", "batch_size:32", "n_envs:1",
    ]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    (model,) = tmp_path.glob(f"logs/{algo}/{GOAL}_*/{GOAL}.zip")
    assert zipfile.is_zipfile(model)


# ---------------------------------------------------------------------------------------
# The shipped SAC + HER model


@pytest.mark.slow
def test_the_shipped_sac_her_model_reaches_95_percent_of_unseen_goals():
    assert (SHIPPED_GOAL / "model.zip").is_file() and (SHIPPED_GOAL / "config.yaml").is_file()
    policy = parse_policy_spec("sac", GOAL).load()
    assert policy.algo == "sac" and policy.num_timesteps == 100_000
    # configs/sac_her.yaml as it is (what its header says trained it), sparse reward
    # resolved: the env keys added since (model mismatch, 0.3) take their defaults, as on load
    got = policy.train_config.override({"progress_bar": True}).resolved()
    assert got == sac_her_config().resolved()
    assert policy.train_config.env_config().reward_type == "sparse"
    result = evaluate(policy, episodes=1000, seed=0, task=GOAL)
    # The target is 95 %; measured 1,000 of 1,000 (the README's 100 %). A regression guard at
    # 99 %: a torch or numba drift may flip an episode near the goal's edge, not ten.
    assert result.success_rate >= 0.99
    law = evaluate(parse_policy_spec("controller:tuned", GOAL).load(), episodes=1000, task=GOAL)
    assert result.mean_time_to_goal < law.mean_time_to_goal  # 2.81 s against 2.94 s
