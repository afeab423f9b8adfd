"""The files under ``configs/`` that spell out the code's own configs, written from the settings.

``configs/ppo.yaml`` is ``TrainConfig()``, ``configs/compare.yaml`` is ``CompareConfig()``,
``configs/sac_her.yaml`` is :func:`~agents.sb3.config.sac_her_config` and
``configs/tqc_her.yaml`` the same with ``algo: tqc``; each key is commented with its setting's
help, unit and bounds (:func:`simplecar_env.settings.yaml_text`), so a file cannot drift from
the code. ``configs/env.yaml`` is simplecar_env's (:func:`simplecar_env.config.shipped_configs`);
:func:`write_shipped_configs` writes all five, atomically. The controller presets
(``configs/controller*.yaml``, ``agents/data/``) and the task recipes (``configs/ppo_<task>.yaml``,
``ppo_robust.yaml``: what trained a shipped model) are data, not copies of defaults, and are
written by hand. Regenerate with ``python -m agents.shipped``; a test holds every shipped file
equal to what this writes.
"""

from __future__ import annotations

import os
from pathlib import Path

from agents.atomic import write_text
from agents.evaluation.compare.config import CompareConfig
from agents.sb3.config import TrainConfig, sac_her_config
from simplecar_env import config as env_configs
from simplecar_env.settings import yaml_text

__all__ = ["shipped_configs", "write_shipped_configs"]

_WRITTEN = """\
Written by agents.shipped from the settings' declarations: edit those, not this file (a test
holds the two equal)."""

PPO_HEADER = f"""\
simplecar train --config configs/ppo.yaml: PPO on SimpleCar-v0, tuned for fast, time-optimal
driving; these are the built-in defaults. Every key is a TrainConfig field (agents/sb3/config.py),
unknown keys are refused. YAML 1.1: write 3.0e-4, not 3e-4 (a string). Flags override: --seed,
--total-timesteps, --n-envs, --ppo.learning-rate ... (every key but env), --set KEY=VALUE.
{_WRITTEN}"""

COMPARE_HEADER = f"""\
`simplecar compare` settings (agents/evaluation/compare/config.py: CompareConfig). These are the
defaults; `simplecar compare --config configs/compare.yaml` equals `simplecar compare`, and flags
(every key is also a flag: --episodes, --policy, --no-gif, ...) override.
Unknown keys are refused. --trust-pickle is a flag only: no file can switch it on.
{_WRITTEN}"""

SAC_HER_HEADER = f"""\
simplecar train --config configs/sac_her.yaml: SAC + Hindsight Experience Replay on
SimpleCarGoal-v0, sparse reward (-1 a step until the goal). What trained the shipped model in
agents/pretrained/goal/: one car (one gradient step per env step), a buffer that holds the whole
run, a 256 × 256 relu network whose GoalFeatures recompute (dx, dy) from the relabelled goals.
Every key is a TrainConfig field (agents/sb3/config.py: sac_her_config()); unknown keys are
refused. Flags override: --seed, --total-timesteps, --algo tqc, --set KEY=VALUE (--set
her.enabled=false is the ablation's SAC without HER).
{_WRITTEN}"""

TQC_HER_HEADER = f"""\
simplecar train --config configs/tqc_her.yaml: TQC (sb3-contrib) + Hindsight Experience
Replay on SimpleCarGoal-v0, sparse reward: configs/sac_her.yaml with TQC's truncated quantile
critics (rl-zoo's choice for parking-v0). Every key is a TrainConfig field
(agents/sb3/config.py); unknown keys are refused. Flags override: --seed, --total-timesteps,
--set KEY=VALUE (--set her.enabled=false: TQC without HER).
{_WRITTEN}"""


def shipped_configs() -> dict[str, str]:
    """``{name under configs/: text}`` of every config file written from the code."""
    return {
        **env_configs.shipped_configs(),
        "ppo.yaml": yaml_text(TrainConfig(), header=PPO_HEADER),
        "compare.yaml": yaml_text(CompareConfig(), header=COMPARE_HEADER),
        "sac_her.yaml": yaml_text(sac_her_config(), header=SAC_HER_HEADER),
        "tqc_her.yaml": yaml_text(
            sac_her_config().override({"algo": "tqc"}), header=TQC_HER_HEADER
        ),
    }


def write_shipped_configs(folder: str | os.PathLike[str] = "configs") -> list[Path]:
    """Regenerate :func:`shipped_configs` in ``folder`` (the repository's ``configs/``)."""
    paths = []
    for name, text in shipped_configs().items():
        paths.append(Path(folder) / name)
        write_text(paths[-1], text)
    return paths


if __name__ == "__main__":
    for path in write_shipped_configs():
        print(path)
