"""stable-baselines3: PPO, SAC and TQC (+ HER) on the native vector env, and their model files.

Everything that needs the ``train`` extra (torch, SB3, sb3-contrib) lives here.

| module       | what it holds                                                              |
|--------------|----------------------------------------------------------------------------|
| `config`     | TrainConfig and its sections: the typed YAML of a run (no torch)           |
| `algorithms` | the SB3 class of ``algo`` and its keyword arguments from a config          |
| `train`      | ``simplecar train``: one run on the native vector env, resumable           |
| `resume`     | what ``--resume`` reads back: the run's config, model, buffer and stats    |
| `run`        | the run folder: its file names, checkpoints, evaluations, learning curve   |
| `callbacks`  | checkpoint and evaluation callbacks that survive a kill                    |
| `vec_env`    | SimpleCarVecEnv, the native vector env as an SB3 ``VecEnv``                |
| `networks`   | MirrorPolicy, the goal features and the fixed observation scaling          |
| `model_io`   | model files as data: the manifest, the allowlist, bounded reads            |
| `buffer_io`  | replay buffers as data, for ``--resume`` of SAC/TQC                        |
| `stats_io`   | VecNormalize statistics as a plain ``.npz``                                |
| `inference`  | PPOPolicy: a trained model (PPO, SAC or TQC) as a plain ``predict`` policy |

Importing this package imports nothing heavy; each module imports torch only if it needs it.
"""
