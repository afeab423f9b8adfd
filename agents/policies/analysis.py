"""The law's loops as the env integrates them: poles, stability bounds, overshoot.

The law (:mod:`agents.policies.law`) makes two linear loops, heading (ω_n = √k_p,
ζ = k_v2 / (2√k_p)) and speed (time constant 1/k_v1). Explicit Euler at step dt (what the env
integrates, in the model's order) turns the heading loop into
``[θ, ω] ← [[1, dt], [−k_p dt, 1 − k_v2 dt]] [θ, ω] + ...``, with characteristic polynomial
``λ² − (2 − k_v2 dt) λ + (1 − k_v2 dt + k_p dt²)``:

- its discriminant is ``dt² (k_v2² − 4 k_p)``, so k_v2 = 2√k_p stays exactly critically damped
  at any dt (double pole λ = 1 − √k_p·dt, no overshoot while √k_p·dt < 1);
- it is stable iff ``k_p·dt < k_v2 < 2/dt + k_p·dt/2``: Euler costs the loop k_p·dt of its
  damping, so ζ = 0 does not merely oscillate, its amplitude grows by ``√(1 + k_p dt²)`` per
  step (bounded in the env only by the turn-rate limit);
- the speed loop's pole is ``1 − k_v1 dt``: monotone for k_v1·dt ≤ 1, unstable from 2.

:func:`analyze` computes all of this and warns (:class:`EulerStabilityWarning`) when a gain
times dt leaves the stable range; :func:`critical_ratios` gives the lighter cars on which the
law's gains leave it.
"""

from __future__ import annotations

import cmath
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.policies.gains import Gains
from simplecar_env.config import EnvConfig
from simplecar_env.randomize import MAX_ACTION_DELAY
from simplecar_env.validate import integer, number

__all__ = [
    "EulerStabilityWarning",
    "LoopAnalysis",
    "analyze",
    "critical_ratios",
    "effective_gains",
]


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
