"""``simplecar compare``: the control law and PPO on the same seeded episodes, with statistics.

    simplecar compare                       # the four law presets and the shipped PPO model
    simplecar compare --policy controller:tuned --policy ppo:runs/my-run --episodes 200
    python -m agents.compare --no-gif       # the same, without the simplecar script

Every policy drives the identical episodes: episode k is what ``SimpleCar-v0`` produces after
``reset(seed=seed + k)`` (``seed`` 0 by default; PPO training evaluates on other seeds), all
of them at once on the native vector env, deterministically (:func:`agents.evaluate.evaluate`).

Per policy (:mod:`agents.stats`; 95 % intervals):

- success rate, Wilson interval;
- time to goal over successes [s]: mean and median, percentile bootstrap intervals;
- path-length ratio over successes: path driven / the straight line from the start to the
  goal circle (start-to-goal distance − goal radius), so 1 is the shortest possible path;
- control effort: the mean over episodes of each episode's mean ‖u‖² (normalised action);
- final distance to the goal over failures [cm] ("—" when there are none);
- paired time difference against the baseline (``controller:critically_damped`` unless
  ``--baseline``) and against ``controller:tuned`` when it is in the set: policy − baseline
  over the episodes both solve, mean and bootstrap interval (negative = faster), overall and
  by where the goal starts relative to the car (ahead: |bearing| ≤ 45°, side, behind: > 135°).

Output folder (``--out``, default ``results/``)::

    summary.json       every metric with its interval, per policy; parameters; versions
    summary.md         the table (and the by-bearing table), ready to paste into a README
    episodes.npz       per-episode outcomes, one array per policy and quantity
    trajectories.png   the same few start/goal pairs driven by every policy
    time_to_goal.png   the time-to-goal distribution of every policy
    compare.gif        PPO vs the baseline (or two presets) side by side, a short loop
    config.yaml        the resolved CompareConfig (env and policy list spelled out):
                       ``simplecar compare --config results/config.yaml`` reruns it
    command.txt        the command line

Settings come from :class:`CompareConfig` (``--config YAML``, e.g. ``configs/compare.yaml``);
flags override it.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import shlex
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents import stats
from agents.atomic import atomic_open, write_text
from agents.evaluate import EvalResult, evaluate
from agents.policies import CONTROLLER, PPO, PolicySpec, inference_threads, parse_policy_spec
from simplecar_env.configfile import check_keys, load_yaml
from simplecar_env.core import EnvConfig, resolve_config
from simplecar_env.dynamics import THETA, X, Y

__all__ = [
    "DEFAULT_POLICIES",
    "CompareConfig",
    "CompareRun",
    "PolicyRun",
    "add_arguments",
    "compare",
    "goal_bearings",
    "paired_metrics",
    "pick_showcase",
    "policy_metrics",
    "run",
]

DEFAULT_POLICIES = (
    "controller:critically_damped",
    "controller:underdamped",
    "controller:oscillating",
    "controller:tuned",
    "ppo",
)
DEFAULT_BASELINE = "controller:critically_damped"
TUNED = "controller:tuned"  # the project's claim is PPO vs the best-tuned law
DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent.parent / "configs" / "compare.yaml"

SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"
EPISODES_NPZ = "episodes.npz"
TRAJECTORIES_PNG = "trajectories.png"
TIME_TO_GOAL_PNG = "time_to_goal.png"
COMPARE_GIF = "compare.gif"
CONFIG_YAML = "config.yaml"
COMMAND_TXT = "command.txt"

MAX_PANELS = 9
GIF_SCREEN_SIZE = 320  # [px] per view in compare.gif; the README loop stays small
GIF_FRAME_STEP = 2  # keep every 2nd frame at half the fps: the same real-time speed
GIF_MAX_SECONDS = 8.0  # [s] of each episode shown at most before its last frame
GIF_HOLD_MS = 1200.0  # the last frame of each episode stays this long, to show how it ended

# Where the goal starts, seen from the car: |bearing| within these bounds [deg].
BEARING_BINS = (("ahead", 0.0, 45.0), ("side", 45.0, 135.0), ("behind", 135.0, 180.0))


# ---------------------------------------------------------------------------------------
# The typed config


def _check_int(name: str, value: Any, lo: int, hi: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"CompareConfig.{name} must be an int, got {value!r}")
    if value < lo or (hi is not None and value > hi):
        bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"CompareConfig.{name} must be {bound}, got {value!r}")


@dataclass(frozen=True)
class CompareConfig:
    """One ``simplecar compare`` run. Loaded from YAML; flags override fields."""

    episodes: int = 1000  # episodes per policy; episode k is reset(seed=seed + k)
    seed: int = 0  # the first episode's seed (PPO training evaluates on other seeds)
    policies: tuple[str, ...] = ()  # policy specs; empty: the four law presets and `ppo`
    baseline: str = DEFAULT_BASELINE  # the paired comparison's reference policy spec
    out: str = "results"  # output folder
    env: str | dict[str, Any] | None = None  # EnvConfig: YAML path, mapping or null (defaults)
    plots: bool = True  # write trajectories.png and time_to_goal.png
    gif: bool = True  # write compare.gif
    trajectory_panels: int = 9  # start/goal pairs in trajectories.png (1–9)
    gif_episodes: int = 2  # episodes in compare.gif (1–9), picked among those panels
    bootstrap_resamples: int = stats.BOOTSTRAP_RESAMPLES  # resamples per bootstrap interval
    bootstrap_seed: int = stats.BOOTSTRAP_SEED  # the bootstrap's RNG seed: same data, same CI

    def __post_init__(self) -> None:
        _check_int("episodes", self.episodes, 1)
        _check_int("seed", self.seed, 0)
        if isinstance(self.policies, str) or not isinstance(self.policies, (list, tuple)):
            raise ValueError(f"CompareConfig.policies must be a list, got {self.policies!r}")
        object.__setattr__(self, "policies", tuple(self.policies))
        specs = []
        for text in self.policies:
            try:
                specs.append(parse_policy_spec(text))
            except ValueError as exc:
                raise ValueError(f"CompareConfig.policies: {exc}") from None
        canonical = [s.spec for s in specs]
        twice = sorted({c for c in canonical if canonical.count(c) > 1})
        if twice:
            raise ValueError(f"CompareConfig.policies: {twice} given more than once")
        try:
            parse_policy_spec(self.baseline)
        except ValueError as exc:
            raise ValueError(f"CompareConfig.baseline: {exc}") from None
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise ValueError(f"CompareConfig.out must be a folder path, got {self.out!r}")
        object.__setattr__(self, "out", os.fspath(self.out))
        if isinstance(self.env, os.PathLike):
            object.__setattr__(self, "env", os.fspath(self.env))
        if self.env is not None and not isinstance(self.env, (str, Mapping)):
            raise ValueError(f"CompareConfig.env must be a path, mapping or null, got {self.env!r}")
        try:
            self.env_config()
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"CompareConfig.env: {exc}") from None
        for name in ("plots", "gif"):
            value = getattr(self, name)
            if not isinstance(value, bool):
                raise ValueError(f"CompareConfig.{name} must be true or false, got {value!r}")
        _check_int("trajectory_panels", self.trajectory_panels, 1, MAX_PANELS)
        _check_int("gif_episodes", self.gif_episodes, 1, MAX_PANELS)
        _check_int("bootstrap_resamples", self.bootstrap_resamples, 1)
        _check_int("bootstrap_seed", self.bootstrap_seed, 0)

    # -- derived ----------------------------------------------------------------------------
    def env_config(self) -> EnvConfig:
        return resolve_config(self.env)

    @property
    def uses_default_policies(self) -> bool:
        return not self.policies

    def policy_specs(self) -> list[PolicySpec]:
        """The policies to compare, in order; the baseline is added first if not among them."""
        specs = [parse_policy_spec(p) for p in (self.policies or DEFAULT_POLICIES)]
        baseline = parse_policy_spec(self.baseline)
        if baseline.spec not in [s.spec for s in specs]:
            specs.insert(0, baseline)
        return specs

    # -- (de)serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["policies"] = list(self.policies)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CompareConfig:
        check_keys(cls, data, "CompareConfig")
        return cls(**dict(data))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> CompareConfig:
        return load_yaml(cls, path, "compare config")

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False, allow_unicode=True)


# ---------------------------------------------------------------------------------------
# Episode geometry


def goal_bearings(starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Bearing of the goal seen from the start, in (−180°, 180°]: 0 ahead, + left [deg]."""
    world = np.arctan2(goals[:, 1] - starts[:, Y], goals[:, 0] - starts[:, X])
    rel = np.pi - np.mod(np.pi - (world - starts[:, THETA]), 2.0 * np.pi)
    return np.degrees(rel)


