"""The across-seed estimators of ``simplecar report``, against hand-computed values and
against rliable, the reference implementation (Agarwal et al. 2021)."""

import numpy as np
import pytest

from agents.experiments.estimators import (
    iqm,
    mean_of_means,
    probability_of_improvement,
    stratified_bootstrap,
)

# Five runs of three tasks, spread enough that the intervals are wide.
TABLE = np.array(
    [
        [0.2, 1.1, 3.0],
        [1.0, 1.3, 2.5],
        [1.2, 0.7, 2.9],
        [0.9, 1.8, 1.0],
        [1.7, 1.0, 2.2],
    ]
)


def test_point_estimates_by_hand():
    flat = np.sort(TABLE.ravel())  # 15 values: floor(15/4) = 3 cut from each end
    assert iqm(TABLE)[0] == pytest.approx(flat[3:12].mean())
    assert mean_of_means(TABLE)[0] == pytest.approx(np.mean(TABLE.mean(axis=0)))
    # one task, runs against a baseline of ones: 3 above, 1 tie (half), 1 below
    runs = np.array([[1.5], [1.0], [2.0], [0.5], [1.1]])
    assert probability_of_improvement(runs, np.ones((5, 1)))[0] == pytest.approx(3.5 / 5)
    # identical samples: one half, whatever their spread
    assert probability_of_improvement(TABLE, TABLE)[0] == pytest.approx(0.5)


def test_the_same_seed_gives_the_same_interval_and_another_seed_another():
    # rliable draws its resamples from numpy's global generator whatever random_state it is
    # given, so two calls with one seed differed; here the seed fixes every draw.
    a = stratified_bootstrap(iqm, TABLE, reps=3000, seed=7)
    assert stratified_bootstrap(iqm, TABLE, reps=3000, seed=7) == a
    np.random.seed(123)  # noqa: NPY002 - the global generator plays no part
    assert stratified_bootstrap(iqm, TABLE, reps=3000, seed=7) == a
    assert stratified_bootstrap(iqm, TABLE, reps=3000, seed=8) != a


def test_resamples_stay_within_each_task():
    # Tasks whose runs are constant (1, 2, 3) keep exactly their values in every resample:
    # a bootstrap mixing tasks would move the mean of means, a stratified one cannot.
    table = np.tile([1.0, 2.0, 3.0], (4, 1))
    assert stratified_bootstrap(mean_of_means, table, reps=500, seed=0) == (2.0, 2.0, 2.0)


def test_chunked_resampling_equals_a_loop():
    # More resamples than one chunk: the same draws as one loop over resamples would make.
    from agents.experiments import estimators

    reps = estimators.CHUNK + 37
    rng = np.random.default_rng(3)
    values = []
    start = 0
    while start < reps:
        k = min(estimators.CHUNK, reps - start)
        pick = rng.integers(0, 5, size=(k, 5, 3))
        for p in pick:
            values.append(np.mean(TABLE[p, np.arange(3)].mean(axis=0)))
        start += k
    lo, hi = np.percentile(values, [2.5, 97.5])
    got = stratified_bootstrap(mean_of_means, TABLE, reps=reps, seed=3)
    assert got[1] == pytest.approx(lo, abs=1e-12) and got[2] == pytest.approx(hi, abs=1e-12)


def test_probability_of_improvement_counts_the_same_through_pairs_or_sorted_runs(monkeypatch):
    # Many runs take the sorted path (memory linear in the runs; all pairs of 10,000 seeds
    # would be 10^8 per resample); it counts exactly what the pairs count, ties included.
    from agents.experiments import estimators

    rng = np.random.default_rng(1)
    x = np.round(rng.normal(1.0, 0.1, (3, 400, 2)), 2)  # rounded: many ties
    y = np.round(rng.normal(1.0, 0.1, (3, 300, 2)), 2)
    pairs = probability_of_improvement(x, y)
    monkeypatch.setattr(estimators, "CELLS", 1000)  # force the sorted path
    assert probability_of_improvement(x, y) == pytest.approx(pairs, abs=1e-12)
    x = np.array([[[1.0], [2.0], [3.0]]])
    y = np.array([[[2.0], [2.0]]])
    assert probability_of_improvement(x, y)[0] == pytest.approx((0 + 1 + 2) / 6)


def test_refusals():
    with pytest.raises(ValueError, match="reps"):
        stratified_bootstrap(iqm, TABLE, reps=0, seed=0)
    with pytest.raises(ValueError, match=r"\(runs, tasks\)"):
        stratified_bootstrap(iqm, np.ones(5), reps=10, seed=0)
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement(np.ones((3, 2)), np.ones((3, 1)))


# (name, resamples, tolerance of each bound). The tolerances come from a measurement: over 30
# seeds our bounds' standard deviation is 0.004-0.005 at 8,000 resamples (IQM, mean) and 0.012
# at 1,500 (P, whose values step by 1/30 here), so two independent bootstraps differ by about
# 0.007 and 0.017: 0.03 and 0.05 are 4 and 3 of those. Both sides are seeded, so the check is
# deterministic. rliable's P runs a Mann-Whitney test per task and resample in Python (20 s
# per 10,000), hence its fewer resamples.
@pytest.mark.slow
@pytest.mark.parametrize(("name", "reps", "tol"), [("iqm", 8000, 0.03), ("mean", 8000, 0.03),
                                                   ("poi", 1500, 0.05)])  # fmt: skip
def test_the_same_numbers_as_rliable(name, reps, tol):
    """Point estimates to the bit; intervals to the Monte-Carlo error of the resamples."""
    pytest.importorskip("rliable")
    from rliable import library as rly
    from rliable import metrics

    ours: dict = {
        "iqm": lambda: stratified_bootstrap(iqm, TABLE, reps=reps, seed=0),
        "mean": lambda: stratified_bootstrap(mean_of_means, TABLE, reps=reps, seed=0),
        "poi": lambda: stratified_bootstrap(
            probability_of_improvement, TABLE, np.ones_like(TABLE), reps=reps, seed=0
        ),
    }
    theirs = {
        "iqm": ({"x": TABLE}, lambda x: np.array([metrics.aggregate_iqm(x)])),
        "mean": ({"x": TABLE}, lambda x: np.array([metrics.aggregate_mean(x)])),
        "poi": ({"x": (TABLE, np.ones_like(TABLE))}, metrics.probability_of_improvement),
    }
    data, func = theirs[name]
    np.random.seed(0)  # noqa: NPY002 - rliable draws its resamples from here
    point, ci = rly.get_interval_estimates(data, func, reps=reps)
    want = [float(np.ravel(point["x"])[0]), *map(float, np.ravel(ci["x"])[:2])]
    got = ours[name]()
    assert got[0] == pytest.approx(want[0], rel=1e-12)
    assert got[1] == pytest.approx(want[1], abs=tol)
    assert got[2] == pytest.approx(want[2], abs=tol)
    assert got[1] < got[0] < got[2]  # a real interval, not a point
