"""Experiments beyond one machine: Optuna studies on a shared storage (``simplecar tune``).

| module    | what                                                                     |
|-----------|--------------------------------------------------------------------------|
| `storage` | ``--storage``: an RDB URL or a journal file, heartbeats and retries      |
| `tune`    | ``simplecar tune``: the law's gains or PPO's hyperparameters, one budget |
| `sweep`   | ``simplecar sweep``: (task, seed) PPO runs as the trials of one study    |
| `report`  | ``simplecar report``: IQM, intervals, profiles across seeds (rliable's)  |

Needs the ``experiments`` extra (Optuna, psycopg 3, optuna-dashboard).
"""
