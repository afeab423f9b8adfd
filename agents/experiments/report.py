"""``simplecar report``: a sweep's runs across seeds, with rliable's estimators.

    simplecar report --study seeds [--storage URL|FILE] --out results/seeds
    simplecar report --study seeds --storage a.journal --study seeds-long --storage b.journal

Reads the finished runs of ``simplecar sweep`` studies (several side by side, each with its
own storage or one shared; a task may come from one of them only) and writes, per task and over all
tasks, across training seeds (Agarwal et al. 2021, "Deep RL at the edge of the statistical
precipice", the estimators of their ``rliable``, computed by
:mod:`agents.experiments.estimators`):

- the **IQM** (interquartile mean) and the **mean** of each run's score, with 95 %
  stratified-bootstrap intervals (runs resampled within each task);
- the **probability that PPO beats the tuned law**, P(score_PPO > score_law) (ties count
  half), with its interval;
- **performance profiles**: the fraction of runs whose score exceeds τ, for τ over every score
  (at least 0.5 to 1.5, wider where a run scores outside);
- ``report.json``, ``report.md`` and ``report.png``.

**The score** is the speed against the tuned law on the same test episodes, the failures
penalised: ``score = objective_law / objective_PPO``, the objective being ``tune``'s (mean
time to goal over the run's test episodes, a failure counting as twice the time limit). 1 is
the law; 1.1 is 10 % faster; a run that fails often scores far below 1. The law is
deterministic, so its score is 1 for every seed. Success rates and mean times are reported
beside it, with the same estimators.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import write_text
from agents.experiments.estimators import (
    iqm,
    mean_of_means,
    probability_of_improvement,
    stratified_bootstrap,
)
from agents.experiments.storage import default_storage, open_storage, storage_label
from agents.options import check_output_path, command, option
from agents.outputs import check_folder_fresh, overwrite_option
from simplecar_env.configfile import ConfigFile

__all__ = ["ReportConfig", "estimates", "report", "run_table"]

REPORT_FORMAT = "simplecar-report/2"  # 2: "studies" (each with its storage)
OUTPUT_FILES = ("report.json", "report.md", "report.png")


@dataclass(frozen=True)
class ReportConfig(ConfigFile):
    """One ``simplecar report``."""

    studies: tuple[str, ...] = option(
        (), "a sweep study to report, repeatable: their tasks side by side", flag="--study",
        metavar="NAME",
    )  # fmt: skip
    storages: tuple[str, ...] = option(
        (), "the studies' storage, repeatable: one for every study, or one per --study in "
        "order; none: runs/studies/<study>.journal", flag="--storage", metavar="URL",
    )  # fmt: skip
    out: str = option("results/report", "output folder", metavar="DIR")
    reps: int = option(2000, "bootstrap resamples per interval", ge=10, le=1_000_000)
    seed: int = option(0, "the bootstrap's RNG seed: same runs, same intervals", ge=0, le=2**32 - 1)
    overwrite: bool = overwrite_option()

    _file_kind = "report config"
    _cli_only = ("overwrite",)
    _field_label = "--"  # messages name a field by its flag

    def __post_init__(self) -> None:
        for name in ("studies", "storages"):
            value = getattr(self, name)
            if isinstance(value, str):  # one name, as a single --study gives it
                value = (value,)
            if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
                raise ValueError(f"ReportConfig.{name} must be a list of strings, got {value!r}")
            object.__setattr__(self, name, tuple(value))
        if not self.studies:
            raise ValueError("--study: name at least one sweep study to report")
        if len(self.storages) not in (0, 1, len(self.studies)):
            raise ValueError(
                f"--storage: give one for every study or one per --study ({len(self.studies)}), "
                f"got {len(self.storages)}"
            )
        pairs = list(zip(self.studies, self.storage_urls, strict=True))
        twice = sorted({s for s, u in pairs if pairs.count((s, u)) > 1})
        if twice:
            raise ValueError(f"--study: {twice} given more than once")
        super().__post_init__()  # every declared setting (--reps, --seed), in declaration order
        check_output_path("--out", self.out, folder=True)

    @property
    def storage_urls(self) -> tuple[str, ...]:
        """Each study's storage, in order."""
        if not self.storages:
            return tuple(default_storage(s) for s in self.studies)
        if len(self.storages) == 1:
            return self.storages * len(self.studies)
        return self.storages


def run_table(study: Any) -> dict[str, dict[str, np.ndarray]]:
    """Per task: each finished run's seed, success rate, mean time and score, and the law's."""
    from optuna.trial import TrialState

    rows: dict[str, list[Any]] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if "law" not in t.user_attrs or "task" not in t.params:
            continue
        rows.setdefault(t.params["task"], []).append(t)
    if not rows:
        raise ValueError(f"study {study.study_name!r} has no finished sweep runs to report")
    table = {}
    for task, trials in sorted(rows.items()):
        trials.sort(key=lambda t: t.params["seed"])
        law = trials[0].user_attrs["law"]
        table[task] = {
            "seed": np.array([t.params["seed"] for t in trials]),
            "success": np.array([t.user_attrs["success_rate"] for t in trials]),
            "time": np.array([t.user_attrs["mean_time"] for t in trials], dtype=float),
            "score": np.array([law["objective"] / t.value for t in trials]),
            "law_success": np.array(law["success_rate"]),
            "law_time": np.array(law["mean_time"]),
        }
    return table


