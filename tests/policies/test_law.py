"""The law as the note writes it, and as a policy: its forces, predict, and 1000 seeded episodes."""

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from helpers import at_rest_obs

import simplecar_env  # noqa: F401  (registers SimpleCar-v0)
from agents.evaluate import evaluate
from agents.policies.gains import Gains
from agents.policies.law import ProportionalDampingController, heading_error, wrap_angle
from simplecar_env import CarParams, EnvConfig
from simplecar_env.dynamics import THETA, X, Y

PRESETS = ("critically_damped", "underdamped", "oscillating", "tuned")
GAINS = Gains(k_v1=2.0, k_p=3.0, k_v2=4.0)

ROOT = Path(__file__).resolve().parents[2]


# -- the law ----------------------------------------------------------------------------


@pytest.mark.parametrize("mass, inertia", [(1.0, 1.0), (2.0, 0.5)])
def test_the_notes_control_example_literally(mass, inertia):
    # Note: p_d = (250, 250), p = 0, v = θ = ω = 0 → f = k_v1·353.55·m, τ = k_p·0.79·I.
    cfg = EnvConfig(car=CarParams(mass=mass, inertia=inertia))
    ctrl = ProportionalDampingController(GAINS, cfg)
    f, tau = ctrl.forces(at_rest_obs([250, 250], cfg))
    assert round(f / (mass * GAINS.k_v1), 2) == 353.55
    assert round(tau / (inertia * GAINS.k_p), 2) == 0.79
    assert tau / (inertia * GAINS.k_p) == pytest.approx(math.pi / 4, abs=1e-6)


def test_forces_follow_the_law_term_by_term():
    obs = np.zeros(8)
    obs[4], obs[5], obs[6], obs[7] = 30.0, 0.5, 40.0, 30.0  # v, ω, goal (dx, dy)
    f, tau = ProportionalDampingController(GAINS).forces(obs)
    assert f == pytest.approx(2.0 * (50.0 - 30.0))
    assert tau == pytest.approx(3.0 * math.atan2(30.0, 40.0) - 4.0 * 0.5)


def test_desired_speed_is_uncapped_unless_asked():
    obs = at_rest_obs([400, 0])
    assert ProportionalDampingController(GAINS).forces(obs)[0] == pytest.approx(2.0 * 400)
    capped = ProportionalDampingController(GAINS, cap_desired_speed=True)
    assert capped.forces(obs)[0] == pytest.approx(2.0 * EnvConfig().car.max_speed)


def test_heading_error_equals_the_world_frame_formula():
    env = gym.make("SimpleCar-v0")
    rng = np.random.default_rng(0)
    checked = 0
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        for _ in range(10):
            s, g = env.unwrapped.state, env.unwrapped.goal
            world = wrap_angle(math.atan2(g[1] - s[Y], g[0] - s[X]) - s[THETA])
            # Compared modulo 2π: float32 observations may put ±π on either side.
            assert wrap_angle(heading_error(obs) - world) == pytest.approx(0.0, abs=1e-5)
            checked += 1
            obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2))
            if terminated or truncated:
                break
    assert checked > 100


def test_wrap_angle_is_half_open_at_minus_pi():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(1.5 * math.pi) == pytest.approx(-0.5 * math.pi)
    a = np.linspace(-10, 10, 1001)
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    # Exactly behind (atan2(−0, −1) = −π) counts as +π.
    assert heading_error(np.array([0, 0, 1, 0, 0, 0, -100.0, -0.0])) == pytest.approx(math.pi)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_goal_behind_turns_the_short_way(side):
    # Goal behind the car, slightly to its left (side = +1) or right (−1).
    goal = [-200.0, 10.0 * side]
    ctrl = ProportionalDampingController.from_preset("critically_damped")
    env = gym.make("SimpleCar-v0")
    obs, _ = env.reset(options={"start": [0, 0, 0, 0, 0], "goal": goal})
    error = heading_error(obs)
    assert abs(error) > 3.0 and np.sign(error) == side
    assert np.sign(ctrl.forces(obs)[1]) == side
    thetas = []
    for _ in range(5):
        obs, *_ = env.step(ctrl.predict(obs)[0])
        thetas.append(env.unwrapped.state[THETA])
    assert np.all(np.sign(thetas[1:]) == side)  # turned toward the goal, not the long way
    assert np.all(np.diff(np.abs(thetas)) > 0)


