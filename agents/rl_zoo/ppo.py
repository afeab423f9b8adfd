"""rl-baselines3-zoo's PPO entry for SimpleCar-v0, as a module rl-zoo imports from anywhere
(SAC + HER and TQC + HER on SimpleCarGoal-v0: :mod:`agents.rl_zoo.sac`, :mod:`agents.rl_zoo.tqc`).

rl_zoo3's ``ExperimentManager`` reads a ``--conf-file`` that ends in neither ``.yml`` nor
``.py`` with ``importlib.import_module(name).hyperparams``, so

    python -m rl_zoo3.train --algo ppo --env SimpleCar-v0 --gym-packages simplecar_env \\
        --conf-file agents.rl_zoo.ppo

works from any folder and from a wheel, where a relative ``configs/rl_zoo/ppo.yml`` does not;
``--algo sac --env SimpleCarGoal-v0 --conf-file agents.rl_zoo.sac`` takes the SAC + HER entry
the same way (rl-zoo picks a module's entry by env id, so each algorithm has a module).
rl-zoo's ``record_video`` has no ``--gym-packages`` (and looks its ``--env`` up in the registry
before any ``gym.make``, so ``simplecar_env:SimpleCar-v0`` fails there too):
``python -m agents.rl_zoo record_video ARGS`` runs ``rl_zoo3.record_video`` with the env
registered, and the same for any other rl-zoo script (:mod:`agents.rl_zoo.scripts`).
The entry is computed from the shipped :class:`~agents.sb3.config.TrainConfig`
(:mod:`agents.rl_zoo.export`), so it cannot drift from ``configs/ppo.yaml``;
``configs/rl_zoo/ppo.yml`` is the same entry as YAML, to copy and edit (a test keeps the two
equal).

One thing differs from ``simplecar train``: the rollout's shape. rl-zoo's ``-optimize``
samples ``n_steps`` per env (up to 4096) and keeps ``n_envs`` from this entry, and PPO always
collects at least one full rollout, so a trial runs ``n_envs · n_steps`` steps whatever
``--n-timesteps`` says: with our 64 envs that is 65k steps on average and up to 262k. With
:data:`N_ENVS` = 8 it is at most 32k. Plain training keeps the same rollout size
(8 × 512 = 64 × 64 = 4,096 transitions), minibatches, epochs and schedule; only the cars per
rollout and the steps each runs differ. That costs plain rl-zoo training some speed (measured
on 2 cores: 8-9.5k frames/s against 13-14k, as rl-zoo's DummyVecEnv batches the policy over
fewer cars; 100 % eval success after 102k and 184k steps against 61k and 82k, two seeds each),
which ``--hyperparams n_envs:64 n_steps:64`` buys back when not tuning.

Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

from typing import Any

from agents.rl_zoo.export import rl_zoo_hyperparams
from agents.sb3.config import TrainConfig
from simplecar_env import ENV_ID

N_ENVS = 8  # rl-zoo's envs per rollout; see the module docstring for why not TrainConfig's 64


def zoo_train_config(config: TrainConfig | None = None, n_envs: int = N_ENVS) -> TrainConfig:
    """``config`` (default: the shipped one) reshaped to ``n_envs`` with the same rollout size."""
    config = TrainConfig() if config is None else config
    rollout = config.rollout_size
    if rollout % n_envs:
        raise ValueError(f"the rollout ({rollout} transitions) must split into {n_envs} envs")
    return config.override({"n_envs": n_envs, "ppo.n_steps": rollout // n_envs})


def zoo_hyperparams(config: TrainConfig | None = None) -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` mapping: ``config``'s (default: the shipped PPO one) on
    SimpleCar-v0."""
    return {ENV_ID: rl_zoo_hyperparams(zoo_train_config(config))}


# What rl-zoo reads. It edits the entry in place as it preprocesses it, harmless in its
# one-run-per-process CLI; call zoo_hyperparams() for a fresh copy.
hyperparams = zoo_hyperparams()
