"""Goal-conditioned tasks for Hindsight Experience Replay: SimpleCarGoal-v0, SimpleCarArriveGoal-v0.

The reach and arrive tasks with the goal-conditioned observation of Gymnasium-Robotics (the
``GoalEnv`` API that SB3's ``HerReplayBuffer`` relabels): ``Dict(observation, achieved_goal,
desired_goal)``, the goals in world coordinates, and a reward that is a function of the two
goals alone, ``compute_reward(achieved_goal, desired_goal, info)``, batched over leading axes.

+-------------------------+-----------------------+------------------------+----------------+
| env id                  | achieved_goal         | desired_goal           | success        |
+=========================+=======================+========================+================+
| SimpleCarGoal-v0        | (x, y) [cm]           | (gx, gy)               | ‖a − g‖ ≤ R    |
| SimpleCarArriveGoal-v0  | (x, y, v) [cm, cm/s]  | (gx, gy, 0)            | and the speed  |
|                         |                       |                        | ≤ stop_speed   |
+-------------------------+-----------------------+------------------------+----------------+

**Exactly what step returns.** The kernel decides success, leaving the arena and the reward
on the float32 goals it puts in the observation, in float64 arithmetic, and
:func:`compute_reward` / :func:`compute_terminated` do the same operations on the goals they
are given: so they reproduce every step's reward and termination bit for bit, and a
relabelled goal is judged as the env would have judged it.

The kernels run SimpleCar-v0's (and Arrive's) car: the same :func:`~simplecar_env.kernel.advance`,
starts, reset options and base observation. What differs: the reward, the appended goals, and
that leaving the arena is judged on the observed float32 position (a car within half a float32
step past the wall drives one step more; the position bounds allow for it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env.arrive import ArriveConfig
from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import V, X, Y
from simplecar_env.schema import Field, FieldList, OutputSchema
from simplecar_env.settings import limits_table, setting
from simplecar_env.task import GX, GY, Task

__all__ = [
    "ARRIVE_TASK",
    "OUTPUTS",
    "REWARD_TYPES",
    "TASK",
    "ArriveGoalConfig",
    "GoalConditioned",
    "GoalConfig",
    "compute_reward",
    "compute_terminated",
]

REWARD_TYPES = ("sparse", "dense")
DENSE_SCALE = 0.01  # the dense reward is −distance in metres: −0.01 per cm


# SimpleCar-v0's shaping fields, which a goal-conditioned reward (a function of the goals
# alone) has no use for: a value other than the default is refused, not ignored.
UNUSED_FIELDS = ("progress_weight", "time_penalty", "control_weight", "success_bonus")
ARRIVE_UNUSED_FIELDS = ("stop_weight", "slow_radius")


@dataclass(frozen=True)
class GoalConfig(EnvConfig):
    """SimpleCar-v0's fields plus the reward's kind; leaving the arena costs more here."""

    reward_type: str = setting(
        "sparse", "sparse: −1 a step until success, 0 on it; dense: −distance [m] a step",
        choices=REWARD_TYPES,
    )  # fmt: skip
    # Paid on the step that leaves the arena, on top of that step's reward (the declaration is
    # EnvConfig's). 100 = 1 / (1 − γ) at γ = 0.99: leaving is worth what failing forever is,
    # so it never beats trying.
    out_of_bounds_penalty: float = 100.0

    def __post_init__(self) -> None:
        super().__post_init__()  # every setting, in declaration order
        fields = self.__dataclass_fields__
        for name in (*UNUSED_FIELDS, *ARRIVE_UNUSED_FIELDS):
            if name in fields and getattr(self, name) != fields[name].default:
                raise ValueError(
                    f"{type(self).__name__}.{name} has no effect in a goal-conditioned task (its "
                    f"reward is compute_reward's, of the goals alone); leave it at "
                    f"{fields[name].default!r}, got {getattr(self, name)!r}"
                )

    @property
    def dense(self) -> bool:
        return self.reward_type == "dense"


@dataclass(frozen=True)
class ArriveGoalConfig(GoalConfig, ArriveConfig):
    """Arrive's fields (``stop_speed`` …) plus the reward's kind. GoalConfig comes first: the
    fields of the base nearest in the MRO win, and ArriveConfig's include EnvConfig's
    ``out_of_bounds_penalty`` (10), which would otherwise replace GoalConfig's 100."""


OUTPUTS = OutputSchema(
    terms=(
        Field(
            "goal",
            "reward",
            "sparse: 0 on success, −1 otherwise; dense: −distance [m]; −out_of_bounds_penalty "
            "more on leaving",
        ),
    ),
    values=kernel.VALUES,
    flags=(kernel.IS_SUCCESS, kernel.OUT_OF_BOUNDS),
    terminal=("is_success", "out_of_bounds"),
    reset=("distance", "is_success"),
)
FINISH = kernel.finish_columns(OUTPUTS)
OUT_DIM = OUTPUTS.width

