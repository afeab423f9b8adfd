"""``simplecar tune`` and ``sweep`` say how far they are: a line per finished trial, with the
trials done out of the total, the best so far and the time left."""

from __future__ import annotations

import math
import re

import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments import study as study_module  # noqa: E402
from agents.experiments import sweep as sweep_module  # noqa: E402
from agents.experiments.storage import run_waiting  # noqa: E402
from agents.experiments.study import Progress, _duration  # noqa: E402
from agents.experiments.sweep import SweepConfig, _best_cell  # noqa: E402
from agents.experiments.tune import TuneConfig, tune  # noqa: E402

LINE = re.compile(r"trial (\d+) (complete|pruned|fail)( in [\d.]+ s)?: (\d+)/(\d+) done(.*)")


def test_durations_read_as_a_person_says_them():
    assert _duration(42.4) == "42 s"
    assert _duration(200) == "3 min 20 s"
    assert _duration(2 * 3600 + 5 * 60 + 9) == "2 h 05 min"


def test_a_law_study_prints_a_line_per_trial_with_the_best_so_far(tmp_path):
    lines: list[str] = []
    cfg = TuneConfig(policy="controller", study="p", n_trials=3, episodes=4, seed=0,
                     storage=str(tmp_path / "p.journal"), root=str(tmp_path))  # fmt: skip
    study = tune(cfg, say=lines.append)
    progress = [m for m in map(LINE.fullmatch, lines) if m]
    assert [int(m[4]) for m in progress] == [1, 2, 3]
    assert {int(m[5]) for m in progress} == {3}
    best = min(t.value for t in study.trials if t.value is not None)
    assert f"best {best:.4f} s" in lines[len(progress) - 1]
    assert progress[-1][6].endswith(", done")  # the last: nothing left to wait for
    assert all(", ETA " in m[6] for m in progress[:-1])
    assert lines[-1].startswith("study p: 3 trials finished")  # the summary still comes last


def test_the_eta_is_the_work_left_at_the_pace_so_far(monkeypatch):
    clock = iter([100.0, 160.0])  # the worker starts at 100 s; 60 s later, 2 trials are done
    monkeypatch.setattr(study_module.time, "monotonic", lambda: next(clock))
    done = [0]
    progress = Progress(None, 10, lambda _: done[0], lambda *_: None, say=lambda _: None)
    done[0] = 2
    assert progress.eta(2) == "ETA 4 min 00 s"  # 8 trials left at 30 s each
    assert progress.eta(10) == "done"


def test_drain_calls_back_after_each_trial_it_runs_and_a_skipped_one_says_nothing():
    study = optuna.create_study()
    study.enqueue_trial({"x": 1.0})
    study.enqueue_trial({"x": 2.0})
    seen: list[tuple[int, str]] = []
    lines: list[str] = []
    progress = Progress(study, 2, lambda s: len(s.trials) - len(s.get_trials(states=(
        optuna.trial.TrialState.WAITING,))), lambda *_: None, say=lines.append,
        skip=lambda t: t.params["x"] == 2.0)  # fmt: skip

    def objective(trial):
        return trial.suggest_float("x", 0.0, 3.0)

    def record(s, trial):
        seen.append((trial.number, trial.state.name))

    assert run_waiting(study, objective, [record, progress])
    assert run_waiting(study, objective, [record, progress])
    assert not run_waiting(study, objective, [record, progress])
    assert seen == [(0, "COMPLETE"), (1, "COMPLETE")]
    assert len(lines) == 1 and lines[0].startswith("trial 0 complete")


TASKS = ("SimpleCar-v0", "SimpleCarTour-v0", "SimpleCarArrive-v0")
# What a tuned run scores on each: a Tour cell takes about five times a SimpleCar-v0 cell.
TIMES = {("SimpleCar-v0", 0): 2.6, ("SimpleCar-v0", 1): 2.5, ("SimpleCarTour-v0", 0): 12.9,
         ("SimpleCarTour-v0", 1): 13.1}  # fmt: skip


def _cell_trial(task, seed, value=None):
    distributions = {"task": optuna.distributions.CategoricalDistribution(TASKS),
                     "seed": optuna.distributions.IntDistribution(0, 9)}  # fmt: skip
    state = optuna.trial.TrialState.COMPLETE if value is not None else optuna.trial.TrialState.FAIL
    params = {"task": task, "seed": seed}
    return optuna.trial.create_trial(
        params=params, distributions=distributions, value=value, state=state
    )


def test_a_sweeps_best_is_the_best_of_the_finished_cells_own_task():
    study = optuna.create_study()
    for (task, seed), value in TIMES.items():
        study.add_trial(_cell_trial(task, seed, value))
    tour = _cell_trial("SimpleCarTour-v0", 1, 13.1)
    # Not SimpleCar-v0's 2.5 s, which no Tour cell can ever beat: the Tour cells' best.
    assert _best_cell(study, tour) == "12.9000 s (SimpleCarTour-v0 seed 0)"
    assert (
        _best_cell(study, _cell_trial("SimpleCar-v0", 0, 2.6)) == "2.5000 s (SimpleCar-v0 seed 1)"
    )
    # A failed cell of a task with no finished cell yet has no best to show.
    assert _best_cell(study, _cell_trial("SimpleCarArrive-v0", 0)) is None


def test_each_sweep_progress_line_names_the_best_of_its_own_cells_task(tmp_path, monkeypatch):
    def scored(cfg, trial):  # the cell's score, without training it
        task = trial.suggest_categorical("task", list(cfg.tasks))
        return TIMES[task, trial.suggest_int("seed", 0, 2**32 - 1)]

    monkeypatch.setattr(sweep_module, "cell_objective", scored)
    cfg = SweepConfig(study="grid", tasks=TASKS[:2], seeds="0-1", episodes=1,
                      storage=str(tmp_path / "grid.journal"), root=str(tmp_path))  # fmt: skip
    lines: list[str] = []
    study = sweep_module.sweep(cfg, say=lines.append)
    progress = [m for m in map(LINE.fullmatch, lines) if m]
    assert len(progress) == 4
    best: dict[str, tuple[float, int]] = {}  # each task's best so far, as the cells finish
    for m in progress:
        params = study.trials[int(m[1])].params
        task, seed = params["task"], params["seed"]
        best[task] = min(best.get(task, (math.inf, -1)), (TIMES[task, seed], seed))
        value, best_seed = best[task]
        assert f"best {value:.4f} s ({task} seed {best_seed})" in m[6], m[0]
    # Every Tour cell's line shows a Tour time, though SimpleCar-v0's 2.5 s is lower.
    tours = [m[0] for m in progress if "SimpleCarTour-v0" in m[6]]
    assert len(tours) == 2 and all("best 12.9000 s" in line or "best 13.1000 s" in line
                                   for line in tours)  # fmt: skip
