"""The optional dependencies: which extra brings each, and one line when one is missing or broken.

The core install (``pip install simplecar``) is the env alone; the tools need extras
(``pyproject.toml``'s ``[project.optional-dependencies]``). Each command names the packages it
cannot start without (:data:`agents.cli.SUBCOMMANDS`), and :func:`require` imports them before
the work starts. A package that is absent, or installed but failing to import (a wheel built
for another numpy, a dependency pinned against a newer pandas), becomes one
:class:`MissingExtraError` naming the package, its extra and what to run,
never a traceback. ``tests/agents/test_extras.py`` holds :data:`EXTRAS` and ``pyproject.toml``'s
extras to each other, both ways.
"""

from __future__ import annotations

import importlib
import re

__all__ = ["EXTRAS", "MissingExtraError", "extra_of", "missing_extra", "require"]

# top-level module -> (its distribution on PyPI, the extra that installs it)
EXTRAS: dict[str, tuple[str, str]] = {
    "torch": ("torch", "train"),
    "stable_baselines3": ("stable-baselines3", "train"),
    "sb3_contrib": ("sb3-contrib", "train"),
    "matplotlib": ("matplotlib", "train"),
    "rich": ("rich", "train"),
    "tqdm": ("tqdm", "train"),
    "tensorboard": ("tensorboard", "train"),
    "pygame": ("pygame-ce", "render"),
    "cv2": ("opencv-python", "render"),
    "imageio": ("imageio", "video"),
    "imageio_ffmpeg": ("imageio", "video"),  # imageio[ffmpeg] brings it
    "moviepy": ("moviepy", "video"),
    "optuna": ("optuna", "experiments"),
    "optuna_dashboard": ("optuna-dashboard", "experiments"),
    "psycopg": ("psycopg", "experiments"),
}


class MissingExtraError(ImportError):
    """An optional package a command needs is missing or fails to import."""


def extra_of(module: str) -> tuple[str, str] | None:
    """``(distribution, extra)`` of ``module`` or of its top-level package; None if not ours."""
    return EXTRAS.get(module.split(".")[0])


def _missing(module: str) -> str:
    found = extra_of(module)
    if found is None:
        return f"{module.split('.')[0]} is not installed"
    dist, extra = found
    return f"{dist} (the '{extra}' extra) is not installed: pip install 'simplecar[{extra}]'"


def missing_extra(exc: ModuleNotFoundError) -> MissingExtraError | None:
    """The one-line error for a ``ModuleNotFoundError`` of an optional package, else None."""
    name = exc.name or ""
    if extra_of(name) is None:
        return None
    return MissingExtraError(_missing(name))


def require(modules: tuple[str, ...]) -> None:
    """Import each of ``modules`` now; the first missing or broken one is a
    :class:`MissingExtraError` naming its extra (a broken one with its error's first line)."""
    for module in modules:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.split(".")[0] == module.split(".")[0]:  # it, not a dependency
                raise MissingExtraError(_missing(module)) from None
            raise MissingExtraError(_broken(module, exc)) from None
        except Exception as exc:  # noqa: BLE001 - any failure inside a third-party import
            raise MissingExtraError(_broken(module, exc)) from None


def _broken(module: str, exc: BaseException) -> str:
    # Reinstalling resolves the same versions, so it would not mend a conflict such as arch 7
    # on pandas 3; pip check names the package whose pins the install breaks.
    found = extra_of(module)
    what = f"{found[0]} (the '{found[1]}' extra)" if found else module.split(".")[0]
    return (
        f"{what} is installed but fails to import ({_first_line(exc)}): `pip check` names "
        "the conflicting versions; upgrade or pin the package it names"
    )


def _first_line(exc: BaseException) -> str:
    text = re.sub(r"\s+", " ", str(exc).strip().splitlines()[0] if str(exc).strip() else "")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
