"""Each setting declared once: its default, unit, bounds and help in one dataclass field.

::

    goal_radius: float = setting(
        20.0, "reached when distance <= this", unit="cm", gt=0.0, lt="min_goal_distance"
    )

The field's metadata (a :class:`Setting`) drives everything that used to repeat it:

- **validation**: :func:`check_settings` checks every declared field with its kind
  (:func:`~simplecar_env.validate.number`, ``integer``, ``flag``, ``choice`` or the field's
  own) and its numeric bounds, in declaration order, with the validators' messages.
  ``ConfigFile.__post_init__`` calls it, so a config class writes only its cross-field rules;
- **flags**: :mod:`agents.options` builds the command line's flags (type, help, default) from
  the same metadata (``option`` is a setting with command-line defaults);
- **docs**: :func:`limits_table` renders the markdown limits table of a spec docstring;
- **YAML**: :func:`yaml_text` writes a config file whose every key is commented
  ``# help [unit]; bounds``; ``configs/env.yaml`` is generated (``python -m
  agents.shipped``) and a test holds the shipped file equal to it.

A numeric bound is checked; a string bound (``lt="min_goal_distance"``) names another field
or an expression of them: it is shown, and the class checks it itself in ``__post_init__``
with a message of its own. ``note`` is shown too (``"a multiple of 16"``). A subclass that
redeclares a field with a plain default (``max_episode_steps: int = 800``) keeps the base
class's declaration: only the default changes.

Messages name a field ``<label><name>``; the label is the class's ``_field_label`` if it sets
one (``"ppo."``, ``""``), else ``<_config_name or class name>.``, as 0.3's ``validate.check`` did;
``_field_label = "--"`` names a field by its flag (``--n-trials``, a command's own flags).
"""

from __future__ import annotations

import functools
import sys
import textwrap
from collections.abc import Callable, Iterator
from dataclasses import MISSING, Field, dataclass, field, fields, is_dataclass
from typing import Any

from simplecar_env.validate import choice, flag, integer, number

__all__ = [
    "INFER",
    "Setting",
    "check_settings",
    "declared",
    "field_label",
    "flag_name",
    "limits_table",
    "section",
    "setting",
    "show",
    "yaml_text",
]

INFER: Any = object()  # setting()'s kind: from the default (bool, int, float) or choices


@dataclass(frozen=True)
class Setting:
    """One setting's declaration: what it means and what it may be.

    ``kind(label, value, **bounds)`` checks and returns the value (None: the class checks
    the field itself). ``gt``/``ge``/``lt``/``le`` are numbers (checked) or the names of
    other fields (shown only). ``optional``: None is accepted; ``allow``: these values are
    taken as they are (``gradient_steps: -1``). ``flag``, ``metavar``, ``cli`` and ``many``
    say how :mod:`agents.options` shows it on a command line.
    """

    help: str
    unit: str = ""
    kind: Callable[..., Any] | None = None
    gt: float | str | None = None
    ge: float | str | None = None
    lt: float | str | None = None
    le: float | str | None = None
    choices: tuple[str, ...] | None = None
    invertible: bool = False
    optional: bool = False
    allow: tuple[Any, ...] = ()
    note: str = ""
    flag: str | None = None
    metavar: str | None = None
    cli: bool = True
    many: bool = False

    @functools.cached_property
    def bounds(self) -> dict[str, Any]:
        """The keyword arguments ``kind`` takes: the numeric bounds, choices, invertible."""
        given = {"gt": self.gt, "ge": self.ge, "lt": self.lt, "le": self.le}
        kwargs: dict[str, Any] = {
            k: v for k, v in given.items() if v is not None and not isinstance(v, str)
        }
        if self.choices is not None:
            kwargs["choices"] = self.choices
        if self.invertible:
            kwargs["invertible"] = True
        return kwargs

    def check(self, label: str, value: Any) -> Any:
        """``value`` checked (as the kind returns it), or refused with ``ValueError``."""
        if self.kind is None or (self.optional and value is None):
            return value
        if self.allow and any(value == a for a in self.allow):
            return value
        return self.kind(label, value, **self.bounds)

    def describe(self) -> str:
        """The bounds in words: ``(0, 1e5]``, ``>= 1``, ``tanh | relu``, plus the note."""
        lo = self.gt if self.gt is not None else self.ge
        hi = self.lt if self.lt is not None else self.le
        if lo is not None and hi is not None:
            left, right = "(" if self.gt is not None else "[", ")" if self.lt is not None else "]"
            text = f"{left}{show(lo)}, {show(hi)}{right}"
        elif lo is not None:
            text = f"{'>' if self.gt is not None else '>='} {show(lo)}"
        elif hi is not None:
            text = f"{'<' if self.lt is not None else '<='} {show(hi)}"
        else:
            text = " | ".join(self.choices or ())
        if self.optional:
            text = f"{text} or null" if text else "or null"
        return ", ".join(t for t in (text, self.note) if t)


