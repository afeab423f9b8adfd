"""Experiments beyond one machine: Optuna studies on a shared storage (``simplecar tune``).

| module    | what                                                                     |
|-----------|--------------------------------------------------------------------------|
| `storage` | ``--storage``: an RDB URL or a journal file, heartbeats and retries      |
| `tune`    | ``simplecar tune``: the law's gains or PPO's hyperparameters, one budget |

Needs the ``experiments`` extra (Optuna, psycopg 3).
"""
