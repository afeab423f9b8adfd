"""rl-baselines3-zoo's SAC + HER entry for SimpleCarGoal-v0 (see :mod:`agents.rl_zoo.ppo`)::

    python -m rl_zoo3.train --algo sac --env SimpleCarGoal-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.sac

It is ``configs/sac_her.yaml``. Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo.export import rl_zoo_off_policy_hyperparams
from agents.sb3.config import sac_her_config


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping for SAC + HER."""
    config = sac_her_config()
    return {config.task: rl_zoo_off_policy_hyperparams(config)}


hyperparams = zoo_hyperparams()
