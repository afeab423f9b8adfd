"""The documentation's runnable pages run as written: the tutorials and the model page.

Each page's ```python and ```bash blocks run in document order in one fresh folder, each
bash block in ``bash -euo pipefail`` and each run of consecutive python blocks as one script
in a fresh interpreter (so a page's state cannot leak into the suite, nor the suite's into
the page). ```console and ```text blocks are illustrations and do not run. The page's own
asserts are its checks; a failing block fails the test with its output. make_your_own_task.md
is run by tests/env/test_register.py, which also checks what the task it builds does.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
BLOCK = re.compile(r"^```(python|bash)\n(.*?)^```", re.S | re.M)


def blocks(page: Path) -> list[tuple[str, str]]:
    """The page's runnable blocks, consecutive python blocks joined into one."""
    out: list[tuple[str, str]] = []
    for lang, code in BLOCK.findall(page.read_text()):
        if out and lang == "python" and out[-1][0] == "python":
            out[-1] = ("python", out[-1][1] + "\n" + code)
        else:
            out.append((lang, code))
    return out


def run_page(page: Path, folder: Path, timeout: float = 600) -> str:
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", MPLBACKEND="Agg")
    # The venv's scripts first, so `simplecar` is this interpreter's.
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    log = []
    for lang, code in blocks(page):
        argv = (
            [sys.executable, "-c", code]
            if lang == "python"
            else ["bash", "-euo", "pipefail", "-c", code]
        )
        done = subprocess.run(
            argv, cwd=folder, env=env, capture_output=True, text=True, timeout=timeout
        )
        log.append(f"--- {lang} block ---\n{code}\n--- output ---\n{done.stdout}{done.stderr}")
        assert done.returncode == 0, f"{page.name}: a {lang} block failed:\n" + "\n".join(log)
    return "\n".join(log)


def test_pages_have_runnable_blocks():
    for name in ("model.md", "quickstart.md", "tutorials/law_vs_ppo.md", "tutorials/video.md",
                 "tutorials/sac_her.md", "tutorials/tune_postgres.md"):  # fmt: skip
        assert blocks(DOCS / name), f"docs/{name} has no runnable block"


def test_the_model_page_computes_its_examples(tmp_path):
    log = run_page(DOCS / "model.md", tmp_path)
    assert log.count("--- python block ---") == 1  # both examples, one script


@pytest.mark.slow
def test_quick_start(tmp_path):
    log = run_page(DOCS / "quickstart.md", tmp_path)
    assert "controller:tuned True" in log and "ppo True" in log and "(64, 8)" in log
    assert "goal_radius must be > 0" in log


@pytest.mark.slow
def test_law_vs_ppo(tmp_path):
    log = run_page(DOCS / "tutorials" / "law_vs_ppo.md", tmp_path)
    assert (tmp_path / "law-vs-ppo" / "summary.json").is_file()
    assert (tmp_path / "law-vs-ppo" / "trajectories.png").is_file()
    assert "PPO is faster on" in log


@pytest.mark.slow
def test_video(tmp_path):
    run_page(DOCS / "tutorials" / "video.md", tmp_path)
    for name in ("tour.mp4", "side_by_side.gif"):
        assert (tmp_path / name).stat().st_size > 1000, name
    assert list((tmp_path / "videos").glob("*.mp4"))


@pytest.mark.slow
def test_sac_her(tmp_path):
    log = run_page(DOCS / "tutorials" / "sac_her.md", tmp_path)
    assert (tmp_path / "runs" / "sac-her-demo").is_dir()
    shipped = re.search(r"^ +sac: ([\d.]+)%", log, re.M)
    assert shipped and float(shipped.group(1)) >= 99.0, log[-2000:]


@pytest.mark.slow
def test_tune_on_postgresql(tmp_path):
    page = DOCS / "tutorials" / "tune_postgres.md"
    try:
        log = run_page(page, tmp_path)
    finally:  # a failed block must not leave the server running
        where = tmp_path / "pgdir.txt"
        data = Path(where.read_text().strip()) / "data" if where.exists() else tmp_path
        if (data / "postmaster.pid").exists():
            as_pg = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
            subprocess.run([*as_pg, "pg_ctl", "-D", str(data), "-m", "immediate", "stop"],
                           capture_output=True, check=False)  # fmt: skip
    assert "finished trials; best" in log
    assert (tmp_path / "studies" / "arrive-law" / "best.yaml").is_file()
