"""Every task's rl-baselines3-zoo entries: one ``--conf-file`` per algorithm, written from the
shipped train configs.

The suite (:data:`agents.suite.SUITE`) names each task's train configs; each one becomes an
entry, keyed by the task's env id as rl-zoo looks it up, in its algorithm's file
(``configs/rl_zoo/<algo>.yml``, served by the module ``agents.rl_zoo.<algo>``). rl-zoo reads
one entry per env id in a file, so a task's further config of the same algorithm
(``ppo_robust.yaml`` beside ``ppo_arrive.yaml`` on SimpleCarArrive-v0) gets a file of its own,
named for it (``rl_zoo/ppo_robust.yml``, :mod:`agents.rl_zoo.ppo_robust`). A task without a
train config has no entry (SimpleCarArriveGoal-v0: nothing shipped has trained it).

:func:`hyperparams` is what a conf-file module serves and :func:`yaml_files` what
:mod:`agents.shipped` writes, both from :func:`conf_files`, so the YAML and the modules
cannot drift from the train configs. Importing this module imports neither torch nor SB3.
"""

from __future__ import annotations

import json
import shlex
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from agents.configs import DATA_DIR
from agents.rl_zoo.export import env_kwargs, rl_zoo_entry, zoo_train_config
from agents.sb3.config import TrainConfig
from agents.suite import SUITE

__all__ = [
    "ZooEntry",
    "conf_files",
    "eval_env_flag",
    "hyperparams",
    "train_command",
    "yaml_files",
    "yaml_text",
]

WIDTH = 100  # the header's lines


@dataclass(frozen=True)
class ZooEntry:
    """One task's entry in a conf file: the train config it is and how rl-zoo trains it."""

    task: str  # the env id, the entry's key
    source: str  # the shipped train config's name (``ppo_arrive``)
    shipped: TrainConfig  # that config, as ``simplecar train`` takes it

    @property
    def config(self) -> TrainConfig:
        """The config as rl-zoo trains it: PPO's rollout reshaped (:func:`zoo_train_config`)."""
        return zoo_train_config(self.shipped)

    @property
    def hyperparams(self) -> dict[str, Any]:
        return rl_zoo_entry(self.config)


def conf_files() -> dict[str, dict[str, ZooEntry]]:
    """``{conf file: {env id: entry}}`` for every task's shipped train configs, in the suite's
    order: a task's first config of an algorithm in the algorithm's file, a further one in a
    file named for the config. Read from the package's copies (``agents/data/``), the
    source of the suite's ``configs/`` paths, so a wheel has them too."""
    files: dict[str, dict[str, ZooEntry]] = {}
    for task, suite in SUITE.items():
        for path in suite.train_configs:
            name = Path(path).stem
            config = TrainConfig.from_yaml(DATA_DIR / Path(path).name)
            if config.task != task:
                raise ValueError(f"{path} trains {config.task}, but the suite lists it for {task}")
            file = config.algo if task not in files.get(config.algo, {}) else name
            if task in files.get(file, {}):
                raise ValueError(f"{path}: rl_zoo/{file}.yml has an entry for {task} already")
            files.setdefault(file, {})[task] = ZooEntry(task, name, config)
    return files


def hyperparams(file: str) -> dict[str, dict[str, Any]]:
    """rl-zoo's ``{env id: entry}`` of the conf file ``file`` (``ppo``, ``ppo_robust``, …):
    what its module serves and its YAML holds."""
    return {task: entry.hyperparams for task, entry in conf_files()[file].items()}


def _literal(value: Any) -> str:
    """``value`` (plain data) as a Python literal with double-quoted strings, so that a shell's
    single quotes hold it as it is."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_literal(k)}: {_literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return json.dumps(value) if isinstance(value, str) else repr(value)


def eval_env_flag(config: TrainConfig) -> list[str]:
    """rl-zoo's ``--eval-env-kwargs`` that evaluates on ``config``'s env, as ``simplecar train``
    does: rl-zoo hands an entry's ``env_kwargs`` to the training envs only. Empty where the
    env is the task's default."""
    kwargs = env_kwargs(config)
    if kwargs is None:
        return []
    # rl-zoo evaluates what follows "config:" as Python
    return ["--eval-env-kwargs", f"config:{_literal(kwargs['config'])}"]


def train_command(file: str, task: str) -> list[str]:
    """The ``rl_zoo3.train`` command line of ``task``'s entry in ``file``."""
    entry = conf_files()[file][task]
    return [
        "python", "-m", "rl_zoo3.train", "--algo", entry.config.algo, "--env", task,
        "--gym-packages", "simplecar_env", "--conf-file", f"agents.rl_zoo.{file}",
        *eval_env_flag(entry.config),
    ]  # fmt: skip


def _command_lines(words: list[str]) -> list[str]:
    """A command as a header's lines: ``--conf-file`` and ``--eval-env-kwargs`` each begin a
    continuation line."""
    cuts = [words.index("--conf-file"), *(k for k, w in enumerate(words) if w.startswith("--eval"))]
    parts = [shlex.join(words[a:b]) for a, b in zip([0, *cuts], [*cuts, len(words)], strict=True)]
    return [f"  {parts[0]} \\", *(f"      {part} \\" for part in parts[1:-1]), f"      {parts[-1]}"]