# The trajectory panels as a compass around a car that faces up: (name, bearing [deg],
# distance [cm]); the centre is the hardest case, a goal close behind the car.
SHOWCASE = (
    ("ahead-left", 45.0, 350.0),
    ("ahead", 0.0, 350.0),
    ("ahead-right", -45.0, 350.0),
    ("left", 90.0, 350.0),
    ("close behind", 180.0, 130.0),
    ("right", -90.0, 350.0),
    ("behind-left", 135.0, 350.0),
    ("behind", 180.0, 350.0),
    ("behind-right", -135.0, 350.0),
)
# Which panels to keep when fewer are asked for, and which episodes the GIF shows first.
SHOWCASE_PRIORITY = (
    "behind", "left", "ahead", "right", "close behind",
    "behind-left", "ahead-right", "ahead-left", "behind-right",
)  # fmt: skip


def pick_showcase(
    starts: np.ndarray, goals: np.ndarray, count: int = MAX_PANELS
) -> list[tuple[str, int]]:
    """``(name, episode)`` for ``count`` panels, in :data:`SHOWCASE` (compass) order.

    For each wanted (bearing, distance), taken in :data:`SHOWCASE_PRIORITY` order, the closest
    episode not yet taken: bearing error in units of 45° plus distance error in units of
    150 cm. Deterministic for a given episode set.
    """
    n = len(starts)
    count = min(count, n)
    bearing = goal_bearings(starts, goals)
    distance = np.hypot(goals[:, 0] - starts[:, X], goals[:, 1] - starts[:, Y])
    wanted = {name: (b, d) for name, b, d in SHOWCASE}
    chosen: dict[str, int] = {}
    taken = np.zeros(n, dtype=bool)
    for name in SHOWCASE_PRIORITY[:count]:
        b, d = wanted[name]
        off = np.abs((bearing - b + 180.0) % 360.0 - 180.0)
        score = off / 45.0 + np.abs(distance - d) / 150.0
        score[taken] = np.inf
        k = int(np.argmin(score))
        chosen[name] = k
        taken[k] = True
    return [(name, chosen[name]) for name, _, _ in SHOWCASE if name in chosen]


