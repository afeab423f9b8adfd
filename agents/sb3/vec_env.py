"""An SB3 ``VecEnv`` over the native :class:`~simplecar_env.vector.SimpleCarVectorEnv`.

SB3 cannot drive a Gymnasium ``VectorEnv``: it wants reset to return observations only,
``done = terminated or truncated``, a list of per-env info dicts, the last observation of a
finished episode in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` so
that timeouts are bootstrapped. This adapter gives it all that from one batched step, using
the vector env's same-step autoreset. It behaves transition for transition like SB3's
``DummyVecEnv`` over single ``SimpleCar-v0`` envs with the same seeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from simplecar_env.randomize import CAR_FIELDS
from simplecar_env.tasks import ENV_ID
from simplecar_env.validate import echo
from simplecar_env.vector import vector_env_class

# The goal tasks' GoalEnv methods: functions of their arguments alone, the same for every car.
# SB3's HerReplayBuffer calls them on env 0 only.
PURE_METHODS = frozenset({"compute_reward", "compute_terminated", "compute_truncated"})


class SimpleCarVecEnv(VecEnv):
    """``SimpleCarVecEnv(n_envs, task=ENV_ID, **env_kwargs)``: n cars for SB3, in one step.

    ``task`` is the env id (default SimpleCar-v0); ``env_kwargs`` go to its native vector
    env, e.g. :class:`~simplecar_env.vector.SimpleCarVectorEnv` (``config``,
    ``max_episode_steps``, ``render_mode``, EnvConfig overrides). Per-env infos carry the
    task's info values and flags (``distance``, ``force``, ``torque``, ``is_success``,
    ``out_of_bounds``; :data:`simplecar_env.reach.OUTPUTS`), their ``reward_terms`` (a dict of
    the terms the reward sums) and ``TimeLimit.truncated``, plus
    ``terminal_observation`` when an episode ends (that env's values are then its last
    step's, as DummyVecEnv's); wrap it in ``VecMonitor`` for episode returns and lengths.
    ``reset_infos`` holds each env's latest reset info, autoresets included, as DummyVecEnv's.
    ``render_mode="rgb_array"`` gives a frame per env (``render_cars=k``: the first k).

    Every car lives in the one vector env, so ``set_options`` must give every env the same
    options (arrays compared by value; different ones raise ``ValueError`` at reset), and
    ``set_attr`` and ``env_method`` act on every env at once: ``indices`` naming only some
    envs raise ``ValueError`` rather than reaching all of them. ``get_attr``,
    ``env_is_wrapped`` and the goal tasks' pure ``compute_reward``, ``compute_terminated``
    and ``compute_truncated`` (:data:`PURE_METHODS`, what HER calls) take any indices.
    On a goal task the observations are its ``Dict``, ``terminal_observation`` included.
    """

    def __init__(self, n_envs: int, task: str = ENV_ID, **env_kwargs: Any) -> None:
        env_kwargs["autoreset_mode"] = AutoresetMode.SAME_STEP
        self.venv = vector_env_class(task)(num_envs=n_envs, **env_kwargs)
        self._outputs = outputs = self.venv.task.outputs
        self._step_keys = outputs.info_keys[:-1]  # what per_env_infos reads
        self._term_names = outputs.terms.names
        super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.metadata = self.venv.metadata
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        options = self._options[0] or None
        if not all(_same_options(o, self._options[0]) for o in self._options):
            raise ValueError("SimpleCarVecEnv applies one set of reset options to every env")
        obs, info = self.venv.reset(seed=list(self._seeds), options=options)
        first = self._outputs.reset[0]
        for i in np.flatnonzero(info["_" + first]).tolist():  # all, unless a reset_mask
            self.reset_infos[i] = self._reset_info(info, i)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        timeouts = truncated & ~terminated
        final = info.get("final_info")
        if final is None:  # no episode ended
            infos = self._outputs.per_env_infos(info, **{"TimeLimit.truncated": timeouts})
            return obs, rewards.astype(np.float32), dones, infos
        # A finished env's info is its last step's, as DummyVecEnv reports it: the top level
        # holds the new episode's reset info there (and only that if every env finished).
        ended = np.flatnonzero(dones).tolist()
        every = len(ended) == self.num_envs
        source = final if every else info
        infos = self._outputs.per_env_infos(source, **{"TimeLimit.truncated": timeouts})
        for i in ended:
            if not every:  # assigned in place: the keys keep DummyVecEnv's order
                infos[i].update(self._outputs.car_info(final, i, self._step_keys))
                terms = final["reward_terms"]
                infos[i]["reward_terms"] = {k: terms[k][i].item() for k in self._term_names}
            infos[i]["terminal_observation"] = info["final_obs"][i]
            # DummyVecEnv keeps each env's latest reset info, autoresets included.
            self.reset_infos[i] = self._reset_info(info, i)
        return obs, rewards.astype(np.float32), dones, infos

    def _reset_info(self, info: dict[str, Any], i: int) -> dict[str, Any]:
        """Env ``i``'s reset info as its single env returns it, ``car`` included (randomize)."""
        one = self._outputs.car_info(info, i, self._outputs.reset)
        if "car" in info:
            one["car"] = {k: info["car"][k][i].item() for k in CAR_FIELDS}
        return one

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """A frame per env, as DummyVecEnv's; the env kwarg ``render_cars=k`` draws only k."""
        frames = self.venv.render()
        return list(frames) if frames is not None else [None]

    # -- attribute plumbing: every car shares the one underlying env ------------------------
    # Reading is per index (every env reads the same value); writing and calling reach every
    # car at once, so they take only indices naming every env, rather than silently acting
    # on cars the caller did not name.
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._every_env(indices, f"set_attr({attr_name!r})")
        setattr(self.venv, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        if method_name in PURE_METHODS:  # no car's state: any indices, each gets the answer
            targets = list(self._get_indices(indices))
        else:
            targets = self._every_env(indices, f"env_method({method_name!r})")
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in targets]

    def _every_env(self, indices: VecEnvIndices, what: str) -> list[int]:
        """``indices`` as a list, if it names each env exactly once; else ``ValueError``."""
        targets = list(self._get_indices(indices))
        if sorted(targets) != list(range(self.num_envs)):
            raise ValueError(
                f"SimpleCarVecEnv: {what} acts on all {self.num_envs} envs at once (they share "
                f"one vector env), so indices must name each env once; got {echo(targets)}"
            )
        return targets

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def _same_options(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two envs' reset options are equal, key by key; arrays compared by value.

    ``a != b`` would raise on a numpy array value ("truth value ... is ambiguous").
    """
    # A value numpy cannot make an array of (a ragged list) compares unequal, even to itself:
    # the env would refuse it anyway.
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
