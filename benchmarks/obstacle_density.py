"""Success and time against obstacle density on SimpleCarObstacles-v0: law, PPO, planner.

    python benchmarks/obstacle_density.py [--episodes 500] [--seed 0] [--policy SPEC ...]
        [--no-planner] [--figure docs/obstacle_density.png]

The tuned law, the shipped PPO and the planner (``mpc``, privileged) drive the same seeded
episodes (seeds SEED …) at each ``num_obstacles``; everything else is the task's default.
``--policy`` adds any other policy spec (a model of ``simplecar train``, say, trained over
densities). Prints a Markdown table; ``--figure`` also draws success and mean time to goal
against density.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

from agents.evaluate import evaluate  # noqa: E402
from agents.evaluation.specs import inference_threads, parse_policy_spec  # noqa: E402
from agents.suite import make_controller  # noqa: E402
from simplecar_env.obstacles import ObstaclesConfig  # noqa: E402

TASK = "SimpleCarObstacles-v0"
DENSITIES = (0, 4, 8, 12, 16, 24, 32)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0, help="the first episode's seed")
    parser.add_argument("--policy", action="append", default=[], help="another spec, repeatable")
    parser.add_argument("--no-planner", action="store_true", help="leave the planner out")
    parser.add_argument("--figure", default=None, help="also write this PNG")
    args = parser.parse_args()
    policies = {"law (tuned)": make_controller("tuned", TASK)}
    spec = parse_policy_spec("ppo", TASK)
    if spec.exists():
        policies["PPO (shipped)"] = spec.load()
    for text in args.policy:
        extra = parse_policy_spec(text, TASK)
        policies[extra.label] = extra.load()
    if not args.no_planner:
        policies["MPC (privileged)"] = parse_policy_spec("mpc", TASK).load()
    rows: dict[str, list[tuple[float, float, float]]] = {name: [] for name in policies}
    print("| obstacles | " + " | ".join(f"{n}: success, time [s]" for n in policies) + " |")
    print("| --: |" + " --: |" * len(policies))
    for m in DENSITIES:
        cfg = ObstaclesConfig(num_obstacles=m)
        cells = []
        for name, policy in policies.items():
            with inference_threads(1):
                r = evaluate(policy, args.episodes, seed=args.seed, config=cfg, task=TASK)
            crashed = float(r.collision.mean()) if r.collision is not None else 0.0
            rows[name].append((r.success_rate, r.mean_time_to_goal, crashed))
            cells.append(f"{100 * r.success_rate:.1f} %, {r.mean_time_to_goal:.2f}")
        print(f"| {m} | " + " | ".join(cells) + " |", flush=True)
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from agents.plotting import save_figure

        fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.8), layout="constrained")
        for name, values in rows.items():
            left.plot(DENSITIES, [100 * v[0] for v in values], marker="o", label=name)
            right.plot(DENSITIES, [v[1] for v in values], marker="o", label=name)
        left.set(xlabel="obstacles", ylabel="success [%]", title="success")
        right.set(xlabel="obstacles", ylabel="mean time to goal [s]", title="time (successes)")
        left.axvline(8, color="0.7", lw=0.8, ls=":")
        right.axvline(8, color="0.7", lw=0.8, ls=":")
        left.legend(frameon=False)
        fig.suptitle(
            f"SimpleCarObstacles-v0, {args.episodes} episodes per point from seed {args.seed} "
            "(default: 8)"
        )
        save_figure(fig, Path(args.figure))


if __name__ == "__main__":
    main()
