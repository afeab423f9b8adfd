"""Where a run goes on from: every way a run folder can be found, and what to do with each.

A run killed at any moment must continue (the training guide promises SIGKILL-safe resume), so
:func:`plan_resume` reads the folder as it is and decides, before anything is written:

- finished (its ``model.zip`` reached ``total_timesteps``): refuse, asking for a larger
  ``--total-timesteps``;
- no checkpoint yet (killed after ``config.yaml``, before the first checkpoint): start the
  run over from 0 in the same folder;
- a usable newest checkpoint: continue from it; a damaged one: fall back to the one before,
  saying so;
- the last checkpoint already at ``total_timesteps`` but no final ``model.zip`` (killed
  between the two): finish, i.e. write the final files without training further.

The plan holds what it read (parameters and statistics), so what was checked is what is
used. The model is rebuilt from the run's validated config and the parameters are loaded as
data (:mod:`agents.sb3.model_io`), the statistics too (:mod:`agents.sb3.stats_io`); old pickled
statistics only with ``trust_pickle``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.layouts import (
    BEST_MODEL_FILE,
    CHECKPOINT_DIR,
    COMMAND_FILE,
    CONFIG_FILE,
    EVALUATIONS_FILE,
    KEEP_BUFFERS,
    LEGACY_STATS_SUFFIX,
    MODEL_FILE,
    RUN_FILES,
    is_compare_folder,
)
from agents.sb3.buffer_io import load_buffer, new_buffer, restore_buffer
from agents.sb3.config import OFF_POLICY, TrainConfig
from agents.sb3.model_io import (
    VARIABLES_ENTRY,
    UntrustedFileError,
    archive_timesteps,
    build_policy,
    fit_parameters,
    load_manifest,
    load_parameters,
    parameter_budget,
    record_budget,
    untrusted,
)
from agents.sb3.run import Checkpoint, list_checkpoints, vecnormalize_path
from agents.sb3.stats_io import (
    load_stats,
    new_vec_normalize,
    read_pickled_vecnormalize,
    restore_stats,
)

__all__ = [
    "ConfigMismatchError",
    "ResumePlan",
    "check_fresh",
    "check_same_run",
    "load_checkpoint",
    "plan_resume",
]

# What a resume may change: how far to train and how to show it.
RESUME_MAY_CHANGE = ("total_timesteps", "progress_bar", "verbose")


class ConfigMismatchError(ValueError):
    """A config that is not the run's own: not a damaged checkpoint to fall back from."""


def check_same_run(saved: TrainConfig, cfg: TrainConfig, where: str = CONFIG_FILE) -> None:
    """Refuse ``cfg`` unless it is ``saved`` up to :data:`RESUME_MAY_CHANGE`."""
    old, new = saved.resolved().to_dict(), cfg.resolved().to_dict()
    changed = sorted(k for k in old if k not in RESUME_MAY_CHANGE and old[k] != new[k])
    if changed:
        raise ConfigMismatchError(
            f"resuming needs the run's own config; {changed} differ from its {where}"
        )


def check_fresh(run_dir: Path) -> None:
    """Refuse to start a new run in a folder that holds a run, or another tool's output."""
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"--run-dir {run_dir} is a file, not a folder")
    if is_compare_folder(run_dir):
        raise ValueError(
            f"{run_dir} holds the results of simplecar compare; train into another --run-dir"
        )
    names = (CONFIG_FILE, COMMAND_FILE, *RUN_FILES, CHECKPOINT_DIR)
    taken = [n for n in names if (run_dir / n).exists() or (run_dir / n).is_symlink()]
    if taken:
        raise ValueError(
            f"{run_dir} already holds a run ({taken[0]}); use --resume {run_dir} "
            "to continue it, or another --run-dir"
        )


@dataclass(frozen=True)
class ResumePlan:
    """How a resumed run goes on (see the module docstring), with what it read."""

    checkpoint: Checkpoint | None  # None: start over from 0
    finish_only: bool  # the checkpoint reached total_timesteps: write the final files only
    notes: tuple[str, ...]  # what the plan had to work around, to tell the user
    timesteps: int = 0  # the checkpoint's count
    params: dict[str, Any] = field(default_factory=dict, repr=False)  # its state dicts
    stats: Any = field(default=None, repr=False)  # its statistics: .npz arrays or (rms, rms)
    buffer: Any = field(default=None, repr=False)  # SAC/TQC: its replay buffer, restored
    n_updates: int = 0  # SAC/TQC: gradient steps taken (SB3's _n_updates)

    @property
    def start(self) -> int:
        return 0 if self.checkpoint is None else self.timesteps


