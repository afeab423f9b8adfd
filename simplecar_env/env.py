"""The one Gymnasium adapter around :mod:`simplecar_env.dynamics`, for every task of the suite.

:class:`TaskEnv` is generic: a :class:`~simplecar_env.task.Task` supplies the config class, the
spaces, the compiled kernels and the episode starts. Each registered env is a subclass that
names its task and carries its spec as its docstring; none adds behaviour.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from simplecar_env import arrive, goal, obstacles, reach, tour
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.dynamics import ACTION_DIM, STATE_DIM
from simplecar_env.randomize import Mismatch
from simplecar_env.reach import KERNEL_DTYPES
from simplecar_env.task import GX, Task
from simplecar_env.validate import echo

__all__ = [
    "GoalTaskEnv",
    "SimpleCarArriveEnv",
    "SimpleCarArriveGoalEnv",
    "SimpleCarEnv",
    "SimpleCarGoalEnv",
    "SimpleCarObstaclesEnv",
    "SimpleCarTourEnv",
    "TaskEnv",
]

_ACTION_SHAPE = (ACTION_DIM,)
_ROWS = np.zeros(1, dtype=np.int64)  # observe_rows' rows argument for the one car
_ZERO_STEPS = np.zeros(1, dtype=np.int64)  # the noise's step at reset


class TaskEnv(gym.Env[np.ndarray, np.ndarray]):
    """One car on one :class:`~simplecar_env.task.Task` (the class attribute ``task``).

    See the registered subclasses for the specs: :class:`SimpleCarEnv` (SimpleCar-v0),
    :class:`SimpleCarArriveEnv`, :class:`SimpleCarTourEnv`, :class:`SimpleCarObstaclesEnv`.
    """

    task: ClassVar[Task]
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        render_mode: str | None = None,
        config: EnvConfigLike = None,
        **overrides: Any,
    ) -> None:
        task = self.task
        self.config = resolve_config(config, task.config_class, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        # render_fps follows dt so recorded video plays in real time.
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.car.dt)}
        self.observation_space, self.action_space = task.spaces(self.config)

        # Its car (drawn per episode, with randomize), noise and action queue; the kernels'
        # parameters are its (1, P) array.
        self._mismatch = Mismatch(task, self.config, 1)
        self._params = self._mismatch.params
        # One row (x, y, θ, v, ω, gx, gy, task columns …): the kernels take it as one buffer.
        self._cars = np.zeros((1, task.row_dim(self.config)))
        self._obs = np.zeros(task.obs_dim(self.config), dtype=np.float32)
        self._out = np.zeros(task.outputs.width)  # the last step's results, for the readout
        self._renderer: Any = None
        self._has_reset = False
        self._elapsed_steps = 0
        self._derive()

    def _derive(self) -> None:
        """Views and the task's functions, held here for the step's fast path; not pickled."""
        self._state = self._cars[:, :STATE_DIM]
        self._goal = self._cars[:, GX : GX + 2]
        self._transition = self.task.transition
        self._single_step = self.task.outputs.single_step
        m = self._mismatch
        self._delayed = m.delayed if m.delay else None
        self._noisy = m.noisy if m.noise else None
        self._car_info = m.randomization is not None

    # -- the Gymnasium API --------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        task = self.task
        # Options first: a refused reset must leave everything as it was, the RNG included.
        parsed = task.parse_options(options, self.config)
        if options is None:  # nothing to refuse: drawing a start cannot fail
            super().reset(seed=seed)
            row = task.sample(self.np_random, self.config, parsed)
        else:
            row = self._sample_or_restore(seed, parsed)
        self._cars[0] = row
        self._mismatch.start(_ROWS, (self.np_random,))  # after the start: the same draws
        obs = np.empty_like(self._obs)
        task.observe_rows(self._cars, _ROWS, obs.reshape(1, -1), self._params)
        self._out[:] = 0.0
        task.reset_outputs(self._cars, self._out.reshape(1, -1), self.config)
        self._has_reset = True
        self._elapsed_steps = 0
        if self._noisy is not None:
            self._noisy(obs.reshape(1, -1), _ROWS, _ZERO_STEPS)
        if self._renderer is not None:
            self._renderer.reset()
        if self.render_mode == "human":
            self.render()
        info = task.outputs.row_reset_info(self._out)
        if self._car_info:
            info["car"] = self._mismatch.car_info(0)
        return obs, info

    def _sample_or_restore(self, seed: int | None, parsed: Any) -> np.ndarray:
        """A start drawn for options that may leave none (given obstacles); if the draw is
        refused, the generator is put back as it was, so the reset changes nothing."""
        generator, generator_seed = self._np_random, self._np_random_seed
        state = None if generator is None else generator.bit_generator.state
        super().reset(seed=seed)
        try:
            return self.task.sample(self.np_random, self.config, parsed)
        except ValueError:
            self._np_random = generator
            self._np_random_seed = generator_seed
            if generator is not None and state is not None:
                generator.bit_generator.state = state
            raise

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._has_reset:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        # The fast path is a float32/float64 ndarray; every other input takes the slow one.
        a = action if type(action) is np.ndarray else reach.kernel_actions(action)
        if a.shape != _ACTION_SHAPE:
            raise ValueError(f"action must have shape {_ACTION_SHAPE}, got {a.shape}")
        if a.dtype not in KERNEL_DTYPES:
            a = reach.kernel_actions(a)
        if self._delayed is not None:  # the kernel checks the applied action: check this one
            if reach.first_non_finite(a) >= 0:
                raise ValueError(f"action must be finite, got {echo(action)}")
            a = self._delayed(a)
        if self._transition(self._cars, a, self._params, self._obs, self._out) >= 0:
            raise ValueError(f"action must be finite, got {echo(action)}")
        self._elapsed_steps += 1
        if self._noisy is not None:
            self._noisy(self._obs.reshape(1, -1), _ROWS, np.array([self._elapsed_steps]))
        reward, terminated, info = self._single_step(self._out)
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), reward, terminated, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                f"{type(self).__name__}.render() called without a render_mode; pass "
                'render_mode="rgb_array" or "human" to gym.make.'
            )
            return None
        if self._renderer is None:
            from simplecar_env.rendering import Renderer

            self._renderer = Renderer(
                self.config, self.render_mode, self.metadata["render_fps"], self.task.env_id
            )
        outputs = self.task.outputs
        return self._renderer.draw(
            self._state[0],
            self._goal[0],
            self._elapsed_steps * self.config.car.dt,
            self._out[outputs.value("force")],
            self._out[outputs.value("torque")],
            self.task.scene(self._cars[0], self.config),
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- read-only views for tools and tests --------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The physical state (x, y, θ, v, ω), a copy."""
        return self._state[0].copy()

    @property
    def goal(self) -> np.ndarray:
        """The current target (gx, gy) [cm], a copy."""
        return self._goal[0].copy()

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame surfaces don't pickle; a new one is made lazily
        for key in ("_state", "_goal", "_transition", "_single_step", "_delayed", "_noisy"):
            del state[key]  # rebuilt by _derive, so that views stay views
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._derive()


