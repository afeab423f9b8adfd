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
    "goal_from",
    "check_option_keys",
    "check_start_has_goal",
    "parse_points",
    "parse_reset_options",
    "parse_start",
    "sample_car",
    "wrap_heading",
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
        gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
        if math.hypot(gx - x, gy - y) < config.min_goal_distance:  # the first try failed
            gx, gy = goal_from(rng, config, x, y, GOAL_DRAWS - 1)
    return np.array([x, y, theta, v, omega, gx, gy])


def goal_from(
    rng: np.random.Generator, config: EnvConfig, x: float, y: float, tries: int = GOAL_DRAWS
) -> tuple[float, float]:
    """A goal uniform over the spawn square's points at least ``min_goal_distance`` from (x, y).

    :func:`sample_car`'s goal draw on its own (two draws per try, at most ``tries``, then
    :func:`goal_beyond`): what a tour chains from one waypoint to the next, and what
    :func:`sample_car` continues with, ``GOAL_DRAWS - 1`` tries, when its first try fails.
    """
    inner, r = config.spawn_half_size, config.min_goal_distance
    for _ in range(tries):
        ugx, ugy = rng.random(2).tolist()
        gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
        if math.hypot(gx - x, gy - y) >= r:
            return gx, gy
    return goal_beyond(rng, x, y, inner, r)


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
    then gy uniform on the column's part outside the disk. Two draws of ``rng``. The CDF is
    the area outside the disk itself, summed over the corners it lies in
    (:func:`_outside`), not the square's area less the disk's, which loses every digit when
    the region is a sliver (r within 1e-9 of the farthest corner's distance). The region must
    have positive area; where rounding still defeats the construction (a region a few ulps
    wide) a corner of the square at least r away is returned, drawn uniformly among those
    with a third draw (the farthest corner if none is, as for a region of no area).
    """
    u_x, u_y = rng.random(2).tolist()
    left, right = -h - x, h - x  # the square's columns and rows relative to the disk's centre
    bottom, top = -h - y, h - y

    def cdf(t: float) -> float:  # area of the region left of the column at t
        return _outside(left, t - x, bottom, top, r)

    def column(t: float) -> tuple[float, float]:  # lengths of the column below, above the disk
        dx = t - x
        if abs(dx) >= r:
            return min(max(y, -h), h) + h, h - max(min(y, h), -h)
        s = math.sqrt((r - dx) * (r + dx))
        # (−bottom) − s and top − s, as excess / sum: precise where the disk nearly fills it.
        below = max(_excess(bottom, dx, r), 0.0) / (s - bottom) if bottom < 0.0 else 0.0
        above = max(_excess(top, dx, r), 0.0) / (top + s) if top > 0.0 else 0.0
        return min(below, 2.0 * h), min(above, 2.0 * h)

    total = _outside(left, right, bottom, top, r)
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
        gx, gy = _corner_beyond(rng, x, y, h, r)
    return gx, gy


def _corner_beyond(
    rng: np.random.Generator, x: float, y: float, h: float, r: float
) -> tuple[float, float]:
    """A corner of [-h, h]² at least r from (x, y), uniform among those; else the farthest."""
    corners = [(cx, cy) for cx in (-h, h) for cy in (-h, h)]
    far = [(cx, cy) for cx, cy in corners if math.hypot(cx - x, cy - y) >= r]
    if not far:
        return -math.copysign(h, x), -math.copysign(h, y)
    return far[int(rng.integers(len(far)))]


def _outside(u1: float, u2: float, w1: float, w2: float, r: float) -> float:
    """Area of the rectangle [u1, u2] × [w1, w2] outside the disk of radius r at the origin.

    The rectangle is cut along the axes into parts, each folded into the first quadrant (the
    disk is symmetric), and each part's area by inclusion–exclusion over
    :func:`_corner_outside`. None of its four terms exceeds the one at the part's far corner,
    itself the area outside the disk near that corner: so the error stays relative to the
    area outside the disk, however small, rather than to the square's.
    """
    area = 0.0
    for a1, a2 in _folded(u1, u2):
        for b1, b2 in _folded(w1, w2):
            area += (
                _corner_outside(a2, b2, r)
                - _corner_outside(a1, b2, r)
                - _corner_outside(a2, b1, r)
                + _corner_outside(a1, b1, r)
            )
    return max(area, 0.0)


def _folded(lo: float, hi: float) -> list[tuple[float, float]]:
    """[lo, hi] cut at 0, its parts mirrored onto [0, ∞) as (low, high) pairs."""
    if lo >= 0.0:
        return [(lo, hi)]
    if hi <= 0.0:
        return [(-hi, -lo)]
    return [(0.0, -lo), (0.0, hi)]


def _corner_outside(a: float, b: float, r: float) -> float:
    """Area of [0, a] × [0, b] (a, b >= 0) outside the disk of radius r at the origin.

    The region between the circle's arc, from P1 (on the top or left side) to P2 (on the
    right or bottom side), and the rectangle's far corner: the polygon P1 … P2 that the
    rectangle's sides close, less the circular segment between the chord P1P2 and the arc.
    Each term is computed without cancellation (the chord's sides as excess / sum, the
    segment by its series when short), so a sliver comes out as precise as its inputs
    allow, where ab − (the disk's part) would be all rounding error.
    """
    if a <= 0.0 or b <= 0.0:
        return 0.0
    excess = _excess(a, b, r)  # a² + b² − r², > 0 iff the corner is outside the disk
    if excess <= 0.0:
        return 0.0
    if a < r and b < r:  # P1 = (u0, b), P2 = (a, w0): the triangle with the corner
        du = excess / (a + math.sqrt((r - b) * (r + b)))  # a − u0
        dw = excess / (b + math.sqrt((r - a) * (r + a)))  # b − w0
        polygon = 0.5 * du * dw
    elif a < r:  # P1 = (0, r), P2 = (a, w0): the trapezoid (0, r), (0, b), (a, b), (a, w0)
        du = a
        dw = a * a / (r + math.sqrt((r - a) * (r + a)))  # r − w0
        polygon = 0.5 * a * ((b - r) + (b - r + dw))
    elif b < r:  # P1 = (u0, b), P2 = (r, 0): the trapezoid (u0, b), (a, b), (a, 0), (r, 0)
        du = b * b / (r + math.sqrt((r - b) * (r + b)))  # r − u0
        polygon = 0.5 * b * ((a - r + du) + (a - r))
        dw = b
    else:  # P1 = (0, r), P2 = (r, 0): the rectangle less the triangle under the chord
        return a * b - 0.25 * math.pi * r * r
    return max(polygon - _segment(math.hypot(du, dw), r), 0.0)


def _segment(chord: float, r: float) -> float:
    """Area between a chord of length ``chord`` of the circle of radius r and its arc."""
    phi = 2.0 * math.asin(min(0.5 * chord / r, 1.0))  # the angle the chord subtends
    if phi < 0.1:  # φ − sin φ by its series: the difference cancels for a short chord
        p2 = phi * phi
        excess = phi * p2 / 6.0 * (1.0 - p2 / 20.0 * (1.0 - p2 / 42.0 * (1.0 - p2 / 72.0)))
    else:
        excess = phi - math.sin(phi)
    return 0.5 * r * r * excess


def _excess(a: float, b: float, r: float) -> float:
    """a² + b² − r², within ~1e-9 of its value, correctly rounded where it nearly cancels.

    Where it is within 1e-6·r² of zero (a point near the circle), each square is split
    exactly into two floats (Dekker's product by Veltkamp's split) and the six summed
    exactly; elsewhere the plain sum's rounding (<= 3 ulps of a² + b² + r²) is already that
    small, at a fraction of the cost.
    """
    plain = a * a + b * b - r * r
    if abs(plain) > 1e-6 * r * r:
        return plain
    return math.fsum((*_square(a), *_square(b), *(-p for p in _square(r))))


def _square(a: float) -> tuple[float, float]:
    """(hi, lo) with hi + lo = a² exactly."""
    hi = a * a
    c = 134217729.0 * a  # 2^27 + 1: splits a into two 26-bit halves
    big = c - (c - a)
    small = a - big
    lo = ((big * big - hi) + 2.0 * big * small) + small * small
    return hi, lo


def check_option_keys(options: Any, valid: tuple[str, ...]) -> Mapping[str, Any]:
    """``reset(options=...)`` as a mapping (None: empty) with no key outside ``valid``."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(map(str, options)) - set(valid))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; valid: {sorted(valid)}")
    return options


