"""The curated root API: every name exported resolves, and the package docstring example runs."""

import doctest

import skyloc


def test_all_names_resolve():
    for name in skyloc.__all__:
        assert getattr(skyloc, name) is not None, name


def test_package_doctest():
    assert doctest.testmod(skyloc).failed == 0
