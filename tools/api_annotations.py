"""Which public functions of skyloc lack type hints (issue 28).

``python tools/api_annotations.py`` imports every module of the package (the CLI apart: typer
builds its annotations at run time) and lists, per module, the functions of its ``__all__`` with a
parameter or the return value unannotated; the last line is the count. The root API
(``skyloc.__all__``) is checked by mypy through the ``TYPE_CHECKING`` block of skyloc/__init__.py.
``--max N`` exits 1 above N (tests/test_typing.py holds the count there, so it cannot grow).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import sys


def unannotated() -> tuple[int, dict[str, list[str]]]:
    """(number of public functions, module -> the names of those with a missing annotation)."""
    import skyloc

    total, out, seen = 0, {}, set()
    for info in pkgutil.walk_packages(skyloc.__path__, "skyloc."):
        if info.name.startswith("skyloc.cli") or info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        if mod.__name__ in seen:  # an old import path that is the moved module itself (skyloc._compat)
            continue
        seen.add(mod.__name__)
        for name in getattr(mod, "__all__", []):
            fn = getattr(mod, name, None)
            if not inspect.isfunction(fn) or fn.__module__ != mod.__name__:
                continue  # classes, constants and re-exports are counted where they are defined
            total += 1
            sig = inspect.signature(fn)
            bare = [p for p in sig.parameters.values()
                    if p.annotation is inspect.Parameter.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
            if bare or sig.return_annotation is inspect.Signature.empty:
                out.setdefault(mod.__name__, []).append(name)
    return total, out


def main(argv: list[str] | None = None) -> int:
    """Print the list and the count; exit 1 when the count is above ``--max N`` (tests/test_typing.py)."""
    parser = argparse.ArgumentParser(description="Public functions of skyloc without type hints.")
    parser.add_argument("--max", type=int, default=None, metavar="N",
                        help="fail (exit 1) when more than N public functions lack a hint")
    args = parser.parse_args(argv)
    total, missing = unannotated()
    for mod, names in sorted(missing.items()):
        print(f"{mod}: {', '.join(names)}")
    n = sum(len(v) for v in missing.values())
    print(f"{n} of {total} public functions have a parameter or the return value unannotated")
    if args.max is not None and n > args.max:
        print(f"more than --max {args.max}: annotate the functions listed above", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
