"""``simplecar tune``: Optuna studies of the law's gains or PPO's hyperparameters, one budget.

    simplecar tune --policy controller --task SimpleCarArrive-v0 --study arrive-law \\
                   --n-trials 60 [--storage URL|FILE] [--episodes 200] [--timeout S]
    simplecar tune --policy ppo --task SimpleCarArrive-v0 --study arrive-ppo \\
                   --n-trials 30 --set total_timesteps=300000 [--config configs/ppo.yaml]

**The objective**, the same for both sides and minimised: the mean over ``--episodes``
episodes of the time to goal, a failure counting as twice the time limit
(:func:`penalised_time`), so one failure costs more than any success and a policy that
succeeds more always scores better. The episodes are seeds :data:`TUNE_SEED` + k (the block
``tune_law`` uses), disjoint from the test seeds 0–999 and from training's evaluations.

**The sampler and pruner.** Optuna's TPE (``--seed`` seeds it; leave it unset when several
workers share a study, or they draw the same first trials) and the median pruner on the
periodic evaluation: a PPO trial reports after each of its evaluations during training (the
same ``--episodes``, on training's evaluation seeds), a law trial after each quarter of its
episodes; a trial below the median of the others at the same step stops there.

**The budget.** ``--n-trials`` counts finished trials in the whole study, so N machines
running the same command end with N-trials trials between them (a few more if several start
the last one at once). Both sides get the same number of trials and evaluation episodes: the
law's gains (k_v1, k_p and ζ, so k_v2 = 2ζ√k_p) by the same tuner as PPO's hyperparameters,
so "tuned law against tuned PPO" is a fair fight.

**Faults** (:mod:`agents.experiments.storage`): a worker killed mid-trial leaves the trial
RUNNING with a stopped heartbeat; the next trial any worker starts fails it and queues it
again. A retried PPO trial trains in the run folder of the trial it retries, so it resumes from
that run's last checkpoint. A worker that runs out of trials waits for the study's running
trials to finish or go stale, and runs the retries, so when it returns no dead worker's trial
is still RUNNING.

**Machines.** A retried PPO trial resumes its run folder where the retrying worker finds it:
give every machine the same ``--root`` on a shared file system for that; on a local
``--root`` a retry on another machine trains its trial again from the start (the same
parameters, the same result on the same versions). Journal heartbeats compare this
machine's clock with the beating one's: keep the machines' clocks in sync (NTP) to well
within ``--grace-period``; an RDB storage uses the database server's clock.

**The result.** Each worker writes the best trial so far to
``runs/studies/<study>/best.yaml``: for PPO a whole ``TrainConfig`` (``simplecar train
--config``), for the law a presets file (``agents.suite.load_presets(path)``). PPO
trials' run folders are ``runs/studies/<study>/trial-<N>/``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import write_text
from agents.experiments.storage import (
    DEFAULT_ROOT,
    claim_identity,
    drain,
)
from agents.experiments.study import (
    STUDY_NAME,
    Progress,
    StudyWorker,
    check_heartbeat,
    grace_option,
    heartbeat_option,
)
from agents.options import add_options, given, option, parse_sets
from simplecar_env.configfile import ConfigFile
from simplecar_env.tasks import ENV_ID, TASK_IDS, task_of
from simplecar_env.validate import echo, integer

__all__ = ["TUNE_SEED", "TuneConfig", "penalised_time", "tune"]

TUNE_SEED = 10_000  # the objective's episodes: seeds TUNE_SEED + k (tune_law's block)
FAILURE_FACTOR = 2.0  # a failure costs FAILURE_FACTOR × the episode's time limit
POLICIES = ("controller", "ppo")
REPORTS = 4  # a law trial reports after each quarter of its episodes
BEST_FILE = "best.yaml"


def penalised_time(success: np.ndarray, time_s: np.ndarray, limit_s: float) -> float:
    """The objective: mean time to goal [s], a failure counting as ``2 × limit_s``."""
    success = np.asarray(success, dtype=bool)
    cost = np.where(success, np.asarray(time_s, dtype=float), FAILURE_FACTOR * limit_s)
    return float(np.mean(cost))


@dataclass(frozen=True)
class TuneConfig(StudyWorker, ConfigFile):
    """One ``simplecar tune`` worker. Every field is a flag."""

    policy: str = option(help="what to tune: controller (the law's gains) or ppo", choices=POLICIES)
    study: str = option(help="the study's name; workers with the same name and storage share it")
    task: str = option(ENV_ID, f"the env id: {', '.join(TASK_IDS)}")
    storage: str | None = option(
        None,
        "an RDB URL (postgresql://…, sqlite:///…) or a journal file (default: "
        "runs/studies/<study>.journal)",
        metavar="URL",
    )
    n_trials: int = option(20, "finished trials the study should hold, over all its workers", ge=1)
    timeout: float | None = option(None, "stop starting trials after this many seconds")
    episodes: int = option(
        200, "episodes per evaluation (the objective's and PPO's reports)", ge=REPORTS, le=100_000
    )
    seed: int | None = option(
        None, "the TPE sampler's seed (leave unset with several workers)", kind=integer, ge=0,
        le=2**32 - 1, optional=True,
    )  # fmt: skip
    config: str | None = option(
        None, "PPO: the base TrainConfig YAML, or a shipped one by name (ppo_arrive); "
        "default: the built-in", metavar="NAME|YAML",
    )  # fmt: skip
    overrides: tuple[str, ...] = option(
        (),
        "PPO: a fixed setting of every trial, KEY=VALUE as simplecar train's --set, "
        "repeatable (e.g. total_timesteps=300000)",
        flag="--set",
        metavar="KEY=VALUE",
    )
    root: str = option(str(DEFAULT_ROOT), "the folder of the studies' run folders and results",
                       metavar="DIR")  # fmt: skip
    heartbeat_interval: int = heartbeat_option("trial")
    grace_period: int = grace_option("trial")
    fixed: dict[str, Any] = field(default_factory=dict)  # the parsed --set values

    _file_kind = "tune config"
    _field_label = "--"  # messages name a field by its flag

    def __post_init__(self) -> None:
        super().__post_init__()  # every declared setting (--policy, --n-trials, …) in order
        if not isinstance(self.study, str) or not STUDY_NAME.fullmatch(self.study):
            raise ValueError(
                f"--study must be a name of letters, digits, '_', '.', '-' (at most 100), "
                f"got {echo(self.study)}"
            )
        task_of(self.task)
        if self.task not in TASK_IDS:
            raise ValueError(f"--task: tune takes the Box suite ({', '.join(TASK_IDS)})")
        if self.timeout is not None and not (
            isinstance(self.timeout, (int, float)) and self.timeout > 0
        ):
            raise ValueError(f"--timeout must be a positive number of seconds, got {self.timeout}")
        check_heartbeat(self)
        fixed = {**self.fixed, **parse_sets(self.overrides)}
        object.__setattr__(self, "fixed", fixed)
        if self.policy == "controller" and (fixed or self.config is not None):
            raise ValueError("--set and --config set PPO trials; a law trial has only its gains")
        if self.policy == "ppo":
            self.base_train_config()  # every fixed setting checked now, not in trial 0

    def base_train_config(self) -> Any:
        """PPO: the TrainConfig every trial starts from (the task's, the --set values)."""
        from agents.configs import resolve  # a shipped train config's name, or a path
        from agents.sb3.config import TrainConfig

        base = (
            TrainConfig.from_yaml(resolve(self.config, "train")) if self.config else TrainConfig()
        )
        settings = {"task": self.task, "total_timesteps": 200_000, "eval_freq": 50_000,
                    "n_eval_episodes": self.episodes, "progress_bar": False}  # fmt: skip
        return base.override({**settings, **self.fixed})

    def identity(self) -> dict[str, Any]:
        """What every worker of a study must agree on (kept in the study's user attrs)."""
        return {"policy": self.policy, "task": self.task, "episodes": self.episodes,
                "fixed": {k: self.fixed[k] for k in sorted(self.fixed)},
                "config": self.config}  # fmt: skip


# ---------------------------------------------------------------------------------------
# The search spaces


def suggest_gains(trial: Any) -> Any:
    """The law's gains: speed loop k_v1, heading stiffness k_p, damping ratio ζ."""
    from agents.policies.gains import Gains

    k_v1 = trial.suggest_float("k_v1", 0.2, 12.0, log=True)
    k_p = trial.suggest_float("k_p", 10.0, 600.0, log=True)
    zeta = trial.suggest_float("zeta", 0.3, 1.5)
    return Gains.from_damping_ratio(k_v1, k_p, zeta)


def suggest_ppo(trial: Any, base: Any, fixed: Any = frozenset()) -> dict[str, Any]:
    """PPO's hyperparameters as ``--set`` overrides (rl-zoo's ranges, cut to this env).

    ``base`` is the trials' :class:`~agents.sb3.config.TrainConfig`; a setting in ``fixed``
    (the command's ``--set`` keys) is not tuned. The minibatch size is a fraction of the
    rollout, so that it always divides it.
    """
    space: dict[str, Any] = {
        "ppo.learning_rate": lambda: trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "ppo.n_steps": lambda: trial.suggest_categorical("n_steps", [32, 64, 128]),
        "ppo.n_epochs": lambda: trial.suggest_categorical("n_epochs", [5, 10, 20]),
        "ppo.gamma": lambda: trial.suggest_categorical("gamma", [0.95, 0.99, 0.995]),
        "ppo.gae_lambda": lambda: trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "ppo.clip_range": lambda: trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ppo.ent_coef": lambda: trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True),
        "policy.net_arch": lambda: [trial.suggest_categorical("width", [64, 128])] * 2,
    }
    chosen = {key: draw() for key, draw in space.items() if key not in fixed}
    if "ppo.batch_size" not in fixed:
        n_steps = chosen.get("ppo.n_steps", base.ppo.n_steps)
        rollout = base.n_envs * n_steps
        minibatches = trial.suggest_categorical("minibatches", [2, 4, 8])
        if rollout % minibatches:
            minibatches = 1
        chosen["ppo.batch_size"] = rollout // minibatches
    return chosen


# ---------------------------------------------------------------------------------------
# The objectives


def _limit_s(env_config: Any) -> float:
    return float(env_config.max_episode_steps * env_config.car.dt)


def controller_objective(cfg: TuneConfig, trial: Any) -> float:
    """A law trial: its gains on the tuning episodes, reported quarter by quarter."""
    import optuna

    from agents.evaluate import evaluate
    from agents.suite import law_entry

    gains = suggest_gains(trial)
    env_config = task_of(cfg.task).config_class()
    law_class = law_entry(cfg.task).law  # the potential field on Obstacles
    law = law_class(gains, env_config)
    limit = _limit_s(env_config)
    success, times = [], []
    chunk = math.ceil(cfg.episodes / REPORTS)
    for k, lo in enumerate(range(0, cfg.episodes, chunk)):
        n = min(chunk, cfg.episodes - lo)
        result = evaluate(law, n, seed=TUNE_SEED + lo, config=env_config, task=cfg.task)
        success.append(result.success)
        times.append(result.time)
        value = penalised_time(np.concatenate(success), np.concatenate(times), limit)
        trial.report(value, step=lo + n)
        if k < REPORTS - 1 and trial.should_prune():
            raise optuna.TrialPruned()
    trial.set_user_attr("success_rate", float(np.mean(np.concatenate(success))))
    trial.set_user_attr("gains", asdict(gains))
    return value


def ppo_objective(cfg: TuneConfig, trial: Any) -> float:
    """A PPO trial: train in its run folder (resuming it on a retry), report each evaluation,
    then score the final model on the tuning episodes."""
    import optuna
    from optuna.storages import RetryHeartbeatStaleTrialCallback
    from stable_baselines3.common.callbacks import BaseCallback

    from agents.evaluate import evaluate
    from agents.layouts import CONFIG_FILE, MODEL_FILE
    from agents.sb3.inference import PPOPolicy
    from agents.sb3.resume import plan_resume
    from agents.sb3.train import train

    frozen = trial.study._storage.get_trial(trial._trial_id)  # a Trial has no system attrs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        original = RetryHeartbeatStaleTrialCallback.retried_trial_number(frozen)
    number = trial.number if original is None else original
    run_dir = cfg.study_dir / f"trial-{number:04d}"
    base = cfg.base_train_config()
    train_cfg = base.override(suggest_ppo(trial, base, set(cfg.fixed)))
    limit = _limit_s(train_cfg.env_config())
    trial.set_user_attr("run_dir", str(run_dir))

    class Report(BaseCallback):
        """After each evaluation: report the penalised time, stop if the pruner says so."""

        def __init__(self) -> None:
            super().__init__()
            self.pruned = False

        def _on_step(self) -> bool:
            history = self.parent.history  # type: ignore[union-attr]
            steps = history.timesteps[-1]
            lengths = np.asarray(history.ep_lengths[-1]) * train_cfg.env_config().car.dt
            value = penalised_time(np.asarray(history.successes[-1]), lengths, limit)
            trial.report(value, step=steps)
            last = steps >= train_cfg.total_timesteps  # trained: scored, never pruned
            if steps > 0 and not last and trial.should_prune():
                self.pruned = True
                return False
            return True

    resume = (run_dir / CONFIG_FILE).is_file()
    finished = False
    if resume:
        try:
            plan_resume(run_dir, train_cfg.resolved())
        except ValueError as exc:  # already trained to the end: only the scoring is left
            finished = "already trained" in str(exc)
            if not finished:
                raise
    report = Report()
    if not finished:
        train(train_cfg, run_dir, resume=resume, callback_after_eval=report,
              command=f"simplecar tune (study {cfg.study}, trial {trial.number})",
              say=lambda _: None)  # fmt: skip
    if report.pruned:
        raise optuna.TrialPruned()
    policy = PPOPolicy.load(run_dir / MODEL_FILE)
    result = evaluate(policy, cfg.episodes, seed=TUNE_SEED, config=train_cfg.env_config(),
                      task=cfg.task)  # fmt: skip
    trial.set_user_attr("success_rate", result.success_rate)
    return penalised_time(result.success, result.time, limit)


# ---------------------------------------------------------------------------------------
# The study


def _finished(study: Any) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def _best(study: Any, _trial: Any) -> str | None:
    """The best trial so far, as the progress lines show it (any task's trial compares with
    any other: a tune study has one task); None before the first."""
    from optuna.trial import TrialState

    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return None
    best = study.best_trial
    return f"{best.value:.4f} s (trial {best.number})"


def open_study(cfg: TuneConfig) -> Any:
    """The study (created, or joined if the identity matches), TPE and the median pruner."""
    import optuna

    storage = cfg.open_storage()
    sampler = optuna.samplers.TPESampler(seed=cfg.seed)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=0)
    study = optuna.create_study(
        study_name=cfg.study, storage=storage, sampler=sampler, pruner=pruner,
        direction="minimize", load_if_exists=True,
    )  # fmt: skip
    claim_identity(study, cfg.identity(), "tunes")
    return study


