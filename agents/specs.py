"""Policy specs: the strings ``simplecar compare`` and ``simplecar record`` take in ``--policy``.

| spec               | policy                                                           |
|--------------------|------------------------------------------------------------------|
| ``controller:NAME`` | the control law with the shipped preset NAME                   |
| ``controller``     | ``controller:critically_damped``                                 |
| ``ppo:PATH``       | a PPO model: a ``.zip``, or a folder with ``model.zip`` (and its  |
|                    | statistics), loaded by :class:`~agents.ppo.inference.PPOPolicy`   |
| ``ppo``            | the shipped model, ``agents/pretrained/``                        |

:func:`parse_policy_spec` checks a spec's syntax and preset name without loading anything;
:meth:`PolicySpec.load` builds the policy (for ``ppo``, this is when a missing file is found).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from agents.controller import DEFAULT_PRESET, load_presets
from agents.ppo.run import MODEL_FILE
from simplecar_env.config import EnvConfig
from simplecar_env.tasks import ENV_ID, task_of
from simplecar_env.validate import echo

__all__ = [
    "CONTROLLER",
    "DEFAULT_PRESET",
    "KINDS",
    "PPO",
    "SHIPPED_MODEL_DIR",
    "SHIPPED_MODEL_DIRS",
    "PolicySpec",
    "inference_threads",
    "parse_policy_spec",
    "unique_labels",
]

CONTROLLER = "controller"
PPO = "ppo"
KINDS = (CONTROLLER, PPO)
# Inside the package, so `ppo` means the same model from any working directory and install:
# SimpleCar-v0's at the top, each other task's in a folder of its own.
SHIPPED_MODEL_DIR = Path(str(resources.files("agents").joinpath("pretrained")))
SHIPPED_MODEL_DIRS = {
    "SimpleCar-v0": SHIPPED_MODEL_DIR,
    "SimpleCarArrive-v0": SHIPPED_MODEL_DIR / "arrive",
    "SimpleCarTour-v0": SHIPPED_MODEL_DIR / "tour",
    "SimpleCarObstacles-v0": SHIPPED_MODEL_DIR / "obstacles",
}


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec: what to load, and the name it goes by in tables and plots."""

    kind: str  # "controller" or "ppo"
    target: str  # the preset name, or the model path as given
    label: str  # display name: the preset name, "PPO", or "PPO (folder)"
    task: str = ENV_ID  # the env id it drives

    @property
    def spec(self) -> str:
        """The canonical spec string, ``kind:target`` (``ppo`` for the shipped model)."""
        return PPO if self.shipped else f"{self.kind}:{self.target}"

    @property
    def shipped(self) -> bool:
        """Whether this is the shipped PPO model (``ppo`` with no path)."""
        return self.kind == PPO and self.target == str(SHIPPED_MODEL_DIRS[self.task])

    @property
    def path(self) -> Path | None:
        """The PPO model path (a file or folder), None for a controller."""
        return Path(self.target) if self.kind == PPO else None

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

    def load(self, config: EnvConfig | None = None, *, trust_pickle: bool = False) -> Any:
        """The policy, with SB3's ``predict``. A missing PPO model raises FileNotFoundError.

        A PPO model is loaded as data only; ``trust_pickle`` also accepts the pickled files
        of older versions, which run code when loaded (see the README's Security section).
        """
        if self.kind == CONTROLLER:
            from agents.controller import make_controller

            return make_controller(self.target, self.task, config)
        from agents.ppo.inference import PPOPolicy

        policy = PPOPolicy.load(self.target, trust_pickle=trust_pickle)
        if policy.task != self.task:
            raise ValueError(
                f"{self.model_file}: this model was trained on {policy.task}, not {self.task}; "
                f"pass --task {policy.task}, or a model of {self.task}"
            )
        if config is not None:
            from simplecar_env.tasks import task_of as _task_of

            want = _task_of(self.task).obs_dim(config)
            got = policy.policy.observation_space.shape
            if got != (want,):
                raise ValueError(
                    f"{self.model_file}: this model takes observations of shape {got}, the env "
                    f"config compared on gives ({want},) (a num_rays of its own?); compare it "
                    "on the env config it was trained on"
                )
        return policy

    def __str__(self) -> str:
        return self.spec


def parse_policy_spec(text: str, task: str = ENV_ID) -> PolicySpec:
    """Parse ``controller[:NAME]`` or ``ppo[:PATH]`` for ``task``; bad specs raise ``ValueError``.

    The error names the valid kinds, or the valid presets for an unknown preset name. A preset
    is the task's (its own tuned gains), ``ppo`` alone the task's shipped model.
    """
    task = task_of(task).env_id
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"a policy spec must be a non-empty string, got {echo(text)}")
    kind, sep, target = text.strip().partition(":")
    kind = kind.strip().lower()
    target = target.strip()
    valid = "valid specs: controller[:PRESET], ppo[:PATH]"
    if kind not in KINDS:
        raise ValueError(f"unknown policy kind {echo(kind)} in {echo(text)}; {valid}")
    if sep and not target:
        raise ValueError(f"policy spec {echo(text)} has nothing after ':'; {valid}")
    if kind == CONTROLLER:
        name = target or DEFAULT_PRESET
        presets = list(load_presets(task=task))
        if name not in presets:
            raise ValueError(
                f"unknown controller preset {echo(name)} in {echo(text)}; "
                f"presets: {', '.join(presets)}"
            )
        return PolicySpec(CONTROLLER, name, name, task)
    shipped = SHIPPED_MODEL_DIRS[task]
    if not target or Path(target).resolve() == shipped:
        return PolicySpec(PPO, str(shipped), "PPO", task)
    return PolicySpec(PPO, target, f"PPO ({_short_name(target)})", task)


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
