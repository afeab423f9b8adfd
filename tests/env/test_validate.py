"""One validator home: numpy numbers are numbers, bools are not, and nothing echoes forever."""

import math

import numpy as np
import pytest
import yaml

from agents.policies.gains import Gains
from agents.sb3.config import TrainConfig
from simplecar_env import CarParams, EnvConfig
from simplecar_env.validate import MAX_ECHO, echo, flag, integer, number


@pytest.mark.parametrize("value", [np.float32(30.0), np.float64(30.0), np.int64(30), 30, 30.0])
def test_numpy_and_python_numbers_are_accepted_and_stored_as_python_floats(value):
    cfg = EnvConfig(goal_radius=value)
    assert cfg.goal_radius == 30.0 and type(cfg.goal_radius) is float
    assert yaml.safe_load(cfg.to_yaml())["goal_radius"] == 30.0  # serialises as plain YAML


def test_numpy_scalars_reach_every_config():
    assert Gains(np.float32(1.5), np.float32(225.0), np.float64(30.0)).k_v1 == 1.5
    assert type(CarParams(mass=np.float32(2.0)).mass) is float
    cfg = TrainConfig(seed=np.int64(3), n_envs=np.int32(16), total_timesteps=np.int64(1000))
    assert cfg.seed == 3 and type(cfg.seed) is int and cfg.rollout_size == 16 * 64


@pytest.mark.parametrize("value", [True, False, np.bool_(True)])
def test_bools_are_not_numbers(value):
    with pytest.raises(ValueError, match="CarParams.mass must be a number"):
        CarParams(mass=value)
    with pytest.raises(ValueError, match="max_episode_steps must be an int"):
        EnvConfig(max_episode_steps=value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, np.float32("nan")])
def test_non_finite_values_are_refused(value):
    with pytest.raises(ValueError, match="EnvConfig.arena_half_size must be finite"):
        EnvConfig(arena_half_size=value)


@pytest.mark.parametrize("field", ["mass", "inertia"])
def test_subnormal_masses_and_inertias_are_refused_since_their_reciprocal_overflows(field):
    assert math.isinf(1.0 / 5e-324)
    with pytest.raises(ValueError, match=f"CarParams.{field} must be at least .*reciprocal"):
        CarParams(**{field: 5e-324})
    car = CarParams(**{field: 1e-300})  # tiny but normal: 1/x is finite
    assert np.all(np.isfinite(car.as_array()))


def test_ints_refuse_whole_floats_and_strings_get_the_yaml_hint():
    with pytest.raises(ValueError, match="n must be an int, got 2.0"):
        integer("n", 2.0)
    assert integer("n", np.int16(7), ge=1) == 7
    with pytest.raises(ValueError, match=r"write 3.0e-4, not 3e-4"):
        number("lr", "3e-4")
    with pytest.raises(ValueError, match=r"x must be in \[0, 1\], got 1.5"):
        number("x", 1.5, ge=0.0, le=1.0)
    with pytest.raises(ValueError, match=r"x must be > 0, got 0"):
        number("x", 0, gt=0.0)
    assert flag("f", np.bool_(False)) is False
    with pytest.raises(ValueError, match="f must be true or false, got 'yes'"):
        flag("f", "yes")


def test_echoed_values_are_capped():
    huge = "x" * 10_000
    text = echo(huge)
    assert len(text) < MAX_ECHO + 40 and "10,000 characters" in text
    with pytest.raises(ValueError) as err:
        number("v", [huge])
    assert len(str(err.value)) < MAX_ECHO + 80
    # Abbreviated while it is built: 400 references to a 900 KB string (a YAML alias
    # trick) never become 360 MB of text first.
    import tracemalloc

    many = ["y" * 900_000] * 400
    tracemalloc.start()
    try:
        assert len(echo(many)) < MAX_ECHO + 40
        assert tracemalloc.get_traced_memory()[1] < 5_000_000
    finally:
        tracemalloc.stop()


def test_ints_beyond_the_float_range_are_refused_cleanly():
    with pytest.raises(ValueError, match="EnvConfig.arena_half_size must be finite"):
        EnvConfig(arena_half_size=10**400)
    with pytest.raises(
        ValueError, match=r"screen_size must be in \[16, 4096\], got 1000+\.\.\.0+$"
    ):
        EnvConfig(screen_size=10**400)
