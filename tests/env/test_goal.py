"""The goal-conditioned tasks: SimpleCarGoal-v0 and SimpleCarArriveGoal-v0 (issue 12's env part)."""

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from helpers import assert_identical

import simplecar_env
from simplecar_env.goal import ArriveGoalConfig, GoalConfig
from simplecar_env.tasks import GOAL_TASKS

GOAL_IDS = tuple(GOAL_TASKS)  # every goal-conditioned task registered


def _record(env_id, steps, seed=0, **kwargs):
    """(achieved, desired, rewards, terminated, truncated, successes) over random-action steps
    with resets, and the env."""
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows = []
    for _ in range(steps):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        rows.append(_row(obs, reward, terminated, truncated, info))
        if terminated or truncated:
            obs, _ = env.reset()
    return rows, env


def _row(obs, reward, terminated, truncated, info):
    return (obs["achieved_goal"], obs["desired_goal"], reward, terminated, truncated,
            info["is_success"], info)  # fmt: skip


def _drive_to_goal(obs):
    """The note's law (Arrive's tuned gains) on the Box part of the observation: it arrives."""
    from agents.suite import make_controller

    return make_controller("tuned", "SimpleCarArrive-v0").act(obs["observation"])


@pytest.mark.parametrize("env_id", GOAL_IDS)
def test_both_checkers_are_silent(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for mode in (None, "rgb_array", "human"):
            check_env(gym.make(env_id, render_mode=mode).unwrapped)
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)
    env = gym.make(env_id)
    assert isinstance(env.observation_space, gym.spaces.Dict)
    assert list(env.observation_space) == ["achieved_goal", "desired_goal", "observation"]


@pytest.mark.slow
@pytest.mark.parametrize("env_id", GOAL_IDS)
@pytest.mark.parametrize("reward_type", ["sparse", "dense"])
def test_compute_reward_of_recorded_transitions_equals_the_step_rewards(env_id, reward_type):
    rows, env = _record(env_id, 3000, reward_type=reward_type)
    # Successes too: drive some episodes with the law.
    obs, _ = env.reset(seed=1)
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(_drive_to_goal(obs))
        rows.append(_row(obs, reward, terminated, truncated, info))
        if terminated or truncated:
            obs, _ = env.reset()
    achieved = np.stack([r[0] for r in rows])
    desired = np.stack([r[1] for r in rows])
    rewards = np.array([r[2] for r in rows])
    terminated = np.array([r[3] for r in rows])
    successes = np.array([r[5] for r in rows])
    infos = np.array([r[6] for r in rows])
    assert successes.sum() >= 3 and terminated.sum() > successes.sum()  # both kinds of end
    u = env.unwrapped
    got = u.compute_reward(achieved, desired, infos)  # one batch, as SB3's HER buffer calls it
    assert got.shape == rewards.shape and np.array_equal(got, rewards)
    assert np.array_equal(u.compute_terminated(achieved, desired, infos), terminated)
    assert not u.compute_truncated(achieved, desired, infos).any()
    outside = np.array([r[6]["out_of_bounds"] for r in rows])
    assert outside.sum() > 0
    if reward_type == "sparse":
        assert set(np.unique(rewards)) == {-101.0, -1.0, 0.0}  # leaving pays 100 more
        assert np.array_equal(rewards == 0.0, successes)
        assert np.array_equal(rewards == -101.0, outside)
    # Goals as float64 or lists are judged as the float32 ones they round to.
    assert np.array_equal(
        u.compute_reward(achieved.astype(np.float64), desired.tolist(), None), got
    )
    # One goal at a time, and with extra leading axes, the same.
    assert u.compute_reward(achieved[5], desired[5], infos[5]) == rewards[5]
    grid = u.compute_reward(achieved[:12].reshape(3, 4, -1), desired[:12].reshape(3, 4, -1), None)
    assert np.array_equal(grid.ravel(), rewards[:12])


@pytest.mark.parametrize("env_id", GOAL_IDS)
def test_an_achieved_goal_relabelled_as_desired_is_a_success(env_id):
    rows, env = _record(env_id, 200)
    achieved = np.stack([r[0] for r in rows])
    u = env.unwrapped
    assert np.all(u.compute_reward(achieved, achieved, None) == 0.0)
    dense = gym.make(env_id, reward_type="dense").unwrapped
    assert np.all(dense.compute_reward(achieved, achieved, None) == 0.0)
    assert np.all(u.compute_terminated(achieved, achieved, None))


