"""The law's gains and their presets files: :class:`Gains` and the presets of one YAML file.

A presets file maps preset names to gains (``agents/data/controller*.yaml``, one per task:
which task reads which is :mod:`agents.suite`'s; ``configs/`` has the same files for users to
copy and edit). The shipped files live inside the package, read through
:mod:`importlib.resources`, so an installed wheel has them too.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass

from agents.policies.presets import read_preset_file
from simplecar_env.configfile import ConfigFile
from simplecar_env.settings import setting
from simplecar_env.validate import echo, number

__all__ = [
    "CRITICALLY_DAMPED",
    "DEFAULT_PRESET",
    "OSCILLATING",
    "PRESETS_DIR",
    "PRESETS_FILE",
    "REGIMES",
    "TUNED",
    "UNDERDAMPED",
    "Gains",
    "pick_preset",
    "read_presets",
]

PRESETS_DIR = "agents/data"  # the shipped presets files, inside the package
PRESETS_FILE = f"{PRESETS_DIR}/controller.yaml"  # SimpleCar-v0's, the reach law's default
# Preset names the tools rely on; the shipped file defines each (a test keeps it so).
CRITICALLY_DAMPED = "critically_damped"
UNDERDAMPED = "underdamped"
OSCILLATING = "oscillating"
TUNED = "tuned"  # the best of this law on training seeds: PPO is measured against it
DEFAULT_PRESET = CRITICALLY_DAMPED
REGIMES = (CRITICALLY_DAMPED, UNDERDAMPED, OSCILLATING)  # the model's three regimes


@dataclass(frozen=True)
class Gains(ConfigFile):
    """Gains of the law, per unit mass and inertia (the law multiplies by m and I).

    ``k_v1`` > 0 and ``k_p`` > 0, ``k_v2`` >= 0 (the model's pure oscillation; the other two
    must act), all finite; bad values raise ``ValueError`` naming the field.
    """

    k_v1: float = setting(
        help="speed-loop gain; the speed loop's time constant is 1/k_v1", unit="1/s",
        kind=number, gt=0.0,
    )  # fmt: skip
    k_p: float = setting(help="heading stiffness; ω_n = √k_p", unit="1/s²", kind=number, gt=0.0)
    k_v2: float = setting(help="heading drag; ζ = k_v2 / (2√k_p)", unit="1/s", kind=number, ge=0.0)

    _required_keys = True

    @classmethod
    def from_damping_ratio(cls, k_v1: float, k_p: float, zeta: float) -> Gains:
        """Gains whose heading loop has damping ratio ``zeta``: k_v2 = 2·ζ·√k_p."""
        zeta = number("zeta", zeta, ge=0.0)
        k_p = number("Gains.k_p", k_p, gt=0.0)
        return cls(k_v1=k_v1, k_p=k_p, k_v2=2.0 * zeta * math.sqrt(k_p))

    @property
    def natural_frequency(self) -> float:
        """ω_n = √k_p of the heading loop [rad/s]."""
        return math.sqrt(self.k_p)

    @property
    def damping_ratio(self) -> float:
        """ζ = k_v2 / (2√k_p) of the heading loop (1: critically damped, 0: undamped)."""
        return self.k_v2 / (2.0 * math.sqrt(self.k_p))

    @property
    def speed_time_constant(self) -> float:
        """1/k_v1, the speed loop's time constant [s]."""
        return 1.0 / self.k_v1


def read_presets(path: str | os.PathLike[str] | None = None, shipped: str = PRESETS_FILE
                 ) -> dict[str, Gains]:  # fmt: skip
    """Every preset of the controller YAML file ``path`` (default: the shipped file
    ``shipped``, a path under ``agents/``), by name."""
    return read_preset_file(path, shipped, Gains, "controller config file", "gains", "preset")


def pick_preset(name: str, presets: Mapping[str, Gains]) -> Gains:
    """The preset ``name`` of ``presets``; unknown names list the available ones."""
    if name not in presets:
        raise ValueError(f"unknown controller preset {echo(name)}; available: {sorted(presets)}")
    return presets[name]
