"""``agents.ppo.rl_zoo`` of 0.3: PPO's entry on SimpleCar-v0 and SAC's on SimpleCarGoal-v0 in one
``--conf-file`` module (now :mod:`agents.rl_zoo.ppo` and :mod:`agents.rl_zoo.sac`), and
``python -m agents.ppo.rl_zoo SCRIPT`` (now ``python -m agents.rl_zoo SCRIPT``)."""

from __future__ import annotations

from typing import Any

from agents.rl_zoo import ppo, sac
from agents.rl_zoo.scripts import main


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    return {**ppo.zoo_hyperparams(), **sac.zoo_hyperparams()}


hyperparams = zoo_hyperparams()

if __name__ == "__main__":
    main(prog="python -m agents.ppo.rl_zoo")
