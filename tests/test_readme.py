"""The README's promises: its snippet runs as written, its commands are the ones CI runs,
it stays short, and every link in it leads to a file of the repository."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def command(marker: str) -> str:
    """The line inside the ```bash block right after ``<!-- marker -->`` (as .ci/run reads it)."""
    return README.split(f"<!-- {marker} -->", 1)[1].split("\n")[2]


@pytest.mark.slow
def test_quick_start_snippet_runs_as_written(tmp_path):
    snippet = re.search(r"## Quick start\n\n```python\n(.*?)```", README, re.S).group(1)
    done = subprocess.run(
        [sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    assert [line.split(": ")[0] for line in lines] == ["controller:tuned", "ppo"], lines
    assert all("reached the goal: True" in line for line in lines), lines


def test_ci_runs_the_readme_test_command_and_the_main_command_is_compare():
    ci = (ROOT / ".ci" / "run").read_text()
    assert "<!-- test-command -->" in ci and "<!-- test-command -->" in README
    test_cmd, main_cmd = command("test-command"), command("main-command")
    assert test_cmd.endswith("python -m pytest -q -n 2 --dist loadfile")
    assert 'pip install -q -e ".[dev]"' in test_cmd
    assert main_cmd.endswith("simplecar compare") and "torch==2.13.0" in main_cmd


def test_the_docs_command_builds_the_site_with_warnings_as_errors():
    docs_cmd = command("docs-command")
    assert 'pip install -q -e ".[docs]"' in docs_cmd and "torch==2.13.0" in docs_cmd
    assert docs_cmd.endswith("python -m sphinx -W --keep-going -q -b html docs docs/_build/html")


def test_the_readme_is_short_and_its_links_lead_somewhere():
    assert len(README.splitlines()) <= 200
    assert README.index("## Quick start") < README.index("## Results")  # code before numbers
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert links
    for link in links:
        if not link.startswith(("http://", "https://")):
            assert (ROOT / link).exists(), f"README links to {link}, which is not in the repo"
    anchors = re.findall(r"\]\(#([^)]+)\)", README)
    headings = {re.sub(r"[^a-z0-9 -]", "", h.lower()).replace(" ", "-")
                for h in re.findall(r"^#+ (.+)$", README, re.M)}  # fmt: skip
    assert set(anchors) <= headings, set(anchors) - headings
    for text in ("shared/seed", "the note", "the brief", "the issue"):
        assert text not in README, text


def test_no_page_refers_to_what_a_user_cannot_read():
    """The docs, the shipped configs and the env docstrings speak to a user: no development
    notes ("the brief", "the issue"), no files outside the repository (shared/seed)."""
    import simplecar_env  # noqa: F401  (registers the tasks)
    from simplecar_env.tasks import ALL_TASKS, task_of

    texts = {p: p.read_text() for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts}
    texts.update({p: p.read_text() for p in (ROOT / "agents" / "data").rglob("*.y*ml")})
    texts.update({env_id: task_of(env_id).spec for env_id in ALL_TASKS})
    texts[ROOT / "README.md"] = README
    for where, text in texts.items():
        low = text.lower()
        for phrase in ("shared/seed", "the brief", "the issue", "the note", "this session"):
            assert phrase not in low, f"{where}: {phrase!r}"
