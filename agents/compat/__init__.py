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
class unpickled by either path is one class. ``python -m OLD`` runs the new module's code as
``__main__``. :data:`OLD_PATHS` is the whole table; an old module whose names moved to
several new ones is a re-export module here (:mod:`agents.compat.controller`,
:mod:`agents.compat.rl_zoo`).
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

# old module (and, for a package, everything under it) -> its module now
OLD_PATHS = {
    "agents.ppo": "agents.sb3",
    "agents.ppo.rl_zoo": "agents.compat.rl_zoo",  # PPO's and SAC's entries, as it served them
    "agents.ppo.rl_zoo_tqc": "agents.rl_zoo.tqc",
    "agents.train_policy": "agents.sb3.networks",  # pickles of model files saved before 0.2
    "agents.controller": "agents.compat.controller",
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
    not an old spelling: ``agents.ppo.networks.MirrorPolicy`` -> ``agents.sb3.networks.…``."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        new = OLD_PATHS.get(".".join(parts[:k]))
        if new is not None:
            return ".".join([new, *parts[k:]])
    return name


class _OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module name as its new module (see the module docstring)."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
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

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return importlib.import_module(spec.loader_state)  # the new module, as it is

    def exec_module(self, module: ModuleType) -> None:
        """Nothing: the new module ran when it was imported."""

    def get_code(self, fullname: str) -> CodeType | None:
        """The new module's code: what ``python -m OLD`` runs as ``__main__``."""
        real = importlib.util.find_spec(current_path(fullname))
        loader = real.loader if real is not None else None
        if real is None or not isinstance(loader, importlib.abc.InspectLoader):
            raise ImportError(f"no code for {fullname}")
        return loader.get_code(real.name)


_FINDER = _OldPaths()


def install() -> None:
    """Answer the old names from now on (idempotent)."""
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)
