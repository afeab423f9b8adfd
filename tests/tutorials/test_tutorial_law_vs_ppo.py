"""docs/tutorials/law_vs_ppo.md runs as written (tests/pages.py runs a page)."""

from __future__ import annotations

import pytest
from pages import DOCS, run_page


@pytest.mark.slow
def test_law_vs_ppo(tmp_path):
    log = run_page(DOCS / "tutorials" / "law_vs_ppo.md", tmp_path)
    assert (tmp_path / "law-vs-ppo" / "summary.json").is_file()
    assert (tmp_path / "law-vs-ppo" / "trajectories.png").is_file()
    assert "PPO is faster on" in log
