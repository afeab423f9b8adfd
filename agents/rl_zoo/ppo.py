"""rl-baselines3-zoo's PPO entries, one per task, as a module rl-zoo imports from anywhere
(PPO on randomized cars: :mod:`agents.rl_zoo.ppo_robust`; SAC + HER and TQC + HER on
SimpleCarGoal-v0: :mod:`agents.rl_zoo.sac`, :mod:`agents.rl_zoo.tqc`).

rl_zoo3's ``ExperimentManager`` reads a ``--conf-file`` that ends in neither ``.yml`` nor
``.py`` with ``importlib.import_module(name).hyperparams`` and picks its entry by env id, so

    python -m rl_zoo3.train --algo ppo --env SimpleCar-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.ppo

works from any folder and from a wheel, where a relative ``configs/rl_zoo/ppo.yml`` does not;
``--env SimpleCarArrive-v0``, ``SimpleCarTour-v0`` or ``SimpleCarObstacles-v0`` takes that
task's entry the same way. rl-zoo's ``record_video`` has no ``--gym-packages`` (and looks its
``--env`` up in the registry before any ``gym.make``, so ``simplecar_env:SimpleCar-v0`` fails
there too): ``python -m agents.rl_zoo record_video ARGS`` runs ``rl_zoo3.record_video`` with
the envs registered, and the same for any other rl-zoo script (:mod:`agents.rl_zoo.scripts`).
The entries are computed from each task's shipped train config (``configs/ppo.yaml``,
``ppo_arrive.yaml``, ``ppo_tour.yaml``, ``ppo_obstacles.yaml``: :mod:`agents.rl_zoo.entries`),
so they cannot drift from them; ``configs/rl_zoo/ppo.yml`` is the same entries as YAML, to copy
and edit (``python -m agents.shipped`` writes it, and a test keeps the two equal).

One thing differs from ``simplecar train``: the rollout's shape. rl-zoo's ``-optimize``
samples ``n_steps`` per env (up to 4096) and keeps ``n_envs`` from the entry, and PPO always
collects at least one full rollout, so a trial runs ``n_envs · n_steps`` steps whatever
``--n-timesteps`` says: with our 64 envs that is 65k steps on average and up to 262k. With
:data:`~agents.rl_zoo.export.N_ENVS` = 8 it is at most 32k. Plain training keeps each config's
rollout size (8 × 512 = 64 × 64 = 4,096 transitions), minibatches, epochs and schedule; only
the cars per rollout and the steps each runs differ. That costs plain rl-zoo training some
speed (measured on SimpleCar-v0 on 2 cores: 8-9.5k frames/s against 13-14k, as rl-zoo's
DummyVecEnv batches the policy over fewer cars; 100 % eval success after 102k and 184k steps
against 61k and 82k, two seeds each), which ``--hyperparams n_envs:64 n_steps:64`` buys back
when not tuning.

Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo import entries
from agents.rl_zoo.export import N_ENVS, zoo_train_config  # noqa: F401  (0.3's names here)


def zoo_hyperparams() -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping: every task's shipped PPO config."""
    return entries.hyperparams("ppo")


# What rl-zoo reads. It edits the entry in place as it preprocesses it, harmless in its
# one-run-per-process CLI; call zoo_hyperparams() for a fresh copy.
hyperparams = zoo_hyperparams()
