"""``simplecar train``: PPO, SAC or TQC (SB3) on the native vector env, into a run folder.

    simplecar train --config ppo [--seed N] [--total-timesteps N] [--n-envs N]
                    [--task ID] [--algo ppo|sac|tqc] [--her]
                    [--run-dir DIR] [--set KEY=VALUE ...] [--no-progress-bar]
    simplecar train --config sac_her                (SAC + HER on SimpleCarGoal-v0)
    simplecar train --config my.yaml                (a file: simplecar configs ppo > my.yaml)
    simplecar train --resume RUN_DIR [--total-timesteps N]
    python -m agents.sb3.train ...                  (the same)

The config is a :class:`~agents.sb3.config.TrainConfig` from YAML, a file or a shipped
config by name (:mod:`agents.configs`: an existing path wins); flags override it
(``--her`` is ``--set her.enabled=true``). SAC and TQC checkpoints carry their replay buffer
as data (:mod:`agents.sb3.buffer_io`), so a resumed off-policy run goes on with what it had
collected. The training env is :class:`~agents.sb3.vec_env.SimpleCarVecEnv` in ``VecMonitor``, then
``VecNormalize`` if ``normalize`` (the shipped config instead trains
:class:`~agents.sb3.networks.MirrorPolicy`, which scales raw observations itself).
Evaluation runs on its own env of the same kind, with the training's observation statistics
frozen. The run folder's layout is in :mod:`agents.sb3.run`.

Seeds. The same config and seed give the same parameters, bit for bit, on the same machine
and library versions (CPU, fixed torch threads). Three seed blocks are kept disjoint so that
nothing trained or selected on is ever tested on: ``agents.evaluate.evaluate(..., seed=0)``
tests on episodes 0–999, the docs' unseen block is 100 000–100 999, evaluations during
training use :data:`EVAL_SEED` + k, and training cars start from :data:`TRAIN_SEED_OFFSET`
plus a seed mixed from the run's seed and the timestep it (re)starts at.
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import shutil
import stat
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import write_text
from agents.configs import resolve
from agents.extras import require
from agents.layouts import (
    COMMAND_FILE,
    CONFIG_FILE,
    EVALUATIONS_FILE,
    LEARNING_CURVE_FILE,
    MODEL_FILE,
    TENSORBOARD_DIR,
    VECNORMALIZE_FILE,
)
from agents.options import add_options, given, parse_sets
from agents.provenance import provenance_line
from agents.sb3.algorithms import algorithm_class, algorithm_kwargs
from agents.sb3.config import HerConfig, PolicyConfig, PPOConfig, SACConfig, TrainConfig
from agents.sb3.model_io import save_model
from agents.sb3.resume import (
    RESUME_MAY_CHANGE,
    check_fresh,
    check_same_run,
    load_checkpoint,
    plan_resume,
)
from agents.sb3.run import (
    EvalHistory,
    default_run_dir,
    load_run_config,
    plot_learning_curve,
    remove_stale_tmp,
    run_lock,
)
from agents.sb3.stats_io import new_vec_normalize, save_stats
from simplecar_env.settings import declared, flag_name

EVAL_SEED = 1_000_000  # evaluation episode k during training uses seed EVAL_SEED + k
TRAIN_SEED_OFFSET = 2_000_000  # training seeds are this plus a 32-bit mix (see _seeds)
MAX_COMMANDS_BYTES = 1 << 20


@dataclass(frozen=True)
class TrainResult:
    """What a call to :func:`train` did."""

    run_dir: Path
    start_timesteps: int  # where this call started (0, or the resumed checkpoint's)
    num_timesteps: int  # the model's count at the end
    wall_time: float  # of this call's learning [s]
    eval_success_rate: float  # of the last evaluation
    eval_mean_time_to_goal: float  # of the last evaluation, over its successes [s]
    best_mean_reward: float  # of best_model.zip

    @property
    def fps(self) -> float:
        steps = self.num_timesteps - self.start_timesteps
        return steps / self.wall_time if self.wall_time > 0 else math.nan


def _seeds(seed: int, timesteps: int) -> tuple[int, int]:
    """(library seed, training-env seed) for a run starting at ``timesteps``.

    A fresh run seeds python/numpy/torch with the run's seed; a resumed one with a mix of
    seed and timestep, so its cars do not replay the episodes the run started with.
    """
    mixed = int(np.random.SeedSequence([seed, timesteps]).generate_state(1)[0])
    return (seed if timesteps == 0 else mixed), TRAIN_SEED_OFFSET + mixed


def _make_env(cfg: TrainConfig, n_envs: int, seed: int) -> Any:
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.sb3.vec_env import SimpleCarVecEnv

    env = VecMonitor(SimpleCarVecEnv(n_envs, task=cfg.task, config=cfg.env_config()))
    env.seed(seed)
    return env


def train(
    config: TrainConfig,
    run_dir: str | os.PathLike[str],
    *,
    resume: bool = False,
    callback_after_eval: Any = None,
    command: str | None = None,
    trust_pickle: bool = False,
    say: Any = print,
    announce: Any = None,
) -> TrainResult:
    """Train (or, with ``resume``, continue training) PPO into ``run_dir``.

    Holds the folder's lock throughout (a second writer is refused at once) and checks
    everything before writing anything: a fresh run refuses a folder that holds a run;
    ``resume`` goes on as :func:`agents.sb3.resume.plan_resume` decides (from the newest
    usable checkpoint, over from 0, or only finishing), with the timestep count carried on
    up to ``config.total_timesteps``; ``config`` must then be the run's own ``config.yaml``,
    of which only ``total_timesteps``, ``progress_bar`` and ``verbose`` may differ.
    ``command`` is appended to ``command.txt``. ``callback_after_eval`` is an SB3 callback
    run after each evaluation (returning False stops training). ``say`` gets the notes on
    what a resume had to work around. ``announce`` (no arguments) is called once the lock is
    held and every check has passed, before the slow part: what says training starts must
    not come before a refusal.
    """
    cfg = config.resolved().check_trainable()
    run_dir = Path(run_dir)
    # Checked before the lock creates the folder (a refused call leaves no trace), and again
    # under it, where no other writer can change the answer.
    if resume:
        load_run_config(run_dir)
    else:
        check_fresh(run_dir)
    _require_libraries(cfg.algo)
    with run_lock(run_dir):
        best_mean_reward = -np.inf
        history = EvalHistory.empty()
        plan = None
        if resume:
            check_same_run(load_run_config(run_dir), cfg)
            plan = plan_resume(run_dir, cfg, trust_pickle=trust_pickle)
            if plan.checkpoint is not None and (run_dir / EVALUATIONS_FILE).is_file():
                full = EvalHistory.load(run_dir / EVALUATIONS_FILE)
                # best_model.zip is the best of every evaluation on record, lost ones included.
                best_mean_reward = float(full.mean_returns.max()) if full.timesteps else -np.inf
                history = full.until(plan.start)
        else:
            check_fresh(run_dir)
        start = 0 if plan is None else plan.start
        previous_commands = _read_commands(run_dir)
        if announce is not None:
            announce()
        # Bound only now (_require_libraries imported them, before the lock created the folder).
        import torch
        from stable_baselines3.common.utils import set_random_seed
        from stable_baselines3.common.vec_env import VecNormalize

        from agents.sb3.callbacks import RunCheckpointCallback, RunEvalCallback

        torch.set_num_threads(cfg.torch_threads)
        lib_seed, env_seed = _seeds(cfg.seed, start)
        set_random_seed(lib_seed)
        venv = _make_env(cfg, cfg.n_envs, env_seed)

        def build(env: Any) -> Any:
            model = algorithm_class(cfg.algo)(
                env=env,
                tensorboard_log=str(run_dir / TENSORBOARD_DIR),
                device=cfg.device,
                verbose=cfg.verbose,
                **algorithm_kwargs(cfg),
            )
            # SAC/TQC draw their first learning_starts actions from the action space.
            model.action_space.seed(lib_seed)
            return model

        continuing = plan is not None and plan.checkpoint is not None
        if continuing:
            model = load_checkpoint(plan, venv, cfg, build)  # type: ignore[arg-type]
        else:
            model = build(new_vec_normalize(venv, cfg) if cfg.normalize else venv)
        train_env = model.get_env()

        eval_env = _make_env(cfg, cfg.n_eval_episodes, EVAL_SEED)
        if cfg.normalize:
            eval_env = VecNormalize(
                eval_env, training=False, norm_reward=False, clip_obs=cfg.clip_obs
            )
        eval_callback = RunEvalCallback(
            eval_env,
            eval_freq=cfg.eval_freq,
            n_eval_episodes=cfg.n_eval_episodes,
            seed=EVAL_SEED,
            run_dir=run_dir,
            config=cfg,
            history=history,
            best_mean_reward=best_mean_reward,
            callback_after_eval=callback_after_eval,
            verbose=1 if cfg.verbose else 0,
        )
        checkpoints = RunCheckpointCallback(cfg.checkpoint_freq, run_dir, cfg, verbose=cfg.verbose)

        # Every check has passed and everything is built: only now is the folder written.
        for note in () if plan is None else plan.notes:
            say(f"note: {note}")
        remove_stale_tmp(run_dir)
        if plan is not None and plan.checkpoint is None:  # over from 0: drop the lost start
            shutil.rmtree(run_dir / TENSORBOARD_DIR, ignore_errors=True)
        tb_name = cfg.algo.upper()
        if continuing:  # SB3 continues the newest PPO_<n>; the first one if there is none
            (run_dir / TENSORBOARD_DIR / f"{tb_name}_1").mkdir(parents=True, exist_ok=True)
        write_text(run_dir / CONFIG_FILE, cfg.to_yaml())
        if command is not None:
            write_text(
                run_dir / COMMAND_FILE, f"{previous_commands}{provenance_line()}\n{command}\n"
            )

        t0 = time.perf_counter()
        finishing = plan is not None and plan.finish_only
        model.learn(
            total_timesteps=max(0, cfg.total_timesteps - start),
            callback=[checkpoints, eval_callback],
            reset_num_timesteps=not continuing,
            tb_log_name=tb_name,
            progress_bar=cfg.progress_bar and not finishing,
        )
        wall = time.perf_counter() - t0

        if cfg.normalize:
            save_stats(train_env, run_dir / VECNORMALIZE_FILE)
        save_model(model, run_dir / MODEL_FILE, cfg)
        plot_learning_curve(
            eval_callback.history,
            run_dir / LEARNING_CURVE_FILE,
            cfg.env_config().car.dt,
            run_dir.name,
        )
        train_env.close()
        eval_env.close()
    return TrainResult(
        run_dir=run_dir,
        start_timesteps=start,
        num_timesteps=model.num_timesteps,
        wall_time=wall,
        eval_success_rate=eval_callback.last_success_rate,
        eval_mean_time_to_goal=eval_callback.last_mean_time_to_goal,
        best_mean_reward=eval_callback.best_mean_reward,
    )


def _require_libraries(algo: str) -> None:
    """Refuse, before the lock creates the run folder, a run whose libraries cannot be imported.

    :func:`agents.extras.require`: one line naming the missing or broken package and its
    extra (``simplecar train`` has already imported them; a caller of :func:`train` may not).
    """
    require(("torch", "stable_baselines3", *(("sb3_contrib",) if algo == "tqc" else ())))


# ---------------------------------------------------------------------------------------
# The command line.


# Every setting of the nested sections is a flag of its own, e.g. --ppo.learning-rate (and
# --set KEY=VALUE sets any field); TrainConfig's own flags are its option() fields.
_SECTIONS = {"ppo": PPOConfig, "sac": SACConfig, "her": HerConfig, "policy": PolicyConfig}


def _flag(key: str) -> str:
    """The flag of TrainConfig's setting ``key``, a section's dotted one (``ppo.gamma``) too."""
    section, _, name = key.rpartition(".")
    spec = {f.name: s for f, s in declared(_SECTIONS[section] if section else TrainConfig)}
    return flag_name(name, spec[name], f"{section}." if section else "")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config",
        metavar="NAME|YAML",
        help="a TrainConfig YAML, or a shipped config's name: ppo_arrive, sac_her ... "
        "(simplecar configs lists them; default: the built-in tuned config)",
    )
    add_options(parser, TrainConfig)
    parser.add_argument(
        "--her",
        action="store_true",
        default=None,
        help="SAC/TQC with Hindsight Experience Replay (her.enabled) on a goal task",
    )
    parser.add_argument(
        "--run-dir", type=Path, help="run folder to create (default: runs/<time>-seed<N>)"
    )
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="RUN_DIR",
        help="continue RUN_DIR from its newest checkpoint (only "
        + ", ".join(map(_flag, RESUME_MAY_CHANGE))
        + " may change)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="overrides",
        help="override any config field, e.g. --set ppo.learning_rate=1.0e-4 (VALUE is YAML)",
    )
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help="with --resume: also load checkpoints in the old pickled format, which run code "
        "when loaded (only for runs you made yourself)",
    )
    about = {f.name: spec.help for f, spec in declared(TrainConfig)}
    for name, cls in _SECTIONS.items():
        group = parser.add_argument_group(f"{name}.* flags", about[name])
        add_options(group, cls, prefix=f"{name}.")


def _section_flags(args: argparse.Namespace) -> dict[str, Any]:
    """The nested sections' flags given, as dotted keys (``"ppo.learning_rate"``)."""
    updates: dict[str, Any] = {}
    for name, cls in _SECTIONS.items():
        updates.update(given(args, cls, prefix=f"{name}."))
    return updates


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    updates = parse_sets(args.overrides)
    updates.update(given(args, TrainConfig))
    updates.update(_section_flags(args))
    if getattr(args, "her", None):
        updates["her.enabled"] = True
    return updates


