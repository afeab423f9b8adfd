"""The Obstacles task (SimpleCarObstacles-v0): reach the goal past M static disk obstacles.

A car row holds, after the state and the goal, the M obstacles::

    x, y, θ, v, ω | gx, gy | o0x, o0y, o0r, …, o(M−1)x, o(M−1)y, o(M−1)r

(a row with r = 0 holds no obstacle). The car is a disk of radius ``car_radius``; touching an
obstacle ends the episode. The observation appends R range readings (rays).

**A free path exists by construction.** Sampled obstacles are separated pairwise, and from
the walls, by more than the car's diameter plus ``clearance``: the car's centre may then be
anywhere in the arena outside the obstacles grown by ``car_radius``, a square minus disjoint
disks none of which touches its border, which is connected. The start and the goal keep
``car_radius + clearance`` from every obstacle, so both lie in it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from simplecar_env import reach
from simplecar_env.config import MAX_REWARD_WEIGHT, EnvConfig
from simplecar_env.dynamics import X, Y
from simplecar_env.reach import (
    CONTROL,
    IS_SUCCESS,
    LEAVING,
    MIRRORED_OBS,
    OBS_DIM,
    OBSERVATION,
    OUT_OF_BOUNDS,
    PROGRESS,
    SUCCESS,
    T_ARENA,
    T_CONTROL_W,
    T_GOAL_RADIUS,
    T_OUT_PENALTY,
    T_PROGRESS_W,
    T_SUCCESS_BONUS,
    T_TIME_PENALTY,
    TIME,
    VALUES,
    advance,
    base_bounds,
    first_non_finite,
    mirror_signs,
    observe_base,
    target_distance,
)
from simplecar_env.schema import Field, FieldList, OutputSchema
from simplecar_env.splitmix import splitmix_uniform
from simplecar_env.starts import (
    GOAL_DRAWS,
    check_option_keys,
    goal_beyond,
    parse_points,
    parse_start,
    sample_car,
)
from simplecar_env.task import GX, GY, Task
from simplecar_env.validate import check, echo, flag, integer, number

__all__ = [
    "OUTPUTS",
    "SPEC",
    "TASK",
    "ObstaclesConfig",
    "obstacle_rows",
    "straight_line_blocked",
]

MAX_OBSTACLES = 64
MAX_RAYS = 256
O0 = GY + 1  # obstacle m is (row[O0 + 3m], row[O0 + 3m + 1], row[O0 + 3m + 2])
PLACE_TRIES = 16  # tries per obstacle before it is left out
START_DRAWS = 1000  # starts drawn against obstacles given as a reset option


@dataclass(frozen=True)
class ObstaclesConfig(EnvConfig):
    """SimpleCar-v0's fields plus the obstacles, the car's size and the range sensor."""

    min_goal_distance: float = 300.0  # sampled goals are at least this far from the start [cm]
    max_episode_steps: int = 600  # truncation, <= 1e9 [steps]: 30 s
    num_obstacles: int = 8  # M disk obstacles per episode, in [0, 64]
    obstacle_radius_min: float = 30.0  # radii are uniform in [min, max], > 0 [cm]
    obstacle_radius_max: float = 60.0  # [cm]
    car_radius: float = 15.0  # the car is a disk of this radius, > 0 [cm]
    # Obstacles keep more than 2·car_radius + this apart and from the walls, and start and
    # goal keep car_radius + this from them [cm].
    clearance: float = 10.0
    num_rays: int = 16  # R range readings, ray k at 2πk/R from the heading, in [1, 256]
    ray_range: float = 300.0  # readings are capped here and divided by it, > 0 [cm]
    collision_penalty: float = 10.0  # paid on the step that touches an obstacle, <= 1e6
    render_rays: bool = True  # draw the rays in rendered frames

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self, "num_obstacles", integer, ge=0, le=MAX_OBSTACLES)
        check(self, "num_rays", integer, ge=1, le=MAX_RAYS)
        for name in ("obstacle_radius_min", "obstacle_radius_max", "car_radius", "ray_range"):
            check(self, name, number, gt=0.0)
        check(self, "clearance", number, ge=0.0)
        check(self, "collision_penalty", number, ge=0.0, le=MAX_REWARD_WEIGHT)
        check(self, "render_rays", flag)
        if self.obstacle_radius_max < self.obstacle_radius_min:
            raise ValueError(
                f"ObstaclesConfig.obstacle_radius_max ({self.obstacle_radius_max:g}) must be "
                f">= obstacle_radius_min ({self.obstacle_radius_min:g})"
            )
        room = self.arena_half_size - self.obstacle_radius_max - self.wall_gap
        if room <= 0.0:
            raise ValueError(
                "ObstaclesConfig: an obstacle of obstacle_radius_max "
                f"({self.obstacle_radius_max:g}) cannot keep 2·car_radius + clearance "
                f"({self.wall_gap:g}) from the walls of an arena of half size "
                f"{self.arena_half_size:g}"
            )
        if self.ray_range > 2.0 * self.goal_offset_bound:
            raise ValueError(
                f"ObstaclesConfig.ray_range ({self.ray_range:g}) must be at most "
                f"{2.0 * self.goal_offset_bound:g}, twice the arena's diagonal and more"
            )

    @property
    def wall_gap(self) -> float:
        """Obstacles keep more than this from each other and from the walls [cm]."""
        return 2.0 * self.car_radius + self.clearance


OBS_RAY0 = OBS_DIM


def observation(config: ObstaclesConfig) -> FieldList:
    rays = tuple(
        Field(
            f"ray_{k}",
            "",
            f"range at {360.0 * k / config.num_rays:g}° from the heading / ray_range",
        )
        for k in range(config.num_rays)
    )
    return FieldList((*OBSERVATION, *rays))


def observation_bounds(config: ObstaclesConfig) -> tuple[np.ndarray, np.ndarray]:
    high = base_bounds(config) + [1.0] * config.num_rays
    low = [-b for b in base_bounds(config)] + [0.0] * config.num_rays
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


OUTPUTS = OutputSchema(
    terms=(
        PROGRESS,
        TIME,
        CONTROL,
        SUCCESS,
        LEAVING,
        Field("collision", "reward", "−collision_penalty on the step that touches an obstacle"),
    ),
    values=VALUES,
    flags=(IS_SUCCESS, OUT_OF_BOUNDS, Field("collision", "", "touched an obstacle on this step")),
    terminal=("is_success", "out_of_bounds", "collision"),
    reset=("distance", "is_success"),
)
O_PROGRESS, O_TIME, O_CONTROL, O_SUCCESS_BONUS, O_OUT_PENALTY, O_COLLISION_PENALTY = map(
    OUTPUTS.term, ("progress", "time", "control", "success", "out_of_bounds", "collision")
)
O_DISTANCE, O_FORCE, O_TORQUE = map(OUTPUTS.value, ("distance", "force", "torque"))
O_IS_SUCCESS, O_OUT_OF_BOUNDS, O_COLLISION = map(
    OUTPUTS.flag, ("is_success", "out_of_bounds", "collision")
)
O_REWARD = OUTPUTS.reward
OUT_DIM = OUTPUTS.width

# SimpleCar-v0's parameters (reach.T_*), then these, then cos(2πk/R) for k < R, then sin.
OBSTACLE_PARAMS = (
    *reach.TASK_PARAMS,
    "collision_penalty",
    "car_radius",
    "ray_range",
    "num_obstacles",
    "num_rays",
)
T_COLLISION_PENALTY, T_CAR_RADIUS, T_RAY_RANGE, T_M, T_R = range(
    reach.TASK_PARAM_DIM, reach.TASK_PARAM_DIM + 5
)
T_RAYS = reach.TASK_PARAM_DIM + 5


def pack_params(config: ObstaclesConfig) -> np.ndarray:
    r = config.num_rays
    p = reach.pack_fields(config, OBSTACLE_PARAMS, 2 * r)
    angles = 2.0 * math.pi * np.arange(r) / r
    p[T_RAYS : T_RAYS + r] = np.cos(angles)
    p[T_RAYS + r :] = np.sin(angles)
    return p


def row_dim(config: ObstaclesConfig) -> int:
    return O0 + 3 * config.num_obstacles


def obstacle_rows(cars: np.ndarray) -> np.ndarray:
    """The obstacles of a car row (M, 3), or of rows (N, M, 3): a view."""
    flat = cars[..., O0:]
    return flat.reshape(*cars.shape[:-1], flat.shape[-1] // 3, 3)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _wall(x, dx, arena):
    """Distance along a ray from coordinate ``x`` with direction ``dx`` to the first of the
    lines ±``arena`` ahead of it (>= 0), +inf if none is; no branch, so it vectorises."""
    near = (-arena - x) / dx
    far = (arena - x) / dx
    lo = min(near, far)
    hi = max(near, far)
    return lo if lo >= 0.0 else (hi if hi >= 0.0 else math.inf)


@numba.njit(cache=True, inline="always")
def _scratch(p):
    """A kernel's buffers for one car at a time, float32: the rays' angles from the heading
    (cos, sin), their directions, their readings; and the indices of the obstacles in reach.

    float32 holds eight rays in a vector where float64 holds four: the ray code ran 1.15x
    faster (measured), and the observation is float32 anyway.
    """
    n_rays = int(p[T_R])
    cks = np.empty(n_rays, dtype=np.float32)
    sks = np.empty(n_rays, dtype=np.float32)
    for k in range(n_rays):
        cks[k] = p[T_RAYS + k]
        sks[k] = p[T_RAYS + n_rays + k]
    dxs = np.empty(n_rays, dtype=np.float32)
    dys = np.empty(n_rays, dtype=np.float32)
    ts = np.empty(n_rays, dtype=np.float32)
    return cks, sks, dxs, dys, ts, np.empty(int(p[T_M]), dtype=np.int64)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, scratch):
    """Car i's observation into ``obs``; returns whether it touches an obstacle.

    Ray k points along (cos(θ + 2πk/R), sin(θ + 2πk/R)) and reads the distance from the
    car's centre to the first wall or obstacle on it, capped at ``ray_range``, divided by it,
    computed in float32. Obstacles out of the rays' reach are culled by one squared distance
    each. ``scratch`` is :func:`_scratch`'s: the loops over rays then have no branches
    (selects, and numpy's division, where x / 0 is ±inf) and read and write contiguous
    arrays, so the compiler runs them several rays at a time (2.6x faster than a branch per
    ray and obstacle, measured).
    """
    cks, sks, dxs, dys, ts, nearby = scratch
    j = i * obs_dim
    observe_base(x, y, c, s, v, w, cars[i, GX], cars[i, GY], obs, j)
    n_rays = int(p[T_R])
    reach = p[T_RAY_RANGE]
    arena = p[T_ARENA]
    c32 = np.float32(c)
    s32 = np.float32(s)
    for k in range(n_rays):
        dxs[k] = c32 * cks[k] - s32 * sks[k]
        dys[k] = s32 * cks[k] + c32 * sks[k]
    if abs(x) <= arena and abs(y) <= arena:  # every step but an episode's last, if that
        # From inside, the wall a ray meets first is the one it points at in x (ax / |dx|
        # away) or in y, whichever is nearer: ax·|dy| < ay·|dx| picks it without dividing
        # twice (the ray code ran a quarter to a third faster than with four divisions,
        # measured).
        x32 = np.float32(x)
        y32 = np.float32(y)
        arena32 = np.float32(arena)
        reach32 = np.float32(reach)
        for k in range(n_rays):
            dx = dxs[k]
            dy = dys[k]
            ax = arena32 - (x32 if dx >= 0.0 else -x32)
            ay = arena32 - (y32 if dy >= 0.0 else -y32)
            adx = abs(dx)
            ady = abs(dy)
            # A tie (a ray along a wall the car sits on, or into a corner) goes to the axis
            # the ray moves along more, so the divisor is never 0.
            lhs = ax * ady
            rhs = ay * adx
            in_x = (lhs < rhs) | ((lhs == rhs) & (adx >= ady))
            t = (ax if in_x else ay) / (adx if in_x else ady)
            ts[k] = t if t < reach32 else reach32
    else:  # outside the arena (the step that ends the episode out of bounds)
        for k in range(n_rays):
            # The first wall the ray crosses, in x and in y: of the two lines x = ±L the
            # near one if it points back in, none if it points away (+inf); +inf for a ray
            # parallel to them.
            ts[k] = min(reach, _wall(x, dxs[k], arena), _wall(y, dys[k], arena))
    touching = False
    car_r = p[T_CAR_RADIUS]
    # The obstacles within reach, listed without a branch (a 50/50 branch per obstacle,
    # mispredicted half the time, cost more than the rays of the ones that remain).
    near = 0
    row = cars[i, O0:]  # a view: indexing it compiles tighter than cars[i, O0 + …]
    for m in range(int(p[T_M])):
        r = row[3 * m + 2]
        qx = row[3 * m] - x
        qy = row[3 * m + 1] - y
        q2 = qx * qx + qy * qy
        real = r > 0.0
        touching |= (q2 < (r + car_r) * (r + car_r)) & real
        nearby[near] = m
        near += real & (q2 < (reach + r) * (reach + r))
    zero = np.float32(0.0)
    reach32 = np.float32(reach)
    for q in range(near):
        m = nearby[q]
        r = row[3 * m + 2]
        qx = row[3 * m] - x
        qy = row[3 * m + 1] - y
        # < 0: the centre is inside it, every ray reads 0
        c2 = np.float32(qx * qx + qy * qy - r * r)
        inside = c2 < zero
        qx32 = np.float32(qx)
        qy32 = np.float32(qy)
        for k in range(n_rays):
            b = qx32 * dxs[k] + qy32 * dys[k]
            disc = b * b - c2
            t = max(b - np.sqrt(max(disc, zero)), zero)
            hit = (disc >= zero) & ((b >= zero) | inside)
            ts[k] = min(ts[k], t if hit else reach32)
    # Through a view of the car's rays: written as obs[j + OBS_RAY0 + k], the whole kernel ran
    # 10 % slower (measured).
    rays = obs[j + OBS_RAY0 : j + OBS_RAY0 + n_rays]
    for k in range(n_rays):
        rays[k] = ts[k] / reach32
    return touching


# numpy's error model (x / 0 is ±inf, no check) in every caller of the ray code: an inlined
# function takes its caller's.
@numba.njit(cache=True, error_model="numpy")
def observe_rows(cars, rows, obs, p):
    """The observations of cars ``rows`` into ``obs`` (N, 8 + R)."""
    flat = obs.reshape(-1)
    obs_dim = obs.shape[1]
    scratch = _scratch(p[0])
    for i in rows:
        th = cars[i, 2]
        _observe_obstacles(
            cars, i, cars[i, X], cars[i, Y], math.cos(th), math.sin(th), cars[i, 3], cars[i, 4],
            p[i], flat, obs_dim, scratch,
        )  # fmt: skip


@numba.njit(cache=True, inline="always", error_model="numpy")
def _transition_row(cars, act, p, obs, out, obs_dim, scratch, i):
    d_prev = target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = advance(cars, act, p, i)
    touching = _observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, scratch)
    d = target_distance(cars, i)
    arena = p[T_ARENA]
    success = d <= p[T_GOAL_RADIUS]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    collision = (not success) and touching
    progress = p[T_PROGRESS_W] * (d_prev - d)
    time_cost = -p[T_TIME_PENALTY]
    control = -p[T_CONTROL_W] * (a_f * a_f + a_t * a_t)
    bonus = p[T_SUCCESS_BONUS] if success else 0.0
    penalty = -p[T_OUT_PENALTY] if out_of_bounds else 0.0
    crash = -p[T_COLLISION_PENALTY] if collision else 0.0
    j = i * OUT_DIM
    out[j + O_PROGRESS] = progress
    out[j + O_TIME] = time_cost
    out[j + O_CONTROL] = control
    out[j + O_SUCCESS_BONUS] = bonus
    out[j + O_OUT_PENALTY] = penalty
    out[j + O_COLLISION_PENALTY] = crash
    out[j + O_REWARD] = progress + time_cost + control + bonus + penalty + crash
    out[j + O_DISTANCE] = d
    out[j + O_FORCE] = force
    out[j + O_TORQUE] = torque
    out[j + O_IS_SUCCESS] = 1.0 if success else 0.0
    out[j + O_OUT_OF_BOUNDS] = 1.0 if out_of_bounds else 0.0
    out[j + O_COLLISION] = 1.0 if collision else 0.0


@numba.njit(cache=True, error_model="numpy")
def transition(cars, action, p, obs, out):
    """Step every car (see :class:`~simplecar_env.task.Task`); -1 or the first bad car."""
    act = action.ravel()
    bad = first_non_finite(act)
    if bad >= 0:
        return bad
    n = cars.shape[0]
    obs_dim = obs.shape[0] // n
    scratch = _scratch(p[0])
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, obs_dim, scratch, i)
    return -1


_CHUNK = 256  # cars per scratch buffer in the threaded kernel


@numba.njit(cache=True, parallel=True, error_model="numpy")
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` over threads, in chunks of cars; the same results, bit for bit."""
    act = action.ravel()
    bad = first_non_finite(act)
    if bad >= 0:
        return bad
    n = cars.shape[0]
    obs_dim = obs.shape[0] // n
    for chunk in numba.prange((n + _CHUNK - 1) // _CHUNK):
        scratch = _scratch(p[0])
        for i in range(chunk * _CHUNK, min(n, (chunk + 1) * _CHUNK)):
            _transition_row(cars, act, p[i], obs, out, obs_dim, scratch, i)
    return -1


# -- layouts ----------------------------------------------------------------------------
# A reset takes one 64-bit draw of the car's generator and draws the rest of the episode from
# a SplitMix64 stream it seeds, in compiled code for every car at once: an autoreset then
# costs about a microsecond of Python per car, where numpy draws (a start, goal tries, the
# obstacles' uniforms) cost ~12 µs, and under random actions ~13 of 4,096 cars reset each
# step (measured). SplitMix64 (Steele, Lea & Flood 2014) passes BigCrush; each reset's stream
# is its own, seeded from the car's PCG64.
_LAYOUT_SALT = np.uint64(0xD1B54A32D192ED03)  # the obstacles' stream: seed ^ this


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
def _place_rows(seeds, rows, r_min, r_max, arena, gap, keep):
    """Each row's obstacles (columns O0 …) around its start and goal, from its seed.

    Obstacle 0 first tries to sit across the straight line start→goal (a quarter to three
    quarters along it, its centre off the line by at most 0.75 r), so that the line is
    usually blocked; every other try is uniform over the centres that keep ``gap`` from the
    walls. A try is kept if it keeps ``gap`` from every obstacle placed before it and
    ``keep`` (car_radius + clearance) plus its radius from the start and the goal; an
    obstacle with no such try in :data:`PLACE_TRIES` is left out (zeros).
    """
    m_count = (rows.shape[1] - O0) // 3
    for j in range(rows.shape[0]):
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


def parse_options(options: Mapping[str, Any] | None, config: ObstaclesConfig) -> tuple[Any, ...]:
    """``start``, ``goal`` and/or ``obstacles`` (at most M rows of x, y, r), checked.

    Returns (start, goal, obstacles); the obstacles padded to M rows with zeros. A start
    that touches a given obstacle is refused.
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
        from simplecar_env.starts import check_start_has_goal

        check_start_has_goal(start, config)
    return start, goal, obstacles


def _numeric(value: Any) -> np.ndarray | None:
    """``value`` as float64 if it is an array of real numbers (not bools, not strings)."""
    try:
        arr = np.array(value)
    except (TypeError, ValueError):
        return None
    return arr.astype(np.float64) if arr.dtype.kind in "fiu" else None


def sample_rows(
    rngs: Sequence[np.random.Generator], config: ObstaclesConfig, parsed: Any
) -> np.ndarray:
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
    )  # fmt: skip
    return rows


def sample(rng: np.random.Generator, config: ObstaclesConfig, parsed: Any) -> np.ndarray:
    """One episode's car row: :func:`sample_rows` for one generator."""
    return sample_rows([rng], config, parsed)[0]


def _sample_around(
    rng: np.random.Generator,
    config: ObstaclesConfig,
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


def mirror(config: ObstaclesConfig) -> tuple[np.ndarray, np.ndarray]:
    """S for this task: the base entries' signs, and ray k read as ray k + R/2 (R even)."""
    r = config.num_rays
    if r % 2:
        raise ValueError(
            f"the front/back mirror needs an even num_rays (ray k turns into ray k + R/2), got {r}"
        )
    perm = np.concatenate([np.arange(OBS_DIM), OBS_DIM + (np.arange(r) + r // 2) % r])
    return perm, mirror_signs(OBS_DIM + r, MIRRORED_OBS)


def scene(row: np.ndarray, config: ObstaclesConfig) -> dict[str, Any]:
    drawn: dict[str, Any] = {"obstacles": obstacle_rows(row), "car_radius": config.car_radius}
    if config.render_rays:
        p = pack_params(config)
        obs = np.empty((1, OBS_DIM + config.num_rays), dtype=np.float32)
        observe_rows(row[None, :], np.zeros(1, dtype=np.int64), obs, p[None, :])
        r = config.num_rays
        angles = row[2] + 2.0 * math.pi * np.arange(r) / r
        t = obs[0, OBS_DIM:].astype(np.float64) * config.ray_range
        drawn["rays"] = np.stack([row[X] + t * np.cos(angles), row[Y] + t * np.sin(angles)], axis=1)
    return drawn


TASK = Task(
    env_id="SimpleCarObstacles-v0",
    config_class=ObstaclesConfig,
    outputs=OUTPUTS,
    observation=observation,
    observation_bounds=observation_bounds,
    row_dim=row_dim,
    pack_params=pack_params,
    transition=transition,
    transition_parallel=transition_parallel,
    observe_rows=observe_rows,
    parse_options=parse_options,
    sample=sample,
    sample_rows=sample_rows,
    reset_outputs=reach.distance_reset(O_DISTANCE),
    mirror=mirror,
    scene=scene,
)

SPEC = r"""Drive the simple car to a goal past disk obstacles, sensing them: SimpleCarObstacles-v0.

    ## Description
    SimpleCar-v0's car, arena and action (:class:`~simplecar_env.env.SimpleCarEnv` has the
    tables), now a disk of radius ``car_radius`` (15 cm), and M static disk obstacles
    (``num_obstacles``, default 8, radii uniform in [30, 60] cm). Touching an obstacle ends
    the episode with a penalty. ``env.unwrapped.obstacles`` is the (M, 3) array of
    (x, y, r); a row with r = 0 is an obstacle left out (see Starting state).

    A collision-free path always exists for sampled layouts: obstacles keep more than
    ``2·car_radius + clearance`` (40 cm) from each other and from the walls, so the free
    space of the car's centre is connected, and start and goal lie in it.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: u = [f / max_force, τ / max_torque], as SimpleCar-v0.

    ## Observation space
    ``Box(low, high, (8 + R,), float32)``: SimpleCar-v0's eight entries, then R range
    readings (``num_rays``, default 16):

    | idx    | observation | bound  | meaning                                             |
    |--------|-------------|--------|-----------------------------------------------------|
    | 8 + k  | ray k       | [0, 1] | distance along θ + 2πk/R to the first obstacle or   |
    |        |             |        | wall, from the car's centre, capped at ``ray_range``|
    |        |             |        | (300 cm) and divided by it                          |

    Ray 0 (``obs[8]``) looks straight ahead; the rays turn counter-clockwise.

    ## Rewards
    ``reward = progress + time + control + success + out_of_bounds + collision``, each term
    in ``info["reward_terms"]``: SimpleCar-v0's five, and collision = ``−collision_penalty``
    (−10) on the step that touches an obstacle.

    ## Starting state
    SimpleCar-v0's start and goal, with ``min_goal_distance`` 300 cm. Then the obstacles:
    the first tries to sit across the straight line start→goal (a quarter to three quarters
    along it), the others uniform; each is drawn until it keeps clear of the walls, the
    obstacles before it, the start and the goal (``car_radius + clearance`` plus its radius),
    at most 16 times, and is left out (r = 0) if no try fits. A reset takes one 64-bit draw
    of the env's generator, which seeds the episode's own SplitMix64 stream for the start,
    the goal and the obstacles (compiled, for every car of a vector env at once). With the
    defaults the straight line is blocked in every episode of seeds 0–999
    (:func:`~simplecar_env.obstacles.straight_line_blocked`).
    ``reset(options={"start": ..., "goal": ..., "obstacles": [[x, y, r], ...]})`` sets any of
    them exactly: at most M obstacle rows (padded with empty ones); a start touching one is
    refused; a start or goal not given is drawn clear of them (1,000 tries, else the reset is
    refused and changes nothing). A given layout may have no free path: that is the
    caller's choice.

    ## Episode end
    - terminated, success: distance ≤ ``goal_radius`` (20 cm);
    - terminated, failure: |x| or |y| > L (500 cm), or touching an obstacle
      (``info["collision"]``);
    - truncated: by the registered ``max_episode_steps`` (600 steps = 30 s).

    ## Arguments
    As SimpleCar-v0, with :class:`~simplecar_env.obstacles.ObstaclesConfig`'s extra fields:

    | field                      | default | meaning                                   | limit    |
    |----------------------------|---------|-------------------------------------------|----------|
    | ``num_obstacles``          | 8       | M                                         | [0, 64]  |
    | ``obstacle_radius_min/max``| 30, 60  | radius range [cm]                         | > 0      |
    | ``car_radius``             | 15      | the car's radius [cm]                     | > 0      |
    | ``clearance``              | 10      | margin beyond the car's diameter [cm]     | >= 0     |
    | ``num_rays``               | 16      | R (even for the PPO mirror policy)        | [1, 256] |
    | ``ray_range``              | 300     | sensor range [cm]                         | > 0      |
    | ``collision_penalty``      | 10      | [reward]                                  | [0, 1e6] |
    | ``render_rays``            | true    | draw the rays                             |          |
    | ``min_goal_distance``      | 300     | as SimpleCar-v0 [cm]                      |          |
    | ``max_episode_steps``      | 600     | truncation [steps]                        |          |

    ## Info
    ``distance`` [cm], ``force``, ``torque``, ``is_success``, ``out_of_bounds``,
    ``collision``, ``reward_terms``; ``reset`` returns ``distance`` and ``is_success``.

    ## Version history
    - v0: initial release.
    """
