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

from agents.evaluate import Policy
from agents.ppo.run import CONFIG_FILE, MODEL_FILE, vecnormalize_path

# Training-only state in the archive; replacing it at load time means the loader never
# unpickles schedule objects, which would tie a model to the SB3 version that saved it.
_INFERENCE_ONLY = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}


class PPOPolicy(Policy):
    """``predict(obs, state, episode_start, deterministic)`` over a PPO model (SB3 signature)."""

    def __init__(self, model: Any, vecnormalize: Any = None, path: Path | None = None) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        if vecnormalize is not None:
            vecnormalize.training = False
            vecnormalize.norm_reward = False
        self.path = path

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], device: str = "cpu", *, trust_pickle: bool = False
    ) -> PPOPolicy:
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

    def act(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The action for ``observation`` (8,) or (N, 8); the MLP keeps no recurrent state."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.vecnormalize is not None:
            obs = self.vecnormalize.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return np.clip(action, -1.0, 1.0)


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
