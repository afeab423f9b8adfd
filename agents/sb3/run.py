"""The run folder of ``simplecar train``: its file names, checkpoints, evaluations, learning curve.

This module owns the folder's layout: every other module takes the names from here.

A run folder holds::

    .simplecar-run         the marker, and the lock a training holds for the run's life
    config.yaml            the resolved TrainConfig (env spelled out in full; every key)
    command.txt            every command that wrote to this folder, one per line, with versions
    model.zip              the final model            vecnormalize.npz       its obs statistics
    best_model.zip         the best evaluated model   best_vecnormalize.npz  its obs statistics
    evaluations.npz        SB3's EvalCallback format: timesteps, results, ep_lengths, successes
    checkpoints/           rl_model_<N>_steps.zip + rl_model_vecnormalize_<N>_steps.npz
                           (SAC/TQC: + rl_model_replay_buffer_<N>_steps.npz, the last two)
    tb/                    TensorBoard logs (one PPO_1, SAC_1 or TQC_1, continued on resume)
    learning_curve.png     eval success rate, return and time to goal vs timesteps

Models and statistics are data, never pickles (:mod:`agents.sb3.model_io`). Every file is
written to a temporary name beside it and moved into place with ``os.replace``, so a run
killed at any moment (SIGKILL included) leaves each file either old or new, never torn.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from agents.archives import ENTRY_MARGIN, open_npz
from agents.atomic import TMP_SUFFIX, atomic_open
from agents.evaluate import mean_time_to_goal
from agents.layouts import (  # the run folder's names: the layout module owns them
    BEST_MODEL_FILE,
    BUFFER_SUFFIX,
    CHECKPOINT_DIR,
    CHECKPOINT_PREFIX,
    CONFIG_FILE,
    MODEL_FILE,
    RUN_MARKER,
    STATS_SUFFIX,
)
from agents.sb3.config import HerConfig, PolicyConfig, PPOConfig, SACConfig, TrainConfig
from simplecar_env.config import EnvConfig
from simplecar_env.configfile import read_yaml
from simplecar_env.dynamics import CarParams
from simplecar_env.randomize import Randomization
from simplecar_env.tasks import ALL_TASKS, ENV_ID

try:  # POSIX; elsewhere a run folder is not locked (see run_lock)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

# SB3 CheckpointCallback's names: <prefix>_<N>_steps.zip, <prefix>_vecnormalize_<N>_steps.*.
_CHECKPOINT_RE = re.compile(r"(.+)_(\d+)_steps")


class RunLockedError(ValueError):
    """Another process is writing to the run folder."""


@contextmanager
def run_lock(run_dir: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold ``run_dir``'s exclusive lock for the block; refuse at once if another holds it.

    The lock is an ``fcntl.flock`` on the marker file, so the kernel drops it when its
    holder dies, SIGKILL included: a killed run never leaves a stale lock. Two
    ``simplecar train`` into one folder would otherwise both run and interleave their files.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    marker = run_dir / RUN_MARKER
    try:
        fd = os.open(marker, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError as exc:  # ELOOP: a link planted at the marker
        raise ValueError(f"cannot open {marker}: {exc.strerror}") from None
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = marker.read_text(errors="replace").strip()[:200]
                raise RunLockedError(
                    f"{run_dir} is in use by another simplecar train ({holder or 'locked'}); "
                    "wait for it to finish, or pick another --run-dir"
                ) from None
            except OSError as exc:  # no locks on this file system (some NFS, FUSE)
                raise ValueError(
                    f"cannot lock {marker} ({exc.strerror}): this file system does not "
                    "support file locks; train into a local folder"
                ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"simplecar run folder; locked by pid {os.getpid()}\n".encode())
        yield marker
    finally:
        os.close(fd)  # releases the lock


def default_run_dir(seed: int, root: str | os.PathLike[str] = "runs") -> Path:
    """``runs/<YYYYmmdd-HHMMSS>-seed<N>``, with a ``-2``, ``-3``… suffix if that exists."""
    stem = f"{datetime.now():%Y%m%d-%H%M%S}-seed{seed}"
    path = Path(root) / stem
    k = 2
    while path.exists():
        path = Path(root) / f"{stem}-{k}"
        k += 1
    return path


def remove_stale_tmp(run_dir: str | os.PathLike[str]) -> list[Path]:
    """Delete the temporary files a killed run left behind; returns what was removed."""
    run_dir = Path(run_dir)
    stale = [p for p in run_dir.rglob(f".*{TMP_SUFFIX}") if p.is_file()]
    for p in stale:
        p.unlink()
    return stale


def vecnormalize_path(model_path: str | os.PathLike[str], suffix: str = STATS_SUFFIX) -> Path:
    """The normalisation statistics that belong to the model file ``model_path``.

    ``model.zip`` → ``vecnormalize.npz``; ``best_model.zip`` → ``best_vecnormalize.npz``;
    an SB3 checkpoint ``P_<N>_steps.zip`` → ``P_vecnormalize_<N>_steps.npz``; any other
    ``X.zip`` → ``X_vecnormalize.npz`` if that exists, else ``vecnormalize.npz``. With
    ``suffix=".pkl"``, the same names in the old pickled format.
    """
    model_path = Path(model_path)
    folder, stem = model_path.parent, model_path.stem
    if model_path.name == MODEL_FILE:
        return folder / f"vecnormalize{suffix}"
    if model_path.name == BEST_MODEL_FILE:
        return folder / f"best_vecnormalize{suffix}"
    if m := _CHECKPOINT_RE.fullmatch(stem):
        return folder / f"{m[1]}_vecnormalize_{m[2]}_steps{suffix}"
    own = folder / f"{stem}_vecnormalize{suffix}"
    return own if own.is_file() else folder / f"vecnormalize{suffix}"


# ---------------------------------------------------------------------------------------
# Checkpoints.


@dataclass(frozen=True)
class Checkpoint:
    """A saved training state: the model and, if normalised, its VecNormalize statistics;
    for SAC/TQC also its replay buffer (:mod:`agents.sb3.buffer_io`)."""

    timesteps: int
    model: Path
    vecnormalize: Path

    @property
    def replay_buffer(self) -> Path:
        """``rl_model_replay_buffer_<N>_steps.npz`` (SB3's name, as data, not a pickle)."""
        name = f"{CHECKPOINT_PREFIX}_replay_buffer_{self.timesteps}_steps{BUFFER_SUFFIX}"
        return self.model.parent / name


def checkpoint_at(run_dir: str | os.PathLike[str], timesteps: int) -> Checkpoint:
    """Where the checkpoint of ``timesteps`` lives (SB3 CheckpointCallback's file names)."""
    model = Path(run_dir) / CHECKPOINT_DIR / f"{CHECKPOINT_PREFIX}_{timesteps}_steps.zip"
    return Checkpoint(timesteps, model, vecnormalize_path(model))


def list_checkpoints(run_dir: str | os.PathLike[str]) -> list[Checkpoint]:
    """The checkpoints of ``run_dir``, oldest first."""
    folder = Path(run_dir) / CHECKPOINT_DIR
    if not folder.is_dir():
        return []
    steps = [
        int(m[2])
        for p in folder.iterdir()
        if p.suffix == ".zip"
        and (m := _CHECKPOINT_RE.fullmatch(p.stem))
        and m[1] == CHECKPOINT_PREFIX
    ]
    return [checkpoint_at(run_dir, n) for n in sorted(steps)]


def latest_checkpoint(run_dir: str | os.PathLike[str], normalize: bool) -> Checkpoint:
    """The newest checkpoint; ``FileNotFoundError`` naming what is missing if there is none."""
    checkpoints = list_checkpoints(run_dir)
    if not checkpoints:
        raise FileNotFoundError(f"no checkpoint to resume from in {Path(run_dir) / CHECKPOINT_DIR}")
    newest = checkpoints[-1]
    # Statistics are written before their model, so a model without them was tampered with.
    if normalize and not newest.vecnormalize.is_file():
        raise FileNotFoundError(
            f"checkpoint {newest.model} has no normalisation statistics {newest.vecnormalize}"
        )
    return newest


# ---------------------------------------------------------------------------------------
# The run's config.yaml

# The sections of a resolved run config, and the dataclass each must fill completely.
_SECTIONS: dict[type, dict[str, type]] = {
    TrainConfig: {
        "ppo": PPOConfig,
        "sac": SACConfig,
        "her": HerConfig,
        "policy": PolicyConfig,
        "env": EnvConfig,
    },  # fmt: skip
    EnvConfig: {"car": CarParams, "randomize": Randomization},
}


# Keys a later version added, with the value every file written before it meant: a run folder
# or model of version 0.1 trained SimpleCar-v0, the only task there was.
ADDED_KEYS: dict[type, frozenset[str]] = {
    TrainConfig: frozenset({"task", "algo", "sac", "her"}),
    # Model mismatch (0.3): every task's config, so keyed by the base class; so are a task's
    # own later settings (0.6: SimpleCarTour-v0's lookahead, SimpleCarObstacles-v0's
    # min_obstacles), whose defaults are the observation and layouts before them.
    EnvConfig: frozenset(
        {"randomize", "observation_noise", "action_delay", "lookahead", "min_obstacles"}
    ),
}


def missing_keys(cls: type, data: Any, prefix: str = "") -> list[str]:
    """The dotted keys of ``cls`` (and its sections, in full) that ``data`` lacks.

    A key of :data:`ADDED_KEYS` may be absent: it then takes its default.
    """
    from dataclasses import fields

    if not isinstance(data, dict):
        return [prefix.rstrip(".") or "(the whole file)"]
    sections = dict(_SECTIONS.get(EnvConfig if issubclass(cls, EnvConfig) else cls, {}))
    if cls is TrainConfig:  # the env section is the task's config, SimpleCar-v0's or another
        name = data.get("task", ENV_ID)
        task = ALL_TASKS.get(name) if isinstance(name, str) else None
        sections["env"] = task.config_class if task is not None else EnvConfig
    added = ADDED_KEYS.get(EnvConfig if issubclass(cls, EnvConfig) else cls, frozenset())
    missing = []
    for f in fields(cls):
        if f.name not in data:
            if f.name not in added:
                missing.append(prefix + f.name)
        elif f.name in sections:
            missing += missing_keys(sections[f.name], data[f.name], f"{prefix}{f.name}.")
    return missing


def load_run_config(run_dir: str | os.PathLike[str]) -> TrainConfig:
    """The run's ``config.yaml``, which must hold every key: a damaged file is refused.

    A run folder's config is written resolved, so a missing key means the file was cut short
    or edited; filling the gap with a default would train another run than the one begun.
    """
    path = Path(run_dir) / CONFIG_FILE
    data = read_yaml(path, "run config")
    missing = missing_keys(TrainConfig, data)
    if missing:
        shown = ", ".join(missing[:8]) + (
            f" and {len(missing) - 8} more" if len(missing) > 8 else ""
        )
        raise ValueError(
            f"{path}: damaged run config, missing {shown}; a run folder's config.yaml holds "
            "every key (restore it, or start a new run in another folder)"
        )
    try:
        return TrainConfig.from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# ---------------------------------------------------------------------------------------
# evaluations.npz


EVAL_KEYS = ("timesteps", "results", "ep_lengths", "successes")  # successes: not in early runs
MAX_EVALUATIONS_BYTES = 1 << 30


@dataclass
class EvalHistory:
    """EvalCallback's record: one row per evaluation, one column per episode."""

    timesteps: list[int]
    results: list[list[float]]  # episode returns
    ep_lengths: list[list[int]]  # [steps]
    successes: list[list[bool]]

    @classmethod
    def empty(cls) -> EvalHistory:
        return cls([], [], [], [])

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> EvalHistory:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"evaluations not found: {path}")

        def corrupt(why: str) -> ValueError:
            return ValueError(f"evaluations file is corrupt: {path}: {why}")

        # Through the bounded reader, as every zip read as data: a small file could declare
        # gigabytes. The cap is far above any run's (10,000 evaluations of 1,000 episodes).
        try:
            with open_npz(path, corrupt, max_entries=len(EVAL_KEYS) + ENTRY_MARGIN,
                          max_bytes=MAX_EVALUATIONS_BYTES, what="evaluations file",
                          kind="an evaluations file") as npz:  # fmt: skip
                missing = [k for k in EVAL_KEYS[:3] if k not in npz.headers]
                if missing:
                    raise corrupt(f"no {missing}")
                data = {k: npz.read(k) for k in EVAL_KEYS if k in npz.headers}
            history = cls(
                [int(t) for t in data["timesteps"]],
                [list(map(float, r)) for r in data["results"]],
                [list(map(int, r)) for r in data["ep_lengths"]],
                [list(map(bool, r)) for r in data["successes"]] if "successes" in data else [],
            )
        except ValueError:
            raise
        except Exception as exc:  # shapes and types that are no evaluations
            raise corrupt(f"{type(exc).__name__}: {exc}") from None
        return history

    def save(self, path: str | os.PathLike[str]) -> None:
        arrays: dict[str, Any] = {
            "timesteps": np.asarray(self.timesteps, dtype=np.int64),
            "results": np.asarray(self.results, dtype=np.float64),
            "ep_lengths": np.asarray(self.ep_lengths, dtype=np.int64),
        }
        if self.successes:
            arrays["successes"] = np.asarray(self.successes, dtype=bool)
        with atomic_open(path) as fh:
            np.savez(fh, **arrays)

    def until(self, timesteps: int) -> EvalHistory:
        """The evaluations made at or before ``timesteps``."""
        keep = [i for i, t in enumerate(self.timesteps) if t <= timesteps]
        return EvalHistory(
            [self.timesteps[i] for i in keep],
            [self.results[i] for i in keep],
            [self.ep_lengths[i] for i in keep],
            [self.successes[i] for i in keep] if self.successes else [],
        )

    @property
    def mean_returns(self) -> np.ndarray:
        return np.array([np.mean(r) for r in self.results])

    @property
    def success_rates(self) -> np.ndarray:
        return np.array([np.mean(s) for s in self.successes])

    def mean_times_to_goal(self, dt: float) -> np.ndarray:
        """Mean episode time over the successful episodes of each evaluation [s]."""
        return np.array(
            [
                mean_time_to_goal(lengths, success) * dt
                for lengths, success in zip(self.ep_lengths, self.successes, strict=True)
            ]
        )


