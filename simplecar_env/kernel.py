"""The engine kit every task's kernels are built from: the shared car row, observation, outputs,
parameter layout, and the compiled pieces that step, observe and score a car.

A task module (:mod:`~simplecar_env.reach`, :mod:`~simplecar_env.arrive`, …) imports this
module as a namespace (``from simplecar_env import kernel``) and writes one row kernel from
its pieces:

- :func:`advance` moves car ``i`` by :func:`simplecar_env.dynamics.integrate` (nothing else
  moves a car) and returns its clipped action and new state;
- :func:`observe_base` writes the eight observation entries every task starts with;
- :func:`base_terms` computes the five reward terms every reach-like task shares;
- :func:`finish_row` writes a car's reward terms (all of them, in its schema's declared
  order: term k is column k), the reward as their sum in that order, and the values and
  flags every task reports (:func:`finish_columns` finds their columns by name).

So no kernel sums its terms by hand: the reward follows from the :class:`OutputSchema`
declaration (:mod:`simplecar_env.schema` lays the terms out first, contiguously).

:func:`car_task` builds a :class:`~simplecar_env.task.Task` with SimpleCar-v0's car row,
observation, starts, reset info and mirror, which a task overrides where it differs.

**Why each task repeats its two drivers** (``transition`` and ``transition_parallel``, a dozen
lines around its inlined row function): numba caches compiled code per module-level function,
while the drivers a factory would make (closures) or a driver taking the row function as an
argument are compiled anew in every process, seconds for each task at every start (numba
issues #9237, #6972). Each task module points here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import (
    ACTION_DIM,
    CAR_PARAM_DIM,
    OMEGA,
    P_MAX_FORCE,
    P_MAX_TORQUE,
    STATE_DIM,
    THETA,
    V,
    X,
    Y,
    integrate,
)
from simplecar_env.schema import Field, FieldList, OutputSchema
from simplecar_env.starts import parse_reset_options, sample_car
from simplecar_env.task import GX, GY, Task
from simplecar_env.validate import echo

__all__ = [
    "BASE_PARAMS",
    "CAR_DIM",
    "KERNEL_DTYPES",
    "OBSERVATION",
    "OBS_DIM",
    "advance",
    "base_bounds",
    "base_terms",
    "car_task",
    "checked",
    "distance_reset",
    "finish_row",
    "first_non_finite",
    "kernel_actions",
    "mirror_signs",
    "observe_base",
    "pack_fields",
    "target_distance",
]

# A car's row in a one-goal task's (N, 7) buffer: its state (dynamics.X … OMEGA), then its goal.
CAR_DIM = STATE_DIM + 2

# -- the observation every task starts with ----------------------------------------------------
OBSERVATION = FieldList(
    (
        Field("x", "cm", "position x"),
        Field("y", "cm", "position y"),
        Field("cos_theta", "", "cosine of the heading θ"),
        Field("sin_theta", "", "sine of the heading θ"),
        Field("v", "cm/s", "speed along the heading"),
        Field("omega", "rad/s", "turn rate ω"),
        Field("goal_dx_body", "cm", "goal offset in the car's frame, + ahead"),
        Field("goal_dy_body", "cm", "goal offset in the car's frame, + left"),
    )
)
OBS_DIM = len(OBSERVATION)
OBS_NAMES = OBSERVATION.names
OBS_X, OBS_Y, OBS_COS, OBS_SIN, OBS_V, OBS_OMEGA, OBS_GOAL_DX, OBS_GOAL_DY = (
    OBSERVATION.index(n) for n in OBS_NAMES
)
# The front/back symmetry S (agents' mirror policies): these entries change sign.
MIRRORED_OBS = (OBS_COS, OBS_SIN, OBS_V, OBS_GOAL_DX, OBS_GOAL_DY)

# -- the outputs every task shares (each task module declares its own schema with them) --------
PROGRESS = Field("progress", "reward", "progress_weight · (d_prev − d): potential-based shaping")
TIME = Field("time", "reward", "−time_penalty, every step")
CONTROL = Field("control", "reward", "−control_weight · ‖u‖² of the clipped normalised action")
SUCCESS = Field("success", "reward", "+success_bonus on the step that reaches the goal")
LEAVING = Field("out_of_bounds", "reward", "−out_of_bounds_penalty on the step that leaves")
VALUES = (
    Field("distance", "cm", "distance to the goal after the step"),
    Field("force", "kg·cm/s²", "the applied force f = u[0] · max_force"),
    Field("torque", "kg·cm²/s²", "the applied torque τ = u[1] · max_torque"),
)
IS_SUCCESS = Field("is_success", "", "reached the goal on this step")
OUT_OF_BOUNDS = Field("out_of_bounds", "", "left the arena on this step")

# -- the parameter row: the car's (dynamics.P_*), then these EnvConfig fields, then a task's ---
BASE_PARAMS = (
    "arena_half_size",
    "goal_radius",
    "progress_weight",
    "time_penalty",
    "control_weight",
    "success_bonus",
    "out_of_bounds_penalty",
)
(
    T_ARENA,
    T_GOAL_RADIUS,
    T_PROGRESS_W,
    T_TIME_PENALTY,
    T_CONTROL_W,
    T_SUCCESS_BONUS,
    T_OUT_PENALTY,
) = range(CAR_PARAM_DIM, CAR_PARAM_DIM + len(BASE_PARAMS))
BASE_PARAM_DIM = CAR_PARAM_DIM + len(BASE_PARAMS)  # a task's own parameters start here


def pack_fields(config: EnvConfig, names: tuple[str, ...], extra: int = 0) -> np.ndarray:
    """The car's constants (``P_*``), then the config fields ``names``, then ``extra`` slots.

    Every task packs its parameters so, with :data:`BASE_PARAMS` first: the ``T_*`` indices
    above hold in every task's row, and a task adds its own after them. The kernels read one
    such row per car (``p[i]`` of the ``(N, P)`` array :class:`~simplecar_env.randomize.Mismatch`
    tiles from it).
    """
    p = np.zeros(CAR_PARAM_DIM + len(names) + extra)
    p[:CAR_PARAM_DIM] = config.car.as_array()
    p[CAR_PARAM_DIM : CAR_PARAM_DIM + len(names)] = [float(getattr(config, n)) for n in names]
    return p


def base_bounds(config: EnvConfig) -> list[float]:
    """The bounds ±b of the eight observation entries every task shares, in order."""
    c = config.car
    bound = {
        "x": config.position_bound,
        "y": config.position_bound,
        "cos_theta": 1.0,
        "sin_theta": 1.0,
        "v": c.max_speed,
        "omega": c.max_turn_rate,
        "goal_dx_body": config.goal_offset_bound,
        "goal_dy_body": config.goal_offset_bound,
    }
    return [bound[name] for name in OBS_NAMES]


def observation_bounds(config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the base observation; every bound holds on every step."""
    high = np.array(base_bounds(config), dtype=np.float32)
    return -high, high


