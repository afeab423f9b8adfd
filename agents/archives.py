"""The one place that says how a zip this project reads as data is opened.

:func:`open_zip` and :func:`open_npz` serve the model archives of
:mod:`agents.sb3.model_io`, the torch archives inside them, replay buffers
(:mod:`agents.sb3.buffer_io`) and normalisation statistics (:mod:`agents.sb3.stats_io`).
Before anything is unpacked: the central directory its end record declares and the entries
zipfile then finds are held to what such a file holds, every entry must be stored or
deflated, an ``.npz``'s ``.npy`` headers are read and what they declare is held to a cap;
then every read is bounded by the size its header gives. Pure zipfile and numpy: nothing of
torch or SB3, so any layer may use it.
"""

from __future__ import annotations

import math
import os
import zipfile
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from simplecar_env.validate import echo

__all__ = [
    "ENTRY_MARGIN",
    "ZIP_METHODS",
    "BoundedNpz",
    "checked_entries",
    "npz_headers",
    "open_npz",
    "open_zip",
    "read_entry",
    "read_npz_array",
]

ENTRY_MARGIN = 8  # entries an .npz may hold beyond the keys expected, to be named as extra
Headers = dict[str, tuple[zipfile.ZipInfo, np.dtype, tuple[int, ...]]]  # name: entry, dtype, shape

# Python's zipfile inflates these in bounded steps; bzip2 and LZMA it inflates a whole read
# at once, however far, and neither numpy, SB3 nor torch writes them.
ZIP_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
# A central directory record is 46 bytes, its name and extra fields (zip64's sizes: 28): the
# files read here name their entries in well under this.
MAX_RECORD_BYTES = 1024


def _declared_directory(fh: IO[bytes]) -> tuple[int, int] | None:
    """The entry count and byte size of the central directory that ``fh``'s end record
    declares, as zipfile reads that record (zip64 included); ``None`` without one (zipfile
    then refuses the file itself).

    zipfile parses the whole directory as it opens a file, some 400 bytes of objects per
    record, and ignores the declared count: the size is what bounds that.
    """
    end_record = getattr(zipfile, "_EndRecData", None)  # zipfile's own reader
    if end_record is None:  # a Python without it: the entries are still counted after
        return None
    record = end_record(fh)
    if not record:
        return None
    entries, size = getattr(zipfile, "_ECD_ENTRIES_TOTAL", 4), getattr(zipfile, "_ECD_SIZE", 5)
    return int(record[entries]), int(record[size])


def checked_entries(
    archive: zipfile.ZipFile,
    max_entries: int,
    refuse: Callable[[str], ValueError],
    *,
    entry: str = "entry",
    entries: str = "entries",
    kind: str = "such a file",
) -> list[zipfile.ZipInfo]:
    """``archive``'s entries, refused with ``refuse(why)`` if there are more than
    ``max_entries`` or one is neither stored nor deflated (:data:`ZIP_METHODS`).

    ``entry`` and ``entries`` name an entry and several in the messages ("record" in a torch
    archive), ``kind`` the file ("a model of this project").
    """
    infos = archive.infolist()
    if len(infos) > max_entries:
        raise refuse(f"{len(infos):,} {entries}, more than the {max_entries:,} {kind} may hold")
    for info in infos:
        if info.compress_type not in ZIP_METHODS:
            raise refuse(f"{entry} {echo(info.filename)} is neither stored nor deflated")
    return infos


@contextmanager
def open_zip(
    source: str | os.PathLike[str] | IO[bytes],
    max_entries: int,
    refuse: Callable[[str], ValueError],
    *,
    entry: str = "entry",
    entries: str = "entries",
    kind: str = "such a file",
    broken: Callable[[Exception], ValueError] | None = None,
) -> Iterator[zipfile.ZipFile]:
    """The zip ``source`` (a path or an open binary file), its directory bounded.

    Before zipfile parses the central directory, its declared size is held to
    ``max_entries`` records of :data:`MAX_RECORD_BYTES`; then the entries are counted and
    their methods checked (:func:`checked_entries`). Those refusals are ``refuse(why)``.
    An error opening or parsing the file (not a zip, a damaged one, an unreadable file) is
    ``broken(exc)``, or raised as it is without ``broken``.
    """
    with ExitStack() as stack:
        try:
            if isinstance(source, (str, os.PathLike)):
                fh: IO[bytes] = stack.enter_context(open(source, "rb"))
            else:
                fh = source
            declared = _declared_directory(fh)
            over = declared is not None and (
                declared[0] > max_entries or declared[1] > max_entries * MAX_RECORD_BYTES
            )
            archive = None if over else stack.enter_context(zipfile.ZipFile(fh))
        except Exception as exc:  # an unreadable file, not a zip, a damaged one
            if broken is None:
                raise
            raise broken(exc) from None
        if archive is None and declared is not None:
            count, size = declared
            raise refuse(
                f"its central directory declares {count:,} {entries} in {size:,} bytes, "
                f"more than the {max_entries:,} {kind} may hold"
            )
        assert archive is not None
        checked_entries(archive, max_entries, refuse, entry=entry, entries=entries, kind=kind)
        yield archive


