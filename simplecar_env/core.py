"""The task around the dynamics: configuration, observation, reward, termination, sampling.

Shared by :class:`~simplecar_env.env.SimpleCarEnv` (N = 1) and
:class:`~simplecar_env.vector.SimpleCarVectorEnv` (N cars): both call :func:`transition`,
:func:`observe` and :func:`sample_car`, so there is one copy of each. The compiled
kernels work on preallocated row buffers because a single env step is a few microseconds
and numpy's per-call overhead would dominate it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numba
import numpy as np

from simplecar_env.configfile import check_keys, load_yaml
from simplecar_env.dynamics import (
    ACTION_DIM,
    CAR_PARAM_DIM,
    OMEGA,
    P_MAX_FORCE,
    P_MAX_TORQUE,
    STATE_DIM,
    THETA,
    CarParams,
    V,
    X,
    Y,
    integrate,
)

# A car's row in the kernels' (N, 7) buffer: its state (dynamics.X … OMEGA), then its goal.
GX, GY = STATE_DIM, STATE_DIM + 1
CAR_DIM = STATE_DIM + 2

OBS_DIM = 8
OBS_NAMES = ("x", "y", "cos_theta", "sin_theta", "v", "omega", "goal_dx_body", "goal_dy_body")
OBS_X, OBS_Y, OBS_COS, OBS_SIN, OBS_V, OBS_OMEGA, OBS_GOAL_DX, OBS_GOAL_DY = range(OBS_DIM)

# Reward terms; their values are the first five columns of the kernel output (O_PROGRESS …).
REWARD_TERMS = ("progress", "time", "control", "success", "out_of_bounds")

# Layout of the per-step float64 output row the transition kernel writes.
(
    O_PROGRESS,
    O_TIME,
    O_CONTROL,
    O_SUCCESS_BONUS,
    O_OUT_PENALTY,
    O_REWARD,
    O_DISTANCE,
    O_FORCE,
    O_TORQUE,
    O_IS_SUCCESS,
    O_OUT_OF_BOUNDS,
) = range(11)
OUT_DIM = 11

# Layout of the packed task-parameter vector: the car's, then these.
(
    T_ARENA,
    T_GOAL_RADIUS,
    T_PROGRESS_W,
    T_TIME_PENALTY,
    T_CONTROL_W,
    T_SUCCESS_BONUS,
    T_OUT_PENALTY,
) = range(CAR_PARAM_DIM, CAR_PARAM_DIM + 7)
TASK_PARAM_DIM = CAR_PARAM_DIM + 7


def _number(name: str, value: Any, *, positive: bool = True, allow_zero: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"EnvConfig.{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"EnvConfig.{name} must be finite, got {value!r}")
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"EnvConfig.{name} must be {bound}, got {value!r}")


@dataclass(frozen=True)
class EnvConfig:
    """Every constant of SimpleCar-v0. Refuses bad values and unknown keys at construction."""

    car: CarParams = field(default_factory=CarParams)
    arena_half_size: float = 500.0  # the arena is [-L, L]²; leaving it terminates [cm]
    spawn_margin: float = 100.0  # starts and goals keep this far inside the walls [cm]
    goal_radius: float = 20.0  # reached when distance <= this [cm]
    min_goal_distance: float = 100.0  # sampled goals are at least this far from the start [cm]
    max_episode_steps: int = 400  # truncation (TimeLimit / the vector env's counter) [steps]
    progress_weight: float = 0.01  # reward per cm of distance closed [1/cm]
    time_penalty: float = 0.01  # paid every step [reward/step]
    control_weight: float = 0.001  # times ‖u‖² of the normalised action [reward/step]
    success_bonus: float = 10.0  # paid on the step that reaches the goal [reward]
    out_of_bounds_penalty: float = 10.0  # paid on the step that leaves the arena [reward]
    screen_size: int = 512  # rgb_array frames are screen_size² pixels, a multiple of 16 [px]

    def __post_init__(self) -> None:
        if isinstance(self.car, Mapping):
            object.__setattr__(self, "car", CarParams.from_dict(self.car))
        if not isinstance(self.car, CarParams):
            raise ValueError(f"EnvConfig.car must be CarParams or a mapping, got {self.car!r}")
        for name in ("arena_half_size", "goal_radius", "min_goal_distance"):
            _number(name, getattr(self, name))
        for name in (
            "spawn_margin",
            "progress_weight",
            "time_penalty",
            "control_weight",
            "success_bonus",
            "out_of_bounds_penalty",
        ):
            _number(name, getattr(self, name), allow_zero=True)
        for name in ("max_episode_steps", "screen_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ValueError(f"EnvConfig.{name} must be a positive int, got {value!r}")
        if self.screen_size % 16:
            raise ValueError(
                f"EnvConfig.screen_size must be a multiple of 16 (video codecs), "
                f"got {self.screen_size}"
            )
        inner = self.arena_half_size - self.spawn_margin
        if inner <= 0:
            raise ValueError(
                f"EnvConfig.spawn_margin ({self.spawn_margin}) must be smaller than "
                f"arena_half_size ({self.arena_half_size})"
            )
        if self.min_goal_distance >= 2.0 * math.sqrt(2.0) * inner * 0.9:
            raise ValueError(
                f"EnvConfig.min_goal_distance ({self.min_goal_distance}) is too large for a "
                f"spawn square of half-size {inner}"
            )
        if self.goal_radius >= self.min_goal_distance:
            raise ValueError(
                f"EnvConfig.goal_radius ({self.goal_radius}) must be smaller than "
                f"min_goal_distance ({self.min_goal_distance})"
            )

    # -- derived ------------------------------------------------------------------------
    @property
    def position_bound(self) -> float:
        """|x|, |y| never exceed this: the arena plus one step past the wall [cm]."""
        return self.arena_half_size + self.car.max_speed * self.car.dt

    @property
    def goal_offset_bound(self) -> float:
        """|goal_dx_body|, |goal_dy_body| never exceed this [cm]."""
        return math.sqrt(2.0) * (self.arena_half_size + self.position_bound)

    def obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        c = self.car
        high = np.array(
            [
                self.position_bound,
                self.position_bound,
                1.0,
                1.0,
                c.max_speed,
                c.max_turn_rate,
                self.goal_offset_bound,
                self.goal_offset_bound,
            ],
            dtype=np.float32,
        )
        return -high, high

    def as_array(self) -> np.ndarray:
        """Pack car and task constants for the kernels (layout ``P_*`` then ``T_*``)."""
        p = np.empty(TASK_PARAM_DIM)
        p[:CAR_PARAM_DIM] = self.car.as_array()
        p[T_ARENA] = self.arena_half_size
        p[T_GOAL_RADIUS] = self.goal_radius
        p[T_PROGRESS_W] = self.progress_weight
        p[T_TIME_PENALTY] = self.time_penalty
        p[T_CONTROL_W] = self.control_weight
        p[T_SUCCESS_BONUS] = self.success_bonus
        p[T_OUT_PENALTY] = self.out_of_bounds_penalty
        return p

    # -- (de)serialisation --------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EnvConfig:
        check_keys(cls, data, "EnvConfig")
        return cls(**dict(data))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> EnvConfig:
        return load_yaml(cls, path, "env config file")

    def replace(self, **overrides: Any) -> EnvConfig:
        """A copy with ``overrides`` applied; ``car`` may be a partial mapping."""
        data = self.to_dict()
        car = overrides.pop("car", None)
        if isinstance(car, CarParams):
            data["car"] = car.to_dict()
        elif car is not None:
            if not isinstance(car, Mapping):
                raise ValueError(f"EnvConfig.car must be CarParams or a mapping, got {car!r}")
            CarParams.from_dict(car)  # names an unknown key before merging
            data["car"].update(car)
        data.update(overrides)
        return EnvConfig.from_dict(data)


def resolve_config(
    config: EnvConfig | Mapping[str, Any] | str | os.PathLike[str] | None, **overrides: Any
) -> EnvConfig:
    """An :class:`EnvConfig` from a config, mapping, YAML path or None, plus overrides."""
    if config is None:
        base = EnvConfig()
    elif isinstance(config, EnvConfig):
        base = config
    elif isinstance(config, Mapping):
        base = EnvConfig.from_dict(config)
    elif isinstance(config, (str, os.PathLike)):
        base = EnvConfig.from_yaml(config)
    else:
        raise ValueError(f"config must be an EnvConfig, mapping or YAML path, got {config!r}")
    return base.replace(**overrides) if overrides else base


# ---------------------------------------------------------------------------------------
# Compiled kernels over N cars. `p` is EnvConfig.as_array(). They write into buffers the
# caller owns (a returned array costs a single env step ~0.4 µs of boxing): observations
# into a flat (N·8,) float32 array, row-major per car, so N = 1 needs no reshaping; the other
# results into `out` (N·OUT_DIM,), car-major (out[i·OUT_DIM + k]): a car's results share a
# cache line, which measured ~15 % faster than one stream per quantity; each quantity is a
# contiguous (N,) slice the vector env hands out without a copy.


@numba.njit(cache=True, inline="always")
def _observe_row(x, y, c, s, v, w, gx, gy, obs, i):
    dx = gx - x
    dy = gy - y
    j = i * OBS_DIM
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
def observe_rows(cars, rows, obs):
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


@numba.njit(cache=True)
def observe(cars):
    """The observations (N·8,) float32 of ``cars`` (N, 7)."""
    obs = np.empty(cars.shape[0] * OBS_DIM, dtype=np.float32)
    observe_rows(cars, np.arange(cars.shape[0]), obs.reshape(-1, OBS_DIM))
    return obs


@numba.njit(cache=True)
def _first_non_finite(act):
    for k in range(act.shape[0]):
        if not math.isfinite(act[k]):
            return k // ACTION_DIM
    return -1


@numba.njit(cache=True, inline="always")
def _transition_row(cars, act, p, obs, out, n, i):
    a_f = min(max(float(act[ACTION_DIM * i]), -1.0), 1.0)
    a_t = min(max(float(act[ACTION_DIM * i + 1]), -1.0), 1.0)
    force = a_f * p[P_MAX_FORCE]
    torque = a_t * p[P_MAX_TORQUE]
    gx = cars[i, GX]
    gy = cars[i, GY]
    dx = gx - cars[i, X]
    dy = gy - cars[i, Y]
    d_prev = math.sqrt(dx * dx + dy * dy)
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
    bad = _first_non_finite(act)
    if bad >= 0:
        return bad
    for i in range(n):
        _transition_row(cars, act, p, obs, out, n, i)
    return -1


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` with the cars split over threads; the same results, bit for bit."""
    n = cars.shape[0]
    act = action.ravel()
    bad = _first_non_finite(act)
    if bad >= 0:
        return bad
    for i in numba.prange(n):
        _transition_row(cars, act, p, obs, out, n, i)
    return -1