def _reshaped(entries: dict[str, ZooEntry]) -> str:
    """How the PPO entries' rollouts are cut, against their configs' (``8 envs × 512 steps
    instead of 64 × 64``)."""
    shapes = {
        task: f"{e.config.n_envs} envs × {e.config.ppo.n_steps} steps instead of "
        f"{e.shipped.n_envs} × {e.shipped.ppo.n_steps}"
        for task, e in entries.items()
    }
    if len(set(shapes.values())) == 1:
        return next(iter(shapes.values()))
    return "; ".join(f"{task}: {shape}" for task, shape in shapes.items())


_ALGO_NOTES = {
    "ppo": (
        "One change from each config: {SHAPE}. rl-zoo's -optimize "
        "samples n_steps per env (32 to 4096) and keeps n_envs, and a trial always collects a "
        "full rollout, so with 64 envs a trial ran 65k steps on average (up to 262k) whatever "
        "--n-timesteps said; with 8, at most 32k. The rollout size (n_envs · n_steps), "
        "minibatches, epochs and schedule are each config's; plain training is slower for it "
        "(measured on SimpleCar-v0: 8-9.5k frames/s against 13-14k on 2 cores, and 100 % eval "
        "success after 102k-184k steps against 61k-82k): `--hyperparams n_envs:64 n_steps:64` "
        "when not tuning. policy_kwargs carries each task's divisors (obs_scale, then the "
        "observation's bounds) and MirrorPolicy's mirror of its observation. -optimize replaces "
        "policy_kwargs whole, so its trials scale observations by their bounds and use "
        "MirrorPolicy's default mirror, SimpleCar-v0's 8 entries: it tunes SimpleCar-v0 and "
        "SimpleCarArrive-v0, not the longer observations of Tour and Obstacles. It tunes a "
        "constant learning rate. rl-zoo steps a DummyVecEnv of single envs, so it learns what "
        "`simplecar train` learns, more slowly, and its evaluations use its own seeds."
    ),
    "off-policy": (
        "rl-zoo steps a DummyVecEnv of single envs and evaluates on its own seeds; the policy is "
        "the project's Goal{ALGO}Policy (GoalFeatures: the goal offset recomputed from the "
        "relabelled goals)."
    ),
}


class _Dumper(yaml.SafeDumper):
    """Block mappings, flow lists: ``mass: [0.4, 2.5]``, as the train configs write them."""


_Dumper.add_representer(
    list, lambda dumper, data: dumper.represent_sequence("tag:yaml.org,2002:seq", data, True)
)


def _wrap(text: str) -> list[str]:
    return textwrap.wrap(text, WIDTH - 2, break_on_hyphens=False)


def yaml_text(file: str) -> str:
    """The conf file ``file`` as YAML (``configs/rl_zoo/<file>.yml``): a header that names each
    entry's train config and command, then the entries."""
    entries = conf_files()[file]
    first = next(iter(entries.values()))
    algo = first.config.algo
    label = {"ppo": "PPO", "sac": "SAC", "tqc": "TQC"}[algo]
    her = " + HER" if any(e.config.her.enabled for e in entries.values()) else ""
    sources = ", ".join(f"configs/{e.source}.yaml" for e in entries.values())
    lines = _wrap(
        f"rl-baselines3-zoo's {label}{her} hyperparameters, an entry per task: {sources} in "
        f"rl-zoo's terms. Written by `python -m agents.shipped` from the TrainConfigs "
        f"(agents/rl_zoo/entries.py); the module agents.rl_zoo.{file} serves the same entries "
        f"from any folder (a test holds the two equal), and this file is the copy to edit."
    )
    if file != algo:
        lines += _wrap(
            f"rl-zoo reads one entry per env id in a file, so {first.source}, a second {label} "
            f"recipe for {first.task} beside {algo}.yml's, has this file of its own."
        )
    lines += ["", f"Each entry's command (--conf-file path/to/this/{file}.yml takes this file):"]
    for task, entry in entries.items():
        lines.append(f"{task} (configs/{entry.source}.yaml, simplecar configs {entry.source}):")
        lines += _command_lines(train_command(file, task))
    note = _ALGO_NOTES["ppo" if algo == "ppo" else "off-policy"]
    notes = [note.replace("{ALGO}", label).replace("{SHAPE}", _reshaped(entries))]
    if any(env_kwargs(e.config) for e in entries.values()):
        notes.append(
            "env_kwargs is the train config's env (the fields it sets apart from the task's "
            "defaults), the config every training env is made with. rl-zoo gives its "
            "evaluation env only --eval-env-kwargs, so the command passes the same: "
            "`simplecar train` evaluates on the cars it trains on."
        )
    notes.append("The strings are evaluated by rl-zoo.")
    lines += ["", *_wrap(" ".join(notes))]
    header = "".join(f"# {line}\n" if line else "#\n" for line in lines)
    body = yaml.dump(hyperparams(file), Dumper=_Dumper, sort_keys=False, width=10_000)
    return header + body


def yaml_files() -> dict[str, str]:
    """``{file under agents/data/ (and configs/): text}`` of every conf file."""
    return {f"rl_zoo/{file}.yml": yaml_text(file) for file in conf_files()}
