"""What a task supplies to the one generic env and vector env: the hooks of HighwayEnv's
``AbstractEnv.step`` template, as data.

A task (``reach``, ``arrive``, ``tour``, ``obstacles``, ``goal``'s two) is one module that
builds one :class:`Task` (most with :func:`simplecar_env.kernel.car_task`), and one line,
:func:`simplecar_env.tasks.register_task`, makes it an env.
:class:`~simplecar_env.env.TaskEnv` and :class:`~simplecar_env.vector.TaskVectorEnv` run any
task unchanged, and a task never copies them: it supplies its config class, its observation
fields and bounds, its output schema (reward terms, info values, flags and counts), the
compiled kernels that step and observe its cars, and its episode starts.

Every task keeps its cars in one float64 buffer, a row per car::

    x, y, θ, v, ω | gx, gy | task columns …

the car's state (:mod:`simplecar_env.dynamics`' ``X … OMEGA``), then its current target
(:data:`GX`, :data:`GY`: the goal, the current waypoint), then whatever else the task keeps per
episode (waypoints, obstacles). The physics in every kernel is
:func:`simplecar_env.dynamics.integrate`; nothing else moves a car.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from gymnasium import spaces

from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import ACTION_DIM, STATE_DIM
from simplecar_env.schema import FieldList, OutputSchema

__all__ = ["GX", "GY", "Task", "View"]

GX, GY = STATE_DIM, STATE_DIM + 1  # the current target's columns in every task's car row


@dataclass(frozen=True)
class View:
    """A read-only property of a task's env and vector env: a named view of the car rows.

    ``of(rows)`` maps a car row ``(row_dim,)``, or the rows ``(N, row_dim)``, to the quantity;
    the single env's property ``name`` returns ``of`` of its car's row, the vector env's
    ``vector_name`` (default: ``name``) ``of`` all rows, each a copy.
    """

    name: str
    of: Callable[[np.ndarray], np.ndarray]
    doc: str
    vector_name: str = ""
    vector_doc: str = ""

    def as_property(self, batched: bool) -> tuple[str, property]:
        """``(name, property)`` of the single env (``batched`` False) or the vector env."""
        of = self.of
        if batched:
            return self.vector_name or self.name, property(
                lambda env: of(env._cars).copy(), doc=self.vector_doc or self.doc
            )
        return self.name, property(lambda env: of(env._cars[0]).copy(), doc=self.doc)


def _no_scene(row: np.ndarray, config: Any) -> dict[str, Any]:
    return {}


def straight_route(cars: np.ndarray) -> np.ndarray:
    """Each car's distance from where it is to its target [cm]: a one-goal task's route."""
    return np.hypot(cars[:, GX] - cars[:, 0], cars[:, GY] - cars[:, 1])


@dataclass(frozen=True, eq=False)
class Task:
    """One task of the suite, as the generic env and vector env consume it.

    The kernels are numba functions with these signatures (``p`` is the ``(N, P)`` parameter
    array, a row per car, each ``pack_params(config)`` or its randomized car's; a kernel reads
    ``p[i]``):

    - ``transition(cars, action, p, obs, out) -> int``: step every row of ``cars`` in place
      under the normalised ``action`` (N·2 values), writing the observations into ``obs``
      (N·obs_dim float32) and the :attr:`outputs` row of each car into ``out`` (N·width
      float64); returns -1, or the first car whose action is not finite, having changed
      nothing. ``transition_parallel`` is the same over threads, bit for bit.
    - ``observe_rows(cars, rows, obs, p)``: the observations of cars ``rows`` into ``obs``
      ``(N, obs_dim)``.

    and these Python hooks:

    - ``parse_options(options, config)``: ``reset(options=...)`` checked before anything
      changes; what it returns goes to ``sample``. Unknown keys and bad values raise
      ``ValueError``.
    - ``sample(rng, config, parsed) -> row``: a new episode's car row, drawing what the
      options left open from the car's own generator.
    - ``sample_rows(rngs, config, parsed) -> rows`` (optional): the rows ``sample`` gives for
      each generator, ``(len(rngs), row_dim)``, in fewer Python steps. A task whose episodes
      end often under exploration (Obstacles) supplies it: autoresets of thousands of cars
      call it once a step. ``sample`` must then give ``sample_rows([rng], ...)[0]``.
    - ``reset_outputs(rows, out, config)``: the :attr:`OutputSchema.reset` entries of resets
      to car rows ``rows`` ``(k, row_dim)``, written into the zeroed ``out`` ``(k, width)``.
    - ``scene(row, config) -> dict``: what the renderer draws beyond the car and its target
      (``waypoints``, ``current``, ``obstacles``, ``car_radius``, ``rays``).
    - ``mirror(config) -> (permutation, signs)``: the observation under the car's front/back
      symmetry, ``obs[..., permutation] * signs`` (see :mod:`agents.sb3.networks`).
    - ``route(cars) -> (N,)``: the length of the episode's route at its start [cm], through
      every target's centre (default: the straight line to the goal).

    ``dict_observation`` makes the observation a ``Dict`` of consecutive parts of the kernels'
    flat observation (:meth:`as_observation`): the goal-conditioned tasks' ``observation``,
    ``achieved_goal`` and ``desired_goal``.
    """

    env_id: str
    config_class: type[EnvConfig]
    outputs: OutputSchema
    observation: Callable[[Any], FieldList]
    observation_bounds: Callable[[Any], tuple[np.ndarray, np.ndarray]]
    row_dim: Callable[[Any], int]
    pack_params: Callable[[Any], np.ndarray]
    transition: Any
    transition_parallel: Any
    observe_rows: Any
    parse_options: Callable[[Mapping[str, Any] | None, Any], Any]
    sample: Callable[[np.random.Generator, Any, Any], np.ndarray]
    reset_outputs: Callable[[np.ndarray, np.ndarray, Any], None]  # batched: see above
    mirror: Callable[[Any], tuple[np.ndarray, np.ndarray]]
    scene: Callable[[np.ndarray, Any], dict[str, Any]] = field(default=_no_scene)
    route: Callable[[np.ndarray], np.ndarray] = field(default=straight_route)
    sample_rows: Callable[[Sequence[np.random.Generator], Any, Any], np.ndarray] | None = None
    # A goal-conditioned task's observation is a Dict: (key, size) of each consecutive part of
    # the kernel's flat observation, in order. Empty: a Box, the flat observation itself.
    dict_observation: tuple[tuple[str, int], ...] = ()
    # The task's spec, in Gymnasium's section layout: its env class's docstring.
    spec: str = ""
    # A goal-conditioned task: the env id of the Box task it is the goal form of.
    base_env_id: str = ""
    # Properties its env and vector env add (a tour's waypoints, the obstacles).
    views: tuple[View, ...] = ()
    # Config overrides under which every way an episode ends (success, failure, truncation)
    # happens within a short run: what the per-task tests (tests/env/test_tasks.py) run.
    small_config: Mapping[str, Any] = field(default_factory=dict)

    @property
    def class_name(self) -> str:
        """The stem of its classes' names: ``SimpleCarTour`` for ``SimpleCarTour-v0``
        (``SimpleCarTourEnv``, ``SimpleCarTourVectorEnv``); ``ns/Name-v2`` gives ``NameV2``."""
        stem, _, version = self.env_id.rpartition("/")[2].partition("-v")
        name = stem + (f"V{version}" if version not in ("", "0") else "")
        if not name.isidentifier():
            raise ValueError(f"env id {self.env_id!r} gives no class name (got {name!r})")
        return name

    def starts(
        self, rngs: Sequence[np.random.Generator], config: EnvConfig, parsed: Any
    ) -> np.ndarray:
        """New episodes' rows ``(len(rngs), row_dim)``, row j drawn from ``rngs[j]``."""
        if self.sample_rows is not None:
            return self.sample_rows(rngs, config, parsed)
        rows = np.empty((len(rngs), self.row_dim(config)))
        for j, rng in enumerate(rngs):
            rows[j] = self.sample(rng, config, parsed)
        return rows

    def obs_dim(self, config: EnvConfig) -> int:
        return len(self.observation(config))

    def spaces(self, config: EnvConfig) -> tuple[spaces.Space[Any], spaces.Box]:
        """(observation space, action space) of one car; every bound holds on every step."""
        low, high = (np.asarray(b, dtype=np.float32) for b in self.observation_bounds(config))
        action = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        if not self.dict_observation:
            return spaces.Box(low, high, dtype=np.float32), action
        parts: dict[str, spaces.Space[Any]] = {
            key: spaces.Box(low[part], high[part], dtype=np.float32) for key, part in self._parts
        }
        return spaces.Dict(parts), action

    @cached_property
    def _parts(self) -> tuple[tuple[str, slice], ...]:
        """(key, slice of the flat observation) of each part, in ``Dict``'s (sorted) key order."""
        parts, start = {}, 0
        for key, size in self.dict_observation:
            parts[key] = slice(start, start + size)
            start += size
        return tuple(sorted(parts.items()))

    def as_observation(self, flat: np.ndarray) -> Any:
        """The observation a user gets from the kernels' flat one ``(..., obs_dim)``: itself,
        or for a goal-conditioned task a dict of views of its parts, in the space's key order
        (``Dict`` sorts its keys)."""
        if not self.dict_observation:
            return flat
        return {key: flat[..., part] for key, part in self._parts}

    def __repr__(self) -> str:
        return f"Task({self.env_id!r})"
