"""``python -m agents.rl_zoo SCRIPT ARGS``: see :mod:`agents.rl_zoo.scripts`."""

from agents.rl_zoo.scripts import main

if __name__ == "__main__":  # importing it (pdoc, a module scan) runs nothing
    main()
