"""``skyloc secure ...`` (and ``skyloc plan localizer-bee|verifier-bee|precise-verifier-bee``): ch. 5.

* ``secure plan localizer-bee|verifier-bee|precise-verifier-bee``: plan a secure path; the JSON
  holds ``waypoints``, ``path_length_m``, ``solve_seconds``, ``tsp`` and ``constraints_ok`` from
  the independent checker of :mod:`skyloc.secure.verification`.
* ``secure attack``: attack campaign against a plan; counts ``attacks``, ``rejected``,
  ``accepted_displaced`` (the security property: 0) and ``accepted_honest``.
* ``secure tsp``: compare the TSP backends on random waypoints.
* ``secure check plan.json``: re-run the independent checker on a saved bee plan.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer

from ..exceptions import InputFileError, ParameterError
from .common import (
    AltitudeOpt,
    AreaOpt,
    EpsSOpt,
    JsonOpt,
    NodesFileOpt,
    OutOpt,
    PlotOpt,
    RangeOpt,
    SeedOpt,
)
from .output import emit_json, print_table

TspOpt = Annotated[str, typer.Option("--tsp", help="TSP backend: two-opt, ortools, lkh (needs elkai), christofides, exact.")]
PriorOpt = Annotated[float, typer.Option("--prior-precision", help="Prior position precision eps_P = r_tol (m).")]
NNodesOpt = Annotated[int, typer.Option("--nodes", "-n", help="Random prior positions when no --nodes-file is given.")]
HomeOpt = Annotated[str, typer.Option("--home", help="Home waypoint X,Y in metres.")]


def _parse_home(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"--home {text!r} is not of the form X,Y in metres, e.g. 0,0.") from None
    return x, y


def _priors(nodes_file: Path | None, n: int, area: str, seed: int):
    from ..scenario import Area, deploy_uniform, load_deployment_csv

    if nodes_file is not None:
        return load_deployment_csv(nodes_file)
    if n < 1:
        raise ParameterError(f"The 'nodes' parameter of secure plan must be >= 1. Got {n} instead.")
    return deploy_uniform(Area.parse(area), n, seed)


def plan_payload(plan, seconds: float) -> dict:
    """The JSON of a secure plan, with the independent checker's verdict."""
    from ..secure.verification import check_localizer_coverage, check_verification_path

    g, prm = plan.guarantee, plan.params
    r, h = prm["r"], plan.altitude
    if plan.algorithm == "localizer-bee":
        chk = check_localizer_coverage(plan.waypoints, prm["area"][0], prm["area"][1], r, h, samples=41)
        extra = {"t_x": prm["t_x"], "t_y": prm["t_y"], "l_max": g["l_max"]}
        failures = len(chk["uncovered"])
    else:
        chk = check_verification_path(plan.waypoints, prm["priors"], r, h, g["r_tol"], g.get("d_min", 0.0),
                                      math.radians(g.get("beta_min_deg", 0.0)))
        extra = {"nodes": len(prm["priors"]), "r_tol": g["r_tol"], "d_max": g["d_max"]}
        if "d_min" in g:
            extra.update({"d_min": g["d_min"], "beta_min_deg": g["beta_min_deg"], "eps_L": g["eps_L"]})
        failures = len(chk["failures"])
    return {"algorithm": plan.algorithm, "path_length_m": plan.length, "n_waypoints": plan.n_waypoints,
            "solve_seconds": seconds, "tsp": prm["tsp"], "constraints_ok": bool(chk["ok"]),
            "constraint_failures": failures, **extra, "waypoints": plan.waypoints.tolist(),
            "home": prm["home"]}


def _emit_plan(plan, seconds, json_, out, plot):
    payload = plan_payload(plan, seconds)
    if out is not None:
        plan.save(out)
    if plot is not None:
        import matplotlib.pyplot as plt

        from ..experiments.ch5 import plot_secure_plan

        fig = plot_secure_plan(plan)
        fig.savefig(plot, dpi=130, bbox_inches="tight")
        plt.close(fig)
    if json_:
        emit_json(payload)
        return
    rows = [(k, v) for k, v in payload.items() if k not in ("waypoints",)]
    print_table(f"{plan.algorithm} plan", ["quantity", "value"], rows)


def cmd_localizer_bee(
    area: AreaOpt = "500x500", altitude: AltitudeOpt = 30.0, range_: RangeOpt = 100.0,
    tsp: TspOpt = "two-opt", seed: SeedOpt = 0, json_: JsonOpt = False, out: OutOpt = None,
    plot: PlotOpt = None,
) -> None:
    """LocalizerBee (Sec. 5.5): verifiable triangles covering Q, home in the south-west corner."""
    from ..planning.bees import plan_localizer_bee
    from ..scenario import Area

    t0 = time.perf_counter()
    plan = plan_localizer_bee(Area.parse(area), range_, altitude, tsp=tsp, seed=seed)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot)


