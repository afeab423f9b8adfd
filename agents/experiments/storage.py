"""Where a study lives: an Optuna storage from ``--storage``, with heartbeats and retries.

``--storage`` takes

- an RDB URL: ``postgresql://user@host:port/db`` (through psycopg 3: SQLAlchemy 2's plain
  ``postgresql://`` would want psycopg2, so it becomes ``postgresql+psycopg://``),
  ``sqlite:///path.db``, or any other SQLAlchemy URL Optuna takes;
- a file path: an Optuna journal file (``JournalFileBackend``), embedded, no server; the
  default is ``runs/studies/<study>.journal``.

Every machine that opens the same storage and study name joins the study.

**Faults.** Both kinds record a heartbeat of each running trial every
:data:`HEARTBEAT_INTERVAL` seconds; a trial whose last heartbeat is older than
:data:`GRACE_PERIOD` (its worker was killed, SIGKILL included, or lost its machine) is failed
by the next worker that starts a trial, and Optuna's ``RetryHeartbeatStaleTrialCallback``
queues it again with the same parameters (up to :data:`MAX_RETRY` times); a retried PPO trial
resumes its run folder from its last checkpoint. RDB storages do this natively
(``RDBStorage(heartbeat_interval=…)``); Optuna's journal storage has no heartbeat, so
:class:`HeartbeatJournalStorage` adds Optuna's own heartbeat interface to it, storing each
beat as a trial system attribute: the same machinery (``optimize`` starts the beat thread and
fails stale trials) runs on both.

The interval is seconds, not minutes: trials here last from seconds (a law) to minutes (a PPO
run), and a dead worker's trial should be re-run before the study would otherwise end.
"""

from __future__ import annotations

import json
import math
import os
import random
import re
import stat
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from simplecar_env.configfile import shorten
from simplecar_env.validate import echo

__all__ = [
    "DEFAULT_ROOT",
    "claim",
    "claim_identity",
    "drain",
    "run_claimed",
    "run_waiting",
    "GRACE_PERIOD",
    "HEARTBEAT_INTERVAL",
    "MAX_RETRY",
    "StaleRetry",
    "check_journal",
    "failed_as_stale",
    "HeartbeatJournalStorage",
    "default_storage",
    "mask",
    "open_storage",
    "storage_label",
]

DEFAULT_ROOT = Path("runs") / "studies"
HEARTBEAT_INTERVAL = 2  # [s] between a running trial's heartbeats
GRACE_PERIOD = 10  # [s] without a heartbeat before a running trial counts as dead
MAX_RETRY = 3  # times a dead worker's trial is queued again
HEARTBEAT_KEY = "simplecar:heartbeat"  # the system attribute holding a journal trial's last beat
IDENTITY_KEY = "simplecar"  # the study's user attribute: the settings its workers share
OPEN_ATTEMPTS = 5  # tries to open an RDB storage that other workers are creating
RDB_SCHEMES = ("postgresql", "sqlite", "mysql", "mariadb", "oracle", "mssql")
JOURNAL_PEEK = 1 << 16  # [bytes] read of a journal's first line (a study's creation: ~150)
# libpq takes these in the query too; sslpassword= is the client key's. Not after a letter
# (\b would miss "sslpassword="), so that "pwd" is no tail of another key.
_QUERY_SECRET = re.compile(r"(?i)(?<![A-Za-z])((?:ssl)?password|passwd|pwd)=([^&#\s]*)")


def default_storage(study: str) -> str:
    """``runs/studies/<study>.journal``: a journal file, the storage without a server."""
    return str(DEFAULT_ROOT / f"{study}.journal")


def is_url(storage: str) -> bool:
    return "://" in storage


