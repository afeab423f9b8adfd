"""docs/tutorials/sac_her.md runs as written (tests/pages.py runs a page)."""

from __future__ import annotations

import re

import pytest
from pages import DOCS, run_page


@pytest.mark.slow
def test_sac_her(tmp_path):
    log = run_page(DOCS / "tutorials" / "sac_her.md", tmp_path)
    assert (tmp_path / "runs" / "sac-her-demo").is_dir()
    shipped = re.search(r"^ +sac: ([\d.]+)%", log, re.M)
    assert shipped and float(shipped.group(1)) >= 99.0, log[-2000:]
