"""Model mismatch: the car an episode drives, and what the policy sees of it and does to it.

Three options of every task's config, all off by default (and then nothing here runs, and every
episode is bit for bit what it was before they existed):

- ``randomize`` (:class:`Randomization`): factor ranges ``[lo, hi]`` of the nominal car's
  mass, inertia, force and torque limits. Each episode draws its car at reset from the env's
  generator, after its start, log-uniformly in each range (so that 0.5× and 2× are equally
  likely around 1×); a range with lo = hi fixes the factor and draws nothing, so a grid of
  fixed cars replays the nominal car's episodes exactly. The drawn car is ``info["car"]`` at
  reset; the observation does not show it.
- ``observation_noise``: a standard deviation per observation entry, by the entry's name, in
  its unit. Gaussian, drawn from a counter-based stream (:mod:`simplecar_env.splitmix`) that
  the reset seeds from the env's generator and that the step number and entry index address,
  so a vector env adds exactly the single envs' noise, in one compiled call. The noisy
  observation is clipped to the observation space; rewards and termination see the truth.
  A goal task's ``achieved_goal`` and ``desired_goal`` take none (its ``compute_reward``
  reads them), so a policy reading ``achieved_goal`` still sees the true position.
- ``action_delay``: k steps of latency. The action given at step t is applied at step t + k;
  the first k steps of an episode apply zero force and torque. ``info["force"]`` and
  ``info["torque"]`` (and the control cost) are those of the applied action.

The law (:mod:`agents.policies.law`) keeps the nominal car of its own config: that is the
mismatch under study, and :func:`agents.policies.analysis.analyze` predicts its effect.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from simplecar_env.configfile import ConfigFile
from simplecar_env.dynamics import CAR_LIMITS, CAR_PARAM_DIM, CarParams
from simplecar_env.schema import FieldList
from simplecar_env.settings import setting
from simplecar_env.splitmix import GOLDEN, splitmix_uniform
from simplecar_env.validate import echo, number

__all__ = [
    "FACTOR_FIELDS",
    "MAX_ACTION_DELAY",
    "FrozenMapping",
    "Mismatch",
    "Randomization",
    "add_noise",
    "check_noise",
    "factor_range",
    "noise_std",
]

FACTOR_FIELDS = ("mass", "inertia", "max_force", "max_torque")  # CarParams fields drawn
MIN_FACTOR, MAX_FACTOR = 0.01, 100.0  # every factor's bounds [×]
MAX_ACTION_DELAY = 1000  # [steps]


def factor_range(label: str, value: Any, *, ge: float, le: float) -> tuple[float, float]:
    """A :func:`~simplecar_env.settings.setting` kind: a pair ``[lo, hi]`` in ``[ge, le]``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"{label} must be a pair [lo, hi] of factors, got {echo(value)}")
    lo = number(f"{label}[0]", value[0], ge=ge, le=le)
    hi = number(f"{label}[1]", value[1], ge=ge, le=le)
    if lo > hi:
        raise ValueError(f"{label} must have lo <= hi, got [{lo:g}, {hi:g}]")
    return lo, hi


def _factor(help: str) -> Any:
    return setting(
        (1.0, 1.0), help, unit="×", kind=factor_range, ge=MIN_FACTOR, le=MAX_FACTOR,
        note="lo <= hi",
    )  # fmt: skip


