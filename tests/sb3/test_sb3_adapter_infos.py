"""The SB3 adapter's infos hold what DummyVecEnv's hold, ``reward_terms`` included.

Callbacks and wrappers read a VecEnv's infos (a reward-term logger reads ``reward_terms``):
training on :class:`~agents.sb3.vec_env.SimpleCarVecEnv` must hand them what DummyVecEnv over
``gymnasium.make`` envs hands them, key for key, value for value (bits, types, key order),
on ordinary steps, on steps where some envs finish and on steps where every env finishes.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from helpers import assert_identical
from stable_baselines3.common.vec_env import DummyVecEnv

import simplecar_env  # noqa: F401  (registers the envs)
from agents.sb3.vec_env import SimpleCarVecEnv
from simplecar_env.tasks import ALL_TASKS

# A small arena and a big goal, driven mostly ahead: episodes end on different steps, by
# success, by leaving the arena and by the time limit.
MIXED = {"arena_half_size": 200.0, "spawn_margin": 50.0, "goal_radius": 50.0,
         "min_goal_distance": 60.0}  # fmt: skip
LIMIT = 40


def _drive(task, n, config, actions):
    """Step the adapter and DummyVecEnv side by side; assert each step's infos identical.

    Returns (steps where some but not all envs finished, steps where all did)."""
    ours = SimpleCarVecEnv(n, task=task, max_episode_steps=LIMIT, **config)
    ref = DummyVecEnv([lambda: gym.make(task, max_episode_steps=LIMIT, **config) for _ in range(n)])
    ours.seed(5)
    ref.seed(5)
    ours.reset()
    ref.reset()
    some = every = 0
    for step in range(3 * LIMIT):
        a = actions(step)
        *_, dones, got = ours.step(a)
        *_, want_dones, want = ref.step(a)
        assert np.array_equal(dones, want_dones)
        assert len(got) == len(want) == n
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_identical(g, w, f"step {step}: info of env {i}")
        assert all(g.get("reward_terms") for g in got)  # DummyVecEnv's must carry them too
        some += bool(dones.any() and not dones.all())
        every += bool(dones.all())
    return some, every


@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("task", list(ALL_TASKS))
def test_the_adapter_infos_are_dummy_vec_envs_step_for_step(task, n):
    rng = np.random.default_rng(1)

    def mostly_ahead(_):
        return rng.uniform((0.3, -1.0), (1.0, 1.0), (n, 2)).astype(np.float32)

    some, _ = _drive(task, n, MIXED, mostly_ahead)
    if n > 1:
        assert some > 0  # the branch that patches the finished envs' last-step infos in
    # Cars that stand still all time out together: the branch that reads every env's info
    # from the vector env's final_info.
    _, every = _drive(task, n, {}, lambda _: np.zeros((n, 2), dtype=np.float32))
    assert every == 3
