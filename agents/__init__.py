"""SimpleCar's agents: the policies and what trains, evaluates and compares them.

| layer          | what it holds                                                            |
|----------------|--------------------------------------------------------------------------|
| `cli`          | ``simplecar COMMAND``: a name -> module table, imported lazily           |
| `experiments/` | Optuna studies (tune, sweep, report) and the law's grid search           |
| `evaluation/`  | policy specs, compare, benchmark, robustness, record, step responses     |
| `rl_zoo/`      | rl-baselines3-zoo entries, one module per algorithm                      |
| `sb3/`         | stable-baselines3: configs, training, model files, networks, inference   |
| `suite`        | the task registry: each task's law, presets, shipped models, bound       |
| `policies/`    | the control law, its gains, presets and analysis, the potential field,   |
|                | the planner (mpc)                                                        |
| ground         | evaluate (Policy, the one evaluator), bounds, options, layouts, files    |

Each layer imports only those below it. ``compat`` keeps the 0.3 import paths working.
"""

from typing import Any

from agents.compat import install

install()

__all__ = ["load_policy"]


def load_policy(spec: str = "controller", task: str = "SimpleCar-v0", **load_options: Any) -> Any:
    """The policy a spec names, with SB3's ``predict``: the one loader the commands use.

    ``spec`` is what ``--policy`` takes (``controller[:PRESET]`` for the control law, ``ppo``
    for the task's shipped PPO, ``ppo:PATH``, ``sac``, ``tqc:PATH``, ``mpc[:PRESET]`` …; see
    :func:`agents.evaluation.specs.parse_policy_spec`); ``task`` the env id it drives. A bad
    spec raises ``ValueError`` naming the valid ones; ``load_options`` go to
    :meth:`~agents.evaluation.specs.PolicySpec.load` (``config``, ``trust_pickle``).

    >>> policy = load_policy("controller:tuned")
    >>> action, _ = policy.predict(observation)  # doctest: +SKIP

    The planner (``mpc``) is privileged: it plans in the env's cars, so hand it the env after
    each reset, ``policy.attach(env)`` (:func:`agents.evaluate.attach_env` does, for any
    policy), before ``predict``.
    """
    from agents.evaluation.specs import parse_policy_spec  # imports torch only for a model

    return parse_policy_spec(spec, task).load(**load_options)
