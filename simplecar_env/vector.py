"""SimpleCarVectorEnv: N cars stepped by one compiled call, no Python loop per car.

It runs the same :func:`simplecar_env.reach.transition` kernel (hence the same
:func:`simplecar_env.dynamics.integrate`) and the same :func:`~simplecar_env.reach.sample_car`
as :class:`~simplecar_env.env.SimpleCarEnv`, with one random generator per car seeded as
Gymnasium's sync vector env seeds its sub-envs (``reset(seed=s)`` → car i gets ``s + i``), so
it reproduces N single envs transition for transition, across autoresets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from simplecar_env import reach
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.dynamics import ACTION_DIM, PARALLEL_MIN_CARS, STATE_DIM
from simplecar_env.reach import (
    CAR_DIM,
    GX,
    O_DISTANCE,
    O_FORCE,
    O_REWARD,
    O_TORQUE,
    OBS_DIM,
    OUT_DIM,
    OUTPUTS,
)
from simplecar_env.validate import integer

_AUTORESET_MODES = {
    AutoresetMode.NEXT_STEP: AutoresetMode.NEXT_STEP,
    AutoresetMode.SAME_STEP: AutoresetMode.SAME_STEP,
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
}


class SimpleCarVectorEnv(VectorEnv):
    """``num_envs`` independent SimpleCar-v0 episodes, batched.

    Spaces, reward, termination and info keys are those of
    :class:`~simplecar_env.env.SimpleCarEnv`, batched: ``info`` is a dict of ``(N,)`` arrays
    (``distance``, ``force``, ``torque``, ``is_success``, ``out_of_bounds``) and
    ``info["reward_terms"]`` a dict of ``(N,)`` arrays. Every key is present for every car, so
    no ``_key`` masks are added.

    Truncation comes from this env's own step counter: car i is truncated on its
    ``max_episode_steps``-th step (default: the config's, 400), as ``TimeLimit`` does it.

    Autoreset (``autoreset_mode``):

    - ``"next_step"`` (default, Gymnasium's): the step after a car's episode ends resets it,
      ignoring its action and returning its first observation with reward 0 and both flags
      False; ``info`` of that car then holds its reset values.
    - ``"same_step"``: a finished car is reset within the step that ended it; the returned
      observation is the new episode's first, the last one is in ``info["final_obs"]``
      (``(N, 8)``, valid where ``info["_final_obs"]``). SB3's VecEnv works this way.

    Args:
        num_envs: number of cars N.
        render_mode: ``"rgb_array"`` or None; ``render()`` returns a tuple of frames.
        render_cars: how many cars ``render()`` draws, from car 0 (default 1).
        max_episode_steps: truncation length; ``gym.make_vec`` passes the registered one.
        autoreset_mode: ``"next_step"`` or ``"same_step"`` (or an ``AutoresetMode``).
        config, **overrides: as for :class:`~simplecar_env.env.SimpleCarEnv`.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 20,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_cars: int = 1,
        config: EnvConfigLike = None,
        **overrides: Any,
    ) -> None:
        num_envs = integer("num_envs", num_envs, ge=1)
        self.config = resolve_config(config, **overrides)
        if max_episode_steps is None:
            max_episode_steps = self.config.max_episode_steps
        max_episode_steps = integer("max_episode_steps", max_episode_steps, ge=1)
        mode = _AUTORESET_MODES.get(autoreset_mode)  # type: ignore[call-overload]
        if mode is None:
            raise ValueError(
                f"autoreset_mode must be 'next_step' or 'same_step', got {autoreset_mode!r}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        render_cars = integer("render_cars", render_cars, ge=1, le=num_envs)

        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.metadata = {
            **self.metadata,
            "render_fps": round(1.0 / self.config.car.dt),
            "autoreset_mode": mode,
        }
        self.single_observation_space, self.single_action_space = reach.spaces_of(self.config)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._params = reach.pack_params(self.config)
        # Row i is car i's (x, y, θ, v, ω, gx, gy): the kernels take state and goal as one.
        self._cars = np.zeros((n, CAR_DIM))
        self._state = self._cars[:, :STATE_DIM]  # views, for reading
        self._goal = self._cars[:, GX:]
        self._out = np.zeros((n, OUT_DIM))  # the last step's results, a row per car
        self._transition = reach.transition_parallel if n >= PARALLEL_MIN_CARS else reach.transition
        self._steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=bool)
        self._rngs: list[np.random.Generator] | None = None
        self._options: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        self.render_cars = render_cars
        self._renderers: list[Any] = []

    # -- seeding and resets ---------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every car. ``seed=s`` seeds car i with s + i; a list gives one seed per car.

        ``options`` (``start`` / ``goal``) apply to every car, as the sync vector env passes
        them to each sub-env; they are used for this reset only, not for autoresets.
        """
        super().reset(seed=seed if isinstance(seed, int) else None)
        n = self.num_envs
        if seed is None:
            seeds: Sequence[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset got {len(seeds)} seeds for {n} envs")
        if self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i, s in enumerate(seeds):
                if s is not None:
                    self._rngs[i] = seeding.np_random(s)[0]
        self._options = reach.parse_reset_options(options, self.config)
        obs = np.empty((n, OBS_DIM), dtype=np.float32)
        self._reset_rows(np.arange(n), obs, self._options)
        self._steps[:] = 0
        self._done[:] = False
        self._out = np.zeros((n, OUT_DIM))
        for renderer in self._renderers:
            renderer.reset()
        info = {
            "distance": self._distances(),
            "is_success": np.zeros(n, dtype=bool),
        }
        return obs, info

    def _reset_rows(
        self,
        rows: np.ndarray,
        obs: np.ndarray,
        options: tuple[np.ndarray | None, np.ndarray | None] = (None, None),
    ) -> None:
        """Start new episodes for cars ``rows``, writing their observations into ``obs``."""
        assert self._rngs is not None
        start, goal = options
        cars, rngs, config = self._cars, self._rngs, self.config
        for i in rows.tolist():
            cars[i] = reach.sample_car(rngs[i], config, start, goal)
        reach.observe_rows(cars, rows, obs)

    def _distances(self, rows: Any = slice(None)) -> np.ndarray:
        offset = self._goal[rows] - self._state[rows, :2]
        return np.hypot(offset[:, 0], offset[:, 1])

    # -- stepping ---------------------------------------------------------------------------
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._rngs is None:
            raise RuntimeError("SimpleCarVectorEnv.step() called before reset()")
        a = np.asarray(actions)
        if a.shape != (self.num_envs, ACTION_DIM):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, {ACTION_DIM}), got {a.shape}"
            )
        if a.dtype.char not in "fd":  # the kernel is compiled for float32 and float64
            a = a.astype(np.float64)
        if not a.flags.c_contiguous:
            a = np.ascontiguousarray(a)
        n = self.num_envs
        flat_obs = np.empty(n * OBS_DIM, dtype=np.float32)
        flat_out = np.empty(n * OUT_DIM)
        bad = self._transition(self._cars, a, self._params, flat_obs, flat_out)
        if bad >= 0:
            raise ValueError(f"actions must be finite, got {a[bad]!r} for env {bad}")
        # Fresh arrays every step: everything handed out below is a view nobody else writes.
        obs = flat_obs.reshape(n, OBS_DIM)
        out = self._out = flat_out.reshape(n, OUT_DIM)
        info, terminated = OUTPUTS.batched_step(out)  # info's values are views of `out`
        self._steps += 1
        truncated = self._steps >= self.max_episode_steps

        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            rows = np.flatnonzero(self._done)
            if len(rows):
                self._reset_rows(rows, obs)
                out[rows] = 0.0
                out[rows, O_DISTANCE] = self._distances(rows)
                OUTPUTS.clear_flags(info, rows)
                terminated[rows] = False
                truncated[rows] = False
                self._steps[rows] = 0
            self._done = terminated | truncated
            return obs, out[:, O_REWARD], terminated, truncated, info

        done = terminated | truncated
        rows = np.flatnonzero(done)
        if len(rows):
            info["final_obs"] = obs.copy()
            info["_final_obs"] = done
            self._reset_rows(rows, obs)
            self._steps[rows] = 0
        return obs, out[:, O_REWARD], terminated, truncated, info

    # -- rendering --------------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray, ...] | None:
        """Frames of cars 0 … ``render_cars`` − 1, a tuple, as Gymnasium's vector API has it.

        Each car keeps its own trail; a car's trail restarts when its episode does.
        """
        if self.render_mode is None:
            gym.logger.warn("SimpleCarVectorEnv.render() called without render_mode='rgb_array'")
            return None
        if not self._renderers:
            from simplecar_env.rendering import Renderer

            fps = self.metadata["render_fps"]
            self._renderers = [
                Renderer(self.config, self.render_mode, fps) for _ in range(self.render_cars)
            ]
        frames = []
        for i, renderer in enumerate(self._renderers):
            if self._steps[i] == 0:
                renderer.reset()
            frames.append(
                renderer.draw(
                    self._state[i],
                    self._goal[i],
                    float(self._steps[i]) * self.config.car.dt,
                    self._out[i, O_FORCE],
                    self._out[i, O_TORQUE],
                )
            )
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        for renderer in self._renderers:
            renderer.close()
        self._renderers = []

    @property
    def states(self) -> np.ndarray:
        """The physical states (N, 5), a copy."""
        return self._state.copy()

    @property
    def goals(self) -> np.ndarray:
        """The goals (N, 2) [cm], a copy."""
        return self._goal.copy()
