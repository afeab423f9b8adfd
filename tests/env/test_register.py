"""A task of one's own is its module plus one line, ``register_task(TASK)``, as the docs say:
this builds a throwaway one that way, in a module of its own, and holds it to what every task
of the suite is held to (both env checkers silent, the native vector env equal to the sync
one), then unregisters it."""

import dataclasses
import importlib
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from helpers import assert_identical
from reward_terms_check import SHARED, check_shared_terms

import simplecar_env.env
import simplecar_env.tasks
import simplecar_env.vector
from simplecar_env.tasks import (
    ALL_TASKS,
    TASK_IDS,
    TRAIN_TASK_IDS,
    register_task,
    unregister_task,
)

# The recipe, as the docs give it: docs/tutorials/make_your_own_task.md's first python block.
DOC = Path(__file__).resolve().parents[2] / "docs" / "tutorials" / "make_your_own_task.md"
MODULE = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)


@pytest.fixture
def throwaway(tmp_path, monkeypatch):
    (tmp_path / "throwaway_task.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("throwaway_task")  # its last line registers it
    try:
        yield module.TASK
    finally:
        unregister_task(module.TASK.env_id)
        sys.modules.pop("throwaway_task", None)


def test_the_recipe_registers_its_task_in_one_line():
    lines = [line for line in MODULE.splitlines() if "register_task" in line]
    assert lines == [
        "from simplecar_env.tasks import register_task",
        "register_task(TASK)  # the one registration line",
    ]


def test_a_registered_task_is_an_env_with_both_checkers_silent(throwaway, monkeypatch):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    assert ALL_TASKS["Throwaway-v0"] is throwaway
    assert "Throwaway-v0" in TASK_IDS  # imported before it registered, and current
    env = gym.make("Throwaway-v0")
    assert type(env.unwrapped) is simplecar_env.env.ThrowawayEnv
    assert type(env.unwrapped).__doc__ == throwaway.spec
    assert env.spec.max_episode_steps == 400
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("Throwaway-v0", render_mode="rgb_array").unwrapped)
        sb3_check_env(gym.make("Throwaway-v0").unwrapped, warn=True)
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert list(info["reward_terms"]) == list(throwaway.outputs.terms.names)
    assert info["reward_terms"]["speed"] < 0.0
    assert reward == sum(info["reward_terms"].values())  # the schema's sum, in order


def test_a_registered_task_s_vector_env_equals_the_sync_vector_env(throwaway):
    n = 3
    native = gym.make_vec("Throwaway-v0", n, vectorization_mode="vector_entry_point")
    assert type(native) is simplecar_env.vector.ThrowawayVectorEnv
    sync = gym.make_vec("Throwaway-v0", n, vectorization_mode="sync")
    assert_identical(native.reset(seed=4), sync.reset(seed=4), "reset")
    rng = np.random.default_rng(0)
    for t in range(300):
        actions = rng.uniform(-1.0, 1.0, (n, 2)).astype(np.float32)
        assert_identical(native.step(actions), sync.step(actions), f"step {t}")


def test_unregistering_leaves_no_trace(throwaway):
    unregister_task("Throwaway-v0")
    assert "Throwaway-v0" not in ALL_TASKS and "Throwaway-v0" not in gym.registry
    assert "Throwaway-v0" not in TRAIN_TASK_IDS
    assert not hasattr(simplecar_env.env, "ThrowawayEnv")
    assert not hasattr(simplecar_env.vector, "ThrowawayVectorEnv")
    register_task(throwaway)  # the fixture unregisters it again
    assert register_task(throwaway) is throwaway  # the same task again: nothing to do
    with pytest.raises(ValueError, match="registered already, by another Task"):
        register_task(dataclasses.replace(throwaway))


def test_a_registered_task_reports_each_shared_term_under_its_name(throwaway):
    assert check_shared_terms("Throwaway-v0") == list(SHARED)


def test_gym_make_imports_the_task_module_in_a_fresh_process(throwaway, tmp_path):
    code = (
        "import gymnasium as gym; env = gym.make('throwaway_task:Throwaway-v0'); "
        "env.reset(seed=0); print(type(env.unwrapped).__name__)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["ThrowawayEnv"]


def test_the_agents_see_a_task_registered_after_they_were_imported(throwaway):
    from agents.evaluation.benchmark import BenchmarkConfig
    from agents.evaluation.robustness import RobustnessConfig
    from agents.experiments.tune import TuneConfig

    assert RobustnessConfig(task="Throwaway-v0").task == "Throwaway-v0"
    tune = TuneConfig(policy="controller", study="s", task="Throwaway-v0", storage="sqlite:///x.db")
    assert tune.task == "Throwaway-v0"
    assert "Throwaway-v0" in BenchmarkConfig().task_ids
