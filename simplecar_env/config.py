"""Every constant of SimpleCar-v0 in one validated, frozen dataclass: :class:`EnvConfig`.

The car's physics is :class:`~simplecar_env.dynamics.CarParams` (its ``car`` field); the rest
is the task around it: arena, goals, reward weights, episode length, frame size. Bad values
and unknown keys are refused at construction, naming the field.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from simplecar_env.configfile import ConfigFile
from simplecar_env.dynamics import CarParams
from simplecar_env.randomize import MAX_ACTION_DELAY, FrozenMapping, Randomization, check_noise
from simplecar_env.settings import section, setting, yaml_text
from simplecar_env.validate import echo

__all__ = [
    "EnvConfig",
    "EnvConfigLike",
    "env_reference",
    "resolve_config",
    "shipped_configs",
]

# Upper limits. The arena's keeps every observation bound finite and resolved to 1/8 cm or
# better in float32 (with dynamics.CAR_LIMITS); the frame's keeps a frame within 48 MiB.
MAX_ARENA_HALF_SIZE = 1e5  # 1 km [cm]
MAX_REWARD_WEIGHT = 1e6  # every reward weight, bonus and penalty [reward]
MAX_EPISODE_STEPS = 10**9  # [steps]
MAX_SCREEN_SIZE = 4096  # [px]


def _weight(default: float, help: str, unit: str) -> Any:
    return setting(default, help, unit=unit, ge=0.0, le=MAX_REWARD_WEIGHT)


def _noise(label: str, value: Any) -> FrozenMapping:
    return check_noise(value)  # its messages say EnvConfig.observation_noise in every task


@dataclass(frozen=True)
class EnvConfig(ConfigFile):
    """Every constant of SimpleCar-v0, within the limits its settings declare.

    Refuses bad values, values beyond those limits and unknown keys at construction.
    """

    car: CarParams = section(CarParams, "the car's physics (simplecar_env.dynamics)")
    arena_half_size: float = setting(
        500.0, "the arena is [-L, L]²; leaving it terminates", unit="cm", gt=0.0,
        le=MAX_ARENA_HALF_SIZE,
    )  # fmt: skip
    spawn_margin: float = setting(
        100.0, "starts and goals keep this far inside the walls", unit="cm", ge=0.0,
        lt="arena_half_size",
    )  # fmt: skip
    goal_radius: float = setting(
        20.0, "reached when distance <= this", unit="cm", gt=0.0, lt="min_goal_distance"
    )
    min_goal_distance: float = setting(
        100.0, "sampled goals are at least this far from the start", unit="cm", gt=0.0,
        lt="√2·(arena_half_size − spawn_margin)",
    )  # fmt: skip
    max_episode_steps: int = setting(
        400, "truncation (TimeLimit / vector env's counter)", unit="steps", ge=1,
        le=MAX_EPISODE_STEPS,
    )  # fmt: skip
    progress_weight: float = _weight(0.01, "reward per cm of distance closed", "1/cm")
    time_penalty: float = _weight(0.01, "paid every step", "reward/step")
    control_weight: float = _weight(0.001, "times ‖u‖² of the normalised action", "reward/step")
    success_bonus: float = _weight(10.0, "paid on the step that reaches the goal", "reward")
    out_of_bounds_penalty: float = _weight(10.0, "paid on the step that leaves the arena", "reward")
    screen_size: int = setting(
        512, "rgb_array frames are screen_size²", unit="px", ge=16, le=MAX_SCREEN_SIZE,
        note="a multiple of 16",
    )  # fmt: skip
    randomize: Randomization = section(
        Randomization,
        "model mismatch (simplecar_env.randomize), off by default: the episode's car drawn per "
        "reset as factors [lo, hi] of the nominal one, log-uniformly ([f, f] fixes one)",
    )
    observation_noise: Mapping[str, float] = setting(
        help="Gaussian noise per observation entry: {entry: std in its unit}, e.g. {x: 2.0}",
        kind=_noise,
        default_factory=FrozenMapping,
    )
    action_delay: int = setting(
        0, "the action of step t acts at step t + k", unit="steps", ge=0, le=MAX_ACTION_DELAY
    )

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
        super().__post_init__()  # every setting, in declaration order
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


ENV_YAML_HEADER = """\
SimpleCar-v0 constants; every key is an EnvConfig / CarParams field (unknown keys are refused).
Load with gym.make("SimpleCar-v0", config="configs/env.yaml") or EnvConfig.from_yaml(path).
Written by `python -m agents.shipped` from the settings' declarations: edit those, not this
file (a test holds the two equal)."""


def shipped_configs() -> dict[str, str]:
    """``{name under configs/: text}`` of the config files generated from these declarations."""
    return {"env.yaml": yaml_text(EnvConfig(), header=ENV_YAML_HEADER)}
