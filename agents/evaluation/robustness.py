"""``simplecar robustness``: every policy on a grid of cars it was not built for.

Each cell of the grid (``--grid mass=0.5,1,2 --grid inertia=0.5,1,2``: factors of the nominal
car) is the task's env with those factors fixed (``randomize: {mass: [f, f], …}``, see
:mod:`simplecar_env.randomize`): episode k of every cell and every policy is
``reset(seed=SEED + k)``, the same start and goal, only the car differs. The law keeps the
nominal m and I of its own config, so a cell measures the mismatch; for each law preset
:func:`agents.policies.analysis.analyze` predicts the cell's effective damping and whether its Euler
loops diverge, and the report sets the prediction beside the measurement (the law's torque
chatters at its limits where the heading loop is unstable: its control effort shows it).

Writes into ``--out``:

- ``robustness.json``: ``{"cells": [{"policy": label, "mass": f, "inertia": f, "success":
  {"rate": r, "ci": [lo, hi], "n": N}, "time_to_goal_s": {"mean": t, "ci": [lo, hi], "n":
  successes}, "control_effort": {...}, "predicted": {...}}, ...], "policies": [...], ...}``
  (one key per grid factor; ``predicted`` for law presets only);
- ``robustness.md``: a table, a row per cell, a column per policy;
- ``heatmap_<policy>.png``: success and mean time over the grid, per policy;
- ``config.yaml`` and ``command.txt``.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from agents.atomic import write_text
from agents.evaluate import EvalResult, evaluate
from agents.evaluation.compare import stats
from agents.evaluation.compare.config import check_out_folder
from agents.evaluation.compare.report import json_safe
from agents.evaluation.specs import (
    CONTROLLER,
    PPO,
    PolicySpec,
    inference_threads,
    kinds_help,
    parse_policy_spec,
    unique_labels,
)
from agents.extras import require
from agents.options import (
    check_seed_range,
    command,
    option,
    pickle_option,
    probe_folder,
)
from agents.outputs import check_folder_fresh, overwrite_option, remove_stale
from agents.policies.analysis import analyze, critical_ratios
from agents.policies.gains import TUNED
from agents.provenance import provenance_line, versions
from agents.suite import named_models
from simplecar_env.config import EnvConfig, env_reference, resolve_config
from simplecar_env.configfile import ConfigFile, shorten
from simplecar_env.randomize import FACTOR_FIELDS, MAX_FACTOR, MIN_FACTOR
from simplecar_env.tasks import ENV_ID, TASK_IDS, task_of
from simplecar_env.validate import echo, flag, number

__all__ = ["RobustnessConfig", "parse_grid", "robustness"]

ROBUSTNESS_JSON = "robustness.json"
ROBUSTNESS_MD = "robustness.md"
CONFIG_YAML = "config.yaml"
COMMAND_TXT = "command.txt"
HEATMAPS = "heatmap_*.png"
OUTPUT_FILES = (ROBUSTNESS_JSON, ROBUSTNESS_MD, CONFIG_YAML, COMMAND_TXT)  # and the HEATMAPS
DEFAULT_GRID = ("mass=0.5,1,2", "inertia=0.5,1,2")
MAX_GRID_FACTORS = 2  # a heatmap's two axes
# A factor as written in a grid: ASCII digits, an optional fraction and exponent.
_DECIMAL = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


def parse_grid(items: tuple[str, ...]) -> dict[str, tuple[float, ...]]:
    """``NAME=v1,v2,…`` items as ``{name: factors}`` in the order given; ``ValueError`` naming
    a bad item, an unknown name, a repeated name or value, or a factor out of range."""
    grid: dict[str, tuple[float, ...]] = {}
    for item in items:
        if not isinstance(item, str):
            raise ValueError(f"RobustnessConfig.grid: expected NAME=v1,v2,..., got {echo(item)}")
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep or not values.strip():
            raise ValueError(f"RobustnessConfig.grid: expected NAME=v1,v2,..., got {echo(item)}")
        if name not in FACTOR_FIELDS:
            raise ValueError(
                f"RobustnessConfig.grid: {echo(name)} is not a car factor; one of "
                f"{list(FACTOR_FIELDS)}"
            )
        if name in grid:
            raise ValueError(f"RobustnessConfig.grid: {name} given twice")
        factors = []
        for text in values.split(","):
            # float() also reads "1_0" (as 10), "１" and "nan": only a plain decimal is a factor.
            text = text.strip()
            if "_" in text:
                raise ValueError(
                    f"RobustnessConfig.grid: {name}: {echo(text)} has a '_' (Python's "
                    "float() reads 1_0 as 10): write the factor as a plain decimal"
                )
            if not _DECIMAL.fullmatch(text):
                raise ValueError(
                    f"RobustnessConfig.grid: {name}: {echo(text)} is not a number (a plain "
                    "decimal such as 0.5, 2 or 1e-1)"
                )
            value = float(text)
            label = f"RobustnessConfig.grid {name}"
            factors.append(number(label, value, ge=MIN_FACTOR, le=MAX_FACTOR))
        if len(set(factors)) != len(factors):
            raise ValueError(f"RobustnessConfig.grid: {name} repeats a value: {factors}")
        grid[name] = tuple(sorted(factors))
    if not grid:
        raise ValueError("RobustnessConfig.grid: give at least one NAME=v1,v2,... factor")
    if len(grid) > MAX_GRID_FACTORS:
        raise ValueError(
            f"RobustnessConfig.grid: at most {MAX_GRID_FACTORS} factors (a heatmap's axes), "
            f"got {list(grid)}"
        )
    return grid


def default_policies(task: str) -> tuple[str, ...]:
    """The task's tuned law, its shipped PPO and the named models of the task (``ppo:robust``)."""
    specs = [f"{CONTROLLER}:{TUNED}"]
    if parse_policy_spec(PPO, task).exists():
        specs.append(PPO)
    for kind, name in named_models(task):
        if parse_policy_spec(f"{kind}:{name}", task).exists():
            specs.append(f"{kind}:{name}")
    return tuple(specs)


