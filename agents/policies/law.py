"""The 2D steering note's proportional-damping control law: the baseline PPO is measured against.

Source: ``shared/seed/2d-steering-model.md`` ("How can we use forces & torques to control the
vehicle?"). Two decoupled spring-damper loops, force for speed and torque for heading:

    f = m · k_v1 · (v_d − v)                       speed loop: track the desired speed v_d
    τ = I · (k_p · wrap(θ_d − θ) − k_v2 · ω)       heading loop: a spring to θ_d with drag

Both are computed from the SimpleCar-v0 observation alone (no access to the env's state):

- ``v_d = ‖p_d − p‖ = hypot(dx_B, dy_B)``, the distance to the goal in cm read as cm/s (the
  note's choice). It is not capped by default: the dynamics saturate |v| at ``max_speed``
  anyway, and the note's worked example (f = 353.55·m·k_v1) needs the raw value.
  ``cap_desired_speed=True`` caps it at ``max_speed``.
- ``wrap(θ_d − θ) = atan2(dy_B, dx_B)``. The observation's goal offset is
  ``(dx_B, dy_B) = R_z(θ)ᵀ (p_d − p)``, the world offset turned by −θ, so its angle is the
  world bearing ``atan2(gy − y, gx − x)`` minus θ, modulo 2π; ``atan2`` already returns it in
  [−π, π], and −π is mapped to π, giving (−π, π]: the car always turns the short way.

The heading loop from rest with v held at 0 is ``θ̈ = k_p (θ_d − θ) − k_v2 θ̇``, a mass-spring-
damper with natural frequency ω_n = √k_p and damping ratio ζ = k_v2 / (2√k_p): the note's
three sketches are ζ = 1 (critically damped, k_v2 = 2√k_p), 0 < ζ < 1 (under-damped) and
ζ = 0 (pure oscillation, k_v2 = 0). The speed loop is first order, ``v̇ = k_v1 (v_d − v)``,
with time constant 1/k_v1.

Explicit Euler at step dt (what the env integrates, in the note's order) turns the heading
loop into ``[θ, ω] ← [[1, dt], [−k_p dt, 1 − k_v2 dt]] [θ, ω] + ...``, with characteristic
polynomial ``λ² − (2 − k_v2 dt) λ + (1 − k_v2 dt + k_p dt²)``:

- its discriminant is ``dt² (k_v2² − 4 k_p)``, so k_v2 = 2√k_p stays exactly critically damped
  at any dt (double pole λ = 1 − √k_p·dt, no overshoot while √k_p·dt < 1);
- it is stable iff ``k_p·dt < k_v2 < 2/dt + k_p·dt/2``: Euler costs the loop k_p·dt of its
  damping, so ζ = 0 does not merely oscillate, its amplitude grows by ``√(1 + k_p dt²)`` per
  step (bounded in the env only by the turn-rate limit);
- the speed loop's pole is ``1 − k_v1 dt``: monotone for k_v1·dt ≤ 1, unstable from 2.

:func:`analyze` computes all of this and warns (:class:`EulerStabilityWarning`) when a gain
times dt leaves the stable range. The gains ship with the package (``agents/data/controller.yaml``,
read through :mod:`importlib.resources`, so an installed wheel has them);
``configs/controller.yaml`` is the same file for users to copy and edit.
"""

from __future__ import annotations

import cmath
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from typing import Any

import numpy as np

from agents.evaluate import Policy
from simplecar_env.config import EnvConfig, EnvConfigLike, resolve_config
from simplecar_env.configfile import ConfigFile, parse_yaml, read_yaml
from simplecar_env.obstacles import ObstaclesConfig
from simplecar_env.randomize import MAX_ACTION_DELAY
from simplecar_env.reach import OBS_DIM, OBS_GOAL_DX, OBS_GOAL_DY, OBS_OMEGA, OBS_V
from simplecar_env.tasks import ENV_ID, base_task, task_of
from simplecar_env.validate import check, echo, integer, number

__all__ = [
    "CRITICALLY_DAMPED",
    "DEFAULT_PRESET",
    "OSCILLATING",
    "PRESETS_FILE",
    "REGIMES",
    "TUNED",
    "UNDERDAMPED",
    "PRESETS_FILES",
    "Avoidance",
    "EulerStabilityWarning",
    "PotentialFieldController",
    "Gains",
    "LoopAnalysis",
    "ProportionalDampingController",
    "analyze",
    "critical_ratios",
    "effective_gains",
    "heading_error",
    "load_gains",
    "load_presets",
    "make_controller",
    "wrap_angle",
]

