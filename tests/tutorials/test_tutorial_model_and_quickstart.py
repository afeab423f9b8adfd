"""docs/model.md and docs/quickstart.md run as written (tests/pages.py runs a page)."""

from __future__ import annotations

import pytest
from pages import DOCS, blocks, run_page


def test_pages_have_runnable_blocks():
    for name in ("model.md", "quickstart.md", "tutorials/law_vs_ppo.md", "tutorials/video.md",
                 "tutorials/sac_her.md", "tutorials/tune_postgres.md"):  # fmt: skip
        assert blocks(DOCS / name), f"docs/{name} has no runnable block"


@pytest.mark.slow
def test_the_model_page_computes_its_examples(tmp_path):
    log = run_page(DOCS / "model.md", tmp_path)
    assert log.count("--- python block ---") == 1  # both examples, one script


@pytest.mark.slow
def test_quick_start(tmp_path):
    log = run_page(DOCS / "quickstart.md", tmp_path)
    assert "controller:tuned True" in log and "ppo True" in log and "(64, 8)" in log
    assert "goal_radius must be > 0" in log