def export_best(study: Any, cfg: TuneConfig) -> Path | None:
    """``best.yaml`` of the best trial so far; None if no trial has finished."""
    from optuna.trial import TrialState

    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return None
    best = study.best_trial
    path = cfg.study_dir / BEST_FILE
    head = (f"# simplecar tune, study {cfg.study}: trial {best.number} of "
            f"{len(study.trials)}, objective {best.value:.4f} s (mean time, a failure = "
            f"{FAILURE_FACTOR:g} × the time limit), task {cfg.task}\n")  # fmt: skip
    if cfg.policy == "controller":
        import yaml

        gains = best.user_attrs["gains"]
        text = head + "# agents.suite.load_presets(path); a preset of the law's gains\n"
        text += yaml.safe_dump({cfg.study: gains}, sort_keys=False)
    else:

        class Fixed:  # the best trial's parameters, asked again
            params = best.params

            def suggest_float(self, name: str, *args: Any, **kwargs: Any) -> Any:
                return self.params[name]

            suggest_categorical = suggest_float

        base = cfg.base_train_config()
        config = base.override(suggest_ppo(Fixed(), base, set(cfg.fixed)))
        text = head + "# simplecar train --config this file\n" + config.to_yaml()
    write_text(path, text)
    return path


def tune(cfg: TuneConfig, say: Any = print) -> Any:
    """Run one worker of ``cfg``'s study until it holds ``n_trials`` finished trials."""
    import optuna
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # Heartbeats and retries are "experimental" in Optuna since 2.8; they are what we use.
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    study = open_study(cfg)
    objective_fn = controller_objective if cfg.policy == "controller" else ppo_objective

    def objective(trial: Any) -> float:
        return objective_fn(cfg, trial)

    deadline = time.monotonic() + (cfg.timeout if cfg.timeout is not None else math.inf)
    done = MaxTrialsCallback(cfg.n_trials, states=(TrialState.COMPLETE, TrialState.PRUNED))
    progress = Progress(study, cfg.n_trials, _finished, _best, say)
    if _finished(study) < cfg.n_trials:
        study.optimize(objective, timeout=cfg.timeout, callbacks=[done, progress], catch=())
    # The retries of dead workers' trials; no dead trial left.
    drain(study, objective, cfg.heartbeat_interval, deadline, callbacks=[progress])
    best = export_best(study, cfg)
    if best is not None:
        say(f"study {cfg.study}: {_finished(study)} trials finished; best trial "
            f"{study.best_trial.number}: {study.best_value:.4f} s, {study.best_params}; "
            f"wrote {best}")  # fmt: skip
    return study


# ---------------------------------------------------------------------------------------
# The command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_options(parser, TuneConfig)


def run(args: argparse.Namespace) -> int:
    cfg = TuneConfig(**given(args, TuneConfig))
    print(f"simplecar tune: study {cfg.study} ({cfg.policy} on {cfg.task}) in "
          f"{cfg.storage_label}, pid {os.getpid()}", flush=True)  # fmt: skip
    tune(cfg)
    return 0


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["tune", *sys.argv[1:]]))