def cmd_verifier_bee(
    nodes_file: NodesFileOpt = None, nodes: NNodesOpt = 50, area: AreaOpt = "1000x1000",
    prior_precision: PriorOpt = 1.0, altitude: AltitudeOpt = 30.0, range_: RangeOpt = 150.0,
    home: HomeOpt = "0,0", tsp: TspOpt = "two-opt", seed: SeedOpt = 0, json_: JsonOpt = False,
    out: OutOpt = None, plot: PlotOpt = None,
) -> None:
    """VerifierBee (Sec. 5.6): shortest path verifying priors known within eps_P; no precision guarantee, so many honest nodes are rejected (prefer precise-verifier-bee in the field)."""
    from ..planning.bees import plan_verifier_bee

    pri = _priors(nodes_file, nodes, area, seed)
    t0 = time.perf_counter()
    plan = plan_verifier_bee(pri, range_, altitude, prior_precision, home=_parse_home(home), tsp=tsp, seed=seed)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot)


def cmd_precise_verifier_bee(
    nodes_file: NodesFileOpt = None, nodes: NNodesOpt = 50, area: AreaOpt = "1000x1000",
    prior_precision: PriorOpt = 1.0, altitude: AltitudeOpt = 30.0, range_: RangeOpt = 150.0,
    eps_s: EpsSOpt = 0.10,
    precision_factor: Annotated[float, typer.Option("--precision-factor", help="eps_L = factor x eps_s (thesis: 5).")] = 5.0,
    beta_min: Annotated[float | None, typer.Option("--beta-min", help="beta_min in degrees (d_min follows from Eq. 3.9).")] = None,
    home: HomeOpt = "0,0", tsp: TspOpt = "two-opt", seed: SeedOpt = 0, json_: JsonOpt = False,
    out: OutOpt = None, plot: PlotOpt = None,
) -> None:
    """PreciseVerifierBee (Sec. 5.7): VerifierBee plus d_min and beta_min, so E_L <= eps_L."""
    from ..planning.bees import plan_precise_verifier_bee

    if precision_factor <= 0:
        raise ParameterError(f"The 'precision_factor' parameter of precise-verifier-bee must be > 0. Got {precision_factor} instead.")
    pri = _priors(nodes_file, nodes, area, seed)
    t0 = time.perf_counter()
    plan = plan_precise_verifier_bee(pri, range_, altitude, prior_precision, eps_s=eps_s,
                                     eps_l=precision_factor * eps_s,
                                     beta_min=None if beta_min is None else math.radians(beta_min),
                                     home=_parse_home(home), tsp=tsp, seed=seed)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot)


def cmd_attack(
    planner: Annotated[str, typer.Option("--planner", help="localizer-bee, verifier-bee or precise-verifier-bee.")] = "localizer-bee",
    plan_file: Annotated[Path | None, typer.Option("--plan", help="Attack this plan (JSON from secure plan --out) instead of planning one.")] = None,
    area: Annotated[str | None, typer.Option("--area", help="Area QXxQY (default 500x500 for localizer-bee, 1000x1000 otherwise).")] = None,
    altitude: AltitudeOpt = 30.0,
    range_: Annotated[float | None, typer.Option("--range", "-r", help="Range r (default 100 for localizer-bee, 150 otherwise).")] = None,
    nodes: NNodesOpt = 50, nodes_file: NodesFileOpt = None, prior_precision: PriorOpt = 1.0,
    eps_s: EpsSOpt = 0.10,
    attacks: Annotated[int, typer.Option("--attacks", help="Number of attacks.")] = 10_000,
    error_bound: Annotated[float, typer.Option("--error-bound", help="Displacement (m) tolerated on an accepted position.")] = 1.0,
    strategy: Annotated[list[str] | None, typer.Option("--strategy", help="Attack strategy (repeat); default all.")] = None,
    thesis_rule: Annotated[bool, typer.Option("--thesis-rule", help="Accept on the thesis's rules only (no certified bound).")] = False,
    seed: SeedOpt = 0, json_: JsonOpt = False,
) -> None:
    """Attack a secure plan: count rejected, accepted-displaced (must be 0) and accepted-honest positions."""
    from ..planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
    from ..planning.plan import Plan
    from ..scenario import Area
    from ..secure.attack import simulate_attacks

    if attacks < 1:
        raise ParameterError(f"The 'attacks' parameter of secure attack must be >= 1. Got {attacks} instead.")
    if plan_file is not None:
        plan = Plan.load(plan_file)
        if plan.algorithm not in ("localizer-bee", "verifier-bee", "precise-verifier-bee"):
            raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; secure attack needs a bee plan.")
    elif planner == "localizer-bee":
        plan = plan_localizer_bee(Area.parse(area or "500x500"), range_ or 100.0, altitude, seed=seed)
    elif planner in ("verifier-bee", "precise-verifier-bee"):
        pri = _priors(nodes_file, nodes, area or "1000x1000", seed)
        if planner == "verifier-bee":
            plan = plan_verifier_bee(pri, range_ or 150.0, altitude, prior_precision, seed=seed)
        else:
            plan = plan_precise_verifier_bee(pri, range_ or 150.0, altitude, prior_precision, eps_s=eps_s, seed=seed)
    else:
        raise ParameterError(f"Unknown planner {planner!r}; use localizer-bee, verifier-bee or precise-verifier-bee.")
    t0 = time.perf_counter()
    res = simulate_attacks(plan, attacks=attacks, seed=seed, eps_s=eps_s, error_bound=error_bound,
                           strategies=tuple(strategy) if strategy else None, certify=not thesis_rule)
    res["seconds"] = time.perf_counter() - t0
    res["path_length_m"] = plan.length
    if json_:
        emit_json(res)
        return
    rows = [(k, v) for k, v in res.items() if not isinstance(v, (dict, list))]
    print_table(f"attacks on {plan.algorithm}", ["quantity", "value"], rows)
    print_table("by strategy", ["strategy", "attacks", "rejected", "accepted_displaced", "accepted_honest"],
                [(k, v["attacks"], v["rejected"], v["accepted_displaced"], v["accepted_honest"])
                 for k, v in res["by_strategy"].items()])


