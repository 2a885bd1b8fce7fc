"""The planning layer's data of the planner contract: :class:`Param`, :class:`Design`, :class:`CheckResult`.

A planner's parameters are declarative :class:`Param` s, its cheap design a :class:`Design`, its
independent checker's verdict a :class:`CheckResult`.

These are plain data of the planning layer (a checker in :mod:`skyloc.planning.coverage` returns a
:class:`CheckResult`; a planner's parameters are :class:`Param`); the registry that binds them to a
planner by name is the application layer's (:mod:`skyloc.workflows.registry`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

# Param is declared in the lowest layer so that every layer reads the declarations (re-exported here)
from .._validate import Param
from ..exceptions import InfeasibleError
from .plan import Guarantee, Plan

__all__ = ["Param", "Design", "CheckResult", "no_check"]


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