def setting(
    default: Any = MISSING,
    help: str = "",
    *,
    unit: str = "",
    kind: Callable[..., Any] | None = INFER,
    gt: float | str | None = None,
    ge: float | str | None = None,
    lt: float | str | None = None,
    le: float | str | None = None,
    choices: tuple[str, ...] | None = None,
    invertible: bool = False,
    optional: bool = False,
    allow: tuple[Any, ...] = (),
    note: str = "",
    default_factory: Callable[[], Any] | Any = MISSING,
    flag: str | None = None,
    metavar: str | None = None,
    cli: bool = True,
    many: bool = False,
) -> Any:
    """A dataclass field declaring one setting (see :class:`Setting`).

    ``kind`` defaults to the default's: ``flag`` for a bool, ``integer`` for an int,
    ``number`` for a float, ``choice`` when ``choices`` are given; say it for anything else.
    """
    if kind is INFER:
        kind = _infer(default, choices)
    spec = Setting(help, unit, kind, gt, ge, lt, le, choices, invertible, optional, allow, note,
                   flag, metavar, cli, many)  # fmt: skip
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata={"setting": spec})
    return field(default=default, metadata={"setting": spec})


def _infer(default: Any, choices: tuple[str, ...] | None) -> Callable[..., Any]:
    if choices is not None:
        return choice
    for cls, kind in ((bool, flag), (int, integer), (float, number)):
        if isinstance(default, cls):
            return kind
    raise TypeError(f"setting({default!r}, ...): say its kind=")


def section(cls: type, help: str) -> Any:
    """A field holding a nested config section (``car``, ``ppo``): its help, no check here.

    The class converts a mapping with ``cls.from_dict`` itself (its message names the class).
    """
    return field(default_factory=cls, metadata={"setting": Setting(help, cli=False)})


# ---------------------------------------------------------------------------------------
# Reading the declarations


@functools.cache
def declared(cls: type) -> tuple[tuple[Field[Any], Setting], ...]:
    """``(field, setting)`` of each declared field of dataclass ``cls``, in field order.

    A field redeclared in a subclass without metadata keeps its base class's setting."""
    found = []
    for f in fields(cls):
        spec = f.metadata.get("setting")
        for base in cls.__mro__[1:]:
            if spec is not None:
                break
            inherited = getattr(base, "__dataclass_fields__", {}).get(f.name)
            spec = inherited.metadata.get("setting") if inherited is not None else None
        if isinstance(spec, Setting):
            found.append((f, spec))
    return tuple(found)


@functools.cache
def _checked(cls: type) -> tuple[tuple[str, str, Setting], ...]:
    label = field_label(cls)
    return tuple(
        (f.name, flag_name(f.name, s) if label == "--" else label + f.name, s)
        for f, s in declared(cls)
        if s.kind is not None
    )


def flag_name(name: str, spec: Setting, prefix: str = "") -> str:
    """Field ``name``'s command-line flag: ``--n-trials``, its own ``--policy``, ``--ppo.gamma``."""
    return "--" + prefix + (spec.flag[2:] if spec.flag else name.replace("_", "-"))


def field_label(cls: type) -> str:
    """How messages prefix ``cls``'s field names: ``"EnvConfig."``, ``"ppo."``, ``""``.

    ``"--"`` names each field by its flag instead (``--n-trials``), for a command whose every
    field is one."""
    label = getattr(cls, "_field_label", None)
    if label is None:
        label = f"{getattr(cls, '_config_name', '') or cls.__name__}."
    return str(label)


def check_settings(obj: Any) -> None:
    """Check every declared field of the frozen dataclass ``obj``; store what its kind returns."""
    cls: Any = type(obj)
    for name, label, spec in _checked(cls):
        object.__setattr__(obj, name, spec.check(label, getattr(obj, name)))


