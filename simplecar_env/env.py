"""The one Gymnasium adapter around :mod:`simplecar_env.dynamics`, for every task of the suite.

:class:`TaskEnv` is generic: a :class:`~simplecar_env.task.Task` supplies the config class, the
spaces, the compiled kernels and the episode starts. Each registered env is a subclass that
names its task and carries its spec as its docstring; none adds behaviour.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from simplecar_env import arrive, goal, kernel, obstacles, reach, tour
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.dynamics import ACTION_DIM, STATE_DIM
from simplecar_env.kernel import KERNEL_DTYPES
from simplecar_env.randomize import Mismatch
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
        a = action if type(action) is np.ndarray else kernel.kernel_actions(action)
        if a.shape != _ACTION_SHAPE:
            raise ValueError(f"action must have shape {_ACTION_SHAPE}, got {a.shape}")
        if a.dtype not in KERNEL_DTYPES:
            a = kernel.kernel_actions(a)
        if self._delayed is not None:  # the kernel checks the applied action: check this one
            if kernel.first_non_finite(a) >= 0:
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
    __doc__ = reach.SPEC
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