def _read_commands(run_dir: Path) -> str:
    """The run's ``command.txt`` so far, read without following a link planted there."""
    path = run_dir / COMMAND_FILE
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        return ""
    except OSError as exc:  # ELOOP: a link
        raise ValueError(f"{path} is not a plain file ({exc.strerror}); remove it") from None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise ValueError(f"{path} is not a plain file; remove it")
        text = fh.read(MAX_COMMANDS_BYTES + 1)
    if len(text) > MAX_COMMANDS_BYTES:
        raise ValueError(f"{path} is over {MAX_COMMANDS_BYTES:,} bytes; not this run's record")
    return text.decode("utf-8", errors="replace")


def prepare(args: argparse.Namespace) -> tuple[TrainConfig, Path, bool]:
    """(config, run folder, resume?) from parsed flags; every error before anything is written."""
    updates = _overrides(args)
    if args.resume is not None:
        # Every flag that changes the run is refused: TrainConfig's own but what a resume
        # may change (RESUME_MAY_CHANGE), the hand-written ones and the sections'.
        own = [k for k in given(args, TrainConfig) if k not in RESUME_MAY_CHANGE]
        clash = [
            flag
            for flag, value in (
                ("--config", args.config),
                *((_flag(key), True) for key in own),
                ("--her", args.her),
                ("--run-dir", args.run_dir),
                ("--set", args.overrides or None),
            )
            if value is not None
        ] + [_flag(key) for key in _section_flags(args)]
        if clash:
            raise ValueError(f"--resume continues a run as configured; drop {', '.join(clash)}")
        run_dir = args.resume
        if not (run_dir / CONFIG_FILE).is_file():
            raise FileNotFoundError(f"not a run folder (no {CONFIG_FILE}): {run_dir}")
        cfg = load_run_config(run_dir).override(updates)
        # Refuses early what cannot go on; train() plans again under the lock, where it counts.
        plan_resume(run_dir, cfg, trust_pickle=args.trust_pickle)
        return cfg, run_dir, True
    # --config: a file, or a shipped train config by name (agents.configs.resolve)
    base = (
        TrainConfig.from_yaml(resolve(args.config, "train"))
        if args.config is not None
        else TrainConfig()
    )
    cfg = base.override(updates).resolved()
    run_dir = args.run_dir if args.run_dir is not None else default_run_dir(cfg.seed)
    check_fresh(run_dir)
    return cfg, run_dir, False


