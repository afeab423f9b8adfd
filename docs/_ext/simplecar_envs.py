"""Sphinx extension: the pages the docs generate at build time, so they cannot go stale.

On ``builder-inited`` it writes, into the source folder (both folders are git-ignored):

- ``envs/<env id>.md`` for every registered env id (:data:`simplecar_env.tasks.ALL_TASKS`),
  from its env class's docstring, as Gymnasium generates its env pages: the docstring's
  sections (``## Description``, ``## Action space`` …), its RST-isms made MyST (double
  backticks to single, ``:class:`` roles to ``{py:class}``, a docs page named as code,
  ``docs/model.md``, to a link to it), then the id's registration as a
  real ``gym.make`` instance shows it and a "Make it" snippet; and ``envs/index.md``, one table
  of every id with its spaces and summary, and the frames of the tasks that have one
  (``frame.png`` for SimpleCar-v0, ``frame_<task>.png`` for SimpleCar<Task>-v0);
- ``_generated/cli.md``, the body of ``cli.md``: ``simplecar --help`` and each subcommand's
  ``--help`` (:data:`agents.cli.SUBCOMMANDS`), from :func:`agents.cli.build_parser`. A
  subcommand whose module does not import is left out, and the build log warns (so a ``-W``
  build fails).

A file is rewritten only when its text changes (through a temporary file and a rename, so a
concurrent build never reads half a page); a page of an id no longer registered is removed.
"""

from __future__ import annotations

import argparse
import inspect
import os
import re
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)

ENVS_DIR = "envs"
GENERATED_DIR = "_generated"
HELP_COLUMNS = 88  # the width argparse wraps --help to, whatever terminal builds the docs

_PY_ROLE = re.compile(
    r":(?:py:)?(class|mod|func|meth|attr|data|const|exc|obj):`([^`]+)`"
)  # fmt: skip
_DOUBLE_BACKTICKS = re.compile(r"``([^`]+?)``")
# a docs page named as code, ``docs/model.md`` (or `docs/model.md`, #anchor optional)
_DOCS_PAGE = re.compile(r"(?<!`)(``?)docs/([\w./-]+?\.md)(#[\w-]+)?\1(?!`)")
DOCS_DIR = Path(__file__).resolve().parents[1]  # the source folder the pages are written into


# -- docstrings to MyST ------------------------------------------------------------------------


def docstring_to_myst(doc: str, page_dir: str = ENVS_DIR) -> str:
    """A docstring (RST-flavoured Markdown) as MyST: dedented, ``x`` as `x`, roles as
    ``{py:class}`` roles, an RST literal block (a paragraph ending ``::``) as a fence, and a
    docs page named as code (``docs/model.md``) as a link to it, relative to the page the
    text goes on (in ``page_dir`` of the source folder): ``[The model](../model.md)``."""
    lines = inspect.cleandoc(doc).splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.rstrip().endswith("::") and not line.lstrip().startswith(("|", "-")):
            body, j = _indented_block(lines, i + 1)
            if body:
                head = line.rstrip()[:-2].rstrip()
                if head:
                    head += ":" if not head.endswith(":") else ""
                    out.append(_inline(head, page_dir))
                out += ["", "```python", *textwrap.dedent("\n".join(body)).splitlines(), "```"]
                i = j
                continue
        out.append(_inline(line, page_dir))
        i += 1
    return "\n".join(out).strip() + "\n"


def _indented_block(lines: list[str], start: int) -> tuple[list[str], int]:
    """The indented lines from ``start`` (after blank ones), and the index after them."""
    j = start
    while j < len(lines) and not lines[j].strip():
        j += 1
    body: list[str] = []
    while j < len(lines) and (not lines[j].strip() or lines[j].startswith((" ", "\t"))):
        body.append(lines[j])
        j += 1
    while body and not body[-1].strip():
        body.pop()
        j -= 1
    return body, j


def _inline(line: str, page_dir: str = ENVS_DIR) -> str:
    line = _DOCS_PAGE.sub(lambda m: _docs_link(m, page_dir), line)
    line = _DOUBLE_BACKTICKS.sub(r"`\1`", line)
    return _PY_ROLE.sub(r"{py:\1}`\2`", line)


def _docs_link(match: re.Match[str], page_dir: str) -> str:
    """``docs/X.md`` as a link from ``page_dir`` to the page, titled by its first heading; a
    page that is not there stays code, and the build log warns (so -W fails the build)."""
    page = DOCS_DIR / match[2]
    if not page.is_file():
        logger.warning(f"simplecar_envs: a docstring names docs/{match[2]}, which is not there")
        return match[0]
    title = next((ln[2:].strip() for ln in page.read_text().splitlines() if ln.startswith("# ")),
                 match[2])  # fmt: skip
    target = os.path.relpath(page, DOCS_DIR / page_dir).replace(os.sep, "/")
    return f"[{title}]({target}{match[3] or ''})"


