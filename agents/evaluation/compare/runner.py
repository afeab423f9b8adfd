"""The comparison itself: load every policy, drive the same episodes, write the results."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import evaluate
from agents.evaluation.compare.config import ALL_FILES, CompareConfig, ComparePlan, resolve
from agents.evaluation.compare.metrics import PolicyRun, pick_showcase
from agents.evaluation.specs import PolicySpec, inference_threads, shared_config
from agents.extras import require
from agents.layouts import COMPARE_GIF, TIME_TO_GOAL_PNG, TRAJECTORIES_PNG
from agents.options import probe_folder
from agents.outputs import remove_stale

__all__ = ["CompareRun", "compare"]


@dataclass
class CompareRun:
    """What :func:`compare` produced: per-policy runs, the summary, files and stage times."""

    config: CompareConfig
    runs: list[PolicyRun]
    summary: dict[str, Any]
    files: list[Path]
    notes: list[str]
    timings: dict[str, float]  # wall seconds per stage, and "total"
    plan: ComparePlan  # the config resolved: env config, policies, references, files


def compare(
    config: CompareConfig,
    *,
    command: str | None = None,
    echo: Callable[[str], None] | None = print,
    show_table: bool = True,
) -> CompareRun:
    """Run the comparison ``config`` describes and write its files (see
    :mod:`agents.evaluation.compare`).

    Args:
        config: what to compare and where to write.
        command: the command line for ``command.txt`` (default: ``sys.argv``).
        echo: where notices and progress lines go (None: nowhere).
        show_table: print the results table (rich; the Markdown one without rich).
    """
    from agents.evaluation.compare import report

    say = echo or (lambda _: None)
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now

    # The optional packages the outputs asked for, before any work: the figures draw with
    # matplotlib, the GIF renders with pygame (and quantizes with matplotlib's Pillow).
    require(("matplotlib",) * (config.plots or config.gif) + ("pygame",) * config.gif)
    plan = resolve(config, say)  # the run resolved once; from here on it is read as data
    out = plan.out
    notes = list(plan.notes)
    loaded = _load_policies(plan, notes, say)
    # Only now is the folder created (a missing model leaves none behind), and written to
    # once, so that an unwritable one fails before the evaluation rather than after it.
    probe_folder("CompareConfig.out", out)
    lap("load")

    runs = []
    with inference_threads(1):
        for spec, label, policy in loaded:
            result = evaluate(
                policy,
                config.episodes,
                config.seed,
                plan.env_config,
                record_trajectories=config.plots,
                task=config.task,
            )
            runs.append(PolicyRun(spec, label, policy, result))
    first = runs[0].result
    for pr in runs[1:]:  # one episode set for all: the whole comparison rests on it
        r = pr.result
        same = np.array_equal(r.starts, first.starts) and np.array_equal(r.goals, first.goals)
        layouts_same = r.layouts is None or np.array_equal(r.layouts, first.layouts)  # type: ignore[arg-type]
        if not (same and layouts_same):
            raise RuntimeError(f"{pr.label} drove other episodes than {runs[0].label}")
    lap("evaluate")

    summary = report.summarize(plan, runs, notes)
    lap("statistics")

    out.mkdir(parents=True, exist_ok=True)
    if config.overwrite:  # the earlier run's figures this one does not draw go with it
        remove_stale(out, ALL_FILES, keep=plan.files)
    report.write_tables(plan, summary, runs, command)
    lap("write")
    if show_table:
        report.print_tables(summary)

    showcase = pick_showcase(first.starts, first.goals, config.trajectory_panels)
    if config.plots or config.gif:
        from agents.evaluation.compare import figures
    if config.plots:
        figures.plot_trajectories(out / TRAJECTORIES_PNG, runs, showcase, plan.env_config)
        figures.plot_time_to_goal(out / TIME_TO_GOAL_PNG, runs, config.episodes)
        lap("plots")
    if config.gif:
        figures.write_compare_gif(out / COMPARE_GIF, runs, plan, showcase)
        lap("gif")
    timings["total"] = sum(timings.values())
    files = [out / name for name in plan.files]
    say(f"wrote {', '.join(p.name for p in files)} to {out}{os.sep} in {timings['total']:.1f} s")
    return CompareRun(config, runs, summary, files, notes, timings, plan)


def _load_policies(
    plan: ComparePlan, notes: list[str], say: Callable[[str], None]
) -> list[tuple[PolicySpec, str, Any]]:
    """(spec, label, policy) of each policy the plan runs."""
    # Every model checked from its manifest before any is loaded: a model of another task
    # or kind is refused at once, not after torch is imported and the others are built.
    env_config, trust_pickle = plan.env_config, plan.config.trust_pickle
    for spec in plan.specs:
        spec.check(env_config, trust_pickle=trust_pickle)
    loaded = []
    for spec, label in zip(plan.specs, plan.labels, strict=True):
        try:
            policy = spec.load(env_config, trust_pickle=trust_pickle)
        except ImportError as exc:
            raise ImportError(
                f"policy {spec} needs stable-baselines3 and torch: pip install "
                f"'simplecar[train]' ({exc})"
            ) from exc
        trained_on = getattr(policy, "train_config", None)
        if trained_on is not None and trained_on.env_config() != shared_config(
            env_config, trained_on.task_spec
        ):
            note = f"note: {label} was trained on another env config than the one compared on"
            notes.append(note)
            say(note)
        loaded.append((spec, label, policy))
    return loaded
