"""Atomic file writes: a file appears complete, or not at all, even if the process is killed.

Everything the tools write (run folders, summaries, figures, videos) goes through here. The
temporary file is created exclusively (``O_CREAT | O_EXCL``, by :func:`tempfile.mkstemp`)
under an unpredictable name in the target's folder, so a link planted in a shared output
folder is never followed and never overwritten; ``os.replace`` then swaps it into place,
which replaces a link at the target itself rather than writing through it.
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

TMP_SUFFIX = ".tmp"

# mkstemp creates 0600 files; an output should get the mode a plain open() would give it.
# The umask can only be read by setting it, so it is read once, at import.
_UMASK = os.umask(0o022)
os.umask(_UMASK)
_FILE_MODE = 0o666 & ~_UMASK


def _sync_folder(folder: Path) -> None:
    """fsync the folder, so the rename itself survives a power cut (POSIX; a no-op elsewhere)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder
    finally:
        os.close(fd)


def _mkstemp(path: Path, suffix: str) -> tuple[int, Path]:
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.fchmod(fd, _FILE_MODE)
    return fd, Path(name)


__all__ = ["TMP_SUFFIX", "atomic_open", "atomic_path", "write_text"]


@contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """A fresh temporary path beside ``path``; it becomes ``path`` if the block succeeds.

    For writers that need a file name rather than a handle (ffmpeg picks its container from
    the name, so ``suffix`` keeps the real one after :data:`TMP_SUFFIX`). The file exists,
    empty and owned by us, when the block starts; on any error it is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _mkstemp(path, TMP_SUFFIX + suffix)
    os.close(fd)
    try:
        yield tmp
        with tmp.open("rb") as fh:  # what the writer wrote reaches the disk before the swap
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _sync_folder(path.parent)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def atomic_open(path: str | os.PathLike[str]) -> Iterator[io.BufferedWriter]:
    """Open ``path`` for binary writing; it appears, complete, only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _mkstemp(path, TMP_SUFFIX)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _sync_folder(path.parent)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path) as fh:
        fh.write(text.encode())
