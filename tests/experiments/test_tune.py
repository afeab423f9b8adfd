"""``simplecar tune``: real workers on a real journal file and a real PostgreSQL 15 server,
a SIGKILLed worker's trial failed and re-run from its checkpoint, the objective, the export."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from agents.experiments.storage import open_storage, rdb_url, storage_label  # noqa: E402
from agents.experiments.tune import (  # noqa: E402
    FAILURE_FACTOR,
    TuneConfig,
    penalised_time,
    tune,
)
from agents.sb3.config import TrainConfig  # noqa: E402
from agents.suite import load_presets  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# A PPO trial of seconds: 4 rollouts of 8 × 64, an evaluation and a checkpoint every 1,024.
TINY_PPO = ["--set", "total_timesteps=4096", "--set", "n_envs=8", "--set", "ppo.n_steps=64",
            "--set", "ppo.n_epochs=1", "--set", "eval_freq=1024",
            "--set", "checkpoint_freq=1024"]  # fmt: skip


def worker(*args: str, cwd: Path) -> subprocess.Popen[str]:
    """One ``simplecar tune`` worker process."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "SDL_VIDEODRIVER": "dummy"}
    return subprocess.Popen(
        [sys.executable, "-m", "agents.experiments.tune", *args], cwd=cwd, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def finish(*procs: subprocess.Popen[str], timeout: float = 240) -> None:
    for p in procs:
        out, _ = p.communicate(timeout=timeout)
        assert p.returncode == 0, out[-3000:]


def trials(storage: str, study: str) -> list[object]:
    opened = open_storage(storage)
    try:
        return optuna.load_study(study_name=study, storage=opened).trials
    finally:  # an RDB storage's pooled connections, closed now rather than in a later test's GC
        engine = getattr(opened, "engine", None)
        if engine is not None:
            engine.dispose()


def assert_complete_without_duplicates(storage: str, study: str, n: int, workers: int) -> None:
    from optuna.trial import TrialState

    all_trials = trials(storage, study)
    done = [t for t in all_trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    # n, plus at most one per other worker that started the last trial at the same time
    assert n <= len(done) <= n + workers - 1
    assert not [t for t in all_trials if t.state in (TrialState.RUNNING, TrialState.WAITING)]
    numbers = [t.number for t in all_trials]
    assert len(numbers) == len(set(numbers))
    drawn = [tuple(sorted(t.params.items())) for t in done]
    assert len(drawn) == len(set(drawn)), "two trials ran the same parameters"


# ---------------------------------------------------------------------------------------
# The objective and the config


def test_the_objective_counts_a_failure_as_twice_the_time_limit():
    success = np.array([True, True, False, True])
    times = np.array([2.0, 3.0, 20.0, 4.0])
    assert penalised_time(success, times, 20.0) == pytest.approx((2 + 3 + 40 + 4) / 4)
    assert FAILURE_FACTOR == 2.0
    # one failure always costs more than any success within the limit
    assert penalised_time([False], [1.0], 20.0) > penalised_time([True], [20.0], 20.0)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"policy": "sac"}, "--policy"),
        ({"study": "a b"}, "--study must be a name"),
        ({"task": "SimpleCarGoal-v0"}, "tune takes the Box suite"),
        ({"n_trials": 0}, "--n-trials"),
        ({"episodes": 2}, "--episodes"),
        ({"grace_period": 2, "heartbeat_interval": 2}, "--grace-period .* must exceed"),
        ({"overrides": ("total_timesteps=100",)}, "a law trial has only its gains"),
        ({"policy": "ppo", "overrides": ("nope=1",)}, "unknown key 'nope'"),
        ({"policy": "ppo", "overrides": ("ppo.batch_size",)}, "--set expects KEY=VALUE"),
        ({"timeout": -1}, "--timeout"),
    ],
)
def test_bad_settings_are_refused_before_any_trial(changes, message):
    with pytest.raises(ValueError, match=message):
        TuneConfig(**{"policy": "controller", "study": "s", **changes})


def test_storage_urls_take_psycopg_3_and_unknown_schemes_are_refused(tmp_path):
    assert rdb_url("postgresql://u@h:5/db") == "postgresql+psycopg://u@h:5/db"
    assert rdb_url("sqlite:///x.db") == "sqlite:///x.db"
    assert storage_label("postgresql://u:secret@h/db") == "postgresql://u:***@h/db"
    with pytest.raises(ValueError, match="unknown scheme 'redis'"):
        open_storage("redis://h")
    with pytest.raises(ValueError, match="is a folder"):
        open_storage(str(tmp_path))