# Each registered class names gym.Env among its direct bases again (the MRO is unchanged): tools
# such as skrl's wrap_env recognise an env by its class's direct bases only.
class SimpleCarEnv(TaskEnv, gym.Env):
    r"""Drive a rigid disk that always moves along its own heading to a goal point.

    ## Description
    The "simple car" of the 2D steering note (``shared/seed/2d-steering-model.md``): a disk
    of mass ``m`` and inertia ``I`` in the XY plane, pushed by a force ``f`` along its
    heading and turned by a torque ``τ`` about z, integrated with the note's explicit Euler
    scheme (see :mod:`simplecar_env.dynamics`). The task is to reach a goal point.

    ## Action space
    ``Box(-1, 1, (2,), float32)``, the normalised control u = [f, τ]:

    | idx | action | physical value                 | unit        |
    |-----|--------|--------------------------------|-------------|
    | 0   | force  | ``u[0] · car.max_force`` (200)  | kg·cm/s²    |
    | 1   | torque | ``u[1] · car.max_torque`` (40)  | kg·cm²/s²   |

    Out-of-range actions are clipped to [-1, 1]; NaN/inf or a shape other than (2,) raise
    ``ValueError``. The physical (f, τ) applied are in ``info["force"]``, ``info["torque"]``.
    Lists, ints and floats of any precision or byte order are converted (a float32/float64
    ndarray is the fast path); bools, complex numbers, strings (numeric ones too), datetimes,
    timedeltas and objects raise ``ValueError`` naming the dtype, instead of being coerced.

    ## Observation space
    ``Box(-high, high, (8,), float32)``; every bound holds on every step:

    | idx | observation    | bound (defaults)                      | unit  |
    |-----|----------------|---------------------------------------|-------|
    | 0   | x              | L + v_max·dt (510)                    | cm    |
    | 1   | y              | L + v_max·dt (510)                    | cm    |
    | 2   | cos θ          | 1                                     |       |
    | 3   | sin θ          | 1                                     |       |
    | 4   | v              | car.max_speed (200)                   | cm/s  |
    | 5   | ω              | car.max_turn_rate (4)                 | rad/s |
    | 6   | goal dx (body) | √2·(2L + v_max·dt) (1428)             | cm    |
    | 7   | goal dy (body) | √2·(2L + v_max·dt) (1428)             | cm    |

    (dx, dy) is the goal relative to the car in the car's own frame: +dx ahead, +dy left.

    ## Rewards
    ``reward = progress + time + control + success + out_of_bounds``, each term in
    ``info["reward_terms"]``:

    - progress = ``progress_weight · (d_{t-1} − d_t)``, potential-based shaping on the
      distance d to the goal (0.01 per cm);
    - time = ``−time_penalty`` every step (−0.01);
    - control = ``−control_weight · ‖u‖²`` of the clipped normalised action (≤ 0.002);
    - success = ``+success_bonus`` on the step that reaches the goal (+10);
    - out_of_bounds = ``−out_of_bounds_penalty`` on the step that leaves the arena (−10).

    ## Starting state
    At rest (v = ω = 0) at a uniform position in the spawn square
    ``[-(L − spawn_margin), L − spawn_margin]²`` (±400 cm) with a uniform heading in
    [-π, π); the goal is uniform over the points of the same square at least
    ``min_goal_distance`` (100 cm) away: drawn by rejection at most 64 times, then
    constructed directly, so every reset takes bounded time.
    ``reset(options={"start": [x, y, θ, v, ω], "goal": [gx, gy]})`` sets either or both
    exactly (start inside the arena, |v| ≤ max_speed, |ω| ≤ max_turn_rate; a heading outside
    [-π, π) is wrapped into it; a start with no such goal is refused). A refused ``reset``
    raises ``ValueError`` and changes nothing, not even the RNG that ``seed`` would have
    reseeded.

    ## Episode end
    - terminated, success: distance ≤ ``goal_radius`` (20 cm); ``info["is_success"]`` is
      True on that step and False on every other;
    - terminated, failure: |x| or |y| > L (500 cm), with the out-of-bounds penalty;
    - truncated: by the registered ``max_episode_steps`` (400 steps = 20 s); this class
      itself never truncates. ``gym.make("SimpleCar-v0", max_episode_steps=N)`` changes it.

    ## Arguments
    ``gym.make("SimpleCar-v0", render_mode=None, config=None, **overrides)``: ``config`` is
    an :class:`~simplecar_env.config.EnvConfig`, a mapping or a YAML path (e.g.
    ``configs/env.yaml``); ``overrides`` are EnvConfig fields (``car`` may be a partial
    mapping), e.g. ``gym.make("SimpleCar-v0", goal_radius=30, car={"mass": 2.0})``.
    Unknown keys and bad values raise ``ValueError``. ``render_mode`` is ``"human"`` or
    ``"rgb_array"`` (uint8 H×W×3, H = W = ``screen_size``).

    Limits, beyond which a value is refused naming the field and the limit: they keep every
    observation bound finite and resolved to 1/8 cm or better in float32, and a frame small.

    | field                                       | limit                                |
    |---------------------------------------------|--------------------------------------|
    | ``arena_half_size`` L                       | (0, 1e5] cm                          |
    | ``spawn_margin``                            | [0, L)                               |
    | ``min_goal_distance``                       | (goal_radius, √2·(L − spawn_margin)) |
    | ``goal_radius``                             | (0, min_goal_distance)               |
    | ``max_episode_steps``                       | [1, 1e9]                             |
    | reward weights, bonus, penalty              | [0, 1e6]                             |
    | ``screen_size``                             | [16, 4096] px, a multiple of 16      |
    | ``car.mass``, ``car.inertia``               | (0, 1e6] kg, kg·cm²                  |
    | ``car.dt``                                  | [1e-4, 1] s                          |
    | ``car.max_force``, ``car.max_torque``       | (0, 1e6]                             |
    | ``car.max_speed``, ``car.max_turn_rate``    | (0, 1e6] cm/s, rad/s                 |

    ``min_goal_distance`` must stay below √2·(L − spawn_margin) (566 cm by default): from a
    start at the centre of the spawn square, no point of it is farther than a corner.

    ## Model mismatch (every task; all off by default, see :mod:`simplecar_env.randomize`)
    - ``randomize={"mass": [lo, hi], "inertia": …, "max_force": …, "max_torque": …}``:
      factors of the nominal ``car``'s fields in [0.01, 100], drawn log-uniformly per
      episode at reset from the env's generator, after the start (so the starts and goals
      are the nominal ones); ``[f, f]`` fixes a factor and draws nothing. The drawn car is
      ``info["car"]`` at reset (its CarParams fields); the observation does not show it.
    - ``observation_noise={"x": 2.0, "v": 5.0, …}``: Gaussian noise of that standard
      deviation on those observation entries, in their units, clipped to the observation
      space; reward and termination see the true state.
    - ``action_delay=k`` (≤ 1000): each action acts k steps after it is given; the first k
      steps of an episode apply none. ``info["force"]``, ``info["torque"]`` and the control
      cost are those of the applied action.

    ## Info
    ``distance`` [cm], ``force``, ``torque`` (physical), ``is_success``, ``out_of_bounds``,
    ``reward_terms``. ``reset`` returns ``distance`` and ``is_success`` (False), and with
    ``randomize`` the episode's ``car``.

    ## Version history
    - v0: initial release.
    """

    task = reach.TASK


