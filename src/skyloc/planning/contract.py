"""The planning layer's data of the planner contract: :class:`Param`, :class:`Design`, :class:`CheckResult`.

A planner's parameters are declarative :class:`Param` s, its cheap design a :class:`Design`, its
independent checker's verdict a :class:`CheckResult`.

These are plain data of the planning layer (a checker in :mod:`skyloc.planning.coverage` returns a
:class:`CheckResult`; a planner's parameters are :class:`Param`); the registry that binds them to a
planner by name is the application layer's (:mod:`skyloc.workflows.registry`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..exceptions import InfeasibleError, ParameterError
from .plan import Guarantee, Plan

__all__ = ["Param", "Design", "CheckResult", "no_check"]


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


@dataclass(frozen=True)
class Design:
    """What a planner would do, computed cheaply without building the plan.

    Parameters
    ----------
    feasible : bool
        Whether the request can be planned with its guarantee.
    guarantee : Guarantee
        Empty when infeasible or when the planner promises nothing.
    path_length_m : float or None
        Predicted length of the path (m); None if unknown or infeasible.
    constraint : str or None
        The failing constraint when infeasible (e.g. ``"Eq. (4.2)"``).
    reason : str or None
        One-line explanation when infeasible.
    suggestions : mapping of str to float
        Parameter values that would work, e.g. ``{"i_w": 14.92}``.
    details : mapping
        Planner-specific numbers (d_min, inter-scan H, scans, ...).
    n_waypoints : int or None
        Predicted number of ranging waypoints (None if unknown), for the work guards.

    Each parameter is also an attribute. See :meth:`PlannerEntry.make_design` for an example.
    """

    feasible: bool
    guarantee: Guarantee = field(default_factory=Guarantee)
    path_length_m: float | None = None
    constraint: str | None = None
    reason: str | None = None
    suggestions: Mapping[str, float] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)
    n_waypoints: int | None = None

    @classmethod
    def infeasible(cls, exc: InfeasibleError) -> Design:
        """The design of a request that raised ``exc`` (its constraint, message and suggestions).

        Parameters
        ----------
        exc : InfeasibleError
            What the planner raised.

        Returns
        -------
        Design
            ``feasible=False``.
        """
        return cls(False, constraint=exc.constraint, reason=str(exc), suggestions=dict(exc.suggestions))


@dataclass(frozen=True)
class CheckResult:
    """Verdict of an independent checker on a plan.

    ``ok`` is True only if every sample satisfies the plan's guarantee; ``failures`` lists what
    failed (points or node indices with the constraint), ``samples`` how many were checked.
    """

    ok: bool
    samples: int
    failures: tuple = ()
    constraint: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``ok``, ``samples``, the number of failures, up to 5 of them, ``details``."""
        return {"ok": self.ok, "samples": self.samples, "failures": len(self.failures),
                "failure_examples": [list(f) if isinstance(f, tuple) else f for f in self.failures[:5]],
                "constraint": self.constraint, **dict(self.details)}


def no_check(plan: Plan, **_: Any) -> CheckResult:
    """The checker of a planner that promises nothing: passes, on no sample."""
    return CheckResult(True, 0, constraint="no guarantee to check")
