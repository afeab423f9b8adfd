"""Environment throughput, side by side with Gymnasium's own envs, as ratios from one run.

    python benchmarks/bench_env.py [--quick]

Every figure is the best of ``--repeats`` timed runs of the same harness (random actions drawn
up front, resets included), so the ratios compare like with like on whatever machine runs it.
Targets (2-core CPU): single env >= 1.0x MountainCarContinuous-v0; vector env >= 1.0x
CartPole's vector env at N = 4096 and within 2x of the bare dynamics; render >= 2x CartPole-v1;
each task of the suite's vector env >= 0.5x SimpleCar-v0's at N = 4096 (random actions, resets
included).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import simplecar_env  # noqa: E402, F401
from simplecar_env.dynamics import CarParams, step  # noqa: E402
from simplecar_env.tasks import ENV_ID, TASKS  # noqa: E402


def best_rates(runs: list[Callable[[], int]], repeats: int) -> list[float]:
    """Best (items / s) of each ``run`` over ``repeats`` rounds, the runs interleaved.

    Interleaving (A, B, A, B, ...) exposes both sides of a ratio to the same background
    load; each run returns how many items (steps, frames) it did.
    """
    best = [0.0] * len(runs)
    for _ in range(repeats):
        for k, run in enumerate(runs):
            t0 = time.perf_counter()
            items = run()
            best[k] = max(best[k], items / (time.perf_counter() - t0))
    return best


def single_env(env_id: str, steps: int) -> Callable[[], int]:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    for a in actions[:100]:  # warm up (compiles kernels, passes the env checker)
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()

    def run() -> int:
        env.reset(seed=0)
        for a in actions:
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        return steps

    return run


def vector_env(env_id: str, n: int, steps: int, mode: str) -> Callable[[], int]:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode=mode)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(min(steps, 64))]
    env.step(actions[0])

    def run() -> int:
        for i in range(steps):
            env.step(actions[i % len(actions)])
        return steps * n

    return run


def bare_dynamics(n: int, steps: int) -> Callable[[], int]:
    params = CarParams()
    rng = np.random.default_rng(0)
    state = np.zeros((n, 5))
    action = rng.uniform(-1, 1, (n, 2)) * [params.max_force, params.max_torque]
    step(state, action, params)

    def run() -> int:
        s = state
        for _ in range(steps):
            s = step(s, action, params)
        return steps * n

    return run


def render_fps(env_id: str, frames: int) -> Callable[[], int]:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(frames)]
    env.render()

    def run() -> int:
        env.reset(seed=0)
        for a in actions:
            _, _, te, tr, _ = env.step(a)
            env.render()
            if te or tr:
                env.reset()
        return frames

    return run


def sb3_vec_envs(n: int, steps: int) -> list[Callable[[], int]]:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.sb3.vec_env import SimpleCarVecEnv

    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (64, n, 2)).astype(np.float32)
    runs = []
    for venv in (
        SimpleCarVecEnv(n),
        DummyVecEnv([lambda: gym.make("SimpleCar-v0") for _ in range(n)]),
    ):
        venv.seed(0)
        venv.reset()

        def run(venv=venv) -> int:
            for i in range(steps):
                venv.step(actions[i % 64])
            return steps * n

        runs.append(run)
    return runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps, for a smoke run")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per figure; best kept")
    args = parser.parse_args()
    k = 10 if args.quick else 1
    r = args.repeats

    def row(name: str, ours: float, anchor_name: str, anchor: float) -> None:
        print(
            f"{name:<38} {ours:>14,.0f}/s   {anchor_name:<34} {anchor:>14,.0f}/s"
            f"   {ours / anchor:6.2f}x",
            flush=True,
        )

    print(f"{'ours':<38} {'rate':>16}   {'anchor':<34} {'rate':>16}   ratio")

    def compare(
        name: str, ours: Callable[[], int], anchor_name: str, anchor: Callable[[], int]
    ) -> None:
        a, b = best_rates([ours, anchor], r)
        row(name, a, anchor_name, b)

    n_single = 60_000 // k
    compare(
        "SimpleCar-v0 gym.make step",
        single_env("SimpleCar-v0", n_single),
        "MountainCarContinuous-v0",
        single_env("MountainCarContinuous-v0", n_single),
    )
    compare(
        "SimpleCar-v0 gym.make step",
        single_env("SimpleCar-v0", n_single),
        "Pendulum-v1",
        single_env("Pendulum-v1", n_single),
    )
    for n in (256, 4096, 65536):
        steps = max(4, (2_000_000 // n) // k)
        ours = vector_env("SimpleCar-v0", n, steps, "vector_entry_point")
        compare(
            f"SimpleCar vector env N={n}",
            ours,
            f"CartPole-v1 vector env N={n}",
            vector_env("CartPole-v1", n, steps, "vector_entry_point"),
        )
        if n == 4096:
            compare(
                "SimpleCar vector env N=4096",
                ours,
                "bare dynamics.step N=4096",
                bare_dynamics(n, steps),
            )
    # The task suite: each other Box task's vector env at N = 4096 (rays included), as the
    # registry lists them, target >= 0.5x SimpleCar-v0's.
    steps = max(4, (2_000_000 // 4096) // k)
    for task in (env_id for env_id in TASKS if env_id != ENV_ID):
        compare(
            f"{task.removeprefix('SimpleCar')} vector env N=4096",
            vector_env(task, 4096, steps, "vector_entry_point"),
            f"{ENV_ID} vector env N=4096",
            vector_env(ENV_ID, 4096, steps, "vector_entry_point"),
        )
    compare(
        "SimpleCar vector env N=16",
        vector_env("SimpleCar-v0", 16, 4000 // k, "vector_entry_point"),
        "SimpleCar sync N=16",
        vector_env("SimpleCar-v0", 16, 4000 // k, "sync"),
    )
    frames = 1500 // k
    compare(
        "SimpleCar-v0 rgb_array frames",
        render_fps("SimpleCar-v0", frames),
        "CartPole-v1 rgb_array frames",
        render_fps("CartPole-v1", frames),
    )
    ours_sb3, dummy = sb3_vec_envs(16, 4000 // k)
    compare("SB3 SimpleCarVecEnv N=16", ours_sb3, "SB3 DummyVecEnv N=16", dummy)


if __name__ == "__main__":
    main()
