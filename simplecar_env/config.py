"""Every constant of SimpleCar-v0 in one validated, frozen dataclass: :class:`EnvConfig`.

The car's physics is :class:`~simplecar_env.dynamics.CarParams` (its ``car`` field); the rest
is the task around it: arena, goals, reward weights, episode length, frame size. Bad values
and unknown keys are refused at construction, naming the field.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from simplecar_env.configfile import ConfigFile
from simplecar_env.dynamics import CarParams
from simplecar_env.randomize import MAX_ACTION_DELAY, FrozenMapping, Randomization, check_noise
from simplecar_env.validate import check, echo, integer, number

__all__ = ["EnvConfig", "EnvConfigLike", "env_reference", "resolve_config"]

# Upper limits. The arena's keeps every observation bound finite and resolved to 1/8 cm or
# better in float32 (with dynamics.CAR_LIMITS); the frame's keeps a frame within 48 MiB.
MAX_ARENA_HALF_SIZE = 1e5  # 1 km [cm]
MAX_REWARD_WEIGHT = 1e6  # every reward weight, bonus and penalty [reward]
MAX_EPISODE_STEPS = 10**9  # [steps]
MAX_SCREEN_SIZE = 4096  # [px]


@dataclass(frozen=True)
class EnvConfig(ConfigFile):
    """Every constant of SimpleCar-v0, within the limits in the field comments.

    Refuses bad values, values beyond those limits and unknown keys at construction.
    """

    car: CarParams = field(default_factory=CarParams)
    arena_half_size: float = 500.0  # the arena is [-L, L]², L <= 1e5; leaving it terminates [cm]
    spawn_margin: float = 100.0  # starts and goals keep this far inside the walls, < L [cm]
    goal_radius: float = 20.0  # reached when distance <= this, < min_goal_distance [cm]
    # Sampled goals are at least this far from the start; < √2·(L − spawn_margin) [cm].
    min_goal_distance: float = 100.0
    max_episode_steps: int = 400  # truncation (TimeLimit / vector env's counter), <= 1e9 [steps]
    progress_weight: float = 0.01  # reward per cm of distance closed, <= 1e6 [1/cm]
    time_penalty: float = 0.01  # paid every step, <= 1e6 [reward/step]
    control_weight: float = 0.001  # times ‖u‖² of the normalised action, <= 1e6 [reward/step]
    success_bonus: float = 10.0  # paid on the step that reaches the goal, <= 1e6 [reward]
    out_of_bounds_penalty: float = 10.0  # paid on the step that leaves the arena, <= 1e6 [reward]
    screen_size: int = 512  # rgb_array frames are screen_size², a multiple of 16 <= 4096 [px]
    # Model mismatch (simplecar_env.randomize), all off by default: the episode's car drawn
    # per reset as factors [lo, hi] of the nominal one, Gaussian noise per observation entry
    # (its name: std, in its unit), and the steps between giving an action and its effect.
    randomize: Randomization = field(default_factory=Randomization)
    observation_noise: Mapping[str, float] = field(default_factory=FrozenMapping)
    action_delay: int = 0  # the action of step t acts at step t + k, k <= 1000 [steps]

    _file_kind = "env config file"

    def __post_init__(self) -> None:
        if isinstance(self.car, Mapping):
            object.__setattr__(self, "car", CarParams.from_dict(self.car))
        if not isinstance(self.car, CarParams):
            raise ValueError(f"EnvConfig.car must be CarParams or a mapping, got {echo(self.car)}")
        if isinstance(self.randomize, Mapping):
            object.__setattr__(self, "randomize", Randomization.from_dict(self.randomize))
        if not isinstance(self.randomize, Randomization):
            raise ValueError(
                "EnvConfig.randomize must be Randomization or a mapping, got "
                f"{echo(self.randomize)}"
            )
        self.randomize.check_car(self.car)
        object.__setattr__(self, "observation_noise", check_noise(self.observation_noise))
        check(self, "action_delay", integer, ge=0, le=MAX_ACTION_DELAY)
        check(self, "arena_half_size", number, gt=0.0, le=MAX_ARENA_HALF_SIZE)
        for name in ("goal_radius", "min_goal_distance"):
            check(self, name, number, gt=0.0)
        check(self, "spawn_margin", number, ge=0.0)
        for name in (
            "progress_weight",
            "time_penalty",
            "control_weight",
            "success_bonus",
            "out_of_bounds_penalty",
        ):
            check(self, name, number, ge=0.0, le=MAX_REWARD_WEIGHT)
        check(self, "max_episode_steps", integer, ge=1, le=MAX_EPISODE_STEPS)
        check(self, "screen_size", integer, ge=16, le=MAX_SCREEN_SIZE)
        if self.screen_size % 16:
            raise ValueError(
                f"EnvConfig.screen_size must be a multiple of 16 (video codecs), "
                f"got {self.screen_size}"
            )
        inner = self.arena_half_size - self.spawn_margin
        if inner <= 0:
            raise ValueError(
                f"EnvConfig.spawn_margin ({self.spawn_margin:g}) must be smaller than "
                f"arena_half_size ({self.arena_half_size:g})"
            )
        # From a start at the centre of the spawn square no goal in it is farther than a
        # corner, √2·inner away: a larger distance would leave that start no goal at all.
        # hypot, as starts.farthest_goal_distance computes it for a given start.
        if self.min_goal_distance >= math.hypot(inner, inner):
            raise ValueError(
                f"EnvConfig.min_goal_distance ({self.min_goal_distance:g}) must be smaller "
                f"than √2·(arena_half_size − spawn_margin) = {math.hypot(inner, inner):g}: from "
                "a start at the centre of the spawn square no goal in it is farther"
            )
        if self.goal_radius >= self.min_goal_distance:
            raise ValueError(
                f"EnvConfig.goal_radius ({self.goal_radius}) must be smaller than "
                f"min_goal_distance ({self.min_goal_distance})"
            )

    # -- derived ------------------------------------------------------------------------
    @property
    def spawn_half_size(self) -> float:
        """Starts and goals are drawn in [-h, h]², h = arena_half_size − spawn_margin [cm]."""
        return self.arena_half_size - self.spawn_margin

    @property
    def position_bound(self) -> float:
        """|x|, |y| never exceed this: the arena plus one step past the wall [cm]."""
        return self.arena_half_size + self.car.max_speed * self.car.dt

    @property
    def goal_offset_bound(self) -> float:
        """|goal_dx_body|, |goal_dy_body| never exceed this [cm]."""
        return math.sqrt(2.0) * (self.arena_half_size + self.position_bound)

    def replace(self, **overrides: Any) -> EnvConfig:
        """A copy with ``overrides`` applied; ``car`` and ``randomize`` may be partial mappings."""
        data = self.to_dict()
        for name, cls in (("car", CarParams), ("randomize", Randomization)):
            section = overrides.pop(name, None)
            if isinstance(section, cls):
                data[name] = section.to_dict()
            elif section is not None:
                if not isinstance(section, Mapping):
                    raise ValueError(
                        f"EnvConfig.{name} must be {cls.__name__} or a mapping, got {echo(section)}"
                    )
                cls.from_dict(section)  # names an unknown key before merging
                data[name].update(section)
        data.update(overrides)
        return type(self).from_dict(data)


EnvConfigLike = EnvConfig | Mapping[str, Any] | str | os.PathLike[str] | None


def resolve_config(
    config: EnvConfigLike, cls: type[EnvConfig] = EnvConfig, **overrides: Any
) -> EnvConfig:
    """A ``cls`` (a task's config class) from a config, mapping, YAML path or None, plus overrides.

    A mapping or YAML file sets the keys it holds; the rest keep ``cls``'s defaults, so one
    file of shared fields serves every task. A config object of another class (SimpleCar-v0's
    ``EnvConfig`` for a task's) carries over the fields it changed from its own class's
    defaults, so that ``EnvConfig(goal_radius=30)`` on a tour keeps the tour's 800-step
    limit. A field ``cls`` lacks is refused, naming it.
    """
    if config is None:
        base = cls()
    elif isinstance(config, cls):  # a task's config is also a SimpleCar-v0 one
        base = config
    elif isinstance(config, EnvConfig):
        defaults = type(config)().to_dict()
        changed = {k: v for k, v in config.to_dict().items() if v != defaults[k]}
        base = cls.from_dict(changed)
    elif isinstance(config, Mapping):
        base = cls.from_dict(config)
    elif isinstance(config, (str, os.PathLike)):
        base = cls.from_yaml(config)
    else:
        raise ValueError(f"config must be an EnvConfig, mapping or YAML path, got {echo(config)}")
    return base.replace(**overrides) if overrides else base


def env_reference(
    label: str, value: Any, cls: type[EnvConfig] = EnvConfig
) -> str | dict[str, Any] | None:
    """A tool config's ``env`` field checked: a YAML path, a mapping or None, that resolves.

    Returns it as stored (a path as a string, a mapping as a plain dict); a bad value, or one
    that names a missing or invalid file, raises ``ValueError`` naming ``label``.
    """
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if value is not None and not isinstance(value, (str, Mapping)):
        raise ValueError(f"{label} must be a YAML path, a mapping or null, got {echo(value)}")
    try:
        resolve_config(value, cls)
    except (ValueError, FileNotFoundError) as exc:
        raise ValueError(f"{label}: {exc}") from None
    return dict(value) if isinstance(value, Mapping) else value
