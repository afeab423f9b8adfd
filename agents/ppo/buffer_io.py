"""Replay buffers as data: an off-policy checkpoint's buffer, saved and loaded without pickle.

SB3's ``save_replay_buffer`` pickles the whole buffer object, so loading one runs whatever
the file holds. A checkpoint of ``simplecar train --algo sac|tqc`` instead keeps its buffer
as an ``.npz`` of plain arrays: every array the buffer holds (``observations`` and
``next_observations``, one array per key for a ``Dict`` space, ``actions``, ``rewards``,
``dones``, ``timeouts``, and HER's episode bookkeeping ``ep_start``, ``ep_length``,
``_current_ep_start``), cut to the filled rows, plus ``pos`` and ``full``.

Loading reads it with ``allow_pickle=False`` into a fresh buffer built from the run's own
config, and checks each array against the one it replaces: the same names, dtypes and
shapes (the filled rows of it), finite floats. HER's per-transition ``infos`` are an object
array; they are only used with ``copy_info_dict``, which ``simplecar train`` leaves off
(the goal tasks' ``compute_reward`` reads no info), so they are not saved.
"""

from __future__ import annotations

import os
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_open
from simplecar_env.validate import echo

__all__ = ["BUFFER_FORMAT", "load_buffer", "new_buffer", "restore_buffer", "save_buffer"]

BUFFER_FORMAT = "simplecar-replay-buffer/1"
MAX_BUFFER_FILE_BYTES = 1 << 33  # 8 GiB: far above any buffer a config allows here
_SEP = "/"  # "observations/achieved_goal": a Dict space's key within an array's name
_SCALARS = ("pos", "full")
_SKIPPED = ("infos",)  # HER's object array of info dicts (copy_info_dict only)
_WHOLE = ("_current_ep_start",)  # HER: (n_envs,) where each car's episode began, kept whole


def _arrays(buffer: Any) -> dict[str, np.ndarray]:
    """Every full-capacity array the buffer holds, by name (a Dict's keys as ``name/key``)."""
    found: dict[str, np.ndarray] = {}
    for name, value in vars(buffer).items():
        if name in _SKIPPED or name in _WHOLE:
            continue
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            if value.shape[0] == buffer.buffer_size and value.dtype != object:
                found[name] = value
        elif isinstance(value, dict) and value:
            for key, part in value.items():
                if isinstance(part, np.ndarray) and part.shape[:1] == (buffer.buffer_size,):
                    found[f"{name}{_SEP}{key}"] = part
    return found


def _filled(buffer: Any) -> int:
    return buffer.buffer_size if buffer.full else int(buffer.pos)


def save_buffer(buffer: Any, path: str | os.PathLike[str]) -> None:
    """``buffer``'s contents as an ``.npz`` of plain arrays at ``path``, atomically."""
    rows = _filled(buffer)
    arrays = {name: a[:rows] for name, a in _arrays(buffer).items()}
    arrays.update({name: getattr(buffer, name) for name in _WHOLE if hasattr(buffer, name)})
    arrays["format"] = np.array(BUFFER_FORMAT)
    arrays["class"] = np.array(type(buffer).__name__)
    arrays["pos"] = np.array(int(buffer.pos), dtype=np.int64)
    arrays["full"] = np.array(bool(buffer.full))
    with atomic_open(path) as fh:
        np.savez(fh, **arrays)  # type: ignore[arg-type]


def load_buffer(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The arrays of a buffer file written by :func:`save_buffer`, read as data only.

    ``FileNotFoundError`` if missing; ``ValueError`` naming the file if it is not one.
    The arrays are checked against a buffer by :func:`restore_buffer`.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"replay buffer not found: {path}")
    try:  # the unpacked size: a small compressed file may declare huge arrays
        with zipfile.ZipFile(path) as archive:
            unpacked = sum(info.file_size for info in archive.infolist())
    except (zipfile.BadZipFile, OSError) as exc:
        raise ValueError(f"replay buffer is corrupt: {path}: {echo(exc)}") from None
    if unpacked > MAX_BUFFER_FILE_BYTES:
        raise ValueError(f"replay buffer file is too large: {path} ({unpacked:,} bytes unpacked)")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception as exc:  # zip, format and pickle refusals alike
        raise ValueError(f"replay buffer is corrupt: {path}: {echo(exc)}") from None
    if str(arrays.get("format", "")) != BUFFER_FORMAT:
        raise ValueError(f"replay buffer is corrupt: {path}: not a {BUFFER_FORMAT} file")
    return arrays


