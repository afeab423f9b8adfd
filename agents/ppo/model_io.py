"""Model and statistics files as data: nothing read from a file ever runs.

An SB3 model archive pickles (cloudpickle) its spaces, policy class, schedules and kwargs into
its ``data`` entry, so ``PPO.load`` of a crafted file runs the crafter's code, and
``VecNormalize`` statistics are a plain pickle. This module never unpickles either:

- a model we save is SB3's own archive (so SB3 and rl-zoo tools still read it) plus a
  ``simplecar.json`` manifest: the format, the policy class by name and the run's whole
  :class:`~agents.ppo.config.TrainConfig`;
- loading reads that manifest as JSON, validates the config, takes the policy class from an
  allowlist of the project's own classes (:data:`POLICY_CLASSES`), rebuilds the spaces from
  the env config and the network from the config, and reads the parameters with
  ``torch.load(weights_only=True)`` (SB3's ``load_from_zip_file(load_data=False)``, which
  never touches ``data``);
- normalisation statistics are an ``.npz`` of plain arrays, read with ``allow_pickle=False``.

A file without a manifest (an SB3 or rl-zoo model, or one saved before simplecar 0.2) or a
pickled ``vecnormalize.pkl`` is refused with :class:`UntrustedFileError`, unless the caller
passes ``trust_pickle=True`` (the CLI's ``--trust-pickle``) for files it made itself.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_open
from agents.ppo.config import TrainConfig, policy_class_name
from simplecar_env.validate import echo

__all__ = [
    "MANIFEST",
    "MODEL_FORMAT",
    "ObsNormalizer",
    "UntrustedFileError",
    "build_policy",
    "load_manifest",
    "load_parameters",
    "load_stats",
    "new_vec_normalize",
    "save_model",
    "save_stats",
]

MANIFEST = "simplecar.json"  # the archive entry that makes a model file data
MODEL_FORMAT = "simplecar-model/1"
STATS_FORMAT = "simplecar-vecnormalize/1"
MAX_MANIFEST_BYTES = 1 << 20  # a manifest is a config, a few KB: refuse anything huge
MAX_STATS_BYTES = 1 << 24
TRUST_FLAG = "--trust-pickle"

# The policy classes a manifest may name: SB3's MLP and the project's own networks.
POLICY_CLASSES = (
    "MlpPolicy",
    "agents.ppo.networks.MirrorPolicy",
    "agents.ppo.networks.ScaledMlpPolicy",
)


class UntrustedFileError(ValueError):
    """A file that only pickle can read: loading it would run code stored in it."""


def untrusted(path: Path, what: str) -> UntrustedFileError:
    return UntrustedFileError(
        f"{path}: {what}; loading it would unpickle it, which runs any code stored in the "
        f"file. If you made this file yourself, pass {TRUST_FLAG} to load it anyway "
        "(see the README's Security section)"
    )


# ---------------------------------------------------------------------------------------
# Models


def save_model(model: Any, path: str | os.PathLike[str], config: TrainConfig) -> None:
    """``model.save`` to ``path`` with the manifest that lets it load as data, atomically."""
    buffer = io.BytesIO()
    model.save(buffer)
    manifest = {
        "format": MODEL_FORMAT,
        "algo": "PPO",
        "policy": policy_class_name(config),
        "num_timesteps": int(model.num_timesteps),
        "config": config.resolved().to_dict(),
    }
    with zipfile.ZipFile(buffer, "a") as archive:
        archive.writestr(MANIFEST, json.dumps(manifest, indent=1))
    with atomic_open(path) as fh:
        fh.write(buffer.getvalue())


@dataclass(frozen=True)
class Manifest:
    """What a model file says about itself, checked."""

    path: Path
    policy: str  # one of POLICY_CLASSES
    num_timesteps: int
    config: TrainConfig


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """The checked manifest of the model archive ``path``.

    ``FileNotFoundError`` if it is missing, ``ValueError`` naming the file if it is not a
    model archive or its manifest is damaged, :class:`UntrustedFileError` if it has none.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"PPO model not found: {path}")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"PPO model file is corrupt (not a zip archive): {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            if MANIFEST not in archive.namelist():
                raise untrusted(path, f"this model archive has no {MANIFEST} manifest")
            info = archive.getinfo(MANIFEST)
            if info.file_size > MAX_MANIFEST_BYTES:
                raise ValueError(f"{path}: {MANIFEST} is {info.file_size:,} bytes, not a manifest")
            data = json.loads(archive.read(MANIFEST).decode("utf-8"))
    except (zipfile.BadZipFile, OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"PPO model file is corrupt: {path}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
        raise ValueError(f"{path}: {MANIFEST} is not a {MODEL_FORMAT} manifest")
    policy, steps = data.get("policy"), data.get("num_timesteps")
    if policy not in POLICY_CLASSES:
        raise ValueError(f"{path}: policy {echo(policy)} is not one of {list(POLICY_CLASSES)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ValueError(f"{path}: num_timesteps must be an int >= 0, got {echo(steps)}")
    try:
        config = TrainConfig.from_dict(data.get("config"))  # type: ignore[arg-type]
    except (ValueError, FileNotFoundError) as exc:
        raise ValueError(f"{path}: the manifest's config: {exc}") from None
    if policy_class_name(config) != policy:
        raise ValueError(f"{path}: policy {policy} does not match its config")
    return Manifest(path, policy, steps, config)


def load_parameters(path: str | os.PathLike[str], device: str = "cpu") -> dict[str, Any]:
    """The state dicts of the archive (``policy``, ``policy.optimizer``), as weights only."""
    from stable_baselines3.common.save_util import load_from_zip_file

    try:
        # load_data=False: the pickled `data` entry is never read; every .pth goes through
        # torch.load(weights_only=True), which refuses anything but tensors and containers.
        _, params, _ = load_from_zip_file(Path(path), device=device, load_data=False)
    except Exception as exc:  # a damaged archive raises many types
        raise ValueError(f"PPO model file could not be read: {path}: {exc}") from None
    if "policy" not in params:
        raise ValueError(f"PPO model file has no policy parameters: {path}")
    return params  # type: ignore[no-any-return]


def build_policy(config: TrainConfig, device: str = "cpu") -> Any:
    """A fresh SB3 actor-critic for ``config``: spaces from its env, network from its policy."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    from agents.ppo import networks
    from agents.ppo.train import ppo_kwargs
    from simplecar_env.reach import spaces_of

    observation_space, action_space = spaces_of(config.env_config())
    kwargs = ppo_kwargs(config)
    classes: dict[str, Callable[..., Any]] = {
        "MlpPolicy": ActorCriticPolicy,
        "agents.ppo.networks.MirrorPolicy": networks.MirrorPolicy,
        "agents.ppo.networks.ScaledMlpPolicy": networks.ScaledMlpPolicy,
    }
    policy = classes[policy_class_name(config)](
        observation_space, action_space, lambda _: 0.0, **kwargs["policy_kwargs"]
    )
    return policy.to(device)


def load_policy(path: str | os.PathLike[str], device: str = "cpu") -> tuple[Any, Manifest]:
    """The trained policy network of model file ``path`` and its manifest, as data only."""
    manifest = load_manifest(path)
    policy = build_policy(manifest.config, device)
    try:
        policy.load_state_dict(load_parameters(path, device)["policy"])
    except RuntimeError as exc:  # shapes or names that do not fit the config's network
        raise ValueError(f"{path}: parameters do not fit the manifest's network: {exc}") from None
    policy.set_training_mode(False)
    return policy, manifest


# ---------------------------------------------------------------------------------------
# Normalisation statistics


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


def load_stats(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The arrays of a statistics file written by :func:`save_stats`, checked."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"normalisation statistics not found: {path}")
    if path.stat().st_size > MAX_STATS_BYTES:
        raise ValueError(f"normalisation statistics file is too large: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            stats = {k: data[k] for k in data.files}
    except Exception as exc:  # zip, format and pickle refusals alike
        raise ValueError(f"normalisation statistics are corrupt: {path}: {exc}") from None
    if str(stats.get("format", "")) != STATS_FORMAT:
        raise ValueError(f"{path} is not a {STATS_FORMAT} file")
    mean, var = stats.get("obs_mean"), stats.get("obs_var")
    if mean is None or var is None or mean.shape != var.shape or not np.all(np.isfinite(var)):
        raise ValueError(f"normalisation statistics are corrupt: {path}: bad obs_mean/obs_var")
    if np.any(var < 0) or not np.all(np.isfinite(mean)):
        raise ValueError(f"normalisation statistics are corrupt: {path}: non-finite or negative")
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
    def load(cls, path: str | os.PathLike[str]) -> ObsNormalizer:
        s = load_stats(path)
        return cls(
            s["obs_mean"], s["obs_var"], float(s["clip_obs"]), float(s["epsilon"]),
            bool(s["norm_obs"]),
        )  # fmt: skip

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return obs
        scaled = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)
