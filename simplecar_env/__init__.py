"""simplecar_env: the 2D "simple car" as a Gymnasium environment.

``import simplecar_env`` registers ``SimpleCar-v0``; ``gym.make("simplecar_env:SimpleCar-v0")``
imports and registers it in one go.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from simplecar_env.config import EnvConfig, resolve_config
from simplecar_env.dynamics import CarParams, step
from simplecar_env.env import SimpleCarEnv

__all__ = [
    "ENV_ID",
    "CarParams",
    "EnvConfig",
    "SimpleCarEnv",
    "make_env",
    "resolve_config",
    "step",
]
__version__ = "0.1.0"

ENV_ID = "SimpleCar-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="simplecar_env.env:SimpleCarEnv",
        vector_entry_point="simplecar_env.vector:SimpleCarVectorEnv",
        max_episode_steps=EnvConfig().max_episode_steps,
    )


def make_env(config=None, render_mode: str | None = None, **overrides):  # noqa: ANN001, ANN201
    """``gym.make("SimpleCar-v0")`` with the config's own ``max_episode_steps`` applied.

    ``gym.make`` takes truncation from the registry (400 steps); this passes the config's
    value instead, so a YAML file's ``max_episode_steps`` takes effect.
    """
    import gymnasium as gym

    cfg = resolve_config(config, **overrides)
    return gym.make(
        ENV_ID, render_mode=render_mode, max_episode_steps=cfg.max_episode_steps, config=cfg
    )
