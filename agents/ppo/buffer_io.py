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
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_open
from simplecar_env.validate import echo

__all__ = ["BUFFER_FORMAT", "load_buffer", "restore_buffer", "save_buffer"]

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
    if path.stat().st_size > MAX_BUFFER_FILE_BYTES:
        raise ValueError(f"replay buffer file is too large: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception as exc:  # zip, format and pickle refusals alike
        raise ValueError(f"replay buffer is corrupt: {path}: {echo(exc)}") from None
    if str(arrays.get("format", "")) != BUFFER_FORMAT:
        raise ValueError(f"replay buffer is corrupt: {path}: not a {BUFFER_FORMAT} file")
    return arrays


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
    ep_length = targets.get("ep_length")
    if ep_length is not None:  # HER: each stored episode's length bounds its sampling
        lengths, starts = arrays["ep_length"], arrays["ep_start"]
        if np.any(lengths < 0) or np.any(lengths > buffer.buffer_size):
            raise bad("ep_length out of range")
        current = arrays["_current_ep_start"]
        if np.any(starts < 0) or np.any(starts >= buffer.buffer_size) or np.any(current < 0) \
                or np.any(current >= buffer.buffer_size):  # fmt: skip
            raise bad("ep_start out of range")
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
