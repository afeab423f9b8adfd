"""The typed settings of one ``simplecar compare`` run, the run they resolve to, and the
names of the files it writes.

Every setting is a :class:`CompareConfig` field, written once: the YAML key
(``configs/compare.yaml``), the flag (``--episodes``, ``--no-gif``…) and its help all come
from it (:mod:`agents.options`). :func:`resolve` turns a config once, before any work, into
a :class:`ComparePlan`: the env config, the policies to run with their labels, the paired
references, the output folder and files, the config.yaml to write. The runner, the report
and the figures read that plan as data and never come back here.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from agents.evaluation.compare import stats
from agents.evaluation.specs import (
    CONTROLLER,
    LABELS,
    LEARNED,
    PolicySpec,
    kinds_help,
    parse_policy_spec,
    unique_labels,
)
from agents.layouts import (  # a results folder's names: the layout module owns them
    COMMAND_TXT,
    COMPARE_GIF,
    CONFIG_YAML,
    EPISODES_NPZ,
    SUMMARY_JSON,
    SUMMARY_MD,
    TIME_TO_GOAL_PNG,
    TRAJECTORIES_PNG,
    is_run_folder,
)
from agents.options import check_output_path, check_seed_range, option, pickle_option
from agents.outputs import check_folder_fresh, overwrite_option
from agents.policies.gains import DEFAULT_PRESET, TUNED
from agents.suite import load_presets, shipped_dir
from simplecar_env.config import EnvConfig, env_reference, resolve_config
from simplecar_env.configfile import ConfigFile, shorten
from simplecar_env.tasks import ENV_ID, TRAIN_TASK_IDS, task_of
from simplecar_env.validate import echo, flag

__all__ = [
    "ALL_FILES",
    "DEFAULT_BASELINE",
    "MAX_PANELS",
    "TUNED_SPEC",
    "CompareConfig",
    "ComparePlan",
    "check_fresh",
    "check_out_folder",
    "default_policies",
    "output_files",
    "resolve",
]

DEFAULT_BASELINE = f"{CONTROLLER}:{DEFAULT_PRESET}"
TUNED_SPEC = f"{CONTROLLER}:{TUNED}"  # the project's claim is PPO vs the best-tuned law
MAX_PANELS = 9


def check_out_folder(out: str | os.PathLike[str], label: str = "CompareConfig.out") -> None:
    """Refuse an output folder compare cannot or must not write, before any work.

    A ``simplecar train`` run folder is refused: compare would write its config.yaml and
    command.txt over the run's, and the run could no longer resume.
    """
    check_output_path(label, out, folder=True)
    if is_run_folder(out):
        raise ValueError(
            f"{label}: {shorten(out)} is a `simplecar train` run folder; writing "
            "the comparison there would replace the run's config.yaml and command.txt, so "
            "it could no longer resume: choose another folder"
        )


def check_fresh(out: str | os.PathLike[str], *, overwrite: bool) -> None:
    """Refuse a folder that holds an earlier comparison's files, unless ``overwrite``."""
    check_folder_fresh(out, ALL_FILES, overwrite=overwrite)


def default_policies(task: str = ENV_ID) -> tuple[str, ...]:
    """Every shipped law preset of ``task``, in file order, then its shipped models: PPO, and
    on SimpleCarGoal-v0 also SAC + HER."""
    learned = [kind for kind in LEARNED if shipped_dir(kind, task) is not None]
    return (*(f"{CONTROLLER}:{name}" for name in load_presets(task=task)), *learned)


