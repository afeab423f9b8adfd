"""The HER ablation on SimpleCarGoal-v0, sparse reward: SAC + HER, SAC without HER, and PPO.

    python benchmarks/her_ablation.py --root runs/ablation [--figure docs/her_ablation.png]

Trains the three runs of 100k steps into ``ROOT/sac_her``, ``ROOT/sac`` and ``ROOT/ppo``
(a run already finished is kept, one that was stopped resumes) and plots each run's
evaluation success rate against its training steps, with 95 % Wilson intervals, on one
figure. Every evaluation is the same 200 seeded episodes (seeds 1,000,000 + k, disjoint from
the test seeds 0-999). The three configs:

- SAC + HER: ``configs/sac_her.yaml`` (the shipped model's);
- SAC: the same with ``her.enabled: false``;
- PPO: ``configs/ppo.yaml`` on SimpleCarGoal-v0 (``policy.mirror: false``, the goal features
  of :class:`~agents.sb3.networks.GoalFeatures`), 100k steps and an evaluation every 5k.

On this 2-core machine the SAC runs take about 8 minutes each, two at once (run them with
``--only``; 38 minutes each before ``sac_her`` batched 32 cars), PPO about one. One training
seed each: ``simplecar sweep`` (issue 13) is the tool for several.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from agents.atomic import write_text
from agents.layouts import EVALUATIONS_FILE, MODEL_FILE
from agents.sb3.config import TrainConfig, sac_her_config
from agents.sb3.train import train

STEPS = 100_000
EVAL_FREQ = 5_000
RUNS = {
    "sac_her": ("SAC + HER", "#1f77b4"),
    "sac": ("SAC, no HER", "#ff7f0e"),
    "ppo": ("PPO", "#d62728"),
}


def config(name: str) -> TrainConfig:
    """The ablation's config of run ``name``."""
    if name == "sac_her":
        return sac_her_config()
    if name == "sac":
        return sac_her_config().override({"her.enabled": False})
    return TrainConfig().override(
        {"task": "SimpleCarGoal-v0", "policy.mirror": False, "total_timesteps": STEPS,
         "eval_freq": EVAL_FREQ, "n_eval_episodes": 200, "checkpoint_freq": 20_480}
    )  # fmt: skip


def wilson(k: np.ndarray, n: int, z: float = 1.959964) -> tuple[np.ndarray, np.ndarray]:
    """The Wilson score interval of k successes in n trials."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def curves(root: Path) -> dict[str, dict[str, list[float]]]:
    """Each finished run's (steps, success, interval) from its ``evaluations.npz``."""
    out = {}
    for name in RUNS:
        path = root / name / EVALUATIONS_FILE
        if not path.is_file():
            continue
        with np.load(path) as data:
            steps = data["timesteps"].astype(int)
            successes = data["successes"].astype(bool)
        k, n = successes.sum(axis=1), successes.shape[1]
        lo, hi = wilson(k, n)
        out[name] = {"steps": steps.tolist(), "success": (k / n).tolist(),
                     "low": lo.tolist(), "high": hi.tolist(), "episodes": int(n)}  # fmt: skip
    return out


def plot(data: dict[str, dict[str, list[float]]], figure: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    for name, curve in data.items():
        label, color = RUNS[name]
        steps = np.asarray(curve["steps"]) / 1000
        ax.plot(steps, 100 * np.asarray(curve["success"]), color=color, label=label, lw=2)
        ax.fill_between(steps, 100 * np.asarray(curve["low"]), 100 * np.asarray(curve["high"]),
                        color=color, alpha=0.18, lw=0)  # fmt: skip
    ax.set(xlabel="training steps [thousands]", ylabel="success on 200 evaluation goals [%]",
           ylim=(-2, 102), xlim=(0, STEPS / 1000),
           title="SimpleCarGoal-v0, sparse reward: what HER buys")  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(loc="center right")
    fig.tight_layout()
    figure.parent.mkdir(parents=True, exist_ok=True)
    tmp = figure.with_name(f".{figure.name}.tmp.png")
    fig.savefig(tmp)
    tmp.replace(figure)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, required=True, help="folder of the three runs")
    parser.add_argument("--figure", type=Path, default=Path("docs/her_ablation.png"))
    parser.add_argument("--only", choices=list(RUNS), action="append", help="train only these")
    parser.add_argument("--plot-only", action="store_true", help="train nothing, plot what is")
    args = parser.parse_args(argv)
    if not args.plot_only:
        for name in args.only or list(RUNS):
            run = args.root / name
            if (run / MODEL_FILE).is_file():
                continue
            resume = (run / "config.yaml").is_file()
            print(f"{'resuming' if resume else 'training'} {run}", flush=True)
            train(config(name).override({"progress_bar": False}), run, resume=resume)
    data = curves(args.root)
    if not data:
        print(f"no finished evaluations under {args.root}", file=sys.stderr)
        return 1
    plot(data, args.figure)
    write_text(args.figure.with_suffix(".json"), json.dumps(data, indent=1) + "\n")
    for name, curve in data.items():
        pairs = zip(curve["steps"], curve["success"], strict=True)
        first = next((s for s, r in pairs if r >= 0.95), None)
        print(f"{RUNS[name][0]:>12}: final {100 * curve['success'][-1]:5.1f} %, "
              f"first >= 95 % at {first if first is not None else '-'} steps")  # fmt: skip
    print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
