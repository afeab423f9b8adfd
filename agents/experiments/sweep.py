"""``simplecar sweep``: a grid of (task, training seed) PPO runs as the trials of one study.

    simplecar sweep --task SimpleCar-v0 --task SimpleCarArrive-v0 --seeds 0-4 --study seeds \\
                    [--storage URL|FILE] [--set KEY=VALUE ...] [--episodes 1000]

Each cell trains the task's shipped config (``agents/pretrained/…/config.yaml``, what trained
the shipped model) with the cell's seed into an ordinary run folder,
``runs/studies/<study>/<task>-seed<k>/``, then evaluates the final model on the test episodes
(seeds 0 … ``--episodes`` − 1, the benchmark's) and records its success rate, mean time to goal
and the tune objective (:func:`~agents.experiments.tune.penalised_time`) beside the tuned
law's on the same episodes. ``simplecar report`` reads them.

The first worker writes the grid into the study and queues every cell as a waiting trial
(a later worker queues what a creator killed half-way left out); any number of workers on
any machines (the same command, the same ``--storage`` and ``--study``) take cells from the
queue, each exactly once (a waiting trial's WAITING → RUNNING goes through for one
worker). Heartbeats and retries are ``tune``'s: a cell whose worker died is queued again and
resumes its run folder from the last checkpoint (on the same ``--root``).

**Reruns.** Every worker, as it starts, queues each cell that has no finished run, so
running the same command again finishes the cells that failed (their run raised, or their
workers died more often than a trial is retried), each resuming its folder. Within one
launch a cell whose run raised is not run again (each of N workers would run it once more);
one whose worker died is. A worker that ends with cells left unfinished says which, and
exits with status 1.
"""

from __future__ import annotations

