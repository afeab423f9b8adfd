"""Model mismatch in the env: drawn cars, observation noise and action delay."""

import copy
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from helpers import assert_identical

import simplecar_env  # noqa: F401
from simplecar_env import EnvConfig
from simplecar_env.dynamics import V
from simplecar_env.kernel import OBS_NAMES
from simplecar_env.randomize import CAR_FIELDS, FrozenMapping, Randomization
from simplecar_env.tasks import ALL_TASKS

WIDE = {"mass": [0.5, 2.0], "inertia": [0.5, 2.0], "max_force": [0.7, 1.4], "max_torque": [0.5, 2]}
NOISE = {"x": 3.0, "y": 3.0, "cos_theta": 0.3, "v": 5.0, "goal_dx_body": 4.0}
EVERYTHING = {"randomize": WIDE, "observation_noise": NOISE, "action_delay": 2}


def test_a_full_force_step_from_rest_gives_v_exactly_f_max_over_m_dt_of_the_drawn_car():
    env = gym.make("SimpleCar-v0", randomize=WIDE).unwrapped
    masses = set()
    for seed in range(20):
        _, info = env.reset(seed=seed)
        car = info["car"]
        assert list(car) == list(CAR_FIELDS)
        env.step(np.array([1.0, 0.0], dtype=np.float32))
        # The note's Euler from v = 0: v = f/m·dt, with the drawn f_max and m.
        assert env.state[V] == car["max_force"] * (1.0 / car["mass"]) * car["dt"]
        masses.add(car["mass"])
    assert len(masses) == 20


def test_draws_are_log_uniform_within_the_ranges_and_deterministic_by_seed():
    env = gym.make("SimpleCar-v0", randomize=WIDE)
    cars = [env.reset(seed=s)[1]["car"] for s in range(2000)]
    again = [env.reset(seed=s)[1]["car"] for s in range(2000)]
    assert cars == again
    nominal = EnvConfig().car
    for name, (lo, hi) in WIDE.items():
        f = np.array([c[name] for c in cars]) / getattr(nominal, name)
        assert lo <= f.min() and f.max() <= hi
        # Log-uniform: log f is uniform, so its median sits at the geometric mean.
        assert abs(np.median(np.log(f)) - (math.log(lo) + math.log(hi)) / 2) < 0.05
    assert len({c["mass"] for c in cars}) == 2000
    for name in ("dt", "max_speed", "max_turn_rate"):  # never drawn
        assert {c[name] for c in cars} == {getattr(nominal, name)}


def test_the_start_and_goal_do_not_depend_on_the_car_and_fixed_cars_draw_nothing():
    plain = gym.make("SimpleCar-v0")
    drawn = gym.make("SimpleCar-v0", randomize=WIDE)
    fixed = gym.make("SimpleCar-v0", randomize={"mass": [2, 2], "inertia": [0.5, 0.5]})
    obs0 = plain.reset(seed=3)[0]
    assert np.array_equal(drawn.reset(seed=3)[0], obs0)
    _, info = fixed.reset(seed=3)
    assert (info["car"]["mass"], info["car"]["inertia"]) == (2.0, 0.5)
    # Fixed factors take nothing from the generator: every later episode is the nominal one's.
    for _ in range(5):
        assert np.array_equal(fixed.reset()[0], plain.reset()[0])
    assert "car" not in plain.reset(seed=0)[1]  # no randomize, no info["car"]


@pytest.mark.parametrize("env_id", ALL_TASKS)
def test_every_task_draws_its_car_and_keeps_its_episodes(env_id):
    plain = gym.make(env_id)
    drawn = gym.make(env_id, randomize=WIDE)
    a, _ = plain.reset(seed=5)
    b, info = drawn.reset(seed=5)
    assert_identical(b, a, "reset obs")
    assert 0.5 * EnvConfig().car.mass <= info["car"]["mass"] <= 2.0 * EnvConfig().car.mass
    # A lighter car goes farther under the same force.
    _, info = drawn.unwrapped.reset(seed=5)
    for env in (plain, drawn):
        env.unwrapped.step(np.array([1.0, 0.0], dtype=np.float32))
    ratio = drawn.unwrapped.state[V] / plain.unwrapped.state[V]
    car = info["car"]
    nominal = EnvConfig().car
    want = (car["max_force"] / car["mass"]) / (nominal.max_force / nominal.mass)
    assert ratio == pytest.approx(want, rel=1e-12)


