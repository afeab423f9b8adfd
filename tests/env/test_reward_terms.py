"""Each reward term is reported under its own name, on every registered task.

A kernel hands :func:`simplecar_env.kernel.finish_row` its terms in the order its schema
declares them (term k is column k), so a term in the wrong place would be summed right and
reported under another term's name. This walks every task of the registry (a new one is
covered the moment it registers) and checks each shared term against its formula, with
weights chosen so that no two terms can stand for each other.
"""

import gymnasium as gym
import numpy as np
import pytest

from simplecar_env.tasks import ALL_TASKS, GOAL_TASKS

WEIGHTS = {
    "progress_weight": 0.03,
    "time_penalty": 0.07,
    "control_weight": 0.011,
    "success_bonus": 13.0,
    "out_of_bounds_penalty": 17.0,
}
SHARED = ("progress", "time", "control", "success", "out_of_bounds")


def shared_terms_of(env_id):
    return [name for name in SHARED if name in ALL_TASKS[env_id].outputs.terms.names]


@pytest.mark.parametrize("env_id", [t for t in ALL_TASKS if t not in GOAL_TASKS])
def test_each_shared_term_is_reported_under_its_name(env_id):
    task = ALL_TASKS[env_id]
    names = shared_terms_of(env_id)
    assert names == list(SHARED)  # every Box task shares the five
    config = task.config_class(**{**task.small_config, **WEIGHTS})
    env = gym.make(env_id, config=config).unwrapped
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    d_prev, left = info["distance"], 0
    for _ in range(1500):
        action = rng.uniform(-1.3, 1.3, 2).astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        terms = info["reward_terms"]
        a_f, a_t = (min(max(float(a), -1.0), 1.0) for a in action)
        assert terms["time"] == -WEIGHTS["time_penalty"]
        assert terms["control"] == -WEIGHTS["control_weight"] * (a_f * a_f + a_t * a_t)
        assert terms["success"] == (WEIGHTS["success_bonus"] if info["is_success"] else 0.0)
        leaving = -WEIGHTS["out_of_bounds_penalty"] if info["out_of_bounds"] else 0.0
        assert terms["out_of_bounds"] == leaving
        if not terms.get("waypoint"):  # a new waypoint is a new target: d_prev is the old one's
            progress = WEIGHTS["progress_weight"] * (d_prev - info["distance"])
            assert terms["progress"] == pytest.approx(progress, rel=1e-9, abs=1e-12)
        assert reward == sum(terms.values())  # the declared sum, in order
        left += bool(info["out_of_bounds"])
        d_prev = info["distance"]
        if terminated or truncated:
            _, info = env.reset()
            d_prev = info["distance"]
    assert left > 0  # the leaving term was seen non-zero, not only its zero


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