def run(args: argparse.Namespace) -> int:
    cfg, run_dir, resume = prepare(args)
    verb = "resuming" if resume else "training"

    def announce() -> None:  # under the run's lock: a refused run never says it starts
        print(
            f"simplecar train: {verb} {run_dir} to {cfg.total_timesteps:,} timesteps "
            f"({cfg.algo.upper()}{' + HER' if cfg.her.enabled else ''}, {cfg.task}, "
            f"{cfg.n_envs} envs, seed {cfg.seed})",
            flush=True,
        )

    try:
        result = train(
            cfg,
            run_dir,
            resume=resume,
            command=getattr(args, "command_line", None) or shlex.join(sys.argv),
            trust_pickle=args.trust_pickle,
            announce=announce,
        )
    except KeyboardInterrupt:
        print(
            f"\ninterrupted; continue with: simplecar train --resume {shlex.quote(str(run_dir))}",
            file=sys.stderr,
        )
        return 130
    print(
        f"done: {result.num_timesteps:,} timesteps ({result.fps:,.0f}/s over "
        f"{result.wall_time:.0f} s); last eval: success {100 * result.eval_success_rate:.1f} %, "
        f"time to goal {result.eval_mean_time_to_goal:.3f} s; model: {run_dir / MODEL_FILE}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    from agents.cli import main

    raise SystemExit(main(["train", *sys.argv[1:]]))
