"""Per-policy and paired metrics of a comparison, and the episodes its figures show.

Pure functions over :class:`~agents.evaluate.EvalResult` arrays
(:mod:`agents.evaluation.compare.stats` for the intervals). Definitions are in
:mod:`agents.evaluation.compare`'s docstring and in every ``summary.json`` under
``parameters.definitions``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.evaluate import EvalResult
from agents.evaluation.compare import stats
from agents.evaluation.compare.config import MAX_PANELS
from agents.evaluation.specs import PolicySpec
from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import THETA, X, Y

__all__ = [
    "BEARING_BINS",
    "PolicyRun",
    "SHOWCASE",
    "SHOWCASE_PRIORITY",
    "gif_picks",
    "goal_bearings",
    "paired_metrics",
    "pick_showcase",
    "policy_metrics",
    "shortest_path",
]

# Where the goal starts, seen from the car: |bearing| within these bounds [deg].
BEARING_BINS = (("ahead", 0.0, 45.0), ("side", 45.0, 135.0), ("behind", 135.0, 180.0))


def goal_bearings(starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Bearing of the goal seen from the start, in (−180°, 180°]: 0 ahead, + left [deg]."""
    world = np.arctan2(goals[:, 1] - starts[:, Y], goals[:, 0] - starts[:, X])
    rel = np.pi - np.mod(np.pi - (world - starts[:, THETA]), 2.0 * np.pi)
    return np.degrees(rel)


# The trajectory panels as a compass around a car that faces up: (name, bearing [deg],
# distance [cm]); the centre is the hardest case, a goal close behind the car.
SHOWCASE = (
    ("ahead-left", 45.0, 350.0),
    ("ahead", 0.0, 350.0),
    ("ahead-right", -45.0, 350.0),
    ("left", 90.0, 350.0),
    ("close behind", 180.0, 130.0),
    ("right", -90.0, 350.0),
    ("behind-left", 135.0, 350.0),
    ("behind", 180.0, 350.0),
    ("behind-right", -135.0, 350.0),
)
# Which panels to keep when fewer are asked for, and which episodes the GIF shows first.
SHOWCASE_PRIORITY = (
    "behind", "left", "ahead", "right", "close behind",
    "behind-left", "ahead-right", "ahead-left", "behind-right",
)  # fmt: skip


def pick_showcase(
    starts: np.ndarray, goals: np.ndarray, count: int = MAX_PANELS
) -> list[tuple[str, int]]:
    """``(name, episode)`` for ``count`` panels, in :data:`SHOWCASE` (compass) order.

    For each wanted (bearing, distance), taken in :data:`SHOWCASE_PRIORITY` order, the closest
    episode not yet taken: bearing error in units of 45° plus distance error in units of
    150 cm. Deterministic for a given episode set.
    """
    n = len(starts)
    count = min(count, n)
    bearing = goal_bearings(starts, goals)
    distance = np.hypot(goals[:, 0] - starts[:, X], goals[:, 1] - starts[:, Y])
    wanted = {name: (b, d) for name, b, d in SHOWCASE}
    chosen: dict[str, int] = {}
    taken = np.zeros(n, dtype=bool)
    for name in SHOWCASE_PRIORITY[:count]:
        b, d = wanted[name]
        off = np.abs((bearing - b + 180.0) % 360.0 - 180.0)
        score = off / 45.0 + np.abs(distance - d) / 150.0
        score[taken] = np.inf
        k = int(np.argmin(score))
        chosen[name] = k
        taken[k] = True
    return [(name, chosen[name]) for name, _, _ in SHOWCASE if name in chosen]


def gif_picks(showcase: Sequence[tuple[str, int]], count: int) -> list[int]:
    """The GIF's episodes: the showcase picks in :data:`SHOWCASE_PRIORITY` order."""
    rank = {name: i for i, name in enumerate(SHOWCASE_PRIORITY)}
    return [k for _, k in sorted(showcase, key=lambda p: rank[p[0]])][:count]


def shortest_path(r: EvalResult, goal_radius: float) -> np.ndarray:
    """The shortest path that reaches the goal: the straight line to the goal circle [cm]."""
    return r.straight_line - goal_radius


