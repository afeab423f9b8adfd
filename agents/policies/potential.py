"""Obstacles: the law with an artificial potential field (Khatib 1986), read from the rays."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.policies.gains import PRESETS_DIR, Gains
from agents.policies.law import ProportionalDampingController, _as_obs
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.configfile import ConfigFile
from simplecar_env.kernel import OBS_DIM, OBS_GOAL_DX, OBS_GOAL_DY
from simplecar_env.obstacles import ObstaclesConfig
from simplecar_env.settings import setting

__all__ = ["Avoidance", "PotentialFieldController"]


@dataclass(frozen=True)
class Avoidance(ConfigFile):
    """The potential field that bends the law around obstacles (Khatib 1986), from the rays.

    Each ray k reading d_k < ``influence`` pushes away along its direction u_k with weight
    ``repulsion · (1 − d_k / influence)²``; the desired heading is that of
    ``ĝ − Σ_k weight_k · u_k`` (ĝ the unit vector to the goal), and the desired speed is
    capped by the clearance ahead, ``v_d ≤ brake · (d_ahead − car_radius)``, d_ahead the least
    reading within ±45° of the heading. Defaults: tuned on training seeds 10000..10999.
    """

    repulsion: float = setting(1.5, "weight of the field against the unit pull to the goal", ge=0.0)
    influence: float = setting(60.0, "readings farther than this do not push", unit="cm", gt=0.0)
    brake: float = setting(1.0, "speed allowed per cm of clearance ahead", unit="1/s", gt=0.0)


class PotentialFieldController(ProportionalDampingController):
    """The model's law for SimpleCarObstacles-v0, its θ_d and v_d bent by :class:`Avoidance`.

    The rest is the law as :class:`ProportionalDampingController` has it, with the same
    gains. It is a local method: where the field and the goal's pull cancel (an obstacle
    squarely between car and goal, a narrow gap) it stalls or turns away, and the episode
    runs out of time; the benchmark reports how often.
    """

    presets = f"{PRESETS_DIR}/controller_obstacles.yaml"

    def __init__(
        self,
        gains: Gains,
        config: EnvConfigLike = None,
        *,
        avoidance: Avoidance | None = None,
        cap_desired_speed: bool = False,
    ) -> None:
        resolved = resolve_config(config, ObstaclesConfig)  # a mapping or path of its fields too
        super().__init__(gains, resolved, cap_desired_speed=cap_desired_speed)
        self.avoidance = avoidance if avoidance is not None else Avoidance()
        r = resolved.num_rays  # type: ignore[attr-defined]
        angles = 2.0 * np.pi * np.arange(r) / r
        self._ray_dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # body frame
        self._ahead = np.cos(angles) > math.cos(math.pi / 4) - 1e-12

    def forces(self, obs: np.ndarray) -> np.ndarray:
        obs = _as_obs(obs)
        cfg: ObstaclesConfig = self.config  # type: ignore[assignment]
        av = self.avoidance
        r = cfg.num_rays
        if obs.shape[-1] != OBS_DIM + r:
            raise ValueError(f"observation must have shape (..., {OBS_DIM + r}), got {obs.shape}")
        goal = obs[..., [OBS_GOAL_DX, OBS_GOAL_DY]]
        distance = np.hypot(goal[..., 0], goal[..., 1])
        pull = goal / np.maximum(distance, 1e-9)[..., None]
        d = obs[..., OBS_DIM:] * cfg.ray_range
        weight = av.repulsion * np.clip(1.0 - d / av.influence, 0.0, None) ** 2
        field = pull - weight @ self._ray_dirs
        error = np.arctan2(field[..., 1], field[..., 0])
        ahead = np.min(np.where(self._ahead, d, np.inf), axis=-1)
        v_d = np.minimum(distance, av.brake * np.maximum(ahead - cfg.car_radius, 0.0))
        return self._law(obs, v_d, error)

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, avoidance={self.avoidance!r})"
