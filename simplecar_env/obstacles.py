"""The Obstacles task (SimpleCarObstacles-v0): reach the goal past M static disk obstacles.

The car is a disk of radius ``car_radius``; touching an obstacle ends the episode. The
observation appends R range readings (rays). The task is three modules: this one (its config,
observation, outputs, row kernel and spec), :mod:`simplecar_env.obstacle_sensing` (its car row,
parameter row and compiled range sensor) and :mod:`simplecar_env.obstacle_layouts` (its episode
starts and obstacle layouts, in which a free path exists by construction, and its reset
options).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from simplecar_env import kernel
from simplecar_env import obstacle_sensing as sensing
from simplecar_env.config import MAX_REWARD_WEIGHT, EnvConfig
from simplecar_env.dynamics import X, Y
from simplecar_env.obstacle_layouts import parse_options, sample, sample_rows, straight_line_blocked
from simplecar_env.obstacle_sensing import observe_rows, obstacle_rows, pack_params, row_dim
from simplecar_env.schema import Field, FieldList, OutputSchema
from simplecar_env.settings import limits_table, setting
from simplecar_env.task import View
from simplecar_env.validate import integer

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


@dataclass(frozen=True)
class ObstaclesConfig(EnvConfig):
    """SimpleCar-v0's fields plus the obstacles, the car's size and the range sensor."""

    min_goal_distance: float = 300.0  # the declarations of these two are EnvConfig's
    max_episode_steps: int = 600  # 30 s
    num_obstacles: int = setting(8, "M disk obstacles per episode", ge=0, le=MAX_OBSTACLES)
    min_obstacles: int | None = setting(
        None, "each episode draws its obstacle count uniform in [min_obstacles, M] "
        "(null: M in every episode)", kind=integer, optional=True, ge=0, le="num_obstacles",
    )  # fmt: skip
    obstacle_radius_min: float = setting(30.0, "radii are uniform in [min, max]", unit="cm", gt=0.0)
    obstacle_radius_max: float = setting(
        60.0, "radii are uniform in [min, max]", unit="cm", gt=0.0, note=">= obstacle_radius_min"
    )
    car_radius: float = setting(15.0, "the car is a disk of this radius", unit="cm", gt=0.0)
    clearance: float = setting(
        10.0, "obstacles keep more than 2·car_radius + this apart and from the walls, and "
        "start and goal keep car_radius + this from them", unit="cm", ge=0.0,
    )  # fmt: skip
    num_rays: int = setting(
        16, "R range readings, ray k at 2πk/R from the heading", ge=1, le=MAX_RAYS
    )
    ray_range: float = setting(
        300.0, "readings are capped here and divided by it", unit="cm", gt=0.0
    )
    collision_penalty: float = setting(
        10.0, "paid on the step that touches an obstacle", unit="reward", ge=0.0,
        le=MAX_REWARD_WEIGHT,
    )  # fmt: skip
    render_rays: bool = setting(True, "draw the rays in rendered frames")

    def __post_init__(self) -> None:
        super().__post_init__()  # every setting, in declaration order
        if self.min_obstacles is not None and self.min_obstacles > self.num_obstacles:
            raise ValueError(
                f"ObstaclesConfig.min_obstacles ({self.min_obstacles}) must be <= "
                f"num_obstacles ({self.num_obstacles})"
            )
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


def observation(config: ObstaclesConfig) -> FieldList:
    rays = tuple(
        Field(
            f"ray_{k}",
            "",
            f"range at {360.0 * k / config.num_rays:g}° from the heading / ray_range",
        )
        for k in range(config.num_rays)
    )
    return FieldList((*kernel.OBSERVATION, *rays))


def observation_bounds(config: ObstaclesConfig) -> tuple[np.ndarray, np.ndarray]:
    base = kernel.base_bounds(config)
    high = base + [1.0] * config.num_rays
    low = [-b for b in base] + [0.0] * config.num_rays
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


OUTPUTS = OutputSchema(
    terms=(
        kernel.PROGRESS,
        kernel.TIME,
        kernel.CONTROL,
        kernel.SUCCESS,
        kernel.LEAVING,
        Field("collision", "reward", "−collision_penalty on the step that touches an obstacle"),
    ),
    values=kernel.VALUES,
    flags=(
        kernel.IS_SUCCESS,
        kernel.OUT_OF_BOUNDS,
        Field("collision", "", "touched an obstacle on this step"),
    ),
    terminal=("is_success", "out_of_bounds", "collision"),
    reset=("distance", "is_success"),
)
FINISH = kernel.finish_columns(OUTPUTS)
O_COLLISION = OUTPUTS.flag("collision")
OUT_DIM = OUTPUTS.width


# numpy's error model (x / 0 is ±inf, no check) in every caller of the ray code: an inlined
# function takes its caller's.
@numba.njit(cache=True, inline="always", error_model="numpy")
def _transition_row(cars, act, p, obs, out, obs_dim, buffers, i):
    d_prev = kernel.target_distance(cars, i)
    a_f, a_t, force, torque, x, y, v, w, c, s = kernel.advance(cars, act, p, i)
    touching = sensing.observe_obstacles(cars, i, x, y, c, s, v, w, p, obs, obs_dim, buffers)
    d = kernel.target_distance(cars, i)
    arena = p[kernel.T_ARENA]
    success = d <= p[kernel.T_GOAL_RADIUS]
    out_of_bounds = (not success) and (abs(x) > arena or abs(y) > arena)
    collision = (not success) and touching
    j = i * OUT_DIM
    progress, time, control, bonus, penalty = kernel.base_terms(
        d_prev, d, a_f, a_t, success, out_of_bounds, p
    )
    crash = -p[sensing.T_COLLISION_PENALTY] if collision else 0.0
    terms = (progress, time, control, bonus, penalty, crash)  # OUTPUTS' order
    kernel.finish_row(out, j, FINISH, terms, d, force, torque, success, out_of_bounds)
    out[j + O_COLLISION] = 1.0 if collision else 0.0


# The two drivers every task repeats: see simplecar_env.kernel's docstring for why. Each
# thread of the threaded one takes its own sensor buffers, for a chunk of cars.
@numba.njit(cache=True, error_model="numpy")
def transition(cars, action, p, obs, out):
    """Step every car (see :class:`~simplecar_env.task.Task`); -1 or the first bad car."""
    act, bad, n = kernel.checked(action, cars)
    obs_dim = obs.shape[0] // cars.shape[0]
    buffers = sensing.scratch(p[0])
    for i in range(n):
        _transition_row(cars, act, p[i], obs, out, obs_dim, buffers, i)
    return bad


_CHUNK = 256  # cars per scratch buffer in the threaded kernel


@numba.njit(cache=True, parallel=True, error_model="numpy")
def transition_parallel(cars, action, p, obs, out):
    """:func:`transition` over threads, in chunks of cars; the same results, bit for bit."""
    act, bad, n = kernel.checked(action, cars)
    obs_dim = obs.shape[0] // cars.shape[0]
    for chunk in numba.prange((n + _CHUNK - 1) // _CHUNK):
        buffers = sensing.scratch(p[0])
        for i in range(chunk * _CHUNK, min(n, (chunk + 1) * _CHUNK)):
            _transition_row(cars, act, p[i], obs, out, obs_dim, buffers, i)
    return -1


def mirror(config: ObstaclesConfig) -> tuple[np.ndarray, np.ndarray]:
    """S for this task: the base entries' signs, and ray k read as ray k + R/2 (R even)."""
    r = config.num_rays
    if r % 2:
        raise ValueError(
            f"the front/back mirror needs an even num_rays (ray k turns into ray k + R/2), got {r}"
        )
    base = kernel.OBS_DIM
    perm = np.concatenate([np.arange(base), base + (np.arange(r) + r // 2) % r])
    return perm, kernel.mirror_signs(base + r)


def scene(row: np.ndarray, config: ObstaclesConfig) -> dict[str, Any]:
    drawn: dict[str, Any] = {"obstacles": obstacle_rows(row), "car_radius": config.car_radius}
    if config.render_rays:
        p = pack_params(config)
        base = kernel.OBS_DIM
        obs = np.empty((1, base + config.num_rays), dtype=np.float32)
        observe_rows(row[None, :], np.zeros(1, dtype=np.int64), obs, p[None, :])
        r = config.num_rays
        angles = row[2] + 2.0 * math.pi * np.arange(r) / r
        t = obs[0, base:].astype(np.float64) * config.ray_range
        drawn["rays"] = np.stack([row[X] + t * np.cos(angles), row[Y] + t * np.sin(angles)], axis=1)
    return drawn


SPEC = (
    r"""Drive the simple car to a goal past disk obstacles, sensing them: SimpleCarObstacles-v0.

    ## Description
    SimpleCar-v0's car, arena and action (:class:`~simplecar_env.env.SimpleCarEnv` has the
    tables), now a disk of radius ``car_radius`` (15 cm), and M static disk obstacles
    (``num_obstacles``, default 8, radii uniform in [30, 60] cm); with ``min_obstacles``
    set, each episode has a count of its own, uniform over [min_obstacles, M]. Touching an
    obstacle ends the episode with a penalty. ``env.unwrapped.obstacles`` is the (M, 3)
    array of (x, y, r), whatever the episode's count: a row with r = 0 is no obstacle (one
    left out, a slot past the episode's count; see Starting state), which neither the rays
    nor the collision test see. The real obstacles are ``obstacles[obstacles[:, 2] > 0]``.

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
    M of them, or with ``min_obstacles`` a count c uniform over the integers
    [min_obstacles, M] (the slots past c left empty). The first tries to sit across the
    straight line start→goal (a quarter to three quarters along it), the others uniform;
    each is drawn until it keeps clear of the walls, the obstacles before it, the start and
    the goal (``car_radius + clearance`` plus its radius), at most 16 times, and is left out
    (r = 0) if no try fits. A reset takes one 64-bit draw of the env's generator, which
    seeds the episode's own SplitMix64 streams for the start, the goal, the count and the
    obstacles (compiled, for every car of a vector env at once). The count has a stream of
    its own, so the rest is drawn as with M obstacles: an episode of count c is, for the
    same seed, the episode that ``num_obstacles = c`` gives (its start, goal and c
    obstacles), and the default (``min_obstacles`` null) draws no count at all. Fewer
    obstacles keep the free path (the rules above hold for any subset of them). With the
    defaults the straight line is blocked in every episode of seeds 0–999
    (:func:`~simplecar_env.obstacles.straight_line_blocked`).
    ``reset(options={"start": ..., "goal": ..., "obstacles": [[x, y, r], ...]})`` sets any of
    them exactly: 0 to M obstacle rows (padded with empty ones), whatever ``min_obstacles``,
    which governs drawn layouts only; a start touching one is refused; a start or goal not
    given is drawn clear of them (1,000 tries, else the reset is refused and changes
    nothing). A given layout may have no free path: that is the caller's choice.

    ## Episode end
    - terminated, success: distance ≤ ``goal_radius`` (20 cm);
    - terminated, failure: |x| or |y| > L (500 cm), or touching an obstacle
      (``info["collision"]``);
    - truncated: by the registered ``max_episode_steps`` (600 steps = 30 s).

    ## Arguments
    As SimpleCar-v0, with :class:`~simplecar_env.obstacles.ObstaclesConfig`'s extra fields
    (``num_rays`` even for the PPO mirror policy):

"""
    + limits_table(ObstaclesConfig, own=True, indent="    ")
    + r"""

    ## Info
    ``distance`` [cm], ``force``, ``torque``, ``is_success``, ``out_of_bounds``,
    ``collision``, ``reward_terms``; ``reset`` returns ``distance`` and ``is_success``.

    ## Version history
    - v0: initial release; ``min_obstacles`` (default null, the episodes unchanged) added.
    """
)

TASK = kernel.car_task(
    "SimpleCarObstacles-v0",
    ObstaclesConfig,
    OUTPUTS,
    pack_params,
    (transition, transition_parallel),
    observation=observation,
    observation_bounds=observation_bounds,
    row_dim=row_dim,
    observe_rows=observe_rows,
    parse_options=parse_options,
    sample=sample,
    sample_rows=sample_rows,
    mirror=mirror,
    scene=scene,
    spec=SPEC,
    small_config={
        "arena_half_size": 300.0,
        "spawn_margin": 50.0,
        "min_goal_distance": 150.0,
        "num_obstacles": 4,
        "ray_range": 150.0,
    },
    views=(
        View(
            "obstacles",
            obstacle_rows,
            "The obstacles (M, 3): x, y, radius [cm], a copy; a radius-0 row is no obstacle "
            "(an empty slot: M rows whatever the episode's count).",
            vector_doc="Every car's obstacles (N, M, 3): x, y, radius [cm], a copy; radius-0 "
            "rows are empty slots.",
        ),
    ),
)
