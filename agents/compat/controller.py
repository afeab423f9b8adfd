"""``agents.controller`` of 0.3: the law, its gains and presets, their analysis and the potential
field were one module; each is now in :mod:`agents.policies` or :mod:`agents.suite`."""

from agents.policies.analysis import (
    EulerStabilityWarning,
    LoopAnalysis,
    analyze,
    critical_ratios,
    effective_gains,
)
from agents.policies.gains import (
    CRITICALLY_DAMPED,
    DEFAULT_PRESET,
    OSCILLATING,
    PRESETS_FILE,
    REGIMES,
    TUNED,
    UNDERDAMPED,
    Gains,
)
from agents.policies.law import ProportionalDampingController, heading_error, wrap_angle
from agents.policies.potential import Avoidance, PotentialFieldController
from agents.suite import load_gains, load_presets, make_controller

__all__ = [
    "CRITICALLY_DAMPED",
    "DEFAULT_PRESET",
    "OSCILLATING",
    "PRESETS_FILE",
    "REGIMES",
    "TUNED",
    "UNDERDAMPED",
    "Avoidance",
    "EulerStabilityWarning",
    "Gains",
    "LoopAnalysis",
    "PotentialFieldController",
    "ProportionalDampingController",
    "analyze",
    "critical_ratios",
    "effective_gains",
    "heading_error",
    "load_gains",
    "load_presets",
    "make_controller",
    "wrap_angle",
]
