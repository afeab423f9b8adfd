"""The comparison's results as data and text: ``summary.json``, ``summary.md``, the terminal.

:func:`summarize` gathers every metric, the parameters and the versions into one JSON-ready
dict; the Markdown and terminal tables are both drawn from it (:func:`table_rows`,
:func:`bearing_rows`), so they always agree.
"""

from __future__ import annotations

import io
import json
import math
import os
import shlex
import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.atomic import atomic_open, write_text
from agents.evaluation.compare import stats
from agents.evaluation.compare.config import ComparePlan
from agents.evaluation.compare.metrics import (
    BEARING_BINS,
    PolicyRun,
    paired_metrics,
    policy_metrics,
)
from agents.layouts import COMMAND_TXT, CONFIG_YAML, EPISODES_NPZ, SUMMARY_JSON, SUMMARY_MD
from agents.provenance import versions

__all__ = [
    "bearing_rows",
    "markdown",
    "print_tables",
    "rich_tables",
    "summarize",
    "table_rows",
    "write_tables",
]

SUMMARY_FORMAT = "simplecar-compare/1"


def summarize(plan: ComparePlan, runs: Sequence[PolicyRun], notes: list[str]) -> dict[str, Any]:
    """The whole ``summary.json``: per-policy metrics, pairings, parameters, versions."""
    config, env_config = plan.config, plan.env_config
    boot = {"resamples": config.bootstrap_resamples, "seed": config.bootstrap_seed}
    by_spec = {pr.spec.spec: pr for pr in runs}
    refs = list(plan.paired_references)
    policies = {}
    for pr in runs:
        result = pr.result
        entry: dict[str, Any] = {"label": pr.label, "kind": pr.spec.kind, "spec": pr.spec.spec}
        if pr.spec.learned:
            entry["model"] = str(pr.spec.model_file)
        entry.update(policy_metrics(result, env_config.goal_radius, **boot))
        entry["paired"] = {
            ref: None
            if ref == pr.spec.spec
            else paired_metrics(result, by_spec[ref].result, **boot)
            for ref in refs
        }
        pr.metrics = entry
        policies[pr.spec.spec] = entry
    return {
        "format": SUMMARY_FORMAT,
        "parameters": {
            "task": config.task,
            "episodes": config.episodes,
            "seed": config.seed,
            "episode_seeds": f"episode k is reset(seed={config.seed} + k), "
            f"k = 0..{config.episodes - 1}",
            "policies": [pr.spec.spec for pr in runs],
            "baseline": refs[0],
            "paired_references": refs,
            "confidence": 0.95,
            "success_interval": f"Wilson score, z = {stats.Z_95}",
            "bootstrap": {"method": "percentile", **boot},
            "deterministic": True,
            "definitions": {
                "time_to_goal_s": "steps · dt until the goal is reached, over successes",
                "path_ratio": "path driven / (start-to-goal distance − goal radius), over "
                "successes; 1 is the shortest possible path",
                "control_effort": "mean over episodes of the per-step mean ‖u‖² of the "
                "normalised, clipped action",
                "final_distance_failures_cm": "distance to the goal when a failed episode "
                "ended (left the arena, hit an obstacle or timed out)",
                "paired": "time to goal of the policy minus the reference's, over the "
                "episodes both reach; negative = faster",
                "by_goal_bearing": {name: [lo, hi] for name, lo, hi in BEARING_BINS},
            },
            "env": env_config.to_dict(),
        },
        "versions": versions(),
        "notes": list(notes),
        "policies": policies,
        "files": list(plan.files),
    }


def json_safe(obj: Any) -> Any:
    """NaN/inf → null (JSON has neither), numpy scalars → Python numbers."""
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        # 12 significant digits: 2.65, not steps · dt's 2.6500000000000004.
        return float(f"{obj:.12g}") if math.isfinite(obj) else None
    return obj


