"""The README's promises: its snippet runs as written, its commands are the ones CI runs."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_quick_start_snippet_runs_as_written(tmp_path):
    snippet = re.search(r"## Quick start\n\n```python\n(.*?)```", README, re.S).group(1)
    done = subprocess.run(
        [sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "frame.png").stat().st_size > 1000
    assert "'progress':" in done.stdout  # it printed the reward terms of the last step


def test_ci_runs_the_readme_test_command_and_the_main_command_is_compare():
    ci = (ROOT / ".ci" / "run").read_text()
    assert "<!-- test-command -->" in ci and "<!-- test-command -->" in README
    test_cmd = README.split("<!-- test-command -->", 1)[1].split("\n")[2]
    main_cmd = README.split("<!-- main-command -->", 1)[1].split("\n")[2]
    assert test_cmd.endswith("python -m pytest -q -n 2 --dist loadfile")
    assert 'pip install -q -e ".[dev]"' in test_cmd
    assert main_cmd.endswith("simplecar compare") and "torch==2.13.0" in main_cmd