def _default(f: Field[Any]) -> Any:
    if f.default is not MISSING:
        return f.default
    return f.default_factory() if f.default_factory is not MISSING else MISSING


def _section_class(f: Field[Any]) -> type | None:
    factory = f.default_factory
    return factory if isinstance(factory, type) and is_dataclass(factory) else None


def show(value: Any) -> str:
    """A bound or default for people: ``1e5``, ``1e-4``, ``0.01``, ``4096``, names as they are."""
    if isinstance(value, bool) or value is None:
        return {True: "true", False: "false", None: "null"}[value]
    if isinstance(value, int):
        text = str(value)
        return f"1e{len(text) - 1}" if value >= 10_000 and text.strip("0") == "1" else text
    if isinstance(value, float):
        if value != 0 and (abs(value) >= 1e4 or abs(value) < 1e-3):
            mantissa, exponent = f"{value:e}".split("e")
            return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
        return f"{value:g}"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(show(v) for v in value) + "]"
    return str(value)


# ---------------------------------------------------------------------------------------
# Derived outputs: the spec's limits table and the YAML files


def _rows(cls: type, prefix: str = "") -> Iterator[tuple[str, Any, Setting]]:
    for f, spec in declared(cls):
        nested = _section_class(f)
        if nested is not None and spec.kind is None:
            yield from _rows(nested, f"{prefix}{f.name}.")
        else:
            yield prefix + f.name, _default(f), spec


def limits_table(cls: type, *, own: bool = False, indent: str = "") -> str:
    """The markdown table of ``cls``'s settings: name, default, unit, bounds and meaning.

    Nested sections (``car``) are spelled out as dotted names (``car.mass``); a ``|`` in a
    cell is escaped. ``own``: only the fields ``cls`` itself declares or gives a new default
    (a task's config beside SimpleCar-v0's); ``indent`` starts every line (a docstring's)."""
    mine = set(cls.__dict__.get("__annotations__", {})) if own else None
    rows = [
        tuple(
            cell.replace("|", "\\|")
            for cell in (f"``{name}``", show(default), s.unit, s.describe(), s.help)
        )
        for name, default, s in _rows(cls)
        if mine is None or name in mine
    ]
    head = ("setting", "default", "unit", "bounds", "meaning")
    widths = [max(len(r[k]) for r in [head, *rows]) for k in range(len(head))]

    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    rule = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join(indent + text for text in [line(head), rule, *map(line, rows)])


def _comment(spec: Setting) -> str:
    unit = f" [{spec.unit}]" if spec.unit else ""
    bounds = spec.describe()
    return f"{spec.help}{unit}" + (f"; {bounds}" if bounds else "")


def _scalar(value: Any) -> str:
    import yaml

    text = yaml.safe_dump(value, default_flow_style=True, allow_unicode=True, width=sys.maxsize)
    return text.removesuffix("\n").removesuffix("\n...")


def yaml_text(config: Any, *, header: str = "", width: int = 100, column: int = 28) -> str:
    """``config`` as a YAML file, every key commented ``# help [unit]; bounds``.

    Comments start at ``column``; one that would pass ``width`` goes on the lines above its
    key. ``header`` is written first as comment lines. Fields a file may not set
    (``_cli_only``) are left out, as ``to_dict`` leaves them.
    """
    lines = [f"# {text}" if text else "#" for text in header.splitlines()]
    data = config.to_dict()
    _yaml_lines(type(config), data, "", lines, width, column)
    return "\n".join(lines) + "\n"


def _yaml_lines(
    cls: type, data: dict[str, Any], indent: str, lines: list[str], width: int, column: int
) -> None:
    specs = {f.name: (f, s) for f, s in declared(cls)}
    for name, value in data.items():
        f, spec = specs.get(name, (None, None))
        nested = _section_class(f) if f is not None else None
        key = f"{indent}{name}:" + ("" if nested is not None else f" {_scalar(value)}")
        comment = _comment(spec) if spec is not None and spec.help else ""
        if comment and len(key.ljust(column - 1)) + 3 + len(comment) <= width:
            lines.append(f"{key.ljust(column - 1)} # {comment}")
        else:
            wrapped = textwrap.wrap(comment, width - len(indent) - 2) if comment else []
            lines.extend(f"{indent}# {text}" for text in wrapped)
            lines.append(key)
        if nested is not None:
            _yaml_lines(nested, value, indent + "  ", lines, width, column)
