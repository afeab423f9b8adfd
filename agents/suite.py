"""The task suite from the agents' side: what belongs to each task, found in one registry.

:mod:`simplecar_env.tasks` registers the tasks themselves; :data:`SUITE` says, per env id, what
the tools know of each (:class:`SuiteEntry`): the law that drives it and its presets file, the
shipped models, the benchmark's lower bound and the train configs. Every tool looks these up
here (:func:`suite_entry`), never in tables of env ids, so a task registered in the env without
an entry still runs everywhere with the defaults: the reach law on SimpleCar-v0's presets, no
shipped model, no lower bound. Adding a task is its env module plus, if it has any of those,
one entry here.

A goal-conditioned task (:data:`~simplecar_env.tasks.GOAL_TASKS`) is driven by its Box task's
law and presets and by its Box task's PPO (:func:`law_entry`); its own entry holds only its own
models (SAC + HER on SimpleCarGoal-v0).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from agents import bounds
from agents.evaluate import EvalResult, OnGoalTask
from agents.policies.gains import PRESETS_DIR, Gains, pick_preset, read_presets
from agents.policies.law import ProportionalDampingController
from agents.policies.mpc import (
    DEFAULT_PLANNER_PRESET,
    Planner,
    SceneFn,
    obstacles_scene,
    reach_scene,
    read_planner_presets,
    tour_scene,
)
from agents.policies.potential import PotentialFieldController
from simplecar_env.config import EnvConfigLike, resolve_config
from simplecar_env.tasks import ENV_ID, base_task, task_of

__all__ = [
    "SHIPPED_MODEL_DIR",
    "SUITE",
    "LowerBound",
    "SuiteEntry",
    "law_entry",
    "load_gains",
    "load_presets",
    "make_controller",
    "make_planner",
    "named_models",
    "shipped_dir",
    "shipped_label",
    "suite_entry",
]

# Inside the package, so `ppo` means the same model from any working directory and install:
# SimpleCar-v0's at the top, each other task's in a folder of its own.
SHIPPED_MODEL_DIR = Path(str(resources.files("agents").joinpath("pretrained")))

# (the task's env config, an evaluation) -> (fewest steps per episode, how they were counted)
LowerBound = Callable[[Any, EvalResult], tuple[np.ndarray, str]]


@dataclass(frozen=True)
class SuiteEntry:
    """What the tools know of one task; every field has the default of a task without one."""

    law: type[ProportionalDampingController] = ProportionalDampingController
    presets: str | None = None  # the shipped presets file (default: the law's own, law.presets)
    # The shipped models by policy kind ("ppo", "sac", "tqc"): the folder, and the label
    # each goes by where it is not the kind's plain one ("SAC + HER").
    models: Mapping[str, Path] = field(default_factory=dict)
    labels: Mapping[str, str] = field(default_factory=dict)
    # Shipped models beside the task's own, by (kind, name): the spec ``kind:name``, its
    # folder and label. A folder of that name in the working directory is ``kind:./name``.
    named: Mapping[tuple[str, str], tuple[Path, str]] = field(default_factory=dict)
    lower_bound: LowerBound | None = None  # the benchmark's bound on the time to goal
    train_configs: tuple[str, ...] = ()  # the task's configs/*.yaml for ``simplecar train``
    # What the planner (``mpc``) reads of an episode from the car rows (targets, obstacles),
    # and its preset in agents/data/planner.yaml that ``mpc`` alone means on this task.
    planner_scene: SceneFn = reach_scene
    planner_preset: str = DEFAULT_PLANNER_PRESET

    @property
    def presets_file(self) -> str:
        """The shipped presets file, as a path under the project root (``agents/data/…``)."""
        return self.presets or self.law.presets


SUITE: dict[str, SuiteEntry] = {
    "SimpleCar-v0": SuiteEntry(
        models={"ppo": SHIPPED_MODEL_DIR},
        lower_bound=bounds.straight_line,
        train_configs=("configs/ppo.yaml",),
        planner_preset="quick",  # as fast as default here, at a quarter of its cost
    ),
    "SimpleCarArrive-v0": SuiteEntry(
        presets=f"{PRESETS_DIR}/controller_arrive.yaml",
        models={"ppo": SHIPPED_MODEL_DIR / "arrive"},
        named={("ppo", "robust"): (SHIPPED_MODEL_DIR / "robust", "PPO (robust)")},
        lower_bound=bounds.straight_line_to_a_stop,
        train_configs=("configs/ppo_arrive.yaml", "configs/ppo_robust.yaml"),
        planner_preset="quick",
    ),
    "SimpleCarTour-v0": SuiteEntry(
        presets=f"{PRESETS_DIR}/controller_tour.yaml",
        models={"ppo": SHIPPED_MODEL_DIR / "tour"},
        lower_bound=bounds.polyline,
        train_configs=("configs/ppo_tour.yaml",),
        planner_scene=tour_scene,
        planner_preset="long",  # a tour's turns need the longer look ahead
    ),
    "SimpleCarObstacles-v0": SuiteEntry(
        law=PotentialFieldController,
        models={"ppo": SHIPPED_MODEL_DIR / "obstacles"},
        lower_bound=bounds.straight_line,  # obstacles ignored too
        train_configs=("configs/ppo_obstacles.yaml",),
        planner_scene=obstacles_scene,
    ),
    "SimpleCarGoal-v0": SuiteEntry(
        models={"sac": SHIPPED_MODEL_DIR / "goal"},
        labels={"sac": "SAC + HER"},
        train_configs=("configs/sac_her.yaml", "configs/tqc_her.yaml"),
    ),
}
DEFAULT = SuiteEntry()


def suite_entry(task: str) -> SuiteEntry:
    """``task``'s entry (the defaults for a registered task without one); ``ValueError`` for
    an env id that is not registered."""
    task_of(task)
    return SUITE.get(task, DEFAULT)


def law_entry(task: str) -> SuiteEntry:
    """The entry whose law and presets drive ``task``: its Box task's for a goal task."""
    return suite_entry(base_task(task))


