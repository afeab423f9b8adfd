"""The Tour task (SimpleCarTour-v0): visit K goal points in order.

A car row holds, after the state and the current target (:data:`~simplecar_env.task.GX`,
``GY``), the index k of the current waypoint and the K waypoints::

    x, y, θ, v, ω | gx, gy | k | w0x, w0y, …, w(K−1)x, w(K−1)y

The target switches to the next waypoint on the step that comes within ``goal_radius`` of
the current one; reaching the last is success.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env.config import MAX_REWARD_WEIGHT, EnvConfig
from simplecar_env.dynamics import STATE_DIM, X, Y
from simplecar_env.schema import Field, FieldList, OutputSchema
from simplecar_env.settings import limits_table, setting
from simplecar_env.starts import (
    check_option_keys,
    check_start_has_goal,
    goal_from,
    parse_points,
    parse_start,
    sample_car,
)
from simplecar_env.task import GX, GY, View

__all__ = ["OUTPUTS", "SPEC", "TASK", "TourConfig", "waypoints"]

MAX_WAYPOINTS = 64
# The most waypoints a tour can have after its first: a cap that does not depend on
# num_waypoints, so a config is valid or not by itself (a lookahead past the tour's end only
# repeats its last waypoint).
MAX_LOOKAHEAD = MAX_WAYPOINTS - 1
TK = GY + 1  # the current waypoint's index k, a whole float
W0 = TK + 1  # waypoint j is (row[W0 + 2j], row[W0 + 2j + 1])


@dataclass(frozen=True)
class TourConfig(EnvConfig):
    """SimpleCar-v0's fields plus the tour's; ``goal_radius`` is each waypoint's radius and
    ``min_goal_distance`` the least distance from the start to the first waypoint and between
    consecutive ones."""

    max_episode_steps: int = 800  # 40 s for the tour (the declaration is EnvConfig's)
    num_waypoints: int = setting(5, "K waypoints, visited in order", ge=1, le=MAX_WAYPOINTS)
    waypoint_bonus: float = setting(
        2.0, "paid on reaching each waypoint but the last", unit="reward", ge=0.0,
        le=MAX_REWARD_WEIGHT,
    )  # fmt: skip
    lookahead: int = setting(
        1, "waypoints after the current one the observation shows (past the last: the last)",
        ge=1, le=MAX_LOOKAHEAD,
    )  # fmt: skip


# The observation: the base entries, then `lookahead` (dx, dy) pairs, then waypoints_left.
# These indices are the first pair's, and waypoints_left's at the default lookahead 1
# (:func:`left_index` in general).
OBS_NEXT_DX, OBS_NEXT_DY, OBS_LEFT = range(kernel.OBS_DIM, kernel.OBS_DIM + 3)
LEFT = Field("waypoints_left", "", "waypoints not yet reached, the current one included")


def lookahead_fields(n: int) -> tuple[Field, Field]:
    """The (dx, dy) fields of the n-th waypoint after the current one (n >= 1): the first
    keeps its lookahead-1 names, ``next_dx_body`` and ``next_dy_body``; the n-th is
    ``next<n>_dx_body`` and ``next<n>_dy_body``."""
    if n == 1:
        which, past, name = "the waypoint after the current one", "the last: itself", "next"
    else:
        which, name = f"the waypoint {n} after the current one", f"next{n}"
        past = "past the last waypoint: the last"
    return (
        Field(f"{name}_dx_body", "cm", f"{which}, + ahead ({past})"),
        Field(f"{name}_dy_body", "cm", f"{which}, + left"),
    )


def observation(config: TourConfig) -> FieldList:
    """The base entries, ``lookahead`` waypoint offsets, then ``waypoints_left``."""
    ahead = [f for n in range(1, config.lookahead + 1) for f in lookahead_fields(n)]
    return FieldList((*kernel.OBSERVATION, *ahead, LEFT))


def left_index(config: TourConfig) -> int:
    """``waypoints_left``'s index in the observation: its last entry, 8 + 2·lookahead."""
    return kernel.OBS_DIM + 2 * config.lookahead


