"""Rigid-disk "simple car" dynamics: the one copy of the physics.

The model is the documentation's "The model" page (``docs/model.md``). A disk in the XY
plane turns about z and always moves along its own x axis. It is integrated with explicit Euler
in the body frame and then maps the body-frame displacement to the world:

    x_B   = v · dt                     (displacement from the *old* speed)
    v    ← v + f / m · dt
    θ    ← θ + ω · dt                  (heading from the *old* turn rate)
    ω    ← ω + τ / I · dt
    p    ← p + R_z(θ_new) · [x_B, 0]   (rotated by the *new* heading)

After the update (never before) the speed and turn rate saturate at ``max_speed`` and
``max_turn_rate``, and θ is wrapped to [-π, π). Neither touches the model's worked example.

Everything here is pure: no RNG, no pygame, no state. :func:`integrate` is the scalar core,
compiled with numba so it costs nanoseconds per car; :func:`step` is the batched public
function over any leading axes, and the env kernels (through :mod:`simplecar_env.kernel`'s
``advance``) call the same :func:`integrate`, so single env, vector env and this module can
never drift apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from simplecar_env.configfile import ConfigFile
from simplecar_env.settings import setting

# Named state: state[..., X] etc. Units: cm, cm, rad, cm/s, rad/s.
X, Y, THETA, V, OMEGA = range(5)
STATE_DIM = 5
STATE_NAMES = ("x", "y", "theta", "v", "omega")
# Named action: action[..., FORCE] [kg·cm/s²], action[..., TORQUE] [kg·cm²/s²].
FORCE, TORQUE = range(2)
ACTION_DIM = 2

# Upper limits of the CarParams fields. With EnvConfig's arena limit they keep every observation
# bound of the env finite and resolved to 1/8 cm or better in float32; 1e6 is generous enough for
# the unsaturated torque and turn rate of agents.evaluation.response's linear panel.
CAR_LIMITS = {
    "mass": 1e6,  # [kg]
    "inertia": 1e6,  # [kg·cm²]
    "dt": 1.0,  # [s]
    "max_force": 1e6,  # [kg·cm/s²]
    "max_torque": 1e6,  # [kg·cm²/s²]
    "max_speed": 1e6,  # [cm/s]
    "max_turn_rate": 1e6,  # [rad/s]
}
MIN_DT = 1e-4  # [s]

# Layout of the packed float64 parameter vector the compiled kernels read.
P_INV_MASS, P_INV_INERTIA, P_DT, P_MAX_SPEED, P_MAX_TURN_RATE, P_MAX_FORCE, P_MAX_TORQUE = range(7)
CAR_PARAM_DIM = 7


def _positive(default: float, name: str, help: str, unit: str, **more: Any) -> Any:
    """A car constant's setting: > 0 and at most its :data:`CAR_LIMITS` entry."""
    return setting(default, help, unit=unit, gt=0.0, le=CAR_LIMITS[name], **more)


@dataclass(frozen=True)
class CarParams(ConfigFile):
    """Physical parameters of the car: finite, > 0 and at most :data:`CAR_LIMITS` (dt ≥ 1e-4).

    m and I are divided by: a subnormal one would make 1/m infinite (``invertible``). The
    env's render_fps is round(1 / dt): dt >= MIN_DT keeps it <= 10,000, never an overflow.
    """

    mass: float = _positive(1.0, "mass", "m", "kg", invertible=True)
    inertia: float = _positive(1.0, "inertia", "I about z", "kg·cm²", invertible=True)
    dt: float = setting(0.05, "integration step Δt", unit="s", ge=MIN_DT, le=CAR_LIMITS["dt"])
    max_force: float = _positive(
        200.0, "max_force", "|f| limit, scales the env's action", "kg·cm/s²"
    )
    max_torque: float = _positive(
        40.0, "max_torque", "|τ| limit, scales the env's action", "kg·cm²/s²"
    )
    max_speed: float = _positive(200.0, "max_speed", "|v| saturates here after each update", "cm/s")
    max_turn_rate: float = _positive(
        4.0, "max_turn_rate", "|ω| saturates here after each update", "rad/s"
    )

    @property
    def max_acceleration(self) -> float:
        """Largest |dv/dt| the force limit allows [cm/s²]."""
        return self.max_force / self.mass

    @property
    def max_angular_acceleration(self) -> float:
        """Largest |dω/dt| the torque limit allows [rad/s²]."""
        return self.max_torque / self.inertia

    def as_array(self) -> np.ndarray:
        """Pack into the float64 vector the compiled kernels read (layout ``P_*``)."""
        p = np.empty(CAR_PARAM_DIM)
        p[P_INV_MASS] = 1.0 / self.mass
        p[P_INV_INERTIA] = 1.0 / self.inertia
        p[P_DT] = self.dt
        p[P_MAX_SPEED] = self.max_speed
        p[P_MAX_TURN_RATE] = self.max_turn_rate
        p[P_MAX_FORCE] = self.max_force
        p[P_MAX_TORQUE] = self.max_torque
        return p


