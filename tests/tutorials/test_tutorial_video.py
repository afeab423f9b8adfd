"""docs/tutorials/video.md runs as written (tests/pages.py runs a page)."""

from __future__ import annotations

import pytest
from pages import DOCS, run_page


@pytest.mark.slow
def test_video(tmp_path):
    run_page(DOCS / "tutorials" / "video.md", tmp_path)
    for name in ("tour.mp4", "side_by_side.gif"):
        assert (tmp_path / name).stat().st_size > 1000, name
    assert list((tmp_path / "videos").glob("*.mp4"))
