"""PPO with stable-baselines3: everything that needs the ``train`` extra (torch, SB3).

| module       | what it holds                                                          |
|--------------|------------------------------------------------------------------------|
| `config`     | TrainConfig, PPOConfig, PolicyConfig: the typed YAML of a run (no torch) |
| `run`        | the run folder: its file names, checkpoints, evaluations, learning curve |
| `train`      | ``simplecar train``: PPO on the native vector env, resumable             |
| `callbacks`  | checkpoint and evaluation callbacks that survive a kill                  |
| `vec_env`    | SimpleCarVecEnv, the native vector env as an SB3 ``VecEnv``              |
| `networks`   | MirrorPolicy and the fixed observation scaling                           |
| `inference`  | PPOPolicy: a trained model as a plain ``predict`` policy                 |

Importing this package imports nothing heavy; each module imports torch only if it needs it.
"""