@numba.njit(cache=True, inline="always")
def integrate(x, y, theta, v, omega, force, torque, p):
    """One explicit-Euler step of one car, in the model's order.

    Returns ``(x, y, θ, v, ω, cos θ, sin θ)``; the new heading's cosine and sine are handed
    back because every caller needs them next (observation, rendering).
    """
    dt = p[P_DT]
    x_body = v * dt  # note, step 1: body-frame displacement from the old speed
    v = v + force * p[P_INV_MASS] * dt
    theta = theta + omega * dt
    omega = omega + torque * p[P_INV_INERTIA] * dt
    # Saturation after the update, so the model's worked example is untouched.
    vmax = p[P_MAX_SPEED]
    wmax = p[P_MAX_TURN_RATE]
    v = min(max(v, -vmax), vmax)
    omega = min(max(omega, -wmax), wmax)
    # Note, step 2: rotate the body displacement by the *new* heading.
    c = math.cos(theta)
    s = math.sin(theta)
    x = x + c * x_body
    y = y + s * x_body
    if theta >= math.pi or theta < -math.pi:
        theta = (theta + math.pi) % (2.0 * math.pi) - math.pi
    return x, y, theta, v, omega, c, s


@numba.njit(cache=True, inline="always")
def _step_row(state, action, p, out, i):
    x, y, th, v, w, _, _ = integrate(
        state[i, X], state[i, Y], state[i, THETA], state[i, V], state[i, OMEGA],
        action[i, FORCE], action[i, TORQUE], p,
    )  # fmt: skip
    out[i, X] = x
    out[i, Y] = y
    out[i, THETA] = th
    out[i, V] = v
    out[i, OMEGA] = w


@numba.njit(cache=True)
def _step_rows(state, action, p, out):
    for i in range(state.shape[0]):
        _step_row(state, action, p, out, i)


@numba.njit(cache=True, parallel=True)
def _step_rows_parallel(state, action, p, out):
    for i in numba.prange(state.shape[0]):
        _step_row(state, action, p, out, i)


# Below this many cars a thread pool costs more than it saves (the env kernels use it too).
PARALLEL_MIN_CARS = 2048


def step(state: np.ndarray, action: np.ndarray, params: CarParams) -> np.ndarray:
    """Advance cars by one ``params.dt``; pure and batched over leading axes.

    Args:
        state: ``(..., 5)`` array of (x [cm], y [cm], θ [rad], v [cm/s], ω [rad/s]).
        action: ``(..., 2)`` array of the physical (f [kg·cm/s²], τ [kg·cm²/s²]),
            broadcast against ``state``'s leading axes. Not clipped here: the force and
            torque limits belong to the env's action scaling.
        params: the car.

    Returns:
        A new ``(..., 5)`` float64 array; the inputs are not modified.
    """
    state = np.asarray(state, dtype=np.float64)
    action = np.asarray(action, dtype=np.float64)
    if state.shape[-1:] != (STATE_DIM,):
        raise ValueError(f"state must have shape (..., {STATE_DIM}), got {state.shape}")
    if action.shape[-1:] != (ACTION_DIM,):
        raise ValueError(f"action must have shape (..., {ACTION_DIM}), got {action.shape}")
    lead = np.broadcast_shapes(state.shape[:-1], action.shape[:-1])
    s2 = np.ascontiguousarray(np.broadcast_to(state, lead + (STATE_DIM,))).reshape(-1, STATE_DIM)
    a2 = np.ascontiguousarray(np.broadcast_to(action, lead + (ACTION_DIM,))).reshape(-1, ACTION_DIM)
    out = np.empty_like(s2)
    kernel = _step_rows_parallel if len(s2) >= PARALLEL_MIN_CARS else _step_rows
    kernel(s2, a2, params.as_array(), out)
    return out.reshape(lead + (STATE_DIM,))


def rollout(state: np.ndarray, actions: np.ndarray, params: CarParams) -> np.ndarray:
    """Apply ``actions[t]`` for t = 0..T-1; returns the ``(T + 1, ..., 5)`` trajectory."""
    actions = np.asarray(actions, dtype=np.float64)
    traj = [np.asarray(state, dtype=np.float64)]
    for a in actions:
        traj.append(step(traj[-1], a, params))
    return np.stack(traj)
