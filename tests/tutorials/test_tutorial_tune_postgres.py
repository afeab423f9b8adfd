"""docs/tutorials/tune_postgres.md runs as written (tests/pages.py runs a page)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from pages import DOCS, run_page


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
