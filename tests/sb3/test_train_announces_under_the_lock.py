"""``simplecar train`` says it starts only once it holds the run's lock and every check passed.

A refused run must print its error alone: "resuming … to 300,000 timesteps" followed by
"… is in use by another simplecar train" reads as a run that started and then failed.
"""

from __future__ import annotations

import sys

import pytest

from agents import cli
from agents.atomic import write_text
from agents.extras import MissingExtraError
from agents.layouts import CONFIG_FILE
from agents.sb3.config import TrainConfig
from agents.sb3.run import RunLockedError, run_lock
from agents.sb3.train import train


def _begun_run(folder):
    """A run folder killed before its first checkpoint: a resume starts it over from 0."""
    cfg = TrainConfig(total_timesteps=1024, progress_bar=False).resolved()
    with run_lock(folder):
        write_text(folder / CONFIG_FILE, cfg.to_yaml())
    return cfg


def test_a_resume_refused_by_the_lock_says_only_why(tmp_path, capsys):
    folder = tmp_path / "run"
    _begun_run(folder)
    with run_lock(folder):  # another simplecar train holds it
        code = cli.main(["train", "--resume", str(folder), "--total-timesteps", "300000"])
    out, err = capsys.readouterr()
    assert code == 2
    assert "in use by another simplecar train" in err and err.count("\n") == 1
    assert "resuming" not in out and "300,000" not in out


def test_a_fresh_run_refused_by_the_lock_says_only_why(tmp_path, capsys):
    folder = tmp_path / "run"
    with run_lock(folder):
        code = cli.main(["train", "--run-dir", str(folder), "--total-timesteps", "512"])
    out, err = capsys.readouterr()
    assert code == 2 and "in use by another simplecar train" in err
    assert "training" not in out
    assert not (folder / CONFIG_FILE).exists()


class _Stop(Exception):
    """Ends the call at the announcement, before anything is built."""


def test_the_announcement_comes_under_the_lock_and_before_anything_is_written(tmp_path):
    folder = tmp_path / "run"
    cfg = _begun_run(folder)
    seen = []

    def announce():
        # The lock is held: a second holder is refused, as another simplecar train would be.
        with pytest.raises(RunLockedError):
            with run_lock(folder):
                pass
        seen.append(sorted(p.name for p in folder.iterdir()))
        raise _Stop

    with pytest.raises(_Stop):
        train(cfg, folder, resume=True, say=lambda _: None, announce=announce)
    assert seen == [[".simplecar-run", CONFIG_FILE]]  # nothing new written yet
    with run_lock(folder):  # and released on the way out
        pass


def _tqc_goal_config():
    return TrainConfig(algo="tqc", task="SimpleCarGoal-v0", policy={"mirror": False})


def test_a_missing_library_is_refused_before_the_folder_is_created(tmp_path, monkeypatch):
    # The libraries are bound under the lock: what is missing must be found first.
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)  # as if sb3-contrib were absent
    folder = tmp_path / "run"
    with pytest.raises(MissingExtraError) as refused:
        train(
            _tqc_goal_config(),
            folder,
            announce=lambda: pytest.fail("announced a run it cannot train"),
        )
    assert str(refused.value) == (
        "sb3-contrib (the 'train' extra) is not installed: pip install 'simplecar[train]'"
    )
    assert not folder.exists()


def test_a_broken_library_is_refused_before_the_folder_is_created(tmp_path, monkeypatch):
    # Installed but failing to import (a wheel built for another numpy): found as well.
    site = tmp_path / "site"
    (site / "sb3_contrib").mkdir(parents=True)
    (site / "sb3_contrib" / "__init__.py").write_text(
        'raise ImportError("numpy.core.multiarray failed to import")\n'
    )
    for name in [m for m in sys.modules if m.split(".")[0] == "sb3_contrib"]:
        monkeypatch.delitem(sys.modules, name)  # restored after the test
    monkeypatch.syspath_prepend(str(site))
    folder = tmp_path / "run"
    with pytest.raises(MissingExtraError, match=r"^sb3-contrib \(the 'train' extra\) is "
                       r"installed but fails to import \(ImportError: numpy\.core"):  # fmt: skip
        train(
            _tqc_goal_config(),
            folder,
            announce=lambda: pytest.fail("announced a run it cannot train"),
        )
    assert not folder.exists()
