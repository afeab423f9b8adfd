"""Sphinx extension: the project's Markdown-flavoured docstrings as reStructuredText for autodoc.

The docstrings are RST where it matters to Sphinx (``literals``, ``:class:`` roles, ``::``
literal blocks, Google-style ``Args:`` for napoleon) and Markdown where it reads better in
``help()``: ``## Headings``, pipe tables, ``|x|`` for an absolute value, `code` in single
backticks, lists straight under a line of text, and indented command lines without ``::``.
autodoc parses a docstring as RST, where those are warnings (substitution references, line
blocks, unexpected indentation). On ``autodoc-process-docstring``, before napoleon reads the
lines, this rewrites them, never touching a literal block or a directive's body:

- ``## Heading`` becomes a ``.. rubric::``;
- a pipe table becomes a ``.. list-table::`` (a row whose first cell is empty continues the
  row above it); a grid table whose lines differ in length (misaligned: docutils would refuse
  it) is shown as a literal block;
- ``|`` outside literals is escaped, so ``|v|`` is text, not a substitution;
- `code` in single backticks becomes an RST literal;
- a list gets the blank lines RST wants around it;
- an indented block after a blank line under plain text becomes a literal block;
- a Google-style field naming several parameters (``config, **overrides:``) has its stars
  escaped, which napoleon does only for a lone ``*args`` or ``**kwargs``.

The docstrings themselves stay as they are: ``help()`` shows them as written.
"""

from __future__ import annotations

import re
from typing import Any

from sphinx.application import Sphinx

_HEADING = re.compile(r"^(\s*)#{1,6}\s+(.+?)\s*#*\s*$")
_BULLET = re.compile(r"^(\s*)([-*+]|\d+[.)])\s+\S")
_PIPE_ROW = re.compile(r"^\s*\|.*\|\s*$")
_PIPE_RULE = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")
_GRID_BORDER = re.compile(r"^\s*\+[-=+]+\+\s*$")
_DIRECTIVE = re.compile(r"^\s*\.\.\s")
_MULTI_PARAM = re.compile(r"^(\s+)(\w+(?:,\s*\*{0,2}\w+)+)(\s*(?:\([^)]*\))?\s*:)")
# literals and roles, kept as they are; everything between them is text
_INLINE_CODE = re.compile(r"(``.+?``|:[\w:.+-]+:`[^`]*`|`[^`]+`_{1,2}|`[^`]+`)")
_GOOGLE_SECTIONS = re.compile(
    r"^\s*(Args|Arguments|Parameters|Keyword Args|Returns|Yields|Raises|Attributes|Example|"
    r"Examples|Note|Notes|Warning|Warnings|See Also|Todo|Methods)\s*:\s*$"
)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _text(segment: str) -> str:
    """Plain text (no literals in it) made safe for RST: its pipes escaped."""
    return segment.replace("\\|", "|").replace("|", "\\|")


def _inline(line: str, in_literal: bool = False) -> tuple[str, bool]:
    """A line's text made safe, its literals and roles kept, Markdown `code` an RST literal.

    ``in_literal``: the line starts inside an RST literal opened on a line above (one may
    span lines); the second value says whether this line leaves one open."""
    head = ""
    if in_literal:
        end = line.find("``")
        if end < 0:
            return line, True
        head, line = line[: end + 2], line[end + 2 :]
    out = [head]
    for k, part in enumerate(_INLINE_CODE.split(line)):
        if k % 2 == 0:
            opened = part.find("``")  # a literal that goes on on the next line
            if opened >= 0:
                out += [_text(part[:opened]), part[opened:]]
                return "".join(out), True
            out.append(_text(part))
        elif part.startswith(("``", ":")) or part.endswith("_"):
            out.append(part)
        else:
            out.append(f"``{part[1:-1]}``")
    return "".join(out), False


def _one_line(text: str) -> str:
    return _inline(text)[0]


def _cells(row: str) -> list[str]:
    """A pipe table row's cells; a pipe inside an RST literal, or escaped, is no separator."""
    body = row.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    cells, cell, k = [], "", 0
    while k < len(body):
        if body.startswith("``", k):
            close = body.find("``", k + 2)
            close = len(body) if close < 0 else close + 2
            cell, k = cell + body[k:close], close
        elif body.startswith("\\|", k):
            cell, k = cell + "|", k + 2
        elif body[k] == "|":
            cells.append(cell.strip())
            cell, k = "", k + 1
        else:
            cell, k = cell + body[k], k + 1
    return [*cells, cell.strip()]


