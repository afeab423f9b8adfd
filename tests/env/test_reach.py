"""SimpleCar-v0's own behaviour (simplecar_env/reach.py): its registration, determinism, rewards,
reset options, actions, config and starts.

What every task promises, SimpleCar-v0 included (both checkers silent, bounds, terms that add
up, seeds, pickles, the vector env), is tests/env/test_tasks.py's, walked over the registry;
this file keeps only what is SimpleCar-v0's or asserts more than that walk does.
"""

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import simplecar_env
from simplecar_env import EnvConfig, SimpleCarEnv
from simplecar_env.reach import REWARD_TERMS


def make(**kwargs):
    return gym.make("SimpleCar-v0", **kwargs)


def test_registration_both_ways():
    assert isinstance(gym.make("SimpleCar-v0").unwrapped, SimpleCarEnv)
    env = gym.make("simplecar_env:SimpleCar-v0")
    assert isinstance(env.unwrapped, SimpleCarEnv)
    assert env.spec.max_episode_steps == EnvConfig().max_episode_steps


def test_gymnasium_check_env_has_no_warnings_without_a_render_mode():
    # test_tasks.py checks both checkers with each render mode; this is the env without one.
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(make(render_mode=None).unwrapped, skip_render_check=False)
    assert [str(w.message) for w in caught] == []


def rollout(env, seed, steps=200, action_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(np.append(obs, [reward, term, trunc]))
        if term or trunc:
            obs, _ = env.reset()
    return out


def test_same_seed_same_trajectory_other_seed_other():
    a = rollout(make(), seed=42)
    b = rollout(make(), seed=42)
    c = rollout(make(), seed=43)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=False))
    assert not np.array_equal(a[0], c[0])


def test_pickle_round_trip_mid_episode_reproduces_the_rest():
    env = make()
    env.reset(seed=7)
    rng = np.random.default_rng(3)
    for _ in range(50):
        env.step(rng.uniform(-1, 1, 2))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(150):
        a = rng.uniform(-1, 1, 2)
        r1, r2 = env.step(a), clone.step(a)
        assert np.array_equal(r1[0], r2[0]) and r1[1:4] == r2[1:4]
        if r1[2] or r1[3]:
            o1, _ = env.reset()
            o2, _ = clone.reset()  # the RNG travelled too
            assert np.array_equal(o1, o2)


@pytest.mark.slow
def test_100k_random_steps_stay_finite_and_inside_the_space():
    env = make()
    space = env.observation_space
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    # Wider than [-1, 1] so clipping is exercised too.
    actions = rng.uniform(-1.5, 1.5, (100_000, 2)).astype(np.float32)
    observations = np.empty((100_000, 8), dtype=np.float32)
    ends = 0
    for i, a in enumerate(actions):
        obs, _, term, trunc, _ = env.step(a)
        observations[i] = obs
        if term or trunc:
            ends += 1
            env.reset()
    assert np.isfinite(observations).all()
    assert (observations >= space.low).all() and (observations <= space.high).all()
    assert ends > 100  # resets really happened


def test_observation_bounds_are_tight_enough_to_be_reached():
    # Full throttle straight at a wall: the step that leaves the arena is the worst case.
    env = make()
    cfg = env.unwrapped.config
    obs, _ = env.reset(options={"start": [cfg.arena_half_size - 1, 0, 0, cfg.car.max_speed, 0]})
    obs, _, term, _, info = env.step(np.array([1.0, 0.0]))
    assert term and info["out_of_bounds"] and not info["is_success"]
    assert obs[0] > cfg.arena_half_size
    assert env.observation_space.contains(obs)
    assert info["reward_terms"]["out_of_bounds"] == -cfg.out_of_bounds_penalty


def test_reward_is_the_sum_of_its_terms():
    env = make()
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(300):
        _, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        assert set(info["reward_terms"]) == set(REWARD_TERMS)
        assert math.isclose(reward, sum(info["reward_terms"].values()), abs_tol=1e-12)
        assert type(reward) is float and type(term) is bool and type(trunc) is bool
        if term or trunc:
            env.reset()


def test_progress_term_is_potential_based():
    env = make()
    _, info0 = env.reset(seed=2)
    total, d = 0.0, info0["distance"]
    for _ in range(40):
        _, _, term, _, info = env.step(np.array([0.5, 0.2]))
        total += info["reward_terms"]["progress"]
        if term:
            break
    w = env.unwrapped.config.progress_weight
    assert math.isclose(total, w * (d - info["distance"]), rel_tol=1e-9)