OUTPUTS = OutputSchema(
    terms=(
        Field("progress", "reward", "progress_weight · (d_prev − d) to the step's target"),
        kernel.TIME,
        kernel.CONTROL,
        Field("waypoint", "reward", "+waypoint_bonus on reaching a waypoint but the last"),
        Field("success", "reward", "+success_bonus on reaching the last waypoint"),
        kernel.LEAVING,
    ),
    values=(
        Field("distance", "cm", "distance to the current waypoint after the step"),
        *kernel.VALUES[1:],
    ),
    flags=(
        Field("is_success", "", "reached the last waypoint on this step"),
        kernel.OUT_OF_BOUNDS,
        Field("reached_waypoint", "", "reached a waypoint (the last included) on this step"),
    ),
    counts=(Field("waypoint", "", "index of the current waypoint, 0 … K − 1"),),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success", "waypoint"),
)
FINISH = kernel.finish_columns(OUTPUTS)
O_REACHED = OUTPUTS.flag("reached_waypoint")
O_WAYPOINT = OUTPUTS.count("waypoint")
OUT_DIM = OUTPUTS.width

# SimpleCar-v0's parameters (kernel.T_*), then these.
TOUR_PARAMS = (*kernel.BASE_PARAMS, "waypoint_bonus", "num_waypoints", "lookahead")
T_WAYPOINT_BONUS, T_K, T_LOOKAHEAD = range(kernel.BASE_PARAM_DIM, kernel.BASE_PARAM_DIM + 3)


def pack_params(config: TourConfig) -> np.ndarray:
    return kernel.pack_fields(config, TOUR_PARAMS)


def row_dim(config: TourConfig) -> int:
    return W0 + 2 * config.num_waypoints