# The shipped presets, inside the package so that an installed wheel has them too: one file
# per task, each with the same preset names, tuned for that task.
PRESETS_FILE = "agents/data/controller.yaml"
PRESETS_FILES = {
    "SimpleCar-v0": PRESETS_FILE,
    "SimpleCarArrive-v0": "agents/data/controller_arrive.yaml",
    "SimpleCarTour-v0": "agents/data/controller_tour.yaml",
    "SimpleCarObstacles-v0": "agents/data/controller_obstacles.yaml",
}
# Preset names the tools rely on; the shipped file defines each (a test keeps it so).
CRITICALLY_DAMPED = "critically_damped"
UNDERDAMPED = "underdamped"
OSCILLATING = "oscillating"
TUNED = "tuned"  # the best of this law on training seeds: PPO is measured against it
DEFAULT_PRESET = CRITICALLY_DAMPED
REGIMES = (CRITICALLY_DAMPED, UNDERDAMPED, OSCILLATING)  # the note's three sketches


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


# ---------------------------------------------------------------------------------------
# Gains


@dataclass(frozen=True)
class Gains(ConfigFile):
    """Gains of the law, per unit mass and inertia (the law multiplies by m and I).

    ``k_v1`` > 0 and ``k_p`` > 0, ``k_v2`` >= 0, all finite; bad values raise ``ValueError``
    naming the field.
    """

    k_v1: float  # speed-loop gain; the speed loop's time constant is 1/k_v1 [1/s]
    k_p: float  # heading stiffness; ω_n = √k_p [1/s²]
    k_v2: float  # heading drag; ζ = k_v2 / (2√k_p) [1/s]

    _required_keys = True

    def __post_init__(self) -> None:
        for f in fields(self):
            # k_v2 = 0 is the note's pure oscillation; the other two must act.
            if f.name == "k_v2":
                check(self, f.name, number, ge=0.0)
            else:
                check(self, f.name, number, gt=0.0)

    @classmethod
    def from_damping_ratio(cls, k_v1: float, k_p: float, zeta: float) -> Gains:
        """Gains whose heading loop has damping ratio ``zeta``: k_v2 = 2·ζ·√k_p."""
        zeta = number("zeta", zeta, ge=0.0)
        k_p = number("Gains.k_p", k_p, gt=0.0)
        return cls(k_v1=k_v1, k_p=k_p, k_v2=2.0 * zeta * math.sqrt(k_p))

    @property
    def natural_frequency(self) -> float:
        """ω_n = √k_p of the heading loop [rad/s]."""
        return math.sqrt(self.k_p)

    @property
    def damping_ratio(self) -> float:
        """ζ = k_v2 / (2√k_p) of the heading loop (1: critically damped, 0: undamped)."""
        return self.k_v2 / (2.0 * math.sqrt(self.k_p))

    @property
    def speed_time_constant(self) -> float:
        """1/k_v1, the speed loop's time constant [s]."""
        return 1.0 / self.k_v1


def load_presets(
    path: str | os.PathLike[str] | None = None, task: str = ENV_ID
) -> dict[str, Gains]:
    """Every preset of a controller YAML file (default: the task's shipped presets), by name."""
    if path is None:
        source = PRESETS_FILES[base_task(task)]
        text = resources.files("agents").joinpath(source.removeprefix("agents/")).read_text()
        data = parse_yaml(text, source)
    else:
        source = str(path)
        data = read_yaml(path, "controller config file")
    if not isinstance(data, Mapping) or not data:
        raise ValueError(f"{source}: expected a mapping of preset name -> gains, got {echo(data)}")
    presets = {}
    for name, gains in data.items():
        try:
            presets[str(name)] = Gains.from_dict(gains)
        except ValueError as exc:
            raise ValueError(f"{source}: preset {echo(name)}: {exc}") from None
    return presets


def load_gains(name: str, path: str | os.PathLike[str] | None = None, task: str = ENV_ID) -> Gains:
    """The preset ``name`` of a controller YAML file; unknown names list the available ones."""
    presets = load_presets(path, task)
    if name not in presets:
        raise ValueError(f"unknown controller preset {echo(name)}; available: {sorted(presets)}")
    return presets[name]


# ---------------------------------------------------------------------------------------
# Analysis


