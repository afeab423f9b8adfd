"""Strict config files: one way to read YAML, and one base for every config dataclass.

Every config dataclass of the project (EnvConfig, CarParams, the controller's Gains, the
train and compare configs) derives from :class:`ConfigFile`, so a typo is an error that names
the key and the file everywhere, instead of a value silently left at its default, and every
config writes the same plain YAML. Its ``__post_init__`` checks every field declared with
:func:`~simplecar_env.settings.setting` (a subclass's own ``__post_init__`` calls it first).

A YAML file is ``yaml.SafeLoader`` with the refusals that a config's author would want:

- a key given twice is an error naming both lines (PyYAML keeps the last silently);
- aliases may add at most :data:`MAX_ALIAS_NODES` nodes to the document, and may not contain
  themselves (a 340-byte "billion laughs" file expands to half a billion nodes, and its error
  message alone filled 3 GB);
- a file over :data:`MAX_FILE_BYTES` is refused unread, and one that is not UTF-8 is one line;
- a syntax error, or nesting deeper than the parser can follow, is one line naming the file.

Dropped in 0.4 (the hardened reader of 0.3.0 was 327 lines; config files are the user's own):
the explicit nesting-depth limit (the parser's own RecursionError is caught and reported
instead, and the alias limit bounds how deep aliases can stack), and the special-file checks
(a folder is refused by ``open`` itself, a device such as /dev/zero by the size cap; a FIFO
blocks as ``cat`` would).
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Mapping
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any, ClassVar, TypeVar, cast

from simplecar_env.settings import check_settings, declared, flag_name
from simplecar_env.validate import MAX_ECHO, echo

T = TypeVar("T", bound="ConfigFile")

# A config file is a few hundred bytes: 64 KiB is far above any real one, and far below what
# hurts (a 1 MiB file of 100k keys took ~40 s to parse).
MAX_FILE_BYTES = 1 << 16
MAX_ALIAS_NODES = 10_000  # nodes that expanding the aliases may add to a document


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


class _Refused(ValueError):
    """A YAML document the strict loader will not build (a duplicate key, an alias bomb)."""


def shorten(text: Any) -> str:
    """``str(text)`` on one line, cut to :data:`MAX_ECHO` characters (``echo`` without quotes)."""
    text = re.sub(r"\s*\n\s*", " ", str(text).strip())  # YAML's messages span lines
    return text if len(text) <= MAX_ECHO else f"{text[:MAX_ECHO]}… ({len(text):,} characters)"


def _where(node: Any, other: Any) -> str:
    """Where ``node`` starts: its line, and its column when ``other`` is on the same line."""
    mark = node.start_mark
    same = other.start_mark.line == mark.line
    return f"line {mark.line + 1}" + (f", column {mark.column + 1}" if same else "")


@functools.cache
def _strict_loader() -> type:
    """``yaml.SafeLoader`` that refuses duplicate keys and alias bombs."""
    import yaml

    class StrictLoader(yaml.SafeLoader):
        def compose_mapping_node(self, anchor: Any) -> Any:
            node = super().compose_mapping_node(anchor)
            # Checked on the composed node, before merge keys (<<) are flattened into it:
            # a key a merge brings in may be overridden, a key written twice may not.
            first: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(
                    key_node, yaml.ScalarNode
                ):
                    continue  # a non-scalar key is refused as unhashable when constructed
                key = self.construct_object(key_node)  # so `1` and `0x1`, `yes` and `true` match
                if key in first:
                    raise _Refused(
                        f"duplicate key {echo(key)} at {_where(key_node, first[key])} (first "
                        f"at {_where(first[key], key_node)}); a YAML mapping keeps only the "
                        "last, so say it once"
                    )
                first[key] = key_node
            return node

        def get_single_data(self) -> Any:
            node = self.get_single_node()
            if node is None:
                return None
            _check_aliases(node)  # before anything is built from the node graph
            return self.construct_document(node)

    return StrictLoader


def _check_aliases(root: Any) -> None:
    """Refuse a node graph whose aliases expand past :data:`MAX_ALIAS_NODES`, or loop.

    Aliases share nodes, so the graph stays small while its expansion (what ``repr``, YAML
    dumps and every recursive walk see) can be exponential. Each distinct node's expanded
    size is counted once, so this costs time linear in the file.
    """
    sizes: dict[int, int] = {}
    added = _expanded(root, sizes, set()) - len(sizes)
    if added > MAX_ALIAS_NODES:
        raise _Refused(
            f"its aliases expand to {added:,} more nodes (at most {MAX_ALIAS_NODES:,}); "
            "a YAML alias bomb?"
        )


def _expanded(node: Any, sizes: dict[int, int], path: set[int]) -> int:
    key = id(node)
    if key not in sizes:
        if key in path:
            line = node.start_mark.line + 1
            raise _Refused(f"the node at line {line} contains itself (a recursive alias)")
        path.add(key)
        if node.id == "mapping":  # (key, value) pairs
            children = [n for pair in node.value for n in pair]
        else:
            children = node.value if node.id == "sequence" else []
        sizes[key] = 1 + sum(_expanded(c, sizes, path) for c in children)
        path.discard(key)
    return sizes[key]


def _yaml_error(exc: Exception) -> str:
    """One line for a PyYAML error: what and where (line, column), each part cut."""
    from yaml import MarkedYAMLError

    if not isinstance(exc, MarkedYAMLError):
        return shorten(exc)
    parts = []
    for text, mark in ((exc.problem, exc.problem_mark), (exc.context, exc.context_mark)):
        if text:  # a problem may quote a tag or an escape from the file: cut it
            where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
            parts.append(shorten(text) + where)
    return "; ".join(parts) or shorten(exc)


def parse_yaml(text: str, source: str) -> Any:
    """The parsed YAML ``text`` (None if empty); ``ValueError`` naming ``source`` if invalid.

    Strict (see the module doc): duplicate keys and alias bombs are refused too.
    """
    import yaml

    if len(text) > MAX_FILE_BYTES:
        raise ValueError(f"{source}: {len(text):,} characters is too long for a config")
    loader = None
    try:
        loader = _strict_loader()(text)  # the reader refuses control characters here
        return loader.get_single_data()
    except _Refused as exc:
        raise ValueError(f"{source}: refused YAML: {exc}") from None
    except (yaml.YAMLError, ValueError, ArithmeticError) as exc:  # a constructor's own too:
        # `2001-02-30`, an int of 5,000 digits, a sexagesimal float of 175 groups
        raise ValueError(f"{source}: not valid YAML: {_yaml_error(exc)}") from None
    except RecursionError:  # the composer recurses once per level: `[` × 10,000
        raise ValueError(
            f"{source}: refused YAML: nested more levels deep than the parser can follow"
        ) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml(path: str | os.PathLike[str], what: str) -> Any:
    """The parsed YAML of ``path`` (None for an empty file).

    Raises ``FileNotFoundError`` naming ``what`` and the path if it is missing, and
    ``ValueError`` naming the path if it cannot be read, is over :data:`MAX_FILE_BYTES`, is
    not UTF-8, or is not valid YAML.
    """
    name = shorten(path)  # a path read from a config may be any string, a whole file's worth
    try:
        with Path(path).open("rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except (FileNotFoundError, NotADirectoryError):
        raise FileNotFoundError(f"{what} not found: {name}") from None
    except OSError as exc:  # a folder, a name too long for the file system, a loop of links
        raise ValueError(f"{name}: cannot read {what}: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(
            f"{name}: {what} is larger than {MAX_FILE_BYTES >> 10} KiB; is it the right file?"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{name}: {what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start:,}); is it the right file?"
        ) from None
    return parse_yaml(text, name)


def load_yaml(cls: type[T], path: str | os.PathLike[str], what: str) -> T:
    """``cls.from_dict`` of the YAML file ``path``; errors name the file."""
    data = read_yaml(path, what)
    try:
        return cls.from_dict({} if data is None else data)
    except ValueError as exc:
        raise ValueError(f"{shorten(path)}: {exc}") from None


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
    (refuse missing keys too), ``_file_kind`` (what a missing file is called) and
    ``_cli_only`` (fields a file may never set, nor is written with: a config someone sent
    must not be able to switch on ``trust_pickle``) and ``_field_label`` (how messages name
    a field: default ``<config name>.<field>``).
    """

    _config_name: ClassVar[str] = ""
    _key_prefix: ClassVar[str] = ""
    _required_keys: ClassVar[bool] = False
    _file_kind: ClassVar[str] = "config file"
    _cli_only: ClassVar[tuple[str, ...]] = ()
    _field_label: ClassVar[str | None] = None  # how messages prefix a field (settings.field_label)

    def __post_init__(self) -> None:
        check_settings(self)

    def to_dict(self) -> dict[str, Any]:
        """Every field but the command-line-only ones, as plain data (lists, dicts, numbers)."""
        data: dict[str, Any] = plain(asdict(self))  # type: ignore[call-overload]
        for name in self._cli_only:
            data.pop(name, None)
        return data

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any]) -> T:
        """Build from a mapping; unknown (and, if required, missing) keys are refused."""
        given = sorted(set(cls._cli_only) & set(data)) if isinstance(data, Mapping) else []
        if given:
            specs = {f.name: s for f, s in declared(cast(type, cls))}
            flags = ", ".join(flag_name(name, specs[name]) for name in given)
            raise ValueError(
                f"{cls._config_name or cls.__name__}: {given} can only be set on the command "
                f"line ({flags}), never in a file"
            )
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
