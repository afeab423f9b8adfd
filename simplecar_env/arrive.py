"""The Arrive task (SimpleCarArrive-v0): reach the goal and stop there, the model's own task.

The same car, observation, starts and reset options as SimpleCar-v0 (:mod:`simplecar_env.reach`);
success needs the car inside the goal circle *and* slow: |v| <= ``stop_speed``. A second
potential-based shaping term pays for shedding speed near the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env.config import MAX_REWARD_WEIGHT, EnvConfig
from simplecar_env.dynamics import CAR_LIMITS, V
from simplecar_env.schema import Field, OutputSchema
from simplecar_env.settings import limits_table, setting
from simplecar_env.task import GX, GY

__all__ = ["OUTPUTS", "SPEC", "TASK", "ArriveConfig"]


@dataclass(frozen=True)
class ArriveConfig(EnvConfig):
    """SimpleCar-v0's fields plus the stop condition and its shaping."""

    stop_speed: float = setting(
        10.0, "success needs |v| <= this inside goal_radius", unit="cm/s", gt=0.0,
        le=CAR_LIMITS["max_speed"],
    )  # fmt: skip
    stop_weight: float = setting(
        0.02, "reward per cm/s of speed shed near the goal", unit="s/cm", ge=0.0,
        le=MAX_REWARD_WEIGHT,
    )  # fmt: skip
    slow_radius: float = setting(
        100.0, "speed shaping acts within this distance of the goal", unit="cm", gt=0.0
    )


OUTPUTS = OutputSchema(
    terms=(
        kernel.PROGRESS,
        Field("stop", "reward", "stop_weight · (h_prev − h), h = |v| · max(0, 1 − d/slow_radius)"),
        kernel.TIME,
        kernel.CONTROL,
        kernel.SUCCESS,
        kernel.LEAVING,
    ),
    values=kernel.VALUES,
    flags=(
        Field("is_success", "", "inside the goal circle with |v| <= stop_speed on this step"),
        kernel.OUT_OF_BOUNDS,
    ),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success"),
)
FINISH = kernel.finish_columns(OUTPUTS)
OUT_DIM = OUTPUTS.width

# SimpleCar-v0's parameters (kernel.T_*), then these.
ARRIVE_PARAMS = (*kernel.BASE_PARAMS, "stop_speed", "stop_weight", "slow_radius")
T_STOP_SPEED, T_STOP_W, T_SLOW_RADIUS = range(kernel.BASE_PARAM_DIM, kernel.BASE_PARAM_DIM + 3)


def pack_params(config: ArriveConfig) -> np.ndarray:
    return kernel.pack_fields(config, ARRIVE_PARAMS)


@numba.njit(cache=True, inline="always")
def _slowness(v, d, p):
    """h = |v| · max(0, 1 − d / slow_radius): speed that still has to go, near the goal."""
    return abs(v) * max(0.0, 1.0 - d / p[T_SLOW_RADIUS])


@numba.njit(cache=True, inline="always")
def _transition_row(cars, act, p, obs, out, i):
    d_prev = kernel.target_distance(cars, i)
    h_prev = _slowness(cars[i, V], d_prev, p)
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    gx = cars[i, GX]
    gy = cars[i, GY]
    kernel.observe_base(x, y, c, s, v, w, gx, gy, obs, i * kernel.OBS_DIM)
    dx = gx - x
    dy = gy - y
    d = math.sqrt(dx * dx + dy * dy)
    arena = p[kernel.T_ARENA]
    success = d <= p[kernel.T_GOAL_RADIUS] and abs(v) <= p[T_STOP_SPEED]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    # Like progress, potential-based (Φ = −w·d − w_s·h): the optimal policies stay as they are.
    stop = p[T_STOP_W] * (h_prev - _slowness(v, d, p))
    k = i * OUT_DIM
    progress, time, control, bonus, penalty = kernel.base_terms(
        d_prev, d, a_f, a_t, success, out_of_bounds, p
    )
    terms = (progress, stop, time, control, bonus, penalty)  # OUTPUTS' order
    kernel.finish_row(out, k, FINISH, terms, d, force, torque, success, out_of_bounds)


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


SPEC = (
    r"""Drive the simple car to a goal point and stop there: SimpleCarArrive-v0.

    ## Description
    The car, arena, starts, action and observation of SimpleCar-v0
    (:class:`~simplecar_env.env.SimpleCarEnv`, whose docstring has the tables); only the goal
    condition and the reward differ. The model's control law is built for this
    task: its desired speed ``v_d = ‖p_d − p‖`` falls to zero at the goal.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: u = [f / max_force, τ / max_torque], as SimpleCar-v0.

    ## Observation space
    ``Box(-high, high, (8,), float32)``, SimpleCar-v0's: x, y, cos θ, sin θ, v, ω and the
    goal offset (dx, dy) in the car's frame.

    ## Rewards
    ``reward = progress + stop + time + control + success + out_of_bounds``, each term in
    ``info["reward_terms"]``:

    - progress = ``progress_weight · (d_{t-1} − d_t)`` (0.01 per cm), as SimpleCar-v0;
    - stop = ``stop_weight · (h_{t-1} − h_t)`` with ``h = |v| · max(0, 1 − d / slow_radius)``
      (0.02 per cm/s within 100 cm): potential-based, it pays for slowing down near the goal;
    - time = ``−time_penalty`` every step (−0.01);
    - control = ``−control_weight · ‖u‖²`` (≤ 0.002);
    - success = ``+success_bonus`` on the step that arrives (+10);
    - out_of_bounds = ``−out_of_bounds_penalty`` on the step that leaves the arena (−10).

    ## Starting state
    SimpleCar-v0's, with its reset options ``start`` and ``goal``.

    ## Episode end
    - terminated, success: distance ≤ ``goal_radius`` (20 cm) **and** |v| ≤ ``stop_speed``
      (10 cm/s); passing through the goal faster does not end the episode;
    - terminated, failure: |x| or |y| > L (500 cm);
    - truncated: by the registered ``max_episode_steps`` (400 steps = 20 s).

    ## Arguments
    As SimpleCar-v0, with :class:`~simplecar_env.arrive.ArriveConfig`'s extra fields:

"""
    + limits_table(ArriveConfig, own=True, indent="    ")
    + r"""

    ## Info
    ``distance`` [cm], ``force``, ``torque``, ``is_success``, ``out_of_bounds``,
    ``reward_terms``; ``reset`` returns ``distance`` and ``is_success`` (False).

    ## Version history
    - v0: initial release.
    """
)

TASK = kernel.car_task(
    "SimpleCarArrive-v0",
    ArriveConfig,
    OUTPUTS,
    pack_params,
    (transition, transition_parallel),
    spec=SPEC,
    small_config={
        "arena_half_size": 200.0,
        "spawn_margin": 50.0,
        "goal_radius": 30.0,
        "stop_speed": 30.0,
    },
)