import argparse
import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from agents.experiments.storage import (
    DEFAULT_ROOT,
    claim_identity,
    drain,
    failed_as_stale,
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
from simplecar_env.tasks import TASK_IDS, task_of
from simplecar_env.validate import echo

__all__ = ["SweepConfig", "parse_seeds", "run_cells", "sweep", "unfinished"]

MAX_CELLS = 10_000  # training seeds a sweep takes
MAX_SEED = 2**32 - 1  # seeds are 32-bit (numpy's, SB3's)
_SEEDS = re.compile(r"\s*\d+(-\d+)?(\s*,\s*\d+(-\d+)?)*\s*")


def _seed(digits: str) -> int:
    """One seed of ``--seeds``, its size checked on the text: a long number is never built."""
    significant = digits.lstrip("0") or "0"
    if len(significant) > len(str(MAX_SEED)) or int(significant) > MAX_SEED:
        raise ValueError(f"--seeds: seed {echo(significant)} is above {MAX_SEED} (seeds are "
                         "32-bit)")  # fmt: skip
    return int(significant)


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-9"``, ``"0,3,7"`` or ``"0-4,10"``: the training seeds, in order, each once.

    Counted and bounded on the ranges, before any list of seeds is built: ``0-10000000000``
    is a one-line refusal, not gigabytes and a ``MemoryError``.
    """
    if not isinstance(text, str) or not _SEEDS.fullmatch(text):
        raise ValueError(f"--seeds must be like 0-9 or 0,3,7, got {echo(text)}")
    too_many = f"--seeds {echo(text)} names more than {MAX_CELLS:,} seeds, a sweep's most"
    ranges: list[tuple[int, int]] = []
    count = 0
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        first, last = _seed(lo), _seed(hi or lo)
        if last < first:
            raise ValueError(f"--seeds: {echo(part.strip())} runs backwards")
        ranges.append((first, last))
        count += last - first + 1
        if len(ranges) > MAX_CELLS:  # each range holds a seed: this many cannot be fewer
            raise ValueError(too_many)
    ordered = sorted(ranges)
    if any(b[0] <= a[1] for a, b in zip(ordered, ordered[1:], strict=False)):
        raise ValueError(f"--seeds {echo(text)} names a seed twice")
    if count > MAX_CELLS:
        raise ValueError(too_many)
    return tuple(seed for first, last in ranges for seed in range(first, last + 1))


@dataclass(frozen=True)
class SweepConfig(StudyWorker, ConfigFile):
    """One ``simplecar sweep`` worker. Every field is a flag."""

    study: str = option(help="the study's name; workers with the same name and storage share it")
    tasks: tuple[str, ...] = option((), f"a task, repeatable: {', '.join(TASK_IDS)}",
                                    flag="--task", metavar="ID")  # fmt: skip
    seeds: str = option("0-4", "training seeds: 0-9, 0,3,7 or 0-4,10")
    storage: str | None = option(None, "an RDB URL or a journal file (default: "
                                 "runs/studies/<study>.journal)", metavar="URL")  # fmt: skip
    episodes: int = option(1000, "test episodes per run (seeds 0 … episodes − 1)", ge=1, le=100_000)
    overrides: tuple[str, ...] = option(
        (), "a setting of every run, KEY=VALUE as simplecar train's --set, repeatable",
        flag="--set", metavar="KEY=VALUE",
    )  # fmt: skip
    root: str = option(str(DEFAULT_ROOT), "the folder of the studies' run folders",
                       metavar="DIR")  # fmt: skip
    heartbeat_interval: int = heartbeat_option("run")
    grace_period: int = grace_option("run")
    fixed: dict[str, Any] = field(default_factory=dict)

    _file_kind = "sweep config"
    _field_label = "--"  # messages name a field by its flag

    def __post_init__(self) -> None:
        if not isinstance(self.study, str) or not STUDY_NAME.fullmatch(self.study):
            raise ValueError(f"--study must be a name of letters, digits, '_', '.', '-', "
                             f"got {echo(self.study)}")  # fmt: skip
        tasks = tuple(self.tasks) or ("SimpleCar-v0",)
        for t in tasks:
            task_of(t)
            if t not in TASK_IDS:
                raise ValueError(f"--task: sweep takes the Box suite ({', '.join(TASK_IDS)})")
        if len(set(tasks)) != len(tasks):
            raise ValueError("--task: a task is given twice")
        object.__setattr__(self, "tasks", tasks)
        parse_seeds(self.seeds)
        super().__post_init__()  # --episodes, the heartbeat's two, in declaration order
        check_heartbeat(self)
        fixed = {**self.fixed, **parse_sets(self.overrides)}
        for key in ("seed", "task"):
            if key in fixed:
                raise ValueError(f"--set {key}: the grid sets it (--seeds, --task)")
        object.__setattr__(self, "fixed", fixed)
        for t in tasks:  # every run's config checked now, not in the first cell
            self.train_config(t, 0)

    @property
    def cells(self) -> list[dict[str, Any]]:
        return [{"task": t, "seed": s} for t in self.tasks for s in parse_seeds(self.seeds)]

    def train_config(self, task: str, seed: int) -> Any:
        """The run of cell (task, seed): the task's shipped config, the --set values."""
        from agents.sb3.config import TrainConfig
        from agents.suite import shipped_dir

        folder = shipped_dir("ppo", task)
        if folder is None:
            raise ValueError(f"no PPO model ships for {task}: its config is what a cell trains")
        base = TrainConfig.from_yaml(folder / "config.yaml")
        return base.override({**self.fixed, "seed": seed, "progress_bar": False})

    def identity(self) -> dict[str, Any]:
        return {"sweep": [f"{c['task']}:{c['seed']}" for c in self.cells],
                "episodes": self.episodes,
                "fixed": {k: self.fixed[k] for k in sorted(self.fixed)}}  # fmt: skip


def law_scores(task: str, episodes: int, config: Any) -> dict[str, float]:
    """The tuned law's scores on the test episodes of env ``config`` (the run's own), the
    same episodes PPO is scored on; deterministic, so one value per task and config."""
    from agents.evaluate import evaluate
    from agents.experiments.tune import penalised_time
    from agents.suite import make_controller

    law = make_controller("tuned", task, config)
    result = evaluate(law, episodes, seed=0, config=config, task=task)
    limit = config.max_episode_steps * config.car.dt
    return {"success_rate": result.success_rate, "mean_time": result.mean_time_to_goal,
            "objective": penalised_time(result.success, result.time, limit)}  # fmt: skip


def cell_objective(cfg: SweepConfig, trial: Any) -> float:
    """Train the trial's cell (resuming its folder on a retry) and score it on the test seeds."""
    import optuna
    from optuna.trial import TrialState

    from agents.evaluate import evaluate
    from agents.experiments.tune import penalised_time
    from agents.layouts import CONFIG_FILE, MODEL_FILE
    from agents.sb3.inference import PPOPolicy
    from agents.sb3.resume import plan_resume
    from agents.sb3.train import train

    task = trial.suggest_categorical("task", list(cfg.tasks))
    seed = trial.suggest_int("seed", 0, 2**32 - 1)
    # A cell queued twice (two workers queueing at once) runs once: as its lowest-numbered
    # live copy. A copy steps aside for a finished one, or for a lower one still waiting or
    # running; two copies claimed at the same moment thus keep the lower.
    for other in trial.study.get_trials(deepcopy=False):
        if other.number == trial.number or _cell(other) != (task, seed):
            continue
        live = other.state in (TrialState.WAITING, TrialState.RUNNING)
        if other.state == TrialState.COMPLETE or (live and other.number < trial.number):
            trial.set_user_attr("duplicate", True)
            raise optuna.TrialPruned()
    run_dir = cfg.study_dir / f"{task}-seed{seed}"
    train_cfg = cfg.train_config(task, seed)
    trial.set_user_attr("run_dir", str(run_dir))
    resume = (run_dir / CONFIG_FILE).is_file()
    finished = False
    if resume:
        try:
            plan_resume(run_dir, train_cfg.resolved())
        except ValueError as exc:
            finished = "already trained" in str(exc)
            if not finished:
                raise
    if not finished:
        train(train_cfg, run_dir, resume=resume, say=lambda _: None,
              command=f"simplecar sweep (study {cfg.study}, {task} seed {seed})")  # fmt: skip
    policy = PPOPolicy.load(run_dir / MODEL_FILE)
    env_config = train_cfg.env_config()
    result = evaluate(policy, cfg.episodes, seed=0, config=env_config, task=task)
    limit = env_config.max_episode_steps * env_config.car.dt
    value = penalised_time(result.success, result.time, limit)
    trial.set_user_attr("success_rate", result.success_rate)
    trial.set_user_attr("mean_time", result.mean_time_to_goal)
    trial.set_user_attr("law", law_scores(task, cfg.episodes, env_config))
    return value


def sweep(cfg: SweepConfig, say: Any = print) -> Any:
    """Run one worker of ``cfg``'s sweep until no cell is waiting or running.

    Every cell without a finished run is run, resuming its folder: a rerun of the command
    finishes what failed, or died more often than a trial is retried
    (:data:`~agents.experiments.storage.MAX_RETRY`).
    """
    import optuna
    from optuna.exceptions import DuplicatedStudyError, ExperimentalWarning

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=ExperimentalWarning)
    storage = cfg.open_storage()
    try:
        study = optuna.create_study(study_name=cfg.study, storage=storage, direction="minimize")
    except DuplicatedStudyError:
        study = optuna.load_study(study_name=cfg.study, storage=storage)
    claim_identity(study, cfg.identity(), "sweeps")  # the grid, written before it is queued

    def objective(trial: Any) -> float:
        return cell_objective(cfg, trial)

    total = len(cfg.cells)
    progress = Progress(
        study, total, lambda s: total - len(unfinished(s, cfg)), _best_cell, say,
        skip=lambda trial: bool(trial.user_attrs.get("duplicate")),
    )  # fmt: skip
    run_cells(study, cfg, objective, callbacks=[progress])
    left = unfinished(study, cfg)
    done = len(cfg.cells) - len(left)
    if left:
        names = ", ".join(f"{task} seed {seed}" for task, seed in left[:5])
        more = f" and {len(left) - 5} more" if len(left) > 5 else ""
        say(f"study {cfg.study}: {done} of {len(cfg.cells)} runs done; failed: {names}{more}; "
            "run the same command again to resume them")  # fmt: skip
    else:
        say(f"study {cfg.study}: {done} of {len(cfg.cells)} runs done")
    return study


