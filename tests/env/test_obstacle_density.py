"""SimpleCarObstacles-v0's ``min_obstacles``: each episode's obstacle count drawn uniform over
[min_obstacles, num_obstacles], the unused slots empty (r = 0) and inert."""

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
from simplecar_env import obstacle_layouts, obstacles
from simplecar_env.obstacles import ObstaclesConfig
from simplecar_env.tasks import task_of

ENV_ID = "SimpleCarObstacles-v0"
SMALL = dict(task_of(ENV_ID).small_config)  # a 300 cm arena, 4 obstacles: episodes end soon


def drawn_count(seed, config):
    """The count a single env's ``reset(seed=seed)`` draws: from the one 64-bit draw of its
    generator (``default_rng(seed)``), as the layouts draw it."""
    raw = np.random.default_rng(seed).bit_generator.random_raw()
    least = obstacle_layouts.least_obstacles(config)
    return int(obstacle_layouts.obstacle_count(np.uint64(raw), least, config.num_obstacles))


def real(obstacle_rows):
    return obstacle_rows[obstacle_rows[:, 2] > 0.0]


# sha256 of the observations and rewards of default_run() under the layouts before
# min_obstacles existed (0.5.0's): the default episodes have not moved by a bit.
DEFAULT_SHA = "741e85a3ea183c1e"


def default_run(config=None):
    env = gym.make(ENV_ID, config=config)
    m = hashlib.sha256()
    rng = np.random.default_rng(0)
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        m.update(obs.tobytes() + env.unwrapped.obstacles.tobytes())
        for _ in range(60):
            obs, reward, terminated, truncated, _ = env.step(law(obs, rng)[0])
            m.update(obs.tobytes() + float(reward).hex().encode())
            if terminated or truncated:
                break
    return m.hexdigest()[:16]


def test_the_default_draws_every_obstacle_as_before():
    config = ObstaclesConfig()
    assert config.min_obstacles is None and obstacle_layouts.least_obstacles(config) == 8
    assert default_run() == DEFAULT_SHA
    # min_obstacles = num_obstacles is the default: no count is drawn.
    assert default_run(ObstaclesConfig(min_obstacles=8)) == DEFAULT_SHA
    assert obstacle_layouts.obstacle_count(np.uint64(12345), 8, 8) == 8


def test_counts_cover_the_range_uniformly():
    config = ObstaclesConfig(min_obstacles=2)  # counts 2 … 8
    seeds = range(3500)
    rngs = [np.random.default_rng(s) for s in seeds]
    rows = obstacles.sample_rows(rngs, config, obstacles.parse_options(None, config))
    drawn = np.array([drawn_count(s, config) for s in seeds])
    placed = np.array([len(real(obstacles.obstacle_rows(row))) for row in rows])
    values, counts = np.unique(drawn, return_counts=True)
    assert values.tolist() == list(range(2, 9))
    expected = len(seeds) / 7
    chi2 = float(np.sum((counts - expected) ** 2 / expected))
    assert chi2 < 22.46, counts  # χ²(6) at p = 0.001
    # Each count is what the episode holds (an obstacle with no place is left out, rarely).
    assert np.all(placed <= drawn) and np.mean(placed == drawn) > 0.99
    values, counts = np.unique(placed, return_counts=True)
    assert values.tolist() == list(range(2, 9)) and counts.min() > 0.8 * expected
    # A single env draws the same counts as the vector env's sampler.
    env = gym.make(ENV_ID, config=config).unwrapped
    for s in range(0, 3500, 250):
        env.reset(seed=s)
        assert np.array_equal(env._cars[0], rows[s])
    # The whole range, down to none.
    zero = ObstaclesConfig(min_obstacles=0, num_obstacles=3)
    assert {drawn_count(s, zero) for s in range(200)} == {0, 1, 2, 3}


def test_an_episode_of_count_c_is_the_episode_of_num_obstacles_c():
    """By construction: the count has its own stream, the rest is drawn as with M."""
    config = ObstaclesConfig(**SMALL, min_obstacles=0)
    env = gym.make(ENV_ID, config=config)
    twins = {c: gym.make(ENV_ID, config={**SMALL, "num_obstacles": c}) for c in range(5)}
    rng = np.random.default_rng(3)
    collisions = seen = 0
    for seed in range(60):
        c = drawn_count(seed, config)
        got, want = env.reset(seed=seed), twins[c].reset(seed=seed)
        assert_identical(got, want, f"reset {seed}")
        mine, theirs = env.unwrapped.obstacles, twins[c].unwrapped.obstacles
        assert np.array_equal(mine[:c], theirs) and np.all(mine[c:] == 0.0)
        assert env.observation_space == twins[c].observation_space
        seen |= 1 << c
        obs = got[0]
        for t in range(200):
            action = law(obs, rng)[0]
            got, want = env.step(action), twins[c].step(action)
            assert_identical(got, want, f"seed {seed} step {t}")
            obs, _, terminated, truncated, info = got
            if terminated or truncated:
                collisions += info["collision"]
                break
    assert seen == 0b11111 and collisions >= 5  # every count; crashes into real obstacles


def test_an_empty_slot_is_never_seen_by_a_ray_or_the_collision_test():
    env = gym.make(ENV_ID, config=ObstaclesConfig(min_obstacles=0))
    # An empty slot (r = 0) right where the car is, and ahead of it.
    layout = {"start": [0.0, 0, 0, 100.0, 0], "goal": [-300.0, 0.0],
              "obstacles": [[0.0, 0.0, 0.0], [60.0, 0.0, 0.0]]}  # fmt: skip
    obs, _ = env.reset(options=layout)
    assert np.all(obs[8:] == 1.0)  # nothing within 300 cm: the walls are 500 cm away
    for _ in range(10):
        obs, _, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated and not info["collision"] and np.all(obs[8:] == 1.0)