# -- spaces ------------------------------------------------------------------------------------


def short_space(space: Any) -> str:
    """A space in one short line: a Box's bounds only when they are scalars."""
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        low, high = space.low, space.high
        shape = f"({', '.join(str(n) for n in space.shape)}{',' if len(space.shape) == 1 else ''})"
        if (low == low.flat[0]).all() and (high == high.flat[0]).all():
            return f"Box({_num(low.flat[0])}, {_num(high.flat[0])}, {shape}, {space.dtype})"
        return f"Box({shape}, {space.dtype})"
    if isinstance(space, spaces.Dict):
        inner = ", ".join(f"{key}: {short_space(sub)}" for key, sub in space.spaces.items())
        return f"Dict({inner})"
    return str(space)


def _num(value: Any) -> str:
    return f"{float(value):g}"


# -- the env pages -----------------------------------------------------------------------------


def frame_for(env_id: str, srcdir: Path) -> str | None:
    """The frame picture of a task, if the docs hold one: ``frame.png`` for SimpleCar-v0,
    ``frame_<task>.png`` (lower case) for SimpleCar<Task>-v<n>."""
    stem = re.sub(r"-v\d+$", "", env_id)
    stem = stem[len("SimpleCar") :] if stem.startswith("SimpleCar") else stem
    name = f"frame_{stem.lower()}.png" if stem else "frame.png"
    return name if (srcdir / name).is_file() else None


def summary_of(doc: str, env_id: str) -> str:
    """The docstring's first line, without a trailing ``: <env id>.``."""
    first = inspect.cleandoc(doc).splitlines()[0].strip()
    return re.sub(rf":\s*{re.escape(env_id)}\.?$", ".", first)


def env_facts(env_id: str) -> dict[str, Any]:
    """What a real ``gym.make(env_id)`` and its registration say."""
    import gymnasium as gym

    spec = gym.spec(env_id)
    env = gym.make(env_id)
    try:
        cls = type(env.unwrapped)
        return {
            "cls": cls,
            "doc": cls.__doc__ or "",
            "entry_point": spec.entry_point,
            "vector_entry_point": spec.vector_entry_point,
            "max_episode_steps": spec.max_episode_steps,
            "observation_space": env.observation_space,
            "action_space": env.action_space,
            "render_modes": list(env.metadata.get("render_modes", [])),
            "render_fps": env.metadata.get("render_fps"),
        }
    finally:
        env.close()


def env_page(env_id: str, facts: dict[str, Any], frame: str | None) -> str:
    cls = facts["cls"]
    qualname = f"{cls.__module__}.{cls.__qualname__}"
    vector = facts["vector_entry_point"]
    body = docstring_to_myst(facts["doc"])
    summary, _, sections = body.partition("\n")
    fps = facts["render_fps"]
    rows = [
        ("Make", f'`gym.make("{env_id}")`'),
        ("Action space", f"`{short_space(facts['action_space'])}`"),
        ("Observation space", f"`{short_space(facts['observation_space'])}`"),
        ("Entry point", f"`{facts['entry_point']}`"),
    ]
    if vector:
        rows.append(("Vector entry point", f"`{vector}`"))
    rows += [
        ("max_episode_steps", f"{facts['max_episode_steps']}"),
        ("Render modes", ", ".join(f'`"{mode}"`' for mode in facts["render_modes"])),
    ]
    if fps:
        rows.append(("render_fps", f"{fps}"))
    lines = [
        "<!-- Generated by docs/_ext/simplecar_envs.py from the env class's docstring: do not"
        " edit. -->",
        "",
        f"# {env_id}",
        "",
        # the class's own link target: {py:class} roles naming it land on this page
        f":::{{py:class}} {qualname}",
        ":no-typesetting:",
        ":::",
        "",
    ]
    if vector:
        module, _, name = vector.partition(":")
        lines += [f":::{{py:class}} {module}.{name}", ":no-typesetting:", ":::", ""]
    lines += [summary.strip(), ""]
    if frame:
        lines += [f"![a frame of {env_id}](../{frame})", ""]
    lines += ["| | |", "|---|---|", *(f"| {key} | {value} |" for key, value in rows), ""]
    lines += [
        "## Make it",
        "",
        "```python",
        "import gymnasium as gym",
        "",
        "import simplecar_env  # noqa: F401  (importing it registers the ids)",
        "",
        f'env = gym.make("{env_id}")',
        "obs, info = env.reset(seed=0)",
        "obs, reward, terminated, truncated, info = env.step(env.action_space.sample())",
        "```",
        "",
        sections.strip(),
        "",
        "## Registration",
        "",
        f'The class is `{qualname}`; this is what `gym.make("{env_id}")` shows:',
        "",
        "```text",
        f"entry_point:        {facts['entry_point']}",
        f"vector_entry_point: {vector}",
        f"max_episode_steps:  {facts['max_episode_steps']}",
        f"observation_space:  {facts['observation_space']}",
        f"action_space:       {facts['action_space']}",
        "```",
        "",
    ]
    return "\n".join(lines)