@dataclass(frozen=True)
class RobustnessConfig(ConfigFile):
    """One ``simplecar robustness`` run. Loaded from YAML; flags override fields."""

    task: str = option(ENV_ID, f"the env id: {', '.join(TASK_IDS)}")
    policies: tuple[str, ...] = option(
        (),
        f"a policy spec, repeatable: {kinds_help()}; none given: the tuned law, the shipped "
        "PPO and the task's robust PPO where one ships",
        flag="--policy",
        metavar="SPEC",
    )
    grid: tuple[str, ...] = option(
        DEFAULT_GRID,
        f"NAME=v1,v2,...: factors of the nominal car to cross, NAME one of "
        f"{', '.join(FACTOR_FIELDS)}; repeatable, at most two",
        metavar="NAME=VALUES",
    )
    episodes: int = option(
        1000, "episodes per cell and policy; episode k is reset(seed=SEED + k)", ge=1
    )
    seed: int = option(0, "the first episode's seed", ge=0)
    out: str = option("results/robustness", "output folder", metavar="DIR")
    env: str | dict[str, Any] | None = option(
        None, "the nominal EnvConfig YAML (in a YAML config: a path, a mapping or null)",
        metavar="YAML",
    )  # fmt: skip
    plots: bool = option(True, "write a heatmap PNG per policy", kind=flag)
    trust_pickle: bool = pickle_option()
    overwrite: bool = overwrite_option()

    _file_kind = "robustness config"
    _cli_only = ("trust_pickle", "overwrite")

    def __post_init__(self) -> None:
        object.__setattr__(self, "task", task_of(self.task).env_id)
        if self.task not in TASK_IDS:
            raise ValueError(
                f"RobustnessConfig.task: {self.task} is goal-conditioned; the robustness grid "
                f"runs the Box tasks ({', '.join(TASK_IDS)})"
            )
        for name in ("policies", "grid"):
            value = getattr(self, name)
            if isinstance(value, str) or not isinstance(value, (list, tuple)):
                raise ValueError(f"RobustnessConfig.{name} must be a list, got {echo(value)}")
            object.__setattr__(self, name, tuple(value))
        specs = []
        for text in self.policies:
            try:
                specs.append(parse_policy_spec(text, self.task).spec)
            except ValueError as exc:
                raise ValueError(f"RobustnessConfig.policies: {exc}") from None
        twice = sorted({s for s in specs if specs.count(s) > 1})
        if twice:
            raise ValueError(f"RobustnessConfig.policies: {twice} given more than once")
        parse_grid(self.grid)
        super().__post_init__()  # every declared setting, in declaration order
        check_seed_range("RobustnessConfig.seed", self.seed, self.episodes)
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise ValueError(f"RobustnessConfig.out must be a folder path, got {echo(self.out)}")
        object.__setattr__(self, "out", os.fspath(self.out))
        check_out_folder(self.out, "RobustnessConfig.out")
        env = env_reference("RobustnessConfig.env", self.env, task_of(self.task).config_class)
        object.__setattr__(self, "env", env)
        for cell in self.cells():  # a factor that takes the car past its limits: refused now
            try:
                self.cell_config(cell)
            except ValueError as exc:
                raise ValueError(f"RobustnessConfig.grid: {exc}") from None

    def env_config(self) -> EnvConfig:
        """The nominal env config, the one every cell changes the car of."""
        return resolve_config(self.env, task_of(self.task).config_class)

    def policy_specs(self) -> list[PolicySpec]:
        chosen = self.policies or default_policies(self.task)
        return [parse_policy_spec(p, self.task) for p in chosen]

    def cells(self) -> list[dict[str, float]]:
        """Every combination of the grid's factors, the first factor slowest."""
        grid = parse_grid(self.grid)
        combos: list[dict[str, float]] = [{}]
        for name, values in grid.items():
            combos = [{**c, name: v} for c in combos for v in values]
        return combos

    def cell_config(self, cell: dict[str, float]) -> EnvConfig:
        """The nominal config with the cell's factors fixed (the other ranges as they are)."""
        nominal = self.env_config()
        return nominal.replace(randomize={name: [f, f] for name, f in cell.items()})