def test_reset_options_reproduce_the_note_example_and_reaching_the_goal_succeeds():
    env = make()
    obs, info = env.reset(options={"start": [0, 0, 0, 0, 0], "goal": [250, 250]})
    assert np.allclose(obs, [0, 0, 1, 0, 0, 0, 250, 250])
    assert math.isclose(info["distance"], 353.5533905932738)
    assert info["is_success"] is False
    # Place the car next to the goal, facing it, and drive in.
    env.reset(options={"start": [215, 250, 0, 100, 0], "goal": [250, 250]})
    flags = []
    for _ in range(10):
        _, reward, term, _, info = env.step(np.array([0.0, 0.0]))
        flags.append(info["is_success"])
        if term:
            break
    assert flags == [False, False, True]  # 35 → 30 → 25 → 20 cm
    assert term and info["reward_terms"]["success"] == env.unwrapped.config.success_bonus


def test_is_success_is_false_on_every_step_but_the_last():
    env = make(max_episode_steps=50)
    env.reset(seed=3)
    for _ in range(50):
        _, _, term, trunc, info = env.step(np.array([-0.2, 0.9]))
        assert info["is_success"] is False or term
        if term or trunc:
            break
    assert trunc and not term


def test_info_carries_physical_controls():
    env = make()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5, -2.0]))  # torque clipped to -1
    cfg = env.unwrapped.config
    assert info["force"] == 0.5 * cfg.car.max_force
    assert info["torque"] == -cfg.car.max_torque


@pytest.mark.parametrize(
    "action, match",
    [
        (np.array([np.nan, 0.0]), "finite"),
        (np.array([0.0, np.inf]), "finite"),
        (np.zeros(3), "shape"),
        (np.zeros((1, 2)), "shape"),
        ([0.1], "shape"),
    ],
)
def test_bad_actions_are_refused(action, match):
    env = make()
    env.reset(seed=0)
    before = env.unwrapped.state
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert np.array_equal(env.unwrapped.state, before)  # nothing happened


def test_lists_and_ints_are_accepted_as_actions():
    env = make()
    env.reset(seed=0)
    o1 = env.step([1, 0])[0]
    env.reset(seed=0)
    o2 = env.step(np.array([1.0, 0.0], dtype=np.float32))[0]
    assert np.array_equal(o1, o2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"car": {"mass": -1.0}}, "mass"),
        ({"car": {"dt": 0.0}}, "dt"),
        ({"goal_radus": 3.0}, "goal_radus"),
        ({"car": {"weight": 1.0}}, "weight"),
        ({"screen_size": 500}, "screen_size"),
        ({"spawn_margin": 600.0}, "spawn_margin"),
        ({"goal_radius": float("nan")}, "goal_radius"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
    ],
)
def test_bad_config_is_refused_at_construction(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimpleCarEnv(**kwargs)


def test_config_from_yaml_and_kwargs(tmp_path):
    cfg = EnvConfig.from_yaml("configs/env.yaml")
    assert cfg == EnvConfig()  # the shipped YAML is the defaults, spelled out
    env = SimpleCarEnv(config="configs/env.yaml", goal_radius=30.0, car={"mass": 2.0})
    assert env.config.goal_radius == 30.0 and env.config.car.mass == 2.0
    assert env.config.car.inertia == 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("goal_radius: 10\nbogus: 1\n")
    with pytest.raises(ValueError, match="bogus"):
        EnvConfig.from_yaml(bad)
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        EnvConfig.from_yaml(tmp_path / "missing.yaml")


def test_make_env_applies_the_configs_episode_length():
    env = simplecar_env.make_env(max_episode_steps=7)
    assert env.spec.max_episode_steps == 7
    env.reset(seed=0)
    for _ in range(7):
        *_, trunc, _ = env.step(np.zeros(2))
    assert trunc


@pytest.mark.parametrize(
    "options, match",
    [
        ({"start": [0, 0, 0]}, "start"),
        ({"goal": [0, 0, 0]}, "goal"),
        ({"goal": [float("nan"), 0]}, "goal"),
        ({"goal": [9999, 0]}, "arena"),
        ({"start": [0, 0, 0, 1e6, 0]}, "max_speed"),
        ({"begin": [0, 0]}, "begin"),
        ({"start": "here"}, "start"),
    ],
)
def test_bad_reset_options_are_refused(options, match):
    with pytest.raises(ValueError, match=match):
        make().reset(options=options)


def test_random_starts_respect_the_spawn_square_and_goal_distance():
    env = make()
    cfg = env.unwrapped.config
    inner = cfg.arena_half_size - cfg.spawn_margin
    for seed in range(200):
        obs, info = env.reset(seed=seed)
        s, g = env.unwrapped.state, env.unwrapped.goal
        assert np.all(np.abs(s[:2]) <= inner) and np.all(np.abs(g) <= inner)
        assert s[3] == 0 and s[4] == 0
        assert info["distance"] >= cfg.min_goal_distance


def test_step_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="reset"):
        SimpleCarEnv().step(np.zeros(2))


def test_render_fps_follows_dt():
    assert SimpleCarEnv().metadata["render_fps"] == 20
    assert SimpleCarEnv(car={"dt": 0.02}).metadata["render_fps"] == 50