# SimpleCar-v0's parameters (kernel.T_*: T_OUT_PENALTY among them), then the reward's kind and
# the stop speed (+inf for the reach task: its goals have no speed).
GOAL_PARAMS = (*kernel.BASE_PARAMS, "dense")
T_DENSE, T_STOP_SPEED = kernel.BASE_PARAM_DIM, kernel.BASE_PARAM_DIM + 1


def _pack(config: GoalConfig) -> np.ndarray:
    p = kernel.pack_fields(config, GOAL_PARAMS, 1)
    p[T_STOP_SPEED] = getattr(config, "stop_speed", math.inf)
    return p


# -- the judgement, compiled for the kernels and in numpy for compute_reward -----------------


@numba.njit(cache=True, inline="always")
def _judge(ax, ay, av, gx, gy, gv, p):
    """(distance [cm], success, out of bounds, reward) of float32 goals, in float64."""
    dx = np.float64(ax) - np.float64(gx)
    dy = np.float64(ay) - np.float64(gy)
    d = math.sqrt(dx * dx + dy * dy)
    success = (
        d <= p[kernel.T_GOAL_RADIUS] and abs(np.float64(av) - np.float64(gv)) <= p[T_STOP_SPEED]
    )
    arena = p[kernel.T_ARENA]
    out = (not success) and (abs(np.float64(ax)) > arena or abs(np.float64(ay)) > arena)
    if p[T_DENSE] > 0.0:
        reward = -DENSE_SCALE * d
    else:
        reward = 0.0 if success else -1.0
    if out:
        reward -= p[kernel.T_OUT_PENALTY]
    return d, success, out, reward


def _goal_arrays(achieved_goal: Any, desired_goal: Any, size: int) -> tuple[np.ndarray, ...]:
    """The goals as float32 arrays ``(..., size)``, broadcast together, then as float64."""
    a = np.asarray(achieved_goal, dtype=np.float32)
    g = np.asarray(desired_goal, dtype=np.float32)
    if a.shape[-1:] != (size,) or g.shape[-1:] != (size,):
        raise ValueError(
            f"achieved_goal and desired_goal must end in a goal of {size} entries, got shapes "
            f"{a.shape} and {g.shape}"
        )
    a, g = np.broadcast_arrays(a, g)
    return a.astype(np.float64), g.astype(np.float64)


def _success(a: np.ndarray, g: np.ndarray, config: GoalConfig) -> tuple[np.ndarray, np.ndarray]:
    dx = a[..., 0] - g[..., 0]
    dy = a[..., 1] - g[..., 1]
    d = np.sqrt(dx * dx + dy * dy)
    success = d <= config.goal_radius
    if a.shape[-1] == 3:
        success &= np.abs(a[..., 2] - g[..., 2]) <= getattr(config, "stop_speed", math.inf)
    return d, success


def _outside(a: np.ndarray, success: np.ndarray, config: GoalConfig) -> np.ndarray:
    arena = config.arena_half_size
    return ~success & ((np.abs(a[..., 0]) > arena) | (np.abs(a[..., 1]) > arena))


def compute_reward(
    achieved_goal: Any, desired_goal: Any, info: Any, config: GoalConfig, size: int
) -> np.ndarray:
    """The reward of reaching ``achieved_goal`` when ``desired_goal`` was wanted, batched."""
    a, g = _goal_arrays(achieved_goal, desired_goal, size)
    d, success = _success(a, g, config)
    reward = -DENSE_SCALE * d if config.dense else np.where(success, 0.0, -1.0)
    return reward - np.where(_outside(a, success, config), config.out_of_bounds_penalty, 0.0)


def compute_terminated(
    achieved_goal: Any, desired_goal: Any, info: Any, config: GoalConfig, size: int
) -> np.ndarray:
    """Whether the episode ends there: success, or the achieved position out of the arena."""
    a, g = _goal_arrays(achieved_goal, desired_goal, size)
    _, success = _success(a, g, config)
    return success | _outside(a, success, config)


class GoalConditioned:
    """The goal-conditioned API of Gymnasium-Robotics' ``GoalEnv`` for a goal task's env and
    vector env: each method takes goals with any leading axes and returns one value per goal
    (a 0-d array for a single goal), equal to what ``step`` returned for them."""

    config: Any
    task: ClassVar[Task]

    @property
    def goal_size(self) -> int:
        """Entries per goal: 2 (x, y), or 3 with the speed."""
        return int(dict(self.task.dict_observation)["achieved_goal"])

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        return compute_reward(achieved_goal, desired_goal, info, self.config, self.goal_size)

    def compute_terminated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        return compute_terminated(achieved_goal, desired_goal, info, self.config, self.goal_size)

    def compute_truncated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """Never, from the goals: truncation is the time limit's (``max_episode_steps``)."""
        a, g = _goal_arrays(achieved_goal, desired_goal, self.goal_size)
        return np.zeros(a.shape[:-1], dtype=bool)