# -- the run -------------------------------------------------------------------------------


def _cell_entry(result: EvalResult) -> dict[str, Any]:
    n = result.episodes
    k = int(result.success.sum())
    lo, hi = stats.wilson_interval(k, n)
    time_ = stats.estimate(result.time[result.success])
    effort = stats.estimate(result.control_effort)
    return {
        "success": {"rate": k / n, "ci": [lo, hi], "n": n},
        "time_to_goal_s": {"mean": time_.value, "ci": [time_.low, time_.high], "n": time_.n},
        "control_effort": {"mean": effort.value, "ci": [effort.low, effort.high], "n": n},
    }


def felt_ratios(config: EnvConfig) -> tuple[float, float]:
    """(mass ratio, inertia ratio) the law feels on the cars ``config`` draws, the worst case.

    The law scales its commands by the nominal force and torque limits, so a limit f times the
    nominal one acts as a car 1/f times as heavy: the ratio is the mass (inertia) factor over
    the force (torque) factor. Of a range, the lightest car it can draw: the analysis predicts
    divergence on light cars only (:func:`~agents.policies.analysis.critical_ratios`).
    """
    r = config.randomize
    return r.mass[0] / r.max_force[1], r.inertia[0] / r.max_torque[1]


def _prediction(policy: Any, config: EnvConfig) -> dict[str, Any]:
    """What the linear analysis of the law's gains says of the cell's cars and delay."""
    mass, inertia = felt_ratios(config)
    a = analyze(
        policy.gains,
        policy.config.car.dt,
        mass_ratio=mass,
        inertia_ratio=inertia,
        delay=config.action_delay,
        warn=False,
    )
    return {
        "stable": a.stable,
        "mass_ratio": mass,
        "inertia_ratio": inertia,
        "delay": config.action_delay,
        "heading_spectral_radius": a.heading_spectral_radius,
        "speed_spectral_radius": a.speed_spectral_radius,
        "damping_ratio": a.damping_ratio,
        "euler_damping_ratio": a.euler_damping_ratio,
    }