def effective_gains(gains: Gains, mass_ratio: float = 1.0, inertia_ratio: float = 1.0) -> Gains:
    """The gains a car of ``mass_ratio``·m and ``inertia_ratio``·I feels from the law for m, I.

    The law's force m·k_v1·(v_d − v) accelerates the true car by (m / m_true)·k_v1·(v_d − v),
    and its torque likewise: k_v1 is divided by the mass ratio, k_p and k_v2 by the inertia
    ratio. So ω_n scales by 1/√(inertia ratio) and ζ = k_v2 / (2√k_p) by the same.
    """
    mass_ratio = number("mass_ratio", mass_ratio, gt=0.0)
    inertia_ratio = number("inertia_ratio", inertia_ratio, gt=0.0)
    if (mass_ratio, inertia_ratio) == (1.0, 1.0):
        return gains
    return Gains(
        k_v1=gains.k_v1 / mass_ratio,
        k_p=gains.k_p / inertia_ratio,
        k_v2=gains.k_v2 / inertia_ratio,
    )


def critical_ratios(
    gains: Gains, dt: float = EnvConfig().car.dt, delay: int = 0
) -> tuple[float, float]:
    """(inertia ratio, mass ratio) below which the law's Euler loops diverge on a lighter car.

    With k' = k / r in the module docstring's conditions: the heading loop's upper bound
    k_v2/r < 2/dt + k_p·dt/(2r) holds iff r > dt·(k_v2 − k_p·dt/2)/2, and the speed loop's
    k_v1·dt/r < 2 iff r > k_v1·dt/2. The lower bound k_p·dt < k_v2 does not depend on r:
    where it fails the heading loop diverges at every ratio (inf); where it holds, a heavier car
    never destabilises the law, it slows it. With an action ``delay`` of k steps the boundary
    is found by bisection on :func:`analyze`'s spectral radius (it has no closed form).

    A ratio is of the true car's over the nominal one, as the law feels it: a force or torque
    limit f times the nominal one counts as a mass or inertia ratio divided by f.
    """
    dt = number("dt", dt, gt=0.0)
    delay = integer("delay", delay, ge=0, le=MAX_ACTION_DELAY)
    if delay == 0:
        inertia = dt * (gains.k_v2 - gains.k_p * dt / 2.0) / 2.0
        if gains.k_v2 <= gains.k_p * dt:
            inertia = math.inf
        return inertia, gains.k_v1 * dt / 2.0

    def heading(r: float) -> bool:
        return analyze(gains, dt, inertia_ratio=r, delay=delay, warn=False).heading_stable

    def speed(r: float) -> bool:
        return analyze(gains, dt, mass_ratio=r, delay=delay, warn=False).speed_stable

    return _boundary(heading), _boundary(speed)


def _boundary(stable: Any, lo: float = 1e-6, hi: float = 1e6) -> float:
    """The ratio where ``stable(r)`` turns True, by bisection in log r (0: stable at ``lo``
    already; inf: still unstable at ``hi``). Assumes one crossing, as lighter cars feel
    higher gains."""
    if stable(lo):
        return 0.0
    if not stable(hi):
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
    return hi


def _delayed_poles(rows: list[list[float]], gains: list[float], dt: float, k: int) -> Any:
    """Eigenvalues of an Euler loop whose command acts ``k`` steps late, largest first.

    ``rows`` is the undelayed loop's open-loop map (state ← rows·state + dt·b·u) with the
    command u = −gains·state; the state is augmented with the k commands still in flight.
    """
    n = len(rows)
    m = np.zeros((n + k, n + k))
    m[:n, :n] = rows
    m[n, :n] = -np.asarray(gains)  # the newest command joins the queue
    m[n + 1 :, n : n + k - 1] = np.eye(k - 1)  # the queue shifts
    m[n - 1, n + k - 1] = dt  # the oldest acts on the last state entry (ω, or the speed)
    return tuple(sorted(np.linalg.eigvals(m).tolist(), key=abs, reverse=True))


def _mismatch(effective: Gains, law: Gains) -> str:
    if effective is law:
        return ""
    return (
        f" (the law's gains on a car of m × {law.k_v1 / effective.k_v1:g}, "
        f"I × {law.k_p / effective.k_p:g})"
    )


class EulerStabilityWarning(UserWarning):
    """A gain times dt puts the env's explicit-Euler integration outside its stable range."""


