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
from collections.abc import Mapping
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
from simplecar_env.starts import check_option_keys, parse_points, parse_start, sample_car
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
# Tries per obstacle before it is left out. Every reset draws all of them at once, the same
# number whatever the layout: M · PLACE_TRIES · 3 uniforms.
PLACE_TRIES = 16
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


@numba.njit(cache=True, inline="always", error_model="numpy")
def _observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, dxs, dys, ts, nearby):
    """Car i's observation into ``obs``; returns whether it touches an obstacle.

    Ray k points along (cos(θ + 2πk/R), sin(θ + 2πk/R)) and reads the distance from the
    car's centre to the first wall or obstacle on it, capped at ``ray_range``, divided by it.
    Obstacles out of the rays' reach are culled by one squared distance each. ``dxs``,
    ``dys``, ``ts`` (R float64 each, the caller's) hold the ray directions and running
    distances: the loops over rays then have no branches (selects, and numpy's division,
    where x / 0 is ±inf) and read and write contiguous arrays, so the compiler runs them
    several rays at a time (2.6x faster than a branch per ray and obstacle, measured).
    """
    j = i * obs_dim
    observe_base(x, y, c, s, v, w, cars[i, GX], cars[i, GY], obs, j)
    n_rays = int(p[T_R])
    reach = p[T_RAY_RANGE]
    arena = p[T_ARENA]
    cos0 = T_RAYS
    sin0 = T_RAYS + n_rays
    for k in range(n_rays):
        ck = p[cos0 + k]
        sk = p[sin0 + k]
        dx = c * ck - s * sk
        dy = s * ck + c * sk
        dxs[k] = dx
        dys[k] = dy
        # The first wall the ray crosses, in x and in y: of the two lines x = ±L the nearer
        # one ahead (from inside, the one it points at; from outside, the near one if it
        # points back in, none if it points away); +inf for a ray parallel to them.
        ts[k] = min(reach, _wall(x, dx, arena), _wall(y, dy, arena))
    touching = False
    car_r = p[T_CAR_RADIUS]
    # The obstacles within reach, listed without a branch (a 50/50 branch per obstacle,
    # mispredicted half the time, cost more than the rays of the ones that remain).
    near = 0
    for m in range(int(p[T_M])):
        r = cars[i, O0 + 3 * m + 2]
        qx = cars[i, O0 + 3 * m] - x
        qy = cars[i, O0 + 3 * m + 1] - y
        q2 = qx * qx + qy * qy
        real = r > 0.0
        touching |= (q2 < (r + car_r) * (r + car_r)) & real
        nearby[near] = m
        near += real & (q2 < (reach + r) * (reach + r))
    for q in range(near):
        m = nearby[q]
        r = cars[i, O0 + 3 * m + 2]
        qx = cars[i, O0 + 3 * m] - x
        qy = cars[i, O0 + 3 * m + 1] - y
        c2 = qx * qx + qy * qy - r * r  # < 0: the centre is inside it, every ray reads 0
        inside = c2 < 0.0
        for k in range(n_rays):
            b = qx * dxs[k] + qy * dys[k]
            disc = b * b - c2
            t = max(b - math.sqrt(max(disc, 0.0)), 0.0)
            hit = (disc >= 0.0) & ((b >= 0.0) | inside)
            ts[k] = min(ts[k], t if hit else reach)
    r0 = j + OBS_RAY0
    for k in range(n_rays):
        obs[r0 + k] = ts[k] / reach
    return touching


# numpy's error model (x / 0 is ±inf, no check) in every caller of the ray code: an inlined
# function takes its caller's.
@numba.njit(cache=True, error_model="numpy")
def observe_rows(cars, rows, obs, p):
    """The observations of cars ``rows`` into ``obs`` (N, 8 + R)."""
    flat = obs.reshape(-1)
    obs_dim = obs.shape[1]
    dxs, dys, ts = np.empty(int(p[T_R])), np.empty(int(p[T_R])), np.empty(int(p[T_R]))
    nearby = np.empty(int(p[T_M]), dtype=np.int64)
    for i in rows:
        th = cars[i, 2]
        _observe_obstacles(
            cars, i, cars[i, X], cars[i, Y], math.cos(th), math.sin(th), cars[i, 3], cars[i, 4],
            p, flat, obs_dim, dxs, dys, ts, nearby,
        )  # fmt: skip