def plot_learning_curve(
    history: EvalHistory, path: str | os.PathLike[str], dt: float, title: str = ""
) -> None:
    """Eval success rate, return and time to goal vs timesteps, as a PNG."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    from agents.plotting import save_figure

    steps = np.asarray(history.timesteps)
    fig = Figure(figsize=(7, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    ax_success, ax_return, ax_time = axes
    if history.successes:
        ax_success.plot(steps, 100 * history.success_rates, marker=".", color="tab:green")
        ax_success.axhline(95, color="grey", lw=0.8, ls="--")
        times = history.mean_times_to_goal(dt)
        ax_time.plot(steps, times, marker=".", color="tab:purple")
        if np.isfinite(times).any():  # a log axis needs a value to show
            ax_time.set_yscale("log")
            plain = FuncFormatter(lambda value, _: f"{value:g}")
            ax_time.yaxis.set_major_formatter(plain)
            ax_time.yaxis.set_minor_formatter(plain)
    ax_success.set(ylabel="success rate [%]", ylim=(-2, 102))
    returns = [np.asarray(r) for r in history.results]
    mean = np.array([r.mean() for r in returns])
    std = np.array([r.std() for r in returns])
    ax_return.plot(steps, mean, marker=".", color="tab:blue")
    ax_return.fill_between(steps, mean - std, mean + std, color="tab:blue", alpha=0.2)
    ax_return.set(ylabel="return (mean ± std)")
    ax_time.set(ylabel="time to goal [s]\n(successes)", xlabel="timesteps")
    for ax in axes:
        ax.grid(alpha=0.3)
    n = len(history.results[0]) if history.results else 0
    fig.suptitle(f"{title}  ({n} deterministic eval episodes per point)".strip())
    save_figure(fig, path)