def read_entry(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> bytes:
    """Entry ``info``, inflating no more than the size its header gives.

    ``archive.read`` inflates a read of the whole entry in one step, and only then cuts it to
    that size: an entry whose header claims a few bytes could still unpack to gigabytes.
    A bounded ``read(n)`` inflates at most about ``n`` bytes.
    """
    with archive.open(info) as fh:
        return fh.read(info.file_size)


def npz_headers(archive: zipfile.ZipFile, corrupt: Callable[[str], ValueError]) -> Headers:
    """Each array of the ``.npz`` ``archive`` (opened by :func:`open_zip`, which counted its
    entries and checked their methods) by name: its entry, dtype and shape.

    Only the ``.npy`` headers are read, the first bytes of each entry, so this inflates a few
    KB whatever the arrays declare. ``corrupt(why)`` is raised for an entry that is not an
    array (or is one twice), an object array (a pickle), or data of another size than the
    header declares.
    """
    headers: Headers = {}
    for info in archive.infolist():
        name = info.filename
        key = name.removesuffix(".npy")
        if key == name or key in headers:
            raise corrupt(f"entry {echo(name)} is not an array of its own")
        if info.compress_type not in ZIP_METHODS:  # open_zip refuses these first
            raise corrupt(f"{echo(key)} is neither stored nor deflated")
        try:
            with archive.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                else:  # 3.0 is for non-Latin-1 field names, which no buffer has
                    raise ValueError(f"npy format {version}")
                offset = fh.tell()
        except Exception as exc:  # zip, encryption and header refusals alike
            raise corrupt(f"{echo(key)}: {type(exc).__name__}: {echo(exc)}") from None
        if dtype.hasobject:
            raise corrupt(f"{echo(key)} is an object array, which only pickle can read")
        nbytes = math.prod(shape) * dtype.itemsize
        if info.file_size - offset != nbytes:
            raise corrupt(
                f"{echo(key)} holds {info.file_size - offset:,} bytes of data, its header "
                f"declares {nbytes:,}"
            )
        headers[key] = (info, dtype, shape)
    return headers


def read_npz_array(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """The array of entry ``info`` (checked by :func:`npz_headers`), without pickle."""
    with archive.open(info) as fh:  # numpy reads a non-file in bounded chunks
        return np.lib.format.read_array(fh, allow_pickle=False)


@dataclass(frozen=True)
class BoundedNpz:
    """An ``.npz`` opened by :func:`open_npz`: its entries counted, its headers read and
    what they declare capped; no array read yet."""

    archive: zipfile.ZipFile
    headers: Headers  # each array's entry, dtype and shape, by name
    corrupt: Callable[[str], ValueError]

    def read(self, key: str) -> np.ndarray:
        """The array ``key``, without pickle; ``corrupt`` if it does not inflate cleanly."""
        try:
            return read_npz_array(self.archive, self.headers[key][0])
        except Exception as exc:  # zlib, CRC, truncation
            raise self.corrupt(echo(exc)) from None


@contextmanager
def open_npz(
    path: Path,
    corrupt: Callable[[str], ValueError],
    *,
    max_entries: int,
    max_bytes: int,
    what: str,
    kind: str,
) -> Iterator[BoundedNpz]:
    """The ``.npz`` at ``path``, read as far as its headers: open, count, headers, cap.

    At most ``max_entries`` entries (:func:`open_zip`), each an array whose ``.npy`` header
    matches its entry's size (:func:`npz_headers`), declaring at most ``max_bytes`` in all
    (a small compressed file may declare gigabytes). Refusals are ``corrupt(why)``; the cap's
    is "``what`` is too large". ``kind`` names the file in the count's refusal.
    """

    def broken(exc: Exception) -> ValueError:
        return corrupt(echo(exc))

    with open_zip(path, max_entries, corrupt, kind=kind, broken=broken) as archive:
        headers = npz_headers(archive, corrupt)
        unpacked = sum(info.file_size for info, _, _ in headers.values())
        if unpacked > max_bytes:
            raise ValueError(f"{what} is too large: {path} ({unpacked:,} bytes unpacked)")
        yield BoundedNpz(archive, headers, corrupt)
