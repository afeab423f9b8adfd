"""A trained PPO model as a plain policy: ``predict`` with the training's obs normalisation.

Evaluation must see observations scaled exactly as in training, with the statistics frozen
(SB3's ``VecNormalize`` with ``training=False``): refitting them at evaluation time changes
the policy being measured.
"""

from __future__ import annotations

import os
import pickle
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

MODEL_FILE = "model.zip"
BEST_MODEL_FILE = "best_model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
BEST_VECNORMALIZE_FILE = "best_vecnormalize.pkl"
CONFIG_FILE = "config.yaml"

# Training-only state in the archive; replacing it at load time means the loader never
# unpickles schedule objects, which would tie a model to the SB3 version that saved it.
_INFERENCE_ONLY = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
_CHECKPOINT_RE = re.compile(r"(.+)_(\d+)_steps")


class PPOPolicy:
    """``predict(obs, state, episode_start, deterministic)`` over a PPO model (SB3 signature)."""

    def __init__(self, model: Any, vecnormalize: Any = None, path: Path | None = None) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        if vecnormalize is not None:
            vecnormalize.training = False
            vecnormalize.norm_reward = False
        self.path = path

    @classmethod
    def load(cls, path: str | os.PathLike[str], device: str = "cpu") -> PPOPolicy:
        """Load ``path``: a model ``.zip``, or a run folder / folder holding ``model.zip``.

        The normalisation statistics are the file :func:`vecnormalize_path` names beside
        the model, if present: ``vecnormalize.pkl`` for ``model.zip``,
        ``best_vecnormalize.pkl`` for ``best_model.zip``, SB3's checkpoint names for
        checkpoints. If a ``config.yaml`` beside the model says the model was trained with
        ``normalize: true``, the statistics are required. Missing or unreadable files
        raise ``FileNotFoundError`` / ``ValueError`` naming them.
        """
        from stable_baselines3 import PPO

        path = Path(path)
        if path.is_dir():
            model_path = path / MODEL_FILE
        else:
            model_path = path
        if not model_path.is_file():
            raise FileNotFoundError(f"PPO model not found: {model_path}")
        if not zipfile.is_zipfile(model_path):
            raise ValueError(f"PPO model file is corrupt (not a zip archive): {model_path}")
        try:
            model = PPO.load(model_path, device=device, custom_objects=_INFERENCE_ONLY)
        except Exception as exc:  # SB3 raises many types on a damaged archive
            raise ValueError(f"PPO model file could not be loaded: {model_path}: {exc}") from exc
        stats_path = vecnormalize_path(model_path)
        if stats_path.is_file():
            vecnormalize = load_vecnormalize(stats_path)
        elif _trained_with_normalisation(model_path.parent):
            raise FileNotFoundError(
                f"normalisation statistics not found: {stats_path} "
                f"({model_path.parent / CONFIG_FILE} says the model was trained with them)"
            )
        else:
            vecnormalize = None
        return cls(model, vecnormalize, model_path)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=np.float32)
        if self.vecnormalize is not None:
            obs = self.vecnormalize.normalize_obs(obs)
        action, state = self.model.predict(
            obs, state=state, episode_start=episode_start, deterministic=deterministic
        )
        return np.clip(action, -1.0, 1.0), state


def vecnormalize_path(model_path: str | os.PathLike[str]) -> Path:
    """The normalisation statistics that belong to the model file ``model_path``.

    ``model.zip`` → ``vecnormalize.pkl``; ``best_model.zip`` → ``best_vecnormalize.pkl``;
    an SB3 checkpoint ``P_<N>_steps.zip`` → ``P_vecnormalize_<N>_steps.pkl``; any other
    ``X.zip`` → ``X_vecnormalize.pkl`` if that exists, else ``vecnormalize.pkl``.
    """
    model_path = Path(model_path)
    folder, stem = model_path.parent, model_path.stem
    if model_path.name == MODEL_FILE:
        return folder / VECNORMALIZE_FILE
    if model_path.name == BEST_MODEL_FILE:
        return folder / BEST_VECNORMALIZE_FILE
    if m := _CHECKPOINT_RE.fullmatch(stem):
        return folder / f"{m[1]}_vecnormalize_{m[2]}_steps.pkl"
    own = folder / f"{stem}_vecnormalize.pkl"
    return own if own.is_file() else folder / VECNORMALIZE_FILE


def _trained_with_normalisation(folder: Path) -> bool:
    config = folder / CONFIG_FILE
    if not config.is_file():
        return False
    import yaml

    try:
        data = yaml.safe_load(config.read_text())
    except yaml.YAMLError:
        return False  # not ours to judge; the model itself loaded fine
    return isinstance(data, dict) and data.get("normalize") is True


def load_vecnormalize(path: str | os.PathLike[str]) -> Any:
    """Unpickle saved ``VecNormalize`` statistics without needing an env to attach."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"normalisation statistics not found: {path}")
    try:
        with path.open("rb") as fh:
            vecnormalize = pickle.load(fh)
    except Exception as exc:
        raise ValueError(f"normalisation statistics are corrupt: {path}: {exc}") from exc
    if not hasattr(vecnormalize, "normalize_obs"):
        raise ValueError(f"{path} does not hold VecNormalize statistics")
    return vecnormalize