def robustness(
    config: RobustnessConfig, *, command: str | None = None, echo_: Any = print
) -> dict[str, Any]:
    """Evaluate every policy in every cell; write the JSON, the Markdown and the heatmaps."""
    say = echo_ or (lambda _: None)
    if config.plots:  # the heatmaps' matplotlib, found before any work
        require(("matplotlib",))
    out = Path(config.out)
    check_out_folder(out, "RobustnessConfig.out")
    check_folder_fresh(out, OUTPUT_FILES, overwrite=config.overwrite, patterns=(HEATMAPS,))
    nominal = config.env_config()
    specs = config.policy_specs()
    # Every model checked (from its manifest, at once), then loaded, and only then is the
    # folder created: a refused policy leaves no empty --out behind.
    for spec in specs:
        spec.check(nominal, trust_pickle=config.trust_pickle)
    labels = unique_labels([s.label for s in specs])
    policies = [s.load(nominal, trust_pickle=config.trust_pickle) for s in specs]
    probe_folder("RobustnessConfig.out", out)
    grid = parse_grid(config.grid)
    cells = config.cells()
    rows: list[dict[str, Any]] = []
    described = []
    for spec, label, policy in zip(specs, labels, policies, strict=True):
        entry: dict[str, Any] = {"label": label, "spec": spec.spec}
        if spec.kind == CONTROLLER:
            g = policy.gains
            inertia, mass = critical_ratios(g, nominal.car.dt, nominal.action_delay)
            entry["gains"] = {"k_v1": g.k_v1, "k_p": g.k_p, "k_v2": g.k_v2}
            # Below these felt ratios the Euler loops diverge (controller.critical_ratios, with
            # the env's delay); a ratio is the mass (inertia) factor over the force (torque) one.
            entry["unstable_below"] = {"inertia": inertia, "mass": mass}
        described.append(entry)
    clock = time.perf_counter()
    with inference_threads():
        for cell in cells:
            cfg = config.cell_config(cell)
            for spec, label, policy in zip(specs, labels, policies, strict=True):
                result = evaluate(policy, config.episodes, config.seed, cfg, task=config.task)
                row: dict[str, Any] = {"policy": label, "spec": spec.spec, **cell}
                row.update(_cell_entry(result))
                if spec.kind == CONTROLLER:
                    row["predicted"] = _prediction(policy, cfg)
                rows.append(row)
            shown = ", ".join(f"{k} × {v:g}" for k, v in cell.items())
            said = "; ".join(
                f"{r['policy']} {100 * r['success']['rate']:.1f} %" for r in rows[-len(specs) :]
            )
            say(f"{shown}: {said}")
    data = {
        "task": config.task,
        "episodes": config.episodes,
        "seed": config.seed,
        "grid": {k: list(v) for k, v in grid.items()},
        "policies": described,
        "cells": rows,
        "env": nominal.to_dict(),
        "seconds": time.perf_counter() - clock,
        "versions": versions(),
    }
    files = [ROBUSTNESS_JSON, ROBUSTNESS_MD, CONFIG_YAML, COMMAND_TXT]
    if config.plots:
        names: list[str] = []
        for entry in described:
            name = heatmap_file(entry["label"])
            while name in names:  # labels that differ only in case or punctuation
                name = name.replace(".png", "_.png")
            entry["heatmap"] = name
            names.append(name)
    if config.overwrite:  # the earlier grid's heatmaps of policies not in this one go with it
        written = [*files, *(entry["heatmap"] for entry in described if "heatmap" in entry)]
        remove_stale(out, OUTPUT_FILES, keep=written, patterns=(HEATMAPS,))
    text = json.dumps(json_safe(data), indent=2, ensure_ascii=False, allow_nan=False)
    write_text(out / ROBUSTNESS_JSON, text + "\n")
    write_text(out / ROBUSTNESS_MD, markdown(data))
    resolved = replace(config, env=nominal.to_dict(), policies=tuple(s.spec for s in specs))
    write_text(out / CONFIG_YAML, resolved.to_yaml())
    write_text(out / COMMAND_TXT, f"{provenance_line()}\n{command or ''}\n")
    if config.plots:
        from agents.evaluation.robustness_plots import heatmap

        for entry in described:
            heatmap(data, entry["label"], out / entry["heatmap"])
            files.append(entry["heatmap"])
    say(f"wrote {', '.join(files)} to {shorten(out)}{os.sep}")
    return data