@dataclass(frozen=True)
class Randomization(ConfigFile):
    """Factor ranges [lo, hi] of the nominal car's fields, drawn log-uniformly per episode.

    Each factor is in [0.01, 100]; [1, 1] (the default) keeps the nominal value.
    """

    mass: tuple[float, float] = _factor("m = nominal m × factor")
    inertia: tuple[float, float] = _factor("I = nominal I × factor")
    max_force: tuple[float, float] = _factor("|f| limit = nominal × factor")
    max_torque: tuple[float, float] = _factor("|τ| limit = nominal × factor")

    _config_name = "EnvConfig.randomize"
    _key_prefix = "randomize."

    @property
    def ranges(self) -> tuple[tuple[float, float], ...]:
        """(lo, hi) of each of :data:`FACTOR_FIELDS`, in order."""
        return tuple(getattr(self, name) for name in FACTOR_FIELDS)

    @property
    def active(self) -> bool:
        """Some episode's car differs from the nominal one."""
        return any(r != (1.0, 1.0) for r in self.ranges)

    @property
    def random(self) -> bool:
        """Some factor is drawn (lo < hi): resets then take four uniforms of the generator."""
        return any(lo < hi for lo, hi in self.ranges)

    def factors(self, rng: np.random.Generator) -> tuple[float, ...]:
        """One episode's factors, in :data:`FACTOR_FIELDS` order.

        Four uniforms whenever any range is open, whichever it is, so that widening one range
        leaves the others' draws as they were; none when every factor is fixed.
        """
        if not self.random:
            return tuple(lo for lo, _ in self.ranges)
        u = rng.random(len(FACTOR_FIELDS)).tolist()
        # lo·(hi/lo)^u: log-uniform, and exactly lo when lo = hi.
        return tuple(lo * (hi / lo) ** x for (lo, hi), x in zip(self.ranges, u, strict=True))

    def check_car(self, car: CarParams) -> None:
        """Refuse ranges that would draw a car beyond :data:`~simplecar_env.dynamics.CAR_LIMITS`."""
        for name, (_, hi) in zip(FACTOR_FIELDS, self.ranges, strict=True):
            top = getattr(car, name) * hi
            if top > CAR_LIMITS[name]:
                raise ValueError(
                    f"EnvConfig.randomize.{name}: car.{name} × {hi:g} = {top:g} exceeds "
                    f"car.{name}'s limit {CAR_LIMITS[name]:g}"
                )
        for end in (0, 1):  # the lightest and heaviest cars it draws (a subnormal 1/m, say)
            try:
                self.drawn(car, [r[end] for r in self.ranges])
            except ValueError as exc:
                raise ValueError(
                    f"EnvConfig.randomize draws a car the limits refuse: {exc}"
                ) from None

    def drawn(self, car: CarParams, factors: Sequence[float]) -> CarParams:
        """The nominal ``car`` with ``factors`` applied (the car an episode drives)."""
        changes = {n: getattr(car, n) * f for n, f in zip(FACTOR_FIELDS, factors, strict=True)}
        return dataclasses.replace(car, **changes)


class FrozenMapping(dict):  # type: ignore[type-arg]
    """A dict that cannot change after it is built: a frozen config's mapping field.

    It hashes, pickles and copies as its items, and ``asdict`` rebuilds it from them.
    """

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError("a config's mapping cannot be changed; use EnvConfig.replace")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]
    __ior__ = _refuse  # type: ignore[assignment]

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items())))

    def __reduce__(self) -> Any:
        return (type(self), (dict(self),))


def check_noise(value: Any) -> FrozenMapping:
    """``observation_noise`` checked: a mapping of entry names to standard deviations >= 0."""
    if value is None:
        return FrozenMapping()
    if not isinstance(value, Mapping):
        raise ValueError(
            "EnvConfig.observation_noise must be a mapping of observation entries to standard "
            f"deviations, e.g. {{x: 2.0, y: 2.0}}, got {echo(value)}"
        )
    noise = {}
    for key, std in value.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ValueError(f"EnvConfig.observation_noise: {echo(key)} is not an entry name")
        noise[key] = number(f"EnvConfig.observation_noise.{key}", std, ge=0.0, le=1e6)
    return FrozenMapping(noise)


def noise_std(
    noise: Mapping[str, float], fields: FieldList, env_id: str, exclude: Iterable[str] = ()
) -> np.ndarray | None:
    """The standard deviation of each observation entry (float64, in ``fields`` order).

    None when no entry is noisy. A name that is not an entry of the task's observation, or
    one of ``exclude`` (a goal task's goals, which its reward reads), is refused.
    """
    names = fields.names
    excluded = set(exclude)
    for key in noise:
        if key in excluded:
            raise ValueError(
                f"EnvConfig.observation_noise.{key}: {env_id}'s goals take no noise "
                "(compute_reward reads them, and HER relabels them); noise the car's own entries"
            )
        if key not in names:
            allowed = [n for n in names if n not in excluded]
            raise ValueError(
                f"EnvConfig.observation_noise: {echo(key)} is not an observation entry of "
                f"{env_id}; entries are {allowed}"
            )
    std = np.array([noise.get(n, 0.0) for n in names], dtype=np.float64)
    return std if std.any() else None


