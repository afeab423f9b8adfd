"""Model mismatch for the policies: the law's predicted boundary, and `simplecar robustness`."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import simplecar_env  # noqa: F401
from agents.cli import main
from agents.evaluate import evaluate
from agents.evaluation.robustness import RobustnessConfig, heatmap_file, parse_grid, robustness
from agents.evaluation.specs import parse_policy_spec
from agents.policies.analysis import analyze, critical_ratios, effective_gains
from agents.policies.gains import Gains
from agents.suite import load_gains, make_controller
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
        # Measured: at most 0.008 on the stable side, at least 2.9 on the unstable one, so
        # both cuts sit an order of magnitude (or more) from what the scan sees.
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
    # Where the Euler heading loop diverges, the torque chatters at its limits. Measured
    # effort 1.35-1.39 below the boundary, 0.60-0.61 above: 2.2×, the guard asks for 1.5×.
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
    assert lighter["predicted"]["speed_spectral_radius"] > 1.0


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
        # float() reads these as 10, 1 and nan: a typo is not a factor.
        (("mass=1_0",), "mass: '1_0' has a '_'"),
        (("inertia=0.5,1_000",), "inertia: '1_000' has a '_'"),
        (("mass=\uff11",), "is not a number"),  # a full-width digit one
        (("mass=nan",), "'nan' is not a number"),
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
    typo = tmp_path / "typo"
    assert main([*argv, "--grid", "mass=1_0", "--out", str(typo)]) == 2
    err = capsys.readouterr().err
    assert "mass: '1_0' has a '_'" in err and err.count("\n") == 1
    assert not typo.exists()


def test_ppo_robust_names_the_shipped_model_of_arrive():
    spec = parse_policy_spec("ppo:robust", "SimpleCarArrive-v0")
    assert (spec.spec, spec.label, spec.path.name) == ("ppo:robust", "PPO (robust)", "robust")
    assert parse_policy_spec("ppo:./robust", "SimpleCarArrive-v0").spec == "ppo:./robust"


@pytest.mark.slow
def test_the_shipped_robust_ppo_reaches_99_percent_in_every_cell():
    import dataclasses
    from pathlib import Path

    from agents.sb3.config import TrainConfig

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
        # Measured 100 % in every cell (and on 1,000 episodes per cell, the README's);
        # 99 % lets one episode flip under torch drift.
        assert result.success_rate >= 0.99, (cell, result.success_rate)


def map_radius(step, size):
    """Spectral radius of a linear step map, built column by column from ``step`` itself."""
    columns = [step(np.eye(size)[i]) for i in range(size)]
    return max(abs(np.linalg.eigvals(np.column_stack(columns))))


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_the_delayed_loops_poles_are_those_of_the_env_order_simulated(delay):
    g, dt = load_gains("tuned"), 0.05
    for ratio in (0.5, 1.0, 3.0, 8.0):
        e = effective_gains(g, inertia_ratio=ratio)
        a = analyze(g, dt, inertia_ratio=ratio, delay=delay, warn=False)
        assert len(a.heading_poles) == 2 + delay and a.delay == delay

        def heading(x, e=e):  # [θ, ω, commands in flight, newest first]: the env's order
            theta, omega, queue = x[0], x[1], list(x[2:])
            u = -e.k_p * theta - e.k_v2 * omega
            return np.array([theta + omega * dt, omega + dt * queue[-1], u, *queue[:-1]])

        assert map_radius(heading, 2 + delay) == pytest.approx(a.heading_spectral_radius)

        def speed(x, k_v1=g.k_v1 / ratio):  # [v − v_d, commands in flight]
            return np.array([x[0] + dt * x[-1], -k_v1 * x[0], *x[1:-1]])

        b = analyze(g, dt, mass_ratio=ratio, delay=delay, warn=False)
        assert map_radius(speed, 1 + delay) == pytest.approx(b.speed_spectral_radius)
    # Latency destabilises the law: the tuned gains diverge with one step of it, nominally.
    assert analyze(g, dt, warn=False).stable and not analyze(g, dt, delay=1, warn=False).stable
    inertia, mass = critical_ratios(g, dt, delay=1)
    assert not analyze(g, dt, inertia_ratio=inertia * 0.99, delay=1, warn=False).heading_stable
    assert analyze(g, dt, inertia_ratio=inertia * 1.01, delay=1, warn=False).heading_stable
    assert analyze(g, dt, mass_ratio=mass * 1.01, delay=1, warn=False).speed_stable
    assert not analyze(g, dt, mass_ratio=mass * 0.99, delay=1, warn=False).speed_stable
    with pytest.warns(UserWarning, match="1 step"):
        analyze(g, dt, delay=1)


def test_a_loop_without_enough_damping_is_unstable_at_every_ratio():
    g = load_gains("oscillating")  # k_v2 = 0 <= k_p·dt
    inertia, _ = critical_ratios(g, 0.05)
    assert inertia == math.inf
    assert not any(
        analyze(g, 0.05, inertia_ratio=r, warn=False).heading_stable for r in (0.1, 1, 10, 100)
    )


def test_the_prediction_counts_the_limits_the_env_config_and_the_delay(tmp_path):
    # The law scales by the nominal torque limit: twice the limit is half the inertia.
    config = RobustnessConfig(
        policies=("controller:tuned",), grid=("inertia=0.5,1", "max_torque=1,2"), episodes=10,
        out=str(tmp_path / "a"), plots=False,
    )  # fmt: skip
    cells = {(c["inertia"], c["max_torque"]): c for c in robustness(config, echo_=None)["cells"]}
    assert cells[(0.5, 1.0)]["predicted"]["inertia_ratio"] == 0.5
    assert cells[(1.0, 2.0)]["predicted"]["inertia_ratio"] == 0.5
    assert not cells[(1.0, 2.0)]["predicted"]["stable"] and cells[(1.0, 1.0)]["predicted"]["stable"]
    assert cells[(1.0, 2.0)]["control_effort"] == cells[(0.5, 1.0)]["control_effort"]
    # The base env's own randomize and delay count too (the lightest car a range draws).
    env = {"randomize": {"inertia": [0.4, 1.0]}, "action_delay": 1}
    config = RobustnessConfig(
        policies=("controller:tuned",), grid=("mass=1",), episodes=5, env=env,
        out=str(tmp_path / "b"), plots=False,
    )  # fmt: skip
    (cell,) = robustness(config, echo_=None)["cells"]
    assert cell["predicted"]["inertia_ratio"] == 0.4 and cell["predicted"]["delay"] == 1
    assert not cell["predicted"]["stable"]
    md = (tmp_path / "b" / "robustness.md").read_text()
    assert "heading loop diverges below 2.76×" in md
    config = RobustnessConfig(
        policies=("controller:oscillating",), grid=("mass=1",), episodes=5,
        out=str(tmp_path / "c"), plots=False,
    )  # fmt: skip
    robustness(config, echo_=None)
    assert "heading loop unstable at every ratio" in (tmp_path / "c" / "robustness.md").read_text()


def test_a_grid_beyond_the_car_limits_is_refused_before_any_cell_runs(tmp_path):
    with pytest.raises(ValueError, match=r"RobustnessConfig.grid: .*max_force × 10 = 2e\+06"):
        RobustnessConfig(env={"car": {"max_force": 2e5}}, grid=("max_force=1,10",),
                         out=str(tmp_path))  # fmt: skip
    with pytest.raises(ValueError, match="draws a car the limits refuse"):
        EnvConfig(car={"mass": 1e-307}, randomize={"mass": [0.01, 0.01]})


def test_delayed_analysis_of_overdamped_gains_and_its_summary():
    # Real, positive poles under delay (gains simplecar tune can draw): no special case.
    g = Gains(k_v1=1.0, k_p=15.0, k_v2=10.844)
    a = analyze(g, 0.05, inertia_ratio=2.0, delay=1, warn=False)
    assert len(a.heading_poles) == 3 and math.isfinite(a.euler_damping_ratio)
    assert "1 step(s) late" in a.summary() and "speed |λ|max" in a.summary()
    inertia, mass = critical_ratios(Gains(k_v1=1.0, k_p=1.0, k_v2=40.0), 0.05, 1)
    assert 0 < inertia < math.inf and 0 < mass < math.inf


def test_a_model_named_two_ways_is_one_policy():
    by_path = parse_policy_spec("ppo:agents/pretrained/robust", "SimpleCarArrive-v0")
    assert (by_path.spec, by_path.label) == ("ppo:robust", "PPO (robust)")
    with pytest.raises(ValueError, match="given more than once"):
        RobustnessConfig(
            task="SimpleCarArrive-v0", policies=("ppo:robust", "ppo:agents/pretrained/robust")
        )
