"""Plain option values without pydantic: typer's coercion, minus its start-up cost (issue 27).

typer (>= 0.2x, here 0.29) converts every parameter value through a pydantic ``TypeAdapter``, built the
first time the parameter is processed, so any command imports pydantic (0.1-0.2 s, as much as numpy)
even for ``--precision 0.3`` or a default left alone. :func:`install` gives each parameter of a
built command a runtime converter that handles the plain cases itself, with the result pydantic
gives -- no value (None), a ``float``/``int``/``str`` option without typer-level bounds given a value of
its type or a plain decimal string -- and hands anything else (a path, a choice, a list, a malformed
number) to typer's own converter, built on first need, so every error message stays typer's.
``tests/test_cli_coercion.py`` checks both give the same values and errors. Where typer's internals
differ (another typer version), :func:`install` changes nothing.
"""

from __future__ import annotations

import math
import re
from typing import Any

__all__ = ["install"]

#: Plain decimal numbers: the strings on which Python's float()/int() and pydantic agree exactly
#: (both round correctly); anything else (spaces, underscores, hex, inf) goes to typer's converter.
_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?\Z")
_INT = re.compile(r"[+-]?\d{1,18}\Z")


class PlainValues:
    """A typer ``RuntimeParam`` for one parameter: plain values here, the rest through typer's own."""

    def __init__(self, descriptor: Any, build: Any) -> None:
        self._descriptor = descriptor
        self._build = build
        self._typer: Any = None
        info = descriptor.parameter_info
        ann = descriptor.validation_annotation
        plain = (ann in (float, int, str) and getattr(info, "parser", None) is None
                 and getattr(info, "min", None) is None and getattr(info, "max", None) is None)
        self._kind = ann if plain else None

    def typer_param(self) -> Any:
        """typer's own converter of this parameter (imports pydantic)."""
        if self._typer is None:
            self._typer = self._build(self._descriptor)
        return self._typer

    def _plain(self, value: Any) -> tuple[bool, Any]:
        kind = self._kind
        if kind is str:
            return (True, value) if isinstance(value, str) else (False, None)
        if isinstance(value, bool):
            return False, None
        if kind is float:
            if isinstance(value, float):
                return True, value
            if isinstance(value, int):
                return True, float(value)
            if isinstance(value, str) and _FLOAT.match(value) and math.isfinite(float(value)):
                return True, float(value)
        elif kind is int:
            if isinstance(value, int):
                return True, value
            if isinstance(value, str) and _INT.match(value):
                return True, int(value)
        return False, None

    def coerce(self, value: Any, param: Any, ctx: Any) -> Any:
        """The parameter's value (typer's ``RuntimeParam.coerce``)."""
        multi = param.multiple or param.nargs == -1
        if value is None:
            return () if multi else None
        if not multi and self._kind is not None:
            done, out = self._plain(value)
            if done:
                return out
        return self.typer_param().coerce(value, param=param, ctx=ctx)


def fill(params: list) -> list:
    """Give every typer parameter in ``params`` that has no converter yet a :class:`PlainValues`.

    Returns ``params``. A no-op where typer has no lazy per-parameter converter to replace.
    """
    try:
        from typer._coercion import build_runtime_param
    except ImportError:  # pragma: no cover - another typer: its own coercion, unchanged
        return params
    for p in params:
        if getattr(p, "_runtime_param", 0) is None and hasattr(p, "type_descriptor"):
            p._runtime_param = PlainValues(p.type_descriptor, build_runtime_param)
    return params


def install(command: Any) -> Any:
    """:func:`fill` the parameters of ``command`` and its subcommands whenever click asks for them.

    Click's ``get_params(ctx)`` adds the help option on first call, so each command's method is
    wrapped (on the instance). Returns ``command``.
    """
    stack = [command]
    while stack:
        cmd = stack.pop()
        stack += list(getattr(cmd, "commands", {}).values())
        own = getattr(cmd, "get_params", None)
        if own is not None and not getattr(own, "_fills", False):
            def get_params(ctx: Any, _own: Any = own) -> list:
                return fill(_own(ctx))

            get_params._fills = True  # type: ignore[attr-defined]
            cmd.get_params = get_params
    return command
