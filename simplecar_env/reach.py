"""The reach task of SimpleCar-v0: its observation, outputs, compiled kernels and episode starts.

:data:`TASK` hands them to the generic :class:`~simplecar_env.env.TaskEnv` (N = 1) and
:class:`~simplecar_env.vector.TaskVectorEnv` (N cars): both call :func:`transition` and
:func:`observe_rows`, and draw episode starts with :mod:`simplecar_env.starts`, so there is one
copy of each. The kernel's per-car results are declared once, in :data:`OUTPUTS`; its columns,
the reward terms and every ``info`` follow from that declaration (:mod:`simplecar_env.schema`).
The observation's first eight entries are every task's: the suite's tasks append to them.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from gymnasium import spaces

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

# A car's row in the kernels' (N, 7) buffer: its state (dynamics.X … OMEGA), then its goal.
CAR_DIM = STATE_DIM + 2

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

# The outputs every task shares (each task module declares its own schema with them).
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

OUTPUTS = OutputSchema(
    terms=(PROGRESS, TIME, CONTROL, SUCCESS, LEAVING),
    values=VALUES,
    flags=(IS_SUCCESS, OUT_OF_BOUNDS),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success"),  # what SimpleCarEnv.reset's info carries
)
REWARD_TERMS = OUTPUTS.terms.names
OUT_DIM = OUTPUTS.width
# The kernel's columns, by name (numba reads module-level ints as compile-time constants).
O_PROGRESS, O_TIME, O_CONTROL, O_SUCCESS_BONUS, O_OUT_PENALTY = map(
    OUTPUTS.term, ("progress", "time", "control", "success", "out_of_bounds")
)
O_DISTANCE, O_FORCE, O_TORQUE = map(OUTPUTS.value, ("distance", "force", "torque"))
O_IS_SUCCESS, O_OUT_OF_BOUNDS = map(OUTPUTS.flag, ("is_success", "out_of_bounds"))
O_REWARD = OUTPUTS.reward

# The packed parameter vector: the car's (dynamics.P_*), then these EnvConfig fields.
TASK_PARAMS = (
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
) = range(CAR_PARAM_DIM, CAR_PARAM_DIM + len(TASK_PARAMS))
TASK_PARAM_DIM = CAR_PARAM_DIM + len(TASK_PARAMS)


def pack_fields(config: EnvConfig, names: tuple[str, ...], extra: int = 0) -> np.ndarray:
    """The car's constants (``P_*``), then the config fields ``names``, then ``extra`` slots.

    Every task packs its parameters so, with :data:`TASK_PARAMS` first: the ``T_*`` indices
    above hold in every task's vector, and a task adds its own after them.
    """
    p = np.zeros(CAR_PARAM_DIM + len(names) + extra)
    p[:CAR_PARAM_DIM] = config.car.as_array()
    p[CAR_PARAM_DIM : CAR_PARAM_DIM + len(names)] = [float(getattr(config, n)) for n in names]
    return p


def pack_params(config: EnvConfig) -> np.ndarray:
    """Car and task constants in the float64 vector the kernels read (``P_*`` then ``T_*``)."""
    return pack_fields(config, TASK_PARAMS)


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
    """(low, high) of the observation; every bound holds on every step."""
    high = np.array(base_bounds(config), dtype=np.float32)
    return -high, high


def spaces_of(config: EnvConfig) -> tuple[spaces.Space[Any], spaces.Box]:
    """(observation space, action space) of one car."""
    return TASK.spaces(config)


# The front/back symmetry S (agents.ppo.networks): these entries change sign.
MIRRORED_OBS = (OBS_COS, OBS_SIN, OBS_V, OBS_GOAL_DX, OBS_GOAL_DY)


def mirror_signs(size: int, negated: Any = MIRRORED_OBS) -> np.ndarray:
    """±1 per observation entry: −1 where S negates it (the base entries, then ``negated``)."""
    signs = np.ones(size, dtype=np.float32)
    signs[list(negated)] = -1.0
    return signs


def distance_reset(column: int) -> Any:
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


# ---------------------------------------------------------------------------------------
# Compiled kernels over N cars. `p` is pack_params(config). They write into buffers the
# caller owns (a returned array costs a single env step ~0.4 µs of boxing): observations
# into a flat (N·8,) float32 array, row-major per car, so N = 1 needs no reshaping; the other
# results into `out` (N·OUT_DIM,), car-major (out[i·OUT_DIM + k]): a car's results share a
# cache line, which measured ~15 % faster than one stream per quantity; each quantity is a
# strided (N,) view the vector env hands out without a copy.


@numba.njit(cache=True, inline="always")
def _observe_row(x, y, c, s, v, w, gx, gy, obs, i):
    observe_base(x, y, c, s, v, w, gx, gy, obs, i * OBS_DIM)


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
    """Write the observations of ``cars`` (N, 7) ``rows`` into ``obs`` (N, 8) in place."""
    flat = obs.reshape(-1)
    for i in rows:
        th = cars[i, THETA]
        _observe_row(
            cars[i, X],
            cars[i, Y],
            math.cos(th),
            math.sin(th),
            cars[i, V],
            cars[i, OMEGA],
            cars[i, GX],
            cars[i, GY],
            flat,
            i,
        )


# The dtypes the kernels are compiled for, in native byte order; a tuple test is ~30 ns cheaper
# than `dtype.char`, and unlike it tells '>f8' (which numba cannot type) from '<f8'.
KERNEL_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


def kernel_actions(actions: Any, label: str = "action") -> np.ndarray:
    """``actions`` as an array the kernels take; the slow path, after the fast dtype test.

    Floats of any precision and byte order and ints (the README promises lists and ints) become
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
def _transition_row(cars, act, p, obs, out, n, i):
    gx = cars[i, GX]
    gy = cars[i, GY]
    d_prev = target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = advance(cars, act, p, i)
    _observe_row(x, y, c, s, v, w, gx, gy, obs, i)
    dx = gx - x
    dy = gy - y
    d = math.sqrt(dx * dx + dy * dy)
    arena = p[T_ARENA]
    success = d <= p[T_GOAL_RADIUS]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    # Potential-based shaping with Φ = −w·d: it rewards closing the distance without
    # changing which policies are optimal (Ng, Harada & Russell 1999).
    progress = p[T_PROGRESS_W] * (d_prev - d)
    time_cost = -p[T_TIME_PENALTY]
    control = -p[T_CONTROL_W] * (a_f * a_f + a_t * a_t)
    bonus = p[T_SUCCESS_BONUS] if success else 0.0
    penalty = -p[T_OUT_PENALTY] if out_of_bounds else 0.0
    j = i * OUT_DIM
    out[j + O_PROGRESS] = progress
    out[j + O_TIME] = time_cost
    out[j + O_CONTROL] = control
    out[j + O_SUCCESS_BONUS] = bonus
    out[j + O_OUT_PENALTY] = penalty
    out[j + O_REWARD] = progress + time_cost + control + bonus + penalty
    out[j + O_DISTANCE] = d
    out[j + O_FORCE] = force
    out[j + O_TORQUE] = torque
    out[j + O_IS_SUCCESS] = 1.0 if success else 0.0
    out[j + O_OUT_OF_BOUNDS] = 1.0 if out_of_bounds else 0.0