@numba.njit(cache=True, inline="always")
def _gaussian(key, counter):
    """The standard normal number ``counter`` of stream ``key`` (Box-Muller on two uniforms)."""
    state = key + np.uint64(2) * np.uint64(counter) * GOLDEN
    state, u1 = splitmix_uniform(state)
    _, u2 = splitmix_uniform(state)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


@numba.njit(cache=True)
def add_noise(obs, rows, keys, steps, std, low, high):
    """Add each car's noise of its step to rows ``rows`` of ``obs`` (N, D), clipped to [low, high].

    Entry k of car i at step t gets ``std[k]`` times the standard normal number t·D + k of
    stream ``keys[i]``: the same whichever env, single or vector, holds the car.
    """
    d = obs.shape[1]
    for i in rows:
        base = steps[i] * d
        for k in range(d):
            if std[k] > 0.0:
                x = obs[i, k] + std[k] * _gaussian(keys[i], base + k)
                obs[i, k] = min(max(x, low[k]), high[k])


CAR_FIELDS = tuple(f.name for f in dataclasses.fields(CarParams))  # info["car"]'s keys


class Mismatch:
    """What the three options do to the N cars of one env (a single env's N is 1).

    The adapters hold one and call it at the seams: :meth:`start` when cars begin episodes
    (after their starts were drawn, from the same generators), :meth:`delayed` on each step's
    actions, :meth:`noisy` on observations. ``params`` is the kernels' parameter array,
    ``(N, P)``: a row per car, the nominal one unless the car was drawn.
    """

    def __init__(self, task: Any, config: Any, n: int) -> None:
        self.params = np.tile(task.pack_params(config), (n, 1))
        self.nominal = config.car
        self.randomization = config.randomize if config.randomize.active else None
        # Each car's drawn CarParams fields (CAR_FIELDS order), info["car"]'s values.
        self.cars = np.tile([getattr(config.car, f) for f in CAR_FIELDS], (n, 1))
        fields = task.observation(config)
        goals: tuple[str, ...] = ()
        if task.dict_observation:  # only the first part, the car's own entries, takes noise
            goals = fields.names[task.dict_observation[0][1] :]
        self.std = noise_std(config.observation_noise, fields, task.env_id, goals)
        low, high = task.observation_bounds(config)
        self.low = np.asarray(low, dtype=np.float32)
        self.high = np.asarray(high, dtype=np.float32)
        self.keys = np.zeros(n, dtype=np.uint64)
        self.delay = config.action_delay
        self.queue = np.zeros((self.delay, n, 2))  # the actions given, not yet applied
        self.head = 0  # the queue's slot applied next, shared by every car

    @property
    def noise(self) -> bool:
        return self.std is not None

    def start(self, rows: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Cars ``rows`` begin episodes: draw their cars, then their noise streams, from
        ``rngs[i]`` (a single env's: its ``np_random``), and empty their action queues."""
        r = self.randomization
        if r is not None:
            for i in rows:
                car = r.drawn(self.nominal, r.factors(rngs[i]))
                self.params[i, :CAR_PARAM_DIM] = car.as_array()
                self.cars[i] = [getattr(car, f) for f in CAR_FIELDS]
        if self.std is not None:
            for i in rows:
                self.keys[i] = rngs[i].integers(0, 2**63, dtype=np.uint64)
        if self.delay:
            self.queue[:, rows] = 0.0

    def delayed(self, actions: np.ndarray) -> np.ndarray:
        """The actions to apply now, ``(N, 2)``; ``actions`` (finite, checked) join the queue."""
        applied = self.queue[self.head].copy()
        self.queue[self.head] = actions.reshape(applied.shape)
        self.head = (self.head + 1) % self.delay
        return applied

    def noisy(self, obs: np.ndarray, rows: np.ndarray, steps: np.ndarray) -> None:
        """Add their noise of step ``steps[i]`` to rows ``rows`` of ``obs`` ``(N, D)``, in place."""
        add_noise(obs, rows, self.keys, steps, self.std, self.low, self.high)

    def car_info(self, i: int) -> dict[str, float]:
        """Car ``i``'s episode car, ``info["car"]``: its CarParams fields as Python floats."""
        return dict(zip(CAR_FIELDS, self.cars[i].tolist(), strict=True))