def _password(storage: str) -> str | None:
    """The password of an RDB URL's ``user:password@`` part, found by text alone: from the
    first ``:`` after the user to the last ``@`` before the first ``?`` that follows the first
    ``@``. An ``@`` in the query is the query's (``?sslrootcert=/home/a@b/ca.pem``); one
    before it, after the first, may be the password's own unescaped ``@`` (``u:p@ss/x@host``:
    SQLAlchemy would end the password at the first and take ``ss`` for the host, printing
    the rest), so all of it up to that ``@`` is masked and :func:`rdb_url` refuses the URL
    as ambiguous, asking for ``%40``.

    Without an ``@``, a "port" that is no number counts too: ``user:password/db`` (the
    ``@host`` forgotten) reads as host ``user``, and SQLAlchemy's refusal of the port
    ``int('password')`` would print it.
    """
    rest = storage.split("://", 1)[1]
    first = rest.find("@")
    if first >= 0:
        host = rest[first + 1 :].split("?", 1)[0]  # an "@" in it: maybe the password's
        at = first + 1 + host.rfind("@")  # the first "@" when the host has none
        _, colon, password = rest[:at].partition(":")
        return password if colon else None
    _, colon, port = re.split(r"[/?]", rest, maxsplit=1)[0].partition(":")
    if colon and not port.isdigit() and "]" not in port:  # not a port, nor an IPv6 host
        return port
    return None


def storage_label(storage: str) -> str:
    """``storage`` for messages and the written report: an RDB URL without its password.

    Masked by text, never by parsing: a URL that does not parse is exactly the one a message
    echoes, and its password must not show either. A ``password=`` in the query goes too.
    """
    if not is_url(storage):
        return storage
    scheme, rest = storage.split("://", 1)
    password = _password(storage)
    if password is not None:
        user = rest.split(":", 1)[0]
        rest = f"{user}:***{rest[len(user) + 1 + len(password) :]}"
    return f"{scheme}://" + _QUERY_SECRET.sub(r"\1=***", rest)


def mask(text: str, storage: str) -> str:
    """``text`` (a driver's or SQLAlchemy's message about ``storage``) without its secrets:
    every occurrence of the password, as written and URL-decoded, becomes ``***``.

    A short password may mask a few other letters too; that beats printing it.
    """
    from urllib.parse import unquote

    if not is_url(storage):
        return text
    rest = storage.split("://", 1)[1]
    secrets = [m.group(2) for m in _QUERY_SECRET.finditer(rest)]
    password = _password(storage)
    if password is not None:
        secrets.append(password)
    for secret in sorted({*secrets, *map(unquote, secrets)} - {""}, key=len, reverse=True):
        text = text.replace(secret, "***")
    return text


def rdb_url(storage: str) -> str:
    """An RDB URL as SQLAlchemy 2 needs it: ``postgresql://`` through psycopg 3."""
    scheme = storage.split("://", 1)[0]
    if scheme.split("+", 1)[0] not in RDB_SCHEMES:
        raise ValueError(
            f"--storage {echo(storage_label(storage))}: unknown scheme {scheme!r}; give an RDB "
            "URL (postgresql://…, sqlite:///…) or a journal file path"
        )
    password = _password(storage)
    if password is not None and "@" in password:
        # SQLAlchemy ends the password at its first "@" and takes the rest for the host name,
        # which a "cannot resolve host" message would then print: refused before connecting.
        raise ValueError(
            f"--storage {echo(storage_label(storage))}: an '@' before the one that ends the "
            "password; write an '@' of the password URL-escaped, as %40"
        )
    if scheme in ("postgresql", "postgres"):
        return "postgresql+psycopg://" + storage.split("://", 1)[1]
    return storage


def _heartbeat_base() -> type:
    from optuna.storages import JournalStorage
    from optuna.storages._heartbeat import BaseHeartbeat

    class _HeartbeatJournalStorage(JournalStorage, BaseHeartbeat):
        """Optuna's journal storage with Optuna's heartbeat interface (see the module)."""

        def __init__(
            self,
            backend: Any,
            heartbeat_interval: int,
            grace_period: int,
            stale_trial_callback: Callable[..., None] | None,
        ) -> None:
            super().__init__(backend)
            self.heartbeat_interval = heartbeat_interval
            self.grace_period = grace_period
            self.stale_trial_callback = stale_trial_callback

        def record_heartbeat(self, trial_id: int) -> None:
            self.set_trial_system_attr(trial_id, HEARTBEAT_KEY, time.time())

        def _get_stale_trial_ids(self, study_id: int) -> list[int]:
            from optuna.trial import TrialState

            now = time.time()
            stale = []
            for trial in self.get_all_trials(study_id, deepcopy=False,
                                             states=(TrialState.RUNNING,)):  # fmt: skip
                # The later of its last beat and its start: a retry inherits the dead trial's
                # system attributes, beat included, and a worker killed before its first beat
                # leaves none; both count from when the trial started running.
                beat = trial.system_attrs.get(HEARTBEAT_KEY)
                last = beat if isinstance(beat, (int, float)) else -math.inf
                if trial.datetime_start is not None:
                    last = max(last, trial.datetime_start.timestamp())
                if math.isfinite(last) and now - last > self.grace_period:
                    stale.append(trial._trial_id)
            return stale

        def get_heartbeat_interval(self) -> int | None:
            return self.heartbeat_interval

        def get_heartbeat_stale_trial_callback(self) -> Callable[..., None] | None:
            return self.stale_trial_callback

    return _HeartbeatJournalStorage


