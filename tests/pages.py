"""Runs a documentation page as written (tests/tutorials/ holds a test file per page, so the
test command's two workers share them: --dist loadfile gives a worker a file).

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


def run_page(page: Path, folder: Path, timeout: float = 600, **env_vars: str) -> str:
    """Run ``page``'s blocks in ``folder`` (``env_vars`` added to the environment); the log."""
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", MPLBACKEND="Agg", **env_vars)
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
