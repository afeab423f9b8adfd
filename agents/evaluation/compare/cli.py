"""``simplecar compare``'s command line: every CompareConfig field is a flag, plus ``--config``."""

from __future__ import annotations

import argparse
from dataclasses import replace

from agents.evaluation.compare.config import CompareConfig
from agents.evaluation.compare.runner import compare
from agents.options import add_options, given

__all__ = ["add_arguments", "config_from_args", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config",
        metavar="NAME|YAML",
        default=None,
        help="a CompareConfig YAML, or the shipped one by name (compare); flags override it",
    )
    add_options(parser, CompareConfig)


def config_from_args(args: argparse.Namespace) -> CompareConfig:
    """The :class:`CompareConfig` of parsed flags: ``--config`` (or defaults), then flags."""
    from agents.configs import resolve  # a shipped name (compare) or a path

    base = (
        CompareConfig.from_yaml(resolve(args.config, "compare")) if args.config else CompareConfig()
    )
    return replace(base, **given(args, CompareConfig))


def run(args: argparse.Namespace) -> int:
    compare(config_from_args(args), command=getattr(args, "command_line", None))
    return 0
