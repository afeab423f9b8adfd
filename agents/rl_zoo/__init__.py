"""rl-baselines3-zoo's side: one ``--conf-file`` module per algorithm, and its scripts.

rl-zoo reads a ``--conf-file`` that ends in neither ``.yml`` nor ``.py`` as a module's
``hyperparams``, ``{env id: entry}``, and picks the entry by env id, so each algorithm has a
module holding every task's entry, and a task's second recipe of one algorithm a module of its
own:

| module       | what it holds                                                              |
|--------------|----------------------------------------------------------------------------|
| `ppo`        | PPO on SimpleCar-v0, Arrive, Tour, Obstacles (``configs/rl_zoo/ppo.yml``)  |
| `ppo_robust` | PPO on SimpleCarArrive-v0, a random car each episode (``ppo_robust.yml``)  |
| `sac`        | SAC + HER on SimpleCarGoal-v0 (``configs/rl_zoo/sac.yml``)                 |
| `tqc`        | TQC + HER on SimpleCarGoal-v0 (``configs/rl_zoo/tqc.yml``)                 |
| `entries`    | which train config is which module's entry, and the YAML files' text      |
| `export`     | a TrainConfig as an rl-zoo entry: the hyperparameters, policy and its kwargs |
| `scripts`    | ``python -m agents.rl_zoo SCRIPT``: rl_zoo3's scripts with the envs registered |

Nothing here imports torch or SB3.
"""
