"""Atomic file writes: a file appears complete, or not at all, even if the process is killed.

Everything the tools write (run folders, summaries, figures, videos) goes through here.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

TMP_SUFFIX = ".tmp"


@contextmanager
def atomic_open(path: str | os.PathLike[str]) -> Iterator[io.BufferedWriter]:
    """Open ``path`` for binary writing; it appears, complete, only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}{TMP_SUFFIX}")
    try:
        with tmp.open("wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    with atomic_open(path) as fh:
        fh.write(text.encode())


__all__ = ["TMP_SUFFIX", "atomic_open", "write_text"]