def cmd_tsp(
    points: Annotated[int, typer.Option("--points", help="Random waypoints (home included).")] = 100,
    area: AreaOpt = "500x500",
    method: Annotated[list[str] | None, typer.Option("--method", help="Backend (repeat); default all available.")] = None,
    time_limit: Annotated[float | None, typer.Option("--time-limit", help="Seconds per solve (anytime backends).")] = None,
    seed: SeedOpt = 0, json_: JsonOpt = False,
) -> None:
    """Compare TSP backends on random waypoints: closed tour length from home and CPU time."""
    from ..planning.tsp import EXACT_MAX_POINTS, available_tsp_methods, solve_tsp
    from ..scenario import Area, deploy_uniform

    if points < 1:
        raise ParameterError(f"The 'points' parameter of secure tsp must be >= 1. Got {points} instead.")
    pts = deploy_uniform(Area.parse(area), points, seed)
    methods = method or [m for m in available_tsp_methods() if m != "exact" or points <= EXACT_MAX_POINTS]
    rows = []
    for m in methods:
        t = solve_tsp(pts, method=m, seed=seed, time_limit=time_limit)
        rows.append({"method": m, "length_m": t.length, "cpu_s": t.seconds, "optimal": t.optimal})
    if json_:
        emit_json({"points": points, "area": area, "seed": seed, "results": rows})
        return
    print_table(f"TSP on {points} random points of {area}", ["method", "length_m", "cpu_s", "optimal"],
                [tuple(r.values()) for r in rows])


def cmd_check(
    plan_file: Annotated[Path, typer.Argument(help="A bee plan (JSON from secure plan --out).")],
    json_: JsonOpt = False,
) -> None:
    """Re-check a saved bee plan with the independent checker (coverage or per-node triangles)."""
    from ..planning.plan import Plan

    plan = Plan.load(plan_file)
    if plan.algorithm not in ("localizer-bee", "verifier-bee", "precise-verifier-bee"):
        raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; secure check needs a bee plan.")
    payload = plan_payload(plan, float(plan.params.get("solve_seconds", 0.0)))
    payload.pop("waypoints")
    if json_:
        emit_json(payload)
        return
    print_table(f"check of {plan_file}", ["quantity", "value"], list(payload.items()))


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """``skyloc secure plan|attack|tsp`` and the bees in the shared ``skyloc plan`` group."""
    secure = typer.Typer(help="Secure localization and verification (ch. 5).", no_args_is_help=True)
    plan = typer.Typer(help="Plan a secure localization or verification path.", no_args_is_help=True)
    for grp in (plan, groups["plan"]):
        grp.command("localizer-bee")(cmd_localizer_bee)
        grp.command("verifier-bee")(cmd_verifier_bee)
        grp.command("precise-verifier-bee")(cmd_precise_verifier_bee)
    secure.add_typer(plan, name="plan")
    secure.command("attack")(cmd_attack)
    secure.command("tsp")(cmd_tsp)
    secure.command("check")(cmd_check)
    app.add_typer(secure, name="secure")
