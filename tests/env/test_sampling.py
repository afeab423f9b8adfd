"""Episode starts: goal sampling that always ends, exactly today's draws, uniform over the
feasible region, and headings kept or wrapped."""

import math
import signal
from contextlib import contextmanager

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import simplecar_env  # noqa: F401
from simplecar_env import EnvConfig, SimpleCarEnv, starts
from simplecar_env.vector import SimpleCarVectorEnv

LIMIT = math.hypot(400.0, 400.0)  # √2·(arena_half_size − spawn_margin) of the defaults


def todays_sample_car(rng, config, start=None, goal=None):
    """starts.sample_car as every published episode was drawn: unbounded rejection sampling.

    A golden copy of starts.sample_car's draws, on purpose (``duplicates`` pairs the two): the
    tests below hold today's code to it.
    """
    inner = config.spawn_half_size
    if start is None and goal is None:
        ux, uy, uth, ugx, ugy = rng.random(5).tolist()
    elif start is None:
        ux, uy, uth = rng.random(3).tolist()
    else:
        ugx, ugy = rng.random(2).tolist() if goal is None else (0.0, 0.0)
    if start is None:
        x, y = inner * (2.0 * ux - 1.0), inner * (2.0 * uy - 1.0)
        theta = math.pi * (2.0 * uth - 1.0)
        v = omega = 0.0
    else:
        x, y, theta, v, omega = start.tolist()
    if goal is not None:
        gx, gy = goal.tolist()
    else:
        gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
        while math.hypot(gx - x, gy - y) < config.min_goal_distance:
            ugx, ugy = rng.random(2).tolist()
            gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
    return np.array([x, y, theta, v, omega, gx, gy])