def _collided(r: EvalResult) -> np.ndarray:
    return np.zeros(r.episodes, dtype=bool) if r.collision is None else r.collision


def policy_metrics(
    r: EvalResult,
    goal_radius: float = EnvConfig().goal_radius,
    *,
    resamples: int = stats.BOOTSTRAP_RESAMPLES,
    seed: int = stats.BOOTSTRAP_SEED,
) -> dict[str, Any]:
    """Every per-policy metric of one evaluation (see the module docstring), JSON-ready.

    ``goal_radius`` [cm] is the env's: a path ends on reaching the goal circle, so the
    path-length ratio is measured against the straight line to that circle (1 = shortest).
    """
    boot: dict[str, Any] = {"resamples": resamples, "seed": seed}
    ok = r.success
    n, solved = r.episodes, int(ok.sum())
    lo, hi = stats.wilson_interval(solved, n)
    times = r.time[ok]
    mean_t = stats.estimate(times, np.mean, **boot)
    median_t = stats.estimate(times, np.median, **boot)
    ratio = stats.estimate(r.path_length[ok] / shortest_path(r, goal_radius)[ok], np.mean, **boot)
    effort = stats.estimate(r.control_effort, np.mean, **boot)
    final = stats.estimate(r.final_distance[~ok], np.mean, **boot)
    return {
        "episodes": n,
        "success": {"count": solved, "rate": solved / n, "ci": [lo, hi]},
        "out_of_bounds": int(r.out_of_bounds.sum()),
        **({} if r.collision is None else {"collision": int(r.collision.sum())}),
        "timed_out": int((~ok & ~r.out_of_bounds & ~_collided(r)).sum()),
        "time_to_goal_s": {
            "n": mean_t.n,
            "mean": mean_t.value,
            "mean_ci": [mean_t.low, mean_t.high],
            "median": median_t.value,
            "median_ci": [median_t.low, median_t.high],
        },
        "path_ratio": ratio.to_dict(),
        "control_effort": effort.to_dict(),
        "final_distance_failures_cm": final.to_dict(),
        "mean_return": float(np.mean(r.returns)),
    }


def paired_metrics(
    r: EvalResult,
    base: EvalResult,
    *,
    resamples: int = stats.BOOTSTRAP_RESAMPLES,
    seed: int = stats.BOOTSTRAP_SEED,
) -> dict[str, Any]:
    """Time to goal of ``r`` minus ``base`` on the episodes both solve [s], JSON-ready.

    Overall and per goal-bearing bin (:data:`BEARING_BINS`); also how often each is faster
    and how many episodes only one of them solves.
    """
    if not (np.array_equal(r.starts, base.starts) and np.array_equal(r.goals, base.goals)):
        raise ValueError("paired comparison needs the same episodes (starts and goals differ)")
    both = r.success & base.success
    diff = r.time - base.time
    overall = stats.paired_difference(r.time[both], base.time[both], resamples=resamples, seed=seed)
    bearing = np.abs(goal_bearings(r.starts, r.goals))
    by_bearing = {}
    for name, lo, hi in BEARING_BINS:
        in_bin = both & ((bearing > lo) | (lo == 0.0)) & (bearing <= hi)
        e = stats.paired_difference(
            r.time[in_bin], base.time[in_bin], resamples=resamples, seed=seed
        )
        by_bearing[name] = e.to_dict()
    n_both = int(both.sum())
    # Episode times are whole steps, so "faster" means at least one step sooner.
    eps = 1e-9
    return {
        "n": n_both,
        "mean_diff_s": overall.value,
        "ci": [overall.low, overall.high],
        "faster_share": float(np.mean(diff[both] < -eps)) if n_both else math.nan,
        "slower_share": float(np.mean(diff[both] > eps)) if n_both else math.nan,
        "only_policy_solves": int((r.success & ~base.success).sum()),
        "only_baseline_solves": int((~r.success & base.success).sum()),
        "by_goal_bearing": by_bearing,
    }


@dataclass
class PolicyRun:
    """One policy of a comparison: its spec, display label, the policy and its evaluation."""

    spec: PolicySpec
    label: str
    policy: Any
    result: EvalResult
    metrics: dict[str, Any] = field(default_factory=dict)
