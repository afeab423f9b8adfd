"""Where a run goes on from: every way a run folder can be found, and what to do with each.

A run killed at any moment must continue (the README promises SIGKILL-safe resume), so
:func:`plan_resume` reads the folder as it is and decides, before anything is written:

- no checkpoint yet (killed after ``config.yaml``, before the first checkpoint): start the
  run over from 0 in the same folder;
- a usable newest checkpoint: continue from it; a damaged one: fall back to the one before,
  saying so;
- the last checkpoint already at ``total_timesteps`` but no final ``model.zip`` (killed
  between the two): finish, i.e. write the final files without training further;
- finished: refuse, asking for a larger ``--total-timesteps``.

The model is rebuilt from the run's validated config and its parameters are loaded as data
(:mod:`agents.ppo.model_io`); old pickled checkpoints only with ``trust_pickle``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.compare.config import is_compare_folder
from agents.ppo.config import TrainConfig
from agents.ppo.model_io import (
    UntrustedFileError,
    load_manifest,
    load_parameters,
    load_stats,
    new_vec_normalize,
    restore_stats,
    untrusted,
)
from agents.ppo.run import (
    BEST_MODEL_FILE,
    CHECKPOINT_DIR,
    CONFIG_FILE,
    EVALUATIONS_FILE,
    LEGACY_STATS_SUFFIX,
    MODEL_FILE,
    RUN_FILES,
    Checkpoint,
    list_checkpoints,
    vecnormalize_path,
)

__all__ = ["ResumePlan", "check_fresh", "check_same_run", "load_checkpoint", "plan_resume"]

# What a resume may change: how far to train and how to show it.
RESUME_MAY_CHANGE = ("total_timesteps", "progress_bar", "verbose")


def check_same_run(saved: TrainConfig, cfg: TrainConfig) -> None:
    """Refuse ``cfg`` unless it is the run's own config up to :data:`RESUME_MAY_CHANGE`."""
    old, new = saved.resolved().to_dict(), cfg.resolved().to_dict()
    changed = sorted(k for k in old if k not in RESUME_MAY_CHANGE and old[k] != new[k])
    if changed:
        raise ValueError(
            f"resuming needs the run's own config; {changed} differ from its {CONFIG_FILE}"
        )


def check_fresh(run_dir: Path) -> None:
    """Refuse to start a new run in a folder that holds a run, or another tool's output."""
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"--run-dir {run_dir} is a file, not a folder")
    if is_compare_folder(run_dir):
        raise ValueError(
            f"{run_dir} holds the results of simplecar compare; train into another --run-dir"
        )
    taken = [n for n in (CONFIG_FILE, *RUN_FILES, CHECKPOINT_DIR) if (run_dir / n).exists()]
    if taken:
        raise ValueError(
            f"{run_dir} already holds a run ({taken[0]}); use --resume {run_dir} "
            "to continue it, or another --run-dir"
        )


@dataclass(frozen=True)
class ResumePlan:
    """How a resumed run goes on (see the module docstring)."""

    checkpoint: Checkpoint | None  # None: start over from 0
    finish_only: bool  # the checkpoint reached total_timesteps: write the final files only
    notes: tuple[str, ...]  # what the plan had to work around, to tell the user

    @property
    def start(self) -> int:
        return 0 if self.checkpoint is None else self.checkpoint.timesteps


def _check_checkpoint(checkpoint: Checkpoint, cfg: TrainConfig, trust_pickle: bool) -> None:
    """Raise ``ValueError``/``FileNotFoundError`` unless ``checkpoint`` can be loaded."""
    try:
        manifest = load_manifest(checkpoint.model)
    except UntrustedFileError:
        if not trust_pickle:
            raise
    else:
        if manifest.num_timesteps != checkpoint.timesteps:
            raise ValueError(
                f"{checkpoint.model}: it says {manifest.num_timesteps} timesteps, its name "
                f"{checkpoint.timesteps}"
            )
    load_parameters(checkpoint.model)
    if cfg.normalize:
        if checkpoint.vecnormalize.is_file():
            load_stats(checkpoint.vecnormalize)
        elif not (trust_pickle and _legacy_stats(checkpoint).is_file()):
            raise FileNotFoundError(
                f"checkpoint {checkpoint.model} has no normalisation statistics "
                f"{checkpoint.vecnormalize}"
            )


