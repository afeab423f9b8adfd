import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import cli
from agents.evaluation.response import (
    ResponseArgs,
    heading_step_response,
    linear_config,
    overshoot_percent,
    settling_time,
)
from agents.policies.analysis import analyze
from agents.policies.gains import Gains
from agents.policies.law import ProportionalDampingController
from agents.suite import load_gains
from simplecar_env import EnvConfig

REPO = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def response(name, config, theta_d=1.0, duration=3.0):
    ctrl = ProportionalDampingController(load_gains(name), config)
    return heading_step_response(ctrl, theta_d, duration, name)


def lobe_amplitudes(r):
    """max |θ − θ_d| over each half-swing (each run of one sign), the last partial one dropped."""
    e = r.theta - r.theta_d
    edges = np.flatnonzero(np.diff(np.sign(e)) != 0) + 1
    return np.array([np.abs(lobe).max() for lobe in np.split(e, edges)[:-1]])


CONFIGS = {"linear": linear_config(5e-4), "env": EnvConfig()}


@pytest.mark.parametrize("where", CONFIGS)
def test_critically_damped_overshoots_under_one_percent(where):
    r = response("critically_damped", CONFIGS[where])
    assert r.overshoot < 1.0
    assert r.settling_time < 0.5  # and it gets there (≈ 0.39 s linear, 0.40 s in the env)
    assert np.all(np.diff(r.theta) >= -1e-9)  # monotone: never turns back


@pytest.mark.parametrize("where", CONFIGS)
def test_underdamped_overshoots_then_settles(where):
    r = response("underdamped", CONFIGS[where])
    assert r.overshoot > 10.0
    assert math.isfinite(r.settling_time)
    if where == "linear":  # the continuous-time formula 100·exp(−πζ/√(1 − ζ²)) = 30.9 %
        assert r.overshoot == pytest.approx(analyze(r.gains).overshoot, abs=1.0)


@pytest.mark.parametrize("where", CONFIGS)
def test_oscillating_amplitude_does_not_decay(where):
    r = response("oscillating", CONFIGS[where])
    swings = lobe_amplitudes(r)[1:]  # the first "lobe" is the start, e = θ_d
    assert len(swings) >= 3
    # ζ = 0: no decay. Euler grows it slightly; in the env, |ω| ≤ 4 caps it.
    assert swings[-1] >= 0.98 * swings[0]
    assert r.overshoot > 90.0 and math.isinf(r.settling_time)


def test_euler_growth_matches_the_analysis():
    # Unsaturated at the env's dt: the excursion grows by |λ| = √(1 + k_p·dt²) per step.
    # A small step, so that |θ − θ_d| stays below π (past it the wrapped error turns back).
    cfg = linear_config(EnvConfig().car.dt)
    r = response("oscillating", cfg, theta_d=0.1, duration=4.0)
    assert np.abs(r.theta - r.theta_d).max() > 5 * 0.1
    radius = analyze(r.gains, cfg.car.dt, warn=False).heading_spectral_radius
    e = r.theta - r.theta_d
    n = np.arange(len(e))
    envelope = np.abs(e) / radius**n
    assert envelope.max() / envelope[: len(e) // 4].max() == pytest.approx(1.0, abs=0.05)


def test_critically_damped_euler_response_is_the_double_pole_solution():
    # e_n = θ_d·λⁿ·(1 + n(1/λ − 1)) with λ = 1 − √k_p·dt, from e_0 = e_1 = θ_d.
    cfg = linear_config(EnvConfig().car.dt)
    r = response("critically_damped", cfg, theta_d=0.5, duration=0.5)
    lam = analyze(r.gains, cfg.car.dt).heading_poles[0].real
    n = np.arange(len(r.theta))
    expected = 0.5 * lam**n * (1 + n * (1 / lam - 1))
    np.testing.assert_allclose(0.5 - r.theta, expected, atol=1e-6)


def test_a_negative_step_mirrors_a_positive_one():
    up = response("underdamped", EnvConfig(), theta_d=0.8, duration=1.0)
    down = response("underdamped", EnvConfig(), theta_d=-0.8, duration=1.0)
    np.testing.assert_allclose(down.theta, -up.theta, atol=1e-6)
    assert down.overshoot == pytest.approx(up.overshoot, abs=1e-3)


def test_overshoot_and_settling_helpers():
    t = np.arange(6) * 0.1
    assert overshoot_percent(np.array([0, 0.5, 1.2, 1.0]), 1.0) == pytest.approx(20.0)
    assert overshoot_percent(np.array([0, 0.5, 0.9]), 1.0) == 0.0
    assert overshoot_percent(np.array([0, -1.1]), -1.0) == pytest.approx(10.0)
    theta = np.array([0.0, 0.5, 1.05, 0.99, 1.01, 1.0])
    assert settling_time(t, theta, 1.0) == pytest.approx(0.3)
    assert math.isinf(settling_time(t, np.array([0, 1, 1, 1, 1, 1.5]), 1.0))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"theta_d": 0.0}, "theta_d"),
        ({"theta_d": 3.5}, "theta_d"),
        ({"theta_d": float("nan")}, "theta_d"),
        ({"duration": -1.0}, "duration"),
        ({"duration": 0.05}, "duration"),
        ({"dt": 0.0}, "dt"),
        ({"presets": ()}, "presets"),
        ({"out": Path("x.jpg")}, "png"),
    ],
)
def test_bad_options_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ResponseArgs(**kwargs)


def test_cli_writes_the_png_atomically(tmp_path, capsys):
    out = tmp_path / "sub" / "resp.png"
    argv = ["response", "--out", str(out), "--duration", "1.5", "--dt", "0.002"]
    assert cli.main(argv) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert [p.name for p in out.parent.iterdir()] == ["resp.png"]  # no temp file left
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask  # a plain file, not mkstemp's 0600
    text = capsys.readouterr().out
    assert "critically_damped" in text and "oscillating" in text and str(out) in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--presets", "nope"], "unknown controller preset 'nope'; available"),
        (["--theta-d", "4"], "theta_d"),
        (["--config", "missing.yaml"], "--config missing.yaml: no such file, nor a shipped config"),
    ],
)
def test_cli_reports_bad_input(tmp_path, capsys, extra, message):
    out = tmp_path / "r.png"
    assert cli.main(["response", "--out", str(out), *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_python_dash_m_runs_from_another_cwd(tmp_path):
    out = tmp_path / "resp.png"
    proc = subprocess.run(
        [sys.executable, "-m", "agents.evaluation.response", "--out", str(out), "--duration", "0.5"]
        + ["--dt", "0.005", "--presets", "critically_damped", "tuned"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_the_readme_figure_is_present():
    assert (REPO / "docs" / "step_response.png").read_bytes()[:8] == PNG_MAGIC


def test_custom_gains_run_through_heading_step_response():
    ctrl = ProportionalDampingController(Gains(1.0, 16.0, 8.0), linear_config(1e-3))
    r = heading_step_response(ctrl, 1.0, 2.0)
    assert r.overshoot < 0.01 and r.settling_time == pytest.approx(5.83 / 4, abs=0.02)
