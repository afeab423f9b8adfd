"""What :class:`~simplecar_env.vector.TaskVectorEnv` hands back beyond the kernels' rows,
laid out exactly as Gymnasium's sync vector env lays it out: the autoreset modes it takes,
partial resets' masks, a same-step autoreset's ``final_obs`` / ``final_info``, and the
drawn cars' ``info["car"]`` (model mismatch).

Each builder is a function of arrays, so the vector env's ``step`` reads as the order of
events; the key orders and masks follow ``VectorEnv._add_info``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from simplecar_env.randomize import CAR_FIELDS
from simplecar_env.schema import OutputSchema
from simplecar_env.validate import echo

__all__ = ["autoreset_mode", "final_step", "reset_mask", "with_car"]

# Each mode by the enum, by a snake-case name and by its value ("NextStep", as sync spells it).
AUTORESET_MODES = {
    key: mode for mode in AutoresetMode for key in (mode, mode.name.lower(), mode.value)
}


def autoreset_mode(value: Any) -> AutoresetMode:
    """``value`` as an :class:`AutoresetMode`: the enum, its snake-case name or its value."""
    try:
        mode = AUTORESET_MODES.get(value)
    except TypeError:  # unhashable: no mode, and a bad value is a ValueError here
        mode = None
    if mode is None:
        raise ValueError(
            f"autoreset_mode must be 'next_step', 'same_step' or 'disabled', got {echo(value)}"
        )
    return mode


def reset_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked as the sync vector env checks it, with its errors.

    Returns a read-only copy, the masks of the reset info: the caller's array is not aliased.
    """
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"`options['reset_mask']` must have shape `({n},)`, got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
    if not mask.any():
        raise ValueError(
            "`options['reset_mask']` must contain a boolean array with at least one True "
            f"value, got reset_mask={echo(mask)}"
        )
    mask = mask.copy()
    mask.setflags(write=False)
    return mask


def with_car(
    info: dict[str, Any], cars: np.ndarray, mask: np.ndarray, first: bool, reset: Sequence[str]
) -> dict[str, Any]:
    """``info`` with the cars ``mask`` reset: their ``info["car"]`` (rows of ``cars``, the
    episodes' drawn cars, :data:`~simplecar_env.randomize.CAR_FIELDS`), as sync adds it.

    Sync meets a reset car's ``car`` key right after its reset keys (``reset``): ``first``
    puts it there (car 0 was reset, so its info set the order), else it comes last.
    """
    car: dict[str, Any] = {}
    for j, name in enumerate(CAR_FIELDS):
        car[name] = np.where(mask, cars[:, j], 0.0)
        car["_" + name] = mask
    if not first:
        return {**info, "car": car, "_car": mask}
    reset_keys = [k for key in reset for k in (key, "_" + key)]
    head = {k: info[k] for k in reset_keys if k in info}
    return {**head, "car": car, "_car": mask, **info}


def final_step(
    outputs: OutputSchema, out: np.ndarray, obs: np.ndarray, done: np.ndarray, rows: np.ndarray
) -> tuple[dict[str, Any], np.ndarray]:
    """The ended episodes' last step (cars ``rows``, mask ``done``), as a same-step autoreset
    reports it: ``final_obs`` an object array of their observations (None elsewhere) and
    ``final_info`` their infos (zeros elsewhere), with masks. Returns that and the results'
    columns ``(width, N)`` (column-major: zeroing it is one memset)."""
    n = len(done)
    final_cols = np.zeros((outputs.width, n))
    final_cols[:, rows] = out[rows].T
    final_info, _ = outputs.batched_columns(final_cols, done, done)
    final_obs = np.empty(n, dtype=object)
    for i in rows.tolist():
        final_obs[i] = obs[i].copy()
    final = {"final_obs": final_obs, "_final_obs": done, "final_info": final_info}
    final["_final_info"] = done
    return final, final_cols
