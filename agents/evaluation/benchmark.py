"""``simplecar benchmark``: every task × {its best law preset, its shipped PPO, the planner},
one table.

Each task runs ``simplecar compare`` on the same seeded episodes (episode k is
``reset(seed=SEED + k)``) with the task's ``controller:tuned`` as the reference, its shipped
model (``ppo``) and the planner (``mpc``, privileged: :mod:`agents.policies.mpc`), into
``OUT/<env id>/`` (summary.json, summary.md, episodes.npz, trajectories.png, …). Every
policy's time is given relative to the law's and to the planner's, each on the episodes both
reach. Then, the way rl-baselines3-zoo's ``benchmark.md`` collects its runs:

- ``benchmark.json``: ``{"tasks": {"<env id>": <that task's summary.json>}, "lower_bounds":
  {"<env id>": {...}}, "time_ratio": {"<env id>": {spec: time vs law}}, "time_vs_planner":
  {"<env id>": {spec: time vs the planner}} (empty with ``--no-planner``), "config": ...,
  "seconds": ..., "notes": ..., "versions": ...}``;
- ``benchmark.md``: one table, a row per task and policy, with the time lower bound beside
  them where one is computable.

**Lower bounds on the time to goal** (:func:`lower_bounds`): no policy can do better. Each
task's comes from its :mod:`agents.suite` entry (Tour, for one, sums the legs of its
polyline); :mod:`agents.bounds` computes and explains them.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import write_text
from agents.evaluate import EvalResult
from agents.evaluation.compare.config import CompareConfig, check_fresh, check_out_folder
from agents.evaluation.compare.report import Cell, console_for_tables, json_safe, rich_tables
from agents.evaluation.specs import CONTROLLER, MPC, PPO, parse_policy_spec
from agents.options import (
    check_seed_range,
    command,
    option,
    pickle_option,
    probe_folder,
)
from agents.outputs import check_folder_fresh, overwrite_option
from agents.policies.gains import TUNED
from agents.provenance import versions
from agents.suite import shipped_dir, suite_entry
from simplecar_env.config import EnvConfig
from simplecar_env.configfile import shorten
from simplecar_env.settings import check_settings
from simplecar_env.tasks import TASK_IDS, task_of
from simplecar_env.validate import echo, flag

__all__ = ["BenchmarkConfig", "benchmark", "lower_bounds"]

BENCHMARK_JSON = "benchmark.json"
BENCHMARK_MD = "benchmark.md"
LAW = f"{CONTROLLER}:{TUNED}"


@dataclass(frozen=True)
class BenchmarkConfig:
    """One ``simplecar benchmark`` run; every field is a flag."""

    episodes: int = option(
        1000, "episodes per task and policy; episode k is reset(seed=SEED + k)", ge=1
    )
    seed: int = option(0, "the first episode's seed (PPO training evaluates on other seeds)", ge=0)
    tasks: tuple[str, ...] = option(
        (), f"a task (env id) to run, repeatable (none: all of {', '.join(TASK_IDS)})",
        flag="--task", metavar="ID",
    )  # fmt: skip
    out: str = option("results/benchmark", "output folder", metavar="DIR")
    plots: bool = option(True, "write each task's trajectories.png and time_to_goal.png", kind=flag)
    planner: bool = option(
        True, "also drive each task with the planner (mpc, privileged): its row, and every "
        "policy's time vs it", kind=flag,
    )  # fmt: skip
    trust_pickle: bool = pickle_option()
    overwrite: bool = overwrite_option()

    def __post_init__(self) -> None:
        check_settings(self)  # every declared setting, in declaration order
        check_seed_range("BenchmarkConfig.seed", self.seed, self.episodes)
        if isinstance(self.tasks, str) or not isinstance(self.tasks, (list, tuple)):
            raise ValueError(f"BenchmarkConfig.tasks must be a list, got {echo(self.tasks)}")
        object.__setattr__(self, "tasks", tuple(task_of(t).env_id for t in self.tasks))
        goal = [t for t in self.tasks if t not in TASK_IDS]
        if goal:
            raise ValueError(
                f"BenchmarkConfig.tasks: {goal[0]} is a goal-conditioned task; the benchmark "
                f"runs the Box suite ({', '.join(TASK_IDS)}): compare it with "
                f"`simplecar compare --task {goal[0]}`"
            )
        twice = sorted({t for t in self.tasks if self.tasks.count(t) > 1})
        if twice:
            raise ValueError(f"BenchmarkConfig.tasks: {twice} given more than once")
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise ValueError(f"BenchmarkConfig.out must be a folder path, got {echo(self.out)}")
        object.__setattr__(self, "out", os.fspath(self.out))
        check_out_folder(self.out, "BenchmarkConfig.out")

    @property
    def task_ids(self) -> tuple[str, ...]:
        return self.tasks or tuple(TASK_IDS)

    def compare_config(self, task: str) -> CompareConfig:
        """The compare run of ``task``: its tuned law as the reference, then its shipped PPO
        (left out, with a note in the results, where the task has none), then the planner
        (``mpc``, the task's preset; left out with ``planner=False``)."""
        policies = [LAW]
        if shipped_dir(PPO, task) is not None and parse_policy_spec(PPO, task).exists():
            policies.append(PPO)
        if self.planner:
            policies.append(MPC)
        return CompareConfig(
            task=task,
            episodes=self.episodes,
            seed=self.seed,
            policies=tuple(policies),
            baseline=LAW,
            out=str(Path(self.out) / task),
            plots=self.plots,
            gif=False,
            trust_pickle=self.trust_pickle,
            overwrite=self.overwrite,
        )


# -- lower bounds --------------------------------------------------------------------------


def lower_bounds(task: str, config: EnvConfig, result: EvalResult) -> dict[str, Any] | None:
    """The per-episode lower bound on the time to goal of ``result``'s episodes, summarised.

    None for a task without one (its :mod:`agents.suite` entry names none). See
    :mod:`agents.bounds` for each task's bound.
    """
    lower_bound = suite_entry(task).lower_bound
    if lower_bound is None:
        return None
    steps, how = lower_bound(config, result)
    bound = steps * config.car.dt
    return {
        "how": how,
        "time_to_goal_s": {"mean": float(np.mean(bound)), "median": float(np.median(bound))},
        "per_episode": bound.tolist(),
    }


# -- the run -------------------------------------------------------------------------------


def benchmark(
    config: BenchmarkConfig, *, command: str | None = None, echo_: Any = print
) -> dict[str, Any]:
    """Run every task's comparison and write ``benchmark.json`` and ``benchmark.md``."""
    from agents.evaluation.compare.runner import compare

    say = echo_ or (lambda _: None)
    out = Path(config.out)
    check_out_folder(out, "BenchmarkConfig.out")
    tasks: dict[str, Any] = {}
    bounds: dict[str, Any] = {}
    ratios: dict[str, dict[str, float]] = {}
    gaps: dict[str, dict[str, float]] = {}  # time vs the planner's
    seconds: dict[str, float] = {}
    notes: list[str] = []
    # Every task's compare config first: each checks its output folder, so that one a train
    # run owns, say, refuses the benchmark before any task has run.
    configs = {task: config.compare_config(task) for task in config.task_ids}
    # An earlier benchmark's files, or any task's comparison, are refused before any task runs.
    check_folder_fresh(out, (BENCHMARK_JSON, BENCHMARK_MD), overwrite=config.overwrite)
    for cfg in configs.values():
        check_fresh(cfg.out, overwrite=config.overwrite)
    # And every task's models, from their manifests: a damaged shipped model of the last task
    # refuses the benchmark before the first runs, and before its folder is created.
    for cfg in configs.values():
        for spec in cfg.policy_specs():
            spec.check(cfg.env_config(), trust_pickle=cfg.trust_pickle)
    probe_folder("BenchmarkConfig.out", out)
    for task, cfg in configs.items():
        if PPO not in cfg.policies:
            if shipped_dir(PPO, task) is None:  # its suite entry names none
                note = f"note: {task} has no shipped PPO model; it has no PPO row"
            else:
                model = parse_policy_spec(PPO, task).model_file
                note = f"note: {task} has no shipped PPO model at {model}; it has no PPO row"
            notes.append(note)
            say(note)
    for task, cfg in configs.items():
        clock = time.perf_counter()
        run = compare(cfg, command=command, echo=None, show_table=False)
        tasks[task] = run.summary
        law = run.runs[0].result
        ratios[task] = {pr.spec.spec: time_ratio(pr.result, law) for pr in run.runs}
        planned = next((pr.result for pr in run.runs if pr.spec.kind == MPC), None)
        if planned is not None:
            gaps[task] = {pr.spec.spec: time_ratio(pr.result, planned) for pr in run.runs}
        bound = lower_bounds(task, run.plan.env_config, law)
        if bound is not None:
            bounds[task] = bound
        seconds[task] = time.perf_counter() - clock
        say(f"{task}: {', '.join(pr.label for pr in run.runs)} in {seconds[task]:.1f} s")
    data = {
        "tasks": tasks,
        "lower_bounds": bounds,
        "time_ratio": ratios,
        "time_vs_planner": gaps,
        "config": {
            "episodes": config.episodes,
            "seed": config.seed,
            "tasks": list(config.task_ids),
            "law": LAW,
            "planner": config.planner,
        },
        "seconds": seconds,
        "notes": notes,
        "versions": versions(),
    }
    text = json.dumps(json_safe(data), indent=2, ensure_ascii=False, allow_nan=False)
    write_text(out / BENCHMARK_JSON, text + "\n")
    write_text(out / BENCHMARK_MD, markdown(data))
    if echo_ is not None:
        print_table(data)
    say(f"wrote {BENCHMARK_JSON}, {BENCHMARK_MD} and a folder per task to {shorten(out)}")
    return data


def time_ratio(result: EvalResult, reference: EvalResult) -> float:
    """Mean time to goal of ``result`` over the mean of ``reference``'s, on episodes both reach."""
    both = result.success & reference.success
    if not both.any():
        return math.nan
    return float(np.mean(result.time[both]) / np.mean(reference.time[both]))


def _fmt(x: Any, digits: int = 2) -> str:
    return (
        "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"
    )


PLANNER_NOTE = (
    "MPC is the sampling planner (`mpc`): privileged, it knows the car, the goal or "
    "waypoints and the obstacles, and plans in the env's own physics; the law and PPO see "
    "only the observation."
)


def _gaps(data: dict[str, Any], task: str) -> dict[str, float] | None:
    """Each policy's time vs the planner's on ``task``; None where the planner did not run
    (``--no-planner``, or a benchmark.json of a version without it)."""
    return data.get("time_vs_planner", {}).get(task)


def markdown(data: dict[str, Any]) -> str:
    """``benchmark.md``: a row per task and policy, the lower bound beside them."""
    episodes = data["config"]["episodes"]
    planner = any(_gaps(data, task) for task in data["tasks"])
    vs_planner = " time vs MPC |" if planner else ""
    lines = [
        "# simplecar benchmark",
        "",
        f"{episodes:,} episodes per task and policy (episode k is "
        f"`reset(seed={data['config']['seed']} + k)`), "
        "deterministic; 95 % intervals in brackets (Wilson for success, bootstrap otherwise). "
        'Time is over successful episodes; "time vs law" is the mean time over the episodes '
        "both reach, relative to the tuned law's"
        + (', "time vs MPC" the same relative to the planner\'s.' if planner else ".")
        + (f" {PLANNER_NOTE}" if planner else ""),
        "",
        f"| task | policy | success | mean time to goal [s] | time vs law |{vs_planner} "
        "lower bound [s] |",
        "| --- | --- | --: | --: | --: |" + (" --: |" if planner else "") + " --: |",
    ]
    for task, summary in data["tasks"].items():
        bound = data["lower_bounds"].get(task)
        gaps = _gaps(data, task) or {}
        for i, (spec, entry) in enumerate(summary["policies"].items()):
            s, t = entry["success"], entry["time_to_goal_s"]
            ratio = _fmt(data["time_ratio"][task].get(spec), 3)
            gap = f" {_fmt(gaps.get(spec), 3)} |" if planner else ""
            name = entry.get("label", spec)
            lines.append(
                f"| {task if i == 0 else ''} | {name} | {100 * s['rate']:.1f} % "
                f"[{100 * s['ci'][0]:.1f}, {100 * s['ci'][1]:.1f}] | {_fmt(t['mean'])} "
                f"[{_fmt(t['mean_ci'][0])}, {_fmt(t['mean_ci'][1])}] | {ratio} |{gap} "
                f"{_fmt(bound['time_to_goal_s']['mean']) if bound and i == 0 else ''} |"
            )
    lines += ["", "Lower bounds:", ""]
    lines += [f"- {task}: {b['how']}." for task, b in data["lower_bounds"].items()]
    if data.get("notes"):
        lines += ["", *(f"- {note}" for note in data["notes"])]
    return "\n".join(lines) + "\n"


def table_rows(data: dict[str, Any], task: str) -> tuple[list[str], list[list[Cell]]]:
    """``task``'s rows of the table: a policy each, its success and time with their intervals,
    its time vs the law's and (where the planner ran) vs the planner's."""
    gaps = _gaps(data, task)
    header = ["policy", "success", "time to goal [s]", "time vs law"]
    if gaps:
        header.append("vs MPC")
    rows = []
    for spec, entry in data["tasks"][task]["policies"].items():
        s, t = entry["success"], entry["time_to_goal_s"]
        row: list[Cell] = [
            (entry.get("label", spec), ""),
            (f"{100 * s['rate']:.1f} %", f"[{100 * s['ci'][0]:.1f}, {100 * s['ci'][1]:.1f}]"),
            (_fmt(t["mean"]), f"[{_fmt(t['mean_ci'][0])}, {_fmt(t['mean_ci'][1])}]"),
            (_fmt(data["time_ratio"][task].get(spec), 3), ""),
        ]
        if gaps:
            row.append((_fmt(gaps.get(spec), 3), ""))
        rows.append(row)
    return header, rows


def print_table(data: dict[str, Any], console: Any = None) -> None:
    """The benchmark on stdout (or ``console``): a table per task, its lower bound in its
    title, each fitting the console's width; the Markdown without rich."""
    try:
        console = console or console_for_tables()
    except ImportError:
        print(markdown(data))
        return
    config = data["config"]
    console.print(
        f"simplecar benchmark: {config['episodes']:,} episodes per task and policy, seed "
        f"{config['seed']}",
        style="bold",
    )
    for task in data["tasks"]:
        bound = data["lower_bounds"].get(task)
        title = task
        if bound:
            title += f", the mean time's lower bound {_fmt(bound['time_to_goal_s']['mean'])} s"
        for table in rich_tables(title, *table_rows(data, task), console.width):
            console.print(table)
    console.print(
        "95 % intervals in brackets (Wilson for success, bootstrap otherwise); time over "
        "successes; time vs law: the mean time over the episodes both reach, relative to the "
        "tuned law's (vs MPC: to the planner's)."
        + (f" {PLANNER_NOTE}" if any(_gaps(data, task) for task in data["tasks"]) else ""),
        style="dim",
    )


add_arguments, run = command(BenchmarkConfig, benchmark, with_command=True)


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["benchmark", *sys.argv[1:]]))
