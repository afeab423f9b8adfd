"""docs/interop.md's recipes ("Using other libraries"), run as written from a temporary folder.

rl-zoo's, Tianshou's and skrl's recipes run wherever the dev extra is installed, and under
``CI=true`` their skip is a failure (tests/ci_skips.py). sbx's (the ``interop`` extra: jax is
780 MiB) and CleanRL's (its script is no package: ``CLEANRL_SCRIPT`` names a copy; CleanRL
itself can't be installed beside Gymnasium 1.x) are not run by CI, and their skips say so.
"""

from __future__ import annotations

import importlib.util
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from ci_skips import NOT_IN_CI
from helpers import extra_distributions, require_installed

ROOT = Path(__file__).resolve().parents[2]
INTEROP = (ROOT / "docs" / "interop.md").read_text()
ENV_ID = "SimpleCar-v0"
# One torch thread: on the 2-core machine a second one only adds contention.
ENV = {**os.environ, "SDL_VIDEODRIVER": "dummy", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def section() -> str:
    assert INTEROP.startswith("# Using other libraries\n"), "docs/interop.md lost its title"
    return INTEROP


def recipe(label: str, lang: str) -> str:
    """The first ```lang block after the paragraph that starts with **label**."""
    pattern = rf"^\*\*{re.escape(label)}\*\*.*?^```{lang}\n(.*?)^```"
    match = re.search(pattern, section(), re.S | re.M)
    assert match, f"no {lang} block after **{label}** in docs/interop.md"
    return match.group(1)


def run(args: list[str], cwd: Path, timeout: int = 300) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(args, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{shlex.join(args)}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


def python(command: str) -> list[str]:
    """A docs command line, run by this interpreter."""
    args = shlex.split(command)
    assert args[0] == "python", command
    return [sys.executable, *args[1:]]


def requires_module(module: str, why: str, *, dev: bool) -> None:
    """Skip where ``module`` is missing. One that ``.[dev]`` declares (``dev``) makes that skip
    a failure under CI (tests/ci_skips.py); the others are recipes CI does not run, and say so."""
    if importlib.util.find_spec(module) is None:
        prefix = "" if dev else f"{NOT_IN_CI} "
        pytest.skip(f"{prefix}{module} is not installed ({why})")


# ---------------------------------------------------------------------------------------
# What the extras bring


def test_the_extras_bring_what_the_recipes_import():
    expand = extra_distributions  # what each extra brings, read from the installed metadata

    # Gymnasium's RecordVideo, SB3's VecVideoRecorder and rl-zoo's record_video write with it.
    assert "moviepy" in expand("video") and "moviepy" in expand("all")
    # rl_zoo3.enjoy imports requests (via load_from_hub) without rl_zoo3 declaring it.
    assert {"rl-zoo3", "requests", "moviepy", "pygame-ce"} <= expand("rl-zoo")
    assert 'pip install -e ".[rl-zoo]"' in section()
    assert expand("rl-zoo") | {"tianshou", "skrl"} <= expand("dev")  # what CI runs
    assert {"tianshou", "skrl", "sbx-rl", "tyro"} <= expand("interop")


def test_gymnasium_record_video_and_sb3_vec_video_recorder_write_videos(tmp_path):
    pytest.importorskip("pygame")
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecVideoRecorder

    import simplecar_env  # noqa: F401

    env = gym.wrappers.RecordVideo(
        gym.make(ENV_ID, render_mode="rgb_array", max_episode_steps=10),
        str(tmp_path / "gym"),
        disable_logger=True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    venv = VecVideoRecorder(
        make_vec_env(ENV_ID, n_envs=1, env_kwargs={"render_mode": "rgb_array"}),
        str(tmp_path / "sb3"),
        record_video_trigger=lambda step: step == 0,
        video_length=10,
    )
    venv.reset()
    for _ in range(12):
        venv.step([venv.action_space.sample()])
    venv.close()
    for folder in ("gym", "sb3"):
        (video,) = (tmp_path / folder).glob("*.mp4")
        assert video.stat().st_size > 1000


# ---------------------------------------------------------------------------------------
# rl-baselines3-zoo


def zoo_command(kind: str) -> list[str]:
    """docs/interop.md's rl-zoo line for ``kind``: train, enjoy, record_video or optimize."""
    for line in recipe("rl-baselines3-zoo", "bash").splitlines():
        words = shlex.split(line)
        script = words[3] if words[2] == "agents.rl_zoo" else words[2].split(".")[-1]
        if ("optimize" if "-optimize" in words else script) == kind:
            return python(line)
    raise AssertionError(f"docs/interop.md gives no rl-zoo {kind} command")


def test_the_zoo_module_is_light_and_a_trial_collects_at_most_32k_steps():
    optuna = pytest.importorskip("optuna")
    hyperparams_opt = pytest.importorskip("rl_zoo3.hyperparams_opt")
    from agents.rl_zoo.ppo import hyperparams

    code = "import sys, agents.rl_zoo.ppo; print('torch' in sys.modules)"
    assert run([sys.executable, "-c", code], ROOT).stdout.split() == ["False"]
    # rl-zoo's sampler draws n_steps per env and keeps the entry's n_envs; a trial runs at least
    # one rollout of n_envs · n_steps, whatever --n-timesteps says.
    n_envs = hyperparams[ENV_ID]["n_envs"]
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    trial = optuna.create_study().ask()
    hyperparams_opt.sample_ppo_params(trial, 2, n_envs, {})
    largest = 2 ** trial.distributions["n_steps_pow"].high
    assert largest == 4096 and n_envs * largest <= 32_768


@pytest.mark.slow
def test_rl_zoo_train_enjoy_and_record_video_run_from_any_folder(tmp_path):
    require_installed("rl_zoo3")  # not imported here: it patches Gymnasium's TimeLimit
    # Two rollouts of 8 × 64, no evaluation: the docs' command, short.
    run([*zoo_command("train"), "-n", "1024", "--seed", "0", "--eval-freq", "-1",
         "--hyperparams", "n_steps:64"], tmp_path)  # fmt: skip
    run_dir = tmp_path / "logs" / "ppo" / f"{ENV_ID}_1"
    saved = yaml.load((run_dir / ENV_ID / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert dict(saved)["n_envs"] == 8 and dict(saved)["policy"].endswith("MirrorPolicy")
    from stable_baselines3 import PPO

    from agents.sb3.networks import MirrorPolicy

    assert isinstance(PPO.load(run_dir / f"{ENV_ID}.zip", device="cpu").policy, MirrorPolicy)

    assert importlib.util.find_spec("requests"), (
        "rl_zoo3.enjoy imports requests; the rl-zoo extra brings it: reinstall .[dev]"
    )
    enjoyed = run(zoo_command("enjoy"), tmp_path)
    assert "Mean reward" in enjoyed.stdout or "Mean reward" in enjoyed.stderr
    run([*zoo_command("record_video"), "-n", "60"], tmp_path)
    (video,) = (run_dir / "videos").glob("*.mp4")
    assert video.stat().st_size > 1000


@pytest.mark.slow
def test_rl_zoo_optimize_runs_a_trial_from_the_zoo_entry(tmp_path):
    optuna = pytest.importorskip("optuna")
    require_installed("rl_zoo3")  # not imported here: it patches Gymnasium's TimeLimit
    # rl-zoo's sampler may draw 4096 steps per env and batches of 4 (minutes of updates), so the
    # test queues a small trial in the study first; rl-zoo runs queued trials before sampling.
    storage = str(tmp_path / "study.log")
    queued = {
        "batch_size_pow": 6, "n_steps_pow": 5, "one_minus_gamma": 0.01,
        "one_minus_gae_lambda": 0.05, "learning_rate": 3e-4, "ent_coef": 1e-6,
        "clip_range": 0.2, "n_epochs": 1, "max_grad_norm": 0.5, "net_arch": "tiny",
        "activation_fn": "tanh",
    }  # fmt: skip
    journal = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    optuna.create_study(storage=journal, study_name="zoo", direction="maximize").enqueue_trial(
        queued
    )
    run([*zoo_command("optimize"), "--n-trials", "1", "-n", "512", "--seed", "0",
         "--storage", storage, "--study-name", "zoo", "--n-evaluations", "1",
         "--eval-episodes", "2", "--no-optim-plots"], tmp_path)  # fmt: skip
    (trial,) = optuna.load_study(storage=journal, study_name="zoo").trials
    assert trial.state == optuna.trial.TrialState.COMPLETE and math.isfinite(trial.value)
    assert trial.params == queued


# ---------------------------------------------------------------------------------------
# Tianshou, skrl, sbx: the snippets as written


@pytest.mark.slow
@pytest.mark.parametrize(
    ("label", "module", "extra", "check"),
    [
        ("Tianshou", "tianshou", "dev", lambda cwd, out: "2048 steps" in out),
        ("skrl", "skrl", "dev", lambda cwd, out: any((cwd / "runs").rglob("*.pt"))),
        ("sbx", "sbx", "interop", lambda cwd, out: (cwd / "ppo_sbx.zip").is_file()),
    ],
)
def test_library_snippet_runs_as_written(label, module, extra, check, tmp_path):
    requires_module(module, f"pip install -e '.[{extra}]' to run its docs recipe",
                    dev=extra == "dev")  # fmt: skip
    done = run([sys.executable, "-c", recipe(label, "python")], tmp_path)
    assert check(tmp_path, done.stdout), done.stdout[-2000:]


# ---------------------------------------------------------------------------------------
# CleanRL: its script, the docs' edits


def edits(diff: str) -> list[tuple[str, str]]:
    """(old, new) text for each run of - lines and the + lines after it."""
    hunks: list[tuple[list[str], list[str]]] = []
    for line in diff.splitlines():
        sign, text = line[:1], line[1:]
        if sign == "-" and (not hunks or hunks[-1][1]):
            hunks.append(([], []))
        hunks[-1][0 if sign == "-" else 1].append(text)
    return [("\n".join(old) + "\n", "\n".join(new) + "\n") for old, new in hunks]


@pytest.mark.slow
def test_cleanrl_ppo_continuous_action_runs_with_the_readme_edits(tmp_path):
    script = os.environ.get("CLEANRL_SCRIPT")
    if not script:
        pytest.skip(
            f"{NOT_IN_CI} CLEANRL_SCRIPT is not set: point it at a copy of CleanRL's "
            "cleanrl/ppo_continuous_action.py (CleanRL can't be installed beside Gymnasium 1.x)"
        )
    requires_module("tyro", "CleanRL's script parses its flags with it: pip install tyro",
                    dev=False)  # fmt: skip
    source = Path(script).read_text()
    command = re.search(r"`(python ppo_continuous_action\.py [^`]+)`", section())
    assert command, "docs/interop.md gives no command for the edited script"
    args = [*python(command.group(1)), "--total-timesteps", "2048", "--num-envs", "2",
            "--num-steps", "512", "--no-cuda"]  # fmt: skip
    (tmp_path / "ppo_continuous_action.py").write_text(source)
    unedited = subprocess.run(args, cwd=tmp_path, env=ENV, capture_output=True, text=True,
                              timeout=300)  # fmt: skip
    assert unedited.returncode != 0 and "observation_space" in unedited.stderr  # what breaks
    for old, new in edits(recipe("CleanRL", "diff")):
        assert source.count(old) == 1, f"this edit no longer applies to {script}:\n{old}"
        source = source.replace(old, new)
    (tmp_path / "ppo_continuous_action.py").write_text(source)
    done = run(args, tmp_path)
    assert "episodic_return=" in done.stdout and "SPS:" in done.stdout
