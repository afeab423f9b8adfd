"""``python -m agents.rl_zoo SCRIPT ARGS``: see :mod:`agents.rl_zoo.scripts`."""

from agents.rl_zoo.scripts import main

main()
