"""SB3 callbacks for ``simplecar train``: checkpoints and evaluations that survive a kill.

Both keep SB3's file formats and names, and differ from SB3's own callbacks where a run that
is killed and resumed needs it:

- they schedule on the model's timestep count, not on calls since the callback started, so a
  resumed run keeps the same grid of checkpoints and evaluations;
- every file is written atomically and as data (:mod:`agents.sb3.model_io`);
- the best model is saved with the normalisation statistics it was evaluated with.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnv, sync_envs_normalization

from agents.evaluate import mean_time_to_goal
from agents.layouts import (
    BEST_MODEL_FILE,
    BEST_VECNORMALIZE_FILE,
    BUFFER_GLOB,
    CHECKPOINT_DIR,
    CHECKPOINT_PREFIX,
    EVALUATIONS_FILE,
    KEEP_BUFFERS,
)
from agents.sb3.buffer_io import save_buffer
from agents.sb3.config import TrainConfig
from agents.sb3.model_io import save_model
from agents.sb3.run import EvalHistory, checkpoint_at, list_checkpoints
from agents.sb3.stats_io import save_stats


class RunCheckpointCallback(CheckpointCallback):
    """Save ``checkpoints/rl_model_<N>_steps.zip`` and its VecNormalize stats every ``save_freq``.

    Checkpoints are taken between PPO iterations (at the start of a rollout; for SAC/TQC
    between collection and update steps, with the replay buffer), so each one is the exact
    state after a whole number of updates and resuming repeats no half-collected rollout:
    the first rollout boundary at or past each multiple of ``save_freq`` timesteps (exactly
    on it when ``save_freq`` is a multiple of the rollout size). One is also saved when
    training starts and when it ends, so a run always has one to resume from.

    Args:
        save_freq: [timesteps] between checkpoints.
        run_dir: the run folder; checkpoints go to its ``checkpoints/``.
        config: the run's config, saved into each model file's manifest.
    """

    def __init__(
        self, save_freq: int, run_dir: str | Path, config: TrainConfig, verbose: int = 0
    ) -> None:
        self.run_dir = Path(run_dir)
        self.config = config
        super().__init__(
            save_freq,
            str(self.run_dir / CHECKPOINT_DIR),
            name_prefix=CHECKPOINT_PREFIX,
            save_vecnormalize=True,
            verbose=verbose,
        )
        self.last_saved = -1

    def _on_training_start(self) -> None:
        if not checkpoint_at(self.run_dir, self.num_timesteps).model.is_file():
            self._save()
        self.last_saved = self.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.num_timesteps >= (self.last_saved // self.save_freq + 1) * self.save_freq:
            self._save()

    def _on_training_end(self) -> None:
        if self.num_timesteps > self.last_saved:
            self._save()

    def _save(self) -> None:
        checkpoint = checkpoint_at(self.run_dir, self.num_timesteps)
        vec_normalize = self.model.get_vec_normalize_env()
        # Statistics and buffer first: a model file on disk always has them beside it.
        if vec_normalize is not None:
            save_stats(vec_normalize, checkpoint.vecnormalize)
        buffer = getattr(self.model, "replay_buffer", None)
        if buffer is not None:
            save_buffer(buffer, checkpoint.replay_buffer)
        save_model(self.model, checkpoint.model, self.config)
        self.last_saved = self.num_timesteps
        if buffer is not None:  # a buffer is large: keep the newest few, and no orphans
            keep = {c.replay_buffer for c in list_checkpoints(self.run_dir)[-KEEP_BUFFERS:]}
            for path in checkpoint.replay_buffer.parent.glob(BUFFER_GLOB):
                if path not in keep:
                    path.unlink(missing_ok=True)
        if self.verbose >= 2:
            print(f"Saved checkpoint {checkpoint.model}")


class RunEvalCallback(EvalCallback):
    """EvalCallback on its own env and a fixed seed block, that a resumed run continues.

    Before training, every ``eval_freq`` timesteps (on the model's count) and at the end, it
    runs ``n_eval_episodes`` deterministic episodes, the same ones every time (episode k is
    seeded ``seed + k``), logs ``eval/mean_reward``, ``eval/mean_ep_length``,
    ``eval/success_rate`` (from the infos' ``is_success``) and ``eval/mean_time_to_goal``,
    appends to ``evaluations.npz`` and saves ``best_model.zip`` with ``best_vecnormalize.npz``
    when the mean return beats the best so far.

    ``eval_env`` should be a ``VecNormalize`` (``training=False``, ``norm_reward=False``)
    around a ``VecMonitor`` when the training env is normalised: its statistics are copied
    from the training env before each evaluation. Use one env per episode so that each runs
    exactly its seeded episode.

    Args:
        config: the run's config (the env's dt, and each saved model's manifest).
        history: evaluations of an earlier part of this run, continued here.
        best_mean_reward: the best mean return so far (that of ``best_model.zip``).
    """

    def __init__(
        self,
        eval_env: VecEnv,
        *,
        eval_freq: int,
        n_eval_episodes: int,
        seed: int,
        run_dir: str | Path,
        config: TrainConfig,
        history: EvalHistory | None = None,
        best_mean_reward: float = -np.inf,
        callback_after_eval: BaseCallback | None = None,
        verbose: int = 0,
    ) -> None:
        self.run_dir = Path(run_dir)
        super().__init__(
            eval_env,
            callback_after_eval=callback_after_eval,
            n_eval_episodes=n_eval_episodes,
            eval_freq=eval_freq,
            log_path=str(self.run_dir),
            best_model_save_path=str(self.run_dir),
            deterministic=True,
            verbose=verbose,
        )
        self.seed = seed
        self.config = config
        self.dt = config.env_config().car.dt
        self.history = history if history is not None else EvalHistory.empty()
        self.best_mean_reward = float(best_mean_reward)
        self.last_success_rate = float("nan")
        self.last_mean_time_to_goal = float("nan")
        # SB3's own lists, kept equal to the history for code that reads them.
        self.evaluations_timesteps = self.history.timesteps
        self.evaluations_results = self.history.results
        self.evaluations_length = self.history.ep_lengths
        self.evaluations_successes = self.history.successes

    def _due(self) -> bool:
        last = self.history.timesteps[-1] if self.history.timesteps else -1
        return self.num_timesteps >= (last // self.eval_freq + 1) * self.eval_freq

    def _on_training_start(self) -> None:
        if not self.history.timesteps:
            self._evaluate()  # the untrained policy: the learning curve's first point

    def _on_step(self) -> bool:
        return self._evaluate() if self._due() else True

    def _on_training_end(self) -> None:
        if not self.history.timesteps or self.history.timesteps[-1] != self.num_timesteps:
            self._evaluate()

    def _evaluate(self) -> bool:
        training_norm = self.model.get_vec_normalize_env()
        if training_norm is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        self.eval_env.seed(self.seed)
        self._is_success_buffer = []
        returns, lengths = evaluate_policy(
            self.model,  # type: ignore[arg-type]
            self.eval_env,
            n_eval_episodes=self.n_eval_episodes,
            deterministic=True,
            return_episode_rewards=True,
            callback=self._log_success_callback,
        )
        success = [bool(s) for s in self._is_success_buffer]
        self.history.timesteps.append(self.num_timesteps)
        self.history.results.append([float(r) for r in returns])  # type: ignore[union-attr]
        self.history.ep_lengths.append([int(n) for n in lengths])  # type: ignore[union-attr]
        self.history.successes.append(success)
        self.history.save(self.run_dir / EVALUATIONS_FILE)

        mean_reward = float(np.mean(returns))
        self.last_mean_reward = mean_reward
        self.last_success_rate = float(np.mean(success))
        self.last_mean_time_to_goal = mean_time_to_goal(lengths, success) * self.dt
        self.logger.record("eval/mean_reward", mean_reward)
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
        self.logger.record("eval/success_rate", self.last_success_rate)
        self.logger.record("eval/mean_time_to_goal", self.last_mean_time_to_goal)
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        if self.verbose >= 1:
            print(
                f"eval at {self.num_timesteps} timesteps: return {mean_reward:.2f}, "
                f"success {100 * self.last_success_rate:.1f} %, "
                f"time to goal {self.last_mean_time_to_goal:.3f} s"
            )

        if mean_reward > self.best_mean_reward:
            self.best_mean_reward = mean_reward
            if training_norm is not None:
                save_stats(training_norm, self.run_dir / BEST_VECNORMALIZE_FILE)
            save_model(self.model, self.run_dir / BEST_MODEL_FILE, self.config)
        # callback_after_eval (e.g. a stopping rule) sees this callback as its parent.
        return self._on_event() if self.callback is not None else True
