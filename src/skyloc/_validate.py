"""Declarative parameter checks with one error-message format.

Format (borrowed from scikit-learn): ``The 'i_w' parameter of plan_omni must be > 0. Got -2 instead.``
"""

from __future__ import annotations

import math

from .exceptions import ParameterError

__all__ = ["check_positive", "check_nonnegative", "check_range", "check_int"]


def _fail(name: str, where: str, rule: str, value: object) -> None:
    raise ParameterError(f"The '{name}' parameter of {where} must be {rule}. Got {value!r} instead.")


def check_positive(name: str, value: float, where: str) -> float:
    """Return ``float(value)`` if it is finite and > 0, else raise :class:`ParameterError`."""
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        _fail(name, where, "> 0", value)
    return v


def check_nonnegative(name: str, value: float, where: str) -> float:
    """Return ``float(value)`` if it is finite and >= 0, else raise :class:`ParameterError`."""
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        _fail(name, where, ">= 0", value)
    return v


def check_range(name: str, value: float, where: str, lo: float, hi: float,
                lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``float(value)`` if it lies in the interval, else raise :class:`ParameterError`."""
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        _fail(name, where, f"in {lb}{lo}, {hi}{rb}", value)
    return v


def check_int(name: str, value: int, where: str, minimum: int = 0) -> int:
    """Return ``int(value)`` if it is an integer >= ``minimum``, else raise."""
    try:
        iv = int(value)
    except (TypeError, ValueError):
        _fail(name, where, f"an integer >= {minimum}", value)
    if iv != value or iv < minimum:
        _fail(name, where, f"an integer >= {minimum}", value)
    return iv
