"""Policy specs: the strings ``simplecar compare`` and ``simplecar record`` take in ``--policy``.

| spec               | policy                                                           |
|--------------------|------------------------------------------------------------------|
| ``controller:NAME`` | the control law with the shipped preset NAME                   |
| ``controller``     | ``controller:critically_damped``                                 |
| ``controller:FILE`` | a preset of a presets YAML file (``FILE.yaml:NAME``, or the     |
|                    | file's only preset), e.g. ``simplecar tune``'s ``best.yaml``      |
| ``ppo:PATH``       | a PPO model: a ``.zip``, or a folder with ``model.zip`` (and its  |
|                    | statistics), loaded by :class:`~agents.sb3.inference.PPOPolicy`   |
| ``ppo``            | the task's shipped model, ``agents/pretrained/``                 |
| ``sac:PATH``,      | a SAC or TQC model (``simplecar train --algo sac|tqc``), loaded   |
| ``tqc:PATH``       | the same way, as data                                            |
| ``sac``            | the shipped SAC + HER model of SimpleCarGoal-v0,                 |
|                    | ``agents/pretrained/goal/``                                      |
| ``ppo:robust``     | the shipped PPO of SimpleCarArrive-v0 trained on randomized cars |
|                    | (``configs/ppo_robust.yaml``), ``agents/pretrained/robust/``     |
| ``mpc:NAME``       | the sampling planner with preset NAME of ``agents/data/planner.yaml`` |
|                    | (``mpc`` alone: the task's preset, its :mod:`agents.suite` entry's |
|                    | ``planner_preset``; ``mpc:FILE.yaml[:NAME]`` a file's);          |
|                    | privileged: it reads the car, goal, waypoints and obstacles from  |
|                    | the env (:mod:`agents.policies.mpc`)                              |

On a goal-conditioned task (SimpleCarGoal-v0, SimpleCarArriveGoal-v0) a preset and ``ppo``
are those of its Box task (:data:`~simplecar_env.tasks.GOAL_BASE`), driving from
``obs["observation"]``, which is that task's observation (:class:`~agents.evaluate.OnGoalTask`).

:func:`parse_policy_spec` checks a spec's syntax and preset name, reading no model (only a
presets file: a preset is looked up by name);
:meth:`PolicySpec.check` reads a model's manifest (a missing file, a file of no model, a model of
another kind or task are refused there, without torch); :meth:`PolicySpec.load` builds the
policy.
"""

from __future__ import annotations

import os
import sys
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from agents import suite
from agents.evaluate import OnGoalTask
from agents.layouts import MODEL_FILE
from agents.policies.gains import DEFAULT_PRESET
from agents.policies.mpc import read_planner_presets
from agents.suite import load_presets, make_controller, make_planner, shipped_dir
from simplecar_env.config import EnvConfig
from simplecar_env.tasks import ENV_ID, GOAL_BASE, task_of
from simplecar_env.validate import echo

__all__ = [
    "CONTROLLER",
    "DEFAULT_PRESET",
    "KINDS",
    "LEARNED",
    "MPC",
    "PPO",
    "SAC",
    "TQC",
    "PolicySpec",
    "inference_threads",
    "kinds_help",
    "named_models",
    "parse_policy_spec",
    "shared_config",
    "spec_forms",
    "unique_labels",
]

CONTROLLER = "controller"
PPO = "ppo"
SAC = "sac"
TQC = "tqc"
MPC = "mpc"  # the planner: privileged, it plans in the env (agents.policies.mpc)
LEARNED = (PPO, SAC, TQC)  # the kinds that load a model file (TrainConfig.algo)
KINDS = (CONTROLLER, *LEARNED, MPC)
LABELS = {PPO: "PPO", SAC: "SAC", TQC: "TQC", MPC: "MPC"}
# What follows ``kind:`` in a spec, per kind; a kind not named here takes a model PATH. Every
# command's --policy help and the parser's error list the kinds from KINDS through
# :func:`spec_forms`, so a kind added to KINDS (and here) shows up in all of them.
TARGETS = {CONTROLLER: "PRESET", MPC: "PRESET"}


def spec_forms(kinds: Sequence[str] | None = None) -> str:
    """The spec forms of ``kinds`` (default every kind), for help texts and errors:
    ``controller[:PRESET], ppo[:PATH], sac[:PATH], tqc[:PATH], mpc[:PRESET]``."""
    return ", ".join(f"{kind}[:{TARGETS.get(kind, 'PATH')}]" for kind in kinds or KINDS)


def kinds_help() -> str:
    """What a --policy flag's help says of its specs: every kind, and a kind alone."""
    return f"{spec_forms()}; a kind alone is its default preset or the task's shipped model"


