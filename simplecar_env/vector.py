"""TaskVectorEnv: N cars of one task stepped by one compiled call, no Python loop per car.

It runs the same task kernels (hence the same :func:`simplecar_env.dynamics.integrate`) and
the same episode starts as :class:`~simplecar_env.env.TaskEnv`, with one random generator per
car seeded as Gymnasium's sync vector env seeds its sub-envs (``reset(seed=s)`` → car i gets
``s + i``), so it reproduces N single envs transition for transition, across autoresets. Each
registered task has a subclass that names its task; none adds behaviour.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from simplecar_env import arrive, goal, kernel, obstacles, reach, tour
from simplecar_env.config import MAX_EPISODE_STEPS, EnvConfigLike, resolve_config
from simplecar_env.dynamics import ACTION_DIM, PARALLEL_MIN_CARS, STATE_DIM
from simplecar_env.kernel import KERNEL_DTYPES
from simplecar_env.randomize import CAR_FIELDS, Mismatch
from simplecar_env.task import GX, Task
from simplecar_env.validate import echo, integer

__all__ = [
    "VECTOR_ENVS",
    "GoalTaskVectorEnv",
    "SimpleCarArriveGoalVectorEnv",
    "SimpleCarArriveVectorEnv",
    "SimpleCarGoalVectorEnv",
    "SimpleCarObstaclesVectorEnv",
    "SimpleCarTourVectorEnv",
    "SimpleCarVectorEnv",
    "TaskVectorEnv",
    "vector_env_class",
]

# Each mode by the enum, by a snake-case name and by its value ("NextStep", as sync spells it).
_AUTORESET_MODES = {
    key: mode for mode in AutoresetMode for key in (mode, mode.name.lower(), mode.value)
}
# For step(): reading a member off the enum class costs ~0.1 µs in Python 3.11, a global ~0.01.
_NEXT_STEP, _DISABLED = AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED


def _reset_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked as the sync vector env checks it, with its errors.

    Returns a read-only copy, the masks of the reset info: the caller's array is not aliased.
    """
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"`options['reset_mask']` must have shape `({n},)`, got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
    if not mask.any():
        raise ValueError(
            "`options['reset_mask']` must contain a boolean array with at least one True "
            f"value, got reset_mask={echo(mask)}"
        )
    mask = mask.copy()
    mask.setflags(write=False)
    return mask


