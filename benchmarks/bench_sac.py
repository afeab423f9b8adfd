"""Benchmark (not a test): SAC / TQC + HER training speed, simplecar train beside plain SB3.

    python benchmarks/bench_sac.py [--config sac_her] [--timesteps 100000] [--rounds 3]
        [--plain-timesteps N] [--same-settings]

Each round runs, alternately in fresh processes so neither warms the other's caches:

- **simplecar**: ``simplecar train --config CONFIG`` (the shipped ``sac_her`` by default: 32
  cars, 3 gradient steps of 512 transitions after each of their steps, HER), as a user runs it,
  start-up included, with its evaluations (before training and at the end) cut to 4 episodes;
- **plain SB3**: ``SAC("MultiInputPolicy", gym.make(task), replay_buffer_class=HerReplayBuffer)``
  (sb3-contrib's ``TQC`` for a TQC config) with the config's network, features extractor and
  hyperparameters but SB3's own one-car schedule: one env, one gradient step of 256 per env
  step (``train_freq=1, gradient_steps=1, batch_size=256``, ``learning_starts=1000``), which
  is how SB3's documentation and this project's tutorials write it and what ``sac_her`` was
  before 0.6.0. ``learn(TIMESTEPS)`` in-process, start-up (imports, env, model) included.
  ``--same-settings`` gives plain SB3 the config's schedule too (its ``n_envs`` cars as a
  ``DummyVecEnv`` of ``gym.make`` envs): what is left is the vector env's share.

Each side's rate is its steps over its whole wall time. By default simplecar runs the shipped
100k steps (what a user waits for, its 12,800 random steps before the first update included)
and plain SB3 5,000 (100k would take half an hour a round). Its 1,000 random steps without
an update are then a fifth of the run, not a hundredth: they flatter the anchor by more than
its start-up, a few seconds, costs it, so the ratio is an underestimate.

It prints each run's env steps per second and the ratio simplecar / plain SB3 of each round:
the anchor is measured in the same run, so the ratio (not the steps/s, which depend on the
machine) is what to compare between versions. Numbers depend on the machine and its load; run
it on an idle one and say which.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PLAIN = """
import sys, time
t0 = time.perf_counter()
import gymnasium as gym
import torch
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.vec_env import DummyVecEnv

import simplecar_env  # noqa: F401
from agents.configs import resolve
from agents.sb3.algorithms import off_policy_kwargs
from agents.sb3.config import TrainConfig

torch.set_num_threads(1)
cfg = TrainConfig.from_yaml(resolve(sys.argv[1], "train"))
if sys.argv[3] == "sb3":  # SB3's one-car schedule
    cfg = cfg.override({"n_envs": 1, "sac.train_freq": 1, "sac.gradient_steps": 1,
                        "sac.batch_size": 256, "sac.learning_starts": 1000})
kwargs = off_policy_kwargs(cfg)  # the same network, extractor, buffer and hyperparameters
assert kwargs["replay_buffer_class"] is HerReplayBuffer
if cfg.algo == "tqc":
    from sb3_contrib import TQC as Algorithm
else:
    Algorithm = SAC
def make():  # the config's env, as simplecar train makes it
    return gym.make(cfg.task, config=cfg.env_config())
env = make() if cfg.n_envs == 1 else DummyVecEnv([make] * cfg.n_envs)
model = Algorithm(env=env, seed=cfg.seed, **kwargs)
model.learn(int(sys.argv[2]))
print(time.perf_counter() - t0)
"""


def run_simplecar(config: str, timesteps: int, folder: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "agents.cli", "train", "--config", config,
         "--total-timesteps", str(timesteps), "--eval-freq", str(10 * timesteps),
         "--n-eval-episodes", "4",  # before training and at the end: as small as allowed
         "--checkpoint-freq", str(10 * timesteps), "--torch-threads", "1",
         "--no-progress-bar", "--run-dir", str(folder)],
        check=True, capture_output=True, text=True, cwd=folder.parent,
    )  # fmt: skip
    return time.perf_counter() - t0


def run_plain(config: str, timesteps: int, schedule: str) -> float:
    done = subprocess.run(
        [sys.executable, "-c", PLAIN, config, str(timesteps), schedule],
        check=True, capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="sac_her", help="a train config: name or path")
    parser.add_argument(
        "--timesteps", type=int, default=100_000, help="env steps of simplecar's runs"
    )
    parser.add_argument(
        "--plain-timesteps",
        type=int,
        default=None,
        help="env steps of plain SB3's runs (default: 5,000 with its one-car schedule, whose "
        "rate is steady from its 1,000th step on; --timesteps with --same-settings)",
    )
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    parser.add_argument(
        "--same-settings",
        action="store_true",
        help="plain SB3 with the config's own cars and gradient-step schedule too",
    )
    args = parser.parse_args()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    anchor = "the same settings" if args.same_settings else "its one-car schedule"
    plain_steps = args.plain_timesteps
    if plain_steps is None:
        plain_steps = args.timesteps if args.same_settings else 5000
    from agents.configs import resolve
    from agents.sb3.config import TrainConfig

    starts = TrainConfig.from_yaml(resolve(args.config, "train")).sac.learning_starts
    if args.timesteps <= starts:
        parser.error(
            f"--timesteps must exceed {args.config}'s sac.learning_starts ({starts}), got "
            f"{args.timesteps}: before that simplecar makes no update to compare"
        )
    if plain_steps < 1:
        parser.error(f"--plain-timesteps must be >= 1, got {plain_steps}")
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"python {platform.python_version()}; {args.config}, {args.timesteps} steps; "
          f"plain SB3 with {anchor}, {plain_steps} steps")  # fmt: skip
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            ours = run_simplecar(args.config, args.timesteps, Path(tmp) / f"run{k}")
            plain = run_plain(args.config, plain_steps, "same" if args.same_settings else "sb3")
            ratio = (args.timesteps / ours) / (plain_steps / plain)  # steps/s over steps/s
            ratios.append(ratio)
            print(f"round {k + 1}: simplecar {args.timesteps / ours:7.1f} steps/s "
                  f"({ours:.1f} s), plain SB3 {plain_steps / plain:7.1f} steps/s "
                  f"({plain:.1f} s): {ratio:.2f}x")  # fmt: skip
    print(f"simplecar / plain SB3 steps/s: median {statistics.median(ratios):.2f}x, "
          f"range {min(ratios):.2f}-{max(ratios):.2f}x over {len(ratios)} rounds")  # fmt: skip


if __name__ == "__main__":
    main()
