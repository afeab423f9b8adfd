"""The results pages are the tools' own outputs: ``simplecar benchmark`` and ``simplecar
compare`` run again today write the pages' files to the byte, the seeds page is what
``simplecar report`` makes of its stored runs, and the README's results table is the
benchmark's table."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = RESULTS / "benchmark" / "benchmark.md"


def table(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("| ")]


def simplecar(tmp_path: Path, *argv: str) -> Path:
    """Run ``simplecar argv --out OUT`` in a fresh folder; the OUT it wrote."""
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", MPLBACKEND="Agg")
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "agents.cli", *argv, "--out", str(out)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return out


@pytest.mark.slow
def test_the_benchmark_page_is_what_simplecar_benchmark_writes(tmp_path):
    written = (simplecar(tmp_path, "benchmark") / "benchmark.md").read_text()
    assert written == PAGE.read_text(), (
        "docs/results/benchmark/benchmark.md is stale: rerun "
        "`simplecar benchmark --out docs/results/benchmark --overwrite` and keep benchmark.md"
    )


@pytest.mark.slow
def test_the_compare_page_is_what_the_main_command_writes(tmp_path):
    page = RESULTS / "compare"
    command = (page / "command.txt").read_text().split()
    assert command[:2] == ["simplecar", "compare"] and command[-2] == "--out"
    out = simplecar(tmp_path, *command[1:-2], "--no-gif")  # the same numbers, no GIF to draw
    assert (out / "summary.md").read_text() == (page / "summary.md").read_text(), (
        "docs/results/compare/summary.md is stale: rerun the command in its command.txt"
    )


def test_the_seeds_page_is_the_reports_own_rendering_of_its_runs():
    import json

    import numpy as np

    from agents.experiments.report import _markdown, performance_profile

    data = json.loads((ROOT / "docs" / "seeds_report.json").read_text())
    assert _markdown(data) == (RESULTS / "seeds" / "report.md").read_text()
    runs = min(len(t["runs_table"]) for t in data["tasks"].values())
    scores = np.stack(
        [[r["score"] for r in t["runs_table"][:runs]] for t in data["tasks"].values()], axis=1
    )
    assert data["performance_profile"] == performance_profile(scores)
    assert data["performance_profile"]["tau"][-1] > scores.max()  # the profile holds every run


def test_the_readme_results_table_is_the_benchmark_table():
    readme = "\n".join(table((ROOT / "README.md").read_text()))
    page = "\n".join(table(PAGE.read_text()))
    assert page.startswith("| task | policy |") and page in readme


def test_the_held_out_page_is_the_benchmarks_rendering_and_the_planner_meets_its_bar():
    """docs/results/held_out: ``simplecar benchmark --seed 500000`` (seeds no tool uses),
    stored; its page is the benchmark's rendering of its json. There the planner reaches at
    least 99 % of the goals on every task, at least the law's share on Obstacles, and is no
    slower than the tuned law (the issue's bar for a reference)."""
    import json

    from agents.evaluation.benchmark import markdown

    folder = RESULTS / "held_out"
    data = json.loads((folder / "benchmark.json").read_text())
    assert (folder / "benchmark.md").read_text() == markdown(data)
    assert data["config"]["seed"] == 500_000 and data["config"]["episodes"] == 1000
    for task, summary in data["tasks"].items():
        policies = summary["policies"]
        planner = next(spec for spec in policies if spec.startswith("mpc"))
        law = policies["controller:tuned"]["success"]["rate"]
        assert policies[planner]["success"]["rate"] >= max(0.99, law), task
        assert data["time_ratio"][task][planner] <= 1.0, task