class TaskVectorEnv(VectorEnv):
    """``num_envs`` independent episodes of one task (the class attribute ``task``), batched.

    What :class:`SimpleCarVectorEnv` documents holds for every task, with the task's own info
    keys (its single env's) in place of SimpleCar-v0's.
    """

    task: ClassVar[Task]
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
        render_cars: int | None = None,
        config: EnvConfigLike = None,
        **overrides: Any,
    ) -> None:
        num_envs = integer("num_envs", num_envs, ge=1)
        task = self.task
        self.config = resolve_config(config, task.config_class, **overrides)
        if max_episode_steps is None:
            max_episode_steps = self.config.max_episode_steps
        max_episode_steps = integer(
            "max_episode_steps", max_episode_steps, ge=1, le=MAX_EPISODE_STEPS
        )
        try:
            mode = _AUTORESET_MODES.get(autoreset_mode)  # type: ignore[call-overload]
        except TypeError:  # unhashable: no mode, and a bad value is a ValueError here
            mode = None
        if mode is None:
            raise ValueError(
                "autoreset_mode must be 'next_step', 'same_step' or 'disabled', "
                f"got {echo(autoreset_mode)}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if render_cars is None:
            render_cars = num_envs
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
        self.single_observation_space, self.single_action_space = task.spaces(self.config)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        # The cars' episode cars (drawn per episode, with randomize), noise and action queues;
        # the kernels' parameters are its (N, P) array, a row per car.
        self._mismatch = Mismatch(task, self.config, n)
        self._params = self._mismatch.params
        self._obs_dim = task.obs_dim(self.config)
        self._width = task.outputs.width
        # Row i is car i's (x, y, θ, v, ω, gx, gy, task columns …): the kernels take it as one.
        self._cars = np.zeros((n, task.row_dim(self.config)))
        self._out = np.zeros((n, self._width))  # the last step's results, a row per car
        self._obs: np.ndarray | None = None  # the last observation returned, for partial resets
        self._steps = np.zeros(n, dtype=np.int64)
        # Cars whose episode has ended and that no reset has restarted yet (next-step and
        # disabled autoreset; same-step restarts them within the step).
        self._done = np.zeros(n, dtype=bool)
        self._rngs: list[np.random.Generator] | None = None
        self.render_cars = render_cars
        self._renderers: list[Any] = []
        self._derive()

    def _derive(self) -> None:
        """Set the attributes that follow from the others: views, shared masks, the kernel.

        Called by ``__init__`` and ``__setstate__``: a copy or a pickle would turn views into
        detached arrays and make read-only arrays writeable.
        """
        self._state = self._cars[:, :STATE_DIM]  # views, for reading
        self._goal = self._cars[:, GX : GX + 2]
        self._outputs = self.task.outputs
        # The `_key` mask of a key every car has. Read-only, so that one array can serve
        # every key of every step: a fresh mask per key (np.ones, ~0.8 µs) would cost ~9 µs
        # a step, about what a whole step costs at N = 16 (measured).
        self._everyone = np.ones(self.num_envs, dtype=bool)
        self._everyone.setflags(write=False)
        parallel = self.num_envs >= PARALLEL_MIN_CARS
        self._transition = self.task.transition_parallel if parallel else self.task.transition
        m = self._mismatch
        self._delayed = m.delayed if m.delay else None
        self._noisy = m.noisy if m.noise else None
        self._car_info = m.randomization is not None
        self._rows = np.arange(self.num_envs)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderers"] = []  # pygame surfaces don't pickle; new ones are made lazily
        derived = ("_state", "_goal", "_outputs", "_everyone", "_transition", "_delayed", "_noisy")
        for key in derived:
            del state[key]  # rebuilt by _derive, so that views stay views
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._derive()

    # -- seeding and resets ---------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every car, or those of ``options["reset_mask"]``; as the sync vector env does.

        ``seed=s`` seeds car i with s + i; a list gives one seed per car (None: that car's
        generator continues). ``options`` (``start`` / ``goal``) apply to every car reset,
        as the sync vector env passes them to each sub-env; they are used for this reset
        only, not for autoresets. ``options["reset_mask"]`` makes it a partial reset (see the
        class docstring): only the cars where the mask is True are reset and seeded. A
        refused reset (bad options, mask or seeds) raises and changes nothing, generators
        included.
        """
        n = self.num_envs
        if seed is None:
            seeds: Sequence[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset got {len(seeds)} seeds for {n} envs")
        mask = None
        if isinstance(options, Mapping) and "reset_mask" in options:
            options = dict(options)  # a copy: the caller's dict keeps its mask
            mask = _reset_mask(options.pop("reset_mask"), n)
            if self._rngs is None:
                raise RuntimeError(
                    f"{type(self).__name__}: a partial reset (reset_mask) needs a full reset() "
                    "first"
                )
        parsed = self.task.parse_options(options, self.config)
        rows = np.arange(n) if mask is None else np.flatnonzero(mask)
        # New generators before any is replaced, so that a bad seed replaces none. A partial
        # reset seeds the cars it resets only, as sync passes seeds to those sub-envs only.
        fresh: list[np.random.Generator | None] = [None] * n
        for i in rows.tolist():
            s = seeds[i]
            fresh[i] = None if s is None else seeding.np_random(s)[0]
        if self._rngs is None:
            rngs = [seeding.np_random(None)[0] if g is None else g for g in fresh]
        else:
            rngs = [old if g is None else g for g, old in zip(fresh, self._rngs, strict=True)]
        # Every start before anything changes: options may leave a car none (given obstacles),
        # and then the generators the draws used are put back and the reset refused.
        sampled = self._sample_rows(rows, rngs, parsed, restore=options is not None)
        # VectorEnv's own generator, from an int seed, as VectorEnv.reset seeds it.
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        self._rngs = rngs
        self._reset_renderers(rows)
        self._steps[rows] = 0
        self._done[rows] = False
        if mask is None:
            obs = np.empty((n, self._obs_dim), dtype=np.float32)
            self._out = np.zeros((n, self._width))
            self._start_rows(rows, sampled, obs, self._out)
            self._obs = obs
            info = self._outputs.batched_reset(self._out, self._everyone)
            return obs, self._with_car(info, self._everyone, True)
        # The other cars' rows: their last observation, as sync concatenates its sub-envs'.
        assert self._obs is not None
        obs = self._obs.copy()
        # The info sync's _add_info builds from the reset cars' infos: zeros elsewhere.
        reset_out = np.zeros((n, self._width))
        self._start_rows(rows, sampled, obs, reset_out)
        # The other cars' results (the renderer's readout) stay. A copy: the last step's info
        # holds views of the old array.
        self._out = self._out.copy()
        self._out[rows] = reset_out[rows]
        self._obs = obs
        return obs, self._with_car(self._outputs.batched_reset(reset_out, mask), mask, True)

    def _sample_rows(
        self, rows: np.ndarray, rngs: list[np.random.Generator], parsed: Any, restore: bool
    ) -> np.ndarray:
        """New episodes' car rows for cars ``rows``, each drawn from its own generator.

        ``restore``: if a draw is refused (``ValueError``), put every generator used back as
        it was before raising. Autoresets have no options, so nothing there can be refused.
        """
        used = [rngs[i] for i in rows.tolist()]
        states = [rng.bit_generator.state for rng in used] if restore else []
        try:
            return self.task.starts(used, self.config, parsed)
        except ValueError:
            for rng, state in zip(used, states, strict=True):
                rng.bit_generator.state = state
            raise

    def _start_rows(
        self, rows: np.ndarray, sampled: np.ndarray, obs: np.ndarray, out: np.ndarray
    ) -> None:
        """Put the new episodes ``sampled`` in cars ``rows``: their observations into ``obs``,
        their reset results into ``out`` (zeros but the reset info's entries, as the single
        env's)."""
        task, cars, config = self.task, self._cars, self.config
        cars[rows] = sampled
        assert self._rngs is not None
        self._mismatch.start(rows, self._rngs)  # after the starts: the single envs' draws
        started = np.zeros((len(rows), out.shape[1]))
        task.reset_outputs(sampled, started, config)
        out[rows] = started
        task.observe_rows(cars, rows, obs, self._params)
        if self._noisy is not None:
            self._noisy(obs, rows, self._steps)  # the callers zeroed their counters first

    def _with_car(self, info: dict[str, Any], mask: np.ndarray, first: bool) -> dict[str, Any]:
        """``info`` with the cars ``mask`` reset: their ``info["car"]``, as sync adds it.

        Sync meets a reset car's ``car`` key right after its reset keys: ``first`` puts it
        there (car 0 was reset, so its info set the order), else it comes last.
        """
        if not self._car_info:
            return info
        cars = self._mismatch.cars
        car: dict[str, Any] = {}
        for j, name in enumerate(CAR_FIELDS):
            car[name] = np.where(mask, cars[:, j], 0.0)
            car["_" + name] = mask
        if not first:
            return {**info, "car": car, "_car": mask}
        reset_keys = [k for key in self._outputs.reset for k in (key, "_" + key)]
        head = {k: info[k] for k in reset_keys if k in info}
        return {**head, "car": car, "_car": mask, **info}

    def _restart(self, rows: np.ndarray, obs: np.ndarray, out: np.ndarray) -> None:
        """Reset cars ``rows`` within a step: their observations, counters and results.

        Their rows of ``out`` then hold what their reset info holds: the new distance, zeros
        (flags False) for the rest, as Gymnasium's vector envs fill the keys a car lacks.
        """
        assert self._rngs is not None
        parsed = self.task.parse_options(None, self.config)
        self._steps[rows] = 0
        self._start_rows(rows, self._sample_rows(rows, self._rngs, parsed, False), obs, out)
        if self._renderers:  # their trails restart now, whether or not render() runs now
            self._reset_renderers(rows)

    def _reset_renderers(self, rows: np.ndarray) -> None:
        renderers = self._renderers
        for i in rows.tolist():
            if i < len(renderers):
                renderers[i].reset()

    # -- stepping ---------------------------------------------------------------------------
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._rngs is None:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        n = self.num_envs
        # The fast path is a float32/float64 ndarray; every other input takes the slow one.
        a = actions if type(actions) is np.ndarray else kernel.kernel_actions(actions, "actions")
        if a.shape != (n, ACTION_DIM):
            raise ValueError(f"actions must have shape ({n}, {ACTION_DIM}), got {a.shape}")
        if a.dtype not in KERNEL_DTYPES:
            a = kernel.kernel_actions(a, "actions")
        mode = self.autoreset_mode
        next_step = mode is _NEXT_STEP
        if next_step:
            resetting = np.flatnonzero(self._done)
            if len(resetting):
                # Their actions are ignored (the sync vector env never passes them on), so a
                # NaN there is no error. A copy: the caller's array stays as it was.
                a = a.copy()
                a[resetting] = 0.0
        elif mode is _DISABLED and self._done.any():
            raise RuntimeError(
                f"autoreset_mode='disabled': env(s) {np.flatnonzero(self._done).tolist()} "
                "finished and were not reset; reset them with "
                "reset(options={'reset_mask': terminated | truncated}) before stepping"
            )
        if not a.flags.c_contiguous:
            a = np.ascontiguousarray(a)
        if self._delayed is not None:  # the kernel checks the applied actions: check these
            bad = kernel.first_non_finite(a.ravel())
            if bad >= 0:
                raise ValueError(f"actions must be finite, got {echo(a[bad])} for env {bad}")
            a = self._delayed(a)
        flat_obs = np.empty(n * self._obs_dim, dtype=np.float32)
        flat_out = np.empty(n * self._width)
        bad = self._transition(self._cars, a, self._params, flat_obs, flat_out)
        if bad >= 0:
            raise ValueError(f"actions must be finite, got {echo(a[bad])} for env {bad}")
        # Fresh arrays every step: everything handed out below is a view nobody else writes.
        obs = self._obs = flat_obs.reshape(n, self._obs_dim)
        out = self._out = flat_out.reshape(n, self._width)
        self._steps += 1
        if self._noisy is not None:
            self._noisy(obs, self._rows, self._steps)
        everyone = self._everyone
        outputs = self._outputs
        reward_col = outputs.reward

        if next_step:
            if not len(resetting):
                info, terminated = outputs.batched_step(out, everyone, everyone)
            elif len(resetting) == n:  # only reset infos: only their keys
                self._restart(resetting, obs, out)
                info = self._with_car(outputs.batched_reset(out, everyone), everyone, True)
                terminated = np.zeros(n, dtype=bool)
            else:
                stepped = ~self._done
                stepped.setflags(write=False)
                self._restart(resetting, obs, out)  # their rows: reset values, flags False
                info, terminated = outputs.batched_step(out, stepped, everyone)
                if resetting[0] == 0:  # sync orders the keys as it first meets them
                    info = outputs.reset_first(info)
                if self._car_info:
                    reset = self._done.copy()
                    reset.setflags(write=False)
                    info = self._with_car(info, reset, resetting[0] == 0)
            truncated = self._steps >= self.max_episode_steps
            self._done = terminated | truncated
            return obs, out[:, reward_col], terminated, truncated, info

        info, terminated = outputs.batched_step(out, everyone, everyone)
        truncated = self._steps >= self.max_episode_steps
        done = terminated | truncated
        if mode is _DISABLED:  # no reset here: the next step refuses these cars
            self._done = done
            return obs, out[:, reward_col], terminated, truncated, info
        if not done.any():
            return obs, out[:, reward_col], terminated, truncated, info
        rows = np.flatnonzero(done)
        # The ended episodes' last step, laid out as the sync vector env lays it out: their
        # observations in an object array (None elsewhere), their infos with zeros elsewhere.
        done.setflags(write=False)
        final_cols = np.zeros((self._width, n))  # column-major: zeroing it is one memset
        final_cols[:, rows] = out[rows].T
        final_info, _ = outputs.batched_columns(final_cols, done, done)
        final_obs = np.empty(n, dtype=object)
        for i in rows.tolist():
            final_obs[i] = obs[i].copy()
        final = {"final_obs": final_obs, "_final_obs": done, "final_info": final_info}
        final["_final_info"] = done
        self._restart(rows, obs, out)
        out[rows, reward_col] = final_cols[reward_col, rows]  # the ended step's reward is returned
        rewards = out[:, reward_col]
        if len(rows) == n:
            info = {**final, **self._with_car(outputs.batched_reset(out, everyone), done, True)}
        else:
            stepped = ~done
            stepped.setflags(write=False)
            outputs.restarted(info, rows, stepped, out)  # its values are views of `out`: cleared
            if done[0]:
                info = {**final, **self._with_car(outputs.reset_first(info), done, True)}
            else:
                info = self._with_car({**info, **final}, done, False)
        return obs, rewards, terminated, truncated, info

    # -- rendering --------------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray, ...] | None:
        """Frames of cars 0 … ``render_cars`` − 1, a tuple, as Gymnasium's vector API has it.

        By default a frame per car, as ``make_vec(..., "sync")`` renders and Gymnasium's
        vector ``RecordVideo`` and ``HumanRendering`` require. Each car keeps its own trail;
        a car's trail restarts when its episode does, whether or not that step is drawn.
        """
        if self.render_mode is None:
            gym.logger.warn(
                f"{type(self).__name__}.render() called without render_mode='rgb_array'"
            )
            return None
        if not self._renderers:
            from simplecar_env.rendering import Renderer

            fps = self.metadata["render_fps"]
            self._renderers = [
                Renderer(self.config, self.render_mode, fps, self.task.env_id)
                for _ in range(self.render_cars)
            ]
        frames = []
        force, torque = self._outputs.value("force"), self._outputs.value("torque")
        for i, renderer in enumerate(self._renderers):
            frames.append(
                renderer.draw(
                    self._state[i],
                    self._goal[i],
                    float(self._steps[i]) * self.config.car.dt,
                    self._out[i, force],
                    self._out[i, torque],
                    self.task.scene(self._cars[i], self.config),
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
        """The current targets (N, 2) [cm], a copy: each car's goal, a tour's waypoint."""
        return self._goal.copy()


# Each registered class names VectorEnv among its direct bases again (the MRO is unchanged):
# skrl's wrap_env(env) recognises a Gymnasium vector env by its class's direct bases only.
class SimpleCarVectorEnv(TaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCar-v0 episodes, batched.

    Spaces, reward, termination and info keys are those of
    :class:`~simplecar_env.env.SimpleCarEnv`, batched. ``info`` is exactly what
    ``gym.make_vec("SimpleCar-v0", num_envs=N, vectorization_mode="sync")`` returns with the
    same seeds, in every autoreset mode and on partial resets: the same keys in the same
    order, the same values and dtypes, with Gymnasium's ``_key`` masks
    (``VectorEnv._add_info``'s layout). A step carries ``distance``, ``force``, ``torque``
    (float64), ``is_success``, ``out_of_bounds`` (bool) and ``reward_terms`` (a dict of
    float64 arrays with masks of its own), each ``(N,)``. A car that is reset within the
    step contributes its reset info instead, ``distance`` and ``is_success`` (False): its
    mask is False and its value zero for the other keys, and a step in which every car is
    reset carries only those two keys. The masks are read-only (arrays where every car has
    the key are shared between steps); the values are fresh arrays (views of one buffer)
    every step. ``reset()`` returns ``distance`` and ``is_success`` with their masks.

    Truncation comes from this env's own step counter: car i is truncated on its
    ``max_episode_steps``-th step since its last reset (default: the config's, 400), as
    ``TimeLimit`` does it.

    Model mismatch (``randomize``, ``observation_noise``, ``action_delay``; see
    :class:`~simplecar_env.env.SimpleCarEnv`): each car draws its own car, noise stream and
    action queue per episode from its own generator, as the single env seeded the same way
    does, and the one compiled call reads a parameter row per car. A reset info then carries
    ``car``, a dict of ``(N,)`` arrays with masks, as the sync vector env builds it.

    Autoreset (``autoreset_mode``):

    - ``"next_step"`` (default, Gymnasium's): the step after a car's episode ends resets it,
      ignoring its action (even a NaN) and returning its first observation with reward 0,
      both flags False and its reset info.
    - ``"same_step"``: a finished car is reset within the step that ended it; the returned
      observation is the new episode's first and the info is its reset info, while the
      reward and flags are the ended step's. As in the sync vector env,
      ``info["final_obs"]`` is an ``(N,)`` object array holding the last observation of each
      finished car (None elsewhere) and ``info["final_info"]`` the info dict of their last
      step (zeros elsewhere), both valid where ``info["_final_obs"]`` / ``["_final_info"]``.
      SB3's VecEnv works this way.
    - ``"disabled"``: ``step()`` never resets a car; the caller resets finished cars with a
      partial reset, ``reset(options={"reset_mask": terminated | truncated})``. Stepping
      while a finished car has not been reset raises ``RuntimeError`` and changes nothing:
      the sync vector env refuses it too (an ``AssertionError``, after stepping the cars
      before that one).

    Partial resets, in every mode: ``reset(options={"reset_mask": mask})`` with ``mask`` a
    bool ndarray ``(N,)`` with at least one True resets only those cars, as the sync vector
    env does (and raising its errors for a bad mask). Their seeds and the other options apply
    to them alone; the others keep their episodes, step counters, pending next-step autoresets
    and trails, and their rows of the returned observation are those of the last one this env
    returned. It keeps that array rather than a copy, which would cost every step: an
    in-place change the caller made to it shows in those rows. The info is the sync vector
    env's: ``distance`` and ``is_success`` masked by ``mask``, zero for the other cars. The
    caller's ``options`` dict is left as it was (sync pops ``reset_mask`` from it).

    Copies and pickles (``copy.deepcopy``, ``pickle``, subprocess vector envs) carry on
    exactly where the original was; renderers are not copied, so a copy's trails restart.

    Args:
        num_envs: number of cars N.
        render_mode: ``"rgb_array"`` or None; ``render()`` returns a tuple of frames.
        render_cars: how many cars ``render()`` draws, from car 0. Default (None): all N,
            a frame per env as Gymnasium's vector wrappers (``RecordVideo``,
            ``HumanRendering``) require; fewer, e.g. 1, is the fast path for a quick look,
            which those wrappers refuse.
        max_episode_steps: truncation length, at most 1e9; ``gym.make_vec`` passes the
            registered one.
        autoreset_mode: ``"next_step"``, ``"same_step"`` or ``"disabled"`` (or an
            ``AutoresetMode``, or its value ``"NextStep"`` / ``"SameStep"`` / ``"Disabled"``).
        config, **overrides: as for :class:`~simplecar_env.env.SimpleCarEnv`.
    """

    task = reach.TASK


class SimpleCarArriveVectorEnv(TaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCarArrive-v0 episodes, batched (see TaskVectorEnv)."""

    task = arrive.TASK


class SimpleCarTourVectorEnv(TaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCarTour-v0 episodes, batched (see TaskVectorEnv)."""

    task = tour.TASK

    @property
    def waypoints(self) -> np.ndarray:
        """Every car's waypoints (N, K, 2) [cm], a copy (``goals`` is the current ones)."""
        return tour.waypoints(self._cars).copy()


class SimpleCarObstaclesVectorEnv(TaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCarObstacles-v0 episodes, batched (see TaskVectorEnv)."""

    task = obstacles.TASK

    @property
    def obstacles(self) -> np.ndarray:
        """Every car's obstacles (N, M, 3): x, y, radius [cm], a copy."""
        return obstacles.obstacle_rows(self._cars).copy()


class GoalTaskVectorEnv(goal.GoalConditioned, TaskVectorEnv):
    """A goal-conditioned task's vector env: observations as the task's batched ``Dict``
    (views of the step's one array; ``info["final_obs"]`` holds a dict per finished car), and
    the ``GoalEnv`` methods, batched (:class:`~simplecar_env.goal.GoalConditioned`)."""

    def reset(  # type: ignore[override]
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        return self.task.as_observation(obs), info

    def step(  # type: ignore[override]
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, rewards, terminated, truncated, info = super().step(actions)
        final = info.get("final_obs")
        if final is not None:
            for i in np.flatnonzero(info["_final_obs"]).tolist():
                final[i] = self.task.as_observation(final[i])
        return self.task.as_observation(obs), rewards, terminated, truncated, info


class SimpleCarGoalVectorEnv(GoalTaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCarGoal-v0 episodes, batched (see TaskVectorEnv)."""

    task = goal.TASK


class SimpleCarArriveGoalVectorEnv(GoalTaskVectorEnv, VectorEnv):
    """``num_envs`` independent SimpleCarArriveGoal-v0 episodes, batched (see TaskVectorEnv)."""

    task = goal.ARRIVE_TASK


VECTOR_ENVS: dict[str, type[TaskVectorEnv]] = {
    cls.task.env_id: cls
    for cls in (
        SimpleCarVectorEnv,
        SimpleCarArriveVectorEnv,
        SimpleCarTourVectorEnv,
        SimpleCarObstaclesVectorEnv,
        SimpleCarGoalVectorEnv,
        SimpleCarArriveGoalVectorEnv,
    )
}


def vector_env_class(env_id: str) -> type[TaskVectorEnv]:
    """The native vector env class of a registered env id; ``ValueError`` otherwise."""
    from simplecar_env.tasks import GOAL_TASKS, task_of

    if env_id in GOAL_TASKS:
        return VECTOR_ENVS[env_id]
    return VECTOR_ENVS[task_of(env_id).env_id]