# ---------------------------------------------------------------------------------------
# Episode starts.


def sample_car(
    rng: np.random.Generator,
    config: EnvConfig,
    start: np.ndarray | None = None,
    goal: np.ndarray | None = None,
) -> np.ndarray:
    """A new episode's car row (x, y, θ, v, ω, gx, gy); what is not given is drawn from ``rng``.

    A drawn start is at rest with a uniform heading; a drawn goal is at least
    ``min_goal_distance`` from the start. Both lie in the spawn square
    [-(L − margin), L − margin]². One generator per car, so a vector env reproduces single
    envs seeded the same way.
    """
    inner = config.arena_half_size - config.spawn_margin
    # rng.random + affine maps in plain floats, not rng.uniform on arrays: the same
    # distribution at a fraction of the overhead, which matters when thousands of cars
    # autoreset in one vector step.
    if start is None and goal is None:  # the common case: one draw for both
        ux, uy, uth, ugx, ugy = rng.random(5).tolist()
    elif start is None:
        ux, uy, uth = rng.random(3).tolist()
    else:
        ugx, ugy = rng.random(2).tolist() if goal is None else (0.0, 0.0)
    if start is None:
        x, y = inner * (2.0 * ux - 1.0), inner * (2.0 * uy - 1.0)
        theta = math.pi * (2.0 * uth - 1.0)
        v = omega = 0.0
    else:
        x, y, theta, v, omega = start.tolist()
    if goal is not None:
        gx, gy = goal.tolist()
    else:
        # Rejection sampling; min_goal_distance is validated to make this quick.
        gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
        while math.hypot(gx - x, gy - y) < config.min_goal_distance:
            ugx, ugy = rng.random(2).tolist()
            gx, gy = inner * (2.0 * ugx - 1.0), inner * (2.0 * ugy - 1.0)
    return np.array([x, y, theta, v, omega, gx, gy])