def HeartbeatJournalStorage(  # noqa: N802 - a class, built on first use (optuna is optional)
    path: str | os.PathLike[str],
    heartbeat_interval: int = HEARTBEAT_INTERVAL,
    grace_period: int = GRACE_PERIOD,
    stale_trial_callback: Callable[..., None] | None = None,
) -> Any:
    """A journal file storage with heartbeats: ``JournalStorage`` + Optuna's ``BaseHeartbeat``."""
    from optuna.storages.journal import JournalFileBackend

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    backend = JournalFileBackend(str(path))
    return _heartbeat_base()(backend, heartbeat_interval, grace_period, stale_trial_callback)


def open_storage(
    storage: str,
    *,
    heartbeat_interval: int = HEARTBEAT_INTERVAL,
    grace_period: int = GRACE_PERIOD,
    max_retry: int = MAX_RETRY,
    create: bool = True,
) -> Any:
    """The Optuna storage ``storage`` names (an RDB URL or a journal path), heartbeats on.

    ``create=False`` for readers (``report``): a journal path with no file behind it (a
    typo, a dangling link) is refused, not created (see :func:`check_journal`).
    """
    import warnings

    from optuna.exceptions import ExperimentalWarning

    with warnings.catch_warnings():  # heartbeats: experimental since Optuna 2.8, relied on here
        warnings.simplefilter("ignore", ExperimentalWarning)
        return _open(storage, heartbeat_interval, grace_period, max_retry, create)


class StaleRetry:
    """Optuna's ``RetryHeartbeatStaleTrialCallback`` (a dead worker's trial queued again, up
    to ``max_retry`` times), remembering the trials it was called for: the ids this process
    failed as stale, wherever ``fail_stale_trials`` ran (``optimize``, :func:`drain`).

    Optuna marks a stale trial no other way: its FAIL reads as that of a run that raised.
    """

    def __init__(self, max_retry: int) -> None:
        from optuna.storages import RetryHeartbeatStaleTrialCallback

        self._retry = RetryHeartbeatStaleTrialCallback(max_retry=max_retry)
        self.failed: set[int] = set()

    def __call__(self, study: Any, trial: Any) -> None:
        self.failed.add(trial._trial_id)
        self._retry(study, trial)


def failed_as_stale(study: Any) -> set[int]:
    """The ids of ``study``'s trials this process failed as stale (their workers dead), as
    :class:`StaleRetry` recorded them; none for a storage :func:`open_storage` did not open."""
    callback = study._storage.get_heartbeat_stale_trial_callback()
    return set(callback.failed) if isinstance(callback, StaleRetry) else set()


