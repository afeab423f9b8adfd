"""The proportional-damping control law of the model: the baseline PPO is measured against.

Derived on the documentation's "The model" page (``docs/model.md``, "The control law"). Two
decoupled spring-damper loops, force for speed and torque for heading:

    f = m · k_v1 · (v_d − v)                       speed loop: track the desired speed v_d
    τ = I · (k_p · wrap(θ_d − θ) − k_v2 · ω)       heading loop: a spring to θ_d with drag

Both are computed from the SimpleCar-v0 observation alone (no access to the env's state):

- ``v_d = ‖p_d − p‖ = hypot(dx_B, dy_B)``, the distance to the goal in cm read as cm/s (the
  model's choice). It is not capped by default: the dynamics saturate |v| at ``max_speed``
  anyway, and the model page's worked example (f = 353.55·m·k_v1) needs the raw value.
  ``cap_desired_speed=True`` caps it at ``max_speed``.
- ``wrap(θ_d − θ) = atan2(dy_B, dx_B)``. The observation's goal offset is
  ``(dx_B, dy_B) = R_z(θ)ᵀ (p_d − p)``, the world offset turned by −θ, so its angle is the
  world bearing ``atan2(gy − y, gx − x)`` minus θ, modulo 2π; ``atan2`` already returns it in
  [−π, π], and −π is mapped to π, giving (−π, π]: the car always turns the short way.

The heading loop from rest with v held at 0 is ``θ̈ = k_p (θ_d − θ) − k_v2 θ̇``, a mass-spring-
damper with natural frequency ω_n = √k_p and damping ratio ζ = k_v2 / (2√k_p): the model's
three sketches are ζ = 1 (critically damped, k_v2 = 2√k_p), 0 < ζ < 1 (under-damped) and
ζ = 0 (pure oscillation, k_v2 = 0). The speed loop is first order, ``v̇ = k_v1 (v_d − v)``,
with time constant 1/k_v1.

The gains are :class:`~agents.policies.gains.Gains`, read from a presets file; the loops'
analysis (explicit Euler, stability, overshoot) is :mod:`agents.policies.analysis`.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from agents.evaluate import Policy
from agents.policies.analysis import LoopAnalysis, analyze
from agents.policies.gains import PRESETS_FILE, Gains, pick_preset, read_presets
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.kernel import OBS_DIM, OBS_GOAL_DX, OBS_GOAL_DY, OBS_OMEGA, OBS_V

__all__ = ["ProportionalDampingController", "heading_error", "wrap_angle"]


def wrap_angle(angle: Any) -> Any:
    """Wrap angles [rad] to (−π, π]; works on scalars and arrays."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def heading_error(obs: np.ndarray) -> np.ndarray:
    """``wrap(θ_d − θ)`` [rad] in (−π, π] from observations ``(..., 8)``: atan2(dy_B, dx_B).

    Equal to the world-frame ``wrap(atan2(gy − y, gx − x) − θ)`` (see the module docstring).
    """
    obs = _as_obs(obs)
    error = np.arctan2(obs[..., OBS_GOAL_DY], obs[..., OBS_GOAL_DX])
    return np.where(error <= -np.pi, np.pi, error)  # atan2(−0, −1) = −π belongs to +π


def _as_obs(obs: Any) -> np.ndarray:
    obs = np.asarray(obs, dtype=np.float64)
    if obs.ndim == 0 or obs.shape[-1] < OBS_DIM:
        # A task's observation starts with SimpleCar-v0's eight entries; the law reads those.
        raise ValueError(f"observation must have shape (..., >= {OBS_DIM}), got {obs.shape}")
    return obs


