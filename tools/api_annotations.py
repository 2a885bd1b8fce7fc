"""Which public functions and methods of skyloc lack type hints (issue 28).

``python tools/api_annotations.py`` imports every module of the package (the CLI apart: typer
builds its annotations at run time) and lists, per module, the public callables with a parameter
or the return value unannotated; the last lines are the counts. Counted:

- functions: the functions of a module's ``__all__`` defined in that module;
- methods: of each class of a module's ``__all__`` defined in that module, the members the class
  itself defines (``vars(cls)``; inherited ones are counted where they are defined) in that module:
  plain, static and class methods, properties (getter, setter, deleter) and cached properties,
  named without a leading ``_``, plus ``__init__`` and ``__call__``; other dunders, and members
  generated elsewhere (e.g. by ``typing.Protocol``), are not. ``self``/``cls`` need no hint. A
  dataclass's generated ``__init__`` is annotated from its fields.

The root API (``skyloc.__all__``) is checked by mypy through the ``TYPE_CHECKING`` block of
skyloc/__init__.py. ``--max N`` exits 1 when functions and methods together are above N
(tests/test_typing.py holds the count there, so it cannot grow).
"""

from __future__ import annotations

import argparse
import functools
import importlib
import inspect
import pkgutil
import sys
from collections.abc import Callable, Iterator


def _bare(fn: Callable, bound: bool) -> bool:
    """True when a parameter (``self``/``cls`` of a bound one apart) or the return is unannotated."""
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())[1 if bound else 0:]
    bare = [p for p in params
            if p.annotation is inspect.Parameter.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    return bool(bare) or sig.return_annotation is inspect.Signature.empty


def _methods(cls: type) -> Iterator[tuple[str, Callable, bool]]:
    """(name, function, takes self/cls) of the public members ``cls`` defines itself (rule above)."""
    for name, member in vars(cls).items():
        if name.startswith("_") and name not in ("__init__", "__call__"):
            continue
        if isinstance(member, property):
            parts = [(f"{name}.{kind}", f) for kind, f in
                     (("fget", member.fget), ("fset", member.fset), ("fdel", member.fdel)) if f is not None]
            for label, f in parts:
                if getattr(f, "__module__", None) == cls.__module__:
                    yield (name if label.endswith("fget") else label), f, True
            continue
        if isinstance(member, staticmethod):
            fn, bound = member.__func__, False
        elif isinstance(member, classmethod):
            fn, bound = member.__func__, True
        elif isinstance(member, functools.cached_property):
            fn, bound = member.func, True
        elif inspect.isfunction(member):
            fn, bound = member, True
        else:
            continue
        if getattr(fn, "__module__", None) == cls.__module__:
            yield name, fn, bound


def unannotated() -> tuple[int, int, dict[str, list[str]]]:
    """(public functions, public methods, module -> the names of those with a missing annotation).

    A method is named ``Class.name`` (a property's setter ``Class.name.fset``).
    """
    import skyloc

    n_fn, n_meth, out, seen = 0, 0, {}, set()
    for info in pkgutil.walk_packages(skyloc.__path__, "skyloc."):
        if info.name.startswith("skyloc.cli") or info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        if mod.__name__ in seen:  # an old import path that is the moved module itself (skyloc._compat)
            continue
        seen.add(mod.__name__)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if getattr(obj, "__module__", None) != mod.__name__:
                continue  # constants and re-exports are counted where they are defined
            if inspect.isfunction(obj):
                n_fn += 1
                if _bare(obj, bound=False):
                    out.setdefault(mod.__name__, []).append(name)
            elif inspect.isclass(obj):
                for meth, fn, bound in _methods(obj):
                    n_meth += 1
                    if _bare(fn, bound):
                        out.setdefault(mod.__name__, []).append(f"{name}.{meth}")
    return n_fn, n_meth, out


def main(argv: list[str] | None = None) -> int:
    """Print the list and the counts; exit 1 when the count is above ``--max N`` (tests/test_typing.py)."""
    parser = argparse.ArgumentParser(description="Public functions and methods of skyloc without type hints.")
    parser.add_argument("--max", type=int, default=None, metavar="N",
                        help="fail (exit 1) when more than N public functions and methods lack a hint")
    args = parser.parse_args(argv)
    n_fn, n_meth, missing = unannotated()
    for mod, names in sorted(missing.items()):
        print(f"{mod}: {', '.join(names)}")
    bad = [n for names in missing.values() for n in names]
    bad_meth = sum("." in n for n in bad)
    print(f"{len(bad) - bad_meth} of {n_fn} public functions have a parameter or the return value unannotated")
    print(f"{bad_meth} of {n_meth} public methods have a parameter or the return value unannotated")
    if args.max is not None and len(bad) > args.max:
        print(f"more than --max {args.max}: annotate the functions and methods listed above", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