# -- kernels ----------------------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def _observe_goals(x, y, v, gx, gy, obs, j, size):
    """The achieved goal then the desired goal, float32, from obs[j + OBS_DIM] on."""
    k = j + kernel.OBS_DIM
    obs[k] = x
    obs[k + 1] = y
    if size == 3:
        obs[k + 2] = v
        obs[k + 3] = gx
        obs[k + 4] = gy
        obs[k + 5] = 0.0
    else:
        obs[k + 2] = gx
        obs[k + 3] = gy


@numba.njit(cache=True, inline="always")
def _transition_row(cars, act, p, obs, out, obs_dim, size, i):
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    gx = cars[i, GX]
    gy = cars[i, GY]
    j = i * obs_dim
    kernel.observe_base(x, y, c, s, v, w, gx, gy, obs, j)
    _observe_goals(x, y, v, gx, gy, obs, j, size)
    k = j + kernel.OBS_DIM
    av = obs[k + 2] if size == 3 else np.float32(0.0)
    gk = k + size
    gv = obs[gk + 2] if size == 3 else np.float32(0.0)
    d, success, out_of_bounds, reward = _judge(obs[k], obs[k + 1], av, obs[gk], obs[gk + 1], gv, p)
    m = i * OUT_DIM
    kernel.finish_row(out, m, FINISH, (reward,), d, force, torque, success, out_of_bounds)


# The two drivers every task repeats: see simplecar_env.kernel's docstring for why.
@numba.njit(cache=True)
def transition(cars, action, p, obs, out):
    """Step every car (see :class:`~simplecar_env.task.Task`); -1 or the first bad car."""
    act, bad, n = kernel.checked(action, cars)
    obs_dim = obs.shape[0] // cars.shape[0]
    size = (obs_dim - kernel.OBS_DIM) // 2
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, obs_dim, size, i)
    return bad