def test_given_obstacles_take_any_count_whatever_min_obstacles():
    env = gym.make(ENV_ID, config=ObstaclesConfig(min_obstacles=6))
    for given in ([], [[300.0, 300.0, 40.0]]):
        env.reset(seed=0, options={"obstacles": given})
        held = env.unwrapped.obstacles
        assert held.shape == (8, 3) and len(real(held)) == len(given)
    with pytest.raises(ValueError, match="has 9 rows; num_obstacles is 8"):
        env.reset(options={"obstacles": [[0, 0, 10]] * 9})


def test_sampled_layouts_keep_a_free_path_at_every_count():
    config = ObstaclesConfig(min_obstacles=0)
    env = gym.make(ENV_ID, config=config).unwrapped
    gap = config.wall_gap
    for seed in range(300):
        env.reset(seed=seed)
        row = env._cars[0]
        held = obstacles.obstacle_rows(row)
        mine = real(held)
        assert np.all(held[len(mine) :] == 0.0)  # the real ones first, then empty slots
        for i in range(len(mine)):
            for j in range(i):
                d = math.hypot(*(mine[i, :2] - mine[j, :2]))
                assert d - mine[i, 2] - mine[j, 2] > gap
            assert config.arena_half_size - np.max(np.abs(mine[i, :2])) - mine[i, 2] > gap
        for point in (row[:2], row[5:7]):
            d = np.hypot(*(mine[:, :2] - point).T)
            assert np.all(d > mine[:, 2] + config.car_radius + config.clearance)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED])
def test_the_vector_env_equals_single_envs_with_min_obstacles(mode):
    n, config = 4, ObstaclesConfig(**SMALL, min_obstacles=1)
    kwargs = {"config": config, "max_episode_steps": 120}
    native, sync = native_and_sync(ENV_ID, n, mode, **kwargs)
    got, want = native.reset(seed=5), sync.reset(seed=5)
    assert_identical(got, want, "reset")
    rng, obs, counts = np.random.default_rng(1), want[0], set()
    for t in range(500):
        actions = law(obs, rng)
        got, want = native.step(actions), sync.step(actions)
        assert_identical(got, want, f"step {t}")
        obs, _, terminated, truncated, _ = want
        counts |= {len(real(rows)) for rows in native.unwrapped.obstacles}
        if mode is AutoresetMode.DISABLED and (terminated | truncated).any():
            mask = terminated | truncated
            got = native.reset(options={"reset_mask": mask.copy()})
            want = sync.reset(options={"reset_mask": mask.copy()})
            assert_identical(got, want, f"reset {t}")
            obs = want[0]
    assert counts == {1, 2, 3, 4}


def test_the_threaded_kernel_and_batched_sampler_agree_with_min_obstacles():
    config = ObstaclesConfig(min_obstacles=0)
    rngs = [np.random.default_rng(s) for s in range(40)]
    batch = obstacles.sample_rows(rngs, config, (None, None, None))
    for s in range(40):
        one = obstacles.sample(np.random.default_rng(s), config, (None, None, None))
        assert np.array_equal(batch[s], one)
    rng = np.random.default_rng(0)
    assert_threaded_kernel_agrees(ENV_ID, config, 64, 80, lambda obs: law(obs, rng))


def test_both_checkers_are_silent_and_frames_draw(monkeypatch):
    config = ObstaclesConfig(min_obstacles=0)
    # a frame of an episode with no obstacle at all, among others
    assert_checkers_silent(ENV_ID, config, monkeypatch, frames=range(40))
    assert any(drawn_count(s, config) == 0 for s in range(40))


class Law:
    """:func:`law` as a policy (SB3's ``predict``)."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return law(obs), state


def test_the_evaluator_records_each_episodes_layout():
    from agents.evaluate import evaluate

    config = ObstaclesConfig(**SMALL, min_obstacles=0)
    result = evaluate(Law(), 12, seed=0, config=config, task=ENV_ID)
    env = gym.make(ENV_ID, config=config)
    assert result.layouts.shape == (12, 3 * config.num_obstacles)
    for k in range(12):
        env.reset(seed=k)
        assert np.array_equal(result.layouts[k], env.unwrapped.obstacles.ravel())
    assert len({int(np.sum(row[2::3] > 0)) for row in result.layouts}) > 1


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"min_obstacles": 9}, r"min_obstacles \(9\) must be <= num_obstacles \(8\)"),
        ({"min_obstacles": 3, "num_obstacles": 2}, r"min_obstacles \(3\) must be <= num_obs"),
        ({"min_obstacles": -1}, r"min_obstacles must be >= 0"),
        ({"min_obstacles": 1.5}, r"min_obstacles must be an int"),
        ({"min_obstacles": "2"}, r"min_obstacles must be an int"),
        ({"min_obstacles": True}, r"min_obstacles must be an int"),
    ],
)
def test_a_bad_min_obstacles_is_refused_naming_it(over, message):
    with pytest.raises(ValueError, match=message):
        ObstaclesConfig(**over)
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, config=over)


def test_the_setting_is_declared_once():
    assert "| ``min_obstacles``" in obstacles.SPEC  # the limits table
    assert ObstaclesConfig(min_obstacles=0, num_obstacles=0).min_obstacles == 0
    assert ObstaclesConfig.from_dict({"min_obstacles": None}) == ObstaclesConfig()
