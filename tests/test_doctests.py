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
