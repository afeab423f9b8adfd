"""Model mismatch for the policies: the law's predicted boundary, and `simplecar robustness`."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import simplecar_env  # noqa: F401
from agents.cli import main
from agents.controller import (
    Gains,
    analyze,
    critical_ratios,
    effective_gains,
    load_gains,
    make_controller,
)
from agents.evaluate import evaluate
from agents.robustness import RobustnessConfig, heatmap_file, parse_grid, robustness
from agents.specs import parse_policy_spec
from simplecar_env.config import EnvConfig
from simplecar_env.dynamics import OMEGA, THETA

PRESETS = ("tuned", "critically_damped", "underdamped")


def test_effective_gains_divide_by_the_true_over_nominal_ratios():
    g = Gains(k_v1=2.0, k_p=100.0, k_v2=12.0)
    e = effective_gains(g, mass_ratio=2.0, inertia_ratio=4.0)
    assert (e.k_v1, e.k_p, e.k_v2) == (1.0, 25.0, 3.0)
    # ζ = k_v2 / (2√k_p) scales by 1/√(inertia ratio), ω_n likewise.
    assert e.damping_ratio == pytest.approx(g.damping_ratio / 2.0)
    assert e.natural_frequency == pytest.approx(g.natural_frequency / 2.0)
    a = analyze(g, 0.05, mass_ratio=2.0, inertia_ratio=4.0, warn=False)
    assert (a.gains, a.effective, a.mass_ratio, a.inertia_ratio) == (g, e, 2.0, 4.0)
    assert a.damping_ratio == e.damping_ratio and a.speed_pole == 1.0 - 1.0 * 0.05
    assert effective_gains(g) is g
    with pytest.raises(ValueError, match="inertia_ratio"):
        analyze(g, inertia_ratio=0.0)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_closed_form_boundary_is_where_the_euler_poles_leave_the_unit_circle(preset):
    g, dt = load_gains(preset), 0.05
    inertia, mass = critical_ratios(g, dt)
    if inertia > 0:
        assert analyze(g, dt, inertia_ratio=inertia * 1.001, warn=False).heading_spectral_radius < 1
        assert analyze(g, dt, inertia_ratio=inertia * 0.999, warn=False).heading_spectral_radius > 1
    assert abs(analyze(g, dt, mass_ratio=mass * 1.001, warn=False).speed_pole) < 1
    assert abs(analyze(g, dt, mass_ratio=mass * 0.999, warn=False).speed_pole) > 1
    # A heavier car never destabilises it.
    assert analyze(g, dt, mass_ratio=10.0, inertia_ratio=10.0, warn=False).stable
    with pytest.warns(UserWarning, match=rf"I × {inertia / 2:g}\)"):
        analyze(g, dt, inertia_ratio=inertia / 2)


def heading_error_growth(preset: str, ratio: float) -> float:
    """Largest |heading error| over steps 20-40 of the law in the env, over its first one.

    The car starts at rest, 0.02 rad off a goal 450 cm ahead, on a car of ``ratio`` × the
    law's inertia: the small-signal heading loop the analysis linearises.
    """
    env = gym.make("SimpleCar-v0", randomize={"inertia": [ratio, ratio]}).unwrapped
    law = make_controller(preset, config=env.config)  # the nominal car: the mismatch
    obs, _ = env.reset(seed=0, options={"start": [-400.0, 0.0, 0.02, 0.0, 0.0], "goal": [50, 0]})
    errors = []
    for _ in range(40):
        obs, *_ = env.step(law.act(obs))
        dx, dy = obs[6], obs[7]
        errors.append(abs(math.atan2(dy, dx)))
    assert abs(env.state[OMEGA]) <= env.config.car.max_turn_rate and np.isfinite(env.state[THETA])
    return max(errors[20:]) / 0.02


@pytest.mark.parametrize("preset", ["tuned", "critically_damped"])
def test_the_law_diverges_in_the_env_exactly_where_the_analysis_predicts(preset):
    boundary, _ = critical_ratios(load_gains(preset), 0.05)
    assert 0.3 < boundary < 1.0  # the scan crosses it
    for ratio in np.linspace(0.3, 1.2, 19):
        if abs(ratio / boundary - 1.0) < 0.05:
            continue  # |λ| ≈ 1 there: neither grows nor decays within 40 steps
        growth = heading_error_growth(preset, float(ratio))
        predicted = analyze(load_gains(preset), 0.05, inertia_ratio=ratio, warn=False).stable
        # Stable: the error has decayed tenfold by step 20. Unstable: it has at least doubled
        # and stays so (the torque and turn-rate limits then bound it; the analysis is linear).
        if predicted:
            assert growth < 0.1, (ratio, growth)
        else:
            assert growth > 2.0, (ratio, growth)


def test_the_grid_shows_the_boundary_as_chatter_and_writes_every_file(tmp_path):
    config = RobustnessConfig(
        task="SimpleCar-v0",
        policies=("controller:tuned",),
        grid=("inertia=0.4,0.5,0.7,1",),
        episodes=40,
        out=str(tmp_path / "out"),
    )
    data = robustness(config, echo_=None)
    out = tmp_path / "out"
    on_disk = json.loads((out / "robustness.json").read_text())
    assert on_disk["grid"] == {"inertia": [0.4, 0.5, 0.7, 1.0]}
    cells = on_disk["cells"]
    assert [c["inertia"] for c in cells] == [0.4, 0.5, 0.7, 1.0]
    for cell in cells:
        assert set(cell) >= {"policy", "inertia", "success", "time_to_goal_s", "predicted"}
        assert set(cell["success"]) == {"rate", "ci", "n"} and cell["success"]["n"] == 40
        lo, hi = cell["success"]["ci"]
        assert lo <= cell["success"]["rate"] <= hi
    unstable = [c for c in cells if not c["predicted"]["stable"]]
    stable = [c for c in cells if c["predicted"]["stable"]]
    assert [c["inertia"] for c in unstable] == [0.4, 0.5]  # below 0.534
    # Where the Euler heading loop diverges, the torque chatters at its limits.
    worst_stable = max(c["control_effort"]["mean"] for c in stable)
    assert min(c["control_effort"]["mean"] for c in unstable) > 1.5 * worst_stable
    assert data["policies"][0]["unstable_below"]["inertia"] == pytest.approx(0.534375)
    md = (out / "robustness.md").read_text()
    assert "| inertia | tuned |" in md and md.count("†") == 2 + 1  # two cells, the legend
    assert (out / heatmap_file("tuned")).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "controller:tuned" in (out / "config.yaml").read_text()


def test_the_law_fails_below_the_predicted_mass_ratio_where_its_speed_loop_diverges(tmp_path):
    config = RobustnessConfig(
        policies=("controller:tuned",), grid=("mass=0.02,0.05",), episodes=30,
        out=str(tmp_path), plots=False,
    )  # fmt: skip
    light, lighter = sorted(robustness(config, echo_=None)["cells"], key=lambda c: -c["mass"])
    _, mass = critical_ratios(load_gains("tuned"), 0.05)
    assert 0.02 < mass < 0.05
    assert light["predicted"]["stable"] and light["success"]["rate"] == 1.0
    assert not lighter["predicted"]["stable"] and lighter["success"]["rate"] == 0.0
    assert abs(lighter["predicted"]["speed_pole"]) > 1.0


def test_a_cell_is_the_nominal_episodes_with_another_car():
    config = RobustnessConfig(grid=("mass=1,2", "inertia=1"), out="/tmp/unused-robustness")
    cells = config.cells()
    assert cells == [{"mass": 1.0, "inertia": 1.0}, {"mass": 2.0, "inertia": 1.0}]
    law = make_controller("tuned")
    nominal = evaluate(law, 30, 0, EnvConfig())
    same = evaluate(law, 30, 0, config.cell_config(cells[0]))
    heavy = evaluate(law, 30, 0, config.cell_config(cells[1]))
    assert np.array_equal(same.time, nominal.time) and np.array_equal(same.starts, nominal.starts)
    assert np.array_equal(heavy.starts, nominal.starts)
    assert np.array_equal(heavy.goals, nominal.goals)
    assert heavy.time.mean() > nominal.time.mean()  # twice the mass, half the acceleration


def test_bad_grids_and_policies_are_refused_naming_them():
    cases = [
        (("weight=1,2",), "not a car factor"),
        (("mass=1,2", "mass=3"), "mass given twice"),
        (("mass=1,1",), "repeats a value"),
        (("mass=0,1",), "must be in"),
        (("mass=1,x",), "'x' is not a number"),
        (("mass",), "expected NAME=v1,v2"),
        (("mass=1", "inertia=1", "max_force=1"), "at most 2 factors"),
        ((), "at least one"),
    ]
    for grid, message in cases:
        with pytest.raises(ValueError, match=message):
            parse_grid(grid)
    with pytest.raises(ValueError, match="goal-conditioned"):
        RobustnessConfig(task="SimpleCarGoal-v0")
    with pytest.raises(ValueError, match="ppo:robust is the shipped model of SimpleCarArrive-v0"):
        RobustnessConfig(task="SimpleCar-v0", policies=("ppo:robust",))
    with pytest.raises(ValueError, match="given more than once"):
        RobustnessConfig(policies=("controller:tuned", "controller:tuned"))


def test_the_cli_runs_and_refuses_in_one_line(tmp_path, capsys):
    out = tmp_path / "r"
    argv = ["robustness", "--policy", "controller:tuned", "--grid", "max_torque=0.5,1"]
    assert main([*argv, "--episodes", "10", "--out", str(out)]) == 0
    assert (out / "robustness.json").is_file()
    assert main([*argv, "--grid", "weight=2", "--out", str(out)]) == 2
    assert "simplecar robustness: error:" in capsys.readouterr().err


def test_ppo_robust_names_the_shipped_model_of_arrive():
    spec = parse_policy_spec("ppo:robust", "SimpleCarArrive-v0")
    assert (spec.spec, spec.label, spec.path.name) == ("ppo:robust", "PPO (robust)", "robust")
    assert parse_policy_spec("ppo:./robust", "SimpleCarArrive-v0").spec == "ppo:./robust"


@pytest.mark.slow
def test_the_shipped_robust_ppo_reaches_99_percent_in_every_cell():
    import dataclasses
    from pathlib import Path

    from agents.ppo.config import TrainConfig

    spec = parse_policy_spec("ppo:robust", "SimpleCarArrive-v0")
    # Trained from configs/ppo_robust.yaml as it stands (the progress bar only changes the display).
    shipped = TrainConfig.from_yaml(spec.path / "config.yaml")
    root = Path(__file__).resolve().parents[2]
    want = TrainConfig.from_yaml(root / "configs" / "ppo_robust.yaml").resolved()
    assert dataclasses.replace(shipped, progress_bar=want.progress_bar) == want
    config = RobustnessConfig(task="SimpleCarArrive-v0", episodes=100, out="/tmp/unused-robustness")
    policy = spec.load(config.env_config())
    assert policy.train_config.env_config().randomize.active
    for cell in config.cells():
        result = evaluate(policy, 100, 0, config.cell_config(cell), task="SimpleCarArrive-v0")
        assert result.success_rate >= 0.99, (cell, result.success_rate)