def test_the_goals_are_the_car_and_the_target_in_world_coordinates():
    env = gym.make("SimpleCarArriveGoal-v0")
    obs, _ = env.reset(options={"start": [100.0, -50.0, 0.5, 40.0, 0.0], "goal": [-200.0, 30.0]})
    assert np.array_equal(obs["achieved_goal"], np.float32([100.0, -50.0, 40.0]))
    assert np.array_equal(obs["desired_goal"], np.float32([-200.0, 30.0, 0.0]))
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    state = env.unwrapped.state
    assert np.array_equal(obs["achieved_goal"], state[[0, 1, 3]].astype(np.float32))
    assert np.array_equal(obs["observation"][:2], state[:2].astype(np.float32))
    reach = gym.make("SimpleCarGoal-v0")
    obs, _ = reach.reset(options={"goal": [10.0, 20.0]}, seed=3)
    assert obs["achieved_goal"].shape == (2,) and np.array_equal(obs["desired_goal"], [10, 20])


def test_arrive_success_needs_the_stop_and_the_reach_goal_does_not():
    at_speed = [0.0, 0.0, 0.0, 100.0, 0.0]
    goal = {"start": at_speed, "goal": [5.0, 0.0]}
    arrive = gym.make("SimpleCarArriveGoal-v0")
    arrive.reset(options=goal)
    _, reward, terminated, _, info = arrive.step(np.zeros(2, dtype=np.float32))
    assert reward == -1.0 and not terminated and not info["is_success"]  # too fast
    reach = gym.make("SimpleCarGoal-v0")
    reach.reset(options=goal)
    _, reward, terminated, _, info = reach.step(np.zeros(2, dtype=np.float32))
    assert reward == 0.0 and terminated and info["is_success"]
    assert info["reward_terms"] == {"goal": 0.0}


def test_the_goal_radius_and_the_wall_are_judged_as_step_judges_them():
    env = gym.make("SimpleCarGoal-v0").unwrapped
    at = np.float32([0.0, 0.0])
    edge = np.float32([20.0, 0.0])  # exactly goal_radius away: a success
    past = np.float32([np.nextafter(np.float32(20.0), np.float32(30.0)), 0.0])
    assert env.compute_reward(at, edge, None) == 0.0 and env.compute_terminated(at, edge, None)
    assert env.compute_reward(at, past, None) == -1.0 and not env.compute_terminated(at, past, None)
    # A car half a float32 step past the wall observes x = 500: not out yet, as
    # compute_terminated says; its next step is out, and inside the observation's bounds.
    vmax = 201.0
    car = gym.make("SimpleCarGoal-v0", car={"max_speed": vmax})
    x1 = 500.0 + 2.0**-16
    car.reset(options={"start": [x1 - vmax * 0.05, 0.0, 0.0, vmax, 0.0], "goal": [0.0, 0.0]})
    for want in (False, True):
        obs, reward, terminated, _, info = car.step(np.zeros(2, dtype=np.float32))
        assert car.observation_space.contains(obs) and terminated == want
        u = car.unwrapped
        assert u.compute_terminated(obs["achieved_goal"], obs["desired_goal"], info) == want
        assert u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == reward
    assert info["out_of_bounds"] and reward == -101.0


def test_goal_configs_are_checked():
    with pytest.raises(ValueError, match="reward_type"):
        GoalConfig(reward_type="shaped")
    with pytest.raises(ValueError, match="reward_type"):
        gym.make("SimpleCarGoal-v0", reward_type=1)
    cfg = ArriveGoalConfig(stop_speed=5.0, reward_type="dense")
    assert cfg.dense and cfg.stop_speed == 5.0
    with pytest.raises(ValueError, match="stop_speed"):
        ArriveGoalConfig(stop_speed=-1.0)
    env = gym.make("SimpleCarGoal-v0")
    with pytest.raises(ValueError, match="goal of 2 entries"):
        env.unwrapped.compute_reward(np.zeros(3), np.zeros(3), None)
    # Shaping fields the goals' reward has no use for are refused, not ignored.
    for cls, name in ((GoalConfig, "success_bonus"), (ArriveGoalConfig, "slow_radius")):
        with pytest.raises(ValueError, match=f"{name} has no effect"):
            cls(**{name: 5.0})
    assert GoalConfig().out_of_bounds_penalty == ArriveGoalConfig().out_of_bounds_penalty == 100
    # make_env applies a config's max_episode_steps, as for every task.
    short = simplecar_env.make_env({"max_episode_steps": 7}, task="SimpleCarArriveGoal-v0")
    short.reset(seed=0)
    steps = 0
    while not any(short.step(np.zeros(2, dtype=np.float32))[2:4]):
        steps += 1
    assert steps + 1 == 7


