"""``simplecar tune`` and ``sweep`` say how far they are: a line per finished trial, with the
trials done out of the total, the best so far and the time left."""

from __future__ import annotations

import re

import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments import study as study_module  # noqa: E402
from agents.experiments.storage import run_waiting  # noqa: E402
from agents.experiments.study import Progress, _duration  # noqa: E402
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
    progress = Progress(None, 10, lambda _: done[0], lambda _: None, say=lambda _: None)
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
        optuna.trial.TrialState.WAITING,))), lambda _: None, say=lines.append,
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
