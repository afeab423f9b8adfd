"""rl-baselines3-zoo's TQC + HER entries (see :mod:`agents.rl_zoo.ppo`): SimpleCarGoal-v0's::

    python -m rl_zoo3.train --algo tqc --env SimpleCarGoal-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.tqc

It is ``configs/tqc_her.yaml``: ``configs/sac_her.yaml`` with ``algo: tqc``
(:mod:`agents.rl_zoo.entries`: every task's shipped TQC config). Importing this module imports
neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo import entries


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping for TQC + HER."""
    return entries.hyperparams("tqc")


hyperparams = zoo_hyperparams()
