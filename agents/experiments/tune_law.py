"""The grid search behind each task's ``tuned`` controller preset, on training seeds only.

    python -m agents.experiments.tune_law --task SimpleCarArrive-v0 [--episodes 1000]

Every grid point is evaluated on the same episodes, seeds 10000 … 10000 + episodes − 1, which
no published number uses (those are seeds 0 …). Points are ranked by success rate, then by mean
time to goal; the best few are printed as YAML ready for ``agents/data/controller_<task>.yaml``.
On SimpleCarObstacles-v0 the potential field's parameters are searched too, with the law's
gains of the best point found without them.
"""

from __future__ import annotations

import argparse
import itertools
import math
from typing import Any

from agents.evaluate import evaluate
from agents.policies.gains import Gains
from agents.policies.potential import Avoidance, PotentialFieldController
from agents.suite import law_entry
from simplecar_env.tasks import TASK_IDS, task_of

TRAIN_SEED = 10_000
K_V1 = (0.3, 0.5, 0.75, 1.125, 1.5, 2.0, 3.0, 4.0, 6.0)
K_P = (25.0, 64.0, 100.0, 225.0, 400.0)
ZETA = (0.7, 0.9, 1.0)
REPULSION = (0.5, 1.0, 1.5, 2.5)
INFLUENCE = (40.0, 60.0, 90.0, 120.0)
BRAKE = (0.5, 1.0, 2.0)


def score(policy: Any, task: str, episodes: int) -> tuple[float, float]:
    result = evaluate(policy, episodes, seed=TRAIN_SEED, task=task)
    return result.success_rate, result.mean_time_to_goal


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--task", default="SimpleCarArrive-v0", choices=TASK_IDS)
    parser.add_argument("--episodes", type=int, default=1000)
    args = parser.parse_args(argv)
    task = task_of(args.task)
    config = task.config_class()
    law_class = law_entry(args.task).law
    obstacles = issubclass(law_class, PotentialFieldController)  # its field is tuned too
    rows: list[tuple[float, float, Gains, Avoidance | None]] = []
    for k_v1, k_p, zeta in itertools.product(K_V1, K_P, ZETA):
        gains = Gains.from_damping_ratio(k_v1, k_p, zeta)
        law = law_class(gains, config)
        rows.append((*score(law, args.task, args.episodes), gains, None))
    rows.sort(key=lambda r: (-r[0], r[1] if math.isfinite(r[1]) else math.inf))
    if obstacles:
        best = rows[0][2]
        for rep, infl, brake in itertools.product(REPULSION, INFLUENCE, BRAKE):
            av = Avoidance(repulsion=rep, influence=infl, brake=brake)
            law = PotentialFieldController(best, config, avoidance=av)
            rows.append((*score(law, args.task, args.episodes), best, av))
        rows.sort(key=lambda r: (-r[0], r[1] if math.isfinite(r[1]) else math.inf))
    for success, time, gains, field in rows[:8]:
        print(
            f"success {100 * success:5.1f} %  time {time:6.3f} s  k_v1={gains.k_v1:g} "
            f"k_p={gains.k_p:g} k_v2={gains.k_v2:.4g} (ζ={gains.damping_ratio:.2f})"
            + (f"  {field}" if field is not None else "")
        )


if __name__ == "__main__":
    main()
