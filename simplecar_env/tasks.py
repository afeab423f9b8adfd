"""The suite's tasks by env id: the one table every tool looks a ``--task`` up in.

:data:`TASKS` is the Box suite (SimpleCar-v0, Arrive, Tour, Obstacles: what ``benchmark``
runs); :data:`GOAL_TASKS` the goal-conditioned tasks (:mod:`simplecar_env.goal`), whose
observation is a ``Dict`` for HER. :func:`task_of` knows both; :data:`GOAL_BASE` names the
Box task each goal task is the goal-conditioned form of: the same car, starts and episodes,
so a policy of the base task drives it from ``obs["observation"]``.
"""

from __future__ import annotations

from simplecar_env import arrive, goal, obstacles, reach, tour
from simplecar_env.task import Task
from simplecar_env.validate import echo

__all__ = [
    "ALL_TASKS",
    "ENV_ID",
    "GOAL_BASE",
    "GOAL_TASKS",
    "TASKS",
    "TASK_IDS",
    "TRAIN_TASK_IDS",
    "base_task",
    "task_of",
]

ENV_ID = reach.TASK.env_id  # SimpleCar-v0, the default everywhere
TASKS: dict[str, Task] = {t.env_id: t for t in (reach.TASK, arrive.TASK, tour.TASK, obstacles.TASK)}
TASK_IDS = tuple(TASKS)
GOAL_TASKS: dict[str, Task] = {t.env_id: t for t in (goal.TASK, goal.ARRIVE_TASK)}
GOAL_BASE = {goal.TASK.env_id: reach.TASK.env_id, goal.ARRIVE_TASK.env_id: arrive.TASK.env_id}
ALL_TASKS: dict[str, Task] = {**TASKS, **GOAL_TASKS}
TRAIN_TASK_IDS = tuple(ALL_TASKS)  # what train and compare take


def task_of(env_id: str) -> Task:
    """The :class:`~simplecar_env.task.Task` of a registered env id; ``ValueError`` otherwise."""
    task = ALL_TASKS.get(env_id) if isinstance(env_id, str) else None
    if task is None:
        raise ValueError(f"task must be one of {list(ALL_TASKS)}, got {echo(env_id)}")
    return task


def base_task(env_id: str) -> str:
    """The Box task ``env_id`` is the goal-conditioned form of; ``env_id`` itself for a Box task."""
    task_of(env_id)
    return GOAL_BASE.get(env_id, env_id)