def parse_start(value: Any, config: EnvConfig) -> np.ndarray:
    """The reset option ``start`` [x, y, θ, v, ω], checked; a heading wrapped into [-π, π)."""
    start = vector_option("start", value, STATE_DIM)
    L = config.arena_half_size
    if abs(start[X]) > L or abs(start[Y]) > L:
        raise ValueError(f"reset option 'start' must lie in the arena [-{L}, {L}]²")
    if abs(start[V]) > config.car.max_speed:
        raise ValueError(f"reset option 'start': |v| must be <= max_speed {config.car.max_speed}")
    if abs(start[OMEGA]) > config.car.max_turn_rate:
        raise ValueError(
            f"reset option 'start': |omega| must be <= max_turn_rate {config.car.max_turn_rate}"
        )
    start[THETA] = wrap_heading(start[THETA])
    return start


def parse_points(name: str, value: Any, shape: tuple[int, ...], config: EnvConfig) -> np.ndarray:
    """A reset option of points [cm] (the last axis x, y) of ``shape``, each in the arena."""
    points = vector_option(name, value, shape)
    L = config.arena_half_size
    if np.any(np.abs(points) > L):
        raise ValueError(f"reset option {name!r} must lie in the arena [-{L}, {L}]²")
    return points


def check_start_has_goal(start: np.ndarray, config: EnvConfig) -> None:
    """Refuse a ``start`` from which no goal can be drawn, before anything changes.

    A validated config leaves every start in the arena a goal (farthest_goal_distance >=
    √2·inner > min_goal_distance); this guards the invariant rather than drawing a goal from
    an empty region.
    """
    farthest = farthest_goal_distance(config, start[X], start[Y])
    if farthest <= config.min_goal_distance:
        raise ValueError(
            f"reset option 'start' leaves no goal: no point of the spawn square is more "
            f"than {farthest:g} cm from it, min_goal_distance is "
            f"{config.min_goal_distance:g}; pass a 'goal' too"
        )


