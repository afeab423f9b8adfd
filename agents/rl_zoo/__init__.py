"""rl-baselines3-zoo's side: one ``--conf-file`` module per algorithm, and its scripts.

rl-zoo reads a ``--conf-file`` that ends in neither ``.yml`` nor ``.py`` as a module's
``hyperparams``, ``{env id: entry}``, and picks the entry by env id, so each algorithm that
trains the same env has a module of its own:

| module    | what it holds                                                                |
|-----------|------------------------------------------------------------------------------|
| `ppo`     | PPO on SimpleCar-v0 (``--conf-file agents.rl_zoo.ppo``; ``configs/rl_zoo/ppo.yml``) |
| `sac`     | SAC + HER on SimpleCarGoal-v0 (``configs/rl_zoo/sac.yml``)                   |
| `tqc`     | TQC + HER on SimpleCarGoal-v0 (``configs/rl_zoo/tqc.yml``)                   |
| `export`  | a TrainConfig as an rl-zoo entry: the hyperparameters, policy and its kwargs |
| `scripts` | ``python -m agents.rl_zoo SCRIPT``: rl_zoo3's scripts with the envs registered |

Nothing here imports torch or SB3.
"""
