"""The planner's compiled search (:mod:`agents.policies.mpc` is the policy around it).

MPPI in numba, one car per thread (``prange``), every candidate of that car in a loop: each
candidate is a residual on a time-optimal feedback prior (:func:`_prior`), rolled out through
:func:`simplecar_env.dynamics.integrate` (the function every env kernel steps its cars with),
scored by the time it predicts to finish (:func:`time_to_go` after the horizon), and the plan
moves to the softmin-weighted mean of the candidates. :func:`plan` is the entry point.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from simplecar_env.dynamics import (
    OMEGA,
    P_DT,
    P_INV_INERTIA,
    P_INV_MASS,
    P_MAX_FORCE,
    P_MAX_SPEED,
    P_MAX_TORQUE,
    P_MAX_TURN_RATE,
    THETA,
    V,
    X,
    Y,
    integrate,
)
from simplecar_env.splitmix import splitmix_uniform

__all__ = ["SETTINGS_ORDER", "legs", "plan", "time_to_go"]

# The order of the search's float settings in the array :func:`plan` takes.
SETTINGS_ORDER = (
    "noise", "temperature", "collision_cost", "out_of_bounds_cost", "control_weight",
    "heading_weight", "smoothing",
)  # fmt: skip


@numba.njit(cache=True, inline="always")
def time_to_go(distance, v0, accel, v_max, stop_speed):
    """A lower-bound-like estimate of the time [s] to drive ``distance`` [cm] in a straight
    line from speed ``v0``: full force to ``v_max`` (and, with a finite ``stop_speed``, full
    brake to it by the end). Turning is the heading term's; an overshoot that cannot be
    braked in time costs the time to brake and drive back."""
    t = 0.0
    if v0 < 0.0:  # stop first, having gone the wrong way
        t += -v0 / accel
        distance += v0 * v0 / (2.0 * accel)
        v0 = 0.0
    v0 = min(v0, v_max)
    if stop_speed >= v_max:
        peak = min(v_max, math.sqrt(v0 * v0 + 2.0 * accel * distance))
        if peak <= 0.0:
            return t
        run_up = (peak * peak - v0 * v0) / (2.0 * accel)
        return t + (peak - v0) / accel + max(distance - run_up, 0.0) / peak
    braking = (v0 * v0 - stop_speed * stop_speed) / (2.0 * accel)
    if v0 > stop_speed and braking > distance:
        return t + (v0 - stop_speed) / accel + 2.0 * (braking - distance) / v_max
    peak = min(v_max, math.sqrt((2.0 * accel * distance + v0 * v0 + stop_speed**2) / 2.0))
    peak = max(peak, v0, 1e-9)
    run_up = (peak * peak - v0 * v0) / (2.0 * accel)
    run_down = max(peak * peak - stop_speed * stop_speed, 0.0) / (2.0 * accel)
    cruise = max(distance - run_up - run_down, 0.0) / peak
    return t + (peak - v0) / accel + max(peak - stop_speed, 0.0) / accel + cruise


_SQRT12 = math.sqrt(12.0)


@numba.njit(cache=True, inline="always")
def _noise_pair(key):
    """(next key, two independent draws of mean 0 and variance 1): uniforms, scaled. MPPI
    needs only the spread; a uniform costs a fifth of a Box-Muller normal (no log, no sine)."""
    key, u1 = splitmix_uniform(key)
    key, u2 = splitmix_uniform(key)
    return key, _SQRT12 * (u1 - 0.5), _SQRT12 * (u2 - 0.5)


@numba.njit(cache=True, inline="always")
def _cost_to_go(x, y, theta, v, k, targets, legs, goal_r, stop_v, p, heading_weight):
    """The terminal cost: :func:`time_to_go` over the rest of the route from target k, plus
    the time to turn to face target k (or to put it behind) at the full turn rate, weighted."""
    gx = targets[k, 0]
    gy = targets[k, 1]
    dx = gx - x
    dy = gy - y
    d = math.sqrt(dx * dx + dy * dy)
    c = math.cos(theta)
    s = math.sin(theta)
    along = c * dx + s * dy
    error = math.atan2(-s * dx + c * dy, along)
    route = max(d - goal_r, 0.0) + legs[k]
    accel = p[P_MAX_FORCE] * p[P_INV_MASS]
    toward = v * along / d if d > 0.0 else v
    # The car drives either way along its axis: the turn to make is to face the target or
    # to put it straight behind, whichever is less.
    turn = min(abs(error), math.pi - abs(error))
    go = time_to_go(route, toward, accel, p[P_MAX_SPEED], stop_v)
    return go + heading_weight * turn / p[P_MAX_TURN_RATE]


@numba.njit(cache=True, inline="always")
def _prior(x, y, c, s, v, omega, gx, gy, goal_r, stop_v, p):
    """The feedback the candidates are residuals on (normalised force, torque): drive at full
    force towards the target, forwards or backwards whichever faces it more, braking on the
    curve v = √(2·a·d + stop²) where the task wants a stop; turn on the curve
    ω = √(2·α·|e|) (the fastest turn that can still stop on the heading)."""
    dx = gx - x
    dy = gy - y
    along = c * dx + s * dy
    error = math.atan2(-s * dx + c * dy, along)
    accel = p[P_MAX_FORCE] * p[P_INV_MASS]
    alpha = p[P_MAX_TORQUE] * p[P_INV_INERTIA]
    dt = p[P_DT]
    # Forwards or backwards, whichever is sooner from the speed the car has: driving at v
    # towards a far target, the run up from v to full speed costs (v_max − v)² / (2·a·v_max)
    # over the cruise, so going the other way costs 2·v / a more, against the turn it saves
    # (a fast car turns round rather than stops and reverses).
    behind = error - math.copysign(math.pi, error)
    direction = 1.0
    if (abs(error) - abs(behind)) / p[P_MAX_TURN_RATE] > 2.0 * v / accel:
        direction = -1.0
        error = behind
    want = p[P_MAX_SPEED]
    if stop_v < want:
        d = max(math.sqrt(dx * dx + dy * dy) - 0.5 * goal_r, 0.0)
        want = min(want, math.sqrt(2.0 * accel * d + stop_v * stop_v))
    force = (direction * want - v) / (accel * dt)
    turn = math.copysign(min(p[P_MAX_TURN_RATE], math.sqrt(2.0 * alpha * abs(error))), error)
    torque = (turn - omega) / (alpha * dt)
    return min(max(force, -1.0), 1.0), min(max(torque, -1.0), 1.0)


@numba.njit(cache=True, inline="always")
def _rollout(state, plan, noise, key, sample, p, targets, legs, k0, goal_r, stop_v, arena,
             obstacles, car_r, settings, candidate):  # fmt: skip
    """One candidate: ``plan`` plus noise (none for sample 0) clipped into ``candidate``,
    driven from ``state``; returns (key, cost [s])."""
    horizon = plan.shape[0]
    dt = p[P_DT]
    x, y, th, v, w = state[X], state[Y], state[THETA], state[V], state[OMEGA]
    c = math.cos(th)
    s = math.sin(th)
    k = k0
    last = targets.shape[0] - 1
    control_w = settings[4]
    beta = settings[6]
    fresh = math.sqrt(1.0 - beta * beta)
    cost = 0.0
    n1 = 0.0
    n2 = 0.0
    for h in range(horizon):
        if sample > 0:
            key, e1, e2 = _noise_pair(key)
            if h == 0:
                n1, n2 = e1, e2
            else:
                n1 = beta * n1 + fresh * e1
                n2 = beta * n2 + fresh * e2
        r_f = min(max(plan[h, 0] + noise * n1, -2.0), 2.0)
        r_t = min(max(plan[h, 1] + noise * n2, -2.0), 2.0)
        candidate[h, 0] = r_f
        candidate[h, 1] = r_t
        b_f, b_t = _prior(x, y, c, s, v, w, targets[k, 0], targets[k, 1], goal_r, stop_v, p)
        a_f = min(max(b_f + r_f, -1.0), 1.0)
        a_t = min(max(b_t + r_t, -1.0), 1.0)
        x, y, th, v, w, c, s = integrate(
            x, y, th, v, w, a_f * p[P_MAX_FORCE], a_t * p[P_MAX_TORQUE], p
        )
        cost += dt * (1.0 + control_w * (a_f * a_f + a_t * a_t))
        dx = targets[k, 0] - x
        dy = targets[k, 1] - y
        reached = dx * dx + dy * dy <= goal_r * goal_r
        if reached and k == last and abs(v) <= stop_v:
            for rest in range(h + 1, horizon):  # what follows the finish is never applied
                candidate[rest, 0] = plan[rest, 0]
                candidate[rest, 1] = plan[rest, 1]
            return key, cost
        if reached and k < last:
            k += 1
        touching = False
        for m in range(obstacles.shape[0]):
            r = obstacles[m, 2]
            qx = obstacles[m, 0] - x
            qy = obstacles[m, 1] - y
            touching |= (r > 0.0) & (qx * qx + qy * qy < (r + car_r) * (r + car_r))
        if touching or abs(x) > arena or abs(y) > arena:
            penalty = settings[2] if touching else settings[3]
            for rest in range(h + 1, horizon):
                candidate[rest, 0] = plan[rest, 0]
                candidate[rest, 1] = plan[rest, 1]
            return key, cost + penalty + (horizon - h - 1) * dt
    return key, cost + _cost_to_go(x, y, th, v, k, targets, legs, goal_r, stop_v, p, settings[5])


@numba.njit(cache=True, inline="always")
def _plan_car(i, states, params, targets, legs, current, goal_r, stop_v, arena, obstacles,
              car_r, plans, keys, settings, samples, iterations, first):  # fmt: skip
    horizon = plans.shape[1]
    noise = settings[0]
    temperature = settings[1]
    candidates = np.empty((samples, horizon, 2))
    costs = np.empty(samples)
    plan = plans[i]
    key = keys[i]
    for _ in range(iterations):
        for s in range(samples):
            key, costs[s] = _rollout(
                states[i], plan, noise, key, s, params[i], targets[i], legs[i], current[i],
                goal_r, stop_v, arena, obstacles[i], car_r, settings, candidates[s],
            )  # fmt: skip
        best = costs.min()
        total = 0.0
        for s in range(samples):
            costs[s] = math.exp(-(costs[s] - best) / temperature)
            total += costs[s]
        for h in range(horizon):
            a_f = 0.0
            a_t = 0.0
            for s in range(samples):
                a_f += costs[s] * candidates[s, h, 0]
                a_t += costs[s] * candidates[s, h, 1]
            plan[h, 0] = a_f / total
            plan[h, 1] = a_t / total
    x, y, th, v, w = states[i, X], states[i, Y], states[i, THETA], states[i, V], states[i, OMEGA]
    k = current[i]
    b_f, b_t = _prior(x, y, math.cos(th), math.sin(th), v, w, targets[i, k, 0], targets[i, k, 1],
                      goal_r, stop_v, params[i])  # fmt: skip
    first[i, 0] = min(max(b_f + plan[0, 0], -1.0), 1.0)
    first[i, 1] = min(max(b_t + plan[0, 1], -1.0), 1.0)
    for h in range(horizon - 1):  # warm start: the rest of the plan, a step on
        plan[h, 0] = plan[h + 1, 0]
        plan[h, 1] = plan[h + 1, 1]
    keys[i] = key


@numba.njit(cache=True, parallel=True)
def plan(states, params, targets, legs, current, goal_r, stop_v, arena, obstacles, car_r,
          plans, keys, settings, samples, iterations, active, first):  # fmt: skip
    for i in numba.prange(states.shape[0]):
        if not active[i]:
            first[i, 0] = 0.0
            first[i, 1] = 0.0
            continue
        _plan_car(i, states, params, targets, legs, current, goal_r, stop_v, arena, obstacles,
                  car_r, plans, keys, settings, samples, iterations, first)  # fmt: skip


def legs(targets: np.ndarray) -> np.ndarray:
    """(N, K): the route from target k's centre through every later target, each leg
    ``legs[:, k] = Σ_{j>k} ‖t_j − t_{j−1}‖``."""
    step = np.linalg.norm(np.diff(targets, axis=1), axis=2)  # (N, K − 1)
    tail = np.cumsum(step[:, ::-1], axis=1)[:, ::-1]
    return np.ascontiguousarray(np.concatenate([tail, np.zeros((len(targets), 1))], axis=1))
