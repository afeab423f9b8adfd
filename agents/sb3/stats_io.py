"""VecNormalize statistics as data: an ``.npz`` of plain arrays, never a pickle.

SB3 saves ``VecNormalize`` as a plain pickle, so loading one runs what the file holds. A run
of ``simplecar train`` keeps its statistics as ``vecnormalize.npz`` (:func:`save_stats`),
read back with ``allow_pickle=False`` through the bounded zip reader of
:mod:`agents.archives` (its entries counted and what their ``.npy`` headers declare capped
before anything is unpacked), then every key, dtype and shape checked, and the values finite
and of the run's observation size. An old pickled
``vecnormalize.pkl`` is read only by :func:`read_pickled_vecnormalize`, under
``trust_pickle``. :class:`ObsNormalizer` applies the statistics at inference, as
``VecNormalize(training=False)`` does.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.archives import ENTRY_MARGIN, open_npz
from agents.atomic import atomic_open
from agents.sb3.config import TrainConfig
from simplecar_env.validate import echo

__all__ = [
    "STATS_FORMAT",
    "ObsNormalizer",
    "load_stats",
    "new_vec_normalize",
    "read_pickled_vecnormalize",
    "restore_stats",
    "save_stats",
]

STATS_FORMAT = "simplecar-vecnormalize/1"
MAX_STATS_BYTES = 1 << 24


def new_vec_normalize(venv: Any, config: TrainConfig) -> Any:
    """The training ``VecNormalize`` of ``config`` around ``venv``, with fresh statistics."""
    from stable_baselines3.common.vec_env import VecNormalize

    return VecNormalize(
        venv,
        norm_obs=True,
        norm_reward=config.normalize_reward,
        clip_obs=config.clip_obs,
        gamma=config.ppo.gamma,
    )


def save_stats(vec_normalize: Any, path: str | os.PathLike[str]) -> None:
    """A ``VecNormalize``'s statistics and settings as an ``.npz`` of plain arrays, atomically."""
    arrays = {
        "format": np.array(STATS_FORMAT),
        "obs_mean": vec_normalize.obs_rms.mean,
        "obs_var": vec_normalize.obs_rms.var,
        "obs_count": np.array(vec_normalize.obs_rms.count, dtype=np.float64),
        "ret_mean": np.asarray(vec_normalize.ret_rms.mean, dtype=np.float64),
        "ret_var": np.asarray(vec_normalize.ret_rms.var, dtype=np.float64),
        "ret_count": np.array(vec_normalize.ret_rms.count, dtype=np.float64),
        "returns": np.asarray(vec_normalize.returns, dtype=np.float64),
        "clip_obs": np.array(vec_normalize.clip_obs, dtype=np.float64),
        "clip_reward": np.array(vec_normalize.clip_reward, dtype=np.float64),
        "epsilon": np.array(vec_normalize.epsilon, dtype=np.float64),
        "gamma": np.array(vec_normalize.gamma, dtype=np.float64),
        "norm_obs": np.array(vec_normalize.norm_obs),
        "norm_reward": np.array(vec_normalize.norm_reward),
    }
    with atomic_open(path) as fh:
        np.savez(fh, **arrays)  # type: ignore[arg-type]


_STATS_SCALARS = ("obs_count", "ret_mean", "ret_var", "ret_count", "clip_obs", "clip_reward",
                  "epsilon", "gamma")  # fmt: skip
_STATS_FLAGS = ("norm_obs", "norm_reward")
_STATS_KEYS = ("format", "obs_mean", "obs_var", "returns", *_STATS_SCALARS, *_STATS_FLAGS)