# -- predict ----------------------------------------------------------------------------


def test_predict_batch_and_single_agree():
    ctrl = ProportionalDampingController.from_preset("tuned")
    env = gym.make_vec("SimpleCar-v0", num_envs=16, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=3)
    batch, state = ctrl.predict(obs)
    assert state is None
    assert batch.shape == (16, 2) and batch.dtype == np.float32
    for i in range(16):
        single, state = ctrl.predict(obs[i])
        assert single.shape == (2,) and state is None
        np.testing.assert_array_equal(single, batch[i])
    again, _ = ctrl.predict(obs, state=None, episode_start=np.ones(16, bool), deterministic=False)
    np.testing.assert_array_equal(again, batch)


def test_forces_are_unclipped_and_predict_is_clipped_and_normalised():
    car = EnvConfig().car
    ctrl = ProportionalDampingController.from_preset("critically_damped")
    obs = np.stack([at_rest_obs([400, 300]), at_rest_obs([30, 0.5])])  # far & off; near & ahead
    forces = ctrl.forces(obs)
    action, _ = ctrl.predict(obs)
    assert forces[0, 0] > car.max_force and forces[0, 1] > car.max_torque  # raw law
    np.testing.assert_array_equal(action[0], [1.0, 1.0])
    assert np.all(np.abs(forces[1]) < [car.max_force, car.max_torque])
    np.testing.assert_allclose(action[1], forces[1] / [car.max_force, car.max_torque], rtol=1e-6)
    assert np.all(np.abs(action) <= 1.0)


def test_forces_accept_any_leading_axes_and_refuse_bad_shapes():
    ctrl = ProportionalDampingController(GAINS)
    obs = np.random.default_rng(1).uniform(-100, 100, (3, 4, 8))
    out = ctrl.forces(obs)
    assert out.shape == (3, 4, 2)
    np.testing.assert_allclose(out[2, 1], ctrl.forces(obs[2, 1]))
    for bad in (np.zeros(7), np.zeros((5, 3)), np.float64(1.0)):
        with pytest.raises(ValueError, match=r"observation must have shape \(\.\.\., >= 8\)"):
            ctrl.forces(bad)
    # A task's longer observation starts with these eight entries: the law reads only them.
    longer = np.concatenate([obs, np.ones((3, 4, 3))], axis=-1)
    np.testing.assert_array_equal(ctrl.forces(longer), out)


def test_sb3_evaluate_policy_takes_the_controller():
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: Monitor(gym.make("SimpleCar-v0"))])
    venv.seed(0)
    ctrl = ProportionalDampingController.from_preset("critically_damped")
    mean_reward, _ = evaluate_policy(ctrl, venv, n_eval_episodes=5, deterministic=True)
    assert mean_reward > 5.0  # every episode reaches the goal: +10 bonus, minus a little


def test_controller_reads_the_car_from_its_config():
    obs = at_rest_obs([100, 100])
    base = ProportionalDampingController(GAINS).forces(obs)
    heavy = ProportionalDampingController(GAINS, {"car": {"mass": 3.0, "inertia": 5.0}})
    np.testing.assert_allclose(heavy.forces(obs), base * [3.0, 5.0])
    with pytest.raises(ValueError, match="gains must be a Gains"):
        ProportionalDampingController({"k_v1": 1, "k_p": 1, "k_v2": 1})
    assert "k_p=3" in repr(ProportionalDampingController(GAINS))


# -- the quality bar --------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", ["critically_damped", "tuned"])
def test_quality_bar_1000_seeded_episodes(name):
    result = evaluate(ProportionalDampingController.from_preset(name), 1000, seed=0)
    # The brief's bar is 99 %; both reach 100 %. The time is a regression guard: both measure
    # 2.936 s on these episodes (float64 numba, deterministic); 3.1 s leaves 5 %, far above
    # any rounding drift and well below the next preset (underdamped, 2.98 s, would pass;
    # oscillating, 4.07 s, would not).
    assert result.success_rate >= 0.99
    assert result.mean_time_to_goal < 3.1
