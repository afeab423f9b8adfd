"""Each command-line option written once: as a setting of its command's config dataclass.

A config field made with :func:`option` (a :func:`simplecar_env.settings.setting` with the
command line's defaults) carries its one-line help; :func:`add_options` builds the argparse
flags from the declared fields (name, type, help, unit, bounds and default all come from the
declaration; ``prefix="ppo."`` for a nested section's ``--ppo.learning-rate``), and
:func:`given` reads back the flags the user actually passed, ready for
``dataclasses.replace(config, **given(args, Config))``. So a setting is declared in one
place and the YAML key, the flag and its help cannot drift apart (CleanRL's ``Args`` idea,
without the dependency).

Flags default to ``None`` so that an omitted flag never overrides a YAML value; bools become
``--x/--no-x`` pairs and tuples repeatable flags (no ``type=bool``, rl-zoo's pitfall).

It also holds the checks that several commands' options share, so that they refuse a value the
same way, before any work: the seed range (:func:`check_seed_range`) and output paths
(:func:`check_output_path`, :func:`probe_folder`).
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import types
import typing
from collections.abc import Callable, Iterable
from dataclasses import MISSING, Field, replace
from pathlib import Path
from typing import Any

from simplecar_env.configfile import shorten
from simplecar_env.settings import INFER, Setting, declared, flag_name, setting
from simplecar_env.validate import echo, flag

__all__ = [
    "MAX_SEED",
    "parse_sets",
    "OptionSpec",
    "add_options",
    "check_output_path",
    "check_seed_range",
    "command",
    "given",
    "option",
    "probe_folder",
    "pickle_option",
]

# Episode k's seed is SEED + k, and compare stores the episode seeds as numpy int64
# (episodes.npz): the last one must fit. The env itself takes any non-negative int.
MAX_SEED = 2**63 - 1


OptionSpec = Setting  # 0.3.0's name: an option is a setting (simplecar_env.settings)


def option(
    default: Any = MISSING,
    help: str = "",
    *,
    flag: str | None = None,
    metavar: str | None = None,
    cli: bool = True,
    many: bool = False,
    kind: Any = None,
    **declared_as: Any,
) -> Any:
    """A command config field: a :func:`~simplecar_env.settings.setting` with its flag's help.

    ``default`` omitted: a required flag. A tuple field is a repeatable flag (``--policy A
    --policy B``), or with ``many`` one flag taking several values (``--presets A B``).
    Without ``kind`` or bounds the class checks the field itself; ``unit``, ``gt``/``ge``/
    ``lt``/``le``, ``choices`` (and the rest of ``setting``'s keywords) declare it fully.
    """
    if kind is None and any(k != "unit" and k != "note" for k in declared_as):
        kind = INFER
    return setting(default, help, kind=kind, flag=flag, metavar=metavar, cli=cli, many=many,
                   **declared_as)  # fmt: skip


def pickle_option() -> Any:
    """The ``trust_pickle`` field (``--trust-pickle``) of a command that loads PPO model files."""
    return option(
        False,
        "also load PPO model files in the old pickled format, which run code when loaded: "
        "only for files you made yourself",
        kind=flag,
    )


def _base_type(hint: Any) -> tuple[Any, bool]:
    """(element type, repeatable) of a field's annotation; ``X | None`` counts as ``X``.

    Of several types the first is the flag's when it is ``str`` (an ``env`` path); otherwise
    (``float | str``: a number or "auto") the value is read as YAML, as ``--set`` reads it.
    """
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) > 1 and args[0] is not str:
            return _yaml_value, False
        return _base_type(args[0])
    if origin in (tuple, list):
        return _base_type(typing.get_args(hint)[0])[0], True
    if origin is not None:
        return str, False
    return (hint if isinstance(hint, type) else str), False


def _yaml_value(text: str) -> Any:
    from simplecar_env.configfile import parse_yaml

    return parse_yaml(text, "value")


def _options(cls: type, only: Iterable[str] | None) -> list[tuple[Field[Any], Setting, Any]]:
    hints = typing.get_type_hints(cls)
    wanted = None if only is None else set(only)
    return [
        (f, spec, hints[f.name])
        for f, spec in declared(cls)
        if spec.cli and (wanted is None or f.name in wanted)
    ]


def add_options(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    cls: type,
    *,
    only: Iterable[str] | None = None,
    prefix: str = "",
) -> None:
    """Add a flag for every setting of dataclass ``cls`` (or those in ``only``).

    ``prefix`` names a nested section's flags and keys: ``"ppo."`` gives
    ``--ppo.learning-rate``, read back by :func:`given` as ``"ppo.learning_rate"``.
    """
    for f, spec, hint in _options(cls, only):
        kind, repeatable = _base_type(hint)
        required = f.default is MISSING and f.default_factory is MISSING
        about = [] if required or f.default is None else [f"default {_show_default(f.default)}"]
        about += [f"[{spec.unit}]"] if spec.unit else []
        about += [spec.describe()] if spec.kind is not None and spec.describe() else []
        shown = f" ({', '.join(about)})" if about else ""
        kwargs: dict[str, Any] = {"dest": prefix + f.name, "help": spec.help + shown}
        if kind is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        else:
            kwargs["type"] = Path if kind is Path else kind
            kwargs["metavar"] = spec.metavar or {int: "N", float: "X"}.get(kind, f.name.upper())
            if repeatable and spec.many:
                kwargs["nargs"] = "+"
            elif repeatable:
                kwargs["action"] = "append"
        parser.add_argument(
            flag_name(f.name, spec, prefix), required=required, default=None, **kwargs
        )


def _show_default(value: Any) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if value in (None, (), []):
        return "none"
    if isinstance(value, (tuple, list)):
        return " ".join(map(str, value))
    return str(value)


def given(
    args: argparse.Namespace, cls: type, *, only: Iterable[str] | None = None, prefix: str = ""
) -> dict[str, Any]:
    """The settings of ``cls`` that ``args`` sets (keys ``prefix + name``), lists as tuples."""
    values = {}
    for f, _, _ in _options(cls, only):
        value = getattr(args, prefix + f.name, None)
        if value is not None:
            values[prefix + f.name] = tuple(value) if isinstance(value, list) else value
    return values


def command(
    cls: type, work: Callable[..., Any], *, config_file: bool = False, with_command: bool = False
) -> tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]:
    """A subcommand's ``add_arguments`` and ``run`` (:mod:`agents.cli`) for ``work(config)``.

    The flags are ``cls``'s settings; ``config_file`` adds ``--config YAML``, a file of ``cls``
    (or the name of a shipped config of the command, :func:`agents.configs.resolve`) that the
    flags override; ``with_command`` passes ``work`` the command line as typed
    (``command=``, for the ``command.txt`` it writes).
    """

    def add_arguments(parser: argparse.ArgumentParser) -> None:
        if config_file:
            parser.add_argument(
                "--config", metavar="NAME|YAML", default=None,
                help=f"a {cls.__name__} YAML, or a shipped config's name (simplecar configs); "
                "flags override it",
            )  # fmt: skip
        add_options(parser, cls)

    def run(args: argparse.Namespace) -> int:
        flags = given(args, cls)
        path = getattr(args, "config", None) if config_file else None
        if path:  # a file, or a shipped config of this command (agents.configs.resolve)
            from agents.configs import resolve

            path = resolve(path, getattr(args, "command", None) or cls.__name__)
        config = replace(cls.from_yaml(path), **flags) if path else cls(**flags)  # type: ignore[attr-defined]
        if with_command:
            work(config, command=getattr(args, "command_line", None) or shlex.join(sys.argv))
        else:
            work(config)
        return 0

    return add_arguments, run


# ---------------------------------------------------------------------------------------
# Checks several commands' options share


def parse_sets(items: Iterable[str]) -> dict[str, Any]:
    """``--set KEY=VALUE`` items as ``{key: value}``, each VALUE read as YAML (train, tune,
    sweep); ``ValueError`` naming an item without ``=`` or a key."""
    from simplecar_env.configfile import parse_yaml

    updates: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects KEY=VALUE, got {echo(item)}")
        updates[key.strip()] = parse_yaml(value, f"--set {echo(key.strip())}")
    return updates


def check_seed_range(label: str, seed: int, episodes: int) -> None:
    """Refuse a first seed whose last episode's seed, ``seed + episodes - 1``, passes MAX_SEED."""
    if seed + episodes - 1 > MAX_SEED:
        raise ValueError(
            f"{label} must be at most 2**63 - episodes = {MAX_SEED - episodes + 1} with "
            f"{episodes} episode(s) (episode seeds are stored as 64-bit ints), got {echo(seed)}"
        )


def check_output_path(label: str, path: str | os.PathLike[str], *, folder: bool) -> None:
    """Refuse an output ``path`` that cannot be written, before any work is done.

    ``folder``: whether the output is a folder (else a file). Refused: a file where a folder
    goes and a folder where a file goes; a path under an existing file; a nearest existing
    folder we may not write to. The write itself can still fail (a full disk, a read-only
    mount): :func:`probe_folder` tries one where it is cheap.
    """
    path = Path(path)
    name = shorten(path)  # a path from a YAML config may be any string
    try:
        if path.exists() or path.is_symlink():
            if folder and not path.is_dir():
                raise ValueError(f"{label}: {name} exists and is not a folder")
            if not folder and path.is_dir():
                raise ValueError(f"{label}: {name} is a folder; name a file inside it")
            if not folder and not (path.is_file() or path.is_symlink()):
                raise ValueError(f"{label}: {name} exists and is not a regular file")
        # The nearest existing ancestor is where the first folder (or the file) gets created.
        parent = path if folder else path.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
    except OSError as exc:  # a name too long for the file system, a loop of links
        raise ValueError(f"{label}: cannot use {name}: {exc.strerror or exc}") from None
    if not parent.is_dir():
        raise ValueError(f"{label}: cannot create {name}: {shorten(parent)} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{label}: cannot create {name}: {shorten(parent)} is not writable")


def probe_folder(label: str, folder: str | os.PathLike[str]) -> None:
    """Create ``folder`` if needed and write (then remove) a temporary file there.

    Runs just before a long computation whose results go there, so that a folder we cannot
    write to fails now, not after the work (as root, :func:`os.access` always says yes).
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ValueError(
            f"{label}: cannot write to {shorten(folder)}: {exc.strerror or exc}"
        ) from None