@contextmanager
def deadline(seconds):
    """Fail, rather than hang, if the block takes longer (where the OS has SIGALRM)."""
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def expire(*_):
        raise TimeoutError(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def car_row(env):
    return np.hstack([env.unwrapped.state, env.unwrapped.goal])


# -- 1. goal sampling that always ends ------------------------------------------------------


def test_a_min_goal_distance_that_leaves_the_centre_no_goal_is_refused():
    with pytest.raises(ValueError, match=r"min_goal_distance \(600\) must be smaller .*centre"):
        gym.make("SimpleCar-v0", min_goal_distance=600)
    with pytest.raises(ValueError, match="min_goal_distance"):
        EnvConfig(min_goal_distance=LIMIT)
    with pytest.raises(ValueError, match="min_goal_distance"):
        EnvConfig(arena_half_size=300.0, min_goal_distance=283.0)  # √2·200 = 282.8
    assert EnvConfig(min_goal_distance=565.0).min_goal_distance == 565.0


@pytest.mark.slow
@pytest.mark.parametrize("fraction", [0.999, 1.0 - 1e-9])
def test_ten_thousand_resets_finish_near_the_limit_with_feasible_goals(fraction):
    env = SimpleCarEnv(min_goal_distance=LIMIT * fraction)
    h, r = env.config.spawn_half_size, env.config.min_goal_distance
    centre = {"start": [0.0, 0.0, 0.0, 0.0, 0.0]}  # the worst start: only the corners are far
    with deadline(60):  # today's rejection loop needs ~1e6 draws from the centre at 0.999
        for k in range(10_000):
            env.reset(seed=k, options=centre if k % 2 else None)
            (x, y), (gx, gy) = env.state[:2], env.goal
            assert abs(gx) <= h and abs(gy) <= h
            assert math.hypot(gx - x, gy - y) >= r


@pytest.mark.parametrize("config", [{}, {"min_goal_distance": 400.0}], ids=["default", "far"])
def test_episodes_are_exactly_todays_for_thousands_of_seeds(config):
    env = SimpleCarEnv(**config)
    cfg = env.config
    places = np.random.default_rng(0)
    for seed in range(4000):
        env.reset(seed=seed)
        rng = seeding.np_random(seed)[0]  # what reset(seed=seed) seeds
        assert np.array_equal(car_row(env), todays_sample_car(rng, cfg)), seed
        env.reset()  # the next episode continues the generator, as an autoreset does
        assert np.array_equal(car_row(env), todays_sample_car(rng, cfg)), seed
        start = np.array([*places.uniform(-500, 500, 2), 0.5, 0.0, 0.0])  # anywhere in the arena
        env.reset(options={"start": start})  # a given start, a drawn goal
        assert np.array_equal(car_row(env), todays_sample_car(rng, cfg, start=start)), seed


@pytest.mark.parametrize(
    "x, y, r",
    [(100.0, -50.0, 300.0), (0.0, 0.0, 500.0), (450.0, -480.0, 700.0), (0.0, 0.0, 565.0)],
)
def test_the_direct_construction_is_uniform_over_the_feasible_region(x, y, r):
    h, n = 400.0, 4000
    rng = np.random.default_rng(0)
    goals = np.array([starts.goal_beyond(rng, x, y, h, r) for _ in range(n)])
    assert np.all(np.abs(goals) <= h)  # inside the spawn square
    assert np.all(np.hypot(goals[:, 0] - x, goals[:, 1] - y) >= r)  # feasible
    # Counts in a 5×5 grid against the region's area in each cell, estimated on a fine grid
    # (exact by symmetry for the corner slivers of the last case): within 4.5 σ everywhere.
    edges = np.linspace(-h, h, 6)
    fine = np.linspace(-h, h, 2001)[:-1] + h / 2000
    gx, gy = np.meshgrid(fine, fine, indexing="ij")
    outside = np.hypot(gx - x, gy - y) >= r
    area, _, _ = np.histogram2d(gx[outside], gy[outside], bins=[edges, edges])
    counts, _, _ = np.histogram2d(goals[:, 0], goals[:, 1], bins=[edges, edges])
    expected = n * area / area.sum()
    assert np.all(np.abs(counts - expected) <= 4.5 * np.sqrt(expected) + 1.0)


def test_the_direct_construction_takes_starts_outside_the_spawn_square_and_tiny_regions():
    rng = np.random.default_rng(1)
    for x, y, r in [(500.0, 500.0, 1200.0), (-500.0, 0.0, 900.0), (0.0, 0.0, LIMIT * 0.999999)]:
        for _ in range(200):
            gx, gy = starts.goal_beyond(rng, x, y, 400.0, r)
            assert abs(gx) <= 400.0 and abs(gy) <= 400.0 and math.hypot(gx - x, gy - y) >= r


@pytest.mark.parametrize("fraction", [1e-7, 1e-9, 1e-12, 0.0])
def test_goals_near_the_limit_spread_over_all_four_corner_slivers(fraction):
    # From the centre with r = √2·h·(1 − fraction) the region is four slivers at the corners,
    # each a near-right triangle with legs ℓ = h − √(r² − h²) ≈ 2h·fraction along the sides.
    h, r, n = 400.0, LIMIT * (1.0 - fraction), 400
    rng = np.random.default_rng(0)
    goals = np.array([starts.goal_beyond(rng, 0.0, 0.0, h, r) for _ in range(n)])
    assert np.all(np.abs(goals) <= h) and np.all(np.hypot(goals[:, 0], goals[:, 1]) >= r)
    quadrants = (goals[:, 0] > 0) * 2 + (goals[:, 1] > 0)
    assert np.all(np.bincount(quadrants, minlength=4) >= 60)  # 100 expected, 4.6 σ margin
    if fraction == 0.0:  # no area: the corners themselves, uniformly
        assert np.all(np.abs(goals) == h)
        return
    assert not np.any(np.all(np.abs(goals) == h, axis=1))  # never a fallback corner
    # Uniform in a sliver: the distance to the nearer side (x or y), over ℓ, has density
    # 2(1 − s) on [0, 1]: mean 1/3, standard deviation √(1/18).
    leg = h - math.sqrt((r - h) * (r + h))
    for axis in (0, 1):
        s = (h - np.abs(goals[:, axis])) / leg
        assert np.all(s <= 1.0 + 1e-4)
        assert abs(s.mean() - 1.0 / 3.0) <= 4.5 * math.sqrt(1.0 / 18.0 / n)


@pytest.mark.parametrize("theta", [0.1, -math.pi, math.nextafter(math.pi, 0.0), -3.0, 1e-300])
def test_a_given_heading_in_range_is_kept_bit_for_bit(theta):
    env, venv = SimpleCarEnv(), SimpleCarVectorEnv(2)
    start = {"start": [10.0, -20.0, theta, 0.0, 0.0]}
    env.reset(seed=0, options=start)
    venv.reset(seed=0, options=start)
    assert env.state[2] == theta and np.all(venv.states[:, 2] == theta)
    assert starts.wrap_heading(theta) == theta


@pytest.mark.parametrize(
    "theta", [math.pi, math.nextafter(-math.pi, -4.0), 7.0, -7.0, 3 * math.pi, 1e6, -1e6]
)
def test_a_given_heading_out_of_range_is_wrapped_into_minus_pi_to_pi(theta):
    env = SimpleCarEnv()
    env.reset(seed=0, options={"start": [10.0, -20.0, theta, 0.0, 0.0]})
    wrapped = env.state[2]
    assert -math.pi <= wrapped < math.pi  # just below −π used to come out as +π
    assert math.isclose(math.cos(wrapped), math.cos(theta), abs_tol=1e-9)
    assert math.isclose(math.sin(wrapped), math.sin(theta), abs_tol=1e-9)


def test_every_start_in_the_arena_has_a_goal_under_a_valid_config():
    env = SimpleCarEnv(min_goal_distance=LIMIT * (1.0 - 1e-12))
    with deadline(30):
        for x, y in [(0, 0), (500, 500), (-500, 0), (3.5, -2.0)]:
            env.reset(seed=0, options={"start": [x, y, 0, 0, 0]})
            assert math.hypot(*(env.goal - [x, y])) >= env.config.min_goal_distance


def test_a_start_with_no_goal_is_refused_at_reset_changing_nothing():
    # Validation makes this impossible; forced past it, reset still refuses cleanly.
    cfg = EnvConfig()
    object.__setattr__(cfg, "min_goal_distance", 2000.0)
    env = SimpleCarEnv(config=cfg)
    env.reset(seed=1, options={"goal": [0.0, 0.0]})
    before, generator = car_row(env), env.np_random.bit_generator.state
    with deadline(30), pytest.raises(ValueError, match="'start' leaves no goal"):
        env.reset(seed=5, options={"start": [0, 0, 0, 0, 0]})
    assert np.array_equal(car_row(env), before)
    assert env.np_random.bit_generator.state == generator
    venv = SimpleCarVectorEnv(2, config=cfg)
    with deadline(30), pytest.raises(ValueError, match="'start' leaves no goal"):
        venv.reset(seed=5, options={"start": [0, 0, 0, 0, 0]})