def envs_index(entries: list[tuple[str, dict[str, Any], str | None]]) -> str:
    lines = [
        "<!-- Generated by docs/_ext/simplecar_envs.py: do not edit. -->",
        "",
        "# Environments",
        "",
        "Every task of the suite is a Gymnasium id, registered when `simplecar_env` is "
        "imported; each page below is generated from the env class's docstring "
        "(`help(type(env.unwrapped))` shows the same text).",
        "",
        "| id | observation space | action space | summary |",
        "|---|---|---|---|",
    ]
    for env_id, facts, _ in entries:
        lines.append(
            f"| [{env_id}]({env_id}.md) | `{short_space(facts['observation_space'])}` "
            f"| `{short_space(facts['action_space'])}` | {summary_of(facts['doc'], env_id)} |"
        )
    framed = [(env_id, frame) for env_id, _, frame in entries if frame]
    if framed:
        lines += ["", "## Frames", ""]
        for env_id, frame in framed:
            lines += [
                f":::{{figure}} ../{frame}",
                f":alt: a frame of {env_id}",
                ":width: 300px",
                "",
                f"[{env_id}]({env_id}.md)",
                ":::",
                "",
            ]
    lines += ["", "```{toctree}", ":hidden:", "", *(env_id for env_id, _, _ in entries), "```"]
    return "\n".join(lines) + "\n"


def write_env_pages(srcdir: Path) -> list[Path]:
    from simplecar_env.tasks import ALL_TASKS

    folder = srcdir / ENVS_DIR
    folder.mkdir(exist_ok=True)
    entries = []
    written = []
    for env_id in ALL_TASKS:
        facts = env_facts(env_id)
        frame = frame_for(env_id, srcdir)
        entries.append((env_id, facts, frame))
        written.append(write_if_changed(folder / f"{env_id}.md", env_page(env_id, facts, frame)))
    written.append(write_if_changed(folder / "index.md", envs_index(entries)))
    for stale in set(folder.glob("*.md")) - set(written):  # an id no longer registered
        stale.unlink()
    return written


# -- the CLI reference -------------------------------------------------------------------------


@contextmanager
def _plain_help() -> Iterator[None]:
    """argparse's help at a fixed width, uncoloured, whatever the terminal."""
    saved = {key: os.environ.get(key) for key in ("COLUMNS", "NO_COLOR", "FORCE_COLOR")}
    os.environ["COLUMNS"] = str(HELP_COLUMNS)
    os.environ["NO_COLOR"] = "1"
    os.environ.pop("FORCE_COLOR", None)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _subparser(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[name]
    raise LookupError(f"{parser.prog} has no subcommands")


def cli_reference() -> str:
    from agents import cli

    with _plain_help():
        lines = [
            "<!-- Generated by docs/_ext/simplecar_envs.py from agents.cli: do not edit. -->",
            "",
            "## simplecar",
            "",
            "```text",
            cli.build_parser().format_help().rstrip(),
            "```",
            "",
        ]
        for name in cli.SUBCOMMANDS:
            try:
                parser = cli.build_parser(name)
            except ImportError as exc:  # a subcommand whose module is not there yet
                # a warning, not info: -W fails the build rather than ship a page without it
                logger.warning(
                    f"simplecar_envs: `simplecar {name}` left out of the CLI page: {exc}"
                )
                continue
            lines += [
                f"## simplecar {name}",
                "",
                "```text",
                _subparser(parser, name).format_help().rstrip(),
                "```",
                "",
            ]
    return "\n".join(lines)


def write_cli(srcdir: Path) -> Path:
    folder = srcdir / GENERATED_DIR
    folder.mkdir(exist_ok=True)
    return write_if_changed(folder / "cli.md", cli_reference())


# -- plumbing ----------------------------------------------------------------------------------


def write_if_changed(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` unless it holds it already (so Sphinx rebuilds nothing)."""
    if path.is_file() and path.read_text(encoding="utf-8") == text:
        return path
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


def generate(app: Sphinx) -> None:
    srcdir = Path(app.srcdir)
    write_env_pages(srcdir)
    write_cli(srcdir)


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("builder-inited", generate)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