@numba.njit(cache=True, parallel=True)
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` over threads; the same results, bit for bit."""
    act, bad, n = kernel.checked(action, cars)
    obs_dim = obs.shape[0] // cars.shape[0]
    size = (obs_dim - kernel.OBS_DIM) // 2
    for i in numba.prange(n):
        _transition_row(cars, act, p[i], obs, out, obs_dim, size, i)
    return bad


@numba.njit(cache=True)
def observe_rows(cars, rows, obs, p):
    """The observations of cars ``rows`` into ``obs`` (N, 8 + 2·size)."""
    flat = obs.reshape(-1)
    obs_dim = obs.shape[1]
    size = (obs_dim - kernel.OBS_DIM) // 2
    for i in rows:
        th = cars[i, 2]
        x, y, v, gx, gy = cars[i, X], cars[i, Y], cars[i, V], cars[i, GX], cars[i, GY]
        j = i * obs_dim
        kernel.observe_base(x, y, math.cos(th), math.sin(th), v, cars[i, 4], gx, gy, flat, j)
        _observe_goals(x, y, v, gx, gy, flat, j, size)


# -- the two tasks ----------------------------------------------------------------------------


def _fields(size: int) -> tuple[Field, ...]:
    names = (("x", "cm"), ("y", "cm"), ("v", "cm/s"))[:size]
    achieved = tuple(Field(f"achieved_{n}", u, f"the car's {n}") for n, u in names)
    desired = tuple(
        Field(f"desired_{n}", u, "the goal's " + ("speed, 0" if n == "v" else n)) for n, u in names
    )
    return achieved + desired


def position_bound(config: EnvConfig) -> float:
    """A goal task's bound on |x|, |y| [cm]: SimpleCar-v0's, plus a little.

    Leaving is judged on the float32 position (so that compute_terminated can reproduce it),
    so a car up to half a float32 step past the wall drives one step more: four float32 steps
    at the bound cover that step's overshoot and its rounding.
    """
    b = config.position_bound
    return float(b + 4.0 * np.spacing(np.float32(b)))


def _bounds(size: int) -> Any:
    def observation_bounds(config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
        p = position_bound(config)
        base = kernel.base_bounds(config)
        base[kernel.OBS_X] = base[kernel.OBS_Y] = p
        goal = [p, p] + [config.car.max_speed] * (size - 2)
        high = np.array(base + goal + goal, dtype=np.float32)
        return -high, high

    return observation_bounds


SPEC = (
    r"""Drive the simple car to a goal, goal-conditioned for HER: SimpleCarGoal-v0.

    ## Description
    SimpleCar-v0's car, arena, action, starts and reset options
    (:class:`~simplecar_env.env.SimpleCarEnv` has the tables), with the goal-conditioned
    observation and reward of Gymnasium-Robotics (the ``GoalEnv`` API), which SB3's
    ``HerReplayBuffer`` relabels. ``SimpleCarArriveGoal-v0`` is the Arrive task (reach the
    goal and stop) in the same form: its goals carry the speed too.

    ## Action space
    ``Box(-1, 1, (2,), float32)``: u = [f / max_force, τ / max_torque], as SimpleCar-v0.

    ## Observation space
    ``Dict(achieved_goal, desired_goal, observation)``, each a float32 ``Box`` whose bounds
    hold on every step:

    | key             | SimpleCarGoal-v0 | SimpleCarArriveGoal-v0 | meaning                  |
    |-----------------|------------------|------------------------|--------------------------|
    | observation     | (8,)             | (8,)                   | SimpleCar-v0's           |
    | achieved_goal   | (x, y)           | (x, y, v)              | the car, world frame     |
    | desired_goal    | (gx, gy)         | (gx, gy, 0)            | the goal, world frame    |

    ## Rewards
    A function of the two goals alone, ``compute_reward(achieved_goal, desired_goal, info)``:
    with ``reward_type="sparse"`` (the default) −1 every step until success and 0 on it;
    with ``"dense"``, −distance in metres. The step that leaves the arena (an achieved
    position past ±L) pays ``out_of_bounds_penalty`` more: 100 by default, 1 / (1 − γ) at
    γ = 0.99, so that leaving is never worth more than failing forever.
    ``info["reward_terms"]["goal"]`` is the same. Success is ``‖achieved − desired‖ ≤
    goal_radius`` (20 cm) on the positions, and for SimpleCarArriveGoal-v0 also
    ``|achieved_v − desired_v| ≤ stop_speed`` (10 cm/s). The dense reward is on the position
    only: on SimpleCarArriveGoal-v0 it does not pay for stopping, success does.

    ## Goal-conditioned API
    ``env.unwrapped.compute_reward``, ``compute_terminated`` and ``compute_truncated`` take
    goals with any leading axes (SB3 calls them with batches and an array of info dicts,
    which they ignore) and return one value per goal. They equal what ``step`` returned, bit
    for bit: the step judges the float32 goals it observes, in float64, as they do.

    ## Starting state
    SimpleCar-v0's (Arrive's), with the reset options ``start`` and ``goal``.

    ## Episode end
    - terminated, success (``info["is_success"]``);
    - terminated, failure: |x| or |y| of the achieved goal > L (500 cm), with
      ``−out_of_bounds_penalty``;
    - truncated: by the registered ``max_episode_steps`` (400 steps = 20 s).

    ## Arguments
    As SimpleCar-v0 (:class:`~simplecar_env.goal.GoalConfig`) or SimpleCarArrive-v0
    (:class:`~simplecar_env.goal.ArriveGoalConfig`), plus ``reward_type``: ``"sparse"`` or
    ``"dense"``, and with ``out_of_bounds_penalty`` 100. The shaping fields the reward has no
    use for (``progress_weight``, ``time_penalty``, ``control_weight``, ``success_bonus``;
    Arrive's ``stop_weight``, ``slow_radius``) are refused at any value but their default.

"""
    + limits_table(GoalConfig, own=True, indent="    ")
    + r"""

    ## Info
    ``distance`` [cm; on a step, between the observed goals, on reset from the state],
    ``force``, ``torque``, ``is_success``, ``out_of_bounds``, ``reward_terms``; ``reset``
    returns ``distance`` and ``is_success``.

    ## Version history
    - v0: initial release.
    """
)


def _task(env_id: str, config_class: type[GoalConfig], size: int, base: str, spec: str) -> Task:
    observation = FieldList((*kernel.OBSERVATION, *_fields(size)))
    keys = (("observation", kernel.OBS_DIM), ("achieved_goal", size), ("desired_goal", size))
    return kernel.car_task(
        env_id,
        config_class,
        OUTPUTS,
        _pack,
        (transition, transition_parallel),
        observation=lambda config: observation,
        observation_bounds=_bounds(size),
        observe_rows=observe_rows,
        dict_observation=keys,
        spec=spec,
        base_env_id=base,
    )


TASK = _task("SimpleCarGoal-v0", GoalConfig, 2, "SimpleCar-v0", SPEC)
ARRIVE_TASK = _task(
    "SimpleCarArriveGoal-v0",
    ArriveGoalConfig,
    3,
    "SimpleCarArrive-v0",
    SPEC.replace("SimpleCarGoal-v0.", "SimpleCarArriveGoal-v0.", 1),
)
