"""The env and vector env of a goal-conditioned task: the generic ones with the task's ``Dict``
observation and the ``GoalEnv`` methods (:class:`~simplecar_env.goal.GoalConditioned`).

:func:`~simplecar_env.tasks.register_task` derives a task's classes from these when the task has
a ``dict_observation``. The Box tasks' step stays as it is: the conversion lives here only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from simplecar_env.env import TaskEnv
from simplecar_env.goal import GoalConditioned
from simplecar_env.vector import TaskVectorEnv

__all__ = ["GoalTaskEnv", "GoalTaskVectorEnv"]


class GoalTaskEnv(GoalConditioned, TaskEnv):
    """A goal-conditioned task's env: observations as the task's ``Dict`` (views of one fresh
    array per step), and the ``GoalEnv`` methods (:class:`~simplecar_env.goal.GoalConditioned`).
    The Box tasks' step stays as it is: the conversion lives here only."""

    def reset(  # type: ignore[override]
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        return self.task.as_observation(obs), info

    def step(  # type: ignore[override]
        self, action: Any
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = super().step(action)
        return self.task.as_observation(obs), reward, terminated, truncated, info


class GoalTaskVectorEnv(GoalConditioned, TaskVectorEnv):
    """A goal-conditioned task's vector env: observations as the task's batched ``Dict``
    (views of the step's one array; ``info["final_obs"]`` holds a dict per finished car), and
    the ``GoalEnv`` methods, batched (:class:`~simplecar_env.goal.GoalConditioned`)."""

    def reset(  # type: ignore[override]
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        return self.task.as_observation(obs), info

    def step(  # type: ignore[override]
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, rewards, terminated, truncated, info = super().step(actions)
        final = info.get("final_obs")
        if final is not None:
            for i in np.flatnonzero(info["_final_obs"]).tolist():
                final[i] = self.task.as_observation(final[i])
        return self.task.as_observation(obs), rewards, terminated, truncated, info