def _best_cell(study: Any, trial: Any) -> str | None:
    """The finished cell of the lowest objective on ``trial``'s task, as the progress line
    after ``trial`` shows it (None before that task has one, or for a trial of no cell).

    The best is the task's own: times to goal of different tasks do not compare (a
    SimpleCarTour-v0 cell's ~12.9 s never beats a SimpleCar-v0 cell's ~2.6 s, so a best over
    the grid would always name the easiest task).
    """
    from optuna.trial import TrialState

    cell = _cell(trial) if trial is not None else None
    if cell is None:
        return None
    task = cell[0]
    trials = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
              if (_cell(t) or ("",))[0] == task]  # fmt: skip
    if not trials:
        return None
    best = min(trials, key=lambda t: t.value)
    _, seed = _cell(best) or ("?", "?")
    return f"{best.value:.4f} s ({task} seed {seed})"


def run_cells(
    study: Any,
    cfg: SweepConfig,
    objective: Callable[[Any], float],
    callbacks: Sequence[Callable[[Any, Any], None]] = (),
) -> None:
    """What one worker runs: every cell without a finished run, each trial by ``objective``
    (then ``callbacks``, as Optuna's), until no cell is waiting or running.

    A cell whose run raised is run once per launch, by the worker that queued it: one that
    raised in another worker is left for the next rerun, not run again by every worker that
    saw it running (N workers would run a failing cell up to N + 1 times).
    """
    from optuna.storages import fail_stale_trials

    # A dead worker's trial is failed first (and retried, if it has retries left), so that a
    # cell it held and may not retry is queued now, not left for the next rerun.
    fail_stale_trials(study)
    queued = _queue_missing(study, cfg)
    drain(study, objective, cfg.heartbeat_interval, math.inf, callbacks)
    # A cell that was running when this worker started (a worker killed within the grace
    # period) may since have been failed as stale by this worker, its retries spent: queued
    # now, once, like the others. Only such a cell: one whose run raised stays failed.
    died = _died_last(study, failed_as_stale(study))
    if _queue_missing(study, cfg, skip=queued, only=died):
        drain(study, objective, cfg.heartbeat_interval, math.inf, callbacks)