@numba.njit(cache=True, inline="always", error_model="numpy")
def _transition_row(cars, act, p, obs, out, obs_dim, dxs, dys, ts, nearby, i):
    d_prev = target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = advance(cars, act, p, i)
    touching = _observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, dxs, dys, ts, nearby)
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
    dxs, dys, ts = np.empty(int(p[T_R])), np.empty(int(p[T_R])), np.empty(int(p[T_R]))
    nearby = np.empty(int(p[T_M]), dtype=np.int64)
    for i in range(n):
        _transition_row(cars, act, p, obs, out, obs_dim, dxs, dys, ts, nearby, i)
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
        dxs, dys, ts = np.empty(int(p[T_R])), np.empty(int(p[T_R])), np.empty(int(p[T_R]))
        nearby = np.empty(int(p[T_M]), dtype=np.int64)
        for i in range(chunk * _CHUNK, min(n, (chunk + 1) * _CHUNK)):
            _transition_row(cars, act, p, obs, out, obs_dim, dxs, dys, ts, nearby, i)
    return -1


# -- layouts ----------------------------------------------------------------------------


@numba.njit(cache=True)
def _place(u, sx, sy, gx, gy, m_count, r_min, r_max, arena, gap, keep, out):
    """Obstacles into ``out`` (M, 3) from the uniforms ``u`` (M · PLACE_TRIES · 3).

    Obstacle 0 first tries to sit across the straight line start→goal (a quarter to three
    quarters along it, its centre off the line by at most 0.75 r), so that the line is
    usually blocked; every other try is uniform over the centres that keep ``gap`` from the
    walls. A try is kept if it keeps ``gap`` from every obstacle placed before it and
    ``keep`` (car_radius + clearance) plus its radius from the start and the goal; an
    obstacle with no such try is left out (zeros). Returns how many were placed.
    """
    placed = 0
    length = math.hypot(gx - sx, gy - sy)
    for m in range(m_count):
        for t in range(PLACE_TRIES):
            b = (m * PLACE_TRIES + t) * 3
            r = r_min + (r_max - r_min) * u[b + 2]
            if m == 0 and 2 * t < PLACE_TRIES and length > 0.0:
                f = 0.25 + 0.5 * u[b]
                off = 0.75 * r * (2.0 * u[b + 1] - 1.0)
                ox = sx + f * (gx - sx) - off * (gy - sy) / length
                oy = sy + f * (gy - sy) + off * (gx - sx) / length
            else:
                lim = arena - r - gap
                ox = lim * (2.0 * u[b] - 1.0)
                oy = lim * (2.0 * u[b + 1] - 1.0)
            if arena - abs(ox) - r <= gap or arena - abs(oy) - r <= gap:
                continue
            if math.hypot(ox - sx, oy - sy) <= r + keep or math.hypot(ox - gx, oy - gy) <= r + keep:
                continue
            ok = True
            for q in range(placed):
                if math.hypot(ox - out[q, 0], oy - out[q, 1]) <= r + out[q, 2] + gap:
                    ok = False
                    break
            if ok:
                out[placed, 0] = ox
                out[placed, 1] = oy
                out[placed, 2] = r
                placed += 1
                break
    for q in range(placed, m_count):
        out[q, 0] = 0.0
        out[q, 1] = 0.0
        out[q, 2] = 0.0
    return placed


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


def sample(rng: np.random.Generator, config: ObstaclesConfig, parsed: Any) -> np.ndarray:
    """An episode's car row: SimpleCar-v0's start and goal, then the obstacles around them.

    Drawn obstacles come from one block of M · PLACE_TRIES · 3 uniforms (:func:`_place`).
    With obstacles given, starts and goals not given are drawn until both keep
    ``car_radius + clearance`` from them (at most 1,000 tries; ``ValueError`` after).
    """
    start, goal, obstacles = parsed
    row = np.empty(row_dim(config))
    keep = config.car_radius + config.clearance
    if obstacles is None:
        row[:O0] = sample_car(rng, config, start, goal)
        m = config.num_obstacles
        u = rng.random(m * PLACE_TRIES * 3)
        layout = obstacle_rows(row)
        _place(
            u, row[X], row[Y], row[GX], row[GY], m, config.obstacle_radius_min,
            config.obstacle_radius_max, config.arena_half_size, config.wall_gap, keep, layout,
        )  # fmt: skip
        return row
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
        observe_rows(row[None, :], np.zeros(1, dtype=np.int64), obs, p)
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
    at most 16 times, and is left out (r = 0) if no try fits. The obstacles take the same
    M · 16 · 3 random numbers on every reset, whatever the layout. With the defaults the
    straight line is blocked in every episode of seeds 0–999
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