def waypoints(cars: np.ndarray) -> np.ndarray:
    """The waypoints of a car row (K, 2), or of rows (N, K, 2): a view."""
    flat = cars[..., W0:]
    return flat.reshape(*cars.shape[:-1], flat.shape[-1] // 2, 2)


def observation_bounds(config: TourConfig) -> tuple[np.ndarray, np.ndarray]:
    ahead = [config.goal_offset_bound] * (2 * config.lookahead)
    high = kernel.base_bounds(config) + ahead + [config.num_waypoints]
    # waypoints_left is in [1, K]; the low bound 0 keeps the Box non-degenerate at K = 1.
    low = [-b for b in high[:-1]] + [0.0]
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


@numba.njit(cache=True, inline="always")
def _observe_tour(cars, i, x, y, c, s, v, w, p, obs):
    k = int(cars[i, TK])
    last = int(p[T_K]) - 1
    ahead = int(p[T_LOOKAHEAD])
    left = kernel.OBS_DIM + 2 * ahead  # waypoints_left, the last entry
    j = i * (left + 1)
    kernel.observe_base(x, y, c, s, v, w, cars[i, GX], cars[i, GY], obs, j)
    for n in range(ahead):  # the waypoints after the current one; past the last, the last
        nk = min(k + 1 + n, last)
        dx = cars[i, W0 + 2 * nk] - x
        dy = cars[i, W0 + 2 * nk + 1] - y
        obs[j + OBS_NEXT_DX + 2 * n] = c * dx + s * dy
        obs[j + OBS_NEXT_DY + 2 * n] = -s * dx + c * dy
    obs[j + left] = last + 1 - k


@numba.njit(cache=True)
def observe_rows(cars, rows, obs, p):
    """The observations of cars ``rows`` into ``obs`` (N, 8 + 2·lookahead + 1)."""
    flat = obs.reshape(-1)
    for i in rows:
        th = cars[i, 2]
        _observe_tour(
            cars, i, cars[i, X], cars[i, Y], math.cos(th), math.sin(th), cars[i, 3], cars[i, 4],
            p[i], flat,
        )  # fmt: skip


@numba.njit(cache=True, inline="always")
def _transition_row(cars, act, p, obs, out, i):
    d_prev = kernel.target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    d = kernel.target_distance(cars, i)
    k = int(cars[i, TK])
    last = int(p[T_K]) - 1
    reached = d <= p[kernel.T_GOAL_RADIUS]
    success = reached and k == last
    arena = p[kernel.T_ARENA]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    j = i * OUT_DIM
    # Progress is measured to the target the step began with; a reached waypoint's bonus
    # stands in for the jump in distance when the next one becomes the target.
    progress, time, control, bonus, penalty = kernel.base_terms(
        d_prev, d, a_f, a_t, success, out_of_bounds, p
    )
    waypoint = 0.0
    if reached and k < last:
        waypoint = p[T_WAYPOINT_BONUS]
        k += 1
        cars[i, TK] = k
        cars[i, GX] = cars[i, W0 + 2 * k]
        cars[i, GY] = cars[i, W0 + 2 * k + 1]
        d = kernel.target_distance(cars, i)
    _observe_tour(cars, i, x, y, c, s, v, w, p, obs)
    terms = (progress, time, control, waypoint, bonus, penalty)  # OUTPUTS' order
    kernel.finish_row(out, j, FINISH, terms, d, force, torque, success, out_of_bounds)
    out[j + O_REACHED] = 1.0 if reached else 0.0
    out[j + O_WAYPOINT] = k


# The two drivers every task repeats: see simplecar_env.kernel's docstring for why.
@numba.njit(cache=True)
def transition(cars, action, p, obs, out):
    """Step every car (see :class:`~simplecar_env.task.Task`); -1 or the first bad car."""
    act, bad, n = kernel.checked(action, cars)
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, i)
    return bad


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` over threads; the same results, bit for bit."""
    act, bad, n = kernel.checked(action, cars)
    for i in numba.prange(n):
        _transition_row(cars, act, p[i], obs, out, i)
    return bad


def parse_options(
    options: Mapping[str, Any] | None, config: TourConfig
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``start`` [x, y, θ, v, ω] and/or ``goals`` (K, 2), checked; as (start, goals)."""
    options = check_option_keys(options, ("goals", "start"))
    start = goals = None
    if options.get("start") is not None:
        start = parse_start(options["start"], config)
    if options.get("goals") is not None:
        goals = parse_points("goals", options["goals"], (config.num_waypoints, 2), config)
    elif start is not None:
        check_start_has_goal(start, config)
    return start, goals


def sample(rng: np.random.Generator, config: TourConfig, parsed: Any) -> np.ndarray:
    """A tour's car row: the start and first waypoint as SimpleCar-v0 draws its start and
    goal, then each next waypoint uniform over the spawn square's points at least
    ``min_goal_distance`` from the one before (:func:`~simplecar_env.starts.goal_from`)."""
    start, goals = parsed
    row = np.empty(row_dim(config))
    if goals is None:
        first = sample_car(rng, config, start, None)
        row[: W0 - 1] = first
        points = [first[GX : GY + 1].tolist()]
        for _ in range(config.num_waypoints - 1):
            points.append(list(goal_from(rng, config, *points[-1])))
        row[W0:] = np.ravel(points)
    else:
        row[: W0 - 1] = sample_car(rng, config, start, goals[0])
        row[W0:] = goals.ravel()
    row[TK] = 0.0
    return row


def mirror(config: TourConfig) -> tuple[np.ndarray, np.ndarray]:
    """S for this task: every waypoint offset in the car's frame changes sign, as the goal's
    does (the car turned round sees each point at (−dx, −dy)); waypoints_left does not."""
    size = left_index(config) + 1
    negated = (*kernel.MIRRORED_OBS, *range(OBS_NEXT_DX, left_index(config)))
    return np.arange(size), kernel.mirror_signs(size, negated)


def route(cars: np.ndarray) -> np.ndarray:
    """Each car's tour at its start: from the car through every waypoint in order [cm]."""
    points = np.concatenate([cars[:, None, :2], waypoints(cars)], axis=1)
    return np.sum(np.linalg.norm(np.diff(points, axis=1), axis=2), axis=1)


def scene(row: np.ndarray, config: TourConfig) -> dict[str, Any]:
    return {"waypoints": waypoints(row), "current": int(row[TK])}


assert STATE_DIM + 2 == TK  # the row layout above

SPEC = (
    r"""Drive the simple car through K goal points in order: SimpleCarTour-v0.

    ## Description
    SimpleCar-v0's car, arena and action (:class:`~simplecar_env.env.SimpleCarEnv` has the
    tables) with K waypoints (``num_waypoints``, default 5) instead of one goal. The current
    waypoint is the target: on the step that comes within ``goal_radius`` (20 cm) of it the
    next one becomes the target; reaching the last is success. ``env.unwrapped.goals`` is
    the (K, 2) array of waypoints, ``env.unwrapped.goal`` the current one.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: u = [f / max_force, τ / max_torque], as SimpleCar-v0.

    ## Observation space
    ``Box(low, high, (8 + 2k + 1,), float32)``, k = ``lookahead`` (default 1: 11 entries):
    SimpleCar-v0's eight entries, with the goal offset (entries 6, 7) that of the current
    waypoint, then k waypoint offsets and the waypoints left:

    | idx        | observation                          | bound (defaults)            | unit |
    |------------|--------------------------------------|-----------------------------|------|
    | 8 + 2(n−1) | n-th waypoint after the current, dx  | √2·(2L + v_max·dt) (1428)   | cm   |
    | 9 + 2(n−1) | n-th waypoint after the current, dy  | √2·(2L + v_max·dt) (1428)   | cm   |
    | 8 + 2k     | waypoints left                       | [1, K] (5); the Box: [0, K] |      |

    for n = 1 … k: the n-th waypoint after the current one in the car's frame (+dx ahead,
    +dy left), past the last waypoint the last one itself (at the last waypoint every pair
    is it). ``lookahead`` sets k, from 1 to 63 whatever K is; the default 1 is the earlier
    observation exactly: (8, 9) the next waypoint, 10 the waypoints left. The pairs are
    named ``next_dx_body``, ``next_dy_body`` (n = 1), then ``next2_dx_body``,
    ``next2_dy_body`` and so on; ``waypoints_left`` counts the current one. The front/back
    mirror negates every pair, as it does the goal offset. A ``policy.obs_scale`` written
    for lookahead 1 keeps its meaning under any k: its entries go with that layout's fields
    by name (``simplecar train``'s ``TrainConfig.obs_divisors``), and each pair it does not
    name is divided by its bound.

    ## Rewards
    ``reward = progress + time + control + waypoint + success + out_of_bounds``, each term
    in ``info["reward_terms"]``:

    - progress = ``progress_weight · (d_{t-1} − d_t)`` (0.01 per cm), both distances to the
      target the step began with;
    - time = ``−time_penalty`` every step (−0.01);
    - control = ``−control_weight · ‖u‖²`` (≤ 0.002);
    - waypoint = ``+waypoint_bonus`` on reaching each waypoint but the last (+2);
    - success = ``+success_bonus`` on reaching the last (+10);
    - out_of_bounds = ``−out_of_bounds_penalty`` on the step that leaves the arena (−10).

    ## Starting state
    SimpleCar-v0's start and, as its goal, the first waypoint; each later waypoint is uniform
    over the spawn square's points at least ``min_goal_distance`` (100 cm) from the one
    before it (rejection at most 64 times, then drawn directly: bounded time).
    ``reset(options={"start": [x, y, θ, v, ω], "goals": [[x, y], ...]})`` sets either or both
    exactly; ``goals`` must hold exactly K points, each in the arena.

    ## Episode end
    - terminated, success: within ``goal_radius`` of the last waypoint;
    - terminated, failure: |x| or |y| > L (500 cm);
    - truncated: by the registered ``max_episode_steps`` (800 steps = 40 s).

    ## Arguments
    As SimpleCar-v0, with :class:`~simplecar_env.tour.TourConfig`'s extra fields:

"""
    + limits_table(TourConfig, own=True, indent="    ")
    + r"""

    ## Info
    ``distance`` (to the current waypoint) [cm], ``force``, ``torque``, ``is_success``,
    ``out_of_bounds``, ``reached_waypoint`` (any waypoint, this step), ``waypoint`` (int:
    the current waypoint's index; on the success step, K − 1), ``reward_terms``. ``reset``
    returns ``distance``, ``is_success`` (False) and ``waypoint`` (0).

    ## Version history
    - v0: initial release; ``lookahead`` (default 1, the observation unchanged) added.
    """
)

TASK = kernel.car_task(
    "SimpleCarTour-v0",
    TourConfig,
    OUTPUTS,
    pack_params,
    (transition, transition_parallel),
    observation=observation,
    observation_bounds=observation_bounds,
    row_dim=row_dim,
    observe_rows=observe_rows,
    parse_options=parse_options,
    sample=sample,
    mirror=mirror,
    scene=scene,
    route=route,
    spec=SPEC,
    small_config={
        "arena_half_size": 200.0,
        "spawn_margin": 50.0,
        "goal_radius": 40.0,
        "num_waypoints": 3,
    },
    views=(
        View(
            "goals",
            waypoints,
            "The tour's waypoints (K, 2) [cm], in order, a copy.",
            "waypoints",
            "Every car's waypoints (N, K, 2) [cm], a copy (``goals`` is the current ones).",
        ),
    ),
)
