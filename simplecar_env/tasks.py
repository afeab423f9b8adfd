"""The suite's tasks by env id: the one table every tool looks a ``--task`` up in.

The goal-conditioned tasks (:mod:`simplecar_env.goal`) are registered with Gymnasium too, in
:data:`GOAL_TASKS`, but not yet in :data:`TASKS`: the tools (compare, benchmark, train) take
Box observations, and their goal-conditioned support (SAC/TQC + HER) is still to come.
"""

from __future__ import annotations

from simplecar_env import arrive, goal, obstacles, reach, tour
from simplecar_env.task import Task
from simplecar_env.validate import echo

__all__ = ["ENV_ID", "GOAL_TASKS", "TASKS", "TASK_IDS", "task_of"]

ENV_ID = reach.TASK.env_id  # SimpleCar-v0, the default everywhere
TASKS: dict[str, Task] = {t.env_id: t for t in (reach.TASK, arrive.TASK, tour.TASK, obstacles.TASK)}
TASK_IDS = tuple(TASKS)
GOAL_TASKS: dict[str, Task] = {t.env_id: t for t in (goal.TASK, goal.ARRIVE_TASK)}


def task_of(env_id: str) -> Task:
    """The :class:`~simplecar_env.task.Task` of a registered env id; ``ValueError`` otherwise."""
    task = TASKS.get(env_id) if isinstance(env_id, str) else None
    if task is None:
        raise ValueError(f"task must be one of {list(TASK_IDS)}, got {echo(env_id)}")
    return task