@dataclass(frozen=True)
class CompareConfig(ConfigFile):
    """One ``simplecar compare`` run. Loaded from YAML; flags override fields."""

    task: str = option(ENV_ID, f"the env id to compare on: {', '.join(TRAIN_TASK_IDS)}")
    episodes: int = option(1000, "episodes per policy; episode k is reset(seed=SEED + k)", ge=1)
    seed: int = option(
        0,
        "the first episode's seed, at most 2**63 - EPISODES (PPO training evaluates on other "
        "seeds)",
        ge=0,
    )
    policies: tuple[str, ...] = option(
        (),
        f"a policy spec, repeatable: {kinds_help()}; none given: every law preset and the "
        "shipped models, `ppo` and where one ships `sac`",
        flag="--policy",
        metavar="SPEC",
    )
    baseline: str = option(
        DEFAULT_BASELINE,
        f"reference of the paired time comparison, a policy spec as --policy's ({TUNED_SPEC} "
        "is added when in the set)",
        metavar="SPEC",
    )
    out: str = option("results", "output folder", metavar="DIR")
    env: str | dict[str, Any] | None = option(
        None, "EnvConfig YAML (in a YAML config: a path, a mapping or null)", metavar="YAML"
    )
    plots: bool = option(True, "write trajectories.png and time_to_goal.png", kind=flag)
    gif: bool = option(True, "write compare.gif", kind=flag)
    trajectory_panels: int = option(9, "start/goal pairs in trajectories.png", ge=1, le=MAX_PANELS)
    gif_episodes: int = option(
        2, "episodes in compare.gif, taken from those pairs", ge=1, le=MAX_PANELS
    )
    bootstrap_resamples: int = option(
        stats.BOOTSTRAP_RESAMPLES, "resamples per bootstrap interval", ge=1
    )
    bootstrap_seed: int = option(
        stats.BOOTSTRAP_SEED, "the bootstrap's RNG seed: same data, same intervals", ge=0
    )
    trust_pickle: bool = pickle_option()
    overwrite: bool = overwrite_option()

    _file_kind = "compare config"
    _cli_only = ("trust_pickle", "overwrite")

    def __post_init__(self) -> None:
        task_of(self.task)  # ValueError naming the valid ids
        super().__post_init__()  # every declared setting, in declaration order
        check_seed_range("CompareConfig.seed", self.seed, self.episodes)
        if isinstance(self.policies, str) or not isinstance(self.policies, (list, tuple)):
            raise ValueError(f"CompareConfig.policies must be a list, got {echo(self.policies)}")
        object.__setattr__(self, "policies", tuple(self.policies))
        specs = []
        for text in self.policies:
            try:
                specs.append(parse_policy_spec(text, self.task))
            except ValueError as exc:
                raise ValueError(f"CompareConfig.policies: {exc}") from None
        canonical = [s.spec for s in specs]
        twice = sorted({c for c in canonical if canonical.count(c) > 1})
        if twice:
            raise ValueError(f"CompareConfig.policies: {twice} given more than once")
        try:
            parse_policy_spec(self.baseline, self.task)
        except ValueError as exc:
            raise ValueError(f"CompareConfig.baseline: {exc}") from None
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise ValueError(f"CompareConfig.out must be a folder path, got {echo(self.out)}")
        object.__setattr__(self, "out", os.fspath(self.out))
        check_out_folder(self.out)
        object.__setattr__(
            self,
            "env",
            env_reference("CompareConfig.env", self.env, task_of(self.task).config_class),
        )

    # -- derived ----------------------------------------------------------------------------
    def env_config(self) -> EnvConfig:
        return resolve_config(self.env, task_of(self.task).config_class)

    def spec(self, text: str) -> PolicySpec:
        """``text`` parsed as a policy spec of this config's task."""
        return parse_policy_spec(text, self.task)

    @property
    def uses_default_policies(self) -> bool:
        return not self.policies

    def policy_specs(self) -> list[PolicySpec]:
        """The policies to compare, in order; the baseline is added first if not among them."""
        specs = [self.spec(p) for p in (self.policies or default_policies(self.task))]
        baseline = self.spec(self.baseline)
        if baseline.spec not in [s.spec for s in specs]:
            specs.insert(0, baseline)
        return specs

    def paired_references(self, specs: list[str]) -> list[str]:
        """What every policy is paired against: the baseline, then the tuned law if in ``specs``."""
        refs = [self.spec(self.baseline).spec]
        if TUNED_SPEC in specs and TUNED_SPEC not in refs:
            refs.append(TUNED_SPEC)
        return refs

    def resolved(self, specs: list[str], env_config: EnvConfig | None = None) -> CompareConfig:
        """What ran, self-contained: the env (``env_config``, default this config's) spelled
        out and the policies actually compared."""
        env = self.env_config() if env_config is None else env_config
        return replace(self, env=env.to_dict(), policies=tuple(specs))


