"""simplecar_env: the 2D "simple car" as a Gymnasium environment, and a suite of tasks.

``import simplecar_env`` registers ``SimpleCar-v0`` (reach a goal point),
``SimpleCarArrive-v0`` (reach it and stop), ``SimpleCarTour-v0`` (visit K goal points in order)
``SimpleCarObstacles-v0`` (reach it past disk obstacles, with range sensing), and the
goal-conditioned ``SimpleCarGoal-v0`` and ``SimpleCarArriveGoal-v0`` (Dict observations and
``compute_reward``, for HER);
``gym.make("simplecar_env:SimpleCar-v0")`` imports and registers them in one go.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from simplecar_env.config import EnvConfig, resolve_config
from simplecar_env.dynamics import CarParams, step
from simplecar_env.env import SimpleCarEnv
from simplecar_env.tasks import ENV_ID, GOAL_TASKS, TASK_IDS, task_of

__all__ = [
    "ENV_ID",
    "TASK_IDS",
    "CarParams",
    "EnvConfig",
    "SimpleCarEnv",
    "make_env",
    "resolve_config",
    "step",
    "task_of",
]
__version__ = "0.3.0"

# The class names of each task's env and vector env, in simplecar_env.env / .vector.
_CLASSES = {
    "SimpleCar-v0": "SimpleCar",
    "SimpleCarArrive-v0": "SimpleCarArrive",
    "SimpleCarTour-v0": "SimpleCarTour",
    "SimpleCarObstacles-v0": "SimpleCarObstacles",
    "SimpleCarGoal-v0": "SimpleCarGoal",
    "SimpleCarArriveGoal-v0": "SimpleCarArriveGoal",
}
for _env_id in (*TASK_IDS, *GOAL_TASKS):
    if _env_id not in registry:
        _task = GOAL_TASKS.get(_env_id) or task_of(_env_id)
        register(
            id=_env_id,
            entry_point=f"simplecar_env.env:{_CLASSES[_env_id]}Env",
            vector_entry_point=f"simplecar_env.vector:{_CLASSES[_env_id]}VectorEnv",
            max_episode_steps=_task.config_class().max_episode_steps,
        )


def make_env(  # noqa: ANN201
    config=None,  # noqa: ANN001
    render_mode: str | None = None,
    *,
    task: str = ENV_ID,
    **overrides,  # noqa: ANN003
):
    """``gym.make(task)`` with the config's own ``max_episode_steps`` applied.

    ``gym.make`` takes truncation from the registry (400 steps for SimpleCar-v0); this
    passes the config's value instead, so a YAML file's ``max_episode_steps`` takes effect.
    """
    import gymnasium as gym

    spec = GOAL_TASKS[task] if task in GOAL_TASKS else task_of(task)
    cfg = resolve_config(config, spec.config_class, **overrides)
    return gym.make(
        task, render_mode=render_mode, max_episode_steps=cfg.max_episode_steps, config=cfg
    )