def _died_last(study: Any, stale: set[int]) -> set[tuple[str, int] | None]:
    """The cells whose latest failed trial is one of ``stale`` (failed as stale: its worker
    died), not a run that raised since."""
    from optuna.trial import TrialState

    latest: dict[Any, Any] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)):
        cell = _cell(t)
        if cell not in latest or t.number > latest[cell].number:
            latest[cell] = t
    return {cell for cell, t in latest.items() if t._trial_id in stale}


def _cell(trial: Any) -> tuple[str, int] | None:
    """The (task, seed) a trial runs: its params, or the fixed params it was queued with."""
    params = dict(trial.system_attrs.get("fixed_params", {}), **trial.params)
    if "task" in params and "seed" in params:
        return params["task"], int(params["seed"])
    return None


def _cells_by_state(study: Any) -> tuple[set[Any], set[Any]]:
    """The cells with a COMPLETE trial, and those with a trial that may yet finish them."""
    from optuna.trial import TrialState

    done, live = set(), set()
    for t in study.get_trials(deepcopy=False):
        if t.state == TrialState.COMPLETE:
            done.add(_cell(t))
        elif t.state in (TrialState.WAITING, TrialState.RUNNING):
            live.add(_cell(t))
    return done, live


def unfinished(study: Any, cfg: SweepConfig) -> list[tuple[str, int]]:
    """The grid's cells without a COMPLETE trial, in grid order."""
    done, _ = _cells_by_state(study)
    return [(c["task"], c["seed"]) for c in cfg.cells if (c["task"], c["seed"]) not in done]


def _queue_missing(
    study: Any,
    cfg: SweepConfig,
    skip: frozenset[Any] | set[Any] = frozenset(),
    only: frozenset[Any] | set[Any] | None = None,
) -> set[tuple[str, int]]:
    """Queue every cell of the grid (but ``skip``; of ``only``, if given) that no trial has
    finished or may yet finish: none COMPLETE, none WAITING or RUNNING; returns the cells it
    queued.

    The first worker queues the whole grid; a later one queues what a creator that died
    half-way left out, and the cells whose trials all failed or were dropped: a run that
    raised, or one whose workers died more often than it is retried. Such a cell's new trial
    resumes its run folder. Two workers queueing at once may queue a cell twice: the second
    copy is dropped when claimed (:func:`cell_objective` refuses a cell another trial has
    done or is doing).
    """
    done, live = _cells_by_state(study)
    queued = set()
    for cell in cfg.cells:
        key = (cell["task"], cell["seed"])
        if only is not None and key not in only:
            continue
        if key not in done and key not in live and key not in skip:
            study.enqueue_trial(cell)
            queued.add(key)
    return queued


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_options(parser, SweepConfig)


def run(args: argparse.Namespace) -> int:
    cfg = SweepConfig(**given(args, SweepConfig))
    print(f"simplecar sweep: study {cfg.study}, {len(cfg.cells)} runs "
          f"({', '.join(cfg.tasks)} × seeds {cfg.seeds}) in {cfg.storage_label}",
          flush=True)  # fmt: skip
    study = sweep(cfg)
    return 1 if unfinished(study, cfg) else 0  # a script must see that cells are left


if __name__ == "__main__":
    import sys

    from agents.cli import main

    raise SystemExit(main(["sweep", *sys.argv[1:]]))