# Every file a comparison may write: a folder holding any of them holds an earlier run.
ALL_FILES = (SUMMARY_JSON, SUMMARY_MD, EPISODES_NPZ, CONFIG_YAML, COMMAND_TXT, TRAJECTORIES_PNG,
             TIME_TO_GOAL_PNG, COMPARE_GIF)  # fmt: skip


def output_files(config: CompareConfig) -> list[str]:
    """The files a run of ``config`` writes into its folder."""
    files = [SUMMARY_JSON, SUMMARY_MD, EPISODES_NPZ, CONFIG_YAML, COMMAND_TXT]
    if config.plots:
        files += [TRAJECTORIES_PNG, TIME_TO_GOAL_PNG]
    if config.gif:
        files.append(COMPARE_GIF)
    return files


@dataclass(frozen=True)
class ComparePlan:
    """One compare run resolved from its :class:`CompareConfig`, once, before any work.

    Plain data: what :func:`~agents.evaluation.compare.runner.compare`, the report and the
    figures read instead of asking the config again.
    """

    config: CompareConfig  # the settings as given: episodes, seed, plots, bootstrap, …
    env_config: EnvConfig  # the env every policy drives
    out: Path  # the output folder
    specs: tuple[PolicySpec, ...]  # the policies that run, in order (baseline first if added)
    labels: tuple[str, ...]  # their names in tables and plots, one per spec, unique
    baseline: str  # the baseline's canonical spec
    paired_references: tuple[str, ...]  # what every policy is paired against: the baseline, …
    notes: tuple[str, ...]  # the shipped models missing from the default set, left out
    files: tuple[str, ...]  # the files the run writes into ``out``
    resolved: CompareConfig  # config.yaml: the env spelled out, the policies that run


def resolve(config: CompareConfig, say: Callable[[str], None] | None = None) -> ComparePlan:
    """``config`` resolved into the run it describes; ``say`` hears each note as it is found.

    The default set leaves out a shipped model that is missing (a note); any other missing
    model is refused here, before a model is loaded or the output folder is created.
    """
    env_config = config.env_config()
    out = Path(config.out)
    check_out_folder(out)  # again: the folder may have changed since the config was made
    check_fresh(out, overwrite=config.overwrite)  # a second run never writes over the first
    baseline = config.spec(config.baseline).spec
    specs: list[PolicySpec] = []
    notes: list[str] = []
    for spec in config.policy_specs():
        if spec.exists():
            specs.append(spec)
        elif spec.shipped and config.uses_default_policies and spec.spec != baseline:
            note = (
                f"note: shipped {spec.label} model not found at {spec.model_file}; comparing "
                f"without it (train one with `simplecar train`, or pass --policy {spec.kind}:PATH)"
            )
            notes.append(note)
            if say is not None:
                say(note)
        else:
            raise FileNotFoundError(
                f"{LABELS[spec.kind]} model not found: {spec.model_file} (policy {spec})"
            )
    canonical = [s.spec for s in specs]
    return ComparePlan(
        config=config,
        env_config=env_config,
        out=out,
        specs=tuple(specs),
        labels=tuple(unique_labels([s.label for s in specs])),
        baseline=baseline,
        paired_references=tuple(config.paired_references(canonical)),
        notes=tuple(notes),
        files=tuple(output_files(config)),
        resolved=config.resolved(canonical, env_config),
    )
