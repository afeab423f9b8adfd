"""``simplecar``: one console script, one subcommand per tool.

Each subcommand lives in its own module with ``add_arguments(parser)`` and ``run(args)``;
modules are imported only when their subcommand runs, so ``simplecar response`` never pays
for importing torch. ``python -m agents.<module>`` runs the same through :func:`main`.

A user error (a bad value, a missing or wrong file, an output that cannot be written) is one
line, ``simplecar COMMAND: error: …``, and exit status 2, like argparse's own; each command
checks its inputs and outputs before it starts the work, so that line comes at once.

A mistyped flag is refused by its command's own parser, with that command's usage and the
nearest flag (``did you mean --episodes?``); flags are never abbreviated (``--episode 5`` is
an error, not ``--episodes 5``), so a flag added later cannot change what an old command line
means. A mistyped command gets the nearest command.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import re
import shlex
import sys
from collections.abc import Sequence
from typing import Any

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
        "render policy rollouts to MP4 or GIF",
        ("pygame", "imageio_ffmpeg"),
    ),
    "benchmark": (
        "agents.evaluation.benchmark",
        "every task's tuned law, shipped PPO and the planner, one table",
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
    "configs": ("agents.configs", "list the shipped configs, or print one to edit", ()),
    "play": ("agents.play", "drive the car yourself with the arrow keys (human mode)", ("pygame",)),
}


def version() -> str:
    """The installed simplecar's version (its distribution's metadata)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("simplecar")
    except PackageNotFoundError:  # run from a source tree that was never installed
        import simplecar_env  # the floor below: its __version__ is the project's

        return simplecar_env.__version__


def _nearest(word: str, choices: Sequence[str]) -> str | None:
    """The choice closest to ``word`` (difflib), or None if none is close."""
    found = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return found[0] if found else None


class CommandParser(argparse.ArgumentParser):
    """A subcommand's parser: it refuses the flags it does not know itself, with its own
    usage and the nearest flag it has, instead of passing them up to ``simplecar``'s parser
    (whose usage and ``unrecognized arguments`` say nothing of the command's flags)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        args = list(sys.argv[1:] if args is None else args)
        # A first pass with no flag required, so that ``--polcy x`` is named as the typo it
        # is, not as "--policy is required".
        required = [a for a in self._actions if a.required]
        for action in required:
            action.required = False
        try:
            _, extras = super().parse_known_args(args, argparse.Namespace())
        finally:
            for action in required:
                action.required = True
        if extras:
            self.error(self.unrecognized(extras))
        return super().parse_known_args(args, namespace)

    def unrecognized(self, extras: Sequence[str]) -> str:
        """argparse's message for ``extras``, with the nearest flag to the first unknown one."""
        message = f"unrecognized arguments: {' '.join(extras)}"
        flags = {f[2:]: f for a in self._actions for f in a.option_strings if f.startswith("--")}
        for arg in extras:
            if arg.startswith("--"):
                near = _nearest(arg.partition("=")[0][2:], list(flags))
                if near is not None:
                    return f"{message}; did you mean {flags[near]}?"
                break
        return message


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="simplecar",
        description="SimpleCar's tools: the control law's step responses, training (PPO, "
        "SAC, TQC), the law-vs-learned comparison, rollout videos, the task-suite benchmark, "
        "Optuna experiments (tune, sweep, report), the robustness grid, the shipped configs "
        "and driving the car yourself (play).",
        epilog="simplecar COMMAND --help lists a command's flags, with units and limits. New "
        "here? simplecar compare --episodes 200 --out first-run, then simplecar play.",
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"simplecar {version()}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=CommandParser
    )
    for name, (module, help_, _) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == selected:  # only the chosen command's module is imported
            importlib.import_module(module).add_arguments(p)
    return parser


def _unknown_command(parser: argparse.ArgumentParser, word: str | None) -> None:
    """Refuse a first word that is no command, naming the nearest one (argparse's own
    message lists them all and guesses none)."""
    if word is None or word in SUBCOMMANDS:
        return
    near = _nearest(word, list(SUBCOMMANDS))
    hint = f"; did you mean {near}?" if near else "."
    parser.error(
        f"unknown command {word!r}{hint} The commands: {', '.join(SUBCOMMANDS)} "
        "(simplecar --help describes them)"
    )


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # The first word that is no flag names the command (simplecar's own flags take no value).
    word = next((a for a in argv if not a.startswith("-")), None)
    selected = word if word in SUBCOMMANDS else None
    try:
        parser = build_parser(selected)
    except ModuleNotFoundError as exc:  # a missing extra (torch for train), not a bug of ours
        return _error(selected or "", missing_extra(exc) or exc)
    _unknown_command(parser, word)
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