def gif_picks(showcase: Sequence[tuple[str, int]], count: int) -> list[int]:
    """The GIF's episodes: the showcase picks in :data:`SHOWCASE_PRIORITY` order."""
    rank = {name: i for i, name in enumerate(SHOWCASE_PRIORITY)}
    return [k for _, k in sorted(showcase, key=lambda p: rank[p[0]])][:count]


# ---------------------------------------------------------------------------------------
# Metrics


def _estimate_dict(e: stats.Estimate) -> dict[str, Any]:
    return {"value": e.value, "ci": [e.low, e.high], "n": e.n}


def shortest_path(r: EvalResult, goal_radius: float) -> np.ndarray:
    """The shortest path that reaches the goal: the straight line to the goal circle [cm]."""
    return r.straight_line - goal_radius


def policy_metrics(
    r: EvalResult,
    goal_radius: float = EnvConfig().goal_radius,
    *,
    resamples: int = stats.BOOTSTRAP_RESAMPLES,
    seed: int = stats.BOOTSTRAP_SEED,
) -> dict[str, Any]:
    """Every per-policy metric of one evaluation (see the module docstring), JSON-ready.

    ``goal_radius`` [cm] is the env's: a path ends on reaching the goal circle, so the
    path-length ratio is measured against the straight line to that circle (1 = shortest).
    """
    boot: dict[str, Any] = {"resamples": resamples, "seed": seed}
    ok = r.success
    n, solved = r.episodes, int(ok.sum())
    lo, hi = stats.wilson_interval(solved, n)
    times = r.time[ok]
    mean_t = stats.estimate(times, np.mean, **boot)
    median_t = stats.estimate(times, np.median, **boot)
    ratio = stats.estimate(r.path_length[ok] / shortest_path(r, goal_radius)[ok], np.mean, **boot)
    effort = stats.estimate(r.control_effort, np.mean, **boot)
    final = stats.estimate(r.final_distance[~ok], np.mean, **boot)
    return {
        "episodes": n,
        "success": {"count": solved, "rate": solved / n, "ci": [lo, hi]},
        "out_of_bounds": int(r.out_of_bounds.sum()),
        "timed_out": int((~ok & ~r.out_of_bounds).sum()),
        "time_to_goal_s": {
            "n": mean_t.n,
            "mean": mean_t.value,
            "mean_ci": [mean_t.low, mean_t.high],
            "median": median_t.value,
            "median_ci": [median_t.low, median_t.high],
        },
        "path_ratio": _estimate_dict(ratio),
        "control_effort": _estimate_dict(effort),
        "final_distance_failures_cm": _estimate_dict(final),
        "mean_return": float(np.mean(r.returns)),
    }


