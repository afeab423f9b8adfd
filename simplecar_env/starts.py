"""Episode starts of the reach task: a random start and goal, or the ones reset options give.

:func:`sample_car` draws a start at rest and a goal at least ``min_goal_distance`` away, both
in the spawn square, with one generator per car so that the vector env reproduces single envs
seeded the same way; :func:`parse_reset_options` checks ``reset(options=...)`` before anything
changes. Every draw takes bounded time (:func:`goal_beyond`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import OMEGA, STATE_DIM, THETA, V, X, Y
from simplecar_env.validate import echo

__all__ = [
    "GOAL_DRAWS",
    "farthest_goal_distance",
    "goal_beyond",
    "parse_reset_options",
    "sample_car",
]

# Rejection draws of a goal before sample_car constructs one directly. The draws are exactly
# the ones every published episode was made with. With the default config a draw misses with
# probability <= π·100² / 800² < 5 % (start at the centre), so all 64 miss with p < 1e-83.
GOAL_DRAWS = 64
# goal_beyond's solver: at most this many steps (bisection alone needs ~50 to reach a float's
# resolution, Newton ~5), stopping once a step moves less than this fraction of the square.
_SOLVER_STEPS = 100
_SOLVER_TOLERANCE = 1e-13


def sample_car(
    rng: np.random.Generator,
    config: EnvConfig,
    start: np.ndarray | None = None,
    goal: np.ndarray | None = None,
) -> np.ndarray:
    """A new episode's car row (x, y, θ, v, ω, gx, gy); what is not given is drawn from ``rng``.

    A drawn start is at rest with a uniform heading; a drawn goal is uniform over the points
    of the spawn square [-(L − margin), L − margin]² at least ``min_goal_distance`` from the
    start (a drawn start lies in that square too; a given one anywhere in the arena, with
    :func:`parse_reset_options` having checked that such a goal exists). One generator per
    car, so a vector env reproduces single envs seeded the same way.

    The goal is drawn by rejection, at most :data:`GOAL_DRAWS` times, then constructed
    directly by :func:`goal_beyond`; both are uniform over the same region, so the
    distribution is the same whichever ends it, and the time a reset takes is bounded.
    """
    inner = config.spawn_half_size
    # rng.random + affine maps in plain floats, not rng.uniform on arrays: the same
    # distribution at a fraction of the overhead, which matters when thousands of cars
    # autoreset in one vector step.
    if start is None and goal is None:  # the common case: one draw for both
        ux, uy, uth, ugx, ugy = rng.random(5).tolist()
    elif start is None:
        ux, uy, uth = rng.random(3).tolist()
    else:
        ugx, ugy = rng.random(2).tolist() if goal is None else (0.0, 0.0)
    if start is None:
        x, y = inner * (2.0 * ux - 1.0), inner * (2.0 * uy - 1.0)
        theta = math.pi * (2.0 * uth - 1.0)
        v = omega = 0.0
    else:
        x, y, theta, v, omega = start.tolist()
    if goal is not None:
        gx, gy = goal.tolist()
    else:
        r = config.min_goal_distance
        gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
        draws = 1
        while math.hypot(gx - x, gy - y) < r:
            if draws == GOAL_DRAWS:  # a hard config or start: construct it instead
                gx, gy = goal_beyond(rng, x, y, inner, r)
                break
            ugx, ugy = rng.random(2).tolist()
            gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
            draws += 1
    return np.array([x, y, theta, v, omega, gx, gy])


def farthest_goal_distance(config: EnvConfig, x: float, y: float) -> float:
    """Distance from (x, y) to the farthest point of the spawn square, its opposite corner [cm].

    Never less than √2·(L − margin), its value at the centre, which is what
    :class:`~simplecar_env.config.EnvConfig` requires ``min_goal_distance`` to stay below.
    """
    h = config.spawn_half_size
    return math.hypot(h + abs(x), h + abs(y))


def goal_beyond(
    rng: np.random.Generator, x: float, y: float, h: float, r: float
) -> tuple[float, float]:
    """A point uniform over the square [-h, h]² minus the open disk of radius r at (x, y).

    Inverse-transform sampling, without rejection: gx from its marginal (the density at gx is
    the length of that column outside the disk) by solving CDF(gx) = u on the exact CDF
    (Newton's method kept inside a bisection bracket, at most :data:`_SOLVER_STEPS` steps);
    then gy uniform on the column's part outside the disk. Two draws of ``rng``. The region
    must have positive area; where rounding defeats the construction (a region a few ulps
    wide) the farthest corner is returned, which always qualifies.
    """
    u_x, u_y = rng.random(2).tolist()
    top, bottom = h - y, -h - y  # the square's rows relative to the disk's centre
    left = _disk_quadrant(-h - x, top, r) - _disk_quadrant(-h - x, bottom, r)

    def cdf(t: float) -> float:  # area of the region left of the column at t
        inside = _disk_quadrant(t - x, top, r) - _disk_quadrant(t - x, bottom, r) - left
        return 2.0 * h * (t + h) - inside

    def column(t: float) -> tuple[float, float]:  # lengths of the column below, above the disk
        dx = t - x
        s = math.sqrt(r * r - dx * dx) if abs(dx) < r else 0.0
        return min(max(y - s, -h), h) + h, h - max(min(y + s, h), -h)

    total = cdf(h)
    target = u_x * total
    lo, hi = -h, h
    t = -h + 2.0 * h * u_x  # exact when the disk misses the square
    for _ in range(_SOLVER_STEPS):
        error = cdf(t) - target
        if error == 0.0:
            break
        if error < 0.0:
            lo = t
        else:
            hi = t
        slope = sum(column(t))  # the CDF's derivative
        step = t - error / slope if slope > 0.0 else lo - 1.0
        if not lo <= step <= hi:
            step = 0.5 * (lo + hi)  # Newton left the bracket: bisect
        converged = abs(step - t) <= _SOLVER_TOLERANCE * h
        t = step
        if converged:
            break
    gx = t
    below, above = column(gx)
    v = u_y * (below + above)
    gy = -h + v if v < below else h - above + (v - below)
    if not (total > 0.0 and below + above > 0.0 and math.hypot(gx - x, gy - y) >= r):
        gx, gy = -math.copysign(h, x), -math.copysign(h, y)
    return gx, gy


def _disk_quadrant(a: float, b: float, r: float) -> float:
    """Signed area of the disk of radius r at the origin inside the rectangle (0, 0)–(a, b).

    Negative when exactly one of a, b is; inclusion–exclusion over four of these gives the
    disk's area inside any axis-aligned rectangle.
    """
    sign = math.copysign(1.0, a) * math.copysign(1.0, b)
    a, b = min(abs(a), r), abs(b)
    if b >= r:
        return sign * _under_circle(a, r)
    tb = math.sqrt(r * r - b * b)  # where the circle crosses the height b
    if a <= tb:
        return sign * a * b
    return sign * (b * tb + _under_circle(a, r) - _under_circle(tb, r))


def _under_circle(t: float, r: float) -> float:
    """∫₀ᵗ √(r² − u²) du for 0 <= t <= r: the area under a quarter circle up to t."""
    return 0.5 * (t * math.sqrt(max(r * r - t * t, 0.0)) + r * r * math.asin(min(t / r, 1.0)))


def parse_reset_options(
    options: Mapping[str, Any] | None, config: EnvConfig
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Validate ``reset(options=...)``: ``start`` [x, y, θ, v, ω] and/or ``goal`` [gx, gy]."""
    if options is None:
        return None, None
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - {"start", "goal"})
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; valid: ['goal', 'start']")
    start = goal = None
    L = config.arena_half_size
    if options.get("start") is not None:
        start = _vector_option("start", options["start"], STATE_DIM)
        if abs(start[X]) > L or abs(start[Y]) > L:
            raise ValueError(f"reset option 'start' must lie in the arena [-{L}, {L}]²")
        if abs(start[V]) > config.car.max_speed:
            raise ValueError(
                f"reset option 'start': |v| must be <= max_speed {config.car.max_speed}"
            )
        if abs(start[OMEGA]) > config.car.max_turn_rate:
            raise ValueError(
                f"reset option 'start': |omega| must be <= max_turn_rate {config.car.max_turn_rate}"
            )
        start[THETA] = (start[THETA] + math.pi) % (2.0 * math.pi) - math.pi
    if options.get("goal") is not None:
        goal = _vector_option("goal", options["goal"], 2)
        if abs(goal[0]) > L or abs(goal[1]) > L:
            raise ValueError(f"reset option 'goal' must lie in the arena [-{L}, {L}]²")
    if start is not None and goal is None:
        # A validated config leaves every start in the arena a goal (farthest_goal_distance
        # >= √2·inner > min_goal_distance); this refuses, before anything changes, a start
        # that has none rather than drawing a goal from an empty region.
        farthest = farthest_goal_distance(config, start[X], start[Y])
        if farthest <= config.min_goal_distance:
            raise ValueError(
                f"reset option 'start' leaves no goal: no point of the spawn square is more "
                f"than {farthest:g} cm from it, min_goal_distance is "
                f"{config.min_goal_distance:g}; pass a 'goal' too"
            )
    return start, goal


def _vector_option(name: str, value: Any, size: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"reset option {name!r} must be {size} numbers, got {echo(value)}"
        ) from None
    if arr.shape != (size,):
        raise ValueError(f"reset option {name!r} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"reset option {name!r} must be finite, got {echo(value)}")
    return arr
