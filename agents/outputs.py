"""A second run never silently writes over the first's outputs.

Every command that writes to ``--out`` (compare, benchmark, robustness, record, response,
report) asks here, before any work, whether ``--out`` already holds what an earlier run wrote:
the files this command writes (by name, or by a pattern such as ``heatmap_*.png``) in its
output folder, or its output file. If it does, the command refuses with one line naming the
path and the two ways out: ``--overwrite`` to replace it, or ``--out`` another path. A folder
that holds other files only (yours, or another command's) is no earlier run of this one.

The ``overwrite`` field of each command's config is :func:`overwrite_option`; it is a
command-line-only setting (``_cli_only``), so a config file someone sent can never switch it
on, and a run's written ``config.yaml`` never carries it into the next. With it, the run
replaces the earlier one: :func:`remove_stale` removes the earlier run's files this run does
not write again (a ``compare.gif`` that a ``--no-gif`` run would leave beside new results).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from agents.options import option
from simplecar_env.configfile import shorten
from simplecar_env.validate import flag

__all__ = [
    "check_file_fresh",
    "check_folder_fresh",
    "earlier_outputs",
    "overwrite_option",
    "remove_stale",
]

SHOWN = 3  # names a refusal lists before "…"


def overwrite_option() -> Any:
    """The ``overwrite`` field (``--overwrite``) of a command that writes to ``--out``."""
    return option(
        False,
        "replace the outputs an earlier run left at --out (without it, such an --out is "
        "refused before any work)",
        kind=flag,
    )


def earlier_outputs(
    folder: str | os.PathLike[str], names: Iterable[str], patterns: Iterable[str] = ()
) -> list[str]:
    """The files of ``names`` (and matching ``patterns``) that ``folder`` holds, sorted; none
    if ``folder`` is no folder."""
    folder = Path(folder)
    try:
        if not folder.is_dir():
            return []
        found = {name for name in names if (folder / name).exists() or (folder / name).is_symlink()}
        for pattern in patterns:
            found.update(p.name for p in folder.glob(pattern) if p.is_file() or p.is_symlink())
    except OSError:  # unreadable: check_output_path names what is wrong with it
        return []
    return sorted(found)


def _listed(names: list[str]) -> str:
    shown = ", ".join(names[:SHOWN])
    return shown + (f" and {len(names) - SHOWN} more" if len(names) > SHOWN else "")


def check_folder_fresh(
    folder: str | os.PathLike[str],
    names: Iterable[str],
    *,
    overwrite: bool,
    patterns: Iterable[str] = (),
) -> None:
    """Refuse an output ``folder`` that holds an earlier run's files, unless ``overwrite``.

    ``names`` and ``patterns``: every file a run of the command may write into ``folder``
    (all of them, not only this run's, so that a figure the last run drew and this one does
    not is never left beside results it does not belong to).
    """
    if overwrite:
        return
    found = earlier_outputs(folder, names, patterns)
    if found:
        raise ValueError(
            f"{shorten(folder)}{os.sep} already holds an earlier run's output "
            f"({_listed(found)}): pass --overwrite to replace it, or --out another folder"
        )


def check_file_fresh(path: str | os.PathLike[str], *, overwrite: bool) -> None:
    """Refuse an output file ``path`` that exists, unless ``overwrite``."""
    path = Path(path)
    if overwrite:
        return
    try:
        exists = path.is_file() or path.is_symlink()
    except OSError:
        return
    if exists:
        raise ValueError(
            f"{shorten(path)} already exists (an earlier run's output): pass --overwrite to "
            "replace it, or --out another file"
        )


def remove_stale(
    folder: str | os.PathLike[str],
    names: Iterable[str],
    keep: Iterable[str],
    patterns: Iterable[str] = (),
) -> list[str]:
    """Remove the files of ``names`` (and ``patterns``) in ``folder`` that are not in
    ``keep`` (what this run writes): an earlier run's outputs that would otherwise stay
    beside the new ones as if they were of this run. Returns the names removed."""
    folder = Path(folder)
    kept = set(keep)
    removed = []
    for name in earlier_outputs(folder, names, patterns):
        path = folder / name
        if name not in kept and not (path.is_dir() and not path.is_symlink()):  # files only
            path.unlink(missing_ok=True)
            removed.append(name)
    return removed