def estimates(
    scores: np.ndarray, reps: int, seed: int, baseline: float | None = 1.0
) -> dict[str, list[float]]:
    """IQM, mean and P(score > baseline) of a (runs, tasks) table, each [estimate, lo, hi]
    (no P without a ``baseline``): 95 % percentile intervals of a stratified bootstrap (runs
    resampled within each task) from ``seed``, as rliable's ``get_interval_estimates``
    (:mod:`agents.experiments.estimators` says why not rliable itself)."""
    scores = np.asarray(scores, dtype=float)
    out = {
        "iqm": list(stratified_bootstrap(iqm, scores, reps=reps, seed=seed)),
        "mean": list(stratified_bootstrap(mean_of_means, scores, reps=reps, seed=seed)),
    }
    if baseline is not None:
        base = np.full_like(scores, baseline)
        out["p_beats_baseline"] = list(
            stratified_bootstrap(probability_of_improvement, scores, base, reps=reps, seed=seed)
        )
    return out


def load_table(cfg: ReportConfig) -> dict[str, dict[str, np.ndarray]]:
    """Every study's :func:`run_table`, merged; a task found in two studies is refused."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    table: dict[str, dict[str, np.ndarray]] = {}
    source: dict[str, str] = {}
    for name, url in zip(cfg.studies, cfg.storage_urls, strict=True):
        # Reading must not create a journal: a path with no file behind it (a typo, a
        # dangling link) is refused; what is there but is no journal, by name (a folder,
        # /dev/null, a text file).
        storage = open_storage(url, create=False)
        try:
            study = optuna.load_study(study_name=name, storage=storage)
        except KeyError:
            raise ValueError(f"no study {name!r} in {storage_label(url)}") from None
        for task, runs in run_table(study).items():
            if task in table:
                raise ValueError(
                    f"{task} has runs in both study {source[task]!r} and {name!r}: report "
                    "them apart, or sweep the task in one study"
                )
            table[task], source[task] = runs, name
    return dict(sorted(table.items()))


def report(cfg: ReportConfig, say: Any = print) -> dict[str, Any]:
    """Write the report of ``cfg.studies`` into ``cfg.out``; returns what ``report.json`` holds."""
    check_folder_fresh(cfg.out, OUTPUT_FILES, overwrite=cfg.overwrite)  # before any study is read
    table = load_table(cfg)
    tasks: dict[str, Any] = {}
    for task, t in table.items():
        entry = {"runs": len(t["seed"]), "seeds": t["seed"].tolist()}
        entry["score"] = estimates(t["score"][:, None], cfg.reps, cfg.seed)
        entry["success_rate"] = estimates(t["success"][:, None], cfg.reps, cfg.seed, None)
        # Over the runs that reached goals at all (a run that never did has no mean time;
        # the score counts it, as failures).
        arrived = t["time"][np.isfinite(t["time"])]
        entry["mean_time_s"] = (
            estimates(arrived[:, None], cfg.reps, cfg.seed, None)
            if arrived.size
            else {"iqm": [math.nan] * 3, "mean": [math.nan] * 3}
        )
        entry["mean_time_s"]["runs"] = int(arrived.size)
        entry["law"] = {"success_rate": float(t["law_success"]),
                        "mean_time_s": float(t["law_time"]), "score": 1.0}  # fmt: skip
        entry["runs_table"] = [
            {"seed": int(s), "success_rate": float(a), "mean_time_s": float(b),
             "score": float(c)}
            for s, a, b, c in zip(t["seed"], t["success"], t["time"], t["score"], strict=True)
        ]  # fmt: skip
        tasks[task] = entry
    # Over all tasks: runs × tasks, as many runs per task as the fewest has (rliable's shape).
    n = min(len(t["seed"]) for t in table.values())
    matrix = np.stack([t["score"][:n] for t in table.values()], axis=1)
    overall = estimates(matrix, cfg.reps, cfg.seed)
    data = {
        "format": REPORT_FORMAT,
        "study": " + ".join(cfg.studies),
        "studies": [
            {"study": s, "storage": storage_label(u)}
            for s, u in zip(cfg.studies, cfg.storage_urls, strict=True)
        ],
        "score": "objective_law / objective_PPO (mean time to goal, a failure = 2 × the limit)",
        "bootstrap": {
            "reps": cfg.reps,
            "seed": cfg.seed,
            "interval": "95 % percentile, stratified by task",
        },  # fmt: skip
        "tasks": tasks,
        "all_tasks": {"runs_per_task": n, "score": overall},
        "performance_profile": performance_profile(matrix),
    }
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "report.json", json.dumps(_finite(data), indent=1) + "\n")
    write_text(out / "report.md", _markdown(data))
    _figure(data, table, out / "report.png")
    say(_markdown(data))
    say(f"wrote report.json, report.md, report.png to {out}")
    return data


def _finite(value: Any) -> Any:
    """``value`` with NaN as None (JSON has no NaN): a mean time of runs that never arrived."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def _fmt(e: list[float], digits: int = 3) -> str:
    return f"{e[0]:.{digits}f} [{e[1]:.{digits}f}, {e[2]:.{digits}f}]"


