"""A model-predictive planner: the privileged reference the law and the learned drivers are
measured against.

Sampling-based MPC in the MPPI form (Williams et al. 2017). At every step, for every car at
once, it rolls ``samples`` candidate action sequences of ``horizon`` steps out through the
env's own physics (:func:`simplecar_env.dynamics.integrate`, the function every task's kernel
steps its cars with), scores each by the time it would take to finish (:func:`time_to_go`
after the horizon) plus penalties for touching an obstacle or leaving the arena, and moves its
plan towards the softmin-weighted mean of the candidates, ``iterations`` times. It applies the
plan's first action and keeps the rest, shifted by a step, as the next step's starting plan.

**It is privileged, and says so.** Unlike the law and PPO, which see only the observation, it
reads each car's true state, its car's constants (a randomized car's own), its goal or
waypoints and the obstacle layout from the env (:meth:`Planner.attach`). It does not model
action delays or observation noise (it does not read observations at all). So it answers "how
fast can this car do this task?", not "what can be learned from the sensors?".

Everything is deterministic: the candidates' noise is one SplitMix64 stream per episode
(:func:`~simplecar_env.splitmix.splitmix_uniform`), seeded from the episode's start row and
drawn in the same order every time, so an episode plans the same whichever batch it runs in,
on any number of threads.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.evaluate import Policy
from agents.policies.mpc_search import SETTINGS_ORDER, legs, plan
from agents.policies.presets import read_preset_file
from simplecar_env.configfile import ConfigFile
from simplecar_env.settings import setting
from simplecar_env.task import GX, GY

__all__ = [
    "DEFAULT_PLANNER_PRESET",
    "PLANNER_PRESETS_FILE",
    "Planner",
    "PlannerSettings",
    "Scene",
    "read_planner_presets",
    "reach_scene",
]

PLANNER_PRESETS_FILE = "agents/data/planner.yaml"
DEFAULT_PLANNER_PRESET = "default"
MAX_HORIZON = 400
MAX_SAMPLES = 4096
MAX_ITERATIONS = 16


@dataclass(frozen=True)
class PlannerSettings(ConfigFile):
    """One planner preset: the search (horizon, samples, iterations, noise, temperature) and
    the costs it minimises, in seconds (a candidate's cost is the time it predicts to finish).
    """

    horizon: int = setting(30, "steps each candidate looks ahead", unit="steps", ge=1,
                           le=MAX_HORIZON)  # fmt: skip
    samples: int = setting(128, "candidate sequences per car per iteration", ge=2,
                           le=MAX_SAMPLES)  # fmt: skip
    iterations: int = setting(2, "sample-and-update rounds per step", ge=1, le=MAX_ITERATIONS)
    noise: float = setting(
        0.5, "standard deviation of the candidates around the plan, of the normalised action",
        gt=0.0, le=10.0,
    )  # fmt: skip
    smoothing: float = setting(
        0.8, "the noise's correlation from step to step (AR(1) coefficient; 0: white)",
        ge=0.0, lt=1.0,
    )  # fmt: skip
    temperature: float = setting(
        0.02, "MPPI's λ: candidates weigh exp(−(cost − best) / λ)", unit="s", gt=0.0, le=1e3
    )
    collision_cost: float = setting(
        100.0, "added for touching an obstacle (the candidate ends there)", unit="s", ge=0.0,
        le=1e6,
    )  # fmt: skip
    out_of_bounds_cost: float = setting(
        100.0, "added for leaving the arena (the candidate ends there)", unit="s", ge=0.0,
        le=1e6,
    )  # fmt: skip
    heading_weight: float = setting(
        1.0, "weight of the time to turn towards the target in the cost to go", ge=0.0, le=1e3
    )
    control_weight: float = setting(
        0.0, "cost of ‖u‖² per second of the plan", unit="s", ge=0.0, le=1e3
    )

    @property
    def rollouts(self) -> int:
        """Car steps simulated per car per decision: samples · horizon · iterations."""
        return self.samples * self.horizon * self.iterations


def read_planner_presets(path: str | os.PathLike[str] | None = None) -> dict[str, PlannerSettings]:
    """Every preset of a planner YAML file (default: the shipped ``agents/data/planner.yaml``),
    by name; each preset's unknown keys and bad values are refused, naming the preset."""
    return read_preset_file(
        path, PLANNER_PRESETS_FILE, PlannerSettings, "planner presets file", "planner settings",
        "planner preset",
    )  # fmt: skip


@dataclass(frozen=True)
class Scene:
    """What the planner knows of each of N cars' episodes beyond the car: batched arrays.

    ``targets`` (N, K, 2) are visited in order from ``current`` (N,) (K = 1: the goal);
    success is within ``goal_radius`` of the last with |v| ≤ ``stop_speed`` (inf: any speed);
    ``obstacles`` (N, M, 3) are disks (x, y, r), r = 0 none, touched within ``car_radius``.
    """

    targets: np.ndarray
    current: np.ndarray
    goal_radius: float
    arena: float
    stop_speed: float = math.inf
    obstacles: np.ndarray | None = None
    car_radius: float = 0.0


# A task's scene from its car rows and config: agents.suite's entry names it per task.
SceneFn = Callable[[np.ndarray, Any], Scene]


def reach_scene(rows: np.ndarray, config: Any) -> Scene:
    """A one-goal task's scene: the target (gx, gy); a stop speed if the config has one
    (SimpleCarArrive-v0 and its goal form)."""
    return Scene(
        targets=np.ascontiguousarray(rows[:, None, GX : GY + 1]),
        current=np.zeros(len(rows), dtype=np.int64),
        goal_radius=float(config.goal_radius),
        arena=float(config.arena_half_size),
        stop_speed=float(getattr(config, "stop_speed", math.inf)),
    )


def tour_scene(rows: np.ndarray, config: Any) -> Scene:
    """SimpleCarTour-v0's scene: its waypoints, from the current one on."""
    from simplecar_env import tour

    return Scene(
        targets=np.ascontiguousarray(tour.waypoints(rows)),
        current=rows[:, tour.TK].astype(np.int64),
        goal_radius=float(config.goal_radius),
        arena=float(config.arena_half_size),
    )


def obstacles_scene(rows: np.ndarray, config: Any) -> Scene:
    """SimpleCarObstacles-v0's scene: the goal and the obstacle layout."""
    from simplecar_env.obstacles import obstacle_rows

    return Scene(
        targets=np.ascontiguousarray(rows[:, None, GX : GY + 1]),
        current=np.zeros(len(rows), dtype=np.int64),
        goal_radius=float(config.goal_radius),
        arena=float(config.arena_half_size),
        obstacles=np.ascontiguousarray(obstacle_rows(rows)),
        car_radius=float(config.car_radius),
    )


class Planner(Policy):
    """Sampling MPC (MPPI) over the env's own physics; privileged: see the module docstring.

    ``Planner(settings, scene, name, task)`` plans with one :class:`PlannerSettings`;
    ``scene`` reads the task's targets and obstacles from its car rows (:data:`SceneFn`,
    default a one-goal task's), so it is a planner for one task (``task``, an env id: an env
    of another is refused at :meth:`attach`). Before it drives, :meth:`attach` it to the env
    (the evaluator, ``record`` and ``play`` do, after each reset); :meth:`predict` then plans
    for the env's cars as they are: it takes the observation only to check that it is of
    the attached env's cars (its batch size).

    A car's plan starts afresh at the first step of each of its episodes, which it reads from
    the env's step counter (so ``episode_start`` may be left out; given, it also starts
    those cars afresh). It does not model an action delay (``action_delay``): an env with
    one gets a warning at :meth:`attach`.
    """

    def __init__(self, settings: PlannerSettings, scene: SceneFn = reach_scene,
                 name: str = DEFAULT_PLANNER_PRESET, task: str | None = None) -> None:  # fmt: skip
        if not isinstance(settings, PlannerSettings):
            raise ValueError(f"settings must be PlannerSettings, got {settings!r}")
        self.settings = settings
        self.scene = scene
        self.name = name
        self.task = task
        self._env: Any = None
        self._driving: np.ndarray | None = None
        self._plans = np.zeros((0, settings.horizon, 2))
        self._keys = np.zeros(0, dtype=np.uint64)
        self._numbers = np.array([float(getattr(settings, name)) for name in SETTINGS_ORDER])

    def attach(self, env: Any) -> None:
        """Drive ``env``'s cars (a task's env or vector env, wrapped or not): read their rows,
        parameters and step counts at every :meth:`predict`. Its plans start afresh."""
        env = getattr(env, "unwrapped", env)
        if not hasattr(env, "planner_view"):
            raise ValueError(
                f"the planner needs a simplecar env to plan in (it reads the cars' true "
                f"state), got {type(env).__name__}"
            )
        own = env.task.env_id
        if self.task is not None and own != self.task:
            raise ValueError(
                f"this planner plans {self.task} (its scene: targets and obstacles), not "
                f"{own}; make one for {own}: agents.suite.make_planner(NAME, {own!r})"
            )
        if getattr(env.config, "action_delay", 0):
            warnings.warn(
                f"the planner does not model action_delay ({env.config.action_delay} steps): "
                "it plans as if each action acted at once",
                stacklevel=2,
            )
        self._env = env
        self._plans = np.zeros((0, self.settings.horizon, 2))
        self._driving = None

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if self._env is None:
            raise RuntimeError(
                "Planner.predict before attach(env): the planner is privileged and plans "
                "in the env itself; call planner.attach(env) after env.reset()"
            )
        rows, params, config, steps = self._env.planner_view()
        n = len(rows)
        single = np.ndim(_flat(observation)) == 1
        batch = 1 if single else len(_flat(observation))
        if batch != n:
            raise ValueError(
                f"Planner.predict got observations of {batch} car(s), but the env it is "
                f"attached to has {n}: attach it to the env it drives (planner.attach(env))"
            )
        if self._plans.shape[0] != n:
            self._plans = np.zeros((n, self.settings.horizon, 2))
            self._keys = np.zeros(n, dtype=np.uint64)
        # A car's first step: its row is its episode's start (with next-step autoreset, the
        # step after a done, not the done's: the env's counter tells which).
        fresh = steps == 0
        if episode_start is not None:
            given = np.asarray(episode_start, dtype=bool).reshape(-1)
            if given.shape != (n,):
                raise ValueError(
                    f"episode_start must hold a flag per car ({n}), got shape {given.shape}"
                )
            fresh = fresh | given
        if fresh.any():
            self._plans[fresh] = 0.0
            self._keys[fresh] = _episode_keys(rows[fresh])
        scene = self.scene(rows, config)
        obstacles = scene.obstacles
        if obstacles is None:
            obstacles = np.zeros((n, 0, 3))
        first = np.empty((n, 2))
        s = self.settings
        plan(
            np.ascontiguousarray(rows[:, : GX]), np.ascontiguousarray(params),
            scene.targets, legs(scene.targets), scene.current, scene.goal_radius,
            scene.stop_speed, scene.arena, obstacles, scene.car_radius, self._plans,
            self._keys, self._numbers, s.samples, s.iterations, self._active(n), first,
        )  # fmt: skip
        action = first.astype(np.float32)
        return (action[0] if single else action), None

    def drive_only(self, active: np.ndarray) -> None:
        """Plan from now on only for the cars where ``active`` is True (the others get a zero
        action): the evaluator's cars that have finished their one episode cost nothing.
        :meth:`attach` plans for every car again."""
        active = np.asarray(active, dtype=bool)
        n = len(self._plans) or None  # the cars planned for so far (none yet: any count)
        if active.ndim != 1 or (n is not None and len(active) != n):
            raise ValueError(f"drive_only needs a flag per car ({n}), got shape {active.shape}")
        self._driving = active.copy()

    def _active(self, n: int) -> np.ndarray:
        driving = self._driving
        return np.ones(n, dtype=bool) if driving is None else driving

    def act(self, observation: Any, deterministic: bool = True) -> np.ndarray:
        return self.predict(observation, deterministic=deterministic)[0]

    def __repr__(self) -> str:
        s = self.settings
        return (
            f"Planner({self.name}: horizon={s.horizon}, samples={s.samples}, "
            f"iterations={s.iterations})"
        )


def _flat(observation: Any) -> Any:
    """The array part of an observation: a goal task's dict's ``observation``."""
    return observation["observation"] if isinstance(observation, dict) else observation


def _episode_keys(rows: np.ndarray) -> np.ndarray:
    """A noise key per episode from its car row at the start: the same episode draws the same
    candidates in any batch, at any position."""
    bits = np.ascontiguousarray(rows).view(np.uint64)
    key = np.full(len(rows), 0x243F6A8885A308D3, dtype=np.uint64)
    with np.errstate(over="ignore"):
        for j in range(bits.shape[1]):
            key = (key ^ bits[:, j]) * np.uint64(0x100000001B3)
    return key
