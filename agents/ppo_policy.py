"""A trained PPO model as a plain policy: ``predict`` with the training's obs normalisation.

Evaluation must see observations scaled exactly as in training, with the statistics frozen
(SB3's ``VecNormalize`` with ``training=False``): refitting them at evaluation time changes
the policy being measured.
"""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

MODEL_FILE = "model.zip"
BEST_MODEL_FILE = "best_model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"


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

        The normalisation statistics are ``vecnormalize.pkl`` beside the model, if present.
        Missing or unreadable files raise ``FileNotFoundError`` / ``ValueError`` naming them.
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
            model = PPO.load(model_path, device=device)
        except Exception as exc:  # SB3 raises many types on a damaged archive
            raise ValueError(f"PPO model file could not be loaded: {model_path}: {exc}") from exc
        stats_path = model_path.parent / VECNORMALIZE_FILE
        vecnormalize = load_vecnormalize(stats_path) if stats_path.is_file() else None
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
