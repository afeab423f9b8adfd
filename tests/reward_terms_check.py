"""The check that each shared reward term is reported under its own name, for any task.

A kernel hands :func:`simplecar_env.kernel.finish_row` its terms in the order its schema
declares them (term k is column k), so a term in the wrong place would be summed right and
reported under another term's name. :func:`check_shared_terms` drives a task with weights
chosen so that no two terms can stand for each other and checks every shared term its schema
declares against its formula (tests/env/test_reward_terms.py runs it on every registered task,
tests/env/test_register.py on a task of one's own).
"""

import gymnasium as gym
import numpy as np
import pytest

from simplecar_env.tasks import task_of

WEIGHTS = {
    "progress_weight": 0.03,
    "time_penalty": 0.07,
    "control_weight": 0.011,
    "success_bonus": 13.0,
    "out_of_bounds_penalty": 17.0,
}
SHARED = ("progress", "time", "control", "success", "out_of_bounds")


def check_shared_terms(env_id: str, steps: int = 1500) -> list[str]:
    """Drive ``env_id`` at random on its ``small_config``; every step, each shared term it
    declares equals its formula and the reward the terms' sum. Returns the names checked."""
    task = task_of(env_id)
    names = [name for name in SHARED if name in task.outputs.terms.names]
    assert names, f"{env_id} declares none of the shared terms"
    config = task.config_class(**{**task.small_config, **WEIGHTS})
    env = gym.make(env_id, config=config).unwrapped
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    d_prev, left = info["distance"], 0
    for _ in range(steps):
        action = rng.uniform(-1.3, 1.3, 2).astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        terms = info["reward_terms"]
        a_f, a_t = (min(max(float(a), -1.0), 1.0) for a in action)
        expected = {
            "time": -WEIGHTS["time_penalty"],
            "control": -WEIGHTS["control_weight"] * (a_f * a_f + a_t * a_t),
            "success": WEIGHTS["success_bonus"] if info["is_success"] else 0.0,
            "out_of_bounds": -WEIGHTS["out_of_bounds_penalty"] if info["out_of_bounds"] else 0.0,
        }
        for name in names:
            if name in expected:
                assert terms[name] == expected[name], (env_id, name, terms)
        if "progress" in names and not terms.get("waypoint"):  # a new waypoint: a new target
            progress = WEIGHTS["progress_weight"] * (d_prev - info["distance"])
            assert terms["progress"] == pytest.approx(progress, rel=1e-9, abs=1e-12)
        assert reward == sum(terms.values())  # the declared sum, in order
        left += bool(info["out_of_bounds"])
        d_prev = info["distance"]
        if terminated or truncated:
            _, info = env.reset()
            d_prev = info["distance"]
    if "out_of_bounds" in names:
        assert left > 0, env_id  # the leaving term was seen non-zero, not only its zero
    return names