# The shipped models, their folders and labels, are each task's agents.suite entry's.


def named_models(task: str) -> list[tuple[str, str]]:
    """(kind, name) of the named shipped models of ``task``, for specs ``kind:name``."""
    return list(suite.named_models(task))


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec: what to load, and the name it goes by in tables and plots."""

    kind: str  # "controller", "ppo", "sac", "tqc" or "mpc"
    target: str  # the preset name (a file's: FILE:NAME), or the model path as given
    label: str  # display name: the preset name, "PPO", "PPO (folder)" (SAC, TQC alike), "MPC"
    task: str = ENV_ID  # the env id it drives

    @property
    def spec(self) -> str:
        """The canonical spec string, ``kind:target`` (``ppo``, ``sac`` for a shipped model,
        ``ppo:robust`` for a named one)."""
        if self.shipped:
            return self.kind
        for (kind, name), (_, folder, _) in suite.named_models().items():
            if kind == self.kind and self.target == str(folder):
                return f"{kind}:{name}"
        return f"{self.kind}:{self.target}"

    @property
    def learned(self) -> bool:
        """Whether it loads a trained model (PPO, SAC, TQC), not a control-law preset."""
        return self.kind in LEARNED

    @property
    def shipped(self) -> bool:
        """Whether this is a shipped model (``ppo`` or ``sac`` with no path)."""
        shipped = shipped_dir(self.kind, self.task) if self.learned else None
        return shipped is not None and self.target == str(shipped)

    @property
    def path(self) -> Path | None:
        """The model path (a file or folder), None for a controller or the planner."""
        return Path(self.target) if self.learned else None

    @property
    def model_file(self) -> Path | None:
        """The model ``.zip`` a PPO spec loads: ``PATH`` or ``PATH/model.zip``."""
        path = self.path
        if path is None:
            return None
        # As PPOPolicy.load resolves it; the shipped model is a folder even before it exists.
        return path / MODEL_FILE if path.is_dir() or self.shipped else path

    def exists(self) -> bool:
        """False only for a PPO spec whose model file is missing."""
        model = self.model_file
        return model is None or model.is_file()

    def check(self, config: EnvConfig | None = None, *, trust_pickle: bool = False) -> None:
        """Refuse now, without loading it, a model this spec cannot drive its task with.

        A missing file (``FileNotFoundError``), one that is not a model archive, or a model of
        another kind or task, or (given the ``config`` it will be driven on) of another
        observation shape: ``ValueError`` naming the file and the spec's kind. Reads only the
        model's manifest, no torch: commands check every policy this way before they load
        one, build an env or create their output folder. A controller passes. A file with no
        manifest passes with ``trust_pickle`` (only unpickling it tells what it is), and is
        refused without it, as :meth:`load` would.
        """
        if not self.learned:
            return
        from agents.sb3.model_io import UntrustedFileError, load_manifest

        model = self.model_file
        assert model is not None
        label = LABELS[self.kind]
        if not model.is_file():
            raise FileNotFoundError(f"{label} model not found: {model} (policy {self})")
        if not zipfile.is_zipfile(model):
            raise ValueError(f"{model} is not a {label} model file (not a zip archive)")
        try:
            manifest = load_manifest(model)
        except UntrustedFileError:
            if trust_pickle:
                return
            raise
        except (ValueError, FileNotFoundError) as exc:
            raise _relabelled(exc, self.kind) from None
        trained = manifest.config
        self._check_trained(
            trained.algo,
            trained.task,
            lambda: trained.task_spec.spaces(trained.env_config())[0],
            config,
        )

    def load(self, config: EnvConfig | None = None, *, trust_pickle: bool = False) -> Any:
        """The policy, with SB3's ``predict``. A missing model raises FileNotFoundError.

        A model is loaded as data only; ``trust_pickle`` also accepts the pickled PPO files
        of older versions, which run code when loaded (docs/security.md).
        A model of a goal task's Box task drives it through :class:`~agents.evaluate.OnGoalTask`.
        Everything :meth:`check` refuses is refused before torch is imported.
        """
        if self.kind == CONTROLLER:
            file, name = _preset_file(self.target)
            if file is not None:
                return make_controller(str(name), self.task, config, path=file)
            return make_controller(self.target, self.task, config)
        if self.kind == MPC:
            file, name = _preset_file(self.target)
            if file is not None:
                return make_planner(str(name), self.task, path=file)
            return make_planner(self.target, self.task)
        self.check(config, trust_pickle=trust_pickle)
        from agents.sb3.inference import PPOPolicy

        try:
            policy = PPOPolicy.load(self.target, trust_pickle=trust_pickle)
        except (ValueError, FileNotFoundError) as exc:
            raise _relabelled(exc, self.kind) from None
        # Again on what was loaded: a pickled file had no manifest to check first.
        self._check_trained(policy.algo, policy.task, lambda: policy.policy.observation_space,
                            config)  # fmt: skip
        return policy if policy.task == self.task else OnGoalTask(policy)

    def _check_trained(
        self, algo: str, task: str, observation_space: Any, config: EnvConfig | None
    ) -> None:
        """Refuse a model of ``algo`` trained on ``task`` that this spec cannot drive with.

        ``observation_space()`` gives the model's; it is compared with the one ``config``
        makes (when given), so a model of another ``num_rays``, say, is named."""
        if algo != self.kind:
            raise ValueError(
                f"{self.model_file}: this is a {LABELS[algo]} model, not "
                f"{LABELS[self.kind]}; pass it as {algo}:{self.target}"
            )
        base = GOAL_BASE.get(self.task)
        if task != self.task and task != base:
            raise ValueError(
                f"{self.model_file}: this model was trained on {task}, not {self.task}; "
                f"pass --task {task}, or a model of {self.task}"
            )
        if config is not None:
            own_task = task_of(task)
            own = config if task == self.task else shared_config(config, own_task)
            want = own_task.spaces(own)[0]
            got = observation_space()
            if _shapes(got) != _shapes(want):
                raise ValueError(
                    f"{self.model_file}: this model takes observations of shape {_shapes(got)}, "
                    f"the env config compared on gives {_shapes(want)} (a num_rays or lookahead "
                    "of its own?); compare it on the env config it was trained on"
                )

    def __str__(self) -> str:
        return self.spec


def _relabelled(exc: BaseException, kind: str) -> BaseException:
    """``exc`` naming the model kind the spec gave: the loader calls every model file a PPO
    one (PPO came first), and "corrupt PPO model file" misleads about a ``tqc:`` spec."""
    text = str(exc)
    if kind == PPO or not text.startswith("PPO model"):
        return exc
    return type(exc)(LABELS[kind] + text[len("PPO") :])


def _shapes(space: Any) -> Any:
    """A space's shape, or a Dict's shapes by key."""
    parts = getattr(space, "spaces", None)
    if isinstance(parts, dict):
        return {k: v.shape for k, v in parts.items()}
    return space.shape


def shared_config(config: EnvConfig, task: Any) -> EnvConfig:
    """``config`` as ``task``'s config class: a goal task's as its Box task's, for a model of
    the Box task; ``config`` itself if it is of that class.

    The fields they share carry over, except the reward's (a goal task has its own reward,
    and a trained policy acts the same whatever it is paid): those keep ``task``'s defaults.
    """
    from dataclasses import fields

    from simplecar_env.goal import ARRIVE_UNUSED_FIELDS, UNUSED_FIELDS

    if type(config) is task.config_class:
        return config
    reward = {*UNUSED_FIELDS, *ARRIVE_UNUSED_FIELDS, "out_of_bounds_penalty"}
    names = {f.name for f in fields(task.config_class)} - reward
    return task.config_class(**{k: v for k, v in vars(config).items() if k in names})


def parse_policy_spec(text: str, task: str = ENV_ID) -> PolicySpec:
    """Parse a spec of one of :data:`KINDS` (:func:`spec_forms`: ``controller[:NAME]``,
    ``ppo[:PATH]``, ``sac[:PATH]``, ``tqc[:PATH]``, ``mpc[:NAME]``) for ``task``; bad specs
    raise ``ValueError``.

    The error names the valid kinds, or the valid presets for an unknown preset name. A preset
    is the task's (its own tuned gains), ``ppo`` or ``sac`` alone the task's shipped model.
    """
    task = task_of(task).env_id
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"a policy spec must be a non-empty string, got {echo(text)}")
    kind, sep, target = text.strip().partition(":")
    kind = kind.strip().lower()
    target = target.strip()
    valid = f"valid specs: {spec_forms()}"
    if kind not in KINDS:
        raise ValueError(f"unknown policy kind {echo(kind)} in {echo(text)}; {valid}")
    if sep and not target:
        raise ValueError(f"policy spec {echo(text)} has nothing after ':'; {valid}")
    if kind == MPC:
        return _planner_spec(text, target, task)
    if kind == CONTROLLER:
        read = partial(load_presets, task=task)
        file, name = _preset_target(kind, text, target, read, DEFAULT_PRESET)
        if file is not None:
            return PolicySpec(CONTROLLER, f"{file}:{name}", f"{name} ({Path(file).name})", task)
        return PolicySpec(CONTROLLER, name, name, task)
    shipped = shipped_dir(kind, task)
    if not target and shipped is None:
        raise ValueError(
            f"no {LABELS[kind]} model ships for {task}; pass {kind}:PATH (a model of "
            "`simplecar train`)"
        )
    if not target or (shipped is not None and Path(target).resolve() == shipped):
        label = suite.shipped_label(kind, task) or LABELS[kind]
        return PolicySpec(kind, str(shipped), label, task)
    named_shipped = suite.named_models()
    named = named_shipped.get((kind, target)) or next(
        (v for (k, _), v in named_shipped.items() if k == kind and Path(target).resolve() == v[1]),
        None,
    )  # by its name, or by its folder's path: one model, one spec
    if named is not None:
        own, folder, label = named
        if task != own and GOAL_BASE.get(task) != own:
            raise ValueError(
                f"{kind}:{target} is the shipped model of {own}; pass --task {own} (a folder "
                f"named {target} here is {kind}:./{target})"
            )
        return PolicySpec(kind, str(folder), label, task)
    return PolicySpec(kind, target, f"{LABELS[kind]} ({_short_name(target)})", task)


def _planner_spec(text: str, target: str, task: str) -> PolicySpec:
    """``mpc[:NAME]`` or ``mpc:FILE.yaml[:NAME]``: a planner preset, checked by name."""
    own = suite.law_entry(task).planner_preset  # what ``mpc`` alone means on this task
    file, name = _preset_target(MPC, text, target, read_planner_presets, own)
    if file is not None:
        return PolicySpec(MPC, f"{file}:{name}", f"MPC {name} ({Path(file).name})", task)
    label = LABELS[MPC] if name == own else f"MPC ({name})"
    return PolicySpec(MPC, name, label, task)


def _preset_target(
    kind: str, text: str, target: str, read: Any, default: str
) -> tuple[str | None, str]:
    """(file or None, preset name) of a preset kind's target (``NAME``, ``FILE.yaml[:NAME]``,
    nothing: ``default``), checked against what ``read(file)`` (None: the shipped presets)
    holds; a missing or bad file is named by ``read``. The law's and the planner's alike."""
    noun = "planner preset" if kind == MPC else "preset"
    file, name = _preset_file(target)
    presets = list(read(file))
    if file is None:
        name = target or default
        if name not in presets:
            raise ValueError(
                f"unknown {'planner' if kind == MPC else 'controller'} preset {echo(name)} in "
                f"{echo(text)}; presets: {', '.join(presets)}"
            )
        return None, name
    if name is None and len(presets) != 1:
        raise ValueError(
            f"{echo(text)}: {file} holds {len(presets)} {noun}s; name one, "
            f"{kind}:{file}:NAME, NAME one of {', '.join(presets)}"
        )
    name = presets[0] if name is None else name
    if name not in presets:
        raise ValueError(f"no {noun} {echo(name)} in {file}; its presets: {', '.join(presets)}")
    return file, name


PRESET_SUFFIXES = (".yaml", ".yml")


def _preset_file(target: str) -> tuple[str | None, str | None]:
    """(file, preset name or None) of a ``controller:FILE[:NAME]`` target; (None, None) for a
    shipped preset's name. A file is a path ending in .yaml or .yml."""
    head, sep, name = target.rpartition(":")
    if sep and head.lower().endswith(PRESET_SUFFIXES):  # FILE:NAME, whatever NAME ends in
        return head, name.strip() or None
    if target.lower().endswith(PRESET_SUFFIXES):
        return target, None
    return None, None


def _short_name(target: str) -> str:
    """A model's name for labels: its folder for ``…/model.zip`` or a folder, else its stem."""
    path = Path(os.path.normpath(target))
    if path.suffix == ".zip" and path.stem != "model":
        return path.stem
    if path.suffix == ".zip":
        path = path.parent
    return path.name or str(path)


def unique_labels(labels: Sequence[str]) -> list[str]:
    """``labels`` with repeats told apart: ``PPO``, ``PPO #2`` (a policy beside itself)."""
    seen: dict[str, int] = {}
    out = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        out.append(label if seen[label] == 1 else f"{label} #{seen[label]}")
    return out


@contextmanager
def inference_threads(threads: int = 1) -> Iterator[None]:
    """Run torch with ``threads`` intra-op threads inside the block, then restore the count.

    The policy MLP is tiny: on (1000, 8) batches one thread takes ~0.7 ms a call, while two
    threads on a busy 2-core machine spin against each other for ~35 ms. No-op without torch.
    """
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)
