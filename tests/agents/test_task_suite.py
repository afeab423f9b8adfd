"""The task suite from the tools' side: laws per task, specs, the benchmark and its bounds."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import ship

from agents.bounds import least_steps
from agents.evaluate import evaluate
from agents.evaluation.benchmark import BenchmarkConfig, benchmark, lower_bounds
from agents.evaluation.specs import parse_policy_spec
from agents.policies.gains import Gains
from agents.policies.law import ProportionalDampingController
from agents.policies.potential import Avoidance, PotentialFieldController
from agents.suite import law_entry, load_presets, make_controller, shipped_dir, suite_entry
from simplecar_env.arrive import ArriveConfig
from simplecar_env.obstacles import ObstaclesConfig
from simplecar_env.tasks import TASK_IDS, task_of

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("task", TASK_IDS)
def test_every_task_ships_the_four_presets_and_its_user_copy(task):
    presets = load_presets(task=task)
    assert list(presets) == ["critically_damped", "underdamped", "oscillating", "tuned"]
    packaged = ROOT / law_entry(task).presets_file
    assert (ROOT / "configs" / packaged.name).read_text() == packaged.read_text()


@pytest.mark.parametrize("task", TASK_IDS)
def test_the_tuned_law_of_each_task_reaches_its_goals(task):
    law = make_controller("tuned", task)
    assert type(law) is law_entry(task).law
    result = evaluate(law, 200, seed=0, task=task)
    # A regression guard: measured 100 % on Arrive and Tour, 99.5 % on Obstacles (1 of 200
    # missed); 98 % allows three more misses, not a law that stopped working.
    assert result.success_rate >= 0.98, (task, result.success_rate)


def test_the_retuned_arrive_law_beats_simplecar_v0s_gains_on_arrive():
    cfg = ArriveConfig()
    reach_tuned = ProportionalDampingController(load_presets()["tuned"], cfg)
    arrive_tuned = make_controller("tuned", "SimpleCarArrive-v0")
    slow = evaluate(reach_tuned, 200, seed=0, task="SimpleCarArrive-v0")
    fast = evaluate(arrive_tuned, 200, seed=0, task="SimpleCarArrive-v0")
    assert slow.success.all() and fast.success.all()
    # k_v1 = 1.125 gives the approach ζ = √k_v1 / 2 = 0.53: it overshoots and comes back.
    # Measured 0.61 of the time (deterministic float64 law); 0.7 is the guard, with room for
    # rounding drift but none for losing the retuned gains.
    assert fast.mean_time_to_goal < 0.7 * slow.mean_time_to_goal


def test_the_potential_field_turns_away_and_brakes_for_an_obstacle_ahead():
    cfg = ObstaclesConfig()
    law = PotentialFieldController(Gains(6.0, 225.0, 30.0), cfg, avoidance=Avoidance())
    obs = np.zeros(8 + cfg.num_rays, dtype=np.float32)
    obs[2], obs[4], obs[6] = 1.0, 100.0, 300.0  # heading +x at 100 cm/s, the goal 300 cm ahead
    obs[8:] = 1.0
    free = law.forces(obs)
    assert free[1] == 0.0 and free[0] > 0.0  # nothing in the way: straight on, speeding up
    blocked = obs.copy()
    blocked[8], blocked[9] = 40.0 / cfg.ray_range, 50.0 / cfg.ray_range  # ahead, and ahead-left
    f, tau = law.forces(blocked)
    assert tau < 0.0  # turns right, away from the readings on the left
    assert f < 0.0  # 25 cm of clearance allows 25 cm/s: it brakes
    with pytest.raises(ValueError, match="shape"):
        law.forces(obs[:10])
    with pytest.raises(ValueError, match="repulsion"):
        Avoidance(repulsion=-1.0)


def test_least_steps_count_the_envs_own_euler_steps():
    a, vmax, dt = 200.0, 200.0, 0.05
    # From rest a step moves by the speed before it: 0, 0.5, 1.0, ... cm, 0.25·n(n − 1) in all.
    assert least_steps(np.array([0.0, 0.5, 100.0, 106.0]), a, vmax, dt).tolist() == [1, 2, 21, 22]
    # Past v_max = 200 cm/s (from step 20) it adds 10 cm a step.
    assert least_steps(np.array([95.0 + 10 * 30]), a, vmax, dt).tolist() == [50]
    # Ending at no more than v_end: the speed profile also has to come down in time.
    assert least_steps(np.array([100.0]), a, vmax, dt, v_end=0.0)[0] > 21
    # It is what the env does: full force from rest along the heading.
    import gymnasium as gym

    env = gym.make("SimpleCar-v0")  # the goal circle, radius 20, begins 100 cm ahead
    env.reset(options={"start": [0, 0, 0, 0, 0], "goal": [120.0, 0.0]})
    steps = 1
    while not env.step(np.array([1.0, 0.0], dtype=np.float32))[2]:
        steps += 1
    assert steps == least_steps(np.array([100.0]), a, vmax, dt)[0] == 21


@pytest.mark.parametrize("task", TASK_IDS)
def test_lower_bounds_lie_below_what_the_law_drives(task):
    cfg = task_of(task).config_class()
    result = evaluate(make_controller("tuned", task), 100, seed=0, task=task)
    bounds = lower_bounds(task, cfg, result)
    if suite_entry(task).lower_bound is None:  # a task whose suite entry names no bound
        assert bounds is None
        return
    bound = np.array(bounds["per_episode"])
    assert np.all(bound[result.success] <= result.time[result.success] + 1e-9)
    assert np.all(bound > 0.0)


def test_specs_and_models_belong_to_their_task(tiny_ppo):
    for task in TASK_IDS:
        assert parse_policy_spec("controller", task).task == task
        if shipped_dir("ppo", task) is None:  # no model ships: `ppo` alone names none
            with pytest.raises(ValueError, match="no PPO model ships"):
                parse_policy_spec("ppo", task)
            continue
        spec = parse_policy_spec("ppo", task)
        assert spec.shipped and Path(spec.target) == shipped_dir("ppo", task)
    # A model trained on SimpleCar-v0 is refused where another task is compared.
    spec = parse_policy_spec(f"ppo:{tiny_ppo}", "SimpleCarTour-v0")
    with pytest.raises(ValueError, match="trained on SimpleCar-v0, not SimpleCarTour-v0"):
        spec.load()


@pytest.mark.slow
def test_benchmark_writes_every_tasks_compare_summary_and_the_table(tmp_path):
    out = tmp_path / "bench"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # matplotlib font cache notices on a fresh machine
        data = benchmark(BenchmarkConfig(episodes=30, out=str(out), plots=False), echo_=None)
    assert list(data["tasks"]) == list(TASK_IDS)
    saved = json.loads((out / "benchmark.json").read_text())
    keys = ["tasks", "lower_bounds", "time_ratio", "time_vs_planner", "config", "seconds",
            "notes", "versions"]  # fmt: skip
    assert list(saved) == keys and saved["notes"] == []
    for task in TASK_IDS:
        summary = json.loads((out / task / "summary.json").read_text())
        assert saved["tasks"][task] == summary  # the task's compare summary, as it wrote it
        specs = list(summary["policies"])
        assert specs[0] == "controller:tuned"
        assert saved["time_ratio"][task]["controller:tuned"] == 1.0
        assert specs[-1].startswith("mpc:")  # the planner, the reference of the last column
        assert saved["time_vs_planner"][task][specs[-1]] == 1.0
        if suite_entry(task).lower_bound is not None:  # a task's entry may name none
            assert saved["lower_bounds"][task]["time_to_goal_s"]["mean"] > 0
    table = (out / "benchmark.md").read_text()
    assert "| time vs law | time vs MPC |" in table
    for task in TASK_IDS:
        assert f"| {task} | tuned |" in table
    bare = benchmark(BenchmarkConfig(episodes=5, out=str(tmp_path / "bare"), plots=False,
                                     planner=False), echo_=None)  # fmt: skip
    assert bare["time_vs_planner"] == {}
    assert "MPC" not in (tmp_path / "bare" / "benchmark.md").read_text()
    with pytest.raises(ValueError, match="task must be one of"):
        BenchmarkConfig(tasks=("CartPole-v1",))


@pytest.mark.slow
def test_compare_and_record_take_a_task_on_the_command_line(tmp_path, capsys):
    from agents import cli

    out = tmp_path / "cmp"
    code = cli.main(["compare", "--task", "SimpleCarObstacles-v0", "--episodes", "12",
                     "--policy", "controller:tuned", "--policy", "controller:oscillating",
                     "--out", str(out), "--no-gif"])  # fmt: skip
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    entry = summary["policies"]["controller:tuned"]
    # The task's own failure: collisions are counted apart from timeouts.
    assert {"out_of_bounds", "collision", "timed_out"} <= set(entry)
    assert summary["parameters"]["episodes"] == 12 and (out / "trajectories.png").is_file()
    config = (out / "config.yaml").read_text()
    assert "task: SimpleCarObstacles-v0" in config and "num_obstacles: 8" in config
    video = tmp_path / "tour.gif"
    code = cli.main(["record", "--task", "SimpleCarTour-v0", "--policy", "controller:tuned",
                     "--episodes", "1", "--out", str(video)])  # fmt: skip
    assert code == 0 and video.stat().st_size > 0
    assert "goal in" in capsys.readouterr().out
    code = cli.main(["compare", "--task", "CartPole-v1", "--out", str(tmp_path / "x")])
    assert code == 2 and "task must be one of" in capsys.readouterr().err


def test_the_potential_field_law_takes_its_config_in_any_form_and_its_own_presets(tmp_path):
    gains = load_presets(task="SimpleCarObstacles-v0")["tuned"]
    assert PotentialFieldController.from_preset("tuned").gains == gains
    path = tmp_path / "env.yaml"
    path.write_text("num_rays: 8\n")
    for config in ({"num_rays": 8}, path, ObstaclesConfig(num_rays=8)):
        law = PotentialFieldController(gains, config)
        assert law.config.num_rays == 8 and law.forces(np.ones(16)).shape == (2,)


def test_benchmark_checks_every_folder_first_and_notes_a_missing_model(tmp_path, monkeypatch):
    from agents.layouts import RUN_MARKER

    out = tmp_path / "bench"
    (out / "SimpleCarObstacles-v0").mkdir(parents=True)
    (out / "SimpleCarObstacles-v0" / RUN_MARKER).write_text("")  # a train run owns it
    config = BenchmarkConfig(episodes=5, out=str(out), plots=False,
                             tasks=("SimpleCar-v0", "SimpleCarObstacles-v0"))  # fmt: skip
    with pytest.raises(ValueError, match="run folder"):
        benchmark(config, echo_=None)
    assert not (out / "SimpleCar-v0").exists()  # refused before any task ran
    ship(monkeypatch, "SimpleCarTour-v0", tmp_path / "none")
    data = benchmark(BenchmarkConfig(episodes=5, out=str(tmp_path / "b2"), plots=False,
                                     tasks=("SimpleCarTour-v0",)), echo_=None)  # fmt: skip
    assert list(data["tasks"]["SimpleCarTour-v0"]["policies"]) == ["controller:tuned", "mpc:long"]
    assert "no shipped PPO model" in data["notes"][0]
    assert data["notes"][0] in (tmp_path / "b2" / "benchmark.md").read_text()


def test_a_model_is_refused_on_an_env_config_of_another_observation_size(tmp_path):
    spec = parse_policy_spec("ppo", "SimpleCarObstacles-v0")
    with pytest.raises(ValueError, match=r"observations of shape \(24,\).*gives \(16,\)"):
        spec.load(ObstaclesConfig(num_rays=8))


def test_episode_files_keep_collisions_and_layouts_and_tours_have_sane_path_ratios(tmp_path):
    from agents.evaluation.compare.config import CompareConfig
    from agents.evaluation.compare.runner import compare

    run = compare(CompareConfig(task="SimpleCarObstacles-v0", episodes=20, out=str(tmp_path / "o"),
                                policies=("controller:tuned",), plots=False, gif=False),
                  echo=None, show_table=False)  # fmt: skip
    data = np.load(tmp_path / "o" / "episodes.npz")
    assert data["layouts"].shape == (20, 24) and data["p0_collision"].dtype == bool
    assert np.array_equal(data["p0_collision"], run.runs[0].result.collision)
    assert run.summary["parameters"]["task"] == "SimpleCarObstacles-v0"
    tour = compare(CompareConfig(task="SimpleCarTour-v0", episodes=20, out=str(tmp_path / "t"),
                                 policies=("controller:tuned",), plots=False, gif=False),
                   echo=None, show_table=False)  # fmt: skip
    ratio = tour.summary["policies"]["controller:tuned"]["path_ratio"]["value"]
    assert 1.0 <= ratio < 1.5  # against the route through every waypoint


def test_a_task_without_a_suite_entry_runs_with_the_defaults(tmp_path, monkeypatch):
    """A task registered in the env and nowhere else: the reach law on SimpleCar-v0's presets,
    no shipped model, no lower bound; compare and the benchmark still run it."""
    from agents import suite
    from agents.evaluation.compare import CompareConfig, compare

    task = "SimpleCarTour-v0"
    # A new dict, not delitem: undoing that would put the entry back last, and a later test
    # that lists the suite (the rl-zoo files' order) would see another order.
    monkeypatch.setattr(suite, "SUITE", {k: v for k, v in suite.SUITE.items() if k != task})
    entry = suite.suite_entry(task)
    assert entry == suite.SuiteEntry() and entry.presets_file == "agents/data/controller.yaml"
    assert shipped_dir("ppo", task) is None and load_presets(task=task) == load_presets()
    assert type(make_controller("tuned", task)) is ProportionalDampingController
    run = compare(CompareConfig(task=task, episodes=4, out=str(tmp_path / "c"), plots=False,
                                gif=False), echo=None)  # fmt: skip
    assert all(p.startswith("controller:") for p in run.summary["policies"])
    data = benchmark(BenchmarkConfig(episodes=4, out=str(tmp_path / "b"), plots=False,
                                     tasks=(task,)), echo_=None)  # fmt: skip
    assert task not in data["lower_bounds"]
