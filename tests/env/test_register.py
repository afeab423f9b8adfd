"""A task of one's own is its module plus one line, ``register_task(TASK)``, as the docs say:
this builds a throwaway one that way, in a module of its own, and holds it to what every task
of the suite is held to (both env checkers silent, the native vector env equal to the sync
one), then unregisters it."""

import importlib
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from helpers import assert_identical

import simplecar_env.env
import simplecar_env.tasks
import simplecar_env.vector
from simplecar_env.tasks import ALL_TASKS, register_task, unregister_task

# The recipe: declare the outputs, write the row kernel from simplecar_env.kernel's pieces and
# its two drivers, build the Task with kernel.car_task (SimpleCar-v0's defaults for the rest).
MODULE = '''
"""Throwaway-v0: SimpleCar-v0 with a cost on speed, 0.001 per cm/s."""

import numba

from simplecar_env import kernel
from simplecar_env.config import EnvConfig
from simplecar_env.schema import Field, OutputSchema
from simplecar_env.task import GX, GY

OUTPUTS = OutputSchema(
    terms=(
        kernel.PROGRESS,
        kernel.TIME,
        kernel.CONTROL,
        Field("speed", "reward", "-0.001 per cm/s of speed"),
        kernel.SUCCESS,
        kernel.LEAVING,
    ),
    values=kernel.VALUES,
    flags=(kernel.IS_SUCCESS, kernel.OUT_OF_BOUNDS),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success"),
)
COLUMNS = kernel.base_columns(OUTPUTS)
O_SPEED = OUTPUTS.term("speed")
WIDTH = OUTPUTS.width


@numba.njit(cache=True, inline="always")
def _row(cars, act, p, obs, out, i):
    d_prev = kernel.target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    kernel.observe_base(x, y, c, s, v, w, cars[i, GX], cars[i, GY], obs, i * kernel.OBS_DIM)
    d = kernel.target_distance(cars, i)
    success = d <= p[kernel.T_GOAL_RADIUS]
    arena = p[kernel.T_ARENA]
    leaving = (not success) and (abs(x) > arena or abs(y) > arena)
    j = i * WIDTH
    kernel.base_terms(out, j, COLUMNS, d_prev, d, a_f, a_t, success, leaving, p)
    out[j + O_SPEED] = -0.001 * abs(v)
    kernel.finish_row(out, j, COLUMNS[5:], d, force, torque, success, leaving)


@numba.njit(cache=True)
def transition(cars, action, p, obs, out):
    act, bad, n = kernel.checked(action, cars)
    for i in range(n):
        _row(cars, act, p[i], obs, out, i)
    return bad


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    act, bad, n = kernel.checked(action, cars)
    for i in numba.prange(n):
        _row(cars, act, p[i], obs, out, i)
    return bad


def pack_params(config):
    return kernel.pack_fields(config, kernel.BASE_PARAMS)


TASK = kernel.car_task(
    "Throwaway-v0", EnvConfig, OUTPUTS, pack_params, (transition, transition_parallel), spec=__doc__
)
'''


@pytest.fixture
def throwaway(tmp_path, monkeypatch):
    (tmp_path / "throwaway_task.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("throwaway_task")
    register_task(module.TASK)  # the one registration line
    try:
        yield module.TASK
    finally:
        unregister_task(module.TASK.env_id)
        sys.modules.pop("throwaway_task", None)


def test_a_registered_task_is_an_env_with_both_checkers_silent(throwaway, monkeypatch):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    assert ALL_TASKS["Throwaway-v0"] is throwaway
    assert "Throwaway-v0" in simplecar_env.tasks.TASK_IDS  # the tuples are rebuilt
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
    assert "Throwaway-v0" not in simplecar_env.tasks.TRAIN_TASK_IDS
    assert not hasattr(simplecar_env.env, "ThrowawayEnv")
    assert not hasattr(simplecar_env.vector, "ThrowawayVectorEnv")
    register_task(throwaway)  # the fixture unregisters it again
    with pytest.raises(ValueError, match="registered already"):
        register_task(throwaway)
