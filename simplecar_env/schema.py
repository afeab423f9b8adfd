"""A task's named outputs, declared once: kernel columns, reward terms and info all follow.

A task declares an :class:`OutputSchema`: its reward terms (the reward is their sum), the float
values and the bool flags its ``info`` carries. The compiled kernel writes one float64 row per
car in the layout::

    terms … | reward | values … | flags …

with the column indices from :meth:`OutputSchema.term`, :meth:`~OutputSchema.value`,
:meth:`~OutputSchema.flag` and the ``reward`` attribute, so nothing is coupled by position.
The schema also names the flags that end an episode (``terminal``). Every ``info`` is built
from that row by the builders here: the single env's (Python scalars), the vector env's
(``(N,)`` arrays) and the SB3 adapter's (a dict per env). Adding a reward term is one line in
the schema plus its computation (and its place in the sum) in the kernel.

The builders are generated from the schema as straight-line code, the
way :mod:`dataclasses` generates ``__init__``: a single env step costs ~2 µs, and a dict built
by a loop costs ~1 µs more than the literal (measured).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Field", "FieldList", "OutputSchema"]


@dataclass(frozen=True)
class Field:
    """One named quantity: its name, unit (empty if none) and what it means."""

    name: str
    unit: str
    meaning: str


class FieldList(tuple[Field, ...]):
    """An ordered tuple of uniquely named fields, with their indices by name."""

    def __new__(cls, fields: Sequence[Field]) -> FieldList:
        names = [f.name for f in fields]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"field names must be unique, got {twice} twice")
        return super().__new__(cls, fields)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self)

    def index(self, name: str, *_: Any) -> int:  # type: ignore[override]
        """The position of the field called ``name``; ``KeyError`` if there is none."""
        for i, f in enumerate(self):
            if f.name == name:
                return i
        raise KeyError(f"no field {name!r}; fields: {list(self.names)}")


class OutputSchema:
    """The per-car results of a task kernel: reward terms, values and flags.

    Args:
        terms: reward terms, in the order they are summed; ``info["reward_terms"]``.
        values: float entries of ``info``.
        flags: bool entries of ``info``, stored as 0.0 / 1.0.
        terminal: the names of the flags that terminate the episode (any of them).
    """

    def __init__(
        self,
        terms: Sequence[Field],
        values: Sequence[Field],
        flags: Sequence[Field],
        terminal: Sequence[str] = (),
    ) -> None:
        self.terms = FieldList(terms)
        self.values = FieldList(values)
        self.flags = FieldList(flags)
        self.terminal = tuple(terminal)
        for name in self.terminal:
            self.flags.index(name)  # KeyError naming it if it is not a flag
        clash = set(self.values.names) & set(self.flags.names)
        if clash or {"reward_terms"} & set(self.values.names + self.flags.names):
            raise ValueError(f"info keys must be unique, got {sorted(clash) or ['reward_terms']}")
        self.reward = len(self.terms)  # column of the summed reward
        self._first_value = self.reward + 1
        self._first_flag = self._first_value + len(self.values)
        self.width = self._first_flag + len(self.flags)
        self.single_step: Callable[[np.ndarray], tuple[float, bool, dict[str, Any]]] = (
            self._compile_single_step()
        )
        """``(reward, terminated, info)`` of one car's row, as Python scalars (a single env's)."""
        self._batched_step = self._compile_batched_step()
        self._per_env: dict[tuple[str, ...], Callable[..., list[dict[str, Any]]]] = {}

    # -- columns ----------------------------------------------------------------------------
    def term(self, name: str) -> int:
        """Column of reward term ``name``."""
        return self.terms.index(name)

    def value(self, name: str) -> int:
        """Column of info value ``name``."""
        return self._first_value + self.values.index(name)

    def flag(self, name: str) -> int:
        """Column of info flag ``name``."""
        return self._first_flag + self.flags.index(name)

    @property
    def info_keys(self) -> tuple[str, ...]:
        """The top-level keys of a step's ``info``, ``reward_terms`` last."""
        return (*self.values.names, *self.flags.names, "reward_terms")

    # -- info builders ----------------------------------------------------------------------
    def batched_step(self, out: np.ndarray) -> tuple[dict[str, Any], np.ndarray]:
        """``(info, terminated)`` of N cars from their ``(N, width)`` rows, as ``(N,)`` arrays.

        The info's values and reward terms are views of ``out``; its flags and ``terminated``
        (any terminal flag) are new bool arrays.
        """
        return self._batched_step(out)  # type: ignore[no-any-return]

    def clear_flags(self, info: dict[str, Any], rows: np.ndarray) -> None:
        """Set every flag of cars ``rows`` False in a :meth:`batched_step` info (reset cars)."""
        for name in self.flags.names:
            info[name][rows] = False

    def per_env_infos(self, info: dict[str, Any], **extra: np.ndarray) -> list[dict[str, Any]]:
        """One dict per car from a :meth:`batched_step` info (values, flags) and ``extra`` arrays.

        The shape SB3's ``VecEnv`` hands its callbacks: Python scalars, no ``reward_terms``.
        Extra keys need not be identifiers (``TimeLimit.truncated``).
        """
        keys = tuple(extra)
        build = self._per_env.get(keys)
        if build is None:
            build = self._per_env[keys] = self._compile_per_env_infos(keys)
        return build(info, *extra.values())  # type: ignore[no-any-return]

    # -- code generation --------------------------------------------------------------------
    def _entries(self, item: str, flag: str) -> str:
        """The dict literal of ``info``; ``item``/``flag`` format a column index ``{}``."""
        entries = [f"{f.name!r}: {item.format(self.value(f.name))}" for f in self.values]
        entries += [f"{f.name!r}: {flag.format(self.flag(f.name))}" for f in self.flags]
        terms = ", ".join(f"{f.name!r}: {item.format(self.term(f.name))}" for f in self.terms)
        return f"{{{', '.join(entries)}, 'reward_terms': {{{terms}}}}}"

    def _compile_single_step(self) -> Callable[[np.ndarray], tuple[float, bool, dict[str, Any]]]:
        # One unpack into locals: cheaper than indexing the list once per entry.
        names = ", ".join(f"c{k}" for k in range(self.width))
        ended = " or ".join(f"c{self.flag(n)} > 0.0" for n in self.terminal) or "False"
        source = (
            "def single_step(row):\n"
            f"    {names}, = row.tolist()\n"
            f"    return c{self.reward}, {ended}, {self._entries('c{}', 'c{} > 0.0')}\n"
        )
        return _compile(source, "single_step")  # type: ignore[no-any-return]

    def _compile_batched_step(self) -> Callable[[np.ndarray], tuple[dict[str, Any], Any]]:
        # Each flag is compared once, into a local the info and `terminated` share.
        cols = [self.flag(n) for n in self.flags.names]
        flags = "".join(f"    f{c} = out[:, {c}] > 0.0\n" for c in cols)
        ended = " | ".join(f"f{self.flag(n)}" for n in self.terminal)
        if len(self.terminal) == 1:
            ended += ".copy()"  # never the info's own array
        elif not self.terminal:
            ended = "np.zeros(len(out), dtype=bool)"
        source = (
            f"def batched_step(out):\n{flags}"
            f"    return {self._entries('out[:, {}]', 'f{}')}, {ended}\n"
        )
        return _compile(source, "batched_step")  # type: ignore[no-any-return]

    def _compile_per_env_infos(self, extra: tuple[str, ...]) -> Callable[..., list[dict[str, Any]]]:
        keys = (*self.values.names, *self.flags.names)
        columns = ", ".join(f"info[{k!r}].tolist()" for k in keys)
        columns += "".join(f", e{i}.tolist()" for i in range(len(extra)))
        names = [f"x{i}" for i in range(len(keys) + len(extra))]
        items = ", ".join(f"{k!r}: {x}" for k, x in zip((*keys, *extra), names, strict=True))
        params = "".join(f", e{i}" for i in range(len(extra)))
        source = (
            f"def per_env_infos(info{params}):\n"
            f"    return [{{{items}}} for {', '.join(names)}, in zip({columns})]\n"
        )
        return _compile(source, "per_env_infos")  # type: ignore[no-any-return]


def _compile(source: str, name: str) -> Any:
    """Compile generated ``source`` (built from field names, never from input) into a function."""
    namespace: dict[str, Any] = {"np": np}
    exec(compile(source, f"<OutputSchema.{name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]
