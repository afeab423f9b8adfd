"""The heatmaps of ``simplecar robustness``: success, mean time and control effort over the grid,
per policy."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.plotting import save_figure

__all__ = ["heatmap"]


def _grid_of(data: dict[str, Any], label: str, key: str, field: str) -> np.ndarray:
    """The policy's ``cells[...][key][field]`` as a (rows, columns) array over the grid."""
    factors = list(data["grid"])
    rows = data["grid"][factors[0]] if len(factors) == 2 else [None]
    cols = data["grid"][factors[-1]]
    values = np.full((len(rows), len(cols)), np.nan)
    for cell in data["cells"]:
        if cell["policy"] != label:
            continue
        i = rows.index(cell[factors[0]]) if len(factors) == 2 else 0
        j = cols.index(cell[factors[-1]])
        v = cell[key][field]
        values[i, j] = np.nan if v is None else v
    return values


def _span(data: dict[str, Any], key: str) -> tuple[float, float]:
    """(lowest, highest) finite mean of ``key`` over every policy's cells."""
    values = [c[key]["mean"] for c in data["cells"]]
    finite = [v for v in values if v is not None and math.isfinite(v)]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    if hi - lo < 1e-6 * max(1.0, abs(hi)):  # one value: a range around it, not a sliver
        lo, hi = lo - 0.5, hi + 0.5
    return lo, hi


def heatmap(data: dict[str, Any], label: str, path: str | os.PathLike[str]) -> Path:
    """Three panels of policy ``label``'s cells: success [%], mean time to goal [s] and control
    effort (mean ‖u‖² of the normalised action, where an unstable law's chatter shows).

    The time and effort scales span every policy's values, so that the heatmaps of one run
    compare by colour; a law cell the analysis predicts unstable is marked †.
    """
    from matplotlib.figure import Figure

    factors = list(data["grid"])
    cols = data["grid"][factors[-1]]
    rows = data["grid"][factors[0]] if len(factors) == 2 else None
    success = 100.0 * _grid_of(data, label, "success", "rate")
    times = _grid_of(data, label, "time_to_goal_s", "mean")
    effort = _grid_of(data, label, "control_effort", "mean")
    t_lo, t_hi = _span(data, "time_to_goal_s")
    e_lo, e_hi = _span(data, "control_effort")
    unstable = np.zeros(success.shape, dtype=bool)
    for cell in data["cells"]:
        if cell["policy"] == label and "predicted" in cell and not cell["predicted"]["stable"]:
            i = rows.index(cell[factors[0]]) if rows is not None else 0
            unstable[i, cols.index(cell[factors[-1]])] = True
    fig = Figure(figsize=(13.0, 3.2 + 0.5 * success.shape[0]), layout="constrained")
    axes = fig.subplots(1, 3)
    panels = (
        (success, "success [%]", "RdYlGn", 0.0, 100.0, "{:.1f}"),
        (times, "mean time to goal [s]", "viridis_r", t_lo, t_hi, "{:.2f}"),
        (effort, "control effort (mean ‖u‖²)", "magma_r", e_lo, e_hi, "{:.2f}"),
    )
    for ax, (values, title, cmap, lo, hi, fmt) in zip(axes, panels, strict=True):
        image = ax.imshow(values, cmap=cmap, vmin=lo, vmax=hi, origin="lower", aspect="auto")
        fig.colorbar(image, ax=ax, shrink=0.85)
        for (i, j), v in np.ndenumerate(values):
            text = "–" if not math.isfinite(v) else fmt.format(v)
            if unstable[i, j]:
                text += " †"
            r, g, b, _ = image.cmap(image.norm(v)) if math.isfinite(v) else (1, 1, 1, 1)
            ink = "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"  # luma
            ax.text(j, i, text, ha="center", va="center", fontsize=9, color=ink)
        ax.set_xticks(range(len(cols)), [f"{c:g}×" for c in cols])
        ax.set_xlabel(f"{factors[-1]} (of nominal)")
        if rows is not None:
            ax.set_yticks(range(len(rows)), [f"{r:g}×" for r in rows])
            ax.set_ylabel(f"{factors[0]} (of nominal)")
        else:
            ax.set_yticks([])
        ax.set_title(title)
    note = " († the analysis predicts the law's Euler loops diverge)" if unstable.any() else ""
    fig.suptitle(f"{label} on {data['task']}, {data['episodes']:,} episodes per cell{note}")
    return save_figure(fig, path)