class ProportionalDampingController(Policy):
    r"""The model's proportional-damping law as a policy for SimpleCar-v0.

    ## Law (per step, from the observation alone)

    | quantity      | formula                                   | unit       |
    |---------------|-------------------------------------------|------------|
    | desired speed | v_d = hypot(dx_B, dy_B) (opt. ≤ max_speed) | cm/s       |
    | heading error | e = atan2(dy_B, dx_B) ∈ (−π, π]           | rad        |
    | force         | f = m · k_v1 · (v_d − v)                  | kg·cm/s²   |
    | torque        | τ = I · (k_p · e − k_v2 · ω)              | kg·cm²/s²  |

    ## Arguments
    - ``gains``: a :class:`Gains` (or use :meth:`from_preset` with a name from
      the shipped presets: ``critically_damped``, ``underdamped``, ``oscillating``,
      ``tuned``).
    - ``config``: the env's :class:`~simplecar_env.config.EnvConfig` (or mapping, YAML path;
      default ``EnvConfig()``); the law reads m, I, max_force, max_torque and max_speed from
      its car.
    - ``cap_desired_speed``: cap v_d at ``max_speed`` (default False, the model's law).

    ## Methods
    - :meth:`forces`: the raw physical (f, τ), unclipped, shape ``(..., 2)``.
    - :meth:`predict`: SB3's ``PolicyPredictor`` signature; the normalised env action
      ``[f / max_force, τ / max_torque]`` clipped to [−1, 1] (float32), for one observation
      ``(8,)`` or a batch ``(N, 8)``, and ``None`` for the recurrent state.
    - :meth:`analyze`: :func:`analyze` of the gains at the env's dt.
    """

    # The shipped presets file from_preset reads: its home task's (agents.suite gives each
    # task's presets file, this one by default).
    presets: str = PRESETS_FILE

    def __init__(
        self,
        gains: Gains,
        config: EnvConfigLike = None,
        *,
        cap_desired_speed: bool = False,
    ) -> None:
        if not isinstance(gains, Gains):
            raise ValueError(f"gains must be a Gains, got {gains!r}")
        self.gains = gains
        self.config = resolve_config(config)
        self.cap_desired_speed = bool(cap_desired_speed)
        car = self.config.car
        self._action_scale = np.array([car.max_force, car.max_torque])

    @classmethod
    def from_preset(
        cls,
        name: str,
        config: EnvConfigLike = None,
        path: str | os.PathLike[str] | None = None,
        **kwargs: Any,
    ) -> ProportionalDampingController:
        """The controller with the gains of preset ``name`` in ``path`` (default: the shipped
        presets file :attr:`presets`)."""
        return cls(pick_preset(name, read_presets(path, cls.presets)), config, **kwargs)

    def forces(self, obs: np.ndarray) -> np.ndarray:
        """The law's physical (f [kg·cm/s²], τ [kg·cm²/s²]) for ``obs (..., ≥8)``, unclipped."""
        obs = _as_obs(obs)
        v_d = np.hypot(obs[..., OBS_GOAL_DX], obs[..., OBS_GOAL_DY])
        return self._law(obs, v_d, heading_error(obs))

    def _law(self, obs: np.ndarray, v_d: np.ndarray, error: np.ndarray) -> np.ndarray:
        """f = m·k_v1·(v_d − v), τ = I·(k_p·e − k_v2·ω) for a desired speed and heading error."""
        car, g = self.config.car, self.gains
        if self.cap_desired_speed:
            v_d = np.minimum(v_d, car.max_speed)
        out = np.empty(obs.shape[:-1] + (2,))
        out[..., 0] = car.mass * g.k_v1 * (v_d - obs[..., OBS_V])
        out[..., 1] = car.inertia * (g.k_p * error - g.k_v2 * obs[..., OBS_OMEGA])
        return out

    def act(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The normalised, clipped env action for one observation ``(8,)`` or a batch ``(N, 8)``.

        The law is memoryless and deterministic: ``predict`` (SB3's signature, inherited from
        :class:`~agents.evaluate.Policy`) returns this and no state.
        """
        action = np.clip(self.forces(observation) / self._action_scale, -1.0, 1.0)
        return action.astype(np.float32)

    def analyze(self, *, warn: bool = True) -> LoopAnalysis:
        """:func:`analyze` of this controller's gains at its env's dt."""
        return analyze(self.gains, self.config.car.dt, warn=warn)

    def __repr__(self) -> str:
        g = self.gains
        cap = ", cap_desired_speed=True" if self.cap_desired_speed else ""
        return (
            f"{type(self).__name__}(k_v1={g.k_v1:g}, k_p={g.k_p:g}, k_v2={g.k_v2:g}{cap}, "
            f"m={self.config.car.mass:g}, I={self.config.car.inertia:g})"
        )
