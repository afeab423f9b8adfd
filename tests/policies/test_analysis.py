"""The loops under explicit Euler: the presets' numbers, the poles, the stability warnings."""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import simplecar_env  # noqa: F401  (registers SimpleCar-v0)
from agents.policies.analysis import EulerStabilityWarning, analyze
from agents.policies.gains import Gains
from agents.suite import load_gains

PRESETS = ("critically_damped", "underdamped", "oscillating", "tuned")
GAINS = Gains(k_v1=2.0, k_p=3.0, k_v2=4.0)

ROOT = Path(__file__).resolve().parents[2]


# -- analysis ---------------------------------------------------------------------------


def test_analysis_numbers_of_the_presets():
    crit = analyze(load_gains("critically_damped"))
    assert crit.natural_frequency == pytest.approx(15.0)
    assert crit.damping_ratio == pytest.approx(1.0)
    assert crit.speed_time_constant == pytest.approx(1 / 1.125)
    # Euler keeps k_v2 = 2√k_p critically damped: a double pole at 1 − √k_p·dt.
    assert crit.heading_poles == pytest.approx((0.25, 0.25))
    assert crit.euler_damping_ratio == pytest.approx(1.0)
    assert crit.overshoot == 0.0 and crit.stable and crit.warnings == ()
    under = analyze(load_gains("underdamped"))
    assert under.overshoot == pytest.approx(
        100 * math.exp(-math.pi * 0.35 / math.sqrt(1 - 0.35**2))
    )
    assert 0.0 < under.euler_damping_ratio < under.damping_ratio  # Euler eats damping
    assert "ω_n=15.000" in crit.summary()


def test_poles_are_the_eigenvalues_of_the_euler_step():
    g, dt = Gains(1.0, 40.0, 3.0), 0.05
    a = np.array([[1.0, dt], [-g.k_p * dt, 1.0 - g.k_v2 * dt]])  # [e, ω] ← A [e, ω]
    expected = sorted(np.linalg.eigvals(a), key=lambda z: (z.real, z.imag))
    got = sorted(analyze(g, dt).heading_poles, key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_stable_presets_raise_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("critically_damped", "underdamped", "tuned"):
            assert analyze(load_gains(name)).stable


@pytest.mark.parametrize(
    "gains, match",
    [
        (Gains(1.0, 25.0, 0.0), "heading loop unstable.*removes"),  # ζ = 0: Euler grows it
        (Gains(1.0, 100.0, 4.0), "heading loop unstable.*removes"),  # k_v2 < k_p·dt
        (Gains(1.0, 100.0, 45.0), r"heading loop unstable.*k_v2·dt = 2\.25 >= 2"),
        (Gains(1.0, 900.0, 60.0), "heading loop rings"),  # λ = 1 − √k_p·dt = −0.5
        (Gains(50.0, 25.0, 10.0), r"speed loop unstable.*k_v1·dt = 2\.5"),
        (Gains(30.0, 25.0, 10.0), "speed loop rings"),
    ],
)
def test_euler_stability_warnings(gains, match):
    with pytest.warns(EulerStabilityWarning, match=match):
        result = analyze(gains, 0.05)
    assert result.warnings
    quiet = analyze(gains, 0.001, warn=False)  # a fine enough dt fixes all but ζ = 0
    assert (quiet.warnings == ()) == (gains.k_v2 > 0)


def test_euler_damping_ratio_of_an_overdamped_loop_exceeds_one():
    result = analyze(Gains(1.0, 25.0, 20.0), 0.01)  # ζ = 2, well resolved
    assert result.euler_damping_ratio > 1.8
    assert analyze(Gains(1.0, 400.0, 40.0), 0.05).euler_natural_frequency == math.inf  # deadbeat


def test_analyze_refuses_a_bad_dt():
    with pytest.raises(ValueError, match="dt"):
        analyze(GAINS, 0.0)