def _markdown(data: dict[str, Any]) -> str:
    lines = [
        f"# simplecar report: study {data['study']}",
        "",
        "Score = the tuned law's objective / PPO's (1: the law; > 1: faster, failures "
        "penalised). 95 % stratified-bootstrap intervals "
        f"({data['bootstrap']['reps']} resamples).",
        "",
        "| task | runs | score IQM | score mean | P(PPO beats law) | success IQM (law) "
        "| mean time IQM [s] (law) |",
        "| --- | --: | --: | --: | --: | --: | --: |",
    ]
    for task, e in data["tasks"].items():
        lines.append(
            f"| {task} | {e['runs']} | {_fmt(e['score']['iqm'])} | {_fmt(e['score']['mean'])} "
            f"| {_fmt(e['score']['p_beats_baseline'], 2)} "
            f"| {_fmt(e['success_rate']['iqm'])} ({e['law']['success_rate']:.3f}) "
            f"| {_fmt(e['mean_time_s']['iqm'])} ({e['law']['mean_time_s']:.3f}) |"
        )
    a = data["all_tasks"]
    lines.append(
        f"| all tasks | {a['runs_per_task']} per task | {_fmt(a['score']['iqm'])} "
        f"| {_fmt(a['score']['mean'])} | {_fmt(a['score']['p_beats_baseline'], 2)} | | |"
    )
    return "\n".join(lines) + "\n"


def performance_profile(scores: np.ndarray, points: int = 101) -> dict[str, list[float]]:
    """The fraction of ``scores`` above τ, for τ from below the lowest to above the highest.

    The τ axis spans at least 0.5–1.5 (law = 1) and widens to hold every finite score, so a
    run scoring 0.08, or 3, is on the curve rather than off the plot: the fraction is 1 at
    the first τ and 0 at the last.
    """
    finite = scores[np.isfinite(scores)]
    lo = min(0.5, float(finite.min())) if finite.size else 0.5
    hi = max(1.5, float(finite.max())) if finite.size else 1.5
    pad = 0.02 * (hi - lo)
    taus = np.linspace(max(0.0, lo - pad), hi + pad, points)
    if lo - pad <= 0.0 < lo:  # τ = 0 would count only the runs above 0: start just below lo
        taus = np.linspace(lo / 2, hi + pad, points)
    return {"tau": taus.tolist(), "fraction_above": [float(np.mean(scores > t)) for t in taus]}


def _figure(data: dict[str, Any], table: dict[str, Any], path: Path) -> None:
    from matplotlib.figure import Figure

    from agents.plotting import save_figure

    fig = Figure(figsize=(11, 4), layout="tight")  # no pyplot: no backend, nothing to close
    left, right = fig.subplots(1, 2)
    names = list(data["tasks"])
    for i, task in enumerate(names):
        iqm = data["tasks"][task]["score"]["iqm"]
        left.errorbar(iqm[0], i, xerr=[[iqm[0] - iqm[1]], [iqm[2] - iqm[0]]], fmt="o",
                      color="#d62728", capsize=4)  # fmt: skip
        left.scatter(table[task]["score"], [i] * len(table[task]["score"]), color="k", s=8,
                     alpha=0.5, zorder=3)  # fmt: skip
    left.axvline(1.0, color="#1f77b4", lw=1.5, label="tuned law")
    left.set(yticks=range(len(names)), yticklabels=names, xlabel="score (law = 1), IQM, 95 % CI",
             title="PPO across training seeds")  # fmt: skip
    left.legend(loc="lower right")
    prof = data["performance_profile"]
    right.plot(prof["tau"], prof["fraction_above"], color="#d62728", lw=2, label="PPO")
    right.axvline(1.0, color="#1f77b4", lw=1.5, label="tuned law")
    right.set(xlabel="score τ", ylabel="fraction of runs with score > τ", ylim=(-0.02, 1.02),
              xlim=(prof["tau"][0], prof["tau"][-1]),
              title="performance profile, all tasks")  # fmt: skip
    right.grid(alpha=0.3)
    right.legend()
    # Drawn to memory, then written atomically (agents.atomic): a fixed temporary name in a
    # shared --out would be a file anyone could plant a link at, and savefig would write
    # through it.
    save_figure(fig, path, dpi=110)


add_arguments, run = command(ReportConfig, report)


if __name__ == "__main__":
    import sys

    from agents.cli import main

    raise SystemExit(main(["report", *sys.argv[1:]]))
