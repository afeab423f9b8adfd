"""Wall time of ``simplecar compare`` with its defaults, per stage.

    python benchmarks/bench_compare.py [--episodes 1000] [--policy SPEC ...] [--out DIR]

Runs the comparison in-process exactly as ``simplecar compare`` does (same CompareConfig
defaults: 1,000 episodes x the four law presets + the shipped PPO model, plots and GIF) and
prints the seconds spent importing and in each stage. Target (2-core CPU): under 60 s in all.
The output goes to a temporary folder unless ``--out`` is given.
"""

from __future__ import annotations

import time

T0 = time.perf_counter()

import argparse  # noqa: E402
import os  # noqa: E402
import tempfile  # noqa: E402

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

TARGET_S = 60.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=None, help="default: CompareConfig's")
    parser.add_argument("--policy", action="append", default=None, metavar="SPEC")
    parser.add_argument("--out", default=None, help="output folder (default: a temp folder)")
    parser.add_argument(
        "--overwrite", action="store_true", help="replace an earlier run's files in --out"
    )
    args = parser.parse_args()

    from dataclasses import replace

    # torch and SB3 are part of what a user's first run pays for: import them up front so
    # the "imports" line holds them, not the "load" stage.
    import stable_baselines3  # noqa: F401

    from agents.evaluation.compare import CompareConfig, compare

    imported = time.perf_counter() - T0
    with tempfile.TemporaryDirectory() as tmp:
        config = CompareConfig(out=args.out or tmp, overwrite=args.overwrite)
        if args.episodes is not None:
            config = replace(config, episodes=args.episodes)
        if args.policy:
            config = replace(config, policies=tuple(args.policy))
        result = compare(config, echo=None, show_table=False)
    stages = {"imports": imported, **result.timings}
    total = imported + result.timings["total"]
    stages.pop("total")
    policies = ", ".join(pr.label for pr in result.runs)
    print(
        f"simplecar compare: {config.episodes} episodes x {len(result.runs)} policies ({policies})"
    )
    for note in result.notes:
        print(f"  {note}")
    for stage, seconds in stages.items():
        print(f"  {stage:<11} {seconds:7.2f} s")
    verdict = "ok" if total < TARGET_S else "OVER TARGET"
    print(f"  {'total':<11} {total:7.2f} s   (target < {TARGET_S:.0f} s: {verdict})")
    return 0 if total < TARGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
