import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ship

from agents import cli
from agents.evaluate import EvalResult, evaluate
from agents.evaluation import specs as policies
from agents.evaluation.compare import CompareConfig, compare
from agents.evaluation.compare.cli import add_arguments, config_from_args
from agents.evaluation.compare.config import default_policies, output_files, resolve
from agents.evaluation.compare.figures import GIF_SCREEN_SIZE
from agents.evaluation.compare.metrics import (
    SHOWCASE,
    gif_picks,
    goal_bearings,
    paired_metrics,
    pick_showcase,
    policy_metrics,
)
from agents.policies.law import ProportionalDampingController
from simplecar_env.config import EnvConfig

EPISODES = 20
ROOT = Path(__file__).resolve().parents[3]
ENV = EnvConfig()


@pytest.fixture(scope="module")
def full_run(tmp_path_factory, tiny_ppo):
    """One compare run with every output: two law presets and the tiny PPO model."""
    out = tmp_path_factory.mktemp("compare")
    config = CompareConfig(
        episodes=EPISODES,
        policies=("controller:critically_damped", "controller:tuned", f"ppo:{tiny_ppo}"),
        out=str(out),
        gif_episodes=1,
    )
    return compare(config, echo=None, show_table=False), out


def _in(ci, lo=-math.inf, hi=math.inf):
    return ci[0] is not None and lo <= ci[0] <= ci[1] <= hi


