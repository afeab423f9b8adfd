"""A task's named outputs, declared once: kernel columns, reward terms and info all follow.

A task declares an :class:`OutputSchema`: its reward terms (the reward is their sum), the float
values, the bool flags and the integer counts its ``info`` carries. The compiled kernel writes
one float64 row per car in the layout::

    terms … | reward | values … | flags … | counts …

with the column indices from :meth:`OutputSchema.term`, :meth:`~OutputSchema.value`,
:meth:`~OutputSchema.flag` and the ``reward`` attribute, so nothing is coupled by position.
The schema also names the flags that end an episode (``terminal``) and the keys a reset's
``info`` carries (``reset``). Every ``info`` is built from that row by the builders here: the
single env's (Python scalars), the vector env's (``(N,)`` arrays with Gymnasium's ``_key``
masks, shaped exactly as its sync vector env builds them) and the SB3 adapter's (a dict per
env). The reward is the sum of the term columns in declared order, written by the kernels'
shared :func:`~simplecar_env.kernel.finish_row` (the terms come first and are contiguous for
that): adding a reward term is one line in the schema plus its computation in the kernel.

The builders are generated from the schema as straight-line code, the way :mod:`dataclasses`
generates ``__init__``: a single env step takes a couple of microseconds, and a dict built by
a loop costs about half that again more than the literal.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RESERVED_INFO_KEYS", "Field", "FieldList", "OutputSchema"]

# Keys the vector APIs put into info themselves (Gymnasium's autoreset, SB3's adapter).
RESERVED_INFO_KEYS = frozenset(
    {"reward_terms", "final_obs", "final_info", "episode", "terminal_observation"}
)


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
        # Names are written into generated code (by repr) and become info keys: keep them
        # plain identifiers that cannot collide with Gymnasium's `_key` masks.
        odd = [n for n in names if type(n) is not str or not n.isidentifier() or n[:1] == "_"]
        if odd:
            raise ValueError(f"field names must be identifiers not starting with _, got {odd}")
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
        terms: reward terms, in the order they are summed (columns 0 …, then the reward);
            ``info["reward_terms"]``.
        values: float entries of ``info``.
        flags: bool entries of ``info``, stored as 0.0 / 1.0.
        counts: int entries of ``info`` (an index, a tally), stored as whole floats.
        terminal: the names of the flags that terminate the episode (any of them).
        reset: the values and flags a reset's ``info`` carries (a flag False there), in the
            step info's order.
    """

    def __init__(
        self,
        terms: Sequence[Field],
        values: Sequence[Field],
        flags: Sequence[Field],
        terminal: Sequence[str] = (),
        reset: Sequence[str] = (),
        counts: Sequence[Field] = (),
    ) -> None:
        self.terms = FieldList(terms)
        self.values = FieldList(values)
        self.flags = FieldList(flags)
        self.counts = FieldList(counts)
        self.terminal = tuple(terminal)
        for name in self.terminal:
            self.flags.index(name)  # KeyError naming it if it is not a flag
        keys = self.values.names + self.flags.names + self.counts.names
        clash = {k for k in keys if keys.count(k) > 1} | (set(keys) & RESERVED_INFO_KEYS)
        if clash:
            raise ValueError(f"info keys must be unique and not reserved, got {sorted(clash)}")
        if not self.values and not self.flags:
            raise ValueError("an OutputSchema needs at least one value or flag")
        self.reset = tuple(k for k in keys if k in reset)
        unknown = sorted(set(reset) - set(self.reset))
        if unknown:
            raise KeyError(f"reset keys must be values or flags, got {unknown}")
        self.reward = len(self.terms)  # column of the summed reward
        self._first_value = self.reward + 1
        self._first_flag = self._first_value + len(self.values)
        self._first_count = self._first_flag + len(self.flags)
        self.width = self._first_count + len(self.counts)
        self.single_step: Callable[[np.ndarray], tuple[float, bool, dict[str, Any]]] = (
            self._compile_single_step()
        )
        """``(reward, terminated, info)`` of one car's row, as Python scalars (a single env's)."""
        self._batched_step = self._compile_batched("batched_step", "out[:, {}]")
        self._batched_columns = self._compile_batched("batched_columns", "out[{}]")
        self._flag_names = self.flags.names
        self._count_columns = tuple((k, self.count(k)) for k in self.counts.names)
        names = (*keys, "reward_terms")
        self._step_only = tuple(f"_{k}" for k in names if k not in self.reset)
        self._term_masks = tuple(f"_{k}" for k in self.terms.names)
        self._batched_reset = self._compile_batched_reset()
        self._reset_first = self._compile_reset_first()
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

    def count(self, name: str) -> int:
        """Column of info count ``name``."""
        return self._first_count + self.counts.index(name)

    @property
    def info_keys(self) -> tuple[str, ...]:
        """The top-level keys of a step's ``info``, ``reward_terms`` last."""
        return (*self.values.names, *self.flags.names, *self.counts.names, "reward_terms")

    def column(self, name: str) -> int:
        """Column of info key ``name``, whichever kind it is."""
        if name in self.values.names:
            return self.value(name)
        if name in self.flags.names:
            return self.flag(name)
        return self.count(name)

    # -- info builders ----------------------------------------------------------------------
    def batched_step(
        self, out: np.ndarray, stepped: np.ndarray, everyone: np.ndarray
    ) -> tuple[dict[str, Any], np.ndarray]:
        """``(info, terminated)`` of N cars from their ``(N, width)`` rows, as ``(N,)`` arrays.

        The info's values and reward terms are views of ``out``; its flags and ``terminated``
        (any terminal flag) are new bool arrays. Every key ``k`` has its Gymnasium mask
        ``_k`` (``reward_terms``' inside it too): ``everyone`` for the :attr:`reset` keys,
        ``stepped`` for the rest, as ``VectorEnv._add_info`` marks a step in which the cars
        ``stepped`` stepped and the others were reset (their rows hold the reset values
        and zeros). The mask arrays are used as given, not copied.
        """
        return self._batched_step(out, stepped, everyone)  # type: ignore[no-any-return]

    def batched_columns(
        self, cols: np.ndarray, stepped: np.ndarray, everyone: np.ndarray
    ) -> tuple[dict[str, Any], np.ndarray]:
        """:meth:`batched_step` of results stored column-major, ``(width, N)``.

        Each value is then a contiguous row of ``cols``: the layout to fill when most of it
        is zeros (a vector env's ``final_info``), since zeroing it is one memset.
        """
        return self._batched_columns(cols, stepped, everyone)  # type: ignore[no-any-return]

    def restarted(
        self, info: dict[str, Any], rows: np.ndarray, stepped: np.ndarray, out: np.ndarray
    ) -> None:
        """Mark cars ``rows`` of a :meth:`batched_step` info as reset after it was built.

        In place: sets their flags False and their counts to ``out``'s (which then holds
        their reset rows; the values, views of ``out``, follow by themselves) and the masks of
        the keys a reset info lacks to ``stepped``, as :meth:`batched_step` would have built
        them: cheaper than building the info again.
        """
        for name in self._flag_names:
            info[name][rows] = False
        for name, col in self._count_columns:
            info[name][rows] = out[rows, col]
        for key in self._step_only:
            info[key] = stepped
        terms = info["reward_terms"]
        for key in self._term_masks:
            terms[key] = stepped

    def batched_reset(self, out: np.ndarray, everyone: np.ndarray) -> dict[str, Any]:
        """The info of N cars that were all reset: the :attr:`reset` keys of ``out``'s rows.

        Values are views of ``out``, flags new bool arrays; every mask is ``everyone``.
        """
        return self._batched_reset(out, everyone)  # type: ignore[no-any-return]

    def row_reset_info(self, row: np.ndarray) -> dict[str, Any]:
        """One car's reset ``info`` from its row: the :attr:`reset` keys as Python scalars."""
        v = row.tolist()
        info: dict[str, Any] = {}
        for k in self.reset:
            if k in self.flags.names:
                info[k] = v[self.flag(k)] > 0.0
            elif k in self.counts.names:
                info[k] = int(v[self.count(k)])
            else:
                info[k] = v[self.value(k)]
        return info

    def car_info(self, info: dict[str, Any], i: int, keys: Sequence[str]) -> dict[str, Any]:
        """Car ``i``'s entries ``keys`` of a batched ``info``, as Python scalars."""
        return {k: info[k][i].item() for k in keys}

    def reset_first(self, info: dict[str, Any]) -> dict[str, Any]:
        """A :meth:`batched_step` info with the :attr:`reset` keys (and masks) moved first.

        ``VectorEnv._add_info`` orders keys as it first meets them: this is its order when
        env 0 was reset and a later env stepped.
        """
        return self._reset_first(info)  # type: ignore[no-any-return]

    def per_env_infos(self, info: dict[str, Any], **extra: np.ndarray) -> list[dict[str, Any]]:
        """One dict per car from a :meth:`batched_step` info and ``extra`` ``(N,)`` arrays.

        The shape SB3's ``VecEnv`` hands its callbacks, DummyVecEnv's key for key: what a
        single env's step info holds (values, flags, counts, then ``reward_terms``, read from
        ``info["reward_terms"]``), as Python scalars, then the ``extra`` keys in the order
        given. Extra keys need not be identifiers (``TimeLimit.truncated``). Generated as one
        comprehension over dict literals: for 64 cars ~51 µs, a loop of ``dict(zip(...))``
        ~140 µs (measured).
        """
        keys = tuple(extra)
        build = self._per_env.get(keys)
        if build is None:
            build = self._per_env[keys] = self._compile_per_env_infos(keys)
        return build(info, *extra.values())  # type: ignore[no-any-return]

    # -- code generation --------------------------------------------------------------------
    def _entries(self, item: str, flag: str, count: str) -> str:
        """The dict literal of ``info``; ``item``/``flag``/``count`` format a column ``{}``."""
        entries = [f"{f.name!r}: {item.format(self.value(f.name))}" for f in self.values]
        entries += [f"{f.name!r}: {flag.format(self.flag(f.name))}" for f in self.flags]
        entries += [f"{f.name!r}: {count.format(self.count(f.name))}" for f in self.counts]
        terms = ", ".join(f"{f.name!r}: {item.format(self.term(f.name))}" for f in self.terms)
        return f"{{{', '.join(entries)}, 'reward_terms': {{{terms}}}}}"

    def _compile_single_step(self) -> Callable[[np.ndarray], tuple[float, bool, dict[str, Any]]]:
        # One unpack into locals: cheaper than indexing the list once per entry.
        names = ", ".join(f"c{k}" for k in range(self.width))
        ended = " or ".join(f"c{self.flag(n)} > 0.0" for n in self.terminal) or "False"
        source = (
            "def single_step(row):\n"
            f"    {names}, = row.tolist()\n"
            f"    return c{self.reward}, {ended}, {self._entries('c{}', 'c{} > 0.0', 'int(c{})')}\n"
        )
        return _compile(source, "single_step")  # type: ignore[no-any-return]

    def _masked_entries(self, keys: Sequence[str], column: str, masks: Callable[[str], str]) -> str:
        """Entries ``'k': column, '_k': mask`` of a batched info, for ``keys`` in that order.

        ``column`` formats a column index ``{}`` (a value's; a flag or count is its local,
        ``f{}`` or ``i{}``).
        """
        entries = []
        for k in keys:
            if k in self.values.names:
                item = column.format(self.value(k))
            elif k in self.flags.names:
                item = f"f{self.flag(k)}"
            else:
                item = f"i{self.count(k)}"
            entries.append(f"{k!r}: {item}, {'_' + k!r}: {masks(k)}")
        return ", ".join(entries)

    def _compile_batched(self, name: str, column: str) -> Callable[..., tuple[dict[str, Any], Any]]:
        """``name(out, stepped, everyone)``, reading column k of ``out`` as ``column``."""
        # Each flag is compared once, into a local the info and `terminated` share.
        cols = [self.flag(n) for n in self.flags.names]
        flags = "".join(f"    f{c} = {column.format(c)} > 0.0\n" for c in cols)
        flags += "".join(
            f"    i{c} = {column.format(c)}.astype(np.int64)\n"
            for c in map(self.count, self.counts.names)
        )
        ended = " | ".join(f"f{self.flag(n)}" for n in self.terminal)
        if len(self.terminal) == 1:
            ended += ".copy()"  # never the info's own array
        elif not self.terminal:
            ended = f"np.zeros({column.format(self.reward)}.shape, dtype=bool)"
        entries = self._masked_entries(
            (*self.values.names, *self.flags.names, *self.counts.names),
            column,
            lambda k: "everyone" if k in self.reset else "stepped",
        )
        terms = ", ".join(
            f"{f.name!r}: {column.format(self.term(f.name))}, {'_' + f.name!r}: stepped"
            for f in self.terms
        )
        source = (
            f"def {name}(out, stepped, everyone):\n{flags}"
            f"    return {{{entries}, 'reward_terms': {{{terms}}}, '_reward_terms': stepped}}, "
            f"{ended}\n"
        )
        return _compile(source, name)  # type: ignore[no-any-return]

    def _compile_batched_reset(self) -> Callable[..., dict[str, Any]]:
        cols = [self.flag(n) for n in self.flags.names if n in self.reset]
        flags = "".join(f"    f{c} = out[:, {c}] > 0.0\n" for c in cols)
        cols = [self.count(n) for n in self.counts.names if n in self.reset]
        flags += "".join(f"    i{c} = out[:, {c}].astype(np.int64)\n" for c in cols)
        entries = self._masked_entries(self.reset, "out[:, {}]", lambda k: "everyone")
        source = f"def batched_reset(out, everyone):\n{flags}    return {{{entries}}}\n"
        return _compile(source, "batched_reset")  # type: ignore[no-any-return]

    def _compile_reset_first(self) -> Callable[[dict[str, Any]], dict[str, Any]]:
        rest = [k for k in self.info_keys[:-1] if k not in self.reset]
        keys = [*self.reset, *rest, "reward_terms"]
        items = ", ".join(f"{k!r}: info[{k!r}], {'_' + k!r}: info[{'_' + k!r}]" for k in keys)
        source = f"def reset_first(info):\n    return {{{items}}}\n"
        return _compile(source, "reset_first")  # type: ignore[no-any-return]

    def _compile_per_env_infos(self, extra: tuple[str, ...]) -> Callable[..., list[dict[str, Any]]]:
        keys, terms = self.info_keys[:-1], self.terms.names
        xs = [f"x{i}" for i in range(len(keys))]
        ts = [f"t{i}" for i in range(len(terms))]
        es = [f"e{i}" for i in range(len(extra))]  # the arrays; ys: a car's entries of them
        ys = [f"y{i}" for i in range(len(extra))]
        items = [f"{k!r}: {x}" for k, x in zip(keys, xs, strict=True)]
        inner = ", ".join(f"{k!r}: {t}" for k, t in zip(terms, ts, strict=True))
        items.append(f"'reward_terms': {{{inner}}}")
        items += [f"{k!r}: {y}" for k, y in zip(extra, ys, strict=True)]
        columns = [f"info[{k!r}].tolist()" for k in keys]
        columns += [f"rt[{k!r}].tolist()" for k in terms] + [f"{e}.tolist()" for e in es]
        source = (
            f"def per_env_infos(info{''.join(f', {e}' for e in es)}):\n"
            "    rt = info['reward_terms']\n"
            f"    return [{{{', '.join(items)}}}\n"
            f"            for {', '.join([*xs, *ts, *ys])}, in zip({', '.join(columns)})]\n"
        )
        return _compile(source, "per_env_infos")  # type: ignore[no-any-return]


def _compile(source: str, name: str) -> Any:
    """Compile generated ``source`` (built from field names, never from input) into a function."""
    namespace: dict[str, Any] = {"np": np}
    exec(compile(source, f"<OutputSchema.{name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]
