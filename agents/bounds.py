"""Lower bounds on the time to goal: what no policy can beat, per task (:mod:`agents.suite`).

Per episode, in the env's own Euler steps (:func:`least_steps`), turning ignored (the car is
taken to face its target from the start):

- :func:`straight_line` (SimpleCar-v0 and Obstacles): full force from rest, capped at
  ``max_speed``, along the straight line to the goal circle (obstacles ignored too);
- :func:`straight_line_to_a_stop` (Arrive): the same, ending at no more than ``stop_speed``:
  full force, cruise at ``max_speed`` if reached, full brake on arrival at the goal circle;
- :func:`polyline` (Tour): full force along the waypoints' polyline, less the goal radius at
  each end of a leg (the first leg's end only), without slowing for the turns.

Each bound takes the task's env config and an :class:`~agents.evaluate.EvalResult` and returns
the per-episode step counts and a line saying how they were computed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.evaluate import EvalResult

__all__ = ["least_steps", "polyline", "straight_line", "straight_line_to_a_stop"]


def least_steps(
    distance: np.ndarray,
    accel: float,
    v_max: float,
    dt: float,
    v_end: float | None = None,
    limit: int = 100_000,
) -> np.ndarray:
    """Fewest env steps to cover ``distance`` [cm] from rest, in the env's own Euler steps.

    A step moves the car by its speed *before* the step's update (x_B = v·dt) and changes
    the speed by at most ``accel·dt``, capped at ``v_max``, so after n steps it has gone at
    most dt·Σ_{k<n} min(k·accel·dt, v_max) — and, to end at a speed of at most ``v_end``,
    also min(…, v_end + (n − k)·accel·dt). No policy covers the distance in fewer steps, in
    any direction (turning only costs). Returns the step counts; ``limit`` where even that
    many do not suffice.
    """
    s = np.asarray(distance, dtype=np.float64)
    longest = float(np.max(s, initial=0.0))
    n = 1
    while n < limit and _reach(n, accel, v_max, dt, v_end) < longest:
        n *= 2
    counts = np.arange(1, min(n, limit) + 1)
    reach = np.maximum.accumulate([_reach(int(k), accel, v_max, dt, v_end) for k in counts])
    # np.searchsorted: the first n whose reach is >= the distance (a hair of slack, so that
    # a distance reached exactly in floats is not pushed to the next step).
    first = np.searchsorted(reach, s - 1e-9 * np.maximum(s, 1.0), side="left")
    return np.where(first < len(counts), counts[np.minimum(first, len(counts) - 1)], limit)


def _reach(n: int, accel: float, v_max: float, dt: float, v_end: float | None) -> float:
    """The farthest n steps go from rest (see :func:`least_steps`) [cm]."""
    k = np.arange(n)
    speed = np.minimum(k * accel * dt, v_max)
    if v_end is not None:
        speed = np.minimum(speed, v_end + (n - k) * accel * dt)
    return float(dt * np.sum(speed))


def _car(config: Any) -> tuple[float, float, float]:
    car = config.car
    return car.max_force / car.mass, car.max_speed, car.dt


def straight_line(config: Any, result: EvalResult) -> tuple[np.ndarray, str]:
    """Full force along the straight line to the goal circle."""
    accel, v_max, dt = _car(config)
    steps = least_steps(result.straight_line - config.goal_radius, accel, v_max, dt)
    return steps, "full force along the straight line to the goal circle, turning ignored"


def straight_line_to_a_stop(config: Any, result: EvalResult) -> tuple[np.ndarray, str]:
    """Full force, then full brake to ``stop_speed``, along the straight line."""
    accel, v_max, dt = _car(config)
    stop = config.stop_speed
    steps = least_steps(result.straight_line - config.goal_radius, accel, v_max, dt, stop)
    how = (
        "full force, then full brake to stop_speed, along the straight line to the goal "
        "circle; turning ignored"
    )
    return steps, how


def polyline(config: Any, result: EvalResult) -> tuple[np.ndarray, str]:
    """Full force along the waypoints' polyline, each leg shortened in its goal circles."""
    accel, v_max, dt = _car(config)
    r = config.goal_radius
    layouts = result.layouts
    assert layouts is not None
    points = np.concatenate(
        [result.starts[:, None, :2], layouts[:, 1:].reshape(len(layouts), -1, 2)], axis=1
    )
    legs = np.linalg.norm(np.diff(points, axis=1), axis=2)
    shortened = legs - 2.0 * r
    shortened[:, 0] += r  # the first leg begins at the start, not in a goal circle
    path = np.sum(np.maximum(shortened, 0.0), axis=1)
    steps = least_steps(path, accel, v_max, dt)
    how = (
        "full force along the waypoints' polyline, each leg shortened by the goal radius "
        "at its ends in goal circles, turns ignored"
    )
    return steps, how
