"""Benchmark (not a test): what the planner (``mpc``) costs per decision, beside the law.

    python benchmarks/bench_planner.py [--episodes 200] [--seed 0] [--task ID ...]

For each Box task it drives the same seeded episodes with the task's tuned law and with the
planner (``mpc``, the task's own preset), through :func:`agents.evaluate.evaluate` as
``simplecar compare`` does, and prints per policy: success, mean time to goal, the wall time,
and the **cost per decision**: wall time per car per step it planned (the evaluator plans
only for cars still in their episode), and the car steps simulated per decision
(samples · horizon · iterations). The law's row is the anchor measured in the same run: the
ratio planner / law per decision is what to compare between machines. Run it on an idle
machine and say which.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numba  # noqa: E402

from agents.evaluate import evaluate  # noqa: E402
from agents.evaluation.specs import parse_policy_spec  # noqa: E402
from simplecar_env.tasks import TASK_IDS  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0, help="the first episode's seed")
    parser.add_argument("--task", action="append", default=None, help="repeatable")
    args = parser.parse_args()
    print(f"{platform.node()}: {os.cpu_count()} cores, numba threads {numba.get_num_threads()}")
    print(
        "| task | policy | success | time [s] | wall [s] | µs per car-decision "
        "| car steps per decision | planner / law per decision |"
    )
    print("| --- | --- | --: | --: | --: | --: | --: | --: |")
    for task in args.task or TASK_IDS:
        per_decision = {}
        for text in ("controller:tuned", "mpc"):
            spec = parse_policy_spec(text, task)
            policy = spec.load()
            evaluate(policy, 2, seed=args.seed, task=task)  # compiled and warm
            clock = time.perf_counter()
            result = evaluate(policy, args.episodes, seed=args.seed, task=task)
            wall = time.perf_counter() - clock
            decisions = int(result.steps.sum())
            per_decision[text] = wall / decisions
            settings = getattr(getattr(policy, "base", policy), "settings", None)
            steps = f"{settings.rollouts:,}" if settings is not None else "–"
            ratio = per_decision[text] / per_decision["controller:tuned"]
            print(
                f"| {task} | {spec.spec} | {100 * result.success_rate:.1f} % | "
                f"{result.mean_time_to_goal:.2f} | {wall:.1f} | {1e6 * wall / decisions:.1f} | "
                f"{steps} | {ratio:.0f}× |",
                flush=True,
            )


if __name__ == "__main__":
    main()