@pytest.mark.parametrize("env_id", GOAL_IDS)
def test_seeds_pickles_and_copies_carry_on_exactly(env_id):
    env = gym.make(env_id)
    assert_identical(env.reset(seed=5), gym.make(env_id).reset(seed=5), "reset")
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 2)).astype(np.float32)
    for act in actions[:10]:
        env.step(act)
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    for act in actions[10:]:
        want = env.step(act)
        for twin in twins:
            assert_identical(twin.step(act), want, "step")


@pytest.mark.parametrize("env_id", GOAL_IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_native_vector_env_equals_sync_and_its_rewards_are_compute_reward(env_id, mode):
    n = 6
    kwargs = {"autoreset_mode": mode}
    native = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec(env_id, n, vectorization_mode="sync", vector_kwargs=kwargs)
    assert_identical(native.reset(seed=3), sync.reset(seed=3), "reset")
    u = native.unwrapped
    rng = np.random.default_rng(1)
    ended = 0
    resetting = np.zeros(n, dtype=bool)  # next-step: these cars return their reset instead
    for _ in range(500):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        got = native.step(act)
        assert_identical(got, sync.step(act), "step")
        obs, rewards, terminated, truncated, info = got
        done = terminated | truncated
        ended += int(done.sum())
        again = u.compute_reward(obs["achieved_goal"], obs["desired_goal"], None)
        if mode is AutoresetMode.NEXT_STEP:
            assert np.array_equal(again[~resetting], rewards[~resetting])
            ends = u.compute_terminated(obs["achieved_goal"], obs["desired_goal"], None)
            assert np.array_equal(ends[~resetting], terminated[~resetting])
            resetting = done
        else:  # a finished car's obs is its new episode's; its last one is in final_obs
            assert np.array_equal(again[~done], rewards[~done])
            for i in np.flatnonzero(done):
                last = info["final_obs"][i]
                assert (
                    u.compute_reward(last["achieved_goal"], last["desired_goal"], None)
                    == (rewards[i])
                )
        assert native.observation_space.contains(obs)
    assert ended > 0


@pytest.mark.parametrize("env_id", GOAL_IDS)
def test_partial_resets_and_disabled_autoreset_return_dicts_as_sync_does(env_id):
    n = 4
    kwargs = {"autoreset_mode": AutoresetMode.DISABLED}
    native = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.make_vec(env_id, n, vectorization_mode="sync", vector_kwargs=kwargs)
    assert_identical(native.reset(seed=0), sync.reset(seed=0), "reset")
    rng = np.random.default_rng(2)
    for _ in range(300):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        got = native.step(act)
        assert_identical(got, sync.step(act), "step")
        done = got[2] | got[3]
        if done.any():
            options = {"reset_mask": done}
            assert_identical(native.reset(options=options), sync.reset(options=options), "reset")
    twin = pickle.loads(pickle.dumps(native.unwrapped))
    act = np.zeros((n, 2), dtype=np.float32)
    assert_identical(twin.step(act), native.unwrapped.step(act), "pickled")


@pytest.mark.slow
def test_sac_with_her_learns_a_few_hundred_steps_on_it():
    """SB3's HerReplayBuffer relabels with compute_reward (a batch, through env_method)."""
    from stable_baselines3 import SAC, HerReplayBuffer

    env = gym.make("SimpleCarGoal-v0", max_episode_steps=100)  # HER samples ended episodes
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=150,
        batch_size=64,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    model.learn(400)
    assert model.num_timesteps == 400 and model.replay_buffer.size() == 400
    rewards = model.replay_buffer.sample(256).rewards.numpy()  # relabelled by compute_reward
    assert set(np.unique(rewards)) == {-1.0, 0.0}  # hindsight goals the car did reach: 0
