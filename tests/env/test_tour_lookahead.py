"""SimpleCarTour-v0's ``lookahead``: k waypoints after the current one in the car's frame."""

import hashlib
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from helpers import (
    assert_checkers_silent,
    assert_identical,
    assert_threaded_kernel_agrees,
    native_and_sync,
)
from helpers import steer as law  # drives to entries 6, 7; with an rng, noisy enough to crash

import simplecar_env  # noqa: F401  (registers the tasks)
from simplecar_env import tour
from simplecar_env.tasks import task_of
from simplecar_env.tour import TourConfig

ENV_ID = "SimpleCarTour-v0"
# The small arena of the per-task tests, four waypoints: with lookahead 3 the pairs run past
# the last waypoint from the second one on, and the law finishes a tour in ~100 steps.
SMALL = {**task_of(ENV_ID).small_config, "num_waypoints": 4}


def rollout(config, seed, steps):
    """Observations, waypoint indices, states and waypoints of a driven run with resets."""
    env = gym.make(ENV_ID, config=config, max_episode_steps=300)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    seen = [(obs, info["waypoint"], env.unwrapped.state, env.unwrapped.goals)]
    ends = 0
    for t in range(steps):
        action = law(obs)[0] if (t // 200) % 2 == 0 else rng.uniform(-1, 1, 2).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        seen.append((obs, info["waypoint"], env.unwrapped.state, env.unwrapped.goals))
        if terminated or truncated:
            ends += info["is_success"]
            obs, info = env.reset()
            seen.append((obs, info["waypoint"], env.unwrapped.state, env.unwrapped.goals))
    return seen, ends


# sha256 of the observations of rollout(TourConfig(), 3, 600) under the kernel before
# lookahead existed (0.5.0's): the default observation has not moved by a bit.
DEFAULT_OBS_SHA = "652635ad497b27b7"


def _digest(seen):
    m = hashlib.sha256()
    for obs, *_ in seen:
        m.update(obs.tobytes())
    return m.hexdigest()[:16]


def test_the_default_observation_is_unchanged():
    config = TourConfig()
    env = gym.make(ENV_ID)
    assert env.observation_space.shape == (11,) and config.lookahead == 1
    names = task_of(ENV_ID).observation(config).names
    assert names[8:] == ("next_dx_body", "next_dy_body", "waypoints_left")
    assert (tour.OBS_NEXT_DX, tour.OBS_NEXT_DY, tour.OBS_LEFT) == (8, 9, 10)
    assert tour.left_index(config) == tour.OBS_LEFT
    seen, _ = rollout(config, 3, 600)
    assert _digest(seen) == DEFAULT_OBS_SHA
    explicit, _ = rollout(TourConfig(lookahead=1), 3, 600)
    for (a, *_), (b, *_) in zip(seen, explicit, strict=True):
        assert a.tobytes() == b.tobytes()


def reference(state, k, goals, lookahead):
    """The observation's waypoint part, by numpy: lookahead (dx, dy) pairs, waypoints left."""
    x, y, th = state[0], state[1], state[2]
    c, s = math.cos(th), math.sin(th)
    last = len(goals) - 1
    out = []
    for n in range(1, lookahead + 1):
        wx, wy = goals[min(k + n, last)]
        dx, dy = wx - x, wy - y
        out += [c * dx + s * dy, -s * dx + c * dy]
    return np.array([*out, last + 1 - k], dtype=np.float32)


def test_lookahead_entries_match_a_numpy_reference_to_the_end_of_the_tour():
    config = TourConfig(**SMALL, lookahead=3)
    seen, successes = rollout(config, 0, 900)
    assert successes >= 2  # tours run to their last waypoint, where every pair repeats it
    short, _ = rollout(TourConfig(**SMALL), 0, 900)
    at_last = 0
    for (obs, k, state, goals), (base, *_) in zip(seen, short, strict=True):
        assert obs.shape == (8 + 2 * 3 + 1,)
        np.testing.assert_allclose(obs[8:], reference(state, k, goals, 3), rtol=1e-6, atol=1e-3)
        # The same arithmetic as lookahead 1 for what both show: equal to the bit.
        assert obs[:10].tobytes() == base[:10].tobytes() and obs[-1] == base[-1]
        pairs = obs[8:14].reshape(3, 2)
        repeats = pairs[max(len(goals) - 1 - k, 1) - 1 :]
        assert (repeats == repeats[-1]).all()  # past the last: the last, to the bit
        if k == len(goals) - 1:
            at_last += 1
            assert np.array_equal(pairs[0], obs[6:8])  # at the last, every pair is the target
    assert at_last > 10


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED])
def test_the_vector_env_equals_single_envs_with_lookahead(mode):
    n, config = 4, TourConfig(**SMALL, lookahead=3)
    kwargs = {"config": config, "max_episode_steps": 120}
    native, sync = native_and_sync(ENV_ID, n, mode, **kwargs)
    got, want = native.reset(seed=7), sync.reset(seed=7)
    assert_identical(got, want, "reset")
    assert want[0].shape == (n, 15)
    rng, obs = np.random.default_rng(1), want[0]
    for t in range(400):
        actions = law(obs) if (t // 100) % 2 == 0 else rng.uniform(-1, 1, (n, 2)).astype("f4")
        got, want = native.step(actions), sync.step(actions)
        assert_identical(got, want, f"step {t}")
        obs, _, terminated, truncated, _ = want
        if mode is AutoresetMode.DISABLED and (terminated | truncated).any():
            mask = terminated | truncated
            got = native.reset(options={"reset_mask": mask.copy()})
            want = sync.reset(options={"reset_mask": mask.copy()})
            assert_identical(got, want, f"reset {t}")
            obs = want[0]


def test_the_threaded_kernel_agrees_with_lookahead():
    assert_threaded_kernel_agrees(ENV_ID, TourConfig(**SMALL, lookahead=5), 16, 150, law)


def test_both_checkers_are_silent_with_lookahead(monkeypatch):
    assert_checkers_silent(ENV_ID, TourConfig(lookahead=3), monkeypatch)


def test_the_bounds_hold_on_every_step():
    config = TourConfig(**SMALL, lookahead=3)
    env = gym.make(ENV_ID, config=config)
    low, high = env.observation_space.low, env.observation_space.high
    assert np.array_equal(low[8:14], -high[8:14]) and (high[8:14] == high[6]).all()
    assert (low[14], high[14]) == (0.0, SMALL["num_waypoints"])
    seen, _ = rollout(config, 1, 900)
    for obs, *_ in seen:
        assert env.observation_space.contains(obs)


def test_the_mirror_negates_every_pair():
    perm, signs = task_of(ENV_ID).mirror(TourConfig(lookahead=3))
    assert np.array_equal(perm, np.arange(15))
    want = np.ones(15, dtype=np.float32)
    want[[2, 3, 4, 6, 7, *range(8, 14)]] = -1.0
    assert np.array_equal(signs, want)
    perm, signs = task_of(ENV_ID).mirror(TourConfig())
    assert signs.tolist() == [1, 1, -1, -1, -1, 1, -1, -1, -1, -1, 1]


def test_field_names_and_the_setting_declaration():
    names = task_of(ENV_ID).observation(TourConfig(lookahead=3)).names
    assert names[8:] == (
        "next_dx_body", "next_dy_body", "next2_dx_body", "next2_dy_body",
        "next3_dx_body", "next3_dy_body", "waypoints_left",
    )  # fmt: skip
    assert "``lookahead``" in tour.SPEC and "| ``lookahead``" in tour.SPEC  # the limits table
    TourConfig(lookahead=tour.MAX_LOOKAHEAD)  # past the tour's end: the last, repeated


@pytest.mark.parametrize("bad", [0, -1, tour.MAX_LOOKAHEAD + 1, 1.5, "2", True, None])
def test_a_bad_lookahead_is_refused_naming_it(bad):
    with pytest.raises(ValueError, match="lookahead"):
        TourConfig(lookahead=bad)
    with pytest.raises(ValueError, match="lookahead"):
        gym.make(ENV_ID, config={"lookahead": bad})


def test_obs_scale_of_the_tour_recipe_keeps_waypoints_left_at_any_lookahead():
    pytest.importorskip("stable_baselines3")
    from agents.sb3.config import TrainConfig

    base = {"task": ENV_ID, "policy": {"obs_scale": [250.0] * 2 + [1.0] * 2 + [200.0, 4.0]
                                       + [250.0] * 4 + [5.0]}}  # fmt: skip
    assert TrainConfig.from_dict(base).obs_divisors()[8:] == [250.0, 250.0, 5.0]
    divisors = TrainConfig.from_dict({**base, "env": {"lookahead": 3}}).obs_divisors()
    bound = float(np.float32(TourConfig().goal_offset_bound))
    assert divisors[8:] == [250.0, 250.0, bound, bound, bound, bound, 5.0]
