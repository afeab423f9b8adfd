"""Strict config files: one way to read YAML, and one base for every config dataclass.

Every config dataclass of the project (EnvConfig, CarParams, the controller's Gains, the
train and compare configs) derives from :class:`ConfigFile`, so a typo is an error that names
the key and the file everywhere, instead of a value silently left at its default, and every
config writes the same plain YAML.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from simplecar_env.validate import echo

T = TypeVar("T", bound="ConfigFile")


def check_keys(
    cls: type, data: Any, name: str, *, prefix: str = "", required: bool = False
) -> None:
    """Refuse ``data`` unless it is a mapping of ``cls``'s dataclass fields.

    ``name`` names the config in messages; ``prefix`` is prepended to reported keys (for
    nested sections, e.g. ``"ppo."``); ``required`` also refuses missing fields.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{name} must be a mapping, got {type(data).__name__}: {echo(data)}")
    known = [f.name for f in fields(cls) if f.init]
    unknown = sorted(set(map(str, data)) - set(known))
    valid = sorted(prefix + k for k in known)
    if unknown:
        raise ValueError(
            f"unknown {name} key(s) {echo([prefix + k for k in unknown])}; valid keys are {valid}"
        )
    if required:
        missing = [prefix + k for k in known if k not in data]
        if missing:
            raise ValueError(f"missing {name} key(s) {missing}; required keys are {valid}")


def parse_yaml(text: str, source: str) -> Any:
    """The parsed YAML ``text`` (None if empty); ``ValueError`` naming ``source`` if invalid."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"{source}: not valid YAML: {exc}") from None


def read_yaml(path: str | os.PathLike[str], what: str) -> Any:
    """The parsed YAML of ``path`` (None for an empty file).

    Raises ``FileNotFoundError`` naming ``what`` and the path if it is missing, and
    ``ValueError`` naming the path if it is not valid YAML.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    return parse_yaml(path.read_text(), str(path))


def load_yaml(cls: type[T], path: str | os.PathLike[str], what: str) -> T:
    """``cls.from_dict`` of the YAML file ``path``; errors name the file."""
    data = read_yaml(path, what)
    try:
        return cls.from_dict({} if data is None else data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def plain(value: Any) -> Any:
    """``value`` with tuples turned into lists, recursively: what ``yaml.safe_dump`` writes."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


class ConfigFile:
    """Base of the frozen config dataclasses: strict mappings and YAML in, plain data out.

    Subclasses may set ``_config_name`` (how messages name them; default the class name),
    ``_key_prefix`` (a nested section's dotted prefix, e.g. ``"ppo."``), ``_required_keys``
    (refuse missing keys too) and ``_file_kind`` (what a missing file is called).
    """

    _config_name: ClassVar[str] = ""
    _key_prefix: ClassVar[str] = ""
    _required_keys: ClassVar[bool] = False
    _file_kind: ClassVar[str] = "config file"

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain data (lists, dicts, numbers, strings)."""
        return plain(asdict(self))  # type: ignore[call-overload, no-any-return]

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any]) -> T:
        """Build from a mapping; unknown (and, if required, missing) keys are refused."""
        check_keys(
            cls,
            data,
            cls._config_name or cls.__name__,
            prefix=cls._key_prefix,
            required=cls._required_keys,
        )
        return cls(**dict(data))

    @classmethod
    def from_yaml(cls: type[T], path: str | os.PathLike[str]) -> T:
        return load_yaml(cls, path, cls._file_kind)

    def to_yaml(self) -> str:
        import yaml

        return yaml.safe_dump(self.to_dict(), sort_keys=False, allow_unicode=True)