# A cell is (value, detail): Markdown writes "value [detail]" on one line, rich puts the
# detail (the interval, a count) dimmed on a second line so the table fits a terminal.
Cell = tuple[str, str]
DASH = "—"


def _num(value: float | None, digits: int, signed: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return DASH
    if round(value, digits) == 0:
        value = 0.0  # no "−0.00"
    text = f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"
    return text.replace("-", "−")


def _ci_cell(value: float, ci: Sequence[float], digits: int, signed: bool = False) -> Cell:
    if value is None or not math.isfinite(value):
        return DASH, ""
    lo, hi = (_num(c, digits, signed) for c in ci)
    return _num(value, digits, signed), f"[{lo}, {hi}]"


def _paired_cell(p: Mapping[str, Any] | None, episodes: int) -> Cell:
    if p is None:
        return "(reference)", ""
    value, ci = _ci_cell(p["mean_diff_s"], p["ci"], 2, signed=True)
    if p["n"] < episodes and value != DASH:
        ci += f" n={p['n']}"
    return value, ci


def table_rows(
    summary: Mapping[str, Any], *, paired: bool = True
) -> tuple[list[str], list[list[Cell]]]:
    """The main table, one row per policy: header and (value, interval) cells.

    ``paired``: with a Δt column per reference (the Markdown table; the terminal shows those
    in the paired tables instead).
    """
    refs = summary["parameters"]["paired_references"] if paired else []
    policies = summary["policies"]
    header = [
        "policy",
        "success",
        "time to goal [s]",
        "median time [s]",
        "path ratio",
        "effort ‖u‖²",
        "failures: final dist. [cm]",
        *[f"Δt vs {policies[r]['label']} [s]" for r in refs],
    ]
    rows = []
    for entry in policies.values():
        s, t = entry["success"], entry["time_to_goal_s"]
        fail = entry["final_distance_failures_cm"]
        rate: Cell = (
            f"{100 * s['rate']:.1f} %",
            f"[{100 * s['ci'][0]:.1f}, {100 * s['ci'][1]:.1f}]",
        )
        final: Cell = (DASH, "") if fail["n"] == 0 else (_num(fail["value"], 0), f"n={fail['n']}")
        rows.append(
            [
                (entry["label"], ""),
                rate,
                _ci_cell(t["mean"], t["mean_ci"], 2),
                _ci_cell(t["median"], t["median_ci"], 2),
                _ci_cell(entry["path_ratio"]["value"], entry["path_ratio"]["ci"], 3),
                _ci_cell(entry["control_effort"]["value"], entry["control_effort"]["ci"], 3),
                final,
                *[_paired_cell(entry["paired"][r], entry["episodes"]) for r in refs],
            ]
        )
    return header, rows


def bearing_rows(summary: Mapping[str, Any], ref: str) -> tuple[list[str], list[list[Cell]]]:
    """Paired Δt against ``ref``, overall and per goal-bearing bin, one row per other policy."""
    policies = summary["policies"]
    header = [
        f"Δt vs {policies[ref]['label']} [s]",
        "all",
        "goal ahead (≤ 45°)",
        "side (45–135°)",
        "behind (> 135°)",
        "faster / slower",
    ]
    rows = []
    for entry in policies.values():
        paired = entry["paired"][ref]
        if paired is None:
            continue
        overall = _ci_cell(paired["mean_diff_s"], paired["ci"], 2, signed=True)
        cells: list[Cell] = [(entry["label"], ""), (overall[0], f"{overall[1]}\nn={paired['n']}")]
        for name, _, _ in BEARING_BINS:
            e = paired["by_goal_bearing"][name]
            value, ci = _ci_cell(e["value"], e["ci"], 2, signed=True)
            cells.append((value, f"{ci}\nn={e['n']}" if value != DASH else ""))
        if paired["n"]:
            share = f"{100 * paired['faster_share']:.0f} % / {100 * paired['slower_share']:.0f} %"
            cells.append((share, ""))
        else:
            cells.append((DASH, ""))
        rows.append(cells)
    return header, rows


def _caption(summary: Mapping[str, Any]) -> str:
    p = summary["parameters"]
    return (
        f"{p['episodes']} episodes per policy, the same for all (episode k: "
        f"`reset(seed={p['seed']} + k)`), deterministic. Brackets: 95 % intervals (Wilson for "
        f"success; percentile bootstrap, {p['bootstrap']['resamples']} resamples, otherwise). "
        "Time to goal and path ratio (path / straight line to the goal circle): over "
        "successes; effort: mean ‖u‖² over all episodes. Δt: paired time to goal, policy − "
        "reference, on the episodes both reach (negative = faster)."
    )


def markdown(summary: Mapping[str, Any]) -> str:
    """``summary.md``: the main table and its caption, then the paired tables by bearing."""

    def md_table(header: list[str], rows: list[list[Cell]]) -> list[str]:
        def cell(c: Cell) -> str:
            return f"{c[0]} {c[1]}".replace("\n", " ") if c[1] else c[0]

        align = ["---"] + ["--:"] * (len(header) - 1)
        return [
            "| " + " | ".join(header) + " |",
            "| " + " | ".join(align) + " |",
            *["| " + " | ".join(cell(c) for c in row) + " |" for row in rows],
        ]

    lines = md_table(*table_rows(summary))
    lines += ["", _caption(summary)]
    for ref in summary["parameters"]["paired_references"]:
        header, rows = bearing_rows(summary, ref)
        if rows:
            lines += ["", *md_table(header, rows)]
    if summary["notes"]:
        lines += ["", *[f"> {n}" for n in summary["notes"]]]
    return "\n".join(lines) + "\n"


def console_for_tables() -> Any:
    """A rich Console as wide as the terminal; piped output, which has no width, gets 120
    columns (``COLUMNS`` sets it) rather than rich's 80."""
    from rich.console import Console

    piped = not sys.stdout.isatty() and "COLUMNS" not in os.environ
    return Console(width=120 if piped else None)


def print_tables(summary: Mapping[str, Any], console: Any = None) -> None:
    """The tables on stdout (or ``console``), with rich if it is installed (else the
    Markdown); every table fits the console's width (:func:`rich_tables`)."""
    try:
        console = console or console_for_tables()
    except ImportError:
        print(markdown(summary))
        return
    p = summary["parameters"]
    title = f"simplecar compare: {p['episodes']} episodes, seed {p['seed']}"
    for table in rich_tables(title, *table_rows(summary, paired=False), console.width):
        console.print(table)
    console.print(_caption(summary).replace("`", ""), style="dim")
    for ref in p["paired_references"]:
        header, rows = bearing_rows(summary, ref)
        if rows:
            for table in rich_tables(None, header, rows, console.width):
                console.print(table)


def _extent(texts: Sequence[str]) -> tuple[int, int]:
    """(longest word, longest line) of ``texts``, in terminal cells."""
    from rich.cells import cell_len

    words = [cell_len(w) for t in texts for w in t.split()]
    lines = [cell_len(line) for t in texts for line in t.split("\n")]
    return max(words, default=1), max(lines, default=1)


def rich_tables(
    title: str | None, header: Sequence[str], rows: Sequence[Sequence[Cell]], width: int
) -> list[Any]:
    """``header`` and ``rows`` as rich tables no wider than ``width``, no cell cut short.

    rich alone squeezes a table into the console by cutting cells short ("0.64…"). Here a
    column is as wide as its widest value or interval, its header wrapping between words;
    the columns that do not fit beside the first (the policy) go to a next table, which
    starts with the first column again (the title only on the first). A column too wide for
    the console even alone wraps between words, and a word wider than it is folded.
    """
    from rich import box
    from rich.table import Table
    from rich.text import Text

    pad = 2  # a column's padding, one cell each side
    body = [
        _extent([f"{r[i][0]}\n{r[i][1]}" if r[i][1] else r[i][0] for r in rows])
        for i in range(len(header))
    ]
    head = [_extent([name]) for name in header]
    # The width a column asks for: its widest line of values, and its header's longest word.
    want = [max(b[1], h[0]) for b, h in zip(body, head, strict=True)]

    def total(cols: Sequence[int], widths: Sequence[int]) -> int:
        return sum(w + pad for w in widths) + len(cols) + 1  # and the edges, the separators

    groups: list[list[int]] = []
    for i in range(1, len(header)):
        if groups and total([0, *groups[-1], i], [want[c] for c in (0, *groups[-1], i)]) <= width:
            groups[-1].append(i)
        else:
            groups.append([i])
    tables = []
    for k, group in enumerate(groups or [[]]):
        cols = [0, *group]
        widths = {i: want[i] for i in cols}
        words = {i: max(body[i][0], head[i][0]) for i in cols}  # narrower folds a word
        while total(cols, list(widths.values())) > width:  # too wide even alone
            # The widest column gives, between its words while it can, then (a word wider
            # than the console: a long model name) folded; the others keep their values whole.
            widest = max(cols, key=lambda i: (widths[i], widths[i] > words[i]))
            if widths[widest] == 1:
                break
            widths[widest] -= 1
        spare = width - total(cols, list(widths.values()))
        for i in cols:  # what is left lets a header wrap less, the first first
            grow = max(0, min(spare, head[i][1] - widths[i]))
            widths[i] += grow
            spare -= grow
        table = Table(
            title=title if k == 0 else None, box=box.SIMPLE_HEAD, title_justify="left",
            title_style="bold",
        )  # fmt: skip
        for i in cols:
            table.add_column(
                Text(header[i]), justify="left" if i == 0 else "right", width=widths[i],
                overflow="fold",  # a word wider than the console is folded, never cut short
            )  # fmt: skip
        for row in rows:
            cells = [Text(row[0][0], style="bold")]
            for i in group:
                value, detail = row[i]
                text = Text(value)
                if detail:
                    text.append("\n" + detail, style="dim")
                cells.append(text)
            table.add_row(*cells)
        tables.append(table)
    return tables


def write_tables(
    plan: ComparePlan,
    summary: Mapping[str, Any],
    runs: Sequence[PolicyRun],
    command: str | None,
) -> None:
    """``summary.json``, ``summary.md``, ``config.yaml``, ``command.txt``, ``episodes.npz``."""
    out, config = plan.out, plan.config
    text = json.dumps(json_safe(summary), indent=2, ensure_ascii=False, allow_nan=False)
    write_text(out / SUMMARY_JSON, text + "\n")
    write_text(out / SUMMARY_MD, markdown(summary))
    write_text(out / CONFIG_YAML, plan.resolved.to_yaml())
    if command is None:
        command = shlex.join([os.path.basename(sys.argv[0]), *sys.argv[1:]])
    write_text(out / COMMAND_TXT, command + "\n")
    first = runs[0].result
    arrays: dict[str, np.ndarray] = {
        "specs": np.array([pr.spec.spec for pr in runs]),
        "labels": np.array([pr.label for pr in runs]),
        "seeds": config.seed + np.arange(config.episodes),
        "starts": first.starts,
        "goals": first.goals,
    }
    if first.layouts is not None and first.layouts.shape[1]:
        arrays["layouts"] = first.layouts  # the task's columns: a tour's waypoints, obstacles
    for i, pr in enumerate(runs):
        r = pr.result
        for name in (
            "success",
            "out_of_bounds",
            "steps",
            "time",
            "returns",
            "path_length",
            "straight_line",
            "final_distance",
            "control_effort",
        ):
            arrays[f"p{i}_{name}"] = getattr(r, name)
        if r.collision is not None:
            arrays[f"p{i}_collision"] = r.collision
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
    with atomic_open(out / EPISODES_NPZ) as fh:
        fh.write(buffer.getvalue())
