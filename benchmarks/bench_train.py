"""Benchmark (not a test): how fast ``simplecar train`` learns, and how fast PPO runs.

    python benchmarks/bench_train.py [--config configs/ppo.yaml] [--seed 0]

1. Time to 95 %: trains ``--config`` (its own learning-rate schedule and everything) and stops
   when the 200-episode evaluation first reaches ``--target`` success, evaluating every
   ``--eval-freq`` timesteps; reports the env steps and the wall time (evaluations included).
2. Throughput: PPO training frames/s (rollouts and updates, no evaluation), acting
   frames/s (the policy's predict + env step, as in a rollout) with the config's
   hyperparameters and policy on :class:`~agents.sb3.vec_env.SimpleCarVecEnv` (the native
   vector env) and on SB3's ``DummyVecEnv`` of single ``SimpleCar-v0`` envs, both wrapped as
   training wraps them; plus bare env steps/s of each with random actions.

Numbers depend on the machine; run it on an idle one and say which.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import simplecar_env  # noqa: F401  (registers SimpleCar-v0)
from agents.sb3.algorithms import ppo_kwargs
from agents.sb3.config import TrainConfig
from agents.sb3.train import train
from agents.sb3.vec_env import SimpleCarVecEnv

ROOT = Path(__file__).resolve().parents[1]


class StopAtSuccess(BaseCallback):
    """After each evaluation: record when success first reaches ``target``, then stop."""

    def __init__(self, target: float) -> None:
        super().__init__()
        self.target = target
        self.t0 = time.perf_counter()
        self.reached: tuple[int, float, float] | None = None  # timesteps, wall [s], success

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        rate = self.parent.last_success_rate  # type: ignore[union-attr]
        if rate >= self.target:
            self.reached = (self.num_timesteps, time.perf_counter() - self.t0, rate)
            return False
        return True


def time_to_success(cfg: TrainConfig, target: float) -> tuple[int, float, float] | None:
    stop = StopAtSuccess(target)
    with tempfile.TemporaryDirectory() as tmp:
        train(cfg, Path(tmp) / "run", callback_after_eval=stop)
    return stop.reached


def _dummy_vec_env(n: int) -> DummyVecEnv:
    return DummyVecEnv([lambda: gym.make("SimpleCar-v0") for _ in range(n)])


def ppo_fps(cfg: TrainConfig, make_venv, steps: int) -> tuple[float, float]:
    """(PPO training frames/s, acting frames/s: the trained policy's predict + env step)."""
    torch.set_num_threads(cfg.torch_threads)
    venv = VecMonitor(make_venv(cfg.n_envs))
    if cfg.normalize:
        venv = VecNormalize(venv, clip_obs=cfg.clip_obs, gamma=cfg.ppo.gamma)
    venv.seed(cfg.seed)
    model = PPO(env=venv, device=cfg.device, seed=cfg.seed, **ppo_kwargs(cfg))
    t0 = time.perf_counter()
    model.learn(steps)
    train_fps = model.num_timesteps / (time.perf_counter() - t0)
    obs = venv.reset()
    t0 = time.perf_counter()
    for _ in range(steps // (4 * cfg.n_envs)):
        action, _ = model.predict(obs, deterministic=False)
        obs, *_ = venv.step(action)
    act_fps = steps // (4 * cfg.n_envs) * cfg.n_envs / (time.perf_counter() - t0)
    venv.close()
    return train_fps, act_fps


def env_fps(make_venv, n: int, steps: int) -> float:
    venv = make_venv(n)
    venv.seed(0)
    venv.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (64, n, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for k in range(steps // n):
        venv.step(actions[k % 64])
    return (steps // n) * n / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "ppo.yaml")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--target", type=float, default=0.95)
    parser.add_argument("--eval-freq", type=int, default=8192, help="[timesteps]")
    parser.add_argument("--fps-steps", type=int, default=16 * 4096, help="PPO steps per env kind")
    parser.add_argument("--skip-success", action="store_true", help="throughput only")
    args = parser.parse_args()

    cfg = TrainConfig.from_yaml(args.config).override(
        {"seed": args.seed, "eval_freq": args.eval_freq, "progress_bar": False}
    )
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"torch {torch.__version__} ({cfg.torch_threads} thread), config {args.config.name}, "
        f"n_envs {cfg.n_envs}, seed {cfg.seed}\n"
    )
    if not args.skip_success:
        reached = time_to_success(cfg, args.target)
        if reached is None:
            print(f"eval success never reached {100 * args.target:.0f} %")
        else:
            steps, wall, rate = reached
            print(
                f"eval success first >= {100 * args.target:.0f} %: {steps:,} env steps, "
                f"{wall:.1f} s wall ({100 * rate:.1f} %, {cfg.n_eval_episodes} episodes)\n"
            )

    rows = []
    for name, make in (
        ("SimpleCarVecEnv (native)", lambda n: SimpleCarVecEnv(n)),
        ("DummyVecEnv of single envs", _dummy_vec_env),
    ):
        ppo, act = ppo_fps(cfg, make, args.fps_steps)
        bare = env_fps(make, cfg.n_envs, 200_000)
        rows.append((name, ppo, act, bare))
    print(f"| {cfg.n_envs} envs | PPO training frames/s | acting frames/s | env steps/s |")
    print("|---|---:|---:|---:|")
    for name, ppo, act, bare in rows:
        print(f"| {name} | {ppo:,.0f} | {act:,.0f} | {bare:,.0f} |")
    ratios = ", ".join(
        f"{what} × {rows[0][k] / rows[1][k]:.2f}"
        for what, k in (("training", 1), ("acting", 2), ("env", 3))
    )
    print(f"\nnative / Dummy: {ratios}")
    print("(acting = policy predict + env step; env = random actions, no policy)")


if __name__ == "__main__":
    main()
