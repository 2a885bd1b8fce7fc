"""A throw-away ``skyloc`` package tree for the tests of the source checkers (not a test module itself).

The import-layering test (tests/test_layering.py) and the private-kernel test
(tests/test_kernel_surface.py) each run their ast walk on a small package that holds one instance of
every kind of import they must see, to show the checker finds them.
"""

import pathlib


def write_package(root: pathlib.Path, modules: dict[str, str]) -> pathlib.Path:
    """Write ``root/skyloc`` with one file per entry of ``modules``; returns the package folder.

    ``modules`` maps a path inside the package (``"model/ranging.py"``) to its source. Every folder
    of the tree, the package itself included, gets an empty ``__init__.py``.
    """
    pkg = root / "skyloc"
    for rel, source in modules.items():
        path = pkg / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    for folder in {pkg, *(p.parent for p in pkg.rglob("*.py"))}:
        init = folder / "__init__.py"
        if not init.exists():
            init.write_text("")
    return pkg