def _open(
    storage: str, heartbeat_interval: int, grace_period: int, max_retry: int, create: bool
) -> Any:
    from optuna.storages import RDBStorage

    retry = StaleRetry(max_retry)
    if is_url(storage):
        url = rdb_url(storage)
        if not create:
            _check_sqlite_file(url, storage)
        for attempt in range(OPEN_ATTEMPTS):
            try:
                return RDBStorage(
                    url,
                    heartbeat_interval=heartbeat_interval,
                    grace_period=grace_period,
                    heartbeat_stale_trial_callback=retry,
                )
            except ModuleNotFoundError as exc:
                raise ImportError(
                    f"--storage {storage_label(storage)} needs a database driver: "
                    f"{mask(str(exc), storage)} (pip install 'simplecar[experiments]' brings "
                    "psycopg 3)"
                ) from None
            except Exception as exc:  # SQLAlchemy: cannot connect, bad URL, refused login
                # Workers that open a fresh database at once race to create Optuna's tables;
                # the losers see a unique violation or a duplicate table, and find the
                # tables there on the next try.
                racing = "IntegrityError" in type(exc).__name__ or "already exists" in str(exc)
                if racing and attempt + 1 < OPEN_ATTEMPTS:
                    time.sleep(0.2 + random.random())
                    continue
                first = str(exc).splitlines()[0] if str(exc) else ""
                # Masked before echo: a repr would escape the password's quotes and slashes.
                raise ValueError(
                    f"--storage {storage_label(storage)}: cannot open it: "
                    f"{type(exc).__name__}: {echo(mask(first, storage))}"
                ) from None
    path = Path(storage)
    check_journal(path, create=create)
    try:
        return HeartbeatJournalStorage(path, heartbeat_interval, grace_period, retry)
    except OSError as exc:  # a parent that is a file, a folder we may not write to
        raise ValueError(
            f"--storage {shorten(path)}: cannot open it: {exc.strerror or exc}"
        ) from None
    except (ValueError, KeyError, TypeError) as exc:  # Optuna replaying a damaged journal
        # Its first line was a journal entry (check_journal): a later one is not.
        what = "not JSON" if isinstance(exc, json.JSONDecodeError) else shorten(repr(exc))
        raise ValueError(
            f"--storage {shorten(path)} is a damaged Optuna journal file: a line of it is no "
            f"journal entry ({what})"
        ) from None


def _check_sqlite_file(url: str, storage: str) -> None:
    """A reader's ``sqlite:///FILE`` must name a database that exists: SQLite creates a
    missing file on connect (through a dangling link too), as Optuna's journal would.

    Read from the text (``sqlite[+driver]:///FILE[?query]``), not by SQLAlchemy's parser,
    whose errors on another URL could echo a password before the masked ones below."""
    match = re.match(r"sqlite(\+\w+)?:///([^?]*)", url)
    if match is None or match.group(2) in ("", ":memory:"):
        return
    path = Path(match.group(2))
    if not path.exists():  # follows links: a dangling one is missing
        link = " (a link to no file)" if path.is_symlink() else ""
        raise ValueError(
            f"no SQLite database {shorten(path)}{link} ({storage_label(storage)}): is the "
            "path right?"
        )


def check_journal(path: Path, *, create: bool = True) -> None:
    """Refuse a ``--storage`` path that is not a journal file, or not a new one, before Optuna
    touches it: Optuna appends to whatever file it is given (a one-line text file reads as a
    journal whose last entry is still being written), and /dev/null fails on the fsync.

    ``create=False`` (a reader): a path with no file behind it is refused too, a dangling
    link included, since Optuna's ``JournalFileBackend`` would create the link's target.
    """
    name = shorten(path)
    try:
        info = path.stat()  # through a link: a journal on a shared disk may be linked to
    except (FileNotFoundError, NotADirectoryError) as exc:
        if not create:
            link = " (a link to no file)" if path.is_symlink() else ""
            raise ValueError(f"no journal file {name}{link}: is the path right?") from None
        if isinstance(exc, FileNotFoundError):
            return  # a new journal, created on open
        raise ValueError(f"--storage {name}: cannot use it: {exc.strerror or exc}") from None
    except OSError as exc:  # a loop of links, a name too long, a parent that is a file
        raise ValueError(f"--storage {name}: cannot use it: {exc.strerror or exc}") from None
    if stat.S_ISDIR(info.st_mode):
        raise ValueError(f"--storage {name}: is a folder; name a journal file")
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"--storage {name} is not a regular file; a journal is one")
    if info.st_size == 0:
        return  # created and not yet written, by another worker or a run killed at once
    try:
        with path.open("rb") as fh:
            first = fh.read(JOURNAL_PEEK).split(b"\n", 1)[0]
    except OSError as exc:
        raise ValueError(f"--storage {name}: cannot read it: {exc.strerror or exc}") from None
    try:
        entry = json.loads(first)
    except ValueError:  # not JSON, not UTF-8
        entry = None
    # Every journal starts with a study's creation: an operation code and its worker.
    if not (isinstance(entry, dict) and isinstance(entry.get("op_code"), int)
            and isinstance(entry.get("worker_id"), str)):  # fmt: skip
        raise ValueError(
            f"--storage {name} is not an Optuna journal file (its first line is no journal "
            "entry); name a journal, or a new file"
        )


