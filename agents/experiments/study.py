"""What a ``simplecar sweep`` and a ``simplecar tune`` worker share: one named study in a
storage, its run folders under a root, and the heartbeat its trials keep.

:class:`StudyWorker` is a mixin of :class:`~agents.experiments.sweep.SweepConfig` and
:class:`~agents.experiments.tune.TuneConfig`; each declares the fields itself (their help
texts differ), so their flags keep their order. The storage itself is
:mod:`agents.experiments.storage`.
"""

from __future__ import annotations

import re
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

__all__ = ["STUDY_NAME", "StudyWorker", "check_heartbeat", "grace_option", "heartbeat_option"]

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