class SimpleCarArriveEnv(TaskEnv, gym.Env):
    __doc__ = arrive.SPEC
    task = arrive.TASK


class SimpleCarTourEnv(TaskEnv, gym.Env):
    __doc__ = tour.SPEC
    task = tour.TASK

    @property
    def goals(self) -> np.ndarray:
        """The tour's waypoints (K, 2) [cm], in order, a copy."""
        return tour.waypoints(self._cars[0]).copy()


class SimpleCarObstaclesEnv(TaskEnv, gym.Env):
    __doc__ = obstacles.SPEC
    task = obstacles.TASK

    @property
    def obstacles(self) -> np.ndarray:
        """The obstacles (M, 3): x, y, radius [cm], a copy; a radius-0 row is no obstacle."""
        return obstacles.obstacle_rows(self._cars[0]).copy()


class GoalTaskEnv(goal.GoalConditioned, TaskEnv):
    """A goal-conditioned task's env: observations as the task's ``Dict`` (views of one fresh
    array per step), and the ``GoalEnv`` methods (:class:`~simplecar_env.goal.GoalConditioned`).
    The Box tasks' step stays as it is: the conversion lives here only."""

    def reset(  # type: ignore[override]
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        return self.task.as_observation(obs), info

    def step(  # type: ignore[override]
        self, action: Any
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = super().step(action)
        return self.task.as_observation(obs), reward, terminated, truncated, info


class SimpleCarGoalEnv(GoalTaskEnv, gym.Env):
    __doc__ = goal.SPEC
    task = goal.TASK


class SimpleCarArriveGoalEnv(GoalTaskEnv, gym.Env):
    __doc__ = goal.SPEC.replace("SimpleCarGoal-v0.", "SimpleCarArriveGoal-v0.", 1)
    task = goal.ARRIVE_TASK
