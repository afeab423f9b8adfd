"""The Obstacles task's car row, parameter row and range sensor, compiled.

A car row holds, after the state and the goal, the M obstacles::

    x, y, θ, v, ω | gx, gy | o0x, o0y, o0r, …, o(M−1)x, o(M−1)y, o(M−1)r

(a row with r = 0 holds no obstacle: one that found no place, a slot past the episode's count
under ``min_obstacles``, the padding of given obstacles). The parameter row is SimpleCar-v0's
(:mod:`simplecar_env.kernel`'s ``T_*``), then the task's, then the R rays' directions.
:func:`observe_obstacles` writes the base observation and the R range readings of one car and
tells whether it touches an obstacle; :mod:`simplecar_env.obstacles` steps the cars with it.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env.dynamics import X, Y
from simplecar_env.task import GX, GY

__all__ = ["O0", "obstacle_rows", "observe_obstacles", "observe_rows", "pack_params", "scratch"]

O0 = GY + 1  # obstacle m is (row[O0 + 3m], row[O0 + 3m + 1], row[O0 + 3m + 2])
OBS_RAY0 = kernel.OBS_DIM  # ray k is observation entry OBS_RAY0 + k

# SimpleCar-v0's parameters (kernel.T_*), then these, then cos(2πk/R) for k < R, then sin.
OBSTACLE_PARAMS = (
    *kernel.BASE_PARAMS,
    "collision_penalty",
    "car_radius",
    "ray_range",
    "num_obstacles",
    "num_rays",
)
T_COLLISION_PENALTY, T_CAR_RADIUS, T_RAY_RANGE, T_M, T_R = range(
    kernel.BASE_PARAM_DIM, kernel.BASE_PARAM_DIM + 5
)
T_RAYS = kernel.BASE_PARAM_DIM + 5


def pack_params(config: Any) -> np.ndarray:
    """An :class:`~simplecar_env.obstacles.ObstaclesConfig`'s parameter row."""
    r = config.num_rays
    p = kernel.pack_fields(config, OBSTACLE_PARAMS, 2 * r)
    angles = 2.0 * math.pi * np.arange(r) / r
    p[T_RAYS : T_RAYS + r] = np.cos(angles)
    p[T_RAYS + r :] = np.sin(angles)
    return p


def row_dim(config: Any) -> int:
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
def scratch(p):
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
def observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, scratch):
    """Car i's observation into ``obs``; returns whether it touches an obstacle.

    Ray k points along (cos(θ + 2πk/R), sin(θ + 2πk/R)) and reads the distance from the
    car's centre to the first wall or obstacle on it, capped at ``ray_range``, divided by it,
    computed in float32. Obstacles out of the rays' reach are culled by one squared distance
    each. ``scratch`` is :func:`scratch`'s: the loops over rays then have no branches
    (selects, and numpy's division, where x / 0 is ±inf) and read and write contiguous
    arrays, so the compiler runs them several rays at a time (2.6x faster than a branch per
    ray and obstacle, measured).
    """
    cks, sks, dxs, dys, ts, nearby = scratch
    j = i * obs_dim
    kernel.observe_base(x, y, c, s, v, w, cars[i, GX], cars[i, GY], obs, j)
    n_rays = int(p[T_R])
    reach = p[T_RAY_RANGE]
    arena = p[kernel.T_ARENA]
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
    # mispredicted half the time, cost more than the rays of the ones that remain). An empty
    # slot (r = 0) is inert: `real` keeps it out of the touch test and out of the list, so
    # no ray and no collision ever sees it. Inert slots rather than a per-row count: the row
    # keeps one layout, M slots of (x, y, r), whatever an episode's count (min_obstacles),
    # which the views, the evaluator's layouts and the reset options read as they are; and
    # an empty slot costs this loop about a nanosecond a step (4096 cars, M = 8, all empty:
    # 104 ns a car-step against 94 for M = 0, measured).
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
    buffers = scratch(p[0])
    for i in rows:
        th = cars[i, 2]
        observe_obstacles(
            cars, i, cars[i, X], cars[i, Y], math.cos(th), math.sin(th), cars[i, 3], cars[i, 4],
            p[i], flat, obs_dim, buffers,
        )  # fmt: skip
