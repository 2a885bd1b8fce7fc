"""The secure-plan use case (ch. 5): a bee plan from its registry entry, its checker's verdict, its JSON.

``skyloc secure plan NAME`` / ``skyloc plan NAME`` (the three bees), ``secure attack`` and ``secure
check`` plan, re-check and describe bee plans through the registered entries
(:mod:`skyloc.workflows.catalog`): the same planner functions, the same independent checker
(:mod:`skyloc.secure.verification`), the same ``parse_home`` and summary as every other use of the
registry. A plan failing its checker is refused (:func:`refuse`), never described as a success.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..exceptions import CheckFailedError, ParameterError
from ..scenario import Area, Drone, Radio, Scenario
from .registry import get_planner

if TYPE_CHECKING:
    from ..planning.plan import Plan

__all__ = ["BEES", "bee_scenario", "plan_bee", "verdict", "refuse", "secure_payload", "SecurePlanRequest",
           "SecurePlanReport", "secure_plan_run"]

BEES = ("localizer-bee", "verifier-bee", "precise-verifier-bee")


def bee_scenario(area: str | Area, r: float, h: float, eps_s: float = 0.10) -> Scenario:
    """The scenario of a bee plan: the area (priors are drawn in it), the range, the altitude, eps_s."""
    return Scenario(area if isinstance(area, Area) else Area.parse(area), Radio(r=r, eps_s=eps_s), Drone(h=h))


def plan_bee(name: str, scenario: Scenario, **params: Any) -> tuple[Any, float]:
    """Plan with the registered bee ``name``: (plan, seconds the planner took).

    Parameters
    ----------
    name : str
        One of :data:`BEES`.
    scenario : Scenario
        See :func:`bee_scenario`.
    **params
        The entry's parameters (``priors``, ``eps_p``, ``home``, ``tsp``, ``seed``, ...), CLI units.

    Returns
    -------
    (Plan, float)
    """
    if name not in BEES:
        raise ParameterError(f"Unknown planner {name!r}; use {', '.join(BEES)}.")
    entry = get_planner(name)
    t0 = time.perf_counter()
    plan = entry.make_plan(scenario, **params)
    return plan, time.perf_counter() - t0


def verdict(plan: Plan) -> dict:
    """The registered checker's verdict on a bee plan, in the JSON form of ``secure check``.

    ``ok``, ``failures`` (count) and ``uncovered`` sample points (LocalizerBee), or ``failed_nodes``
    and ``reasons`` (verification plans).
    """
    chk = get_planner(plan.algorithm).check(plan)
    if "priors" not in plan.params:
        return {"ok": bool(chk.ok), "failures": len(chk.failures), "uncovered": [list(p) for p in chk.failures[:10]]}
    return {"ok": bool(chk.ok), "failures": len(chk.failures), "failed_nodes": list(chk.failures),
            "reasons": list(chk.details.get("reasons", []))}


def refuse(plan: Plan, chk: dict, what: str) -> None:
    """Raise the one-line error of a plan that failed its checker (never shown as a success)."""
    if "uncovered" in chk:
        detail = f"{chk['failures']} sample points of Q outside every verifiable triangle, e.g. {chk['uncovered'][:1]}"
    else:
        nodes = chk["failed_nodes"]
        listed = ", ".join(map(str, nodes[:10])) + (" ..." if len(nodes) > 10 else "")
        detail = f"nodes {listed}: {'; '.join(chk['reasons'])}"
    raise CheckFailedError(f"{what}: the {plan.algorithm} plan fails its independent check ({detail}); "
                           "lower --prior-precision or --beta-min, or use a longer --range.")


#: Keys of the entry's summary that lead the secure JSON (then the verdict, the rest, the waypoints, home).
_HEAD = ("algorithm", "path_length_m", "n_waypoints", "solve_seconds", "tsp")


def secure_payload(plan: Plan, seconds: float, chk: dict | None = None) -> dict:
    """The JSON of a secure plan: the entry's summary, the solve time, the checker's verdict, the waypoints.

    Parameters
    ----------
    plan : Plan
        A bee plan.
    seconds : float
        How long planning took (``solve_seconds``).
    chk : dict, optional
        :func:`verdict` of the plan (computed when None).

    Returns
    -------
    dict
    """
    chk = verdict(plan) if chk is None else chk
    summary = get_planner(plan.algorithm).summary
    assert summary is not None  # every bee planner registers its JSON summary
    s = summary(plan)
    out = {k: s[k] for k in _HEAD}
    out["solve_seconds"] = seconds
    out.update({"constraints_ok": chk["ok"], "constraint_failures": chk["failures"]})
    out.update({k: v for k, v in s.items() if k not in _HEAD and k != "home"})
    out["waypoints"] = plan.waypoints.tolist()
    out["home"] = plan.params["home"]
    return out


@dataclass(frozen=True)
class SecurePlanRequest:
    """What ``skyloc secure plan NAME`` / ``skyloc plan NAME`` (a bee) asks for.

    Attributes
    ----------
    planner : str
        One of :data:`BEES`.
    scenario : Scenario
        :func:`bee_scenario` (area, range, altitude, the threat model's eps_s).
    params : mapping
        The entry's parameters (``priors``, ``eps_p``, ``home``, ``tsp``, ``seed``, ...), CLI units.
    model : ThreatModel
        The world the plan must hold in (:func:`skyloc.secure.threat.threat_model`).
    error_bound : float, optional
        Largest certified displacement of an accepted position (None: the model's).
    honest_nodes : int
        Honest nodes simulated for the acceptance (0: skip).
    seed : int
        Seed of the sorties' routing and of the honest nodes.
    battery_m : float, optional
        Distance one charge flies: the waypoints are routed into sorties that each fit.
    drones : int
        Drones flying the sorties at once.
    """

    planner: str
    scenario: Scenario
    params: Mapping[str, Any] = field(default_factory=dict)
    model: Any = None
    error_bound: float | None = None
    honest_nodes: int = 2000
    seed: int = 0
    battery_m: float | None = None
    drones: int = 1


@dataclass
class SecurePlanReport:
    """A bee plan that passed its independent checker, and its JSON (``payload``).

    ``check`` is :func:`verdict`'s dict, ``seconds`` the planner's time, ``sorties`` the split (None
    without ``battery_m`` / several drones).
    """

    plan: Any
    seconds: float
    check: dict
    payload: dict
    sorties: Any = None


def secure_plan_run(req: SecurePlanRequest) -> SecurePlanReport:
    """Plan a bee, re-check it, split it into sorties, simulate the honest acceptance: the JSON of the plan.

    Parameters
    ----------
    req : SecurePlanRequest

    Returns
    -------
    SecurePlanReport

    Raises
    ------
    CheckFailedError
        The plan fails its independent checker (:func:`refuse`): never reported as a success.
    """
    from ..secure.attack import honest_acceptance

    plan, seconds = plan_bee(req.planner, req.scenario, **req.params)
    chk = verdict(plan)
    if not chk["ok"]:
        refuse(plan, chk, "secure plan")
    payload = secure_payload(plan, seconds, chk)
    sorties = None
    if req.battery_m is not None or req.drones > 1:  # a capacitated routing of the waypoints (planning/sorties.py)
        from .sorties import split_sorties

        sorties = split_sorties(plan, Drone(h=plan.altitude), battery_m=req.battery_m, drones=req.drones,
                                seed=req.seed)
        payload["sorties"] = sorties.to_dict()
    if req.honest_nodes > 0:
        payload["honest"] = honest_acceptance(plan, req.honest_nodes, req.seed, req.error_bound, model=req.model)
    payload["assumptions"] = req.model.assumptions()
    return SecurePlanReport(plan, seconds, chk, payload, sorties)
