"""The results pages are the tools' own outputs: ``simplecar benchmark`` run again today
writes the benchmark page's file to the byte, and the README's results table is its table."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "results" / "benchmark" / "benchmark.md"


def table(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("| ")]


@pytest.mark.slow
def test_the_benchmark_page_is_what_simplecar_benchmark_writes(tmp_path):
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", MPLBACKEND="Agg")
    done = subprocess.run(
        [sys.executable, "-m", "agents.cli", "benchmark", "--out", str(tmp_path / "bm")],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    written = (tmp_path / "bm" / "benchmark.md").read_text()
    assert written == PAGE.read_text(), (
        "docs/results/benchmark/benchmark.md is stale: rerun "
        "`simplecar benchmark --out docs/results/benchmark --overwrite` and keep benchmark.md"
    )


def test_the_readme_results_table_is_the_benchmark_table():
    readme = "\n".join(table((ROOT / "README.md").read_text()))
    page = "\n".join(table(PAGE.read_text()))
    assert page.startswith("| task | policy |") and page in readme
