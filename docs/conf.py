"""Sphinx configuration of SimpleCar's documentation site (Sphinx + MyST + furo, the toolchain
of Gymnasium and stable-baselines3).

Build it with zero warnings (the README's docs command)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Nothing is fetched at build time (no intersphinx): the build runs offline. The pages of the
environments (``envs/``) and the CLI reference's body (``_generated/``) are written at build
time by the local extension ``_ext/simplecar_envs.py`` from the env classes' docstrings and
``agents.cli``'s parser; both folders are git-ignored, so the repository never holds a stale
copy.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))  # the checkout's packages, installed or not
# Headless: importing the envs (and pygame through them) must not need a display.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import simplecar_env  # noqa: E402

project = "SimpleCar"
author = "SimpleCar's authors"
copyright = "SimpleCar's authors"  # noqa: A001  (Sphinx's name)
release = version = simplecar_env.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # some docstrings have Google-style "Args:" / "Returns:" blocks
    "markdown_docstrings",  # docs/_ext: the docstrings' Markdown-isms as RST, for autodoc
    "simplecar_envs",  # docs/_ext: the env pages and the CLI reference, generated
]

source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "_generated",  # included by cli.md, not pages of their own
    "robustness",  # the robustness grids' raw outputs (their .md is a command's report)
    "results/*/**",  # raw command outputs that a results page includes, not pages
    "**/.ipynb_checkpoints",
]

# -- MyST --------------------------------------------------------------------------------------
# No dollarmath: MathJax would be fetched from a CDN when a page is viewed, and the site must
# read offline; the equations are Unicode text.
myst_enable_extensions = ["colon_fence", "deflist", "fieldlist"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links, as GitHub renders them

# -- autodoc -----------------------------------------------------------------------------------
autodoc_default_options = {"show-inheritance": True}  # api.md says :members: per module
autodoc_inherit_docstrings = False  # an override without its own docstring shows none, not
# Gymnasium's or SB3's (which are theirs to document, in their own dialects)
autodoc_member_order = "bysource"
autodoc_typehints = "description"  # the signature stays short; types go beside the fields
autodoc_typehints_description_target = "documented"  # no bare lists of undocumented fields
autodoc_preserve_defaults = True  # a default shows as written, not as a long repr
napoleon_google_docstring = True
napoleon_numpy_docstring = False

# -- HTML --------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"SimpleCar {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
