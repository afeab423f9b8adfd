"""rl-baselines3-zoo's entry for PPO on SimpleCarArrive-v0 with a random car each episode
(``configs/ppo_robust.yaml``, what trained the shipped ``ppo:robust``), as a module::

    python -m rl_zoo3.train --algo ppo --env SimpleCarArrive-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.ppo_robust \\
        --eval-env-kwargs 'config:{"randomize": {"mass": [0.4, 2.5], "inertia": [0.4, 2.5]}}'

rl-zoo reads one entry per env id in a file, and :mod:`agents.rl_zoo.ppo` holds
SimpleCarArrive-v0's own (``ppo_arrive``), so this second recipe has a module of its own. The
randomized cars are the entry's ``env_kwargs`` (the env's ``config``); rl-zoo gives them to its
training envs only, so the command hands its evaluation env the same (``simplecar train``
evaluates on the cars it trains on). See :mod:`agents.rl_zoo.ppo` for the rest, and
``configs/rl_zoo/ppo_robust.yml`` for the same entry as YAML. Importing this module imports
neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo import entries


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping: ``configs/ppo_robust.yaml``'s."""
    return entries.hyperparams("ppo_robust")


hyperparams = zoo_hyperparams()