def shipped_dir(kind: str, task: str) -> Path | None:
    """The shipped model folder of ``kind`` for ``task`` (a goal task's PPO: its Box task's)."""
    if kind == "ppo":
        return law_entry(task).models.get(kind)
    return suite_entry(task).models.get(kind)


def shipped_label(kind: str, task: str) -> str | None:
    """The label of ``task``'s shipped ``kind`` model, where it is not the kind's plain one."""
    return suite_entry(task).labels.get(kind)


def named_models(task: str | None = None) -> dict[tuple[str, str], tuple[str, Path, str]]:
    """The named shipped models, by (kind, name): (the task each drives, its folder, label);
    only ``task``'s if given."""
    return {
        key: (own, folder, label)
        for own, entry in SUITE.items()
        for key, (folder, label) in entry.named.items()
        if task is None or own == task
    }


def load_presets(
    path: str | os.PathLike[str] | None = None, task: str = ENV_ID
) -> dict[str, Gains]:
    """Every preset of a controller YAML file (default: the task's shipped presets), by name."""
    return read_presets(path, law_entry(task).presets_file)


def load_gains(name: str, path: str | os.PathLike[str] | None = None, task: str = ENV_ID) -> Gains:
    """The preset ``name`` of a controller YAML file; unknown names list the available ones."""
    return pick_preset(name, load_presets(path, task))


def make_controller(
    name: str,
    task: str = ENV_ID,
    config: EnvConfigLike = None,
    path: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> ProportionalDampingController:
    """The preset ``name`` of ``task``'s law (of the presets file ``path``, default the shipped
    one): the law its suite entry names, on a goal task its Box task's law on that observation."""
    gains = load_gains(name, path, task=task)
    law = law_entry(task).law(gains, resolve_config(config, task_of(task).config_class), **kwargs)
    if task_of(task).dict_observation:  # a goal task: its Box task's law, on that observation
        return OnGoalTask(law)  # type: ignore[return-value]  # it drives like the law
    return law


def make_planner(
    name: str, task: str = ENV_ID, path: str | os.PathLike[str] | None = None
) -> Planner:
    """The planner with preset ``name`` of a planner presets file (default the shipped
    ``agents/data/planner.yaml``), reading ``task``'s episodes as its suite entry says (a goal
    task: its Box task's, driving from that observation)."""
    presets = read_planner_presets(path)
    if name not in presets:
        raise ValueError(
            f"unknown planner preset {name!r} in {path or 'the shipped planner.yaml'}; "
            f"available: {sorted(presets)}"
        )
    planner = Planner(presets[name], law_entry(task).planner_scene, name, task_of(task).env_id)
    if task_of(task).dict_observation:
        return OnGoalTask(planner)  # type: ignore[return-value]  # it drives like the planner
    return planner