def mirror_signs(size: int, negated: Any = MIRRORED_OBS) -> np.ndarray:
    """±1 per observation entry: −1 where S negates it (the base entries, then ``negated``)."""
    signs = np.ones(size, dtype=np.float32)
    signs[list(negated)] = -1.0
    return signs


def base_mirror(config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    """S on the base observation: no entry moves, :data:`MIRRORED_OBS` change sign."""
    return np.arange(OBS_DIM), mirror_signs(OBS_DIM)


def distance_reset(column: int) -> Callable[[np.ndarray, np.ndarray, Any], None]:
    """A task's ``reset_outputs`` that writes the reset's ``info["distance"]`` into ``column``.

    The distance to the target is computed as ``math.hypot`` computes it (np.hypot can differ
    in the last bit). The rest of each row is left as the caller zeroed it (flags False, a
    tour's waypoint index 0), which is every task's reset info.
    """

    def reset_outputs(rows: np.ndarray, out: np.ndarray, config: EnvConfig) -> None:
        out[:, column] = [
            math.hypot(gx - x, gy - y) for x, y, gx, gy in rows[:, [X, Y, GX, GY]].tolist()
        ]

    return reset_outputs


def finish_columns(outputs: OutputSchema) -> tuple[int, ...]:
    """What :func:`finish_row` writes: the reward, distance, force, torque, is_success and
    out_of_bounds columns of ``outputs``; the reward must follow the terms (the schema's
    layout), so that the sum covers every term."""
    if outputs.reward != len(outputs.terms):  # the layout finish_row sums over
        raise ValueError("an OutputSchema's reward column must follow its terms")
    values = tuple(map(outputs.value, ("distance", "force", "torque")))
    flags = tuple(map(outputs.flag, ("is_success", "out_of_bounds")))
    return (outputs.reward, *values, *flags)


# ---------------------------------------------------------------------------------------------
# Compiled pieces over N cars. They write into buffers the caller owns (a returned array costs
# a single env step a boxing): observations into a flat (N·obs_dim,) float32 array, row-major
# per car, so N = 1 needs no reshaping; the other results into `out` (N·width,), car-major
# (out[i·width + k]): a car's results share a cache line, and each quantity is a strided (N,)
# view the vector env hands out without a copy. `p` is one car's parameter row.


@numba.njit(cache=True, inline="always")
def observe_base(x, y, c, s, v, w, gx, gy, obs, j):
    """The eight entries every task's observation starts with, into ``obs[j:j + 8]``."""
    dx = gx - x
    dy = gy - y
    obs[j] = x
    obs[j + 1] = y
    obs[j + 2] = c
    obs[j + 3] = s
    obs[j + 4] = v
    obs[j + 5] = w
    # The goal in the car's frame: R_z(θ)ᵀ (p_d − p).
    obs[j + 6] = c * dx + s * dy
    obs[j + 7] = -s * dx + c * dy


@numba.njit(cache=True)
def observe_rows(cars, rows, obs, p):
    """Write the base observations of ``cars`` (N, 7) ``rows`` into ``obs`` (N, 8) in place."""
    flat = obs.reshape(-1)
    for i in rows:
        th = cars[i, THETA]
        observe_base(
            cars[i, X], cars[i, Y], math.cos(th), math.sin(th), cars[i, V], cars[i, OMEGA],
            cars[i, GX], cars[i, GY], flat, i * OBS_DIM,
        )  # fmt: skip


# The dtypes the kernels are compiled for, in native byte order; a tuple test is ~30 ns cheaper
# than `dtype.char`, and unlike it tells '>f8' (which numba cannot type) from '<f8'.
KERNEL_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


def kernel_actions(actions: Any, label: str = "action") -> np.ndarray:
    """``actions`` as an array the kernels take; the slow path, after the fast dtype test.

    Floats of any precision and byte order and ints (docs/guide/environment.md promises them) become
    float64. Everything numpy would otherwise coerce silently is refused with a ``ValueError``
    naming the dtype: bools (a mask or a flag, never a force), complex numbers, strings even
    when numeric, datetimes, timedeltas and objects. Shapes are the caller's to check.
    """
    try:
        a = np.asarray(actions)
    except (TypeError, ValueError):  # ragged nesting, objects numpy cannot hold
        raise ValueError(f"{label} must be an array of numbers, got {echo(actions)}") from None
    kind = a.dtype.kind
    if kind in "fiu":
        return a if a.dtype in KERNEL_DTYPES else a.astype(np.float64)
    if kind == "b":
        raise ValueError(f"{label} must be floats or ints, got booleans (dtype bool)")
    raise ValueError(f"{label} must be floats or ints, got dtype {a.dtype}")


@numba.njit(cache=True, inline="always")
def advance(cars, act, p, i):
    """Car ``i``'s action clipped and scaled, and its row stepped in place by ``integrate``.

    Every task's kernel moves its cars through this. Returns ``(a_f, a_t, force, torque, x,
    y, v, ω, cos θ, sin θ)``: the clipped normalised action, the physical one and the new
    state with its heading's cosine and sine.
    """
    a_f = min(max(float(act[ACTION_DIM * i]), -1.0), 1.0)
    a_t = min(max(float(act[ACTION_DIM * i + 1]), -1.0), 1.0)
    force = a_f * p[P_MAX_FORCE]
    torque = a_t * p[P_MAX_TORQUE]
    x, y, th, v, w, c, s = integrate(
        cars[i, X],
        cars[i, Y],
        cars[i, THETA],
        cars[i, V],
        cars[i, OMEGA],
        force,
        torque,
        p,
    )
    cars[i, X] = x
    cars[i, Y] = y
    cars[i, THETA] = th
    cars[i, V] = v
    cars[i, OMEGA] = w
    return a_f, a_t, force, torque, x, y, v, w, c, s


@numba.njit(cache=True, inline="always")
def target_distance(cars, i):
    """Car ``i``'s distance to its current target (GX, GY) [cm]."""
    dx = cars[i, GX] - cars[i, X]
    dy = cars[i, GY] - cars[i, Y]
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True)
def first_non_finite(act):
    """The first car whose action (N·2 values) is NaN or infinite, or -1."""
    for k in range(act.shape[0]):
        if not math.isfinite(act[k]):
            return k // ACTION_DIM
    return -1