def _legacy_stats(checkpoint: Checkpoint) -> Path:
    return vecnormalize_path(checkpoint.model, LEGACY_STATS_SUFFIX)


def plan_resume(run_dir: Path, cfg: TrainConfig, *, trust_pickle: bool = False) -> ResumePlan:
    """Decide how ``run_dir`` goes on under ``cfg`` (its own, checked config); writes nothing."""
    notes: list[str] = []
    checkpoints = list_checkpoints(run_dir)
    if not checkpoints:
        trained = [
            n for n in (MODEL_FILE, BEST_MODEL_FILE, EVALUATIONS_FILE) if (run_dir / n).exists()
        ]
        if trained:  # it got somewhere and its checkpoints were removed: never start over on it
            raise FileNotFoundError(
                f"no checkpoint to resume from in {run_dir / CHECKPOINT_DIR}, though the run "
                f"has trained ({trained[0]} exists): its checkpoints were removed"
            )
        notes.append(
            f"{run_dir} has no checkpoint yet (the run stopped before its first one): "
            "starting it over from 0"
        )
        return ResumePlan(None, False, tuple(notes))
    chosen = None
    for checkpoint in reversed(checkpoints):
        try:
            _check_checkpoint(checkpoint, cfg, trust_pickle)
        except UntrustedFileError:
            raise
        except (ValueError, FileNotFoundError) as exc:
            notes.append(f"checkpoint {checkpoint.model.name} is unusable ({exc}); falling back")
            continue
        chosen = checkpoint
        break
    if chosen is None:
        raise ValueError(f"{run_dir}: no usable checkpoint to resume from; " + "; ".join(notes))
    if chosen.timesteps >= cfg.total_timesteps:
        if _final_model_steps(run_dir) >= chosen.timesteps:
            raise ValueError(
                f"{run_dir} has already trained {chosen.timesteps:,} of total_timesteps "
                f"{cfg.total_timesteps:,}; pass a larger --total-timesteps to go on"
            )
        notes.append(
            f"{run_dir}: training reached {chosen.timesteps:,} timesteps but the final model "
            "was not written: finishing the run"
        )
        return ResumePlan(chosen, True, tuple(notes))
    return ResumePlan(chosen, False, tuple(notes))


def _final_model_steps(run_dir: Path) -> int:
    """The final ``model.zip``'s timestep count; -1 if it is missing or unreadable."""
    try:
        return load_manifest(run_dir / MODEL_FILE).num_timesteps
    except UntrustedFileError:
        return 1 << 62  # an old-format final model: the run finished under the old version
    except (ValueError, FileNotFoundError):
        return -1


def load_checkpoint(
    checkpoint: Checkpoint,
    venv: Any,
    cfg: TrainConfig,
    build: Callable[[Any], Any],
    *,
    trust_pickle: bool = False,
) -> Any:
    """The model of ``checkpoint`` around ``venv``, ready to go on training.

    ``build(env)`` makes a fresh PPO for the run's config; the checkpoint's parameters and
    optimiser state are then loaded into it as data, and its timestep count restored.
    """
    env = venv
    if cfg.normalize:
        env = new_vec_normalize(venv, cfg)
        if checkpoint.vecnormalize.is_file():
            restore_stats(env, load_stats(checkpoint.vecnormalize))
        else:  # checked by plan_resume: an old pickled file, trusted
            _restore_pickled_stats(env, _legacy_stats(checkpoint))
    model = build(env)
    try:
        manifest = load_manifest(checkpoint.model)
    except UntrustedFileError:
        if not trust_pickle:
            raise untrusted(checkpoint.model, "this checkpoint is in the old format") from None
        steps = checkpoint.timesteps
    else:
        steps = manifest.num_timesteps
    model.set_parameters(load_parameters(checkpoint.model, cfg.device), exact_match=True)
    model.num_timesteps = steps
    return model


def _restore_pickled_stats(env: Any, path: Path) -> None:
    import pickle

    with path.open("rb") as fh:
        old = pickle.load(fh)  # noqa: S301 - only reached with trust_pickle
    env.obs_rms, env.ret_rms = old.obs_rms, old.ret_rms
