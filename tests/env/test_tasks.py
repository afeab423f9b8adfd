"""The task suite: every task keeps every promise SimpleCar-v0 makes, plus its own."""

import copy
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv
from helpers import assert_identical

import simplecar_env
import simplecar_env.env
import simplecar_env.vector
from simplecar_env import obstacles, tour
from simplecar_env.arrive import ArriveConfig
from simplecar_env.obstacles import ObstaclesConfig
from simplecar_env.tasks import (
    ALL_TASKS,
    ENV_ID,
    GOAL_BASE,
    GOAL_TASKS,
    TASK_IDS,
    TRAIN_TASK_IDS,
    task_of,
)
from simplecar_env.tour import TourConfig

MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)


def small(env_id):
    """The task's small arena and short episodes: every way an episode ends happens soon."""
    return dict(task_of(env_id).small_config)


def steer(obs, rng=None, mode=0):
    """The note's law on the first eight entries (m = I = 1): drives to the target and stops.

    ``mode`` 1: random actions, mostly full ahead, instead (they leave the arena and crash);
    2: standing still (episodes run out of time).
    """
    obs = np.atleast_2d(obs).astype(np.float64)
    if mode == 2:
        return np.zeros((len(obs), 2), dtype=np.float32)
    if mode == 1:
        return rng.uniform((0.2, -1.0), (1.0, 1.0), (len(obs), 2)).astype(np.float32)
    dx, dy, v, w = obs[:, 6], obs[:, 7], obs[:, 4], obs[:, 5]
    f = 2.0 * (np.hypot(dx, dy) - v) / 200.0
    tau = (16.0 * np.arctan2(dy, dx) - 8.0 * w) / 40.0
    return np.clip(np.stack([f, tau], axis=1), -1.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("env_id", ALL_TASKS)
def test_every_task_is_registered_with_its_own_classes(env_id):
    task = task_of(env_id)
    env = gym.make(env_id)
    cls = type(env.unwrapped)
    assert cls.task is task and cls is getattr(simplecar_env.env, f"{task.class_name}Env")
    assert gym.Env in cls.__bases__  # skrl recognises an env by its direct bases
    assert env.spec.max_episode_steps == task.config_class().max_episode_steps
    vec = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
    assert type(vec).task is task and VectorEnv in type(vec).__bases__
    assert type(vec) is getattr(simplecar_env.vector, f"{task.class_name}VectorEnv")
    # The spec is the class docstring, with its tables.
    assert cls.__doc__ == task.spec
    for section in ("## Action space", "## Observation space", "## Rewards", "## Info"):
        assert section in cls.__doc__, (env_id, section)


def test_the_tables_list_every_registered_task_once():
    assert ENV_ID == TASK_IDS[0] == "SimpleCar-v0"
    assert TRAIN_TASK_IDS == tuple(ALL_TASKS) == (*TASK_IDS, *GOAL_TASKS)
    assert set(GOAL_BASE) == set(GOAL_TASKS) and set(GOAL_BASE.values()) <= set(TASK_IDS)


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_both_checkers_are_silent(env_id, monkeypatch):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for mode in ("rgb_array", "human"):
            env = gym.make(env_id, render_mode=mode)
            check_env(env.unwrapped, skip_render_check=False)
            env.close()
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_bounds_hold_terms_add_up_and_every_ending_happens(env_id):
    env = gym.make(env_id, max_episode_steps=150, **small(env_id))
    rng = np.random.default_rng(1)
    seen = {"success": 0, "failure": 0, "truncated": 0}
    obs, info = env.reset(seed=0)
    terms = set(task_of(env_id).outputs.terms.names)
    for t in range(6000):
        # The law, noisy at times so that cars also leave the arena or crash.
        noisy = (t // 300) % 3
        obs, reward, terminated, truncated, info = env.step(steer(obs, rng, noisy)[0])
        assert env.observation_space.contains(obs), (t, obs)
        assert set(info["reward_terms"]) == terms
        assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        assert type(reward) is float and type(terminated) is bool
        if terminated or truncated:
            seen["success"] += info["is_success"]
            seen["failure"] += terminated and not info["is_success"]
            seen["truncated"] += truncated
            obs, info = env.reset()
    assert all(seen.values()), seen


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_same_seed_same_episode_and_a_pickle_carries_on(env_id):
    def run(env, seed=None, steps=80):
        out = [env.reset(seed=seed)[0]] if seed is not None else []
        for _ in range(steps):
            out.append(env.step(np.array([0.6, 0.3], dtype=np.float32))[0])
        return np.array(out)

    a, b = gym.make(env_id), gym.make(env_id)
    assert np.array_equal(run(a, 3), run(b, 3))
    assert not np.array_equal(run(a, 3), run(b, 4))
    env = gym.make(env_id).unwrapped
    run(env, 5, 20)
    twin = pickle.loads(pickle.dumps(env))
    clone = copy.deepcopy(env)
    want = run(env)
    assert np.array_equal(run(twin), want) and np.array_equal(run(clone), want)


def _native_and_sync(env_id, n, mode, max_episode_steps):
    kwargs = {"max_episode_steps": max_episode_steps, **small(env_id)}
    native = gym.make_vec(
        env_id, n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )
    sync = gym.make_vec(
        env_id, n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kwargs
    )
    return native, sync


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("env_id", TASK_IDS)
def test_vector_env_is_identical_to_the_sync_vector_env(env_id, mode):
    n = 4
    native, sync = _native_and_sync(env_id, n, mode, 120)
    got, want = native.reset(seed=11), sync.reset(seed=11)
    assert_identical(got, want, "reset")
    rng = np.random.default_rng(2)
    obs = want[0]
    ended = {"success": 0, "failure": 0, "partial": 0}
    for t in range(700):
        actions = steer(obs, rng, (0, 1, 0, 2)[(t // 150) % 4])
        got, want = native.step(actions), sync.step(actions)
        assert_identical(got, want, f"step {t}")
        obs, _, terminated, truncated, info = want
        final = info.get("final_info", info)
        ended["success"] += int(np.sum(final.get("is_success", np.zeros(n, bool))))
        ended["failure"] += int(np.sum(terminated)) - int(
            np.sum(final.get("is_success", np.zeros(n, bool)) & terminated)
        )
        done = terminated | truncated
        if (mode is AutoresetMode.DISABLED and done.any()) or t % 233 == 232:
            mask = done.copy() if done.any() else rng.random(n) < 0.5
            mask[rng.integers(n)] = True
            got = native.reset(seed=int(t), options={"reset_mask": mask.copy()})
            want = sync.reset(seed=int(t), options={"reset_mask": mask.copy()})
            assert_identical(got, want, f"partial reset {t}")
            obs = want[0]
            ended["partial"] += 1
    assert all(ended.values()), ended


@pytest.mark.slow
@pytest.mark.parametrize("env_id", TASK_IDS)
def test_vector_env_copies_pickles_and_the_parallel_kernel(env_id):
    n = 3000  # past PARALLEL_MIN_CARS: the threaded kernel
    env = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point")
    serial = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point")
    serial.unwrapped._transition = task_of(env_id).transition
    obs, _ = env.reset(seed=1)
    serial.reset(seed=1)
    rng = np.random.default_rng(0)
    for t in range(30):
        actions = steer(obs, rng, t % 2)
        if t == 15:
            twin = pickle.loads(pickle.dumps(env))
        got, want = env.step(actions), serial.step(actions)
        assert_identical(got, want, f"step {t}")
        obs = got[0]
        if t >= 15:
            assert_identical(twin.step(actions), got, f"pickled, step {t}")


def test_the_tour_visits_its_waypoints_in_order():
    goals = [[100.0, 0.0], [100.0, 150.0], [-100.0, 150.0], [-100.0, -100.0], [0.0, -200.0]]
    env = gym.make("SimpleCarTour-v0")
    obs, info = env.reset(seed=0, options={"start": [0, 0, 0, 0, 0], "goals": goals})
    assert np.array_equal(env.unwrapped.goals, goals) and info == {
        "distance": 100.0, "is_success": False, "waypoint": 0}  # fmt: skip
    assert np.array_equal(env.unwrapped.goal, goals[0])
    assert obs[tour.OBS_LEFT] == 5 and obs[tour.OBS_NEXT_DX] == pytest.approx(100.0)
    assert obs[tour.OBS_NEXT_DY] == pytest.approx(150.0)
    visited = [0]
    for _ in range(800):
        obs, reward, terminated, truncated, info = env.step(steer(obs)[0])
        assert isinstance(info["waypoint"], int)
        assert np.array_equal(env.unwrapped.goal, goals[info["waypoint"]])
        assert obs[tour.OBS_LEFT] == 5 - info["waypoint"]
        if info["reached_waypoint"] and not terminated:
            assert info["waypoint"] == visited[-1] + 1
            assert info["reward_terms"]["waypoint"] == env.unwrapped.config.waypoint_bonus
            visited.append(info["waypoint"])
        else:
            assert info["reward_terms"]["waypoint"] == 0.0
        if terminated or truncated:
            break
    assert visited == [0, 1, 2, 3, 4] and terminated and info["is_success"]
    assert info["waypoint"] == 4 and info["reward_terms"]["success"] == 10.0


def test_arrive_succeeds_only_slowly_inside_the_goal():
    env = gym.make("SimpleCarArrive-v0")
    zero = np.zeros(2, dtype=np.float32)
    # Through the goal at 100 cm/s: inside the circle, but no success.
    env.reset(options={"start": [-30.0, 0, 0, 100.0, 0], "goal": [0.0, 0.0]})
    for _ in range(6):
        _, _, terminated, _, info = env.step(zero)
        assert not terminated and not info["is_success"]
    # Inside it at 5 cm/s: success on the first step.
    env.reset(options={"start": [-15.0, 0, 0, 5.0, 0], "goal": [0.0, 0.0]})
    _, reward, terminated, _, info = env.step(zero)
    assert terminated and info["is_success"] and info["reward_terms"]["success"] == 10.0
    # The stop term pays for braking near the goal (h falls), not far from it.
    env.reset(options={"start": [-50.0, 0, 0, 100.0, 0], "goal": [0.0, 0.0]})
    _, _, _, _, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
    assert info["reward_terms"]["stop"] > 0.0
    env.reset(options={"start": [-300.0, 0, 0, 100.0, 0], "goal": [0.0, 0.0]})
    _, _, _, _, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
    assert info["reward_terms"]["stop"] == 0.0


def test_rays_read_walls_and_obstacles_exactly():
    env = gym.make("SimpleCarObstacles-v0")
    cfg = env.unwrapped.config
    start = [0.0, 0.0, 0.0, 0.0, 0.0]
    obs, _ = env.reset(options={"start": start, "goal": [-300.0, 0.0], "obstacles": []})
    rays = obs[8:]
    assert len(rays) == cfg.num_rays == 16
    assert np.all(rays == 1.0)  # the walls are 500 cm away, beyond the 300 cm range
    obs, _ = env.reset(
        options={"start": [400.0, 0, 0, 0, 0], "goal": [0.0, 0.0], "obstacles": [[400, 200, 50]]}
    )
    assert obs[8] == np.float32(100.0 / 300.0)  # ahead: the wall at x = 500
    assert obs[8 + 4] == np.float32(150.0 / 300.0)  # 90° left: the obstacle's near edge
    assert obs[8 + 8] == 1.0  # behind: nothing within range
    assert obs[8 + 12] == 1.0  # right: nothing within range either
    assert np.array_equal(env.unwrapped.obstacles[0], [400, 200, 50])
    assert np.all(env.unwrapped.obstacles[1:] == 0.0)


def _reference_rays(row: np.ndarray, cfg: ObstaclesConfig) -> np.ndarray:
    """The rays by brute force in float64: every wall and obstacle against every ray."""
    x, y, th = row[:3]
    L, reach = cfg.arena_half_size, cfg.ray_range
    out = []
    for k in range(cfg.num_rays):
        a = th + 2.0 * math.pi * k / cfg.num_rays
        dx, dy = math.cos(a), math.sin(a)
        best = reach
        for pos, d in ((x, dx), (y, dy)):
            for wall in (-L, L):
                if d != 0.0 and (wall - pos) / d >= 0.0:
                    best = min(best, (wall - pos) / d)
        for ox, oy, r in obstacles.obstacle_rows(row):
            if r <= 0.0:
                continue
            qx, qy = ox - x, oy - y
            b, c2 = qx * dx + qy * dy, qx * qx + qy * qy - r * r
            if c2 < 0.0:
                best = 0.0
            elif b >= 0.0 and b * b >= c2:
                best = min(best, b - math.sqrt(b * b - c2))
        out.append(best / reach)
    return np.array(out)


def test_rays_match_a_brute_force_reference_on_sampled_layouts():
    """The kernel's float32, culled, branch-free rays against float64 brute force."""
    env = gym.make("SimpleCarObstacles-v0")
    cfg = env.unwrapped.config
    rng = np.random.default_rng(7)
    worst = 0.0
    for seed in range(150):
        obs, _ = env.reset(seed=seed)
        for _ in range(int(rng.integers(0, 40))):
            obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            if terminated or truncated:
                break
        row = env.unwrapped._cars[0]
        if np.all(np.abs(row[:2]) <= cfg.arena_half_size):
            worst = max(worst, float(np.max(np.abs(obs[8:] - _reference_rays(row, cfg)))))
    # A regression guard from a measurement: these 150 episodes' worst is 3.1e-6 (float32
    # rounding of readings in [0, 1] is ~6e-8 each, and the culled, branch-free kernel sums a
    # few). 2e-5 leaves 6x for numba or numpy drift. A ray within ~1e-4 cm of grazing an
    # obstacle can differ more (up to ~3e-4 over 3.2M sampled rays); none of these do.
    assert worst < 2e-5, worst


def test_a_ray_along_a_wall_the_car_sits_on_reads_the_wall_ahead():
    env = gym.make("SimpleCarObstacles-v0")
    L = env.unwrapped.config.arena_half_size
    cases = (  # start, ray, reading: a ray along a wall reads the wall it runs into
        ([400.0, L, 0.0, 0, 0], 0, 100.0 / 300.0),
        ([400.0, -L, 0.0, 0, 0], 0, 100.0 / 300.0),
        ([L, L, 0.0, 0, 0], 0, 0.0),  # into the corner
        # Heading π/2 is not exactly +y (cos is 6e-17): along x = −L the ray points inward.
        ([-L, 400.0, math.pi / 2, 0, 0], 0, 100.0 / 300.0),
    )
    for start, ray, want in cases:
        for obs in (
            env.reset(options={"start": start, "goal": [0.0, 0.0], "obstacles": []})[0],
            env.step(np.zeros(2, dtype=np.float32))[0],  # the step's kernel, too
        ):
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs), start
            assert obs[8 + ray] == pytest.approx(want, abs=1e-6), (start, ray)


def test_a_reset_takes_one_draw_of_the_generator():
    """The layout comes from a stream seeded by one 64-bit draw: the env's generator moves on
    by exactly one, whatever the layout, and a vector env's car matches its single env."""
    env = gym.make("SimpleCarObstacles-v0").unwrapped
    for seed in range(20):
        env.reset(seed=seed)
        reference = np.random.default_rng(seed)
        reference.bit_generator.random_raw()
        assert env.np_random.bit_generator.state == reference.bit_generator.state
    rngs = [np.random.default_rng(s) for s in range(30)]
    batch = obstacles.sample_rows(rngs, env.config, obstacles.parse_options(None, env.config))
    for s in range(30):
        one = obstacles.sample(np.random.default_rng(s), env.config, (None, None, None))
        assert np.array_equal(batch[s], one)


def test_touching_an_obstacle_terminates_with_the_penalty():
    env = gym.make("SimpleCarObstacles-v0")
    layout = {"start": [0.0, 0, 0, 100.0, 0], "goal": [-300.0, 0.0], "obstacles": [[80, 0, 30]]}
    env.reset(options=layout)
    for _ in range(40):
        _, reward, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
        if terminated:
            break
    # The car's edge (15 cm) meets the obstacle's (x = 50) once its centre passes x = 35.
    assert terminated and info["collision"] and not info["is_success"]
    assert env.unwrapped.state[0] > 35.0 and env.unwrapped.state[0] - 5.0 <= 35.0
    assert info["reward_terms"]["collision"] == -10.0
    with pytest.raises(ValueError, match="touches one of the given obstacles"):
        env.reset(options={"start": [70.0, 0, 0, 0, 0], "obstacles": [[80, 0, 30]]})


def test_sampled_layouts_keep_a_free_path_and_usually_block_the_straight_line():
    cfg = ObstaclesConfig()
    env = gym.make("SimpleCarObstacles-v0").unwrapped
    blocked = placed = 0
    episodes = 500
    for seed in range(episodes):
        env.reset(seed=seed)
        row = env._cars[0]
        obs_ = obstacles.obstacle_rows(row)
        real = obs_[obs_[:, 2] > 0]
        placed += len(real)
        gap = 2 * cfg.car_radius + cfg.clearance
        # Pairwise and from the walls: more than the car's diameter plus the clearance.
        for i in range(len(real)):
            for j in range(i):
                d = math.hypot(*(real[i, :2] - real[j, :2]))
                assert d - real[i, 2] - real[j, 2] > gap
            assert cfg.arena_half_size - np.max(np.abs(real[i, :2])) - real[i, 2] > gap
        for point in (row[:2], row[5:7]):
            d = np.hypot(*(real[:, :2] - point).T)
            assert np.all(d > real[:, 2] + cfg.car_radius + cfg.clearance)
        blocked += obstacles.straight_line_blocked(row, cfg.car_radius)
    assert placed / episodes > 7.9  # nearly every obstacle finds a place
    assert blocked / episodes > 0.95, blocked / episodes  # measured: every one of them


def test_task_configs_and_options_are_checked():
    with pytest.raises(ValueError, match="num_waypoints"):
        TourConfig(num_waypoints=0)
    with pytest.raises(ValueError, match="obstacle_radius_max"):
        ObstaclesConfig(obstacle_radius_min=50.0, obstacle_radius_max=40.0)
    with pytest.raises(ValueError, match="stop_speed"):
        ArriveConfig(stop_speed=0.0)
    with pytest.raises(ValueError, match="unknown ArriveConfig key"):
        gym.make("SimpleCarArrive-v0", num_waypoints=3)
    env = gym.make("SimpleCarTour-v0")
    with pytest.raises(ValueError, match=r"'goals' must have shape \(5, 2\)"):
        env.reset(options={"goals": [[0, 0]]})
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['goal'\]"):
        env.reset(options={"goal": [0, 0]})
    env = gym.make("SimpleCarObstacles-v0")
    with pytest.raises(ValueError, match="has 9 rows; num_obstacles is 8"):
        env.reset(options={"obstacles": [[0, 0, 10]] * 9})
    with pytest.raises(ValueError, match="radii >= 0"):
        env.reset(options={"obstacles": [[0, 0, -1]]})
    # A YAML file sets the keys it holds; a SimpleCar-v0 config object what it changed.
    assert simplecar_env.make_env("configs/env.yaml", task="SimpleCarTour-v0").unwrapped.config == (
        TourConfig.from_dict(simplecar_env.EnvConfig.from_yaml("configs/env.yaml").to_dict())
    )
    mine = simplecar_env.make_env(
        simplecar_env.EnvConfig(goal_radius=30.0), task="SimpleCarTour-v0"
    )
    assert mine.unwrapped.config == TourConfig(goal_radius=30.0)  # 800 steps, the tour's own
    assert mine.spec.max_episode_steps == 800
    for bad in ([["0", "0", "40"]], [[]], np.zeros((0, 5)), [[0, 0]]):
        with pytest.raises(ValueError, match="rows of"):
            env.reset(options={"obstacles": bad})
    with pytest.raises(ValueError, match="'start' must be an array of numbers"):
        env.reset(options={"start": ["0", "0", "0", "0", "0"]})
    # A one-waypoint tour is a reach: its Box holds, the next waypoint is the goal, one left.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        one = gym.make("SimpleCarTour-v0", num_waypoints=1)
        obs, _ = one.reset(seed=0)
    assert one.unwrapped.config == TourConfig(num_waypoints=1)
    assert one.observation_space.contains(obs) and one.observation_space.high[10] == 1.0
    assert np.array_equal(obs[6:8], obs[8:10]) and obs[10] == 1.0


@pytest.mark.parametrize("vector", [False, True])
def test_a_refused_reset_changes_nothing_not_even_the_generators(vector):
    """Given obstacles can leave a car no clear start; that reset is refused, and undone."""
    from helpers import assert_identical

    crowded = {"start": [490.0, 490.0, 0, 0, 0], "obstacles": [[0.0, 0.0, 560.0]]}
    if vector:
        env = gym.make_vec("SimpleCarObstacles-v0", 3, vectorization_mode="vector_entry_point")
        twin = gym.make_vec("SimpleCarObstacles-v0", 3, vectorization_mode="vector_entry_point")
        actions = np.full((3, 2), 0.5, dtype=np.float32)
    else:
        env, twin = gym.make("SimpleCarObstacles-v0"), gym.make("SimpleCarObstacles-v0")
        actions = np.array([0.5, 0.5], dtype=np.float32)
    env.reset(seed=1)
    twin.reset(seed=1)
    env.step(actions)
    twin.step(actions)
    for seed in (None, 99):
        with pytest.raises(ValueError, match="leaves no clear start and goal"):
            env.reset(seed=seed, options=crowded)
    # The refused resets left no trace: the next steps and resets are the twin's.
    for _ in range(3):
        assert_identical(env.step(actions), twin.step(actions))
    assert_identical(env.reset(), twin.reset())


def test_rays_from_outside_the_arena_read_the_wall_they_cross():
    env = gym.make("SimpleCarObstacles-v0")
    env.reset(options={"start": [499.0, 0, 0, 200.0, 0], "goal": [0.0, 0.0], "obstacles": []})
    obs, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and info["out_of_bounds"] and env.unwrapped.state[0] == pytest.approx(509.0)
    assert obs[8] == 1.0  # ahead, away from the arena: no wall in reach
    assert obs[8 + 8] == np.float32(9.0 / 300.0)  # behind: the wall at x = 500, 9 cm back


@pytest.mark.parametrize("env_id", TASK_IDS)
def test_frames_draw_the_task_scene(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (512, 512, 3) and frame.dtype == np.uint8
    plain = gym.make("SimpleCar-v0", render_mode="rgb_array")
    plain.reset(seed=0)
    u = env.unwrapped
    if not u.task.scene(u._cars[0], u.config):  # the same start and goal as SimpleCar-v0's
        assert np.array_equal(frame, plain.render())
    else:  # the waypoints or the obstacles are drawn
        assert not np.array_equal(frame, plain.render())
    vec = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and np.array_equal(frames[0], frame)
    for _ in range(10):  # and the car moves on the picture
        env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not np.array_equal(env.render(), frame)
