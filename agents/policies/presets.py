"""Presets files: a YAML mapping of preset name -> one settings dataclass, read and checked.

The law's gains (:mod:`agents.policies.gains`) and the planner's settings
(:mod:`agents.policies.mpc`) are both kept so, shipped under ``agents/data/`` (read through the
package's resources, so a wheel has them) or given as a user's file.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from importlib import resources
from typing import TypeVar

from simplecar_env.configfile import ConfigFile, parse_yaml, read_yaml
from simplecar_env.validate import echo

__all__ = ["read_preset_file"]

T = TypeVar("T", bound=ConfigFile)


def read_preset_file(
    path: str | os.PathLike[str] | None,
    shipped: str,
    cls: type[T],
    file_kind: str,
    what: str,
    label: str,
) -> dict[str, T]:
    """Every preset of a presets YAML file (a mapping of preset name -> ``cls``'s fields),
    ``path`` or else the shipped file ``shipped`` (a path under ``agents/``, read through the
    package's resources), by name: the law's gains and the planner's settings alike. A
    preset's bad value is refused naming the file and the preset (``label`` NAME)."""
    if path is None:
        source = shipped
        text = resources.files("agents").joinpath(source.removeprefix("agents/")).read_text()
        data = parse_yaml(text, source)
    else:
        source = str(path)
        data = read_yaml(path, file_kind)
    if not isinstance(data, Mapping) or not data:
        raise ValueError(f"{source}: expected a mapping of preset name -> {what}, got {echo(data)}")
    presets = {}
    for name, values in data.items():
        try:
            presets[str(name)] = cls.from_dict(values)
        except ValueError as exc:
            raise ValueError(f"{source}: {label} {echo(name)}: {exc}") from None
    return presets