def paired_metrics(
    r: EvalResult,
    base: EvalResult,
    *,
    resamples: int = stats.BOOTSTRAP_RESAMPLES,
    seed: int = stats.BOOTSTRAP_SEED,
) -> dict[str, Any]:
    """Time to goal of ``r`` minus ``base`` on the episodes both solve [s], JSON-ready.

    Overall and per goal-bearing bin (:data:`BEARING_BINS`); also how often each is faster
    and how many episodes only one of them solves.
    """
    if not (np.array_equal(r.starts, base.starts) and np.array_equal(r.goals, base.goals)):
        raise ValueError("paired comparison needs the same episodes (starts and goals differ)")
    both = r.success & base.success
    diff = r.time - base.time
    overall = stats.paired_difference(r.time[both], base.time[both], resamples=resamples, seed=seed)
    bearing = np.abs(goal_bearings(r.starts, r.goals))
    by_bearing = {}
    for name, lo, hi in BEARING_BINS:
        in_bin = both & ((bearing > lo) | (lo == 0.0)) & (bearing <= hi)
        e = stats.paired_difference(
            r.time[in_bin], base.time[in_bin], resamples=resamples, seed=seed
        )
        by_bearing[name] = _estimate_dict(e)
    n_both = int(both.sum())
    # Episode times are whole steps, so "faster" means at least one step sooner.
    eps = 1e-9
    return {
        "n": n_both,
        "mean_diff_s": overall.value,
        "ci": [overall.low, overall.high],
        "faster_share": float(np.mean(diff[both] < -eps)) if n_both else math.nan,
        "slower_share": float(np.mean(diff[both] > eps)) if n_both else math.nan,
        "only_policy_solves": int((r.success & ~base.success).sum()),
        "only_baseline_solves": int((~r.success & base.success).sum()),
        "by_goal_bearing": by_bearing,
    }


# ---------------------------------------------------------------------------------------
# Running it


@dataclass
class PolicyRun:
    """One policy of a comparison: its spec, display label, the policy and its evaluation."""

    spec: PolicySpec
    label: str
    policy: Any
    result: EvalResult | None = None
    metrics: dict[str, Any] = field(default_factory=dict)


@dataclass
class CompareRun:
    """What :func:`compare` produced: per-policy runs, the summary, files and stage times."""

    config: CompareConfig
    runs: list[PolicyRun]
    summary: dict[str, Any]
    files: list[Path]
    notes: list[str]
    timings: dict[str, float]  # wall seconds per stage, and "total"


def output_files(config: CompareConfig) -> list[str]:
    """The files a run of ``config`` writes into its folder."""
    files = [SUMMARY_JSON, SUMMARY_MD, EPISODES_NPZ, CONFIG_YAML, COMMAND_TXT]
    if config.plots:
        files += [TRAJECTORIES_PNG, TIME_TO_GOAL_PNG]
    if config.gif:
        files.append(COMPARE_GIF)
    return files


def compare(
    config: CompareConfig,
    *,
    command: str | None = None,
    echo: Callable[[str], None] | None = print,
    show_table: bool = True,
) -> CompareRun:
    """Run the comparison ``config`` describes and write its files (see the module docstring).

    Args:
        config: what to compare and where to write.
        command: the command line for ``command.txt`` (default: ``sys.argv``).
        echo: where notices and progress lines go (None: nowhere).
        show_table: print the results table (rich; the Markdown one without rich).
    """
    say = echo or (lambda _: None)
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now

    env_config = config.env_config()
    out = Path(config.out)
    notes: list[str] = []
    runs = _load_policies(config, env_config, notes, say)
    lap("load")

    with inference_threads(1):
        for pr in runs:
            pr.result = evaluate(
                pr.policy,
                config.episodes,
                config.seed,
                env_config,
                record_trajectories=config.plots,
            )
    first = _result(runs[0])
    for pr in runs[1:]:  # one episode set for all: the whole comparison rests on it
        r = _result(pr)
        if not (np.array_equal(r.starts, first.starts) and np.array_equal(r.goals, first.goals)):
            raise RuntimeError(f"{pr.label} drove other episodes than {runs[0].label}")
    lap("evaluate")

    summary = _summarize(config, env_config, runs, notes)
    lap("statistics")

    out.mkdir(parents=True, exist_ok=True)
    _write_tables(out, config, summary, runs, command)
    lap("write")
    if show_table:
        print_tables(summary)

    showcase = pick_showcase(first.starts, first.goals, config.trajectory_panels)
    if config.plots:
        plot_trajectories(out / TRAJECTORIES_PNG, runs, showcase, env_config)
        plot_time_to_goal(out / TIME_TO_GOAL_PNG, runs, config)
        lap("plots")
    if config.gif:
        _write_compare_gif(out / COMPARE_GIF, runs, config, env_config, showcase)
        lap("gif")
    timings["total"] = sum(timings.values())
    files = [out / name for name in output_files(config)]
    say(f"wrote {', '.join(p.name for p in files)} to {out}{os.sep} in {timings['total']:.1f} s")
    return CompareRun(config, runs, summary, files, notes, timings)


def _result(pr: PolicyRun) -> EvalResult:
    if pr.result is None:
        raise RuntimeError(f"{pr.label} has not been evaluated")
    return pr.result


