"""Benchmark (not a test): SAC + HER training speed, ``simplecar train`` beside plain SB3.

    python benchmarks/bench_sac.py [--config sac_her] [--timesteps 4000] [--rounds 2]

Each round runs, alternately in fresh processes so neither warms the other's caches:

- **simplecar**: ``simplecar train --config CONFIG`` (the shipped config by default: one car,
  one gradient step per env step, HER), as a user runs it, start-up included, with its one
  evaluation (at the end) cut to 4 episodes;
- **plain SB3**: ``SAC("MultiInputPolicy", gym.make(task), replay_buffer_class=HerReplayBuffer)``
  with the same hyperparameters, network and features extractor, ``learn(TIMESTEPS)``
  in-process, start-up (imports, env, model) included.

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

import simplecar_env  # noqa: F401
from agents.configs import resolve
from agents.sb3.algorithms import off_policy_kwargs
from agents.sb3.config import TrainConfig

torch.set_num_threads(1)
cfg = TrainConfig.from_yaml(resolve(sys.argv[1], "train"))
kwargs = off_policy_kwargs(cfg)  # the same network, extractor, buffer and hyperparameters
assert kwargs["replay_buffer_class"] is HerReplayBuffer
model = SAC(env=gym.make(cfg.task), seed=cfg.seed, **kwargs)
model.learn(int(sys.argv[2]))
print(time.perf_counter() - t0)
"""


def run_simplecar(config: str, timesteps: int, folder: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "agents.cli", "train", "--config", config,
         "--total-timesteps", str(timesteps), "--eval-freq", str(10 * timesteps),
         "--n-eval-episodes", "4",  # the one evaluation at the end: as small as allowed
         "--checkpoint-freq", str(10 * timesteps), "--torch-threads", "1",
         "--no-progress-bar", "--run-dir", str(folder)],
        check=True, capture_output=True, text=True, cwd=folder.parent,
    )  # fmt: skip
    return time.perf_counter() - t0


def run_plain(config: str, timesteps: int) -> float:
    done = subprocess.run(
        [sys.executable, "-c", PLAIN, config, str(timesteps)],
        check=True, capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="sac_her", help="a train config: name or path")
    parser.add_argument("--timesteps", type=int, default=4000, help="env steps per run")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved rounds")
    args = parser.parse_args()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"python {platform.python_version()}; {args.config}, {args.timesteps} steps")  # fmt: skip
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            ours = run_simplecar(args.config, args.timesteps, Path(tmp) / f"run{k}")
            plain = run_plain(args.config, args.timesteps)
            ratio = plain / ours  # steps/s ours over steps/s plain
            ratios.append(ratio)
            print(f"round {k + 1}: simplecar {args.timesteps / ours:7.1f} steps/s "
                  f"({ours:.1f} s), plain SB3 {args.timesteps / plain:7.1f} steps/s "
                  f"({plain:.1f} s): {ratio:.2f}x")  # fmt: skip
    print(f"simplecar / plain SB3 steps/s: median {statistics.median(ratios):.2f}x, "
          f"range {min(ratios):.2f}-{max(ratios):.2f}x over {len(ratios)} rounds")  # fmt: skip


if __name__ == "__main__":
    main()
