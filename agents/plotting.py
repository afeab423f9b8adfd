"""What every figure of the project shares: policy colours and names, and atomic saving.

The law's presets keep one colour and one display name in every figure (compare's
trajectories and time-to-goal plots, response's step responses); PPO models are red first.
Figures are matplotlib ``Figure`` objects (no pyplot state), saved by :func:`save_figure`.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.atomic import atomic_open
from agents.policies.gains import CRITICALLY_DAMPED, OSCILLATING, TUNED, UNDERDAMPED

__all__ = [
    "PPO_COLORS",
    "PRESET_COLORS",
    "PRESET_LABELS",
    "policy_colors",
    "preset_color",
    "preset_label",
    "save_figure",
]

PRESET_COLORS = {
    CRITICALLY_DAMPED: "#1f77b4",
    TUNED: "#9467bd",
    UNDERDAMPED: "#2ca02c",
    OSCILLATING: "#ff7f0e",
}
PRESET_LABELS = {
    CRITICALLY_DAMPED: "critically damped",
    UNDERDAMPED: "under-damped",
    OSCILLATING: "oscillating",
    TUNED: "tuned",
}
PPO_COLORS = ("#d62728", "#8c564b", "#e377c2", "#17becf")
OTHER_COLORS = ("#17becf", "#bcbd22", "#7f7f7f", "#e377c2", "#8c564b")


def preset_color(name: str, fallback: int = 0) -> str:
    """The colour of law preset ``name``; other presets cycle through :data:`OTHER_COLORS`."""
    return PRESET_COLORS.get(name, OTHER_COLORS[fallback % len(OTHER_COLORS)])


def preset_label(name: str) -> str:
    """How figures name law preset ``name`` (``critically damped``)."""
    return PRESET_LABELS.get(name, name)


def policy_colors(specs: Sequence[Any]) -> list[str]:
    """A fixed colour per :class:`~agents.evaluation.specs.PolicySpec`: presets keep theirs,
    PPO is red."""
    colors, n_ppo, n_other = [], 0, 0
    for spec in specs:
        if spec.kind == "controller" and spec.target in PRESET_COLORS:  # a law preset
            colors.append(PRESET_COLORS[spec.target])
        elif spec.learned:
            colors.append(PPO_COLORS[n_ppo % len(PPO_COLORS)])
            n_ppo += 1
        else:
            colors.append(OTHER_COLORS[n_other % len(OTHER_COLORS)])
            n_other += 1
    return colors


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    """Write ``fig`` as a PNG to ``path``, atomically; returns the path.

    Rendered to memory first, so a failure while drawing leaves no file at all.
    """
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    with atomic_open(path) as fh:
        fh.write(buffer.getvalue())
    return Path(path)