def test_noise_changes_what_the_policy_sees_and_nothing_else():
    clean = gym.make("SimpleCar-v0", max_episode_steps=1000)
    noisy = gym.make("SimpleCar-v0", observation_noise=NOISE, max_episode_steps=1000)
    space = noisy.observation_space
    names = OBS_NAMES
    rng = np.random.default_rng(0)
    errors = []
    for seed in range(40):
        c_obs, _ = clean.reset(seed=seed)
        n_obs, _ = noisy.reset(seed=seed)
        errors.append(n_obs - c_obs)
        for _ in range(200):
            a = rng.uniform(-1, 1, 2).astype(np.float32)
            c_obs, c_r, c_te, c_tr, c_info = clean.step(a)
            n_obs, n_r, n_te, n_tr, n_info = noisy.step(a)
            assert (n_r, n_te, n_tr) == (c_r, c_te, c_tr) and n_info == c_info
            assert np.array_equal(noisy.unwrapped.state, clean.unwrapped.state)
            assert space.contains(n_obs)
            errors.append(n_obs - c_obs)
            if c_te or c_tr:
                break
    err = np.array(errors)
    for k, name in enumerate(names):
        if name not in NOISE:
            assert not err[:, k].any(), name
            continue
        std = NOISE[name]
        if name == "cos_theta":  # clipped at ±1: smaller, never outside
            assert 0 < err[:, k].std() < std
            continue
        assert abs(err[:, k].mean()) < 4 * std / math.sqrt(len(err)), name
        assert err[:, k].std() == pytest.approx(std, rel=0.05), name
    # The noise of different entries and steps is independent.
    corr = np.corrcoef(err[:, [0, 1, 4, 6]].T)
    assert np.abs(corr - np.eye(4)).max() < 0.05
    # Deterministic by seed, different across seeds.
    first = [noisy.reset(seed=s)[0] for s in (1, 1, 2)]
    assert np.array_equal(first[0], first[1]) and not np.array_equal(first[0], first[2])


def test_a_delay_of_k_steps_applies_each_action_k_steps_later():
    k = 3
    clean = gym.make("SimpleCar-v0").unwrapped
    late = gym.make("SimpleCar-v0", action_delay=k).unwrapped
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (60, 2)).astype(np.float32)
    shifted = np.vstack([np.zeros((k, 2), np.float32), actions[:-k]])
    clean.reset(seed=4)
    late.reset(seed=4)
    for t in range(60):
        c = clean.step(shifted[t])
        g = late.step(actions[t])
        assert_identical(g[:4], c[:4], f"step {t}")
        assert g[4] == c[4]  # info["force"] is the applied force
        assert np.array_equal(late.state, clean.state)
    # A reset empties the queue: the first k steps apply nothing again.
    late.reset(seed=4)
    for _ in range(k):
        late.step(np.array([1.0, 1.0], dtype=np.float32))
        assert late.state[V] == 0.0
    late.step(np.array([0.0, 0.0], dtype=np.float32))
    assert late.state[V] > 0.0
    with pytest.raises(ValueError, match="action must be finite"):
        late.step(np.array([np.nan, 0.0], dtype=np.float32))


def test_bad_mismatch_settings_are_refused_at_construction_naming_them():
    cases = [
        ({"randomize": {"mass": [2, 1]}}, "EnvConfig.randomize.mass must have lo <= hi"),
        ({"randomize": {"mass": [0, 1]}}, r"EnvConfig.randomize.mass\[0\] must be in"),
        ({"randomize": {"mass": 2}}, "must be a pair"),
        ({"randomize": {"weight": [1, 2]}}, r"unknown EnvConfig.randomize key\(s\)"),
        ({"car": {"max_force": 1e6}, "randomize": {"max_force": [1, 2]}}, "exceeds"),
        ({"observation_noise": {"x": -1}}, "observation_noise.x must be in"),
        ({"observation_noise": [1, 2]}, "must be a mapping"),
        ({"action_delay": 1001}, "action_delay must be in"),
        ({"action_delay": 1.5}, "action_delay"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError, match=message):
            gym.make("SimpleCar-v0", **kwargs)
    with pytest.raises(ValueError, match="'speed' is not an observation entry of SimpleCar-v0"):
        gym.make("SimpleCar-v0", observation_noise={"speed": 1.0})
    with pytest.raises(ValueError, match="goals take no noise"):
        gym.make("SimpleCarGoal-v0", observation_noise={"desired_x": 1.0})
    with pytest.raises(ValueError, match="not an observation entry of SimpleCarTour-v0"):
        simplecar_env.vector.SimpleCarTourVectorEnv(2, observation_noise={"ray_0": 1.0})


def test_the_config_stays_frozen_and_round_trips_through_yaml(tmp_path):
    config = EnvConfig(**EVERYTHING)
    assert isinstance(config.observation_noise, FrozenMapping)
    with pytest.raises(TypeError, match="cannot be changed"):
        config.observation_noise["x"] = 0.0
    path = tmp_path / "env.yaml"
    path.write_text(config.to_yaml())
    assert EnvConfig.from_yaml(path) == config
    assert hash(EnvConfig.from_yaml(path)) == hash(config)
    assert pickle.loads(pickle.dumps(config)) == config
    assert config.replace(randomize={"mass": [1, 1]}).randomize == Randomization(
        inertia=(0.5, 2.0), max_force=(0.7, 1.4), max_torque=(0.5, 2.0)
    )


@pytest.mark.parametrize("env_id", list(ALL_TASKS))
def test_checkers_pass_with_everything_on(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for check in (check_env, sb3_check_env):
            check(gym.make(env_id, **EVERYTHING).unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_a_copy_carries_on_with_the_same_car_noise_and_queue(clone):
    env = gym.make("SimpleCar-v0", **EVERYTHING).unwrapped
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    twin = clone(env)
    for _ in range(30):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        assert_identical(twin.step(a), env.step(a))
