"""The examples in skyloc's docstrings run: every module's doctests are part of the suite."""

import doctest
import importlib
import pkgutil

import pytest

import skyloc

#: Modules whose import needs an optional dependency or starts the CLI are left to their own tests.
SKIP = {"skyloc.cli.main", "skyloc.__main__"}


def _modules():
    for m in pkgutil.walk_packages(skyloc.__path__, "skyloc."):
        if m.name not in SKIP:
            yield m.name


@pytest.mark.parametrize("name", ["skyloc", *_modules()])
def test_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples of {name} failed"


def test_the_architecture_docs_examples_run():
    """docs/architecture.md's "Adding a planner" block, in a process of its own (it registers a planner)."""
    import pathlib
    import subprocess
    import sys

    doc = pathlib.Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
    out = subprocess.run([sys.executable, "-m", "doctest", "-o", "ELLIPSIS", "-o", "NORMALIZE_WHITESPACE", str(doc)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