def test_a_law_study_exports_presets_and_refuses_workers_of_another_study(tmp_path):
    storage = str(tmp_path / "s.journal")
    cfg = TuneConfig(policy="controller", study="law", n_trials=6, episodes=20, seed=0,
                     storage=storage, root=str(tmp_path))  # fmt: skip
    study = tune(cfg, say=lambda _: None)
    assert len(study.trials) == 6
    presets = load_presets(tmp_path / "law" / "best.yaml")
    gains = presets["law"]
    assert gains.k_p == pytest.approx(study.best_params["k_p"])
    assert gains.damping_ratio == pytest.approx(study.best_params["zeta"])
    # every trial reported four times (a quarter of its episodes each) or was pruned earlier
    for trial in study.trials:
        assert 1 <= len(trial.intermediate_values) <= 4
    other = TuneConfig(policy="controller", study="law", n_trials=6, episodes=40,
                       storage=storage, root=str(tmp_path))  # fmt: skip
    with pytest.raises(ValueError, match="give another --study"):
        tune(other)
    # a sqlite file works the same (an RDB storage with Optuna's own heartbeat)
    sqlite = TuneConfig(policy="controller", study="law", n_trials=2, episodes=8,
                        storage=f"sqlite:///{tmp_path / 's.db'}", root=str(tmp_path))  # fmt: skip
    assert len(tune(sqlite, say=lambda _: None).trials) == 2


def test_optuna_dashboard_reads_the_journal_file_as_a_path(tmp_path):
    dashboard = pytest.importorskip("optuna_dashboard")
    import json
    from wsgiref.util import setup_testing_defaults

    storage = str(tmp_path / "d.journal")
    tune(TuneConfig(policy="controller", study="dash", n_trials=2, episodes=8,
                    storage=storage, root=str(tmp_path)), say=lambda _: None)  # fmt: skip
    app = dashboard.wsgi(storage)  # what `optuna-dashboard PATH` serves
    environ: dict[str, object] = {"PATH_INFO": "/api/studies"}
    setup_testing_defaults(environ)
    status: list[str] = []
    body = b"".join(app(environ, lambda code, headers, *exc: status.append(code)))
    assert status[0].startswith("200")
    (summary,) = json.loads(body)["study_summaries"]
    assert summary["study_name"] == "dash"


@pytest.mark.slow
def test_a_ppo_study_exports_a_train_config_that_trains(tmp_path):
    cfg = TuneConfig(policy="ppo", study="ppo", n_trials=2, episodes=8,
                     storage=str(tmp_path / "p.journal"), root=str(tmp_path),
                     overrides=tuple(TINY_PPO[1::2]))  # fmt: skip
    study = tune(cfg, say=lambda _: None)
    best = TrainConfig.from_yaml(tmp_path / "ppo" / "best.yaml")
    assert best.ppo.learning_rate == pytest.approx(study.best_params["learning_rate"])
    assert best.total_timesteps == 4096 and best.ppo.n_epochs == 1  # --set wins over tuning
    assert (tmp_path / "ppo" / f"trial-{study.best_trial.number:04d}" / "model.zip").is_file()


def test_journal_staleness_counts_from_the_later_of_the_beat_and_the_start(tmp_path, monkeypatch):
    import warnings

    import agents.experiments.storage as module
    from agents.experiments.storage import HEARTBEAT_KEY, HeartbeatJournalStorage

    storage = HeartbeatJournalStorage(tmp_path / "s.journal", heartbeat_interval=1,
                                      grace_period=5)  # fmt: skip
    study = optuna.create_study(storage=storage)
    with warnings.catch_warnings():  # "heartbeat is supposed to be used with optimize"
        warnings.simplefilter("ignore")
        silent = study.ask()  # killed before its first beat
        old = study.ask()  # a retry that inherited a dead trial's old beat, just claimed
        live = study.ask()
    storage.set_trial_system_attr(old._trial_id, HEARTBEAT_KEY, time.time() - 60)
    storage.record_heartbeat(live._trial_id)
    assert storage._get_stale_trial_ids(study._study_id) == []  # all started just now
    later = time.time() + 10
    storage.set_trial_system_attr(live._trial_id, HEARTBEAT_KEY, later - 1)  # still beating
    monkeypatch.setattr(module.time, "time", lambda: later)
    stale = set(storage._get_stale_trial_ids(study._study_id))
    assert stale == {silent._trial_id, old._trial_id}


# ---------------------------------------------------------------------------------------
# Several workers on one storage


