"""Episode layouts of the Obstacles task: its starts, goals and obstacles, and the reset
options that give them.

A reset takes one 64-bit draw of the car's generator and draws the rest of the episode from a
SplitMix64 stream it seeds, in compiled code for every car of a vector env at once, so that
the frequent autoresets of thousands of cars cost little Python (``benchmarks/bench_env.py``
has the numbers). SplitMix64 (Steele, Lea & Flood 2014) passes BigCrush; each reset's stream
is its own, seeded from the car's PCG64.

**A free path exists by construction.** Sampled obstacles are separated pairwise, and from
the walls, by more than the car's diameter plus ``clearance``: the car's centre may then be
anywhere in the arena outside the obstacles grown by ``car_radius``, a square minus disjoint
disks none of which touches its border, which is connected. The start and the goal keep
``car_radius + clearance`` from every obstacle, so both lie in it. An episode with fewer
obstacles (``min_obstacles``) places a prefix of the same sequence, so all of this holds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numba
import numpy as np

from simplecar_env.dynamics import X, Y
from simplecar_env.obstacle_sensing import O0, obstacle_rows, row_dim
from simplecar_env.splitmix import splitmix_uniform
from simplecar_env.starts import (
    GOAL_DRAWS,
    check_option_keys,
    check_start_has_goal,
    goal_beyond,
    parse_points,
    parse_start,
    sample_car,
)
from simplecar_env.task import GX, GY
from simplecar_env.validate import echo

__all__ = [
    "least_obstacles",
    "obstacle_count",
    "parse_options",
    "sample",
    "sample_rows",
    "straight_line_blocked",
]

PLACE_TRIES = 16  # tries per obstacle before it is left out
START_DRAWS = 1000  # starts drawn against obstacles given as a reset option
_LAYOUT_SALT = np.uint64(0xD1B54A32D192ED03)  # the obstacles' stream: seed ^ this
_COUNT_SALT = np.uint64(0x8CB92BA72F3D8DD7)  # the obstacle count's (min_obstacles): seed ^ this


@numba.njit(cache=True, inline="always")
def obstacle_count(seed, least, most):
    """An episode's obstacle count, uniform over the integers [least, most], from its seed.

    Its own stream (seed ^ :data:`_COUNT_SALT`), one draw: the start, the goal and the
    obstacles' streams are the ones an episode of ``most`` obstacles draws, so an episode
    of count c is the episode that ``num_obstacles = c`` gives for the same seed (its first
    c obstacles, the same start and goal). ``least == most`` draws nothing. The floor of
    u·n with u's 53 bits is uniform to within 2⁻⁵³ per count.
    """
    if least >= most:
        return most
    n = most - least + 1
    _, u = splitmix_uniform(seed ^ _COUNT_SALT)
    return least + min(int(u * n), n - 1)


@numba.njit(cache=True)
def _draw_starts(seeds, rows, inner, min_goal, tries):
    """Each row's start (at rest, uniform heading) and goal, from its seed's stream.

    SimpleCar-v0's distribution (:func:`~simplecar_env.starts.sample_car`): start uniform in
    the spawn square, goal uniform over its points at least ``min_goal`` away, by up to
    ``tries`` rejection draws. Returns which rows found none; the caller constructs theirs.
    """
    failed = np.zeros(rows.shape[0], dtype=np.bool_)
    for j in range(rows.shape[0]):
        state = seeds[j]
        state, ux = splitmix_uniform(state)
        state, uy = splitmix_uniform(state)
        state, uth = splitmix_uniform(state)
        x = inner * (2.0 * ux - 1.0)
        y = inner * (2.0 * uy - 1.0)
        rows[j, 0] = x
        rows[j, 1] = y
        rows[j, 2] = math.pi * (2.0 * uth - 1.0)
        rows[j, 3] = 0.0
        rows[j, 4] = 0.0
        failed[j] = True
        for _ in range(tries):
            state, ugx = splitmix_uniform(state)
            state, ugy = splitmix_uniform(state)
            gx = inner * (2.0 * ugx - 1.0)
            gy = inner * (2.0 * ugy - 1.0)
            if math.hypot(gx - x, gy - y) >= min_goal:
                rows[j, GX] = gx
                rows[j, GY] = gy
                failed[j] = False
                break
    return failed


@numba.njit(cache=True)
def _place_rows(seeds, rows, r_min, r_max, arena, gap, keep, least):
    """Each row's obstacles (columns O0 …) around its start and goal, from its seed.

    A row has M slots (``num_obstacles``); it places :func:`obstacle_count`'s number of
    obstacles, between ``least`` (``min_obstacles``; M: all of them) and M, and leaves the
    other slots empty.

    Obstacle 0 first tries to sit across the straight line start→goal (a quarter to three
    quarters along it, its centre off the line by at most 0.75 r), so that the line is
    usually blocked; every other try is uniform over the centres that keep ``gap`` from the
    walls. A try is kept if it keeps ``gap`` from every obstacle placed before it and
    ``keep`` (car_radius + clearance) plus its radius from the start and the goal; an
    obstacle with no such try in :data:`PLACE_TRIES` is left out (zeros).
    """
    slots = (rows.shape[1] - O0) // 3
    for j in range(rows.shape[0]):
        m_count = obstacle_count(seeds[j], least, slots)
        state = seeds[j] ^ _LAYOUT_SALT
        sx, sy, gx, gy = rows[j, 0], rows[j, 1], rows[j, GX], rows[j, GY]
        length = math.hypot(gx - sx, gy - sy)
        placed = 0
        for m in range(m_count):
            for t in range(PLACE_TRIES):
                state, u0 = splitmix_uniform(state)
                state, u1 = splitmix_uniform(state)
                state, u2 = splitmix_uniform(state)
                r = r_min + (r_max - r_min) * u2
                if m == 0 and 2 * t < PLACE_TRIES and length > 0.0:
                    f = 0.25 + 0.5 * u0
                    off = 0.75 * r * (2.0 * u1 - 1.0)
                    ox = sx + f * (gx - sx) - off * (gy - sy) / length
                    oy = sy + f * (gy - sy) + off * (gx - sx) / length
                else:
                    lim = arena - r - gap
                    ox = lim * (2.0 * u0 - 1.0)
                    oy = lim * (2.0 * u1 - 1.0)
                if arena - abs(ox) - r <= gap or arena - abs(oy) - r <= gap:
                    continue
                if (ox - sx) ** 2 + (oy - sy) ** 2 <= (r + keep) ** 2:
                    continue
                if (ox - gx) ** 2 + (oy - gy) ** 2 <= (r + keep) ** 2:
                    continue
                ok = True
                for q in range(placed):
                    b = O0 + 3 * q
                    apart = r + rows[j, b + 2] + gap
                    if (ox - rows[j, b]) ** 2 + (oy - rows[j, b + 1]) ** 2 <= apart * apart:
                        ok = False
                        break
                if ok:
                    b = O0 + 3 * placed
                    rows[j, b] = ox
                    rows[j, b + 1] = oy
                    rows[j, b + 2] = r
                    placed += 1
                    break
        for c in range(O0 + 3 * placed, rows.shape[1]):
            rows[j, c] = 0.0


def _clear_of(point: np.ndarray, obstacles: np.ndarray, keep: float) -> bool:
    """Whether (x, y) keeps ``keep`` plus each radius from every obstacle (r > 0)."""
    real = obstacles[obstacles[:, 2] > 0.0]
    return bool(np.all(np.hypot(*(real[:, :2] - point[:2]).T) > real[:, 2] + keep))


def parse_options(options: Mapping[str, Any] | None, config: Any) -> tuple[Any, ...]:
    """``start``, ``goal`` and/or ``obstacles`` (at most M rows of x, y, r), checked.

    Returns (start, goal, obstacles); the obstacles padded to M rows with zeros. A start
    that touches a given obstacle is refused. Any number of rows from 0 to M is taken,
    whatever ``min_obstacles``: that bounds the counts of drawn layouts, and a given layout
    is the caller's, as its free path is.
    """
    options = check_option_keys(options, ("goal", "obstacles", "start"))
    start = goal = obstacles = None
    if options.get("start") is not None:
        start = parse_start(options["start"], config)
    if options.get("goal") is not None:
        goal = parse_points("goal", options["goal"], (2,), config)
    if options.get("obstacles") is not None:
        given = _numeric(options["obstacles"])
        if given is not None and given.shape == (0,):
            given = given.reshape(0, 3)  # []: no obstacles at all
        if given is None or given.ndim != 2 or given.shape[1] != 3:
            raise ValueError(
                "reset option 'obstacles' must be rows of (x, y, r) [cm], got "
                f"{echo(options['obstacles'])}"
            )
        m = config.num_obstacles
        if len(given) > m:
            raise ValueError(
                f"reset option 'obstacles' has {len(given)} rows; num_obstacles is {m}"
            )
        if not np.all(np.isfinite(given)) or np.any(given[:, 2] < 0.0):
            raise ValueError("reset option 'obstacles' must be finite, with radii >= 0")
        L = config.arena_half_size
        if np.any(np.abs(given[:, :2]) > L):
            raise ValueError(f"reset option 'obstacles' must lie in the arena [-{L}, {L}]²")
        obstacles = np.zeros((m, 3))
        obstacles[: len(given)] = given
        if start is not None and not _clear_of(start, obstacles, config.car_radius):
            raise ValueError("reset option 'start' touches one of the given obstacles")
    if start is not None and goal is None:
        check_start_has_goal(start, config)
    return start, goal, obstacles


def _numeric(value: Any) -> np.ndarray | None:
    """``value`` as float64 if it is an array of real numbers (not bools, not strings)."""
    try:
        arr = np.array(value)
    except (TypeError, ValueError):
        return None
    return arr.astype(np.float64) if arr.dtype.kind in "fiu" else None


def sample_rows(rngs: Sequence[np.random.Generator], config: Any, parsed: Any) -> np.ndarray:
    """Episodes' car rows, row j from ``rngs[j]``: SimpleCar-v0's start and goal, then the
    obstacles around them.

    Each car's generator gives one 64-bit draw that seeds the rest (see "layouts" above):
    the start and the goal not given (goal tries: :data:`~simplecar_env.starts.GOAL_DRAWS`,
    then :func:`~simplecar_env.starts.goal_beyond` with the car's generator), then the
    obstacles. With obstacles given, starts and goals not given are drawn by
    :func:`~simplecar_env.starts.sample_car` until both keep ``car_radius + clearance``
    from them (at most 1,000 tries; ``ValueError`` after).
    """
    start, goal, obstacles = parsed
    rows = np.empty((len(rngs), row_dim(config)))
    if obstacles is not None:
        for j, rng in enumerate(rngs):
            rows[j] = _sample_around(rng, config, start, goal, obstacles)
        return rows
    seeds = np.array([rng.bit_generator.random_raw() for rng in rngs], dtype=np.uint64)
    if start is None and goal is None:
        inner = config.spawn_half_size
        failed = _draw_starts(seeds, rows, inner, config.min_goal_distance, GOAL_DRAWS)
        for j in np.flatnonzero(failed).tolist():  # a hard config: construct the goal
            x, y = float(rows[j, X]), float(rows[j, Y])
            rows[j, [GX, GY]] = goal_beyond(rngs[j], x, y, inner, config.min_goal_distance)
    else:
        for j, rng in enumerate(rngs):
            rows[j, :O0] = sample_car(rng, config, start, goal)
    _place_rows(
        seeds, rows, config.obstacle_radius_min, config.obstacle_radius_max,
        config.arena_half_size, config.wall_gap, config.car_radius + config.clearance,
        least_obstacles(config),
    )  # fmt: skip
    return rows


def least_obstacles(config: Any) -> int:
    """The fewest obstacles an episode draws: ``min_obstacles``, or M when it is None."""
    least = config.min_obstacles
    return config.num_obstacles if least is None else least


def sample(rng: np.random.Generator, config: Any, parsed: Any) -> np.ndarray:
    """One episode's car row: :func:`sample_rows` for one generator."""
    return sample_rows([rng], config, parsed)[0]


def _sample_around(
    rng: np.random.Generator,
    config: Any,
    start: np.ndarray | None,
    goal: np.ndarray | None,
    obstacles: np.ndarray,
) -> np.ndarray:
    """A row with the given obstacles: the start and goal not given drawn clear of them."""
    row = np.empty(row_dim(config))
    keep = config.car_radius + config.clearance
    row[O0:] = obstacles.ravel()
    for _ in range(START_DRAWS):
        row[:O0] = sample_car(rng, config, start, goal)
        if _clear_of(row[[X, Y]], obstacles, keep if start is None else config.car_radius) and (
            goal is not None or _clear_of(row[[GX, GY]], obstacles, keep)
        ):
            return row
        if start is not None and goal is not None:
            break
    raise ValueError(
        "reset option 'obstacles' leaves no clear start and goal; pass 'start' and 'goal' too"
    )


def straight_line_blocked(row: np.ndarray, car_radius: float) -> bool:
    """Whether the car, driven straight from its start to the goal, would touch an obstacle."""
    p, g = row[[X, Y]], row[[GX, GY]]
    seg = g - p
    length2 = float(seg @ seg)
    for ox, oy, r in obstacle_rows(row):
        if r <= 0.0:
            continue
        q = np.array([ox, oy]) - p
        f = min(max(float(q @ seg) / length2, 0.0), 1.0) if length2 > 0 else 0.0
        if math.hypot(*(q - f * seg)) < r + car_radius:
            return True
    return False