def _list_table(rows: list[str], indent: str) -> list[str]:
    header, body = _cells(rows[0]), [_cells(row) for row in rows[2:]]
    merged: list[list[str]] = []
    for cells in body:
        if merged and not cells[0] and len(cells) == len(merged[-1]):
            merged[-1] = [f"{a} {b}".strip() for a, b in zip(merged[-1], cells, strict=True)]
        else:
            merged.append(cells)
    out = [f"{indent}.. list-table::", f"{indent}   :header-rows: 1", ""]
    for cells in [header, *merged]:
        for k, cell in enumerate(cells):
            lead = "* -" if k == 0 else "  -"
            out.append(f"{indent}   {lead} {_one_line(cell)}".rstrip())
    return [*out, ""]


def markdown_to_rst(lines: list[str]) -> list[str]:
    """The rewritten lines (see the module's docstring)."""
    out: list[str] = []
    i = 0
    list_indent: int | None = None  # the bullet column of the list we are in, if any
    in_literal = False  # inside an inline literal that began on a line above
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        prev = out[-1] if out else ""

        # a directive, or a paragraph ending "::": its indented body is copied as it is
        if _DIRECTIVE.match(line) or (stripped.endswith("::") and not _PIPE_ROW.match(line)):
            out.append(line if _DIRECTIVE.match(line) else _one_line(line))
            base, i = _indent(line), i + 1
            while i < len(lines) and (not lines[i].strip() or _indent(lines[i]) > base):
                out.append(lines[i])
                i += 1
            list_indent = None
            continue

        # a grid table: kept if aligned, else shown as text
        if _GRID_BORDER.match(line):
            j = i
            while j < len(lines) and lines[j].strip() and lines[j].lstrip()[:1] in "+|":
                j += 1
            table = lines[i:j]
            if len({len(row.rstrip()) for row in table}) > 1:
                pad = " " * _indent(line)
                out += ["" if prev.strip() else "", f"{pad}::", ""]
                out += [f"{pad}    {row}" for row in table]
                out.append("")
            else:
                out += table
            i = j
            continue

        # a pipe table
        if _PIPE_ROW.match(line) and i + 1 < len(lines) and _PIPE_RULE.match(lines[i + 1]):
            j = i + 2
            while j < len(lines) and _PIPE_ROW.match(lines[j]):
                j += 1
            if prev.strip():
                out.append("")
            out += _list_table(lines[i:j], " " * _indent(line))
            i = j
            list_indent = None
            continue

        heading = _HEADING.match(line)
        if heading:
            if prev.strip():
                out.append("")
            out += [f"{heading.group(1)}.. rubric:: {_one_line(heading.group(2))}", ""]
            i += 1
            list_indent = None
            continue

        bullet = _BULLET.match(line)
        if bullet:
            col = len(bullet.group(1))
            continues = list_indent is not None and col >= list_indent
            if prev.strip() and not continues:
                out.append("")  # a list straight under a line of text
            list_indent = col if not continues or list_indent is None else list_indent
        elif stripped and list_indent is not None and _indent(line) <= list_indent:
            if prev.strip():
                out.append("")  # the text after a list
            list_indent = None
        elif not stripped and list_indent is not None:
            nxt = next((x for x in lines[i + 1 :] if x.strip()), "")
            if _indent(nxt) <= list_indent and not _BULLET.match(nxt):
                list_indent = None

        # an indented block after a blank line under plain text: a literal block
        if stripped and not prev.strip() and list_indent is None and _indent(line) >= 4 and out:
            last = next((x for x in reversed(out) if x.strip()), "")
            if (
                _indent(last) == 0
                and not _GOOGLE_SECTIONS.match(last)
                and not _BULLET.match(last)
                and _indent(line) > 0
            ):
                out += ["::", ""]
                while i < len(lines) and (not lines[i].strip() or _indent(lines[i]) >= 4):
                    out.append(lines[i])
                    i += 1
                continue

        multi = _MULTI_PARAM.match(line)
        if multi and "*" in multi.group(2):
            names = multi.group(2).replace("*", "\\*")
            rest, in_literal = _inline(line[multi.end() :], in_literal)
            out.append(f"{multi.group(1)}{names}{multi.group(3)}{rest}")
        else:
            text, in_literal = _inline(line, in_literal)
            out.append(text)
        i += 1
    return out


def _process(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    lines[:] = markdown_to_rst(lines)


def setup(app: Sphinx) -> dict[str, Any]:
    # before napoleon (priority 500), which turns "Args:" into fields
    app.connect("autodoc-process-docstring", _process, priority=400)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