def claim(storage: Any, trial_id: int) -> bool:
    """Take a waiting trial: True for the one worker whose WAITING → RUNNING went through."""
    import optuna
    from optuna.trial import TrialState

    try:
        return bool(storage.set_trial_state_values(trial_id, state=TrialState.RUNNING))
    except optuna.exceptions.UpdateFinishedTrialError:
        return False


def run_claimed(
    study: Any,
    trial_id: int,
    objective: Callable[[Any], float],
    callbacks: Sequence[Callable[[Any, Any], None]] = (),
) -> None:
    """Run the claimed trial ``trial_id`` with its heartbeat, as ``optimize`` runs one: its
    value, PRUNED on ``TrialPruned``, FAIL (and the error raised) on anything else; then
    each of ``callbacks`` with the study and the finished trial, as ``optimize`` calls them."""
    import optuna
    from optuna.storages._heartbeat import get_heartbeat_thread
    from optuna.trial import TrialState

    trial = optuna.Trial(study, trial_id)
    try:
        with get_heartbeat_thread(trial_id, study._storage):
            try:
                value = objective(trial)
            except optuna.TrialPruned:
                study.tell(trial, state=TrialState.PRUNED)
                return
            except BaseException:
                study.tell(trial, state=TrialState.FAIL)
                raise
        study.tell(trial, value)
    finally:
        frozen = study._storage.get_trial(trial_id) if callbacks else None
        if frozen is not None and frozen.state.is_finished():
            for callback in callbacks:
                callback(study, frozen)


def run_waiting(
    study: Any,
    objective: Callable[[Any], float],
    callbacks: Sequence[Callable[[Any, Any], None]] = (),
) -> bool:
    """Claim and run one waiting trial (a queued cell, a dead worker's retry); False if there
    was none left to claim. Never samples a new trial, unlike ``optimize``."""
    from optuna.trial import TrialState

    for frozen in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        if claim(study._storage, frozen._trial_id):
            run_claimed(study, frozen._trial_id, objective, callbacks)
            return True
    return False


def claim_identity(study: Any, identity: dict[str, Any], what: str) -> None:
    """Make ``identity`` the study's (the first worker writes it) or refuse a study of other
    settings; read back after writing, so two first workers with different settings at once
    cannot both pass. ``what``: the verb for the message ("tunes", "sweeps")."""
    import optuna

    found = study.user_attrs.get(IDENTITY_KEY)
    if found is None:
        study.set_user_attr(IDENTITY_KEY, identity)
        again = optuna.load_study(study_name=study.study_name, storage=study._storage)
        found = again.user_attrs.get(IDENTITY_KEY)
    if found != identity:
        raise ValueError(
            f"study {study.study_name!r} {what} {echo(found)}; this command {what} "
            f"{echo(identity)}: give another --study"
        )


def drain(
    study: Any,
    objective: Callable[[Any], float],
    interval: float,
    deadline: float,
    callbacks: Sequence[Callable[[Any, Any], None]] = (),
) -> None:
    """Run the study's waiting trials until none is waiting or running, failing stale ones
    (``callbacks`` as ``optimize``'s, after each trial this worker runs).

    What a worker does last: the retries of dead workers' trials are claimed from the queue
    and run, and the running trials of live workers are waited for (until ``deadline``, a
    ``time.monotonic()`` value), so that when it returns no dead worker's trial is RUNNING.
    """
    from optuna.storages import fail_stale_trials
    from optuna.trial import TrialState

    while time.monotonic() < deadline:
        fail_stale_trials(study)
        if run_waiting(study, objective, callbacks):
            continue
        if not study.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING)):
            return
        time.sleep(interval)
