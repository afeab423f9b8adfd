"""The statistics of ``simplecar compare``: pure functions over per-episode arrays.

- :func:`wilson_interval`: the Wilson score interval of a success rate (Wilson 1927), which
  stays inside [0, 1] and is sensible at 0/n and n/n, where the normal interval collapses.
- :func:`bootstrap_ci`: a percentile bootstrap interval of any statistic, from a fixed seed,
  so the same data always gives the same interval.
- :func:`paired_difference`: the mean of ``a − b`` over paired episodes, with its bootstrap
  interval (resampling episodes, which keeps each pair together).

Empty inputs give NaN, never an exception: a policy that solves nothing still gets a row.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Z_95 = 1.96  # two-sided 95 % standard-normal quantile (1.95996…, rounded as usual)
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "Z_95",
    "Estimate",
    "bootstrap_ci",
    "estimate",
    "paired_difference",
    "wilson_interval",
]

NAN = float("nan")


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95 % interval, over ``n`` values (NaN where undefined)."""

    value: float
    low: float
    high: float
    n: int

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "ci": [self.low, self.high], "n": self.n}


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``n`` trials.

    ``(p̂ + z²/2n ± z·√(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)``; NaN for n = 0.
    """
    if isinstance(successes, bool) or isinstance(n, bool):
        raise ValueError("successes and n must be ints, not bools")
    successes, n = int(successes), int(n)
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"need 0 <= successes <= n, got successes={successes}, n={n}")
    if n == 0:
        return NAN, NAN
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    center = (p + z2 / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    # At 0/n and n/n one bound is exactly 0 or 1; clamp away the rounding.
    return max(0.0, center - half), min(1.0, center + half)


def bootstrap_ci(
    values: Any,
    statistic: Callable[..., np.ndarray] = np.mean,
    *,
    resamples: int = BOOTSTRAP_RESAMPLES,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` over the 1-D ``values``.

    ``statistic`` must take ``axis=`` (``np.mean``, ``np.median``): all resamples are drawn
    as one ``(resamples, n)`` index array and reduced in one call. NaN for empty input; the
    degenerate ``(v, v)`` for a single value.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if isinstance(resamples, bool) or not isinstance(resamples, int) or resamples < 1:
        raise ValueError(f"resamples must be a positive int, got {resamples!r}")
    if x.size == 0:
        return NAN, NAN
    rng = np.random.default_rng(seed)
    stats = statistic(x[rng.integers(0, x.size, size=(resamples, x.size))], axis=1)
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(stats, [tail, 100.0 - tail])
    return float(low), float(high)


def estimate(
    values: Any,
    statistic: Callable[..., np.ndarray] = np.mean,
    *,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> Estimate:
    """``statistic(values)`` with its 95 % percentile bootstrap interval."""
    x = np.asarray(values, dtype=np.float64).ravel()
    if x.size == 0:
        return Estimate(NAN, NAN, NAN, 0)
    low, high = bootstrap_ci(x, statistic, resamples=resamples, seed=seed)
    return Estimate(float(statistic(x)), low, high, int(x.size))


def paired_difference(
    a: Any,
    b: Any,
    *,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> Estimate:
    """Mean of ``a − b`` over paired values, with its 95 % bootstrap interval.

    ``a`` and ``b`` hold one value per shared episode, in the same order.
    """
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired values must have the same length, got {a.size} and {b.size}")
    return estimate(a - b, np.mean, resamples=resamples, seed=seed)
