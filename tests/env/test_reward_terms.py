"""Each reward term is reported under its own name, on every registered task (the check is
tests/reward_terms_check.py's): a new task is covered the moment it registers."""

import gymnasium as gym
import numpy as np
import pytest
from reward_terms_check import check_shared_terms

from simplecar_env.tasks import ALL_TASKS, GOAL_TASKS


@pytest.mark.parametrize("env_id", [t for t in ALL_TASKS if t not in GOAL_TASKS])
def test_each_shared_term_is_reported_under_its_name(env_id):
    assert check_shared_terms(env_id)  # the suite's Box tasks all share the five: SHARED


@pytest.mark.parametrize("env_id", list(GOAL_TASKS))
def test_a_goal_task_s_one_term_is_its_compute_reward(env_id):
    env = gym.make(env_id).unwrapped
    assert ALL_TASKS[env_id].outputs.terms.names == ("goal",)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        expected = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        assert info["reward_terms"]["goal"] == reward == float(expected)
        if terminated or truncated:
            env.reset()
