"""The secure-plan use case (ch. 5): a bee plan from its registry entry, its checker's verdict, its JSON.

``skyloc secure plan NAME`` / ``skyloc plan NAME`` (the three bees), ``secure attack`` and ``secure
check`` plan, re-check and describe bee plans through the registered entries
(:mod:`skyloc.workflows.catalog`): the same planner functions, the same independent checker
(:mod:`skyloc.secure.verification`), the same ``parse_home`` and summary as every other use of the
registry. A plan failing its checker is refused (:func:`refuse`), never described as a success.
:func:`secure_plan_run`, :func:`secure_attack_run`, :func:`secure_check_run` and :func:`tsp_compare`
are the use cases of the four ``secure`` commands: typed inputs in, a report out, nothing printed.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import CheckFailedError, InputFileError, ParameterError
from ..planning.params import POINTS, PRIOR_PRECISION
from ..scenario import Area, Drone, Radio, Scenario
from .registry import get_planner

if TYPE_CHECKING:
    from ..planning.plan import Plan

__all__ = ["BEES", "bee_scenario", "plan_bee", "verdict", "refuse", "secure_payload", "SecurePlanRequest",
           "SecurePlanReport", "secure_plan_run", "bee_request", "bee_priors", "guard_localizer", "AttackRequest",
           "attack_plan", "secure_attack_run", "secure_check_run", "load_bee_plan", "tsp_compare"]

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


def bee_request(planner: str, area: str | Area, r: float, h: float, model: Any, params: Mapping[str, Any],
                **run: Any) -> SecurePlanRequest:
    """The :class:`SecurePlanRequest` of ``secure plan NAME`` from the command's values.

    Parameters
    ----------
    planner : str
        One of :data:`BEES`.
    area : str or Area
        Area QXxQY.
    r, h : float
        Range and altitude (m).
    model : ThreatModel
        The threat model (its ``eps_s`` is a verification's scenario's).
    params : mapping
        The planner's parameters; a verification's ``nodes_file`` / ``nodes`` become its ``priors``
        (:func:`bee_priors`), and ``seed`` is also the request's.
    **run
        ``error_bound``, ``honest_nodes``, ``battery_m``, ``drones`` (:class:`SecurePlanRequest`).

    Returns
    -------
    SecurePlanRequest

    Raises
    ------
    ParameterError
        Too many priors, or a LocalizerBee lattice too large to build (:func:`guard_localizer`).
    """
    kw = dict(params)
    if "nodes" in kw:  # a verification: the priors from the CSV, or drawn in the area
        kw["priors"] = bee_priors(kw.pop("nodes_file"), kw.pop("nodes"), area, kw["seed"])
        scenario = bee_scenario(area, r, h, model.eps_s)
    else:
        guard_localizer(area, r, h)
        scenario = bee_scenario(area, r, h)
    return SecurePlanRequest(planner, scenario, kw, model, seed=kw["seed"], **run)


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


def bee_priors(nodes_file: Path | None, n: int, area: str | Area, seed: int) -> Any:
    """The priors of a verification: the CSV ``nodes_file``, else ``n`` drawn uniformly in ``area``.

    Raises
    ------
    ParameterError
        ``n < 1``, or a verification plan of ``n`` priors too large to build (:mod:`skyloc.guards`).
    """
    from ..scenario import deploy_uniform, load_deployment_csv

    if nodes_file is not None:
        return load_deployment_csv(nodes_file)
    if n < 1:
        raise ParameterError(f"--nodes must be >= 1. Got {n} instead.")
    from ..guards import check_waypoints, estimate_verifier_bee_waypoints

    check_waypoints(estimate_verifier_bee_waypoints(n), f"A verification plan of {n:,} priors", "use fewer --nodes")
    return deploy_uniform(area if isinstance(area, Area) else Area.parse(area), n, seed)


def guard_localizer(area: str | Area, r: float, h: float) -> None:
    """Refuse a LocalizerBee lattice too large to build, before building it (as the other planners do)."""
    from ..guards import check_waypoints, estimate_localizer_bee_waypoints

    q = area if isinstance(area, Area) else Area.parse(area)
    check_waypoints(estimate_localizer_bee_waypoints(q.qx, q.qy, r, h), "The LocalizerBee plan",
                    "plan a smaller --area or use a longer --range")


def load_bee_plan(plan_file: Path, command: str) -> Any:
    """The bee plan saved in ``plan_file``; :class:`InputFileError` naming ``command`` for any other plan."""
    from ..planning.plan import Plan

    plan = Plan.load(plan_file)
    if plan.algorithm not in BEES:
        raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; {command} needs a bee plan.")
    return plan


#: The defaults of ``secure attack``'s plan: (area, range) of a coverage, of a verification.
_ATTACK_DEFAULTS = {"localizer-bee": ("500x500", 100.0), "verify": ("1000x1000", 150.0)}


@dataclass(frozen=True)
class AttackRequest:
    """What ``skyloc secure attack`` asks for: the plan attacked (a file, or planned here) and the campaign.

    Attributes
    ----------
    model : ThreatModel
        The world the attacks happen in (:func:`skyloc.secure.threat.threat_model`); its ``eps_s``
        is the planned scenario's.
    planner : str
        One of :data:`BEES`, planned when ``plan_file`` is None.
    plan_file : Path, optional
        Attack this saved bee plan instead (re-checked first; a failing plan is refused).
    area : str, optional
        Area QXxQY (None: 500x500 for localizer-bee, 1000x1000 for a verification).
    h : float
        Flight altitude (m).
    r : float, optional
        Range (m) (None: 100 for localizer-bee, 150 for a verification).
    nodes : int
        Random priors of a verification when no ``nodes_file`` is given.
    nodes_file : Path, optional
        CSV priors of a verification.
    eps_p : float
        Prior precision eps_P (m).
    seed : int
        Seed of the plan, the priors and the attacks.
    tsp : str, optional
        TSP backend of the plan.
    attacks : int
        Number of attacks.
    error_bound : float, optional
        Largest certified displacement of an accepted position (None: the model's).
    strategies : sequence of str, optional
        Attack strategies (None: all).
    certify : bool
        Accept on the certified bound (False: the thesis's rules only).
    honest_nodes : int, optional
        Honest nodes for the acceptance (None: min(attacks, 10000)).
    """

    model: Any
    planner: str = "localizer-bee"
    plan_file: Path | None = None
    area: str | None = None
    h: float = 30.0
    r: float | None = None
    nodes: int = 50
    nodes_file: Path | None = None
    eps_p: float = 1.0
    seed: int = 0
    tsp: str | None = None
    attacks: int = 10_000
    error_bound: float | None = None
    strategies: Sequence[str] | None = None
    certify: bool = True
    honest_nodes: int | None = None


def attack_plan(req: AttackRequest) -> Any:
    """The bee plan ``req`` attacks: its ``plan_file`` re-checked (refused when it fails), or planned.

    Parameters
    ----------
    req : AttackRequest

    Returns
    -------
    Plan

    Raises
    ------
    CheckFailedError
        The saved plan fails its independent checker.
    ParameterError
        An unknown planner, or options the planner does not take (``--nodes-file`` for localizer-bee).
    """
    if req.plan_file is not None:
        plan = load_bee_plan(req.plan_file, "secure attack")
        chk = verdict(plan)
        if not chk["ok"]:
            refuse(plan, chk, f"secure attack --plan {req.plan_file}")
        return plan
    PRIOR_PRECISION.check(req.eps_p)  # options a planner does not use are still checked (no typo ignored)
    if req.planner == "localizer-bee":
        if req.nodes_file is not None:
            raise ParameterError("--nodes-file gives the priors of a verification; localizer-bee covers the area "
                                 "and takes none: drop it, or use --planner verifier-bee.")
        area, r = (req.area or _ATTACK_DEFAULTS["localizer-bee"][0], req.r or _ATTACK_DEFAULTS["localizer-bee"][1])
        guard_localizer(area, r, req.h)
        return plan_bee(req.planner, bee_scenario(area, r, req.h), seed=req.seed, tsp=req.tsp)[0]
    if req.planner in BEES:
        area, r = req.area or _ATTACK_DEFAULTS["verify"][0], req.r or _ATTACK_DEFAULTS["verify"][1]
        pri = bee_priors(req.nodes_file, req.nodes, area, req.seed)
        return plan_bee(req.planner, bee_scenario(area, r, req.h, req.model.eps_s), priors=pri, eps_p=req.eps_p,
                        home=None, seed=req.seed, tsp=req.tsp)[0]
    raise ParameterError(f"Unknown planner {req.planner!r}; use {', '.join(BEES)}.")


def secure_attack_run(req: AttackRequest) -> tuple[Any, dict]:
    """Attack a bee plan in a world obeying the threat model (``skyloc secure attack``).

    Parameters
    ----------
    req : AttackRequest

    Returns
    -------
    plan : Plan
        The plan attacked (:func:`attack_plan`).
    result : dict
        :func:`skyloc.secure.attack.simulate_attacks`'s counts (``attacks``, ``rejected``,
        ``accepted_displaced`` -- the security property: 0 -- ``accepted_honest``, ``by_strategy``,
        ``honest``) with ``seconds`` (the campaign's time) and ``path_length_m``.
    """
    from ..secure.attack import simulate_attacks

    plan = attack_plan(req)
    t0 = time.perf_counter()
    res = simulate_attacks(plan, attacks=req.attacks, seed=req.seed, error_bound=req.error_bound,
                           strategies=tuple(req.strategies) if req.strategies else None, certify=req.certify,
                           honest=req.honest_nodes, model=req.model)
    res["seconds"] = time.perf_counter() - t0
    res["path_length_m"] = plan.length
    return plan, res


def secure_check_run(plan_file: Path, model: Any) -> tuple[Any, dict, dict]:
    """Re-check a saved bee plan with its independent checker (``skyloc secure check``).

    Parameters
    ----------
    plan_file : Path
        A bee plan (JSON of ``secure plan --out``).
    model : ThreatModel
        Printed as the ``assumptions``.

    Returns
    -------
    plan : Plan
    check : dict
        :func:`verdict`; the caller refuses a failing plan (:func:`refuse`) after showing why.
    payload : dict
        The JSON of ``secure check``: :func:`secure_payload` without the waypoints, with the failures.
    """
    plan = load_bee_plan(plan_file, "secure check")
    chk = verdict(plan)
    payload = secure_payload(plan, float(plan.params.get("solve_seconds", 0.0)), chk)
    payload.pop("waypoints")
    payload.update({k: chk[k] for k in ("failed_nodes", "reasons", "uncovered") if k in chk})
    payload["assumptions"] = model.assumptions()
    return plan, chk, payload


def tsp_compare(points: int = 100, area: str = "500x500", methods: Sequence[str] | None = None,
                time_limit: float | None = None, seed: int = 0) -> dict:
    """Compare TSP backends on random waypoints (``skyloc secure tsp``): tour length from home, CPU time.

    Parameters
    ----------
    points : int
        Random waypoints in ``area`` (home included).
    area : str
        Area QXxQY.
    methods : sequence of str, optional
        Backends (None: every available one; ``exact`` only up to its size limit).
    time_limit : float, optional
        Seconds per solve (anytime backends).
    seed : int
        Seed of the points and the seeded backends.

    Returns
    -------
    dict
        ``points``, ``area``, ``seed`` and ``results`` (``method``, ``length_m``, ``cpu_s``, ``optimal``).
    """
    from ..planning.tsp import EXACT_MAX_POINTS, available_tsp_methods, solve_tsp
    from ..scenario import deploy_uniform

    points = POINTS.check(points)
    pts = deploy_uniform(Area.parse(area), points, seed)
    chosen = methods or [m for m in available_tsp_methods() if m != "exact" or points <= EXACT_MAX_POINTS]
    rows = []
    for m in chosen:
        t = solve_tsp(pts, method=m, seed=seed, time_limit=time_limit)
        rows.append({"method": m, "length_m": t.length, "cpu_s": t.seconds, "optimal": t.optimal})
    return {"points": points, "area": area, "seed": seed, "results": rows}
