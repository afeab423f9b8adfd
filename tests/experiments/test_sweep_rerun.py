"""Rerunning ``simplecar sweep`` finishes every cell without a finished run, resuming its
folder: a cell whose workers died more often than Optuna retries it is not lost for good."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments.report import ReportConfig, report  # noqa: E402
from agents.experiments.storage import (  # noqa: E402
    HEARTBEAT_KEY,
    MAX_RETRY,
    claim,
    open_storage,
)
from agents.experiments.sweep import (  # noqa: E402
    SweepConfig,
    _cell,
    _queue_missing,
    run_cells,
    sweep,
    unfinished,
)

ROOT = Path(__file__).resolve().parents[2]

# Four rollouts of 8 × 64 steps, a checkpoint after each second one: a worker killed after
# the first checkpoint leaves a run folder to resume from.
TINY = ("total_timesteps=4096", "n_envs=8", "ppo.n_steps=64", "ppo.batch_size=256",
        "ppo.n_epochs=1", "eval_freq=4096", "checkpoint_freq=1024")  # fmt: skip

# A sweep worker that SIGKILLs itself the moment its first checkpoint past the start is on
# disk: killed mid-run whatever the machine's load, never after the run has finished. Only
# the test's worker process is changed; what it runs is the command a user runs.
KILLED_AFTER_FIRST_CHECKPOINT = """
import os, signal, sys
from agents.sb3.callbacks import RunCheckpointCallback
save = RunCheckpointCallback._save
def _save(self):
    save(self)
    if self.num_timesteps > 0:
        os.kill(os.getpid(), signal.SIGKILL)
RunCheckpointCallback._save = _save
from agents.cli import main
sys.exit(main(["sweep", *sys.argv[1:]]))
"""


def _die(study, trial_id):
    """What a worker's death does to its trial: the next worker fails it as stale and
    Optuna's retry callback queues it again, or not once its retries are spent."""
    from optuna.storages import RetryHeartbeatStaleTrialCallback
    from optuna.trial import TrialState

    storage = study._storage
    storage.set_trial_state_values(trial_id, state=TrialState.FAIL)
    with warnings.catch_warnings():  # the retry callback is "experimental" since Optuna 2.8
        warnings.simplefilter("ignore")
        RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRY)(study, storage.get_trial(trial_id))


def _claim_waiting(study, cell):
    """Claim the cell's waiting trial, as a worker does; its id."""
    from optuna.trial import TrialState

    for t in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        if (t.system_attrs.get("fixed_params") or t.params) == cell:
            assert claim(study._storage, t._trial_id)
            return t._trial_id
    raise AssertionError(f"no waiting trial of {cell}")


def _dead_past_its_retries(study, cell):
    """The cell run and killed 1 + MAX_RETRY times: every copy FAIL, none waiting."""
    study.enqueue_trial(cell)
    for _ in range(MAX_RETRY + 1):
        _die(study, _claim_waiting(study, cell))


def test_a_rerun_queues_every_cell_without_a_finished_run(tmp_path):
    from optuna.distributions import CategoricalDistribution, IntDistribution
    from optuna.trial import TrialState, create_trial

    storage = str(tmp_path / "q.journal")
    cfg = SweepConfig(study="q", tasks=("SimpleCar-v0",), seeds="0-4", episodes=5,
                      storage=storage, root=str(tmp_path), overrides=TINY)  # fmt: skip
    study = optuna.create_study(study_name="q", storage=open_storage(storage))
    study.set_user_attr("simplecar", cfg.identity())
    cells = [{"task": "SimpleCar-v0", "seed": s} for s in range(5)]
    # seed 0: finished (and a duplicate copy dropped beside it)
    study.add_trial(create_trial(
        params=cells[0], value=3.0,
        distributions={"task": CategoricalDistribution(["SimpleCar-v0"]),
                       "seed": IntDistribution(0, 2**32 - 1)},
    ))  # fmt: skip
    study.enqueue_trial(cells[0])
    pruned = _claim_waiting(study, cells[0])
    study._storage.set_trial_state_values(pruned, state=TrialState.PRUNED)
    _dead_past_its_retries(study, cells[1])  # seed 1: died past its retries
    study.enqueue_trial(cells[2])  # seed 2: a retry still waiting
    study.enqueue_trial(cells[3])  # seed 3: running, its worker beating
    study._storage.set_trial_system_attr(_claim_waiting(study, cells[3]), HEARTBEAT_KEY,
                                         time.time())  # fmt: skip
    # seed 4: no trial at all (a creator killed while queueing)
    queued = _queue_missing(study, cfg)
    waiting = study.get_trials(states=(TrialState.WAITING,))
    assert sorted(t.system_attrs["fixed_params"]["seed"] for t in waiting) == [1, 2, 4]
    assert queued == {("SimpleCar-v0", 1), ("SimpleCar-v0", 4)}
    assert unfinished(study, cfg) == [("SimpleCar-v0", s) for s in (1, 2, 3, 4)]
    # queued once: what is queued now waits, and is not queued again
    assert _queue_missing(study, cfg) == set()


@pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")
def test_a_cell_whose_run_raised_in_another_worker_is_not_run_again_in_this_launch(tmp_path):
    """Seed 0 runs in a live worker B and raises; seed 1 runs in worker C, which dies with
    the cell's retries spent; seed 2 has no trial. This worker runs seed 2 (meanwhile B's
    run raises and C dies), fails C's trial as stale, and then runs seed 1 once more; seed
    0 is left for the next rerun: with N workers each running it again, a cell that always
    raises ran N + 1 times per launch."""
    from optuna.trial import TrialState

    storage = str(tmp_path / "r.journal")
    cfg = SweepConfig(study="r", tasks=("SimpleCar-v0",), seeds="0-2", episodes=5,
                      storage=storage, root=str(tmp_path), overrides=TINY)  # fmt: skip
    # No grace: a running trial whose last beat is not in the future counts as dead at once,
    # so that C's death is seen without waiting; B's beats are in the future (alive).
    study = optuna.create_study(study_name="r", storage=open_storage(storage, grace_period=0))
    study.set_user_attr("simplecar", cfg.identity())
    cells = [{"task": "SimpleCar-v0", "seed": s} for s in range(3)]
    alive = time.time() + 3600
    study.enqueue_trial(cells[0])
    b = _claim_waiting(study, cells[0])
    study._storage.set_trial_system_attr(b, HEARTBEAT_KEY, alive)
    study.enqueue_trial(cells[1])
    for _ in range(MAX_RETRY):  # C's cell: the last retry is C's
        _die(study, _claim_waiting(study, cells[1]))
    c = _claim_waiting(study, cells[1])
    study._storage.set_trial_system_attr(c, HEARTBEAT_KEY, alive)

    ran = []

    def objective(trial):  # a cell's run, without training: its seed is its value
        seed = trial.suggest_int("seed", 0, 2**32 - 1)
        if not ran:  # while this worker runs its first cell, the others' runs end
            study._storage.set_trial_state_values(b, state=TrialState.FAIL)  # B's raised
            study._storage.set_trial_system_attr(c, HEARTBEAT_KEY, 0.0)  # C's last beat, long ago
        ran.append(seed)
        return float(seed)

    run_cells(study, cfg, objective)
    assert ran == [2, 1]  # seed 0 not run again; seed 1's dead worker's cell run once more
    assert unfinished(study, cfg) == [("SimpleCar-v0", 0)]
    states = {s: [t.state for t in study.get_trials() if _cell(t) == ("SimpleCar-v0", s)]
              for s in range(3)}  # fmt: skip
    assert states[0] == [TrialState.FAIL]
    assert states[1] == [TrialState.FAIL] * (MAX_RETRY + 1) + [TrialState.COMPLETE]
    assert states[2] == [TrialState.COMPLETE]
    # The next launch runs seed 0 again, once.
    run_cells(study, cfg, objective)
    assert ran == [2, 1, 0] and unfinished(study, cfg) == []


@pytest.mark.slow
def test_a_cell_killed_past_its_retries_is_resumed_from_its_checkpoint_by_a_rerun(tmp_path):
    from optuna.trial import TrialState

    from agents.sb3.model_io import load_manifest

    storage = str(tmp_path / "rerun.journal")
    flags = ["--heartbeat-interval", "1", "--grace-period", "2"]
    cfg = SweepConfig(study="rerun", tasks=("SimpleCar-v0",), seeds="0", episodes=5,
                      storage=storage, root=str(tmp_path), overrides=TINY,
                      heartbeat_interval=1, grace_period=2)  # fmt: skip
    cell = cfg.cells[0]
    study = optuna.create_study(study_name="rerun", storage=open_storage(storage))
    study.set_user_attr("simplecar", cfg.identity())
    study.enqueue_trial(cell)
    for _ in range(MAX_RETRY):  # three deaths before any checkpoint: the third retry waits
        _die(study, _claim_waiting(study, cell))
    # The last retry: a real worker trains it and is SIGKILLed after its first checkpoint.
    args = ["--study", "rerun", "--task", "SimpleCar-v0", "--seeds", "0", "--episodes", "5",
            "--storage", storage, "--root", str(tmp_path), *flags,
            *[a for s in TINY for a in ("--set", s)]]  # fmt: skip
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": path}
    worker = subprocess.run(
        [sys.executable, "-c", KILLED_AFTER_FIRST_CHECKPOINT, *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=600,
    )  # a hang guard
    assert worker.returncode == -signal.SIGKILL, worker.stdout[-3000:]
    run_dir = tmp_path / "rerun" / "SimpleCar-v0-seed0"
    checkpoints = sorted(p.name for p in (run_dir / "checkpoints").glob("rl_model_*.zip"))
    assert checkpoints == ["rl_model_0_steps.zip", "rl_model_1024_steps.zip"]
    assert not (run_dir / "model.zip").exists()  # killed mid-run

    said = []
    study = sweep(cfg, say=said.append)  # the rerun, moments after the kill
    assert said[-1] == "study rerun: 1 of 1 runs done"
    # One progress line, of the one cell this worker ran: done, the best its score.
    assert len(said) == 2 and re.fullmatch(
        r"trial \d+ complete in [\d.]+ s: 1/1 done, best [\d.]+ s \(SimpleCar-v0 seed 0\), done",
        said[0],
    ), said
    trials = study.get_trials()
    assert [t.state for t in trials] == [TrialState.FAIL] * (MAX_RETRY + 1) + [
        TrialState.COMPLETE
    ]  # the four deaths kept, the cell run once more
    assert unfinished(study, cfg) == []
    # resumed in the killed run's folder (a fresh run refuses a used one), to the end
    commands = (run_dir / "command.txt").read_text()
    assert commands.count("simplecar sweep (study rerun") == 2
    assert load_manifest(run_dir / "model.zip").num_timesteps == 4096
    # and the report has the run
    data = report(ReportConfig(studies=("rerun",), storages=(storage,),
                               out=str(tmp_path / "r"), reps=50), say=lambda _: None)  # fmt: skip
    assert data["tasks"]["SimpleCar-v0"]["seeds"] == [0]