def _check_episodes(arrays: dict[str, np.ndarray], pos: int, full: bool, size: int,
                    bad: Any) -> None:  # fmt: skip
    """HER's episode bookkeeping must describe episodes inside the filled rows.

    HER samples only rows whose episode length is set (``ep_length > 0``), and a relabelled
    goal from the rows of that episode, ``ep_start .. ep_start + ep_length``: those must hold
    the row itself and lie in the filled part, or HER would sample goals of empty rows (zeros)
    or crash. Each car's current episode starts in the filled part (or at ``pos``).
    """
    starts, lengths = arrays["ep_start"], arrays["ep_length"]
    current = arrays["_current_ep_start"]
    if np.any(lengths < 0) or np.any(lengths > size) or np.any(starts < 0) \
            or np.any(starts >= size):  # fmt: skip
        raise bad("ep_start or ep_length out of range")
    if np.any(current < 0) or np.any(current > (size - 1 if full else pos)):
        raise bad("_current_ep_start lies outside the filled rows")
    row = np.arange(starts.shape[0])[:, None]
    finished = lengths > 0
    offset = (row - starts) % size
    if np.any(finished & (offset >= lengths)):
        raise bad("a row lies outside the episode its ep_start and ep_length give")
    if not full and np.any(finished & ((starts > row) | (starts + lengths > pos))):
        raise bad("an episode runs past the filled rows")


def restore_buffer(buffer: Any, arrays: dict[str, np.ndarray], path: Path) -> None:
    """Fill the fresh ``buffer`` with :func:`load_buffer`'s ``arrays``; ``ValueError`` if they
    are not this buffer's: another class, array set, dtype, shape or size, or bad values."""

    def bad(why: str) -> ValueError:
        return ValueError(f"replay buffer {path} does not fit this run: {why}")

    if str(arrays.get("class", "")) != type(buffer).__name__:
        raise bad(f"it is a {echo(arrays.get('class'))}, the run uses {type(buffer).__name__}")
    for key in _SCALARS:
        if key not in arrays or arrays[key].shape != ():
            raise bad(f"{key} is missing or not a scalar")
    if arrays["full"].dtype != np.bool_ or arrays["pos"].dtype.kind != "i":
        raise bad("pos must be an int and full a bool")
    pos, full = int(arrays["pos"]), bool(arrays["full"])
    if not 0 <= pos < buffer.buffer_size:
        raise bad(f"pos {pos} is outside the buffer of {buffer.buffer_size}")
    rows = buffer.buffer_size if full else pos
    targets = _arrays(buffer)
    whole = {name: getattr(buffer, name) for name in _WHOLE if hasattr(buffer, name)}
    given = {k for k in arrays if k not in ("format", "class", *_SCALARS)}
    if given != set(targets) | set(whole):
        raise bad(f"it holds {sorted(given)}, the buffer {sorted(set(targets) | set(whole))}")
    for name, target in whole.items():
        if arrays[name].dtype != target.dtype or arrays[name].shape != target.shape:
            raise bad(f"{name} is {arrays[name].dtype} {arrays[name].shape}, expected "
                      f"{target.dtype} {target.shape}")  # fmt: skip
    for name, target in targets.items():
        a = arrays[name]
        if a.dtype != target.dtype or a.shape != (rows, *target.shape[1:]):
            raise bad(
                f"{name} is {a.dtype} {a.shape}, expected {target.dtype} "
                f"{(rows, *target.shape[1:])}"
            )
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise bad(f"{name} holds non-finite values")
    for name in ("dones", "timeouts"):
        if name in arrays and not np.isin(arrays[name], (0.0, 1.0)).all():
            raise bad(f"{name} must be 0 or 1")
    if "actions" in arrays and np.any(np.abs(arrays["actions"]) > 1.0):
        raise bad("actions must lie in [-1, 1] (SB3 stores them scaled)")
    ep_length = targets.get("ep_length")
    if ep_length is not None:
        _check_episodes(arrays, pos, full, buffer.buffer_size, bad)
    for name, target in targets.items():
        target[:rows] = arrays[name]
    for name, target in whole.items():
        target[...] = arrays[name]
    buffer.pos, buffer.full = pos, full
    if ep_length is not None:
        # The episodes under way at the checkpoint end there: training goes on from fresh
        # resets, so they must not run on into the next ones (what rl-zoo does on loading);
        # SB3 warns that it does so.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            buffer.truncate_last_trajectory()


def new_buffer(config: Any) -> Any:
    """An empty replay buffer of the run ``config`` (a SAC/TQC
    :class:`~agents.ppo.config.TrainConfig`), built as SB3 builds the model's; a HER buffer
    without its env, which :meth:`set_env` gives it."""
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
    from stable_baselines3.common.utils import get_device

    from agents.ppo.train import algorithm_kwargs

    kwargs = algorithm_kwargs(config)
    observation_space, action_space = config.task_spec.spaces(config.env_config())
    cls = kwargs.get("replay_buffer_class")
    if cls is None:
        cls = DictReplayBuffer if config.goal_conditioned else ReplayBuffer
    extra = dict(kwargs.get("replay_buffer_kwargs") or {})
    if issubclass(cls, HerReplayBuffer):
        extra["env"] = None
    return cls(
        config.sac.buffer_size,
        observation_space,
        action_space,
        device=get_device(config.device),
        n_envs=config.n_envs,
        **extra,
    )
