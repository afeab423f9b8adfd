"""The task registry: the one table every tool looks a ``--task`` up in, and how a task joins it.

A task is one module that builds a :class:`~simplecar_env.task.Task`; one call,
:func:`register_task`, then makes it an env: it adds the task to the tables below, generates
its env and vector-env classes (bound in :mod:`simplecar_env.env` and
:mod:`simplecar_env.vector`, the task's spec as the env class's docstring) and registers its
id with Gymnasium. The suite's own tasks are the entries of :data:`SUITE`. Outside the
package, the same line registers a task of one's own::

    from simplecar_env.tasks import register_task
    register_task(my_task_module.TASK)      # then gym.make(TASK.env_id), make_vec, …

:data:`TASKS` is the Box suite (SimpleCar-v0, Arrive, Tour, Obstacles: what ``benchmark``
runs); :data:`GOAL_TASKS` the goal-conditioned tasks (:mod:`simplecar_env.goal`), whose
observation is a ``Dict`` for HER. :func:`task_of` knows both; :data:`GOAL_BASE` names the
Box task each goal task is the goal-conditioned form of: the same car, starts and episodes,
so a policy of the base task drives it from ``obs["observation"]``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from types import ModuleType
from typing import Any, overload

import gymnasium as gym
from gymnasium.vector import VectorEnv

from simplecar_env import arrive, env, goal, goal_envs, obstacles, reach, tour, vector
from simplecar_env.task import Task
from simplecar_env.validate import echo

__all__ = [
    "ALL_TASKS",
    "ENV_ID",
    "GOAL_BASE",
    "GOAL_TASKS",
    "SUITE",
    "TASKS",
    "TASK_IDS",
    "TRAIN_TASK_IDS",
    "base_task",
    "register_task",
    "task_of",
    "unregister_task",
]

# The suite's tasks, in the order every table lists them: a new task is one entry here.
SUITE = (reach.TASK, arrive.TASK, tour.TASK, obstacles.TASK, goal.TASK, goal.ARRIVE_TASK)


class TaskIds(Sequence[str]):
    """The ids of a task table as a tuple-like sequence that is always current: a module that
    imported :data:`TASK_IDS` before a task registered (``from … import TASK_IDS``) sees it
    too. ``tuple(TASK_IDS)`` is a snapshot; it compares equal to a tuple or list of the ids."""

    def __init__(self, table: Mapping[str, Task]) -> None:
        self._table = table

    @overload
    def __getitem__(self, index: int) -> str: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[str, ...]: ...
    def __getitem__(self, index: int | slice) -> str | tuple[str, ...]:
        return tuple(self._table)[index]

    def __len__(self) -> int:
        return len(self._table)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._table))

    def __contains__(self, env_id: object) -> bool:
        try:
            return env_id in self._table
        except TypeError:  # unhashable: no env id, as for a tuple
            return False

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (tuple, list, TaskIds)):
            return tuple(self) == tuple(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # it changes as tasks register

    def __repr__(self) -> str:
        return repr(tuple(self))


ENV_ID = reach.TASK.env_id  # SimpleCar-v0, the default everywhere
ALL_TASKS: dict[str, Task] = {}  # every registered task, Box then goal-conditioned
TASKS: dict[str, Task] = {}  # the Box tasks
GOAL_TASKS: dict[str, Task] = {}  # the goal-conditioned tasks (Dict observations, for HER)
GOAL_BASE: dict[str, str] = {}  # goal task -> the Box task it is the goal form of
TASK_IDS = TaskIds(TASKS)  # the Box tasks' ids, always current
TRAIN_TASK_IDS = TaskIds(ALL_TASKS)  # what train and compare take: every task


def register_task(task: Task) -> Task:
    """Make ``task`` an env: the tables here, its two classes and its Gymnasium id.

    The classes are ``<class_name>Env`` in :mod:`simplecar_env.env` and
    ``<class_name>VectorEnv`` in :mod:`simplecar_env.vector` (:attr:`Task.class_name`): the
    string entry points Gymnasium imports, and what pickles name (a process that unpickles
    one must have registered the task first, as for any third-party env). Each lists
    ``gym.Env`` / ``VectorEnv`` among its direct bases: tools such as skrl's ``wrap_env``
    recognise an env by its class's direct bases only. A goal-conditioned task (a
    ``dict_observation``) gets :class:`~simplecar_env.goal_envs.GoalTaskEnv`'s Dict observations and
    ``compute_reward``. Gymnasium truncates at the config class's ``max_episode_steps``.
    The tables are updated in place, so every name bound to them, :data:`TASK_IDS` and
    :data:`TRAIN_TASK_IDS` included, sees the new task.

    Call it at the bottom of the task's own module, as Gymnasium's ``register`` is called:
    then ``gym.make("my_task:My-v0")`` imports and registers it in any process (a subprocess
    vector env's workers, an unpickling process), and importing the module twice is harmless.
    Returns ``task``; registering the same task again does nothing. ``ValueError`` if another
    task has its id or class names, or Gymnasium has its id from another entry point.
    """
    if ALL_TASKS.get(task.env_id) is task:
        return task
    if task.env_id in ALL_TASKS:
        raise ValueError(f"task {task.env_id!r} is registered already, by another Task")
    names = (f"{task.class_name}Env", f"{task.class_name}VectorEnv")
    for module, name in zip((env, vector), names, strict=True):
        if name in vars(module):
            raise ValueError(f"{module.__name__}.{name} exists already; rename task {task!r}")
    entry_point = f"{env.__name__}:{names[0]}"
    theirs = gym.registry.get(task.env_id)
    if theirs is not None and theirs.entry_point != entry_point:
        raise ValueError(
            f"{task.env_id!r} is registered with Gymnasium already, by {theirs.entry_point!r}"
        )
    goal_conditioned = bool(task.dict_observation)
    env_base = goal_envs.GoalTaskEnv if goal_conditioned else env.TaskEnv
    vector_base = goal_envs.GoalTaskVectorEnv if goal_conditioned else vector.TaskVectorEnv
    vector_doc = f"``num_envs`` independent {task.env_id} episodes, batched (see TaskVectorEnv)."
    _bind(env, names[0], (env_base, gym.Env), task, task.spec, batched=False)
    vector_class = _bind(vector, names[1], (vector_base, VectorEnv), task, vector_doc, batched=True)
    vector.VECTOR_ENVS[task.env_id] = vector_class
    if theirs is None:
        gym.register(
            id=task.env_id,
            entry_point=entry_point,
            vector_entry_point=f"{vector.__name__}:{vector_class.__name__}",
            max_episode_steps=task.config_class().max_episode_steps,
        )
    ALL_TASKS[task.env_id] = task
    (GOAL_TASKS if goal_conditioned else TASKS)[task.env_id] = task
    if goal_conditioned:
        GOAL_BASE[task.env_id] = task.base_env_id or task.env_id
    _derive_tables()
    return task


def unregister_task(env_id: str) -> None:
    """Undo :func:`register_task`: the tables, the two classes and the Gymnasium id."""
    task = task_of(env_id)
    for table in (ALL_TASKS, TASKS, GOAL_TASKS, GOAL_BASE, vector.VECTOR_ENVS):
        table.pop(env_id, None)  # type: ignore[attr-defined]
    delattr(env, f"{task.class_name}Env")
    delattr(vector, f"{task.class_name}VectorEnv")
    gym.registry.pop(env_id, None)
    _derive_tables()


def _bind(
    module: ModuleType, name: str, bases: tuple[type, ...], task: Task, doc: str, batched: bool
) -> Any:
    """A class ``name`` of ``bases`` for ``task``, with ``doc`` and the task's views, bound as
    an attribute of ``module`` so that it imports and pickles by that name."""
    namespace: dict[str, Any] = {"__doc__": doc, "__module__": module.__name__}
    namespace.update(view.as_property(batched) for view in task.views)
    cls = type(name, bases, {**namespace, "__qualname__": name, "task": task})
    setattr(module, name, cls)
    return cls


def _derive_tables() -> None:
    # Box tasks first, then goal-conditioned, each in registration order; in place, so that
    # every name bound to these tables (and TASK_IDS, TRAIN_TASK_IDS over them) stays current.
    ordered = {**TASKS, **GOAL_TASKS}
    ALL_TASKS.clear()
    ALL_TASKS.update(ordered)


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


for _task in SUITE:
    register_task(_task)