def load_stats(path: str | os.PathLike[str], obs_dim: int | None = None) -> dict[str, np.ndarray]:
    """The arrays of a statistics file written by :func:`save_stats`, every one checked.

    ``obs_dim``: the observation size they must have (default: SimpleCar-v0's).
    """
    from simplecar_env.kernel import OBS_DIM

    if obs_dim is None:
        obs_dim = OBS_DIM
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"normalisation statistics not found: {path}")
    if path.stat().st_size > MAX_STATS_BYTES:
        raise ValueError(f"normalisation statistics file is too large: {path}")

    def bad(why: str) -> ValueError:
        return ValueError(f"normalisation statistics are corrupt: {path}: {why}")

    # What the .npy headers declare, before any array is unpacked: a compressed file under
    # the cap could otherwise unpack to a thousand times more.
    with open_npz(path, bad, max_entries=len(_STATS_KEYS) + ENTRY_MARGIN,
                  max_bytes=MAX_STATS_BYTES, what="normalisation statistics file",
                  kind=f"a {STATS_FORMAT} file") as npz:  # fmt: skip
        stats = {key: npz.read(key) for key in npz.headers}

    if str(stats.get("format", "")) != STATS_FORMAT:
        raise bad(f"not a {STATS_FORMAT} file")
    missing = [k for k in ("obs_mean", "obs_var", "returns", *_STATS_SCALARS, *_STATS_FLAGS)
               if k not in stats]  # fmt: skip
    if missing:
        raise bad(f"missing {missing}")
    for key in ("obs_mean", "obs_var", "returns", *_STATS_SCALARS):
        a = stats[key]
        if a.dtype.kind != "f" or not np.all(np.isfinite(a)):
            raise bad(f"{key} must hold finite floats, got {a.dtype} {echo(a)}")
    for key, shape in (("obs_mean", (obs_dim,)), ("obs_var", (obs_dim,))):
        if stats[key].shape != shape:
            raise bad(f"{key} must have shape {shape}, got {stats[key].shape}")
    if stats["returns"].ndim != 1:
        raise bad("returns must be one-dimensional")
    for key in _STATS_SCALARS:
        if stats[key].shape != ():
            raise bad(f"{key} must be a scalar, got shape {stats[key].shape}")
    for key in _STATS_FLAGS:
        if stats[key].dtype != np.bool_ or stats[key].shape != ():
            raise bad(f"{key} must be a bool")
    if np.any(stats["obs_var"] < 0) or stats["ret_var"] < 0 or not stats["epsilon"] > 0:
        raise bad("a variance is negative or epsilon is not positive")
    if not (stats["clip_obs"] > 0 and stats["clip_reward"] > 0):
        raise bad("clip_obs and clip_reward must be positive")
    return stats


def restore_stats(vec_normalize: Any, stats: dict[str, np.ndarray]) -> None:
    """Put :func:`load_stats`'s arrays back into a ``VecNormalize`` built with the same env."""
    if stats["obs_mean"].shape != vec_normalize.obs_rms.mean.shape:
        raise ValueError(
            f"normalisation statistics are for observations of shape {stats['obs_mean'].shape}, "
            f"not {vec_normalize.obs_rms.mean.shape}"
        )
    vec_normalize.obs_rms.mean = stats["obs_mean"].astype(np.float64)
    vec_normalize.obs_rms.var = stats["obs_var"].astype(np.float64)
    vec_normalize.obs_rms.count = float(stats["obs_count"])
    vec_normalize.ret_rms.mean = float(stats["ret_mean"])
    vec_normalize.ret_rms.var = float(stats["ret_var"])
    vec_normalize.ret_rms.count = float(stats["ret_count"])
    if stats["returns"].shape == vec_normalize.returns.shape:
        vec_normalize.returns = stats["returns"].copy()


def read_pickled_vecnormalize(path: Path) -> Any:
    """Unpickle an old ``vecnormalize.pkl``. It runs any code in the file: callers check
    ``trust_pickle`` right before calling this, never earlier."""
    import pickle

    try:
        with path.open("rb") as fh:
            old = pickle.load(fh)  # noqa: S301 - the caller holds trust_pickle
    except Exception as exc:
        raise ValueError(f"normalisation statistics are corrupt: {path}: {echo(exc)}") from None
    if not all(hasattr(old, k) for k in ("obs_rms", "ret_rms", "clip_obs", "epsilon")):
        raise ValueError(f"{path} does not hold VecNormalize statistics")
    return old


class ObsNormalizer:
    """Frozen observation statistics, applied as SB3's ``VecNormalize`` does at evaluation.

    ``clip((obs − mean) / √(var + ε), ±clip_obs)``, the same formula and dtypes, without an
    env and without a pickle.
    """

    def __init__(
        self, mean: np.ndarray, var: np.ndarray, clip_obs: float, epsilon: float, norm_obs: bool
    ) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self.norm_obs = bool(norm_obs)

    @classmethod
    def load(cls, path: str | os.PathLike[str], obs_dim: int | None = None) -> ObsNormalizer:
        s = load_stats(path, obs_dim)
        return cls(
            s["obs_mean"], s["obs_var"], float(s["clip_obs"]), float(s["epsilon"]),
            bool(s["norm_obs"]),
        )  # fmt: skip

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return obs
        scaled = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)