@numba.njit(cache=True, inline="always")
def checked(action, cars):
    """A driver's start: ``(act, bad, n)``, the actions flat, :func:`first_non_finite`'s
    verdict and how many cars to step: all of them, or none if an action is not finite (the
    driver then returns ``bad`` having changed nothing)."""
    act = action.ravel()
    bad = first_non_finite(act)
    return act, bad, cars.shape[0] if bad < 0 else 0


@numba.njit(cache=True, inline="always")
def base_terms(d_prev, d, a_f, a_t, success, out_of_bounds, p):
    """The five reward terms every reach-like task shares, as values, in this order:

    ``(progress, time, control, success, out_of_bounds)``: progress = progress_weight ·
    (d_prev − d), potential-based shaping with Φ = −w·d, which rewards closing the distance
    without changing which policies are optimal (Ng, Harada & Russell 1999); time =
    −time_penalty; control = −control_weight · ‖u‖²; success = +success_bonus on success;
    out_of_bounds = −out_of_bounds_penalty on leaving.
    """
    return (
        p[T_PROGRESS_W] * (d_prev - d),
        -p[T_TIME_PENALTY],
        -p[T_CONTROL_W] * (a_f * a_f + a_t * a_t),
        p[T_SUCCESS_BONUS] if success else 0.0,
        -p[T_OUT_PENALTY] if out_of_bounds else 0.0,
    )


