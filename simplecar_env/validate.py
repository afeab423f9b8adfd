"""One home for checking config fields: numbers, ints, flags and choices.

Every declared setting (:mod:`simplecar_env.settings`) is checked with one of these, so a field
is refused the same way everywhere, with a message that names it:

- numbers are Python or numpy numbers alike (``np.float32(30.0)`` is ``30.0``); bools are
  refused (``True`` is an ``int`` to Python, never a mass), and so are NaN and infinity;
- the checked value comes back as a plain Python ``float`` / ``int``, so configs serialise to
  YAML and compare equal whatever type they were built from;
- ``invertible=True`` also refuses values whose reciprocal overflows (subnormal masses and
  inertias: 1 / 5e-324 is inf);
- a value echoed in a message is cut to :data:`MAX_ECHO` characters, so a huge or
  self-referencing input cannot blow up the error itself.
"""

from __future__ import annotations

import math
import numbers
import reprlib
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["MAX_ECHO", "choice", "echo", "flag", "integer", "number"]

MAX_ECHO = 200  # characters of an offending value shown in an error message


def _bounded_repr(limit: int) -> reprlib.Repr:
    # reprlib abbreviates while it builds, so a list of 10,000 copies of a 900 KB string
    # (a YAML alias trick) is never turned into gigabytes of text first.
    r = reprlib.Repr()
    r.maxstring = r.maxother = r.maxlong = limit
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = r.maxfrozenset = r.maxdeque = 12
    r.maxarray = 12
    r.maxlevel = 4
    return r


def echo(value: Any, limit: int = MAX_ECHO) -> str:
    """A ``repr`` of ``value`` of at most about ``limit`` characters, built in bounded memory.

    Plain numbers and short strings come out exactly as ``repr`` gives them; anything long
    is abbreviated (with ``...``) and then cut, noting how long the cut text was.
    """
    try:
        if isinstance(value, str) and len(value) > limit:
            return f"{repr(value[:limit])[:limit]}… ({len(value):,} characters)"
        if isinstance(value, (int, float, bool, type(None))) and not (
            isinstance(value, int) and value.bit_length() > 4 * limit
        ):
            text = repr(value)
        else:
            text = _bounded_repr(limit).repr(value)
    except Exception:  # a repr that raises must not hide the real error
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    return f"{text[:limit]}… ({len(text):,} characters)"


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def number(
    label: str,
    value: Any,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    invertible: bool = False,
) -> float:
    """``value`` as a finite Python float within the bounds; ``ValueError`` naming ``label``."""
    if isinstance(value, str):
        # PyYAML follows YAML 1.1, which reads 3e-4 (no dot) as a string.
        raise ValueError(
            f"{label} must be a number, got the string {echo(value)} "
            "(in YAML write 3.0e-4, not 3e-4)"
        )
    if not _is_number(value):
        raise ValueError(f"{label} must be a number, got {echo(value)}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range (10**400)
        x = math.inf
    if not math.isfinite(x):
        raise ValueError(f"{label} must be finite, got {echo(value)}")
    _bounds(label, x, gt, ge, lt, le)
    if invertible and (x == 0.0 or abs(x) < sys.float_info.min):
        raise ValueError(
            f"{label} must be at least {sys.float_info.min:g} in size (its reciprocal "
            f"overflows), got {echo(value)}"
        )
    return x


def integer(label: str, value: Any, *, ge: int | None = None, le: int | None = None) -> int:
    """``value`` as a Python int within ``[ge, le]``; floats, even whole ones, are refused."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{label} must be an int, got {echo(value)}")
    n = int(value)
    _bounds(label, n, None, ge, None, le)
    return n


def flag(label: str, value: Any) -> bool:
    """``value`` if it is a bool (numpy's included); ``"yes"``, 1 and None are refused."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{label} must be true or false, got {echo(value)}")


def choice(label: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{label} must be one of {list(choices)}, got {echo(value)}")
    return value


def _bounds(
    label: str,
    x: float,
    gt: float | None,
    ge: float | None,
    lt: float | None,
    le: float | None,
) -> None:
    ok = (
        (gt is None or x > gt)
        and (ge is None or x >= ge)
        and (lt is None or x < lt)
        and (le is None or x <= le)
    )
    if ok:
        return
    f = _plain
    lower = (f"({f(gt)}", f"> {f(gt)}") if gt is not None else None
    lower = lower or ((f"[{f(ge)}", f">= {f(ge)}") if ge is not None else None)
    upper = (f"{f(lt)})", f"< {f(lt)}") if lt is not None else None
    upper = upper or ((f"{f(le)}]", f"<= {f(le)}") if le is not None else None)
    if lower and upper:
        wanted = f"in {lower[0]}, {upper[0]}"
    else:
        wanted = (lower or upper)[1]  # type: ignore[index]
    raise ValueError(f"{label} must be {wanted}, got {f(x)}")


def _plain(x: float) -> str:
    """Whole numbers in full (a seed limit of 4294967295, not 4.29497e+09), others as %g."""
    if isinstance(x, int):
        return echo(x, 40)  # an int may be of any size: 10**400 is no float
    if x.is_integer() and abs(x) < 1e16:
        return str(int(x))
    return f"{x:g}"
