"""``python -m agents.rl_zoo SCRIPT ARGS``: an rl_zoo3 script with the suite's envs registered.

rl-zoo's ``record_video`` has no ``--gym-packages`` (and looks its ``--env`` up in the registry
before any ``gym.make``), so it cannot find SimpleCar-v0 by itself; importing
:mod:`simplecar_env` here registers every task first.
"""

from __future__ import annotations

import runpy
import sys
from collections.abc import Sequence

import simplecar_env  # noqa: F401  registers the envs the script looks up

__all__ = ["main"]


def main(argv: Sequence[str] | None = None, prog: str = "python -m agents.rl_zoo") -> None:
    """``rl_zoo3.SCRIPT ARGS`` for ``argv = [SCRIPT, *ARGS]``, the env registered."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0].startswith("-"):
        raise SystemExit(
            f"usage: {prog} SCRIPT [ARGS...]  (SCRIPT: an rl_zoo3 module, "
            "e.g. record_video, enjoy, train)"
        )
    script, *rest = args
    sys.argv = [f"rl_zoo3.{script}", *rest]  # what the script's argparse reads
    runpy.run_module(f"rl_zoo3.{script}", run_name="__main__", alter_sys=True)
