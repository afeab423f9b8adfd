"""The import paths of simplecar 0.3 and before, kept working: nothing else lives here.

0.4 put agents/ in layers (``agents.sb3``, ``agents.rl_zoo``, ``agents.policies``,
``agents.evaluation``). What named the old paths still works:

- model files: SB3 pickles a policy class by its import path, so a ``model.zip`` saved before
  names ``agents.ppo.networks.MirrorPolicy`` (or, before 0.2, ``agents.train_policy.…``), and
  its ``simplecar.json`` manifest names the same (:func:`current_path` reads those);
- rl-zoo's ``--conf-file agents.ppo.rl_zoo`` / ``agents.ppo.rl_zoo_tqc`` and
  ``python -m agents.ppo.rl_zoo SCRIPT``;
- ``python -m agents.compare`` (``agents.response``, ``agents.tune_law``, …) and imports such as
  ``from agents.controller import ProportionalDampingController``.

:func:`install` (run by ``import agents``) puts a finder in front of :data:`sys.meta_path`
that answers an old name with the module of its new one: the *same* module object, so a
class unpickled by either path is one class. The module stays its new self: its
``__spec__`` and ``__loader__`` are its own (so ``importlib.reload`` and
``importlib.resources.files`` work on it, by either name). ``python -m OLD`` runs the new
module's code as ``__main__``. :data:`OLD_PATHS` is the whole table. Nothing here imports the
new modules until an old name is asked for, so this module stands on the ground floor of
agents/.

What is answered, and what is not:

- only *modules* are: an old module name finds a module. A name that moved between modules
  or was renamed is not found under its old spelling, e.g. ``agents.specs.SHIPPED_MODEL_DIRS``,
  ``agents.controller.PRESETS_FILES``, or 0.3's kit names in ``simplecar_env.reach``
  (``OBS_DIM``, ``OBS_GOAL_DX``, …: now :mod:`simplecar_env.kernel`'s);
- an old module whose names moved to several new ones (``agents.controller``,
  ``agents.ppo.rl_zoo``) is answered by a module made here of their public names, rl-zoo's
  ``hyperparams`` mappings merged; ``python -m`` of it runs the last one named. Such a module
  is a *snapshot*: it holds the same objects, but ``mock.patch("agents.controller.X")``
  replaces its copy of the name only, never the function the real module's code calls (patch
  the new module's name instead).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from collections.abc import Sequence
from types import CodeType, ModuleType

__all__ = ["OLD_PATHS", "current_path", "install"]

# old module (and, for a package, everything under it) -> its module now, or the modules
# its names went to
OLD_PATHS: dict[str, str | tuple[str, ...]] = {
    "agents.ppo": "agents.sb3",
    # PPO's and SAC's entries in one --conf-file module, and `python -m` of rl-zoo scripts
    "agents.ppo.rl_zoo": ("agents.rl_zoo.ppo", "agents.rl_zoo.sac", "agents.rl_zoo"),
    "agents.ppo.rl_zoo_tqc": "agents.rl_zoo.tqc",
    "agents.train_policy": "agents.sb3.networks",  # pickles of model files saved before 0.2
    "agents.controller": (
        "agents.policies.gains",
        "agents.policies.analysis",
        "agents.policies.law",
        "agents.policies.potential",
        "agents.suite",
    ),
    "agents.specs": "agents.evaluation.specs",
    "agents.compare": "agents.evaluation.compare",
    "agents.benchmark": "agents.evaluation.benchmark",
    "agents.record": "agents.evaluation.record",
    "agents.response": "agents.evaluation.response",
    "agents.robustness": "agents.evaluation.robustness",
    "agents.robustness_plots": "agents.evaluation.robustness_plots",
    "agents.tune_law": "agents.experiments.tune_law",
}


def current_path(name: str) -> str:
    """``name`` (a module or a dotted name in one) spelt the current way; unchanged if it is
    not an old spelling: ``agents.ppo.networks.MirrorPolicy`` -> ``agents.sb3.networks.…``.
    (An old module whose names went to several is not renamed: its module is made here.)"""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        new = OLD_PATHS.get(".".join(parts[:k]))
        if isinstance(new, str):
            return ".".join([new, *parts[k:]])
        if new is not None:
            return name
    return name


def _merge(module: ModuleType, targets: tuple[str, ...]) -> None:
    """Fill ``module`` with the public names of ``targets``; ``hyperparams`` merged."""
    module.__doc__ = f"{module.__name__} of 0.3: its names are now in {', '.join(targets)}"
    hyperparams: dict[str, object] = {}
    for target in targets:
        real = importlib.import_module(target)
        names = getattr(real, "__all__", [n for n in vars(real) if not n.startswith("_")])
        vars(module).update({n: getattr(real, n) for n in names if hasattr(real, n)})
        hyperparams.update(getattr(real, "hyperparams", {}))
    if hyperparams:
        module.hyperparams = hyperparams  # type: ignore[attr-defined]


class _OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module name as its new module (see the module docstring)."""

    def __init__(self) -> None:
        # old name -> the new module's own __spec__, from create_module until exec_module
        # puts it back: between them the import system sets __spec__ to the old name's
        self._own: dict[str, importlib.machinery.ModuleSpec | None] = {}

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        merged = OLD_PATHS.get(fullname)
        if isinstance(merged, tuple):
            return importlib.machinery.ModuleSpec(fullname, self, loader_state=merged)
        new = current_path(fullname)
        if new == fullname:
            return None
        real = importlib.util.find_spec(new)
        if real is None:
            return None
        package = real.submodule_search_locations is not None
        spec = importlib.machinery.ModuleSpec(
            fullname, self, origin=real.origin, is_package=package, loader_state=new
        )
        if package:
            spec.submodule_search_locations = list(real.submodule_search_locations or ())
        return spec

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        if isinstance(spec.loader_state, tuple):
            return None  # a plain module, filled by exec_module
        module = importlib.import_module(spec.loader_state)  # the new module, as it is
        self._own[spec.name] = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """A merged module: its names (again, on a reload). A new module ran when it was
        imported: it only gets its own ``__spec__`` and ``__loader__`` back."""
        spec = module.__spec__
        if spec is None or spec.loader is not self:
            return
        if isinstance(spec.loader_state, tuple):
            _merge(module, spec.loader_state)
            return
        own = self._own.pop(spec.name, None)
        if own is not None:
            module.__spec__ = own
            if getattr(module, "__loader__", None) is self:  # never so today: kept if set
                module.__loader__ = own.loader

    def get_code(self, fullname: str) -> CodeType | None:
        """The new module's code: what ``python -m OLD`` runs as ``__main__``."""
        merged = OLD_PATHS.get(fullname)
        new = merged[-1] if isinstance(merged, tuple) else current_path(fullname)
        real = importlib.util.find_spec(new)
        if real is not None and real.submodule_search_locations is not None:
            real = importlib.util.find_spec(f"{new}.__main__")  # a package: its __main__
        loader = real.loader if real is not None else None
        if real is None or not isinstance(loader, importlib.abc.InspectLoader):
            raise ImportError(f"no code for {fullname}")
        return loader.get_code(real.name)


_FINDER = _OldPaths()


def install() -> None:
    """Answer the old names from now on (idempotent)."""
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)
