"""Gains and the preset files: validated values, the regimes, the files read from anywhere."""

import math
from pathlib import Path

import pytest

import simplecar_env  # noqa: F401  (registers SimpleCar-v0)
from agents.policies.gains import Gains
from agents.policies.law import ProportionalDampingController
from agents.suite import load_gains, load_presets

PRESETS = ("critically_damped", "underdamped", "oscillating", "tuned")
GAINS = Gains(k_v1=2.0, k_p=3.0, k_v2=4.0)

ROOT = Path(__file__).resolve().parents[2]


# -- gains and presets ------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"k_v1": -1.0}, "k_v1"),
        ({"k_v1": 0.0}, "k_v1"),
        ({"k_p": float("nan")}, "k_p"),
        ({"k_p": 0}, "k_p"),
        ({"k_v2": -0.1}, "k_v2"),
        ({"k_v2": float("inf")}, "k_v2"),
        ({"k_v1": "1"}, "k_v1"),
        ({"k_p": True}, "k_p"),
    ],
)
def test_gains_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=rf"Gains\.{field}"):
        Gains(**{"k_v1": 1.0, "k_p": 1.0, "k_v2": 1.0, **kwargs})


def test_gains_derived_values():
    g = Gains.from_damping_ratio(k_v1=4.0, k_p=49.0, zeta=0.5)
    assert g.k_v2 == pytest.approx(7.0)
    assert (g.natural_frequency, g.damping_ratio, g.speed_time_constant) == pytest.approx(
        (7.0, 0.5, 0.25)
    )
    assert Gains(1, 1, 0).k_v2 == 0.0 and isinstance(Gains(1, 2, 3).k_p, float)
    assert Gains.from_dict(g.to_dict()) == g
    with pytest.raises(ValueError, match="zeta"):
        Gains.from_damping_ratio(1.0, 1.0, -0.5)


def test_presets_have_their_regimes():
    presets = load_presets()
    assert set(PRESETS) <= set(presets)
    crit = presets["critically_damped"]
    assert crit.k_v2 == pytest.approx(2.0 * math.sqrt(crit.k_p))
    assert 0.2 <= presets["underdamped"].damping_ratio <= 0.4
    assert presets["oscillating"].k_v2 == 0.0
    assert load_gains("tuned") == presets["tuned"]


def test_from_preset_works_from_any_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ctrl = ProportionalDampingController.from_preset("underdamped", {"goal_radius": 30.0})
    assert ctrl.gains == load_gains("underdamped", ROOT / "configs" / "controller.yaml")
    assert ctrl.config.goal_radius == 30.0


def test_unknown_preset_lists_the_available_ones():
    with pytest.raises(ValueError, match="unknown controller preset 'nope'.*critically_damped"):
        load_gains("nope")
    with pytest.raises(ValueError, match="available"):
        ProportionalDampingController.from_preset("critically-damped")


@pytest.mark.parametrize(
    "text, match",
    [
        ("a:\n  k_v1: 1\n  k_p: 1\n  k_v2: 1\n  k_d: 2\n", r"preset 'a'.*unknown.*\['k_d'\]"),
        ("a:\n  k_v1: 1\n  k_p: 1\n", r"preset 'a'.*missing.*\['k_v2'\]"),
        ("a:\n  k_v1: 1\n  k_p: -1\n  k_v2: 1\n", r"preset 'a'.*Gains\.k_p"),
        ("a: 3\n", r"preset 'a'.*mapping"),
        ("- 1\n", "mapping of preset name"),
        ("", "mapping of preset name"),
    ],
)
def test_bad_yaml_is_refused_with_a_reason(tmp_path, text, match):
    path = tmp_path / "gains.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_presets(path)


def test_missing_yaml_names_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        load_gains("tuned", tmp_path / "missing.yaml")