@dataclass(frozen=True)
class LoopAnalysis:
    """Linear analysis of both loops, continuous-time and as explicit Euler integrates them."""

    gains: Gains  # the law's, per unit of the nominal m and I
    effective: Gains  # what the true car feels: effective_gains(gains, mass_ratio, inertia_ratio)
    mass_ratio: float  # true m / nominal m
    inertia_ratio: float  # true I / nominal I
    delay: int  # steps each command acts late (the env's action_delay)
    dt: float  # integration step [s]
    natural_frequency: float  # ω_n = √k_p of the heading loop [rad/s]
    damping_ratio: float  # ζ = k_v2 / (2√k_p)
    speed_time_constant: float  # 1/k_v1 [s]
    heading_poles: tuple[complex, ...]  # eigenvalues of the Euler step map (2 + delay)
    euler_natural_frequency: float  # ω_n of the poles mapped back by s = ln(λ)/dt [rad/s]
    euler_damping_ratio: float  # their ζ: the damping Euler actually delivers (< 0 grows)
    speed_pole: float  # 1 − k_v1·dt, the undelayed Euler speed loop's pole
    warnings: tuple[str, ...]  # why the Euler loops are unstable or ring, if they are
    speed_poles: tuple[complex, ...] = ()  # the speed loop's poles with the delay (1 + delay)

    @property
    def heading_spectral_radius(self) -> float:
        """max |λ| of the Euler heading loop: < 1 converges, > 1 grows."""
        return max(abs(p) for p in self.heading_poles)

    @property
    def speed_spectral_radius(self) -> float:
        """max |λ| of the Euler speed loop, its delay included: < 1 converges."""
        return max((abs(p) for p in self.speed_poles), default=abs(self.speed_pole))

    @property
    def heading_stable(self) -> bool:
        return self.heading_spectral_radius < 1.0

    @property
    def speed_stable(self) -> bool:
        return self.speed_spectral_radius < 1.0

    @property
    def stable(self) -> bool:
        """Both Euler loops converge (ringing allowed)."""
        return self.heading_stable and self.speed_stable

    @property
    def overshoot(self) -> float:
        """Continuous-time heading step overshoot, 100·exp(−πζ/√(1 − ζ²)) [%] (0 for ζ >= 1)."""
        z = self.damping_ratio
        return 0.0 if z >= 1.0 else 100.0 * math.exp(-math.pi * z / math.sqrt(1.0 - z * z))

    def summary(self) -> str:
        """A few human-readable lines."""
        g = self.gains
        poles = ", ".join(f"{p.real:.3f}{p.imag:+.3f}j" for p in self.heading_poles)
        lines = [f"gains: k_v1={g.k_v1:g} /s, k_p={g.k_p:g} /s², k_v2={g.k_v2:g} /s"]
        if (self.mass_ratio, self.inertia_ratio) != (1.0, 1.0):
            e = self.effective
            lines.append(
                f"true car: m × {self.mass_ratio:g}, I × {self.inertia_ratio:g} of the law's; "
                f"effective k_v1={e.k_v1:.4g} /s, k_p={e.k_p:.4g} /s², k_v2={e.k_v2:.4g} /s"
            )
        lines += [
            f"heading loop: ω_n={self.natural_frequency:.3f} rad/s, ζ={self.damping_ratio:.3f}, "
            f"overshoot (continuous)={self.overshoot:.1f} %",
            f"  explicit Euler at dt={self.dt:g} s: poles {poles}, "
            f"|λ|max={self.heading_spectral_radius:.3f}, ζ_Euler={self.euler_damping_ratio:.3f}",
            f"speed loop: time constant={self.speed_time_constant:.3f} s, "
            f"Euler pole 1 − k_v1·dt={self.speed_pole:.3f}",
        ]
        if self.delay:
            lines.append(
                f"with each command {self.delay} step(s) late: heading |λ|max="
                f"{self.heading_spectral_radius:.3f}, speed |λ|max={self.speed_spectral_radius:.3f}"
            )
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def analyze(
    gains: Gains,
    dt: float = EnvConfig().car.dt,
    *,
    mass_ratio: float = 1.0,
    inertia_ratio: float = 1.0,
    delay: int = 0,
    warn: bool = True,
) -> LoopAnalysis:
    """Natural frequency, damping ratio, speed time constant and Euler stability of ``gains``.

    Args:
        gains: the law's gains.
        dt: the integration step [s] (default: SimpleCar-v0's 0.05 s).
        mass_ratio, inertia_ratio: the true car's m and I over the nominal ones the law
            multiplies by (:mod:`simplecar_env.randomize`). The law then acts with
            :func:`effective_gains`, and everything here is of those.
        delay: the env's ``action_delay``, k steps: each command acts k steps late, and the
            loops' poles are those of the map augmented with the commands in flight.
        warn: also issue each problem found as an :class:`EulerStabilityWarning`.

    The analysis is linear: it ignores the torque, force, speed and turn-rate limits.
    """
    dt = number("dt", dt, gt=0.0)
    mass_ratio = number("mass_ratio", mass_ratio, gt=0.0)
    inertia_ratio = number("inertia_ratio", inertia_ratio, gt=0.0)
    delay = integer("delay", delay, ge=0, le=MAX_ACTION_DELAY)
    law = gains
    gains = effective_gains(gains, mass_ratio, inertia_ratio)
    a = gains.k_p * dt * dt
    b = gains.k_v2 * dt
    # λ² − (2 − b)λ + (1 − b + a) = 0, the Euler heading loop (module docstring).
    disc = cmath.sqrt((2.0 - b) ** 2 - 4.0 * (1.0 - b + a))
    poles: tuple[complex, ...] = ((2.0 - b + disc) / 2.0, (2.0 - b - disc) / 2.0)
    speed_poles: tuple[complex, ...] = (complex(1.0 - gains.k_v1 * dt),)
    if delay:
        heading = [[1.0, dt], [0.0, 1.0]]  # θ ← θ + ω·dt, ω ← ω + dt·u
        poles = _delayed_poles(heading, [gains.k_p, gains.k_v2], dt, delay)
        speed_poles = _delayed_poles([[1.0]], [gains.k_v1], dt, delay)  # e ← e + dt·u
    # Map the poles back to continuous time, s = ln(λ)/dt, and read ω_n and ζ off them.
    if not delay and all(p.imag == 0 and p.real > 0 for p in poles):  # monotone: ζ >= 1
        s1, s2 = (math.log(p.real) / dt for p in poles)
        w_e = math.sqrt(s1 * s2)
        z_e = -(s1 + s2) / (2.0 * w_e)
    elif max(abs(p) for p in poles) == 0 or (delay and max(abs(p) for p in poles) < 1e-12):
        w_e, z_e = math.inf, 1.0  # deadbeat: θ_d in two steps
    else:  # a complex pair, a pole on the negative axis, or a delayed loop's 2 + k poles:
        # the slowest one sets the damping
        s = cmath.log(max(poles, key=abs)) / dt
        w_e, z_e = abs(s), -s.real / abs(s)
    speed_pole = 1.0 - gains.k_v1 * dt

    problems = []
    radius = max(abs(p) for p in poles)
    speed_radius = max(abs(p) for p in speed_poles)
    late = f" with each command {delay} step(s) late" if delay else ""
    if radius >= 1.0 and delay:
        problems.append(
            f"heading loop unstable under explicit Euler at dt = {dt:g} s{late}: the amplitude "
            f"grows by |λ| = {radius:.4f} per step{_mismatch(gains, law)}"
        )
    elif radius >= 1.0:
        if b <= a:
            why = (
                f"k_v2·dt = {b:.3g} <= k_p·dt² = {a:.3g}: Euler removes k_p·dt = "
                f"{gains.k_p * dt:.3g} /s of damping, more than k_v2 = {gains.k_v2:g} /s"
            )
        else:
            why = f"k_v2·dt = {b:.3g} >= 2 + k_p·dt²/2 = {2 + a / 2:.3g}"
        problems.append(
            f"heading loop unstable under explicit Euler at dt = {dt:g} s ({why}); "
            f"the amplitude grows by |λ| = {radius:.4f} per step{_mismatch(gains, law)}"
        )
    elif min(p.real for p in poles) < 0:
        problems.append(
            f"heading loop rings under explicit Euler at dt = {dt:g} s (a pole has negative "
            f"real part; √k_p·dt = {math.sqrt(a):.3g}): θ alternates about θ_d from step to step"
        )
    if delay and speed_radius >= 1.0:
        problems.append(
            f"speed loop unstable under explicit Euler{late}: |λ| = {speed_radius:.4f}"
            f"{_mismatch(gains, law)}"
        )
    elif delay:
        pass  # ringing of the delayed speed loop is not singled out
    elif gains.k_v1 * dt >= 2.0:
        problems.append(
            f"speed loop unstable under explicit Euler: k_v1·dt = {gains.k_v1 * dt:.3g} >= 2"
            f"{_mismatch(gains, law)}"
        )
    elif gains.k_v1 * dt > 1.0:
        problems.append(
            f"speed loop rings under explicit Euler: k_v1·dt = {gains.k_v1 * dt:.3g} > 1, "
            f"v overshoots v_d every step"
        )
    if warn:
        for p in problems:
            warnings.warn(p, EulerStabilityWarning, stacklevel=2)
    return LoopAnalysis(
        gains=law,
        effective=gains,
        mass_ratio=mass_ratio,
        inertia_ratio=inertia_ratio,
        delay=delay,
        dt=float(dt),
        natural_frequency=gains.natural_frequency,
        damping_ratio=gains.damping_ratio,
        speed_time_constant=gains.speed_time_constant,
        heading_poles=poles,
        euler_natural_frequency=w_e,
        euler_damping_ratio=z_e,
        speed_pole=speed_pole,
        speed_poles=speed_poles,
        warnings=tuple(problems),
    )