@pytest.mark.slow
def test_two_workers_on_one_journal_file_complete_the_study_without_duplicates(tmp_path):
    storage = str(tmp_path / "shared.journal")
    args = ["--policy", "controller", "--study", "two", "--n-trials", "16", "--episodes", "40",
            "--storage", storage, "--root", str(tmp_path)]  # fmt: skip
    finish(worker(*args, cwd=tmp_path), worker(*args, cwd=tmp_path))
    assert_complete_without_duplicates(storage, "two", 16, workers=2)


@pytest.fixture(scope="module")
def postgres() -> Iterator[str]:
    """A throwaway PostgreSQL server on 127.0.0.1 and a free port; its URL."""
    binaries = [shutil.which(b) for b in ("initdb", "pg_ctl", "postgres")]
    if not all(binaries):  # a failure under CI=true (tests/ci_skips.py), a skip elsewhere
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl, postgres) are not on PATH")
    root = os.geteuid() == 0
    folder = Path(tempfile.mkdtemp(prefix="simplecar-pg-"))
    data = folder / "data"
    if root:  # the server refuses to run as root: as the postgres user
        shutil.chown(folder, "postgres")
    as_owner = ["runuser", "-u", "postgres", "--"] if root else []
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    subprocess.run([*as_owner, "initdb", "-D", str(data), "-A", "trust", "-U", "postgres"],
                   check=True, capture_output=True)  # fmt: skip
    options = f"-p {port} -c listen_addresses=127.0.0.1 -k {folder}"
    subprocess.run([*as_owner, "pg_ctl", "-D", str(data), "-o", options, "-w", "-l",
                    str(folder / "log"), "start"], check=True, capture_output=True)  # fmt: skip
    try:
        yield f"postgresql://postgres@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([*as_owner, "pg_ctl", "-D", str(data), "-m", "immediate", "stop"],
                       capture_output=True)  # fmt: skip
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
def test_two_workers_on_a_real_postgresql_server_complete_the_study(postgres, tmp_path):
    pytest.importorskip("psycopg")
    args = ["--policy", "controller", "--study", "pg", "--n-trials", "16", "--episodes", "40",
            "--storage", postgres, "--root", str(tmp_path)]  # fmt: skip
    finish(worker(*args, cwd=tmp_path), worker(*args, cwd=tmp_path))
    assert_complete_without_duplicates(postgres, "pg", 16, workers=2)
    # a server that is not there is a clear error, not a traceback
    closed = postgres.rsplit(":", 1)[0] + ":1/postgres"
    with pytest.raises(ValueError, match="cannot open it"):
        open_storage(closed)


# ---------------------------------------------------------------------------------------
# A worker killed mid-trial


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")
def test_a_sigkilled_workers_trial_is_failed_and_rerun_from_its_checkpoint(tmp_path):
    from optuna.storages import RetryHeartbeatStaleTrialCallback
    from optuna.trial import TrialState

    storage = str(tmp_path / "kill.journal")
    args = ["--policy", "ppo", "--study", "kill", "--n-trials", "2", "--episodes", "8",
            "--storage", storage, "--root", str(tmp_path), "--heartbeat-interval", "1",
            "--grace-period", "3", *TINY_PPO]  # fmt: skip
    first = worker(*args, cwd=tmp_path)
    checkpoints = tmp_path / "kill" / "trial-0000" / "checkpoints"
    deadline = time.monotonic() + 120
    while not any(checkpoints.glob("rl_model_1024_steps.zip")):  # mid-trial: one checkpoint
        assert first.poll() is None and time.monotonic() < deadline, first.communicate()[0]
        time.sleep(0.05)
    first.send_signal(signal.SIGKILL)
    first.wait()
    (running,) = trials(storage, "kill")
    assert running.state == TrialState.RUNNING  # what a killed worker leaves
    finish(worker(*args, cwd=tmp_path))
    everything = trials(storage, "kill")
    assert everything[0].state == TrialState.FAIL
    retries = [t for t in everything
               if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == 0]  # fmt: skip
    assert [t.state for t in retries] == [TrialState.COMPLETE]
    assert retries[0].params == everything[0].params
    assert not [t for t in everything if t.state == TrialState.RUNNING]
    # the retry went on in the killed trial's run folder, from its checkpoint
    commands = (tmp_path / "kill" / "trial-0000" / "command.txt").read_text()
    assert commands.count("simplecar tune (study kill") == 2
    assert len([t for t in everything if t.state == TrialState.COMPLETE]) >= 2
