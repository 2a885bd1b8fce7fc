"""JSON values from skyloc's results: numpy scalars and arrays, tuples, mappings, non-finite floats."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["to_jsonable", "dumps"]


def to_jsonable(obj: Any) -> Any:
    """Recursively turn numpy scalars/arrays, tuples, mappings and non-finite floats into JSON values.

    Non-finite floats become ``null`` (JSON has no NaN).

    >>> to_jsonable({"a": np.float64("nan"), "b": (1, np.int64(2))})
    {'a': None, 'b': [1, 2]}
    """
    t = type(obj)  # the plain types first, without ABC checks: a plan's JSON has ~10^4 numbers (start-up)
    if t is float:
        return obj if math.isfinite(obj) else None
    if t is int or t is str or t is bool or obj is None:
        return obj
    if t is list or t is tuple:
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            return obj.tolist()  # already JSON values: a plan's waypoints need no walk (start-up, issue 27)
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "value") and hasattr(obj, "name") and isinstance(obj.value, int):
        return int(obj.value)  # IntEnum members (Reason)
    return obj


class _Unplain(Exception):
    """A value :func:`dumps` leaves to :func:`json.dumps` (not one of to_jsonable's plain types)."""


_NUMBERS = (int, float, bool, type(None))


def dumps(obj: Any, indent: int = 2) -> str:
    """``json.dumps(obj, indent=indent)``, the same text, about 5x faster on a plan's waypoints.

    With an indent, :mod:`json` encodes in pure Python, one generator step per number: for a plan
    of 10^4 waypoints that is most of ``skyloc plan ... --json`` (issue 27). Here each list of numbers
    (a waypoint, a list of them) is encoded by json's C encoder in one call and laid out as json would
    lay it out. Values other than to_jsonable's plain types (str keys, lists, dicts, str, numbers)
    go to :func:`json.dumps` as a whole.

    >>> import json
    >>> doc = {"w": [[0.5, 1.0], [2.0, -3.0]], "n": None}
    >>> dumps(doc) == json.dumps(doc, indent=2)
    True
    """
    import json

    parts: list[str] = []
    try:
        _dump(obj, 0, indent, parts, json)
    except _Unplain:
        return json.dumps(obj, indent=indent)
    return "".join(parts)


def _dump(obj: Any, level: int, indent: int, out: list[str], json: Any) -> None:
    t = type(obj)
    if t is dict:
        if not obj:
            out.append("{}")
            return
        pad = "\n" + " " * (indent * (level + 1))
        sep = "{"
        for k, v in obj.items():
            if type(k) is not str:
                raise _Unplain
            out.append(f"{sep}{pad}{json.encoder.encode_basestring_ascii(k)}: ")
            _dump(v, level + 1, indent, out, json)
            sep = ","
        out.append("\n" + " " * (indent * level) + "}")
    elif t is list or t is tuple:
        if not obj:
            out.append("[]")
            return
        pad = "\n" + " " * (indent * (level + 1))
        end = "\n" + " " * (indent * level) + "]"
        if all(type(v) in _NUMBERS for v in obj):  # numbers hold no ", ": split the C encoder's line
            out.append("[" + pad + ("," + pad).join(json.dumps(obj)[1:-1].split(", ")) + end)
            return
        if all((type(v) is list or type(v) is tuple) and v and all(type(x) in _NUMBERS for x in v) for v in obj):
            inner = "\n" + " " * (indent * (level + 2))    # a list of number lists (waypoints): one C call
            rows = json.dumps(obj)[2:-2].split("], [")
            out.append("[" + pad + ("," + pad).join("[" + inner + ("," + inner).join(r.split(", ")) + pad + "]"
                                                     for r in rows) + end)
            return
        sep = "["
        for v in obj:
            out.append(sep + pad)
            _dump(v, level + 1, indent, out, json)
            sep = ","
        out.append(end)
    elif t is str or t in _NUMBERS:
        out.append(json.dumps(obj))
    else:
        raise _Unplain
