"""``python -m agents.evaluation.compare …``, the same as ``simplecar compare …``."""

import sys

from agents.cli import main

if __name__ == "__main__":  # importing it (pdoc, a module scan) runs nothing
    raise SystemExit(main(["compare", *sys.argv[1:]]))
