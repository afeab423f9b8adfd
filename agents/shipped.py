"""The shipped config files: those written from the code's own configs, and their user copies.

Every shipped config lives in the package, ``agents/data/`` (:mod:`agents.configs` names
them; a wheel has them: ``simplecar configs``, ``--config NAME``), and the repository's
``configs/`` holds the same files for a clone's user to open and edit: ``agents/data/`` is the
source, ``configs/`` its copy (:func:`copy_user_configs`), and a test holds the two equal.

Five are written from the code (:func:`shipped_configs`): ``ppo.yaml`` is ``TrainConfig()``,
``compare.yaml`` is ``CompareConfig()``, ``sac_her.yaml`` is
:func:`~agents.sb3.config.sac_her_config` and ``tqc_her.yaml`` the same with ``algo: tqc``;
each key is commented with its setting's help, unit and bounds
(:func:`simplecar_env.settings.yaml_text`), so a file cannot drift from the code.
``env.yaml`` is simplecar_env's (:func:`simplecar_env.config.shipped_configs`). The controller
presets (``controller*.yaml``) and the task recipes (``ppo_<task>.yaml``, ``ppo_robust.yaml``:
what trained a shipped model) are data, not copies of defaults, and are written by hand in
``agents/data/``. The rl-zoo entries (``rl_zoo/*.yml``) are every task's train configs in
rl-zoo's terms, written from the train configs in ``agents/data/``
(:func:`agents.rl_zoo.entries.yaml_files`, the same entries the :mod:`agents.rl_zoo` modules
serve). ``python -m agents.shipped`` regenerates the five there, atomically, then the rl-zoo
entries from them, then copies every shipped file into ``configs/``; a test holds every file
equal to what this writes.
"""

from __future__ import annotations

import os
from pathlib import Path

from agents.atomic import write_text
from agents.configs import DATA_DIR, SHIPPED
from agents.evaluation.compare.config import CompareConfig
from agents.rl_zoo.entries import yaml_files
from agents.sb3.config import TrainConfig, sac_her_config
from simplecar_env import config as env_configs
from simplecar_env.settings import yaml_text

__all__ = ["USER_DIR", "copy_user_configs", "shipped_configs", "write_shipped_configs"]

USER_DIR = "configs"  # the repository's user copies, relative to its root

_WRITTEN = """\
Written by agents.shipped from the settings' declarations: edit those, not this file (a test
holds the two equal)."""

PPO_HEADER = f"""\
simplecar train --config ppo: PPO on SimpleCar-v0, tuned for fast, time-optimal driving;
these are the built-in defaults. Every key is a TrainConfig field (agents/sb3/config.py),
unknown keys are refused. YAML 1.1: write 3.0e-4, not 3e-4 (a string). Flags override: --seed,
--total-timesteps, --n-envs, --ppo.learning-rate ... (every key but env), --set KEY=VALUE.
A copy to edit: simplecar configs ppo > my.yaml, then --config my.yaml.
{_WRITTEN}"""

COMPARE_HEADER = f"""\
`simplecar compare` settings (agents/evaluation/compare/config.py: CompareConfig). These are the
defaults: `simplecar compare --config FILE` with this file equals `simplecar compare`, and flags
(every key is also a flag: --episodes, --policy, --no-gif, ...) override. A copy to edit:
simplecar configs compare > my.yaml.
Unknown keys are refused. --trust-pickle and --overwrite are flags only: no file can switch
them on.
{_WRITTEN}"""

SAC_HER_HEADER = f"""\
simplecar train --config sac_her: SAC + Hindsight Experience Replay on SimpleCarGoal-v0,
sparse reward (-1 a step until the goal). What trained the shipped model in
agents/pretrained/goal/: 32 cars with 3 gradient steps of 512 after each of their steps (an
update per ~11 transitions: ~6x plain SB3's one-car schedule, benchmarks/bench_sac.py), a buffer
that holds the whole run, a 256 × 256 relu network whose GoalFeatures recompute (dx, dy) from
the relabelled goals.
Every key is a TrainConfig field (agents/sb3/config.py: sac_her_config()); unknown keys are
refused. Flags override: --seed, --total-timesteps, --algo tqc, --set KEY=VALUE (--set
her.enabled=false is the ablation's SAC without HER).
{_WRITTEN}"""

TQC_HER_HEADER = f"""\
simplecar train --config tqc_her: TQC (sb3-contrib) + Hindsight Experience Replay on
SimpleCarGoal-v0, sparse reward: sac_her.yaml with TQC's truncated quantile critics (rl-zoo's
choice for parking-v0). Every key is a TrainConfig field (agents/sb3/config.py); unknown keys
are refused. Flags override: --seed, --total-timesteps,
--set KEY=VALUE (--set her.enabled=false: TQC without HER).
{_WRITTEN}"""


def shipped_configs() -> dict[str, str]:
    """``{file under agents/data/ (and configs/): text}`` of every config written from the code:
    the train configs' and the others', then rl-zoo's entries (from the train configs that
    ``agents/data/`` holds)."""
    return {**_from_declarations(), **yaml_files()}


def _from_declarations() -> dict[str, str]:
    return {
        **env_configs.shipped_configs(),
        "ppo.yaml": yaml_text(TrainConfig(), header=PPO_HEADER),
        "compare.yaml": yaml_text(CompareConfig(), header=COMPARE_HEADER),
        "sac_her.yaml": yaml_text(sac_her_config(), header=SAC_HER_HEADER),
        "tqc_her.yaml": yaml_text(
            sac_her_config().override({"algo": "tqc"}), header=TQC_HER_HEADER
        ),
    }


def write_shipped_configs(folder: str | os.PathLike[str] = DATA_DIR) -> list[Path]:
    """Regenerate :func:`shipped_configs` in ``folder`` (the package's ``agents/data/``).

    The rl-zoo entries are read from the train configs in ``agents/data/``, so they are
    computed after the generated ones are written there."""
    paths = []
    for texts in (_from_declarations, yaml_files):
        for name, text in texts().items():
            paths.append(Path(folder) / name)
            paths[-1].parent.mkdir(parents=True, exist_ok=True)
            write_text(paths[-1], text)
    return paths


def copy_user_configs(
    folder: str | os.PathLike[str] = USER_DIR, source: str | os.PathLike[str] = DATA_DIR
) -> list[Path]:
    """Copy every shipped config (:data:`agents.configs.SHIPPED`) from ``source`` into
    ``folder`` (the repository's ``configs/``), the same file under the same name."""
    paths = []
    for entry in SHIPPED.values():
        paths.append(Path(folder) / entry.file)
        paths[-1].parent.mkdir(parents=True, exist_ok=True)
        write_text(paths[-1], (Path(source) / entry.file).read_text(encoding="utf-8"))
    return paths


if __name__ == "__main__":
    for path in [*write_shipped_configs(), *copy_user_configs()]:
        print(path)