@pytest.mark.slow
def test_compare_writes_every_file_with_sane_values(full_run, tiny_ppo):
    run, out = full_run
    for name in output_files(run.config):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*tmp*"))  # no temp files left behind

    summary = json.loads((out / "summary.json").read_text())
    p = summary["parameters"]
    assert (p["episodes"], p["seed"], p["baseline"]) == (
        EPISODES,
        0,
        "controller:critically_damped",
    )
    assert p["paired_references"] == ["controller:critically_damped", "controller:tuned"]
    assert p["env"] == ENV.to_dict()
    assert summary["versions"]["gymnasium"] and summary["versions"]["stable-baselines3"]
    assert list(summary["policies"]) == [
        "controller:critically_damped",
        "controller:tuned",
        f"ppo:{tiny_ppo}",
    ]
    law = summary["policies"]["controller:critically_damped"]
    assert law["success"]["rate"] > 0.9  # the law reaches all of these (100 % of 1,000 too)
    for entry in summary["policies"].values():
        s, t = entry["success"], entry["time_to_goal_s"]
        assert entry["episodes"] == EPISODES
        assert s["count"] + entry["out_of_bounds"] + entry["timed_out"] == EPISODES
        assert 0.0 <= s["ci"][0] <= s["rate"] <= s["ci"][1] <= 1.0
        assert _in(entry["control_effort"]["ci"], 0.0, 2.0)  # ‖u‖² of a clipped 2-vector
        if s["count"]:
            dt, limit = ENV.car.dt, ENV.max_episode_steps * ENV.car.dt
            assert dt <= t["mean"] <= limit and _in(t["mean_ci"], dt, limit)
            assert t["mean_ci"][0] <= t["mean"] <= t["mean_ci"][1]
            assert t["median_ci"][0] <= t["median"] <= t["median_ci"][1]
            assert entry["path_ratio"]["value"] >= 1.0  # nothing beats the straight line
        else:
            assert t["mean"] is None and entry["path_ratio"]["value"] is None
        fail = entry["final_distance_failures_cm"]
        if fail["n"]:
            assert fail["value"] > ENV.goal_radius
        else:
            assert fail["value"] is None
    for ref in p["paired_references"]:
        assert law["paired"][ref] is None or law["paired"][ref]["n"] <= EPISODES
    crit_vs_tuned = summary["policies"]["controller:tuned"]["paired"][
        "controller:critically_damped"
    ]
    assert crit_vs_tuned["n"] == law["success"]["count"]
    assert _in(crit_vs_tuned["ci"])
    assert crit_vs_tuned["ci"][0] <= crit_vs_tuned["mean_diff_s"] <= crit_vs_tuned["ci"][1]

    md = (out / "summary.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith("| ")]
    for label in ("critically_damped", "tuned", f"PPO ({tiny_ppo.name})"):
        assert any(r.startswith(f"| {label} |") for r in rows)
    assert rows[0].count("|") == rows[1].count("|") == rows[2].count("|")
    rerun = CompareConfig.from_yaml(out / "config.yaml")
    assert rerun.env == ENV.to_dict() and rerun.policies == run.config.policies
    assert (rerun.episodes, rerun.seed, rerun.out) == (EPISODES, 0, str(out))


@pytest.mark.slow
def test_compare_pictures_and_gif(full_run):
    from PIL import Image

    _, out = full_run
    for name, min_size in (("trajectories.png", (900, 900)), ("time_to_goal.png", (900, 400))):
        with Image.open(out / name) as im:
            assert im.format == "PNG" and im.size >= min_size, name
            assert np.asarray(im.convert("L")).std() > 5  # not blank
    with Image.open(out / "compare.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 5
        assert gif.size == (2 * GIF_SCREEN_SIZE, GIF_SCREEN_SIZE + 32)
    assert (out / "compare.gif").stat().st_size < 1_000_000


@pytest.mark.slow
def test_compare_drives_the_evaluators_episodes(full_run):
    """compare's per-episode numbers are evaluate()'s, on the seeds it says it used."""
    run, out = full_run
    data = np.load(out / "episodes.npz")
    assert list(data["specs"]) == [pr.spec.spec for pr in run.runs]
    assert np.array_equal(data["seeds"], np.arange(EPISODES))
    ref = evaluate(ProportionalDampingController.from_preset("critically_damped"), EPISODES, 0)
    assert np.array_equal(data["p0_time"], ref.time)
    assert np.array_equal(data["p0_success"], ref.success)
    assert np.array_equal(data["starts"], ref.starts)
    # Every policy drove the same starts and goals.
    for pr in run.runs:
        assert np.array_equal(pr.result.starts, ref.starts)
        assert np.array_equal(pr.result.goals, ref.goals)


def test_default_set_without_the_shipped_model_runs_the_presets(tmp_path, monkeypatch, capsys):
    missing = tmp_path / "pretrained"
    ship(monkeypatch, "SimpleCar-v0", missing)
    out = tmp_path / "out"
    code = cli.main(["compare", "--episodes", "5", "--out", str(out), "--no-plots", "--no-gif"])
    assert code == 0
    stdout = capsys.readouterr().out
    notice = [line for line in stdout.splitlines() if "shipped PPO model not found" in line]
    assert len(notice) == 1 and str(missing / "model.zip") in notice[0]
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["policies"]) == [s for s in default_policies() if s != "ppo"]
    assert summary["notes"] == [notice[0]]
    assert not (out / "trajectories.png").exists() and not (out / "compare.gif").exists()


@pytest.mark.parametrize("spec", ["ppo:{tmp}/no-such-run", "ppo"])
def test_explicit_missing_model_is_an_error(tmp_path, monkeypatch, capsys, spec):
    ship(monkeypatch, "SimpleCar-v0", tmp_path / "pretrained")
    spec = spec.format(tmp=tmp_path)
    out = tmp_path / "out"
    code = cli.main(["compare", "--policy", "controller", "--policy", spec, "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert "PPO model not found" in err
    assert str(tmp_path / ("no-such-run" if spec != "ppo" else "pretrained")) in err
    assert not out.exists()  # failed before writing anything


@pytest.mark.parametrize(
    ("spec", "words"),
    [("ddpg:x.zip", ["unknown policy kind", "controller", "ppo", "sac"]),
     ("controller:fast", ["unknown controller preset", "critically_damped", "tuned"])],
)  # fmt: skip
def test_unknown_spec_is_a_clear_error(tmp_path, capsys, spec, words):
    code = cli.main(["compare", "--policy", spec, "--out", str(tmp_path / "out")])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("simplecar compare: error:")
    for word in words:
        assert word in err


def test_config_validation_names_the_field():
    for field, value in [
        ("episodes", 0),
        ("episodes", 1.5),
        ("seed", -1),
        ("trajectory_panels", 10),
        ("gif", "yes"),
        ("bootstrap_resamples", 0),
    ]:
        with pytest.raises(ValueError, match=f"CompareConfig.{field}"):
            CompareConfig(**{field: value})
    with pytest.raises(ValueError, match="more than once"):
        CompareConfig(policies=("controller", "controller:critically_damped"))
    with pytest.raises(ValueError, match="CompareConfig.baseline"):
        CompareConfig(baseline="dqn")
    with pytest.raises(ValueError, match=r"unknown CompareConfig key\(s\) \['episode'\]"):
        CompareConfig.from_dict({"episode": 10})


def test_shipped_yaml_is_the_defaults_and_flags_override_it(tmp_path):
    assert CompareConfig.from_yaml(ROOT / "configs" / "compare.yaml") == CompareConfig()
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({"episodes": 50, "gif": False, "policies": ["controller"]}))
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--config", str(path), "--episodes", "7", "--no-plots"])
    config = config_from_args(args)
    assert (config.episodes, config.gif, config.plots) == (7, False, False)
    assert config.policies == ("controller",)
    assert config_from_args(parser.parse_args([])) == CompareConfig()


def test_baseline_outside_the_set_is_added_first():
    config = CompareConfig(policies=("controller:tuned",), baseline="controller:oscillating")
    specs = [s.spec for s in config.policy_specs()]
    assert specs == ["controller:oscillating", "controller:tuned"]
    assert config.paired_references(specs) == [
        "controller:oscillating",
        "controller:tuned",
    ]


def test_resolve_is_the_whole_run_as_data_and_writes_nothing(tmp_path):
    out = tmp_path / "r"
    config = CompareConfig(
        policies=("controller:tuned",), baseline="controller:oscillating", out=str(out), gif=False
    )
    plan = resolve(config)
    specs = ("controller:oscillating", "controller:tuned")
    assert tuple(s.spec for s in plan.specs) == specs
    assert plan.labels == ("oscillating", "tuned")
    assert (plan.baseline, plan.paired_references) == (specs[0], specs)
    assert plan.env_config == config.env_config() and plan.out == out
    assert plan.files == tuple(output_files(config)) and plan.notes == ()
    assert plan.resolved == config.resolved(list(specs))  # what config.yaml holds
    with pytest.raises(AttributeError):
        plan.baseline = "controller"  # type: ignore[misc]  # frozen
    assert not out.exists()


def test_goal_bearings_known_values():
    starts = np.array(
        [[0, 0, 0, 0, 0], [0, 0, np.pi / 2, 0, 0], [0, 0, 0, 0, 0], [5, 5, np.pi, 0, 0]]
    )
    goals = np.array([[0, 100], [100, 0], [-100, 0], [105, 5]], dtype=float)
    assert goal_bearings(starts.astype(float), goals) == pytest.approx([90, -90, 180, 180])


def test_pick_showcase_finds_each_wanted_bearing():
    # For every panel one exact (bearing, distance) match, hidden among decoys 20° off.
    exact = [(b, d) for _, b, d in SHOWCASE]
    decoys = [(b + off, 350.0) for b, _ in exact for off in (-20.0, 20.0)]
    cases = decoys[:7] + exact + decoys[7:]
    bearing = np.deg2rad([b for b, _ in cases])
    dist = np.array([d for _, d in cases])
    goals = np.stack([dist * np.cos(bearing), dist * np.sin(bearing)], axis=1)
    starts = np.zeros((len(cases), 5))
    picks = pick_showcase(starts, goals)
    assert [name for name, _ in picks] == [name for name, _, _ in SHOWCASE]
    assert [k for _, k in picks] == list(range(7, 7 + len(exact)))
    assert len(pick_showcase(starts[:4], goals[:4], 9)) == 4
    assert gif_picks(picks, 2) == [dict(picks)["behind"], dict(picks)["left"]]


def _result(success, time, **extra):
    n = len(success)
    fields = {
        "seed": 0,
        "success": np.asarray(success, dtype=bool),
        "out_of_bounds": np.zeros(n, dtype=bool),
        "steps": np.round(np.asarray(time) / 0.05).astype(int),
        "time": np.asarray(time, dtype=float),
        "returns": np.zeros(n),
        "path_length": np.full(n, 300.0),
        "straight_line": np.full(n, 200.0),
        "final_distance": np.where(success, 15.0, 80.0),
        "control_effort": np.full(n, 0.5),
        "starts": np.zeros((n, 5)),
        "goals": np.tile([[100.0, 0.0]], (n, 1)),
    }
    fields.update(extra)
    return EvalResult(**fields)


def test_policy_and_paired_metrics_on_known_numbers():
    base = _result([True, True, True, False], [2.0, 3.0, 4.0, 20.0])
    fast = _result([True, True, False, True], [1.5, 2.5, 20.0, 3.0])
    m = policy_metrics(fast, goal_radius=20.0)
    assert m["success"]["count"] == 3 and m["timed_out"] == 1
    assert m["time_to_goal_s"]["mean"] == pytest.approx((1.5 + 2.5 + 3.0) / 3)
    assert m["path_ratio"]["value"] == pytest.approx(300.0 / 180.0)
    assert m["final_distance_failures_cm"]["value"] == 80.0
    assert m["control_effort"]["ci"] == [0.5, 0.5]
    p = paired_metrics(fast, base)
    assert p["n"] == 2 and p["mean_diff_s"] == pytest.approx(-0.5)
    assert p["ci"] == pytest.approx([-0.5, -0.5])
    assert (p["faster_share"], p["slower_share"]) == (1.0, 0.0)
    assert (p["only_policy_solves"], p["only_baseline_solves"]) == (1, 1)
    assert p["by_goal_bearing"]["ahead"]["n"] == 2  # every goal is dead ahead here
    assert p["by_goal_bearing"]["behind"]["n"] == 0
    other = _result([True] * 4, [1.0] * 4, goals=np.tile([[0.0, 100.0]], (4, 1)))
    with pytest.raises(ValueError, match="same episodes"):
        paired_metrics(other, base)


@pytest.mark.slow
def test_python_dash_m_runs_a_comparison(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "agents.evaluation.compare", "--episodes", "5",
         "--policy", "controller:tuned", "--policy", "controller:oscillating",
         "--no-gif", "--no-plots", "--out", "out"],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["policies"]
    assert "tuned" in proc.stdout and "oscillating" in proc.stdout
    # the same numbers as an in-process evaluation of the same five episodes
    for name in ("tuned", "oscillating"):
        law = evaluate(policies.parse_policy_spec(f"controller:{name}").load(), episodes=5)
        row = summary[f"controller:{name}"]
        assert row["episodes"] == 5 and row["success"]["count"] == int(law.success.sum())
        # summary.json rounds times to 0.01 s: half of that is the most they can differ
        assert row["time_to_goal_s"]["mean"] == pytest.approx(law.mean_time_to_goal, abs=0.005)