# Every task repeats these two short drivers around its own inlined row function, on purpose:
# numba caches compiled code per module-level function, while the drivers a factory would make
# (closures) or a driver taking the row function as an argument are compiled anew in every
# process, seconds for each task at every start.
@numba.njit(cache=True)
def transition(cars, action, p, obs, out):
    """Step ``cars`` (N, 7: the state, then the goal) in place under the normalised ``action``.

    ``action`` holds N·2 values, (N, 2) or flat (a single env passes its (2,) action as is);
    it is clipped to [-1, 1] here and scaled by the force and torque limits. Observations go
    to ``obs`` (N·8,) and the other results to ``out`` (OUT_DIM·N,). Returns -1, or, if any
    action is NaN or inf, the first such car's index, having changed nothing.
    """
    n = cars.shape[0]
    act = action.ravel()
    bad = first_non_finite(act)
    if bad >= 0:
        return bad
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, n, i)
    return -1


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` with the cars split over threads; the same results, bit for bit."""
    n = cars.shape[0]
    act = action.ravel()
    bad = first_non_finite(act)
    if bad >= 0:
        return bad
    for i in numba.prange(n):
        _transition_row(cars, act, p[i], obs, out, n, i)
    return -1


TASK = Task(
    env_id="SimpleCar-v0",
    config_class=EnvConfig,
    outputs=OUTPUTS,
    observation=lambda config: OBSERVATION,
    observation_bounds=observation_bounds,
    row_dim=lambda config: CAR_DIM,
    pack_params=pack_params,
    transition=transition,
    transition_parallel=transition_parallel,
    observe_rows=observe_rows,
    parse_options=parse_reset_options,
    sample=lambda rng, config, parsed: sample_car(rng, config, *parsed),
    reset_outputs=distance_reset(O_DISTANCE),
    mirror=lambda config: (np.arange(OBS_DIM), mirror_signs(OBS_DIM)),
)
