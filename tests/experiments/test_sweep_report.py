"""``simplecar sweep`` (tasks × seeds as one shared study) and ``simplecar report``."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments.report import ReportConfig, estimates, report  # noqa: E402
from agents.experiments.storage import open_storage  # noqa: E402
from agents.experiments.sweep import SweepConfig, parse_seeds  # noqa: E402

TINY = ["--set", "total_timesteps=1024", "--set", "n_envs=8", "--set", "ppo.n_steps=64",
        "--set", "ppo.batch_size=256", "--set", "ppo.n_epochs=1", "--set", "eval_freq=1024",
        "--set", "checkpoint_freq=1024"]  # fmt: skip


def test_seed_ranges():
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("0,3, 7") == (0, 3, 7)
    assert parse_seeds("0-2,10") == (0, 1, 2, 10)
    for bad, message in [("4-0", "backwards"), ("0-2,1", "twice"), ("a", "like 0-9"),
                         ("", "like 0-9")]:  # fmt: skip
        with pytest.raises(ValueError, match=message):
            parse_seeds(bad)


def test_huge_seed_ranges_are_refused_before_any_list_is_built():
    import tracemalloc

    too_many = "names more than 10,000 seeds"
    cases = [("0-10000000000", "is above 4294967295"),  # was a MemoryError traceback
             ("0-30000000", too_many),  # was 2.8 GB and 8 s before the refusal
             ("0-4294967295", too_many), ("4294967296", "is above 4294967295"),
             ("9" * 5000, "is above 4294967295"),  # no int of 5,000 digits is built
             (",".join(map(str, range(10_001))), too_many),
             ("0-9999,0", "names a seed twice"),
             ("0-5000,5000-9000", "names a seed twice")]  # fmt: skip
    for text, message in cases:
        # Memory, not time (the machines are shared): expanding 0-30000000 first took 2.8 GB.
        tracemalloc.start()
        with pytest.raises(ValueError, match=message):
            parse_seeds(text)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < 20_000_000, (text[:20], peak)
    assert len(parse_seeds("0-9999")) == 10_000  # the most, still taken
    assert parse_seeds("4294967295") == (2**32 - 1,)
    assert parse_seeds("0007,3") == (7, 3)  # in the order given


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"tasks": ("SimpleCarGoal-v0",)}, "sweep takes the Box suite"),
        ({"tasks": ("SimpleCar-v0", "SimpleCar-v0")}, "given twice"),
        ({"overrides": ("seed=3",)}, "the grid sets it"),
        ({"overrides": ("ppo.nope=3",)}, "unknown key 'ppo.nope'"),
        ({"seeds": "3-1"}, "backwards"),
    ],
)
def test_bad_sweeps_are_refused_before_any_run(changes, message):
    with pytest.raises(ValueError, match=message):
        SweepConfig(**{"study": "s", **changes})


@pytest.mark.slow
def test_two_sweep_workers_share_the_grid_each_cell_once(tmp_path):
    from optuna.trial import TrialState

    storage = str(tmp_path / "grid.journal")
    args = ["--study", "grid", "--task", "SimpleCar-v0", "--task", "SimpleCarArrive-v0",
            "--seeds", "0-1", "--episodes", "20", "--storage", storage, "--root", str(tmp_path),
            *TINY]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    procs = [subprocess.Popen([sys.executable, "-m", "agents.experiments.sweep", *args],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for _ in range(2)]  # fmt: skip
    for p in procs:
        out, _ = p.communicate(timeout=300)
        assert p.returncode == 0, out[-3000:]
    trials = optuna.load_study(study_name="grid", storage=open_storage(storage)).trials
    done = [t for t in trials if t.state == TrialState.COMPLETE]
    cells = sorted((t.params["task"], t.params["seed"]) for t in done)
    assert cells == [("SimpleCar-v0", 0), ("SimpleCar-v0", 1), ("SimpleCarArrive-v0", 0),
                     ("SimpleCarArrive-v0", 1)]  # each cell run exactly once  # fmt: skip
    # Both workers may queue the grid at once; the copies step aside, run nothing.
    rest = [t for t in trials if t.state != TrialState.COMPLETE]
    assert all(t.state == TrialState.PRUNED and t.user_attrs["duplicate"] for t in rest)
    for task, seed in cells:
        assert (tmp_path / "grid" / f"{task}-seed{seed}" / "model.zip").is_file()
    # another grid under the same name is refused
    other = SweepConfig(study="grid", tasks=("SimpleCar-v0",), seeds="0-2", storage=storage,
                        root=str(tmp_path), overrides=tuple(TINY[1::2]))  # fmt: skip
    from agents.experiments.sweep import sweep

    with pytest.raises(ValueError, match="give another --study"):
        sweep(other)
    # and the report of it is written
    data = report(ReportConfig(studies=("grid",), storages=(storage,), out=str(tmp_path / "r"),
                               reps=200), say=lambda _: None)  # fmt: skip
    assert set(data["tasks"]) == {"SimpleCar-v0", "SimpleCarArrive-v0"}
    assert {p.name for p in (tmp_path / "r").iterdir()} == {"report.json", "report.md",
                                                             "report.png"}  # fmt: skip


@pytest.mark.slow
def test_a_grid_a_dead_creator_left_half_queued_is_completed(tmp_path):
    from optuna.trial import TrialState

    from agents.experiments.sweep import sweep

    storage = str(tmp_path / "half.journal")
    cfg = SweepConfig(study="half", tasks=("SimpleCar-v0",), seeds="0-2", episodes=10,
                      storage=storage, root=str(tmp_path), overrides=tuple(TINY[1::2]))  # fmt: skip
    study = optuna.create_study(study_name="half", storage=open_storage(storage))
    study.set_user_attr("simplecar", cfg.identity())
    study.enqueue_trial(cfg.cells[0])  # ... and the creator died
    study.enqueue_trial(cfg.cells[0])  # a cell queued twice by two workers at once
    sweep(cfg, say=lambda _: None)
    trials = optuna.load_study(study_name="half", storage=open_storage(storage)).trials
    done = sorted(t.params["seed"] for t in trials if t.state == TrialState.COMPLETE)
    assert done == [0, 1, 2]  # each cell once
    (dropped,) = [t for t in trials if t.state == TrialState.PRUNED]
    assert dropped.user_attrs["duplicate"] is True


def test_the_law_is_scored_on_the_runs_own_env_config():
    from agents.experiments.sweep import law_scores
    from simplecar_env.config import EnvConfig

    wide = law_scores("SimpleCar-v0", 20, EnvConfig(goal_radius=60.0))
    default = law_scores("SimpleCar-v0", 20, EnvConfig())
    assert wide["mean_time"] < default["mean_time"]  # a wider goal is reached sooner


# ---------------------------------------------------------------------------------------
# The estimators on a fixed small table


def _bootstrap(table: np.ndarray, stat, reps: int, seed: int) -> tuple[float, float]:
    """An independent stratified bootstrap: runs resampled within each task (column)."""
    rng = np.random.default_rng(seed)
    runs, tasks = table.shape
    values = []
    for _ in range(reps):
        pick = rng.integers(0, runs, size=(runs, tasks))
        values.append(stat(np.take_along_axis(table, pick, axis=0)))
    return float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))


def _iqm(x: np.ndarray) -> float:
    """The interquartile mean by hand: sort, drop the lowest and highest quarter, average."""
    flat = np.sort(np.ravel(x))
    cut = len(flat) // 4
    return float(np.mean(flat[cut : len(flat) - cut]))


def test_iqm_mean_and_intervals_match_hand_computed_values():
    # 8 seeds of one task: the middle four are 1.0, 1.1, 1.2, 1.3
    scores = np.array([0.2, 1.0, 1.2, 1.1, 1.5, 1.3, 0.9, 2.0])[:, None]
    e = estimates(scores, reps=4000, seed=0)
    assert e["iqm"][0] == pytest.approx((1.0 + 1.1 + 1.2 + 1.3) / 4)
    assert e["iqm"][0] == pytest.approx(_iqm(scores))
    assert e["mean"][0] == pytest.approx(9.2 / 8)
    assert e["p_beats_baseline"][0] == pytest.approx(5.5 / 8)  # five above 1, one tie (half)
    lo, hi = _bootstrap(scores, np.mean, 4000, 1)
    assert e["mean"][1] == pytest.approx(lo, abs=0.03) and e["mean"][2] == pytest.approx(
        hi, abs=0.03
    )
    lo, hi = _bootstrap(scores, _iqm, 4000, 1)
    assert e["iqm"][1] == pytest.approx(lo, abs=0.04) and e["iqm"][2] == pytest.approx(hi, abs=0.04)
    # ties with the baseline count half; identical runs have a zero-width interval
    flat = estimates(np.ones((5, 1)), reps=200, seed=0)
    assert flat["p_beats_baseline"] == [0.5, 0.5, 0.5]
    assert flat["iqm"] == [1.0, 1.0, 1.0]
    # two tasks: stratified, the IQM over all 2 × 4 values
    two = np.array([[1.0, 2.0], [1.2, 2.2], [1.4, 2.4], [1.6, 2.6]])
    assert estimates(two, reps=200, seed=0)["iqm"][0] == pytest.approx(_iqm(two))


def test_the_report_of_a_fixed_table_of_runs(tmp_path):
    from optuna.distributions import CategoricalDistribution, IntDistribution
    from optuna.trial import create_trial

    storage = str(tmp_path / "t.journal")
    study = optuna.create_study(study_name="t", storage=open_storage(storage))
    law = {"success_rate": 1.0, "mean_time": 3.0, "objective": 3.0}
    objectives = [2.5, 3.0, 2.0, 6.0]  # scores 1.2, 1.0, 1.5, 0.5
    for seed, value in enumerate(objectives):
        study.add_trial(create_trial(
            params={"task": "SimpleCar-v0", "seed": seed},
            distributions={"task": CategoricalDistribution(["SimpleCar-v0"]),
                           "seed": IntDistribution(0, 2**32 - 1)},
            value=value,
            user_attrs={"law": law, "success_rate": 1.0 if value < 6 else 0.5,
                        "mean_time": value if value < 6 else float("nan")},
        ))  # fmt: skip
    cfg = ReportConfig(studies=("t",), storages=(storage,), out=str(tmp_path / "out"), reps=500)
    data = report(cfg, say=lambda _: None)
    task = data["tasks"]["SimpleCar-v0"]
    assert task["runs"] == 4 and task["seeds"] == [0, 1, 2, 3]
    scores = [r["score"] for r in task["runs_table"]]
    assert scores == pytest.approx([1.2, 1.0, 1.5, 0.5])
    assert task["score"]["iqm"][0] == pytest.approx((1.0 + 1.2) / 2)
    assert task["score"]["mean"][0] == pytest.approx(4.2 / 4)
    assert task["score"]["p_beats_baseline"][0] == pytest.approx((1 + 0.5 + 1 + 0) / 4)
    saved = json.loads((tmp_path / "out" / "report.json").read_text())  # strict JSON, no NaN
    assert saved["tasks"]["SimpleCar-v0"]["runs_table"][3]["mean_time_s"] is None
    # the mean time over the three runs that arrived, not NaN for all
    assert task["mean_time_s"]["runs"] == 3
    assert task["mean_time_s"]["mean"][0] == pytest.approx((2.5 + 3.0 + 2.0) / 3)
    profile = saved["performance_profile"]
    at_one = profile["fraction_above"][profile["tau"].index(1.0)]
    assert at_one == pytest.approx(2 / 4)  # 1.2 and 1.5 exceed the law
    md = (tmp_path / "out" / "report.md").read_text()
    assert "| SimpleCar-v0 | 4 | 1.100" in md
    with pytest.raises(ValueError, match="no study 'none'"):
        report(ReportConfig(studies=("none",), storages=(storage,), out=str(tmp_path / "x")))


def _fixed_study(path, name, task, objectives):
    from optuna.distributions import CategoricalDistribution, IntDistribution
    from optuna.trial import create_trial

    study = optuna.create_study(study_name=name, storage=open_storage(str(path)))
    law = {"success_rate": 1.0, "mean_time": 3.0, "objective": 3.0}
    for seed, value in enumerate(objectives):
        study.add_trial(create_trial(
            params={"task": task, "seed": seed},
            distributions={"task": CategoricalDistribution([task]),
                           "seed": IntDistribution(0, 2**32 - 1)},
            value=value, user_attrs={"law": law, "success_rate": 1.0, "mean_time": value},
        ))  # fmt: skip


def test_a_report_sets_several_studies_side_by_side(tmp_path):
    a, b = tmp_path / "a.journal", tmp_path / "b.journal"
    _fixed_study(a, "short", "SimpleCar-v0", [2.5, 3.0])
    _fixed_study(b, "long", "SimpleCarTour-v0", [2.0, 1.5, 3.0])
    cfg = ReportConfig(studies=("short", "long"), storages=(str(a), str(b)),
                       out=str(tmp_path / "out"), reps=200)  # fmt: skip
    data = report(cfg, say=lambda _: None)
    assert list(data["tasks"]) == ["SimpleCar-v0", "SimpleCarTour-v0"]
    assert data["tasks"]["SimpleCarTour-v0"]["runs"] == 3
    assert data["all_tasks"]["runs_per_task"] == 2
    assert [s["study"] for s in data["studies"]] == ["short", "long"]
    assert "study short + long" in (tmp_path / "out" / "report.md").read_text()
    # A task in two studies is ambiguous; storages must pair with the studies.
    _fixed_study(b, "again", "SimpleCar-v0", [2.0])
    with pytest.raises(ValueError, match="SimpleCar-v0 has runs in both study 'short' and"):
        report(ReportConfig(studies=("short", "again"), storages=(str(a), str(b)),
                            out=str(tmp_path / "x")), say=lambda _: None)  # fmt: skip
    with pytest.raises(ValueError, match="one per --study"):
        ReportConfig(studies=("a", "b", "c"), storages=("x", "y"))
    with pytest.raises(ValueError, match="at least one"):
        ReportConfig()
    typo = tmp_path / "typo.journal"
    with pytest.raises(ValueError, match="no journal file"):
        report(ReportConfig(studies=("short",), storages=(str(typo),), out=str(tmp_path / "y")))
    assert not typo.exists()  # a report reads; it never creates a storage