def heatmap_file(label: str) -> str:
    """``heatmap_<label>.png``, the label made a file name (``PPO (robust)`` → ``ppo_robust``)."""
    slug = re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_") or "policy"
    return f"heatmap_{slug}.png"


def _missing(x: Any) -> bool:
    return x is None or (isinstance(x, float) and not math.isfinite(x))


def _pct(x: Any) -> str:
    return "–" if _missing(x) else f"{100 * x:.1f} %"


def _sec(x: Any) -> str:
    return "–" if _missing(x) else f"{x:.2f} s"


def markdown(data: dict[str, Any]) -> str:
    """``robustness.md``: a row per cell, success and mean time per policy."""
    factors = list(data["grid"])
    labels = [p["label"] for p in data["policies"]]
    by_cell: dict[tuple[float, ...], dict[str, Any]] = {}
    for row in data["cells"]:
        by_cell.setdefault(tuple(row[f] for f in factors), {})[row["policy"]] = row
    lines = [
        f"# Robustness on {data['task']}",
        "",
        f"{data['episodes']:,} episodes per cell and policy (episode k is "
        f"`reset(seed={data['seed']} + k)` in every cell: the same starts and goals, only the "
        "car differs). Factors are of the nominal car; the law multiplies by the nominal m and "
        "I. Success with its Wilson 95 % interval; mean time to goal over the successful "
        "episodes. † marks a cell where the linear analysis predicts the law's Euler loops "
        "diverge (its control effort in parentheses).",
        "",
        "| " + " | ".join([*factors, *labels]) + " |",
        "| " + " | ".join(["--:"] * (len(factors) + len(labels))) + " |",
    ]
    for key, entries in by_cell.items():
        cells = [f"{v:g}×" for v in key]
        for label in labels:
            r = entries[label]
            s, t = r["success"], r["time_to_goal_s"]
            text = f"{_pct(s['rate'])} [{_pct(s['ci'][0])}, {_pct(s['ci'][1])}], {_sec(t['mean'])}"
            if "predicted" in r:
                mark = "" if r["predicted"]["stable"] else " †"
                text += f" (effort {r['control_effort']['mean']:.2f}){mark}"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    laws = [p for p in data["policies"] if "unstable_below" in p]
    if laws:
        lines.append("")
    for p in laws:
        u = p["unstable_below"]
        lines.append(
            f"- {p['label']}: the analysis predicts its heading loop {_below(u['inertia'])} and "
            f"its speed loop {_below(u['mass'])}, a ratio being the car's inertia (mass) factor "
            "over its torque (force) limit's."
        )
    return "\n".join(lines) + "\n"


def _below(ratio: float) -> str:
    if ratio <= 0.0:
        return "stable at every ratio"
    if math.isinf(ratio):
        return "unstable at every ratio"
    return f"diverges below {ratio:.3g}×"


add_arguments, run = command(RobustnessConfig, robustness, config_file=True, with_command=True)


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["robustness", *sys.argv[1:]]))