def _read_checkpoint(checkpoint: Checkpoint, cfg: TrainConfig, trust_pickle: bool) -> ResumePlan:
    """Everything ``checkpoint`` holds, checked against ``cfg``; raises if it cannot serve.

    ``ValueError``/``FileNotFoundError``: damaged, fall back. :class:`ConfigMismatchError`
    and :class:`UntrustedFileError`: the folder, not this file, is wrong; do not.
    """
    n_updates = 0
    try:
        manifest = load_manifest(checkpoint.model)
    except UntrustedFileError:
        if not trust_pickle:
            raise
        steps = archive_timesteps(checkpoint.model)
    else:
        steps, n_updates = manifest.num_timesteps, manifest.n_updates
        check_same_run(manifest.config, cfg, where=f"checkpoint {checkpoint.model.name}")
    if steps != checkpoint.timesteps:
        raise ValueError(f"{checkpoint.model}: it says {steps} timesteps, its name otherwise")
    policy = build_policy(cfg, cfg.device)  # what the file's parameters may unpack to
    params = load_parameters(
        checkpoint.model,
        cfg.device,
        cfg.algo,
        budget=parameter_budget(policy),
        records=record_budget(policy),
    )
    fit_parameters(policy, params, checkpoint.model)
    buffer = None
    if cfg.algo in OFF_POLICY:  # a checkpoint without its replay buffer cannot go on exactly
        _check_variables(params.get(VARIABLES_ENTRY, {}), cfg, checkpoint.model)
        buffer = new_buffer(cfg)  # the headers are checked against it before a row is read
        arrays = load_buffer(checkpoint.replay_buffer, buffer)
        restore_buffer(buffer, arrays, checkpoint.replay_buffer)
    stats: Any = None
    if cfg.normalize:
        legacy = vecnormalize_path(checkpoint.model, LEGACY_STATS_SUFFIX)
        if checkpoint.vecnormalize.is_file():
            stats = load_stats(checkpoint.vecnormalize, cfg.task_spec.obs_dim(cfg.env_config()))
        elif legacy.is_file():
            if not trust_pickle:
                raise untrusted(legacy, "these normalisation statistics are a pickle")
            old = read_pickled_vecnormalize(legacy)
            stats = (old.obs_rms, old.ret_rms)
        else:
            raise FileNotFoundError(
                f"checkpoint {checkpoint.model} has no normalisation statistics "
                f"{checkpoint.vecnormalize}"
            )
    return ResumePlan(checkpoint, False, (), steps, params, stats, buffer, n_updates)


def _check_variables(variables: dict[str, Any], cfg: TrainConfig, path: Path) -> None:
    """SAC's/TQC's entropy coefficient, as its ``ent_coef`` setting makes it."""
    learned = isinstance(cfg.sac.ent_coef, str)  # "auto…": log_ent_coef, learned; else fixed
    name, shape = ("log_ent_coef", (1,)) if learned else ("ent_coef_tensor", ())
    if set(variables) != {name} or tuple(variables[name].shape) != shape:
        raise ValueError(
            f"{path}: {VARIABLES_ENTRY} must hold {name} of shape {shape}, got "
            f"{ {k: tuple(v.shape) for k, v in variables.items()} }"
        )


def plan_resume(run_dir: Path, cfg: TrainConfig, *, trust_pickle: bool = False) -> ResumePlan:
    """Decide how ``run_dir`` goes on under ``cfg`` (its own, checked config); writes nothing."""
    final = _final_model_steps(run_dir)
    if final >= cfg.total_timesteps:
        raise ValueError(
            f"{run_dir} has already trained {final:,} of total_timesteps "
            f"{cfg.total_timesteps:,}; pass a larger --total-timesteps to go on"
        )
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
    for checkpoint in reversed(checkpoints):
        try:
            read = _read_checkpoint(checkpoint, cfg, trust_pickle)
        except (ConfigMismatchError, UntrustedFileError):
            raise
        except (ValueError, FileNotFoundError) as exc:
            notes.append(f"checkpoint {checkpoint.model.name} is unusable ({exc}); falling back")
            continue
        break
    else:
        why = "; ".join(notes)
        if cfg.algo in OFF_POLICY:
            why += (
                f" (a {cfg.algo.upper()} checkpoint needs its replay buffer, and only the newest "
                f"{KEEP_BUFFERS} keep one)"
            )
        raise ValueError(f"{run_dir}: no usable checkpoint to resume from; {why}")
    finish = read.timesteps >= cfg.total_timesteps
    if finish:
        notes.append(
            f"{run_dir}: training reached {read.timesteps:,} timesteps but the final model "
            "was not written: finishing the run"
        )
    return ResumePlan(read.checkpoint, finish, tuple(notes), read.timesteps, read.params,
                      read.stats, read.buffer, read.n_updates)  # fmt: skip


def _final_model_steps(run_dir: Path) -> int:
    """The final ``model.zip``'s timestep count; -1 if it is missing or unreadable."""
    path = run_dir / MODEL_FILE
    try:
        return load_manifest(path).num_timesteps
    except UntrustedFileError:  # an old-format final model: its count is plain JSON
        try:
            return archive_timesteps(path)
        except ValueError:
            return -1
    except (ValueError, FileNotFoundError):
        return -1


def load_checkpoint(
    plan: ResumePlan, venv: Any, cfg: TrainConfig, build: Callable[..., Any]
) -> Any:
    """The model of ``plan``'s checkpoint around ``venv``, ready to go on training.

    ``build(env)`` makes a fresh model for the run's config; the parameters and optimiser
    state the plan read are loaded into it, and its timestep count restored; for SAC/TQC also
    the entropy coefficient and the replay buffer (whose unfinished episodes end there).
    """
    env = venv
    if cfg.normalize:
        env = new_vec_normalize(venv, cfg)
        if isinstance(plan.stats, dict):
            restore_stats(env, plan.stats)
        else:  # old pickled statistics, read by _read_checkpoint only under trust_pickle
            env.obs_rms, env.ret_rms = plan.stats
    model = build(env)
    params = dict(plan.params)
    variables = params.pop(VARIABLES_ENTRY, {})
    model.set_parameters(params, exact_match=True)
    if cfg.algo in OFF_POLICY:
        for name, value in variables.items():  # checked by _check_variables
            getattr(model, name).data.copy_(value.data)
        buffer = plan.buffer  # restored and checked by _read_checkpoint
        if hasattr(buffer, "set_env"):  # HER computes rewards through the env
            buffer.set_env(model.get_env())
        model.replay_buffer = buffer
        model._n_updates = plan.n_updates
    model.num_timesteps = plan.timesteps
    return model
