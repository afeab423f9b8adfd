"""rl-baselines3-zoo's TQC + HER entry for SimpleCarGoal-v0 (see :mod:`agents.ppo.rl_zoo`)::

    python -m rl_zoo3.train --algo tqc --env SimpleCarGoal-v0 --gym-packages simplecar_env \\
        --conf-file agents.ppo.rl_zoo_tqc

It is ``configs/tqc_her.yaml``: ``configs/sac_her.yaml`` with ``algo: tqc``. Importing this
module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.ppo.config import rl_zoo_off_policy_hyperparams, sac_her_config


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping for TQC + HER."""
    config = sac_her_config().override({"algo": "tqc"})
    return {config.task: rl_zoo_off_policy_hyperparams(config)}


hyperparams = zoo_hyperparams()