@numba.njit(cache=True, inline="always")
def finish_row(out, j, columns, terms, d, force, torque, success, out_of_bounds):
    """Car row ``out[j:]``: its reward terms, the reward, the shared values and flags.

    ``terms`` holds every reward term of the row in its schema's declared order: term k goes
    to column k, and the reward is their sum in that order, left to right from the first
    (``t0 + t1 + …``), never a hand-written sum. ``columns`` is :func:`finish_columns`'
    (the reward's column first, which is the number of terms). The values stay in registers
    until they are stored: a sum read back from ``out`` measured ~5 % slower per car.
    """
    total = terms[0]
    out[j] = total
    for k in range(1, len(terms)):
        out[j + k] = terms[k]
        total += terms[k]
    out[j + columns[0]] = total
    out[j + columns[1]] = d
    out[j + columns[2]] = force
    out[j + columns[3]] = torque
    out[j + columns[4]] = 1.0 if success else 0.0
    out[j + columns[5]] = 1.0 if out_of_bounds else 0.0


def car_task(
    env_id: str,
    config_class: type[EnvConfig],
    outputs: OutputSchema,
    pack_params: Callable[[Any], np.ndarray],
    drivers: tuple[Any, Any],
    **fields: Any,
) -> Task:
    """A :class:`~simplecar_env.task.Task` of ``env_id``: its config class, outputs, parameter
    row and ``drivers`` (``transition``, ``transition_parallel``), with SimpleCar-v0's defaults
    for what ``fields`` leave out: the (N, 7) car row, the base observation and its bounds, the
    base observation kernel, the reset options ``start``/``goal`` and their starts, the reset
    info's ``distance`` (column ``outputs.value("distance")``) and the base mirror."""
    defaults: dict[str, Any] = {
        "observation": lambda config: OBSERVATION,
        "observation_bounds": observation_bounds,
        "row_dim": lambda config: CAR_DIM,
        "observe_rows": observe_rows,
        "parse_options": parse_reset_options,
        "sample": lambda rng, config, parsed: sample_car(rng, config, *parsed),
        "reset_outputs": distance_reset(outputs.value("distance")),
        "mirror": base_mirror,
    }
    transition, transition_parallel = drivers
    return Task(
        env_id=env_id,
        config_class=config_class,
        outputs=outputs,
        pack_params=pack_params,
        transition=transition,
        transition_parallel=transition_parallel,
        **{**defaults, **fields},
    )
