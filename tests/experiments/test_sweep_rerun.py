"""Rerunning ``simplecar sweep`` finishes every cell without a finished run, resuming its
folder: a cell whose workers died more often than Optuna retries it is not lost for good."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings

import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments.report import ReportConfig, report  # noqa: E402
from agents.experiments.storage import (  # noqa: E402
    HEARTBEAT_KEY,
    MAX_RETRY,
    claim,
    open_storage,
)
from agents.experiments.sweep import SweepConfig, _queue_missing, sweep, unfinished  # noqa: E402

# Four rollouts of 8 × 64 steps, a checkpoint after each second one: a worker killed after
# the first checkpoint leaves a run folder to resume from.
TINY = ("total_timesteps=4096", "n_envs=8", "ppo.n_steps=64", "ppo.batch_size=256",
        "ppo.n_epochs=1", "eval_freq=4096", "checkpoint_freq=1024")  # fmt: skip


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


@pytest.mark.slow
def test_a_cell_killed_past_its_retries_is_resumed_from_its_checkpoint_by_a_rerun(tmp_path):
    from optuna.trial import TrialState

    from agents.ppo.model_io import load_manifest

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
    env = {**os.environ, "OMP_NUM_THREADS": "1", "SDL_VIDEODRIVER": "dummy"}
    worker = subprocess.Popen([sys.executable, "-m", "agents.experiments.sweep", *args],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)  # fmt: skip
    run_dir = tmp_path / "rerun" / "SimpleCar-v0-seed0"
    deadline = time.monotonic() + 120
    while not (run_dir / "checkpoints" / "rl_model_1024_steps.zip").is_file():
        assert worker.poll() is None and time.monotonic() < deadline, worker.communicate()[0]
        time.sleep(0.05)
    worker.send_signal(signal.SIGKILL)
    worker.wait()
    assert not (run_dir / "model.zip").exists()  # killed mid-run

    said = []
    study = sweep(cfg, say=said.append)  # the rerun, moments after the kill
    assert said == ["study rerun: 1 of 1 runs done"]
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
