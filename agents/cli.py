"""``simplecar``: one console script, one subcommand per tool.

Each subcommand lives in its own module with ``add_arguments(parser)`` and ``run(args)``;
modules are imported only when their subcommand runs, so ``simplecar response`` never pays
for importing torch. ``python -m agents.<module>`` runs the same through :func:`main`.

A user error (a bad value, a missing or wrong file, an output that cannot be written) is one
line, ``simplecar COMMAND: error: …``, and exit status 2, like argparse's own; each command
checks its inputs and outputs before it starts the work, so that line comes at once.
"""

from __future__ import annotations

import argparse
import importlib
import re
import shlex
import sys
from collections.abc import Sequence

from agents.extras import missing_extra, require

# name -> (module, one-line help, the optional packages it cannot start without). Those are
# imported before the command runs (agents.extras.require), so a missing or broken extra is
# one line naming it; a policy's own needs (torch for ppo:) are checked where it is loaded.
SUBCOMMANDS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "response": (
        "agents.evaluation.response",
        "plot the control law's heading step response per preset",
        ("matplotlib",),
    ),
    "train": (
        "agents.sb3.train",
        "train PPO, SAC or TQC (+ HER) with stable-baselines3",
        ("torch", "stable_baselines3", "sb3_contrib", "matplotlib", "tqdm", "rich"),
    ),
    "compare": (  # its figures' needs depend on --plots/--gif: checked by compare itself
        "agents.evaluation.compare.cli",
        "compare the control law and PPO agents on the same episodes",
        (),
    ),
    "record": (
        "agents.evaluation.record",
        "render policy rollouts to MP4",
        ("pygame", "imageio_ffmpeg"),
    ),
    "benchmark": (
        "agents.evaluation.benchmark",
        "every task's tuned law and shipped PPO, one table",
        (),
    ),
    "tune": (
        "agents.experiments.tune",
        "tune the law or PPO with Optuna on a shared storage",
        ("optuna",),
    ),
    "sweep": (
        "agents.experiments.sweep",
        "train PPO over tasks x seeds as one shared study",
        ("optuna", "torch", "stable_baselines3"),
    ),
    "report": (
        "agents.experiments.report",
        "IQM, intervals and profiles of a sweep across seeds",
        ("optuna", "matplotlib"),
    ),
    "robustness": (  # matplotlib for --plots: checked by robustness itself
        "agents.evaluation.robustness",
        "every policy on a grid of cars it was not built for (mass, inertia, limits)",
        (),
    ),
}


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="simplecar",
        description="SimpleCar's tools: the control law's step responses, training (PPO, "
        "SAC, TQC), the law-vs-learned comparison, rollout videos, the task-suite benchmark, "
        "Optuna experiments (tune, sweep, report) and the robustness grid.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_, _) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == selected:  # only the chosen command's module is imported
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    selected = next((a for a in argv if a in SUBCOMMANDS), None)
    try:
        parser = build_parser(selected)
    except ModuleNotFoundError as exc:  # a missing extra (torch for train), not a bug of ours
        return _error(selected or "", missing_extra(exc) or exc)
    args = parser.parse_args(argv)
    args.command_line = shlex.join(["simplecar", *argv])  # for the command.txt files
    module_name, _, needs = SUBCOMMANDS[args.command]
    try:
        require(needs)
        result = importlib.import_module(module_name).run(args)
    except ModuleNotFoundError as exc:  # an optional package imported where it is used
        return _error(args.command, missing_extra(exc) or exc)
    # ImportError: a missing extra; OSError (FileNotFoundError included): a file the user
    # named, or an output the commands' own checks could not foresee (a full disk).
    except (ValueError, OSError, ImportError) as exc:
        return _error(args.command, exc)
    return int(result or 0)


def _error(command: str, exc: BaseException) -> int:
    """Print ``exc`` as argparse prints its errors, on one line; the exit status 2."""
    text = re.sub(r"\s*\n\s*", " ", str(exc).strip()) or type(exc).__name__
    print(f"simplecar {command}: error: {text}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