# ---------------------------------------------------------------------------------------
# The controller


class ProportionalDampingController(Policy):
    r"""The note's proportional-damping law as a policy for SimpleCar-v0.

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
    - ``cap_desired_speed``: cap v_d at ``max_speed`` (default False, the note's law).

    ## Methods
    - :meth:`forces`: the raw physical (f, τ), unclipped, shape ``(..., 2)``.
    - :meth:`predict`: SB3's ``PolicyPredictor`` signature; the normalised env action
      ``[f / max_force, τ / max_torque]`` clipped to [−1, 1] (float32), for one observation
      ``(8,)`` or a batch ``(N, 8)``, and ``None`` for the recurrent state.
    - :meth:`analyze`: :func:`analyze` of the gains at the env's dt.
    """

    # The task whose shipped presets from_preset reads.
    preset_task: str = ENV_ID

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
        presets of :attr:`preset_task`)."""
        return cls(load_gains(name, path, cls.preset_task), config, **kwargs)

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


# ---------------------------------------------------------------------------------------
# Obstacles: the law with an artificial potential field


@dataclass(frozen=True)
class Avoidance(ConfigFile):
    """The potential field that bends the law around obstacles (Khatib 1986), from the rays.

    Each ray k reading d_k < ``influence`` pushes away along its direction u_k with weight
    ``repulsion · (1 − d_k / influence)²``; the desired heading is that of
    ``ĝ − Σ_k weight_k · u_k`` (ĝ the unit vector to the goal), and the desired speed is
    capped by the clearance ahead, ``v_d ≤ brake · (d_ahead − car_radius)``, d_ahead the least
    reading within ±45° of the heading. Defaults: tuned on training seeds 10000..10999.
    """

    repulsion: float = 1.5  # weight of the field against the unit pull to the goal, >= 0
    influence: float = 60.0  # readings farther than this do not push, > 0 [cm]
    brake: float = 1.0  # speed allowed per cm of clearance ahead, > 0 [1/s]

    def __post_init__(self) -> None:
        check(self, "repulsion", number, ge=0.0)
        check(self, "influence", number, gt=0.0)
        check(self, "brake", number, gt=0.0)


class PotentialFieldController(ProportionalDampingController):
    """The note's law for SimpleCarObstacles-v0, its θ_d and v_d bent by :class:`Avoidance`.

    The rest is the law as :class:`ProportionalDampingController` has it, with the same
    gains. It is a local method: where the field and the goal's pull cancel (an obstacle
    squarely between car and goal, a narrow gap) it stalls or turns away, and the episode
    runs out of time; the benchmark reports how often.
    """

    preset_task = "SimpleCarObstacles-v0"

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


def make_controller(
    name: str,
    task: str = ENV_ID,
    config: EnvConfigLike = None,
    path: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> ProportionalDampingController:
    """The preset ``name`` of ``task``'s law (of the presets file ``path``, default the shipped
    one): the potential-field law on Obstacles."""
    gains = load_gains(name, path, task=task)
    if task_of(task).env_id == "SimpleCarObstacles-v0":
        return PotentialFieldController(gains, config, **kwargs)
    law = ProportionalDampingController(
        gains, resolve_config(config, task_of(task).config_class), **kwargs
    )
    if task_of(task).dict_observation:  # a goal task: its Box task's law, on that observation
        from agents.evaluate import OnGoalTask

        return OnGoalTask(law)  # type: ignore[return-value]  # it drives like the law
    return law