def parse_reset_options(
    options: Mapping[str, Any] | None, config: EnvConfig
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Validate ``reset(options=...)``: ``start`` [x, y, θ, v, ω] and/or ``goal`` [gx, gy].

    Both are returned as given, as float64 arrays, except a heading outside [-π, π), which
    is wrapped into it (:func:`wrap_heading`).
    """
    if options is None:
        return None, None
    options = check_option_keys(options, ("goal", "start"))
    start = goal = None
    if options.get("start") is not None:
        start = parse_start(options["start"], config)
    if options.get("goal") is not None:
        goal = parse_points("goal", options["goal"], (2,), config)
    if start is not None and goal is None:
        check_start_has_goal(start, config)
    return start, goal


def wrap_heading(theta: float) -> float:
    """``theta`` itself if it lies in [-π, π), else the angle equal to it modulo 2π there.

    A heading already in range is kept bit for bit (wrapping it anyway moves it by an ulp:
    0.1 would become 0.10000000000000009). The wrap formula alone rounds a value just below
    -π up to +π, so that case is mapped to -π.
    """
    if -math.pi <= theta < math.pi:
        return theta
    wrapped = (theta + math.pi) % (2.0 * math.pi) - math.pi  # in [-π, π] after rounding
    return -math.pi if wrapped >= math.pi else wrapped


def vector_option(name: str, value: Any, size: int | tuple[int, ...]) -> np.ndarray:
    shape = (size,) if isinstance(size, int) else size
    try:
        arr = np.array(value)
        if arr.dtype.kind not in "fiu":  # bools and numeric strings are not coordinates
            raise TypeError
        arr = arr.astype(np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"reset option {name!r} must be an array of numbers of shape {shape}, got {echo(value)}"
        ) from None
    if arr.shape != shape:
        raise ValueError(f"reset option {name!r} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"reset option {name!r} must be finite, got {echo(value)}")
    return arr
