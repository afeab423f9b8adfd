"""Strict config files: one way to read YAML and refuse keys nobody asked for.

Every config dataclass of the project (EnvConfig, CarParams, the controller's Gains, the
train and compare configs) loads through these, so a typo is an error that names the key and
the file everywhere, instead of a value silently left at its default.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def check_keys(
    cls: type, data: Any, name: str, *, prefix: str = "", required: bool = False
) -> None:
    """Refuse ``data`` unless it is a mapping of ``cls``'s dataclass fields.

    ``name`` names the config in messages; ``prefix`` is prepended to reported keys (for
    nested sections, e.g. ``"ppo."``); ``required`` also refuses missing fields.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{name} must be a mapping, got {type(data).__name__}: {data!r}")
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(data) - set(known))
    valid = sorted(prefix + k for k in known)
    if unknown:
        raise ValueError(
            f"unknown {name} key(s) {[prefix + k for k in unknown]}; valid keys are {valid}"
        )
    if required:
        missing = [prefix + k for k in known if k not in data]
        if missing:
            raise ValueError(f"missing {name} key(s) {missing}; required keys are {valid}")


def read_yaml(path: str | os.PathLike[str], what: str) -> Any:
    """The parsed YAML of ``path`` (None for an empty file).

    Raises ``FileNotFoundError`` naming ``what`` and the path if it is missing, and
    ``ValueError`` naming the path if it is not valid YAML.
    """
    import yaml

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    try:
        with path.open() as fh:
            return yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None


def load_yaml(cls: type[T], path: str | os.PathLike[str], what: str) -> T:
    """``cls.from_dict`` of the YAML file ``path``; errors name the file."""
    data = read_yaml(path, what)
    try:
        return cls.from_dict({} if data is None else data)  # type: ignore[attr-defined, no-any-return]
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
