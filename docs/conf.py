"""Sphinx configuration of skyloc's documentation: the API reference and the project's pages.

Build (offline): ``make docs`` (``sphinx-build -W -b html docs docs/_build/html``). The API
reference is generated from the numpydoc docstrings of the curated root API (``skyloc.__all__``);
the pages are the Markdown files of docs/ (architecture, decisions, the reproduction report),
read through MyST.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

import skyloc  # noqa: E402  (after the path: the checkout's sources, not another install)

project = "skyloc"
author = "the skyloc developers"
copyright = "2026, the skyloc developers"  # noqa: A001  (Sphinx's name)
release = version = skyloc.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "reproduction/*/summary.md", "reproduction/sweep"]
# the mathjax script is referenced, never fetched at build time: the build stays offline
myst_heading_anchors = 4          # GitHub-style #anchors of the Markdown pages resolve
myst_enable_extensions = ["dollarmath"]
suppress_warnings = ["myst.header"]

autosummary_generate = True
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False   # classes list their documented attributes, not every method
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"skyloc {release}"


def _write_api_page() -> None:
    """docs/api.rst: one autosummary over ``skyloc.__all__`` (the list cannot drift from the code)."""
    names = [n for n in skyloc.__all__ if n != "__version__"]
    lines = ["API reference", "=============", "",
             "The curated public API: ``import skyloc`` re-exports these names (``skyloc.__all__``).", "",
             ".. currentmodule:: skyloc", "", ".. autosummary::", "   :toctree: _autosummary", ""]
    lines += [f"   {n}" for n in names]
    text = "\n".join(lines) + "\n"
    page = HERE / "api.rst"
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


_write_api_page()


def _escape_bars(app, what, name, obj, options, lines) -> None:
    """The docstrings write |x| for an absolute value or a norm (plain text, as in the thesis).

    reStructuredText would read ``|...|`` as a substitution: escape the bars, except in the rows of
    a grid table and inside inline literals.
    """
    for i, line in enumerate(lines):
        row = line.strip()
        if row.startswith(("+-", "+=")) or (len(row) > 1 and row[0] == row[-1] == "|"):  # a grid table
            continue
        parts = re.split(r"(``.*?``)", line)
        lines[i] = "".join(p if p.startswith("``") else re.sub(r"(?<!\\)\|", r"\\|", p) for p in parts)


def setup(app):
    """Sphinx hook: escape the docstrings' bars before numpydoc (priority 500) rewrites them into reST."""
    app.connect("autodoc-process-docstring", _escape_bars, priority=100)
