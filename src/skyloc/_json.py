"""JSON values from skyloc's results: numpy scalars and arrays, tuples, mappings, non-finite floats."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["to_jsonable"]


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