def _load_policies(
    config: CompareConfig, env_config: EnvConfig, notes: list[str], say: Callable[[str], None]
) -> list[PolicyRun]:
    """Load every policy; the default set skips a missing shipped model with a notice."""
    baseline = parse_policy_spec(config.baseline).spec
    specs = []
    for spec in config.policy_specs():
        if spec.exists():
            specs.append(spec)
        elif spec.shipped and config.uses_default_policies and spec.spec != baseline:
            note = (
                f"note: shipped PPO model not found at {spec.model_file}; comparing the "
                "control-law presets only (train one with `simplecar train`, or pass "
                "--policy ppo:PATH)"
            )
            notes.append(note)
            say(note)
        else:
            raise FileNotFoundError(f"PPO model not found: {spec.model_file} (policy {spec})")
    labels = _unique_labels([s.label for s in specs])
    runs = []
    for spec, label in zip(specs, labels, strict=True):
        try:
            policy = spec.load(env_config)
        except ImportError as exc:
            raise ImportError(
                f"policy {spec} needs stable-baselines3 and torch: pip install "
                f"'simplecar[train]' ({exc})"
            ) from exc
        runs.append(PolicyRun(spec, label, policy))
    return runs


def _unique_labels(labels: Sequence[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        out.append(label if seen[label] == 1 else f"{label} #{seen[label]}")
    return out


def paired_references(config: CompareConfig, specs: Sequence[str]) -> list[str]:
    """The specs every policy is paired against: the baseline, then the tuned law if present."""
    refs = [parse_policy_spec(config.baseline).spec]
    if TUNED in specs and TUNED not in refs:
        refs.append(TUNED)
    return refs


def _summarize(
    config: CompareConfig, env_config: EnvConfig, runs: Sequence[PolicyRun], notes: list[str]
) -> dict[str, Any]:
    boot = {"resamples": config.bootstrap_resamples, "seed": config.bootstrap_seed}
    by_spec = {pr.spec.spec: pr for pr in runs}
    refs = paired_references(config, list(by_spec))
    policies = {}
    for pr in runs:
        result = _result(pr)
        entry: dict[str, Any] = {"label": pr.label, "kind": pr.spec.kind, "spec": pr.spec.spec}
        if pr.spec.kind == PPO:
            entry["model"] = str(pr.spec.model_file)
        entry.update(policy_metrics(result, env_config.goal_radius, **boot))
        entry["paired"] = {
            ref: None
            if ref == pr.spec.spec
            else paired_metrics(result, _result(by_spec[ref]), **boot)
            for ref in refs
        }
        pr.metrics = entry
        policies[pr.spec.spec] = entry
    return {
        "format": "simplecar-compare/1",
        "parameters": {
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
                "ended (left the arena or timed out)",
                "paired": "time to goal of the policy minus the reference's, over the "
                "episodes both reach; negative = faster",
                "by_goal_bearing": {name: [lo, hi] for name, lo, hi in BEARING_BINS},
            },
            "env": env_config.to_dict(),
        },
        "versions": _versions(),
        "notes": list(notes),
        "policies": policies,
        "files": output_files(config),
    }


def _versions() -> dict[str, str | None]:
    import platform

    versions: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("simplecar", "gymnasium", "stable-baselines3", "torch", "numpy"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return versions


# ---------------------------------------------------------------------------------------
# Tables


def _json_safe(obj: Any) -> Any:
    """NaN/inf → null (JSON has neither), numpy scalars → Python numbers."""
    if isinstance(obj, Mapping):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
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


def print_tables(summary: Mapping[str, Any]) -> None:
    """The tables on stdout, with rich if it is installed (else the Markdown)."""
    try:
        from rich import box
        from rich.console import Console
        from rich.table import Table
        from rich.text import Text
    except ImportError:
        print(markdown(summary))
        return
    # Piped output has no width; give the tables room rather than rich's 80 columns.
    piped = not sys.stdout.isatty() and "COLUMNS" not in os.environ
    console = Console(width=120 if piped else None)

    def show(title: str | None, header: list[str], rows: list[list[Cell]]) -> None:
        table = Table(title=title, box=box.SIMPLE_HEAD, title_justify="left", title_style="bold")
        for i, name in enumerate(header):
            table.add_column(name, justify="left" if i == 0 else "right", no_wrap=i == 0)
        for row in rows:
            cells = [Text(row[0][0], style="bold")]
            for value, detail in row[1:]:
                text = Text(value)
                if detail:
                    text.append("\n" + detail, style="dim")
                cells.append(text)
            table.add_row(*cells)
        console.print(table)

    p = summary["parameters"]
    title = f"simplecar compare: {p['episodes']} episodes, seed {p['seed']}"
    show(title, *table_rows(summary, paired=False))
    console.print(_caption(summary).replace("`", ""), style="dim")
    for ref in p["paired_references"]:
        header, rows = bearing_rows(summary, ref)
        if rows:
            show(None, header, rows)


def _write_tables(
    out: Path,
    config: CompareConfig,
    summary: Mapping[str, Any],
    runs: Sequence[PolicyRun],
    command: str | None,
) -> None:
    text = json.dumps(_json_safe(summary), indent=2, ensure_ascii=False, allow_nan=False)
    write_text(out / SUMMARY_JSON, text + "\n")
    write_text(out / SUMMARY_MD, markdown(summary))
    # What ran, self-contained: the env spelled out and the policies actually compared.
    resolved = replace(
        config,
        env=resolve_config(config.env).to_dict(),
        policies=tuple(pr.spec.spec for pr in runs),
    )
    write_text(out / CONFIG_YAML, resolved.to_yaml())
    if command is None:
        command = shlex.join([os.path.basename(sys.argv[0]), *sys.argv[1:]])
    write_text(out / COMMAND_TXT, command + "\n")
    first = _result(runs[0])
    arrays: dict[str, np.ndarray] = {
        "specs": np.array([pr.spec.spec for pr in runs]),
        "labels": np.array([pr.label for pr in runs]),
        "seeds": config.seed + np.arange(config.episodes),
        "starts": first.starts,
        "goals": first.goals,
    }
    for i, pr in enumerate(runs):
        r = _result(pr)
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
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
    with atomic_open(out / EPISODES_NPZ) as fh:
        fh.write(buffer.getvalue())


# ---------------------------------------------------------------------------------------
# Pictures

LAW_COLORS = {
    "critically_damped": "#1f77b4",
    "tuned": "#9467bd",
    "underdamped": "#2ca02c",
    "oscillating": "#ff7f0e",
}
PPO_COLORS = ("#d62728", "#8c564b", "#e377c2", "#17becf")
OTHER_COLORS = ("#17becf", "#bcbd22", "#7f7f7f", "#e377c2", "#8c564b")
GOAL_COLOR = "#2ea043"
CAR_COLOR = "#333333"
WALL_COLOR = "#3c3c3c"


def policy_colors(specs: Sequence[PolicySpec]) -> list[str]:
    """A fixed colour per policy: the law presets keep theirs, PPO models are red first."""
    colors, ppo, other = [], iter(PPO_COLORS * 4), iter(OTHER_COLORS * 4)
    for spec in specs:
        if spec.kind == CONTROLLER and spec.target in LAW_COLORS:
            colors.append(LAW_COLORS[spec.target])
        elif spec.kind == PPO:
            colors.append(next(ppo))
        else:
            colors.append(next(other))
    return colors


def _describe_bearing(deg: float) -> str:
    a = abs(deg)
    if a < 5.0:
        return "ahead"
    if a > 175.0:
        return "behind"
    return f"{a:.0f}° {'left' if deg > 0 else 'right'}"


def _save_png(fig: Any, path: Path, dpi: int = 110) -> None:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    with atomic_open(path) as fh:
        fh.write(buffer.getvalue())


def plot_trajectories(
    path: Path,
    runs: Sequence[PolicyRun],
    showcase: Sequence[tuple[str, int]],
    env_config: EnvConfig,
) -> Path:
    """Small multiples: each showcase episode's start and goal, and every policy's path."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle

    first = _result(runs[0])
    colors = policy_colors([pr.spec for pr in runs])
    n = len(showcase)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.5 * ncols, 3.55 * nrows + 0.55), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    L = env_config.arena_half_size
    bearings = goal_bearings(first.starts, first.goals)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    # The laws' paths often coincide: earlier ones are drawn wider so each stays visible
    # under the next; PPO paths go on top at a middle width.
    law_runs = [pr for pr in runs if pr.spec.kind != PPO]
    law_widths = iter(np.linspace(2.8, 1.4, len(law_runs)) if len(law_runs) > 1 else [2.0])
    widths = [2.0 if pr.spec.kind == PPO else float(next(law_widths)) for pr in runs]
    for ax, (_, k) in zip(axes.flat, showcase, strict=False):
        start, goal = first.starts[k], first.goals[k]
        paths = []
        for pr in runs:
            traj = _result(pr).trajectories
            assert traj is not None
            xy = traj[k]
            paths.append(xy[~np.isnan(xy[:, 0])])
        pts = np.vstack([start[None, [X, Y]], goal[None], *paths])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center, half = (lo + hi) / 2.0, max(hi - lo) / 2.0
        half = max(half * 1.15, half + 45.0, 80.0)
        ax.set_facecolor("#fbfaf7")
        ax.add_patch(Rectangle((-L, -L), 2 * L, 2 * L, fill=False, ec=WALL_COLOR, lw=1.8))
        ax.add_patch(
            Circle(goal, env_config.goal_radius, fc=GOAL_COLOR, alpha=0.22, ec="none", zorder=2)
        )
        ax.add_patch(
            Circle(goal, env_config.goal_radius, fill=False, ec=GOAL_COLOR, lw=1.4, zorder=2)
        )
        for pr, xy, color, lw in zip(runs, paths, colors, widths, strict=True):
            z = 3.5 if pr.spec.kind == PPO else 3.0
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=lw, alpha=0.95, zorder=z,
                    solid_capstyle="round")  # fmt: skip
            if not _result(pr).success[k] and len(xy):
                ax.plot(*xy[-1], marker="x", color=color, ms=7, mew=2, zorder=4)
        theta = start[THETA]
        ax.plot(*start[[X, Y]], "o", color=CAR_COLOR, mec="white", mew=0.8, ms=7, zorder=5)
        tip = start[[X, Y]] + 0.32 * half * np.array([math.cos(theta), math.sin(theta)])
        ax.annotate(
            "",
            xy=tip,
            xytext=start[[X, Y]],
            arrowprops={"arrowstyle": "-|>", "color": CAR_COLOR, "lw": 1.6, "shrinkA": 0,
                        "shrinkB": 0, "mutation_scale": 12},
            zorder=5,
        )  # fmt: skip
        for i, (pr, color) in enumerate(zip(runs, colors, strict=True)):
            r = _result(pr)
            if r.success[k]:
                text = f"{r.time[k]:.2f} s"
            else:
                text = "left the arena" if r.out_of_bounds[k] else "timed out"
            ax.text(0.03, 0.97 - 0.075 * i, text, transform=ax.transAxes, color=color,
                    fontsize=7.5, va="top", ha="left", fontweight="bold", zorder=6)  # fmt: skip
        d = float(np.hypot(*(goal - start[[X, Y]])))
        ax.set_title(f"episode {k}: goal {_describe_bearing(bearings[k])}, {d:.0f} cm",
                     fontsize=9)  # fmt: skip
        ax.set_xlim(center[0] - half, center[0] + half)
        ax.set_ylim(center[1] - half, center[1] + half)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7, length=2)
        ax.grid(True, color="#e4e1d8", lw=0.6)
    handles = [Line2D([], [], color=c, lw=2.2) for c in colors]
    handles += [
        Line2D([], [], marker="o", color=CAR_COLOR, ls="none", ms=6),
        Line2D([], [], marker="o", mfc="none", color=GOAL_COLOR, ls="none", ms=8, mew=1.5),
    ]
    labels = [pr.label for pr in runs] + ["start (arrow: heading)", "goal (radius)"]
    fig.legend(handles, labels, loc="outside upper center", ncol=min(len(labels), 4),
               frameon=False, fontsize=9)  # fmt: skip
    fig.supxlabel("x [cm]", fontsize=9)
    fig.supylabel("y [cm]", fontsize=9)
    _save_png(fig, path)
    return path


def plot_time_to_goal(path: Path, runs: Sequence[PolicyRun], config: CompareConfig) -> Path:
    """Time to goal per policy: violins over successes, and the share solved by time t."""
    from matplotlib.figure import Figure

    colors = policy_colors([pr.spec for pr in runs])
    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    ax_v, ax_c = fig.subplots(1, 2, width_ratios=[1.15, 1.0])
    times = [_result(pr).time[_result(pr).success] for pr in runs]
    positions = [i for i, t in enumerate(times) if len(t) > 1]
    if positions:
        parts = ax_v.violinplot([times[i] for i in positions], positions=positions, widths=0.8,
                                showextrema=False)  # fmt: skip
        for body, i in zip(parts["bodies"], positions, strict=True):
            body.set_facecolor(colors[i])
            body.set_edgecolor(colors[i])
            body.set_alpha(0.35)
    for i, t in enumerate(times):
        if len(t) == 0:
            continue
        q1, med, q3 = np.percentile(t, [25, 50, 75])
        ax_v.vlines(i, q1, q3, color=colors[i], lw=5)
        ax_v.plot(i, med, "o", color="white", mec=colors[i], ms=6, zorder=3)
        ax_v.hlines(np.mean(t), i - 0.22, i + 0.22, color="black", lw=1.4, zorder=4)
    ax_v.set_xticks(range(len(runs)), [pr.label for pr in runs], rotation=15, fontsize=9)
    ax_v.set_ylabel("time to goal [s] (successful episodes)")
    ax_v.set_title("distribution (bar: quartiles, ○ median, — mean)", fontsize=10)
    ax_v.grid(True, axis="y", color="#e4e1d8")
    ax_v.set_ylim(bottom=0)

    episodes = config.episodes
    t_max = max((float(t.max()) for t in times if len(t)), default=1.0)
    for pr, t, color in zip(runs, times, colors, strict=True):
        t = np.sort(t)
        rate = len(t) / episodes
        xs = np.concatenate([[0.0], t, [t_max * 1.05]])
        ys = np.concatenate([[0.0], np.arange(1, len(t) + 1) / episodes, [rate]])
        ax_c.step(xs, ys, where="post", color=color, lw=1.8,
                  label=f"{pr.label} ({100 * rate:.1f} %)")  # fmt: skip
    ax_c.set_xlim(0, t_max * 1.05)
    ax_c.set_ylim(0, 1.02)
    ax_c.set_xlabel("time t [s]")
    ax_c.set_ylabel("share of episodes at the goal by t")
    ax_c.set_title(f"reached by time t ({episodes} episodes; legend: success rate)", fontsize=10)
    ax_c.grid(True, color="#e4e1d8")
    ax_c.legend(loc="lower right", fontsize=8.5, frameon=False)
    _save_png(fig, path)
    return path


def _write_compare_gif(
    path: Path,
    runs: Sequence[PolicyRun],
    config: CompareConfig,
    env_config: EnvConfig,
    showcase: Sequence[tuple[str, int]],
) -> Path:
    """The baseline beside PPO (else beside the first other policy) on a couple of episodes."""
    from agents.record import Recorder, write_gif

    baseline = parse_policy_spec(config.baseline).spec
    base = next(pr for pr in runs if pr.spec.spec == baseline)
    others = [pr for pr in runs if pr is not base]
    other = next((pr for pr in others if pr.spec.kind == PPO), others[0] if others else None)
    pair = [base] if other is None else [base, other]
    recorder = Recorder(
        [(pr.label, pr.policy) for pr in pair], env_config.replace(screen_size=GIF_SCREEN_SIZE)
    )
    frames: list[np.ndarray] = []
    durations: list[float] = []
    step_ms = 1000.0 * GIF_FRAME_STEP / recorder.fps
    try:
        for k in gif_picks(showcase, config.gif_episodes):
            with inference_threads(1):
                episode = list(recorder.episode(config.seed + k))
            # At most GIF_MAX_SECONDS of it, so a policy that times out keeps the loop short;
            # the last frame always shows how it ended.
            shown = min(len(episode) - 1, round(GIF_MAX_SECONDS * recorder.fps))
            keep = list(range(0, shown, GIF_FRAME_STEP)) + [len(episode) - 1]
            frames += [episode[i] for i in keep]
            durations += [step_ms] * (len(keep) - 1) + [GIF_HOLD_MS]
    finally:
        recorder.close()
    write_gif(path, frames, durations=durations)
    return path


# ---------------------------------------------------------------------------------------
# The command


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config",
        metavar="YAML",
        default=None,
        help="a CompareConfig YAML (e.g. configs/compare.yaml); flags override it",
    )
    parser.add_argument(
        "--policy",
        action="append",
        metavar="SPEC",
        default=None,
        help="controller[:PRESET] or ppo[:PATH], repeatable (default: the four law presets "
        "and the shipped PPO model, `ppo`)",
    )
    parser.add_argument(
        "--baseline",
        metavar="SPEC",
        default=None,
        help=f"reference of the paired time comparison (default {DEFAULT_BASELINE}; "
        f"{TUNED} is added when in the set)",
    )
    parser.add_argument("--episodes", type=int, default=None, help="episodes per policy (1000)")
    parser.add_argument("--seed", type=int, default=None, help="episode k uses seed SEED + k (0)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (results)")
    parser.add_argument("--env", default=None, metavar="YAML", help="env config YAML")
    parser.add_argument(
        "--plots",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write trajectories.png and time_to_goal.png (on)",
    )
    parser.add_argument(
        "--gif", action=argparse.BooleanOptionalAction, default=None, help="write compare.gif (on)"
    )


def config_from_args(args: argparse.Namespace) -> CompareConfig:
    """The :class:`CompareConfig` of parsed flags: ``--config`` (or defaults), then flags."""
    base = CompareConfig.from_yaml(args.config) if args.config else CompareConfig()
    updates = {
        name: getattr(args, name)
        for name in ("episodes", "seed", "baseline", "out", "env", "plots", "gif")
        if getattr(args, name) is not None
    }
    if args.policy:
        updates["policies"] = tuple(args.policy)
    return replace(base, **updates)


def run(args: argparse.Namespace) -> int:
    compare(config_from_args(args))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m agents.compare …``, the same as ``simplecar compare …``."""
    from agents.cli import main as cli_main

    return cli_main(["compare", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())
