"""``python -m agents.evaluation.compare …``, the same as ``simplecar compare …``."""

import sys

from agents.cli import main

raise SystemExit(main(["compare", *sys.argv[1:]]))
