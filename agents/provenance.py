"""Where a result came from: library versions, the time, the folder and the command line.

``summary.json`` (compare) and ``command.txt`` (train, compare) both record it from here.
"""

from __future__ import annotations

import os
import platform
from datetime import datetime, timezone
from importlib import metadata

__all__ = ["DISTRIBUTIONS", "provenance_line", "versions"]

# The distributions whose versions decide a result.
DISTRIBUTIONS = ("simplecar", "gymnasium", "stable-baselines3", "torch", "numpy")


def versions() -> dict[str, str | None]:
    """``{"python": …, dist: version or None}`` for :data:`DISTRIBUTIONS`."""
    found: dict[str, str | None] = {"python": platform.python_version()}
    for dist in DISTRIBUTIONS:
        try:
            found[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            found[dist] = None
    return found


def provenance_line() -> str:
    """``# <UTC time>, in <cwd>: simplecar 0.1.0, …, python 3.11.7`` (a comment line)."""
    found = versions()
    python = found.pop("python")
    parts = [f"{dist} {v}" for dist, v in found.items() if v is not None]
    parts.append(f"python {python}")
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    return f"# {when}, in {os.getcwd()}: {', '.join(parts)}"
