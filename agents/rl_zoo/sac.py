"""rl-baselines3-zoo's SAC + HER entries (see :mod:`agents.rl_zoo.ppo`): SimpleCarGoal-v0's::

    python -m rl_zoo3.train --algo sac --env SimpleCarGoal-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.sac

It is ``configs/sac_her.yaml`` (:mod:`agents.rl_zoo.entries`: every task's shipped SAC config).
Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo import entries


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping for SAC + HER."""
    return entries.hyperparams("sac")


hyperparams = zoo_hyperparams()
