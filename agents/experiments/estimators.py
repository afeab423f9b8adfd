"""Across-seed estimators of Agarwal et al. 2021 ("Deep RL at the edge of the statistical
precipice"), the ones their ``rliable`` library computes, in numpy alone.

- :func:`iqm`: the interquartile mean, the mean of the middle 50 % of all runs × tasks
  (``scipy.stats.trim_mean(x, 0.25, axis=None)``, rliable's ``aggregate_iqm``);
- :func:`mean_of_means`: the mean over tasks of each task's mean (``aggregate_mean``);
- :func:`probability_of_improvement`: P(X > Y) per task, ties counting half (the
  Mann–Whitney U over the pairs), averaged over tasks;
- :func:`stratified_bootstrap`: the percentile interval of any of them, runs resampled with
  replacement within each task.

Why not rliable itself: it pins ``arch<8``, and arch 7 does not import on pandas 3, which a
fresh install resolves, so ``simplecar report`` crashed on the README's own install. And its
stratified bootstrap draws from numpy's *global* generator (``np.random.choice``), whatever
``random_state`` it is given, so the same runs gave different intervals from one call to the
next. Here every draw comes from ``numpy.random.default_rng(seed)``: same table, same seed,
same interval. ``tests/experiments/test_estimators.py`` holds the two to the same numbers.

Tables are ``(runs, tasks)``, rliable's layout; a statistic maps a batch of resampled tables
``(k, runs, tasks)`` to ``(k,)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "iqm",
    "mean_of_means",
    "probability_of_improvement",
    "stratified_bootstrap",
]

# Resamples drawn and reduced at once: at most CHUNK, fewer where the tables are large, so a
# chunk's index arrays (k × runs × tasks) stay within CELLS entries; P(X > Y) holds its pairs
# to CELLS too (16M pairs: twice 16 MB of bools), and past that counts through sorted runs.
CHUNK = 4096
CELLS = 2**24


def _batch(scores: np.ndarray) -> np.ndarray:
    """``scores`` as a batch ``(k, runs, tasks)``: a single table is a batch of one."""
    x = np.asarray(scores, dtype=np.float64)
    if x.ndim == 2:
        return x[None]
    if x.ndim != 3:
        raise ValueError(f"scores must be (runs, tasks) or (k, runs, tasks), got {x.shape}")
    return x


def iqm(scores: np.ndarray) -> np.ndarray:
    """The interquartile mean of each table: sort all runs × tasks values, drop the lowest and
    the highest ``floor(n/4)``, average the rest (scipy's ``trim_mean`` cut)."""
    x = _batch(scores)
    flat = np.sort(x.reshape(x.shape[0], -1), axis=1)
    cut = int(0.25 * flat.shape[1])
    return flat[:, cut : flat.shape[1] - cut].mean(axis=1)


def mean_of_means(scores: np.ndarray) -> np.ndarray:
    """The mean over tasks of each task's mean over runs."""
    return _batch(scores).mean(axis=1).mean(axis=1)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) of runs of X against runs of Y on the same task, ties counting half,
    averaged over tasks: ``(#{x > y} + ½ #{x = y}) / (n_x · n_y)`` per task (U / n_x n_y)."""
    bx, by = _batch(x), _batch(y)
    if bx.shape[0] != by.shape[0] or bx.shape[2] != by.shape[2]:
        raise ValueError(f"x and y need the same tasks, got {bx.shape[1:]} and {by.shape[1:]}")
    k, nx, tasks = bx.shape
    ny = by.shape[1]
    if nx * ny * tasks <= CELLS:  # every pair at once, in batches of at most CELLS pairs
        wins = np.empty((k, tasks))
        step = max(1, CELLS // (nx * ny * tasks))
        for i in range(0, k, step):
            a, b = bx[i : i + step, :, None, :], by[i : i + step, None, :, :]
            wins[i : i + step] = (a > b).mean(axis=(1, 2)) + 0.5 * (a == b).mean(axis=(1, 2))
        return wins.mean(axis=1)
    # Many runs: count each x's wins and ties in the sorted y, in memory linear in the runs.
    ys = np.sort(by, axis=1)
    wins = np.empty((k, tasks))
    for i in range(k):
        for t in range(tasks):
            below = np.searchsorted(ys[i, :, t], bx[i, :, t], side="left")
            up_to = np.searchsorted(ys[i, :, t], bx[i, :, t], side="right")
            wins[i, t] = (below.sum() + 0.5 * (up_to - below).sum()) / (nx * ny)
    return wins.mean(axis=1)


def _resample(table: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` stratified resamples of ``table``: each task's runs drawn with replacement."""
    runs, tasks = table.shape
    pick = rng.integers(0, runs, size=(k, runs, tasks))
    return table[pick, np.arange(tasks)]


def stratified_bootstrap(
    statistic: Callable[..., np.ndarray],
    *tables: np.ndarray,
    reps: int,
    seed: int,
    confidence: float = 0.95,
) -> tuple[float, float, float]:
    """``statistic(*tables)`` and its percentile interval: ``[estimate, low, high]``.

    Each resample draws every table's runs with replacement within each task, the tables
    independently of each other (rliable's stratified, and for two tables its
    independent-samples, bootstrap); the interval holds the central ``confidence`` of the
    ``reps`` resampled statistics (``np.percentile``, linear, as rliable's arch does).
    """
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
        raise ValueError(f"reps must be a positive int, got {reps!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    arrays = [np.asarray(t, dtype=np.float64) for t in tables]
    for t in arrays:
        if t.ndim != 2 or 0 in t.shape:
            raise ValueError(f"a table is (runs, tasks) with at least one of each, got {t.shape}")
    rng = np.random.default_rng(seed)
    values = np.empty(reps)
    cells = sum(t.shape[0] for t in arrays) * arrays[0].shape[1]
    chunk = max(1, min(CHUNK, CELLS // cells))
    for start in range(0, reps, chunk):
        k = min(chunk, reps - start)
        values[start : start + k] = statistic(*(_resample(t, k, rng) for t in arrays))
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(values, [tail, 100.0 - tail])
    point = float(statistic(*arrays)[0])
    return point, float(low), float(high)
