"""docs/tutorials/tune_postgres.md runs as written (tests/pages.py runs a page)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
from pathlib import Path

import pytest
from pages import DOCS, run_page


@pytest.mark.slow
def test_tune_on_postgresql(tmp_path):
    if not all(shutil.which(b) for b in ("initdb", "pg_ctl", "postgres")):
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl, postgres) are not on PATH")
    with socket.socket() as s:  # a free port, as the page's PGPORT lets a reader choose
        s.bind(("127.0.0.1", 0))
        port = str(s.getsockname()[1])
    page = DOCS / "tutorials" / "tune_postgres.md"
    try:
        log = run_page(page, tmp_path, PGPORT=port)
        # The page's last block stopped the server and removed its folder.
        assert not Path((tmp_path / "pgdir.txt").read_text().strip()).exists()
    finally:  # a failed block must not leave the server running, nor its folder behind
        where = tmp_path / "pgdir.txt"
        folder = Path(where.read_text().strip()) if where.exists() else None
        if folder is not None and (folder / "data" / "postmaster.pid").exists():
            as_pg = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
            subprocess.run([*as_pg, "pg_ctl", "-D", str(folder / "data"), "-m", "immediate",
                            "stop"], capture_output=True, check=False)  # fmt: skip
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
    assert "finished trials; best" in log
    assert (tmp_path / "studies" / "arrive-law" / "best.yaml").is_file()
