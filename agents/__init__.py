"""SimpleCar's agents: the policies and what trains, evaluates and compares them.

| layer          | what it holds                                                            |
|----------------|--------------------------------------------------------------------------|
| `cli`          | ``simplecar COMMAND``: a name -> module table, imported lazily           |
| `experiments/` | Optuna studies (tune, sweep, report) and the law's grid search           |
| `evaluation/`  | policy specs, compare, benchmark, robustness, record, step responses     |
| `rl_zoo/`      | rl-baselines3-zoo entries, one module per algorithm                      |
| `sb3/`         | stable-baselines3: configs, training, model files, networks, inference   |
| `suite`        | the task registry: each task's law, presets, shipped models, bound       |
| `policies/`    | the control law, its gains and presets, its analysis, the potential field |
| ground         | evaluate (Policy, the one evaluator), bounds, options, layouts, files    |

Each layer imports only those below it. ``compat`` keeps the 0.3 import paths working.
"""

from agents.compat import install

install()
