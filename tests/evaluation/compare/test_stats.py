import math

import numpy as np
import pytest

from agents.evaluation.compare import stats

# Wilson score intervals at z = 1.96, worked by hand:
#   0/10:  upper = z²/(n + z²) = 3.8416/13.8416;  10/10: lower = n/(n + z²) = 10/13.8416;
#   5/10:  0.5 ± 1.96·√(0.025 + 0.009604)/1.38416;  81/263: Newcombe (1998)'s example.
WILSON_CASES = [
    (0, 10, 0.0, 0.277540),
    (10, 10, 0.722460, 1.0),
    (5, 10, 0.236590, 0.763410),
    (81, 263, 0.255288, 0.366211),
]


@pytest.mark.parametrize(("k", "n", "lo", "hi"), WILSON_CASES)
def test_wilson_interval_matches_hand_computed_values(k, n, lo, hi):
    got = stats.wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=1e-6)
    assert 0.0 <= got[0] <= k / n <= got[1] <= 1.0


def test_wilson_interval_edge_cases():
    assert all(math.isnan(v) for v in stats.wilson_interval(0, 0))
    for bad in [(-1, 10), (11, 10), (1, -1)]:
        with pytest.raises(ValueError):
            stats.wilson_interval(*bad)
    with pytest.raises(ValueError):
        stats.wilson_interval(True, 10)
    # Narrower with more trials at the same rate.
    w100 = np.diff(stats.wilson_interval(50, 100))[0]
    w1000 = np.diff(stats.wilson_interval(500, 1000))[0]
    assert w1000 < w100 / 3


def test_bootstrap_ci_is_reproducible_and_seed_dependent():
    x = np.random.default_rng(1).normal(size=300)
    a = stats.bootstrap_ci(x, seed=0)
    assert stats.bootstrap_ci(x, seed=0) == a
    assert stats.bootstrap_ci(x, seed=1) != a


def test_bootstrap_ci_of_the_mean_has_the_normal_width():
    x = np.random.default_rng(2).normal(size=400)
    lo, hi = stats.bootstrap_ci(x, np.mean)
    assert lo < x.mean() < hi
    # Normal theory: 2 · 1.96 · s/√n.
    expected = 2 * 1.96 * x.std(ddof=1) / math.sqrt(len(x))
    assert hi - lo == pytest.approx(expected, rel=0.15)


def test_bootstrap_ci_degenerate_inputs():
    assert stats.bootstrap_ci([2.5] * 50) == (2.5, 2.5)
    assert stats.bootstrap_ci([7.0]) == (7.0, 7.0)
    assert all(math.isnan(v) for v in stats.bootstrap_ci([]))
    lo, hi = stats.bootstrap_ci([1.0, 2.0, 3.0, 4.0, 100.0], np.median)
    assert 1.0 <= lo <= 3.0 <= hi <= 100.0
    with pytest.raises(ValueError):
        stats.bootstrap_ci([1.0, 2.0], confidence=1.0)
    with pytest.raises(ValueError):
        stats.bootstrap_ci([1.0, 2.0], resamples=0)


def test_estimate_and_paired_difference():
    e = stats.estimate([1.0, 2.0, 3.0], np.median)
    assert (e.value, e.n) == (2.0, 3) and e.low <= 2.0 <= e.high
    empty = stats.estimate([])
    assert empty.n == 0 and math.isnan(empty.value)
    assert empty.to_dict()["n"] == 0

    b = np.random.default_rng(3).uniform(2.0, 4.0, size=200)
    d = stats.paired_difference(b - 0.5, b)
    assert d.value == pytest.approx(-0.5) and d.n == 200
    assert d.low == pytest.approx(-0.5) and d.high == pytest.approx(-0.5)
    # Pairing matters: the unpaired spread of b would give a far wider interval.
    noisy = stats.paired_difference(b - 0.5 + np.random.default_rng(4).normal(0, 0.01, 200), b)
    assert noisy.high - noisy.low < 0.01
    with pytest.raises(ValueError):
        stats.paired_difference([1.0, 2.0], [1.0])
