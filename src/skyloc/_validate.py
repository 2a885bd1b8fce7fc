"""Declarative parameter checks with one error-message format, and :class:`Param`, a declared parameter.

Format (borrowed from scikit-learn): ``The 'i_w' parameter of plan_omni must be > 0. Got -2 instead.``
:class:`Param` (re-exported by :mod:`skyloc.planning.contract`) lives in this lowest layer so that
every layer can read the declarations: the scenario's and the threat model's in :mod:`skyloc.scenario`
(:data:`skyloc.secure.threat.THREAT_PARAMS` names five of them), the rest in
:mod:`skyloc.planning.params` (which lists them all). :class:`KeywordSettings` is the base of the
settings objects that replaced wide signatures (``MissionOptions``, ``AttackSettings``,
``FlightSettings``): the earlier keywords applied over the object.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any, ClassVar, TypeVar

from .exceptions import ParameterError

__all__ = ["check_positive", "check_nonnegative", "check_range", "check_int", "Param", "KeywordSettings"]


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


@dataclass(frozen=True)
class Param:
    """One parameter of a planner (or of the scenario): name, CLI option, type, constraint, help.

    ``name`` is the keyword the planner functions take (SI units), ``option`` the CLI spelling.
    ``to_si`` converts a CLI value to the planner's unit (e.g. degrees to radians).

    >>> Param("i_w", "--iw", float, 2.0, "inter-waypoint distance", "m", gt=0).check(5)
    5.0
    >>> Param("i_w", "--iw", float, 2.0, "inter-waypoint distance", "m", gt=0).check(-2)
    Traceback (most recent call last):
    ...
    skyloc.exceptions.ParameterError: --iw must be > 0 m. Got -2.
    """

    name: str
    option: str
    kind: type = float
    default: Any = None
    help: str = ""
    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] | None = None
    aliases: tuple[str, ...] = ()
    to_si: Callable[[Any], Any] | None = None
    #: Heavy work grows like 1/value or value^k: the CLI guards refuse values beyond this.
    soft_max: float | None = None

    def rule(self) -> str:
        """The constraint in words, e.g. ``"> 0 m"``."""
        bits = []
        if self.gt is not None:
            bits.append(f"> {self.gt:g}")
        if self.ge is not None:
            bits.append(f">= {self.ge:g}")
        if self.lt is not None:
            bits.append(f"< {self.lt:g}")
        if self.le is not None:
            bits.append(f"<= {self.le:g}")
        if self.choices:
            bits.append("one of " + ", ".join(self.choices))
        txt = " and ".join(bits)
        return f"{txt} {self.unit}".strip() if txt and self.unit and not self.choices else txt

    def check(self, value: Any) -> Any:
        """Validate and convert ``value`` (CLI units); :class:`ParameterError` names the option."""
        if value is None:
            return None
        if self.choices is not None:
            choice = str(value)
            if choice not in self.choices:
                raise ParameterError(f"{self.option} must be one of {', '.join(self.choices)}. Got {value!r}.")
            return choice
        if self.kind in (float, int):
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{self.option} must be a number{self._unit_txt()}. Got {value!r}.") from None
            bad = not math.isfinite(v)
            bad |= self.gt is not None and not v > self.gt
            bad |= self.ge is not None and not v >= self.ge
            bad |= self.lt is not None and not v < self.lt
            bad |= self.le is not None and not v <= self.le
            if self.kind is int and not bad and v != int(v):
                raise ParameterError(f"{self.option} must be an integer. Got {value!r}.")
            if bad:
                what = f"an integer {self.rule()}".strip() if self.kind is int else (self.rule() or "finite")
                raise ParameterError(f"{self.option} must be {what}. Got {value!r}.")
            return int(v) if self.kind is int else v
        return value

    def _unit_txt(self) -> str:
        return f" in {self.unit}" if self.unit else ""


_S = TypeVar("_S", bound="KeywordSettings")


class KeywordSettings:
    """Base of a frozen settings dataclass that replaced a wide signature (issue 22).

    The function taking the settings still accepts the keywords of its earlier signature for one
    release; :meth:`with_keywords` applies them over the object. ``_where`` names that function
    for the error, as Python's own call would.
    """

    _where: ClassVar[str] = ""

    def with_keywords(self: _S, keywords: dict[str, Any], where: str | None = None) -> _S:
        """These settings with the keywords of the same names applied (the earlier signature).

        Raises
        ------
        TypeError
            A keyword that is no setting.
        """
        dc: Any = self  # a dataclass: every subclass is one
        unknown = sorted(set(keywords) - {f.name for f in fields(dc)})
        if unknown:
            raise TypeError(f"{where or self._where}() got an unexpected keyword argument {unknown[0]!r}")
        return replace(dc, **keywords) if keywords else self
