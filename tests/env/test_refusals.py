"""Refused input changes nothing: actions numpy would coerce, bad resets and seeds, and config
values beyond their limits (each named with its limit)."""

import re

import gymnasium as gym
import numpy as np
import pytest

import simplecar_env  # noqa: F401
from simplecar_env import CarParams, SimpleCarEnv
from simplecar_env.vector import SimpleCarVectorEnv


def car_row(env):
    return np.hstack([env.unwrapped.state, env.unwrapped.goal])


# -- bad input, env side ---------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [">f8", ">f4", "<f2", np.longdouble, np.int32, ">i8", np.uint8])
def test_actions_of_any_real_dtype_and_byte_order_are_converted(dtype):
    action = np.array([1, 0], dtype=dtype)
    env, ref = SimpleCarEnv(), SimpleCarEnv()
    env.reset(seed=0)
    ref.reset(seed=0)
    assert np.array_equal(env.step(action)[0], ref.step(np.array([1.0, 0.0]))[0])
    venv, vref = SimpleCarVectorEnv(3), SimpleCarVectorEnv(3)
    venv.reset(seed=0)
    vref.reset(seed=0)
    batch = np.tile(action, (3, 1))
    assert np.array_equal(venv.step(batch)[0], vref.step(np.tile([1.0, 0.0], (3, 1)))[0])


BAD_ACTIONS = [
    (np.array([0.5 + 1j, 0.1]), "complex"),
    (["0.5", "0.1"], "<U3"),
    (np.array(["0.5", "0.1"]), "<U3"),
    (np.array([b"0.5", b"0.1"]), "S3"),
    (np.array([1, 2], dtype="datetime64[s]"), "datetime64"),
    (np.array([1, 2], dtype="timedelta64[s]"), "timedelta64"),
    (np.array([0.5, 0.1], dtype=object), "object"),
    ([True, False], "bool"),
    (np.array([True, False]), "bool"),
]


@pytest.mark.parametrize("action, dtype", BAD_ACTIONS, ids=[d for _, d in BAD_ACTIONS])
def test_actions_that_numpy_would_coerce_are_refused_naming_the_dtype(action, dtype):
    env = SimpleCarEnv()
    env.reset(seed=0)
    before = car_row(env)
    with pytest.raises(ValueError, match=f"action must be floats or ints, got .*{dtype}"):
        env.step(action)
    assert np.array_equal(car_row(env), before)
    venv = SimpleCarVectorEnv(2)
    venv.reset(seed=0)
    states = venv.states
    batch = [action, action] if isinstance(action, list) else np.stack([action, action])
    with pytest.raises(ValueError, match=f"actions must be floats or ints, got .*{dtype}"):
        venv.step(batch)
    assert np.array_equal(venv.states, states)


def test_ragged_actions_are_refused_cleanly():
    env = SimpleCarEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an array of numbers"):
        env.step([0.1, [0.2, 0.3]])


@pytest.mark.parametrize(
    "options", [{"bogus": 1}, {"start": [0, 0]}, {"goal": [1e9, 0]}, {"start": "here"}]
)
def test_a_refused_reset_changes_nothing_not_even_the_rng(options):
    env, twin = SimpleCarEnv(), SimpleCarEnv()
    env.reset(seed=1)
    twin.reset(seed=1)
    before = car_row(env)
    with pytest.raises(ValueError):
        env.reset(seed=5, options=options)
    assert np.array_equal(car_row(env), before)
    assert np.array_equal(env.reset()[0], twin.reset()[0])  # not reseeded with 5
    venv, vtwin = SimpleCarVectorEnv(3), SimpleCarVectorEnv(3)
    venv.reset(seed=1)
    vtwin.reset(seed=1)
    states = venv.states
    with pytest.raises(ValueError):
        venv.reset(seed=5, options=options)
    assert np.array_equal(venv.states, states)
    assert np.array_equal(venv.reset()[0], vtwin.reset()[0])


def test_a_bad_seed_in_the_list_replaces_no_generator():
    venv, twin = SimpleCarVectorEnv(3), SimpleCarVectorEnv(3)
    venv.reset(seed=1)
    twin.reset(seed=1)
    with pytest.raises(gym.error.Error):
        venv.reset(seed=[7, -1, 8])  # the first is valid, the second is not
    assert np.array_equal(venv.reset()[0], twin.reset()[0])


def shown(limit):
    """The limit as a message may print it: %g or, when whole, in full."""
    forms = {f"{limit:g}", str(int(limit))} if float(limit).is_integer() else {f"{limit:g}"}
    return "(" + "|".join(re.escape(f) for f in sorted(forms)) + ")"


# Every limit: the first value beyond it is refused naming the field and the limit.
LIMITS = [
    ({"screen_size": 65536}, "screen_size", shown(4096)),
    ({"screen_size": 8}, "screen_size", shown(16)),
    ({"arena_half_size": 1e308}, "arena_half_size", shown(1e5)),
    ({"max_episode_steps": 10**9 + 1}, "max_episode_steps", shown(1e9)),
    ({"progress_weight": 2e6}, "progress_weight", shown(1e6)),
    ({"time_penalty": 2e6}, "time_penalty", shown(1e6)),
    ({"control_weight": 2e6}, "control_weight", shown(1e6)),
    ({"success_bonus": 2e6}, "success_bonus", shown(1e6)),
    ({"out_of_bounds_penalty": 2e6}, "out_of_bounds_penalty", shown(1e6)),
    ({"car": {"mass": 2e6}}, "CarParams.mass", shown(1e6)),
    ({"car": {"inertia": 2e6}}, "CarParams.inertia", shown(1e6)),
    ({"car": {"dt": 2.0}}, "CarParams.dt", shown(1)),
    ({"car": {"dt": 1e-320}}, "CarParams.dt", shown(1e-4)),  # 1/dt overflows render_fps
    ({"car": {"max_force": 2e6}}, "CarParams.max_force", shown(1e6)),
    ({"car": {"max_torque": 2e6}}, "CarParams.max_torque", shown(1e6)),
    ({"car": {"max_speed": 1e308}}, "CarParams.max_speed", shown(1e6)),
    ({"car": {"max_turn_rate": 2e6}}, "CarParams.max_turn_rate", shown(1e6)),
]


@pytest.mark.parametrize("overrides, field, limit", LIMITS, ids=[f for _, f, _ in LIMITS])
def test_values_beyond_the_limits_are_refused_naming_field_and_limit(overrides, field, limit):
    with pytest.raises(ValueError, match=f"{field} must be .*{limit}") as err:
        SimpleCarEnv(**overrides)
    assert len(str(err.value)) < 200  # no huge value echoed


def test_at_the_limits_every_observation_bound_is_finite_and_precise_in_float32():
    car = {"max_speed": 1e6, "max_turn_rate": 1e6, "dt": 1.0, "max_force": 1e6, "mass": 1e6}
    env = SimpleCarEnv(arena_half_size=1e5, screen_size=4096, max_episode_steps=10**9, car=car)
    high = env.observation_space.high
    assert np.all(np.isfinite(high)) and high.dtype == np.float32
    assert np.all(np.spacing(high) <= 0.125)  # 1/8 cm (or rad/s) resolution or better
    env.reset(seed=0)
    for _ in range(50):
        obs, *_ = env.step(np.array([1.0, 1.0]))
        assert env.observation_space.contains(obs)
    assert SimpleCarEnv(car={"dt": 1e-4}).metadata["render_fps"] == 10_000
    assert CarParams(dt=1.0).dt == 1.0
