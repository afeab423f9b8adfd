"""A trained model (PPO, SAC, TQC) as a plain policy: ``predict`` with the training's obs
normalisation.

Evaluation must see observations scaled exactly as in training, with the statistics frozen
(SB3's ``VecNormalize`` with ``training=False``): refitting them at evaluation time changes
the policy being measured. Loading never unpickles anything (:mod:`agents.sb3.model_io`);
``trust_pickle=True`` also accepts the old pickled files, for files the user made.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import Policy
from agents.layouts import CONFIG_FILE, LEGACY_STATS_SUFFIX, MODEL_FILE
from agents.sb3.model_io import UntrustedFileError, load_policy, untrusted
from agents.sb3.run import vecnormalize_path
from agents.sb3.stats_io import ObsNormalizer, read_pickled_vecnormalize
from simplecar_env.configfile import read_yaml

__all__ = ["PPOPolicy"]


class PPOPolicy(Policy):
    """``predict(obs, state, episode_start, deterministic)`` over a trained network (SB3's
    signature): PPO's actor-critic, or SAC's/TQC's actor (the class keeps PPO's name, which
    it had first; :attr:`algo` says which).

    Attributes:
        policy: the SB3 policy (a torch module), in evaluation mode.
        normalizer: the frozen observation statistics, or None.
        num_timesteps: how long the model was trained [timesteps].
        path: the model file.
        train_config: the :class:`~agents.sb3.config.TrainConfig` it was trained with, or None.
    """

    def __init__(
        self,
        policy: Any,
        normalizer: Any = None,
        path: Path | None = None,
        num_timesteps: int = 0,
        train_config: Any = None,
    ) -> None:
        self.policy = policy
        self.normalizer = normalizer
        self.path = path
        self.num_timesteps = int(num_timesteps)
        self.train_config = train_config  # the TrainConfig it was trained with (None: old file)

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], device: str = "cpu", *, trust_pickle: bool = False
    ) -> PPOPolicy:
        """Load ``path``: a model ``.zip``, or a run folder / folder holding ``model.zip``.

        The normalisation statistics are the file :func:`~agents.sb3.run.vecnormalize_path`
        names beside the model (``vecnormalize.npz`` for ``model.zip``, and so on), required
        when the model's config says it was trained with them. Missing, damaged or pickled
        files raise ``FileNotFoundError`` / ``ValueError`` naming them.
        """
        path = Path(path)
        model_path = path / MODEL_FILE if path.is_dir() else path
        try:
            policy, manifest = load_policy(model_path, device)
        except UntrustedFileError:
            if trust_pickle:
                return cls._load_pickled(model_path, device)
            raise
        normalizer = None
        stats = vecnormalize_path(model_path)
        legacy = vecnormalize_path(model_path, LEGACY_STATS_SUFFIX)
        if manifest.config.normalize:
            if stats.is_file():
                cfg = manifest.config
                normalizer = ObsNormalizer.load(stats, cfg.task_spec.obs_dim(cfg.env_config()))
            elif not legacy.is_file():
                raise FileNotFoundError(
                    f"normalisation statistics not found: {stats} (the model was trained "
                    "with normalize: true)"
                )
            elif trust_pickle:
                normalizer = _load_pickled_stats(legacy)
            else:
                raise untrusted(legacy, "these normalisation statistics are a pickle")
        return cls(policy, normalizer, model_path, manifest.num_timesteps, manifest.config)

    @classmethod
    def _load_pickled(cls, model_path: Path, device: str) -> PPOPolicy:
        """The old format, through SB3's unpickling loader: only for trusted files."""
        from stable_baselines3 import PPO

        # Training-only state replaced at load time, so schedules are never unpickled.
        inference_only = {
            "learning_rate": 0.0,
            "lr_schedule": lambda _: 0.0,
            "clip_range": lambda _: 0.0,
        }
        try:
            model = PPO.load(model_path, device=device, custom_objects=inference_only)
        except Exception as exc:  # SB3 raises many types on a damaged archive
            raise ValueError(f"PPO model file could not be loaded: {model_path}: {exc}") from exc
        normalizer = None
        legacy = vecnormalize_path(model_path, LEGACY_STATS_SUFFIX)
        if legacy.is_file():
            normalizer = _load_pickled_stats(legacy)
        elif _trained_with_normalisation(model_path.parent):
            raise FileNotFoundError(
                f"normalisation statistics not found: {legacy} "
                f"({model_path.parent / CONFIG_FILE} says the model was trained with them)"
            )
        model.policy.set_training_mode(False)
        return cls(model.policy, normalizer, model_path, model.num_timesteps)

    @property
    def algo(self) -> str:
        """``"ppo"``, ``"sac"`` or ``"tqc"`` (PPO for files older than the off-policy support)."""
        return self.train_config.algo if self.train_config is not None else "ppo"

    @property
    def task(self) -> str:
        """The env id it was trained on (SimpleCar-v0 for files older than the task suite)."""
        return self.train_config.task if self.train_config is not None else "SimpleCar-v0"

    def act(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The action for an observation of its task, or a batch; no recurrent state."""
        if isinstance(observation, dict):  # a goal task's
            obs: Any = {k: np.asarray(v, dtype=np.float32) for k, v in observation.items()}
            action, _ = self.policy.predict(obs, deterministic=deterministic)
            return np.clip(action, -1.0, 1.0)
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        action, _ = self.policy.predict(obs, deterministic=deterministic)
        return np.clip(action, -1.0, 1.0)


def _trained_with_normalisation(folder: Path) -> bool:
    config = folder / CONFIG_FILE
    if not config.is_file():
        return False
    try:
        data = read_yaml(config, "run config")
    except ValueError:
        return False  # not ours to judge; the model itself loaded fine
    return isinstance(data, dict) and data.get("normalize") is True


def _load_pickled_stats(path: Path) -> ObsNormalizer:
    """Old pickled statistics as an ObsNormalizer: callers check ``trust_pickle`` first."""
    vn = read_pickled_vecnormalize(path)
    return ObsNormalizer(
        vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs, vn.epsilon, getattr(vn, "norm_obs", True)
    )
