"""simplecar_env: the 2D "simple car" as a Gymnasium environment, and a suite of tasks.

``import simplecar_env`` registers ``SimpleCar-v0`` (reach a goal point),
``SimpleCarArrive-v0`` (reach it and stop), ``SimpleCarTour-v0`` (visit K goal points in order)
``SimpleCarObstacles-v0`` (reach it past disk obstacles, with range sensing), and the
goal-conditioned ``SimpleCarGoal-v0`` and ``SimpleCarArriveGoal-v0`` (Dict observations and
``compute_reward``, for HER);
``gym.make("simplecar_env:SimpleCar-v0")`` imports and registers them in one go. A task of
one's own registers the same way (:func:`~simplecar_env.tasks.register_task`).
"""

from __future__ import annotations

from simplecar_env import env
from simplecar_env.config import EnvConfig, resolve_config
from simplecar_env.dynamics import CarParams, step
from simplecar_env.tasks import ENV_ID, TASK_IDS, register_task, task_of

SimpleCarEnv = env.SimpleCarEnv  # generated when simplecar_env.tasks registered SimpleCar-v0

__all__ = [
    "ENV_ID",
    "TASK_IDS",
    "CarParams",
    "EnvConfig",
    "SimpleCarEnv",
    "make_env",
    "register_task",
    "resolve_config",
    "step",
    "task_of",
]
__version__ = "0.5.0"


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

    cfg = resolve_config(config, task_of(task).config_class, **overrides)
    return gym.make(
        task, render_mode=render_mode, max_episode_steps=cfg.max_episode_steps, config=cfg
    )
