"""What a ``simplecar sweep`` and a ``simplecar tune`` worker share: one named study in a
storage, its run folders under a root, and the heartbeat its trials keep.

:class:`StudyWorker` is a mixin of :class:`~agents.experiments.sweep.SweepConfig` and
:class:`~agents.experiments.tune.TuneConfig`; each declares the fields itself (their help
texts differ), so their flags keep their order. The storage itself is
:mod:`agents.experiments.storage`.
"""

from __future__ import annotations

import math
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents.experiments.storage import (
    GRACE_PERIOD,
    HEARTBEAT_INTERVAL,
    default_storage,
    open_storage,
    storage_label,
)
from agents.options import option

__all__ = [
    "STUDY_NAME",
    "Progress",
    "StudyWorker",
    "check_heartbeat",
    "grace_option",
    "heartbeat_option",
]

STUDY_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")  # a study's name: also a folder's


def heartbeat_option(what: str) -> Any:
    """A worker config's ``heartbeat_interval`` field, ``what`` the thing that beats."""
    return option(HEARTBEAT_INTERVAL, f"between a {what}'s heartbeats", unit="s", ge=1, le=3600)


def grace_option(what: str) -> Any:
    """A worker config's ``grace_period`` field (:func:`check_heartbeat` relates the two)."""
    return option(
        GRACE_PERIOD, f"without a heartbeat before a {what} is dead", unit="s", ge=1, le=86_400
    )


def check_heartbeat(config: Any) -> None:
    """A worker config's grace longer than its heartbeat interval, or live trials would count
    as dead (each in range: :func:`heartbeat_option`, :func:`grace_option`)."""
    if config.grace_period <= config.heartbeat_interval:
        raise ValueError(
            f"--grace-period ({config.grace_period} s) must exceed --heartbeat-interval "
            f"({config.heartbeat_interval} s), or live trials count as dead"
        )


class StudyWorker:
    """The study-side properties of a worker config (the fields are the config's own)."""

    study: str
    storage: str | None
    root: str
    heartbeat_interval: int
    grace_period: int

    @property
    def storage_url(self) -> str:
        """The storage: ``--storage``, else the study's journal under runs/studies/."""
        return self.storage if self.storage is not None else default_storage(self.study)

    @property
    def storage_label(self) -> str:
        """The storage as messages show it: an RDB URL without its password."""
        return storage_label(self.storage_url)

    @property
    def study_dir(self) -> Path:
        """The folder of the study's run folders."""
        return Path(self.root) / self.study

    def open_storage(self) -> Any:
        """The Optuna storage, its trials keeping this worker's heartbeat."""
        return open_storage(
            self.storage_url,
            heartbeat_interval=self.heartbeat_interval,
            grace_period=self.grace_period,
        )


def _duration(seconds: float) -> str:
    """``45 s``, ``3 min 20 s``, ``2 h 05 min``."""
    seconds = max(0, round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    minutes, secs = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class Progress:
    """An Optuna callback, ``(study, trial)``: a line as each trial of this worker finishes.

    ``trial 7 complete in 12.3 s: 8/20 done, best 10.1234 s (trial 3), ETA 2 min 10 s``.
    ``done`` counts the whole study (every worker's), out of ``total``; the ETA is the work
    left at the pace the study has finished trials since this worker started, so N workers
    sharing a study see their common pace. ``count(study)`` is the number done, ``best(study,
    trial)`` the best so far as text, as of the trial just finished (None before the first).
    A trial ``skip(trial)`` says is no work (a sweep's duplicate cell) gets no line.
    """

    def __init__(
        self,
        study: Any,
        total: int,
        count: Callable[[Any], int],
        best: Callable[[Any, Any], str | None],
        say: Callable[[str], None] = print,
        skip: Callable[[Any], bool] = lambda _: False,
    ) -> None:
        self.total, self.count, self.best, self.say, self.skip = total, count, best, say, skip
        self.start = time.monotonic()
        self.done_at_start = count(study)

    def eta(self, done: int) -> str:
        """The time left to finish ``total`` at the pace since this worker started."""
        gained = done - self.done_at_start
        if done >= self.total:
            return "done"
        if gained <= 0:
            return "ETA unknown"
        pace = (time.monotonic() - self.start) / gained
        return f"ETA {_duration(pace * (self.total - done))}"

    def __call__(self, study: Any, trial: Any) -> None:
        if self.skip(trial):
            return
        state = trial.state.name.lower()  # complete, pruned, fail
        took = trial.duration.total_seconds() if trial.duration is not None else math.nan
        done = self.count(study)
        best = self.best(study, trial)
        parts = [f"{min(done, self.total)}/{self.total} done"]
        parts += [f"best {best}"] if best is not None else []
        parts.append(self.eta(done))
        when = f" in {took:.1f} s" if math.isfinite(took) else ""
        self.say(f"trial {trial.number} {state}{when}: {', '.join(parts)}")
        sys.stdout.flush()  # a line as it happens, also into a pipe or a log file