def parse_reset_options(
    options: Mapping[str, Any] | None, config: EnvConfig
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Validate ``reset(options=...)``: ``start`` [x, y, θ, v, ω] and/or ``goal`` [gx, gy]."""
    if options is None:
        return None, None
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - {"start", "goal"})
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; valid: ['goal', 'start']")
    start = goal = None
    L = config.arena_half_size
    if options.get("start") is not None:
        start = _vector_option("start", options["start"], STATE_DIM)
        if abs(start[X]) > L or abs(start[Y]) > L:
            raise ValueError(f"reset option 'start' must lie in the arena [-{L}, {L}]²")
        if abs(start[V]) > config.car.max_speed:
            raise ValueError(
                f"reset option 'start': |v| must be <= max_speed {config.car.max_speed}"
            )
        if abs(start[OMEGA]) > config.car.max_turn_rate:
            raise ValueError(
                f"reset option 'start': |omega| must be <= max_turn_rate {config.car.max_turn_rate}"
            )
        start[THETA] = (start[THETA] + math.pi) % (2.0 * math.pi) - math.pi
    if options.get("goal") is not None:
        goal = _vector_option("goal", options["goal"], 2)
        if abs(goal[0]) > L or abs(goal[1]) > L:
            raise ValueError(f"reset option 'goal' must lie in the arena [-{L}, {L}]²")
    return start, goal


def _vector_option(name: str, value: Any, size: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {name!r} must be {size} numbers, got {value!r}") from None
    if arr.shape != (size,):
        raise ValueError(f"reset option {name!r} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"reset option {name!r} must be finite, got {value!r}")
    return arr
