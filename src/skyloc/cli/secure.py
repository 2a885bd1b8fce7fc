"""``skyloc secure ...`` (and ``skyloc plan localizer-bee|verifier-bee|precise-verifier-bee``): ch. 5.

* ``secure plan localizer-bee|verifier-bee|precise-verifier-bee``: plan a secure path; the JSON
  holds ``waypoints``, ``path_length_m``, ``solve_seconds``, ``tsp``, ``constraints_ok`` from the
  independent checker of :mod:`skyloc.secure.verification`, the ``assumptions`` (threat model) and
  the ``honest`` acceptance the plan gets under them. A plan failing its checker is never written
  or printed as a success: exit 2 naming the nodes and the constraint.
* ``secure attack``: attack campaign against a plan; counts ``attacks``, ``rejected``,
  ``accepted_displaced`` (the security property: 0) and ``accepted_honest``, with the honest
  acceptance beside them.
* ``secure tsp``: compare the TSP backends on random waypoints.
* ``secure check plan.json``: re-run the independent checker on a saved bee plan; exit 2 when it fails.

Every command but ``tsp`` takes the threat model (``--threat-model field|thesis`` and the flags that
override its parameters) and prints it in its help and as ``assumptions`` in its ``--json``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer

from ..exceptions import CheckFailedError, InputFileError, ParameterError
from ..secure.threat import threat_model
from .common import (
    AltitudeOpt,
    AreaOpt,
    JsonOpt,
    NodesFileOpt,
    OutOpt,
    PlotOpt,
    RangeOpt,
    SeedOpt,
)
from .output import emit_json, print_sorties, print_table

BEES = ("localizer-bee", "verifier-bee", "precise-verifier-bee")

TspOpt = Annotated[str | None, typer.Option(
    "--tsp", help="TSP backend: two-opt (default: seeded, reproducible), fast-tsp (the fastest, not seeded), ortools, "
                  "lkh (needs elkai), christofides, exact.")]
PriorOpt = Annotated[float, typer.Option("--prior-precision", help="Prior position precision eps_P = r_tol (m).")]


def _check_unused(planner: str, nodes_file, prior_precision: float) -> None:
    """Options a planner does not use are still checked (a typo is never silently ignored)."""
    from ..planning.params import PRIOR_PRECISION

    PRIOR_PRECISION.check(prior_precision)
    if planner == "localizer-bee" and nodes_file is not None:
        raise ParameterError("--nodes-file gives the priors of a verification; localizer-bee covers the area and "
                             "takes none: drop it, or use --planner verifier-bee.")
NNodesOpt = Annotated[int, typer.Option("--nodes", "-n", help="Random prior positions when no --nodes-file is given.")]
HomeOpt = Annotated[str, typer.Option("--home", help="Home waypoint X,Y in metres.")]

# --- the threat model (skyloc.secure.threat) -----------------------------------------------
ThreatOpt = Annotated[str, typer.Option(
    "--threat-model", "--preset",
    help="Threat model preset: 'field' (default; antennas up to 2 m, drone errors 1 m, PHY gain 0.3 m) or "
         "'thesis' (ground nodes, exact drone, ideal distance bounding: the reproduction). Flags below override it.")]
EpsSOpt = Annotated[float | None, typer.Option("--eps-s", max=100.0, help="Instrumental slant precision eps_s (m); preset: 0.1.")]
NodeHeightOpt = Annotated[float | None, typer.Option(
    "--node-height-max", "--z-max", max=1e3, help="Highest antenna of a node above the ground z_max (m); field 2, thesis 0.")]
GammaDOpt = Annotated[float | None, typer.Option(
    "--gamma-d", max=1e3, help="Drone horizontal (GPS) precision gamma_d (m); field 1, thesis 0.")]
GammaHOpt = Annotated[float | None, typer.Option(
    "--gamma-h", max=1e3, help="Drone altitude precision gamma_h (m); field 1, thesis 0.")]
ReductionOpt = Annotated[float | None, typer.Option(
    "--distance-reduction", "--delta-r", max=1e3,
    help="PHY-level distance reduction budget delta_r (m): how much an attack on the radio can shorten a "
         "distance-bounding measurement; field 0.3 (one 2 ns pulse), thesis 0. Set it from your radio's "
         "security analysis.")]
ErrorBoundOpt = Annotated[float | None, typer.Option(
    "--error-bound", min=0.0, max=1e4,
    help="Largest certified displacement (m) of an accepted position; default 5 (field) or 1 (thesis).")]

THREAT_HELP = (" The adversary may delay, relay or drop replies, choose its ranging noise within +-eps_s, shorten "
               "distances by up to --distance-reduction (PHY) and put its antenna anywhere up to "
               "--node-height-max; the drone errs by up to --gamma-d / --gamma-h. It cannot shorten more, share "
               "keys or move during the flight. An accepted position is within --error-bound of the truth "
               "whenever the world stays within these parameters (docs/decisions/ch5.md, 'Threat model').")


def _model(preset: str, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction):
    return threat_model(preset, eps_s=eps_s, node_height_max=node_height_max, gamma_d=gamma_d, gamma_h=gamma_h,
                        distance_reduction=distance_reduction)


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
        raise ParameterError(f"--nodes must be >= 1. Got {n} instead.")
    from ..guards import check_waypoints, estimate_verifier_bee_waypoints

    check_waypoints(estimate_verifier_bee_waypoints(n), f"A verification plan of {n:,} priors", "use fewer --nodes")
    return deploy_uniform(Area.parse(area), n, seed)


def _guard_localizer(area, r: float, h: float) -> None:
    """Refuse a LocalizerBee lattice too large to build, before building it (as the other planners do)."""
    from ..guards import check_waypoints, estimate_localizer_bee_waypoints

    check_waypoints(estimate_localizer_bee_waypoints(area.qx, area.qy, r, h), "The LocalizerBee plan",
                    "plan a smaller --area or use a longer --range")


def check_plan(plan) -> dict:
    """The independent checker's verdict on a bee plan (:mod:`skyloc.secure.verification`).

    Returns ``ok``, ``failures`` (count), ``failed_nodes`` and ``reasons`` (verification plans) or
    ``uncovered`` sample points (LocalizerBee).
    """
    from ..secure.verification import check_localizer_coverage, check_verification_path

    g, prm = plan.guarantee, plan.params
    r, h = prm["r"], plan.altitude
    if plan.algorithm == "localizer-bee":
        chk = check_localizer_coverage(plan.waypoints, prm["area"][0], prm["area"][1], r, h, samples=41)
        return {"ok": bool(chk["ok"]), "failures": len(chk["uncovered"]), "uncovered": chk["uncovered"][:10]}
    chk = check_verification_path(plan.waypoints, prm["priors"], r, h, g["r_tol"], g.get("d_min", 0.0),
                                  math.radians(g.get("beta_min_deg", 0.0)))
    return {"ok": bool(chk["ok"]), "failures": len(chk["failures"]), "failed_nodes": chk["failures"],
            "reasons": sorted(set(chk["reasons"]))}


def _refuse(plan, chk: dict, what: str) -> None:
    """Raise the one-line error of a plan that failed its checker (never shown as a success)."""
    if plan.algorithm == "localizer-bee":
        detail = f"{chk['failures']} sample points of Q outside every verifiable triangle, e.g. {chk['uncovered'][:1]}"
    else:
        nodes = chk["failed_nodes"]
        listed = ", ".join(map(str, nodes[:10])) + (" ..." if len(nodes) > 10 else "")
        detail = f"nodes {listed}: {'; '.join(chk['reasons'])}"
    raise CheckFailedError(f"{what}: the {plan.algorithm} plan fails its independent check ({detail}); "
                           "lower --prior-precision or --beta-min, or use a longer --range.")


def plan_payload(plan, seconds: float, chk: dict | None = None) -> dict:
    """The JSON of a secure plan, with the independent checker's verdict."""
    g, prm = plan.guarantee, plan.params
    chk = check_plan(plan) if chk is None else chk
    if plan.algorithm == "localizer-bee":
        extra = {"t_x": prm["t_x"], "t_y": prm["t_y"], "l_max": g["l_max"]}
    else:
        extra = {"nodes": len(prm["priors"]), "r_tol": g["r_tol"], "d_max": g["d_max"]}
        if "d_min" in g:
            extra.update({"d_min": g["d_min"], "beta_min_deg": g["beta_min_deg"], "eps_L": g["eps_L"],
                          "eps_L_basis": g.get("basis", "")})
    return {"algorithm": plan.algorithm, "path_length_m": plan.length, "n_waypoints": plan.n_waypoints,
            "solve_seconds": seconds, "tsp": prm["tsp"], "constraints_ok": chk["ok"],
            "constraint_failures": chk["failures"], **extra, "waypoints": plan.waypoints.tolist(),
            "home": prm["home"]}


def _emit_plan(plan, seconds, json_, out, plot, model, error_bound, honest_nodes, seed, battery_m=None, drones=1):
    from ..secure.attack import honest_acceptance

    chk = check_plan(plan)
    if not chk["ok"]:
        _refuse(plan, chk, "secure plan")
    payload = plan_payload(plan, seconds, chk)
    sorties = None
    if battery_m is not None or drones > 1:  # a capacitated routing of the waypoints (planning/sorties.py)
        from ..planning.sorties import split_plan
        from ..scenario import Drone

        sorties = split_plan(plan, Drone(h=plan.altitude), battery_m=battery_m, drones=drones, seed=seed)
        payload["sorties"] = sorties.to_dict()
    if honest_nodes > 0:
        payload["honest"] = honest_acceptance(plan, honest_nodes, seed, error_bound, model=model)
    payload["assumptions"] = model.assumptions()
    if out is not None:
        plan.save(out)
    if plot is not None:
        _save_plot(plan, plot)
    if json_:
        emit_json(payload)
        return
    rows = [(k, v) for k, v in payload.items() if k not in ("waypoints", "assumptions", "honest")]
    if "honest" in payload:
        h = payload["honest"]
        rows.append((f"honest nodes accepted (error bound {h['error_bound_m']:g} m)", f"{100 * h['accepted_rate']:.1f} %"))
    rows.append(("threat model", model.name))
    print_table(f"{plan.algorithm} plan", ["quantity", "value"], rows)
    if sorties is not None:
        print_sorties(payload["sorties"])


def _save_plot(plan, plot: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .._io import atomic_output
    from ..experiments.ch5 import plot_secure_plan

    fig = plot_secure_plan(plan)
    with atomic_output(plot, "wb", None) as fh:
        fig.savefig(fh, dpi=130, bbox_inches="tight", format="png")
    plt.close(fig)


def _check_outputs(out, plot):
    from .._io import check_writable

    if out is not None:
        check_writable(out, "--out")
    if plot is not None:
        check_writable(plot, "--plot", (".png",))


HonestOpt = Annotated[int, typer.Option("--honest-nodes", help="Honest nodes simulated to report the acceptance (0: skip).")]
BatteryOpt = Annotated[float | None, typer.Option(
    "--battery-m", min=1.0, max=1e6,
    help="Distance one charge flies (m): the waypoints are routed into sorties that each fit, from --home.")]
DronesOpt = Annotated[int, typer.Option("--drones", min=1, max=100, help="Drones flying the sorties at once.")]


def cmd_localizer_bee(
    area: AreaOpt = "500x500", altitude: AltitudeOpt = 30.0, range_: RangeOpt = 100.0,
    tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False, out: OutOpt = None,
    plot: PlotOpt = None, threat: ThreatOpt = "field", eps_s: EpsSOpt = None, node_height_max: NodeHeightOpt = None,
    gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None, distance_reduction: ReductionOpt = None,
    error_bound: ErrorBoundOpt = None, honest_nodes: HonestOpt = 2000,
    battery_m: BatteryOpt = None, drones: DronesOpt = 1,
) -> None:
    """LocalizerBee (Sec. 5.5): verifiable triangles covering Q, home in the south-west corner."""
    from ..planning.bees import plan_localizer_bee
    from ..scenario import Area

    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    t0 = time.perf_counter()
    q = Area.parse(area)
    _guard_localizer(q, range_, altitude)
    plan = plan_localizer_bee(q, range_, altitude, tsp=tsp, seed=seed)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot, model, error_bound, honest_nodes, seed,
               battery_m, drones)


def cmd_verifier_bee(
    nodes_file: NodesFileOpt = None, nodes: NNodesOpt = 50, area: AreaOpt = "1000x1000",
    prior_precision: PriorOpt = 1.0, altitude: AltitudeOpt = 30.0, range_: RangeOpt = 150.0,
    home: HomeOpt = "0,0", tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False,
    out: OutOpt = None, plot: PlotOpt = None, threat: ThreatOpt = "field", eps_s: EpsSOpt = None,
    node_height_max: NodeHeightOpt = None, gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None,
    distance_reduction: ReductionOpt = None, error_bound: ErrorBoundOpt = None, honest_nodes: HonestOpt = 2000,
    battery_m: BatteryOpt = None, drones: DronesOpt = 1,
) -> None:
    """VerifierBee (Sec. 5.6): shortest path verifying priors known within eps_P; no precision guarantee, so many honest nodes are rejected (prefer precise-verifier-bee in the field)."""
    from ..planning.bees import plan_verifier_bee

    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    pri = _priors(nodes_file, nodes, area, seed)
    t0 = time.perf_counter()
    plan = plan_verifier_bee(pri, range_, altitude, prior_precision, home=_parse_home(home), tsp=tsp, seed=seed,
                             eps_s=model.eps_s)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot, model, error_bound, honest_nodes, seed,
               battery_m, drones)


def cmd_precise_verifier_bee(
    nodes_file: NodesFileOpt = None, nodes: NNodesOpt = 50, area: AreaOpt = "1000x1000",
    prior_precision: PriorOpt = 1.0, altitude: AltitudeOpt = 30.0, range_: RangeOpt = 150.0,
    precision_factor: Annotated[float, typer.Option("--precision-factor", help="eps_L = factor x eps_s (thesis: 5).")] = 5.0,
    beta_min: Annotated[float | None, typer.Option("--beta-min", help="beta_min in degrees (d_min follows from Eq. 3.9).")] = None,
    home: HomeOpt = "0,0", tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False,
    out: OutOpt = None, plot: PlotOpt = None, threat: ThreatOpt = "field", eps_s: EpsSOpt = None,
    node_height_max: NodeHeightOpt = None, gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None,
    distance_reduction: ReductionOpt = None, error_bound: ErrorBoundOpt = None, honest_nodes: HonestOpt = 2000,
    battery_m: BatteryOpt = None, drones: DronesOpt = 1,
) -> None:
    """PreciseVerifierBee (Sec. 5.7): VerifierBee plus d_min and beta_min, so E_L <= eps_L (Eq. 3.9, with the thesis's instrumental error on ground nodes; the certified bound of the verification covers the threat model)."""
    from ..planning.bees import plan_precise_verifier_bee

    from ..planning.params import PRECISION_FACTOR

    PRECISION_FACTOR.check(precision_factor)
    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    pri = _priors(nodes_file, nodes, area, seed)
    t0 = time.perf_counter()
    plan = plan_precise_verifier_bee(pri, range_, altitude, prior_precision, eps_s=model.eps_s,
                                     eps_l=precision_factor * model.eps_s,
                                     beta_min=None if beta_min is None else math.radians(beta_min),
                                     home=_parse_home(home), tsp=tsp, seed=seed)
    _emit_plan(plan, time.perf_counter() - t0, json_, out, plot, model, error_bound, honest_nodes, seed,
               battery_m, drones)


def _attack_plan(planner, plan_file, area, altitude, range_, nodes, nodes_file, prior_precision, eps_s, seed, tsp):
    from ..planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
    from ..planning.plan import Plan
    from ..scenario import Area

    if plan_file is not None:
        plan = Plan.load(plan_file)
        if plan.algorithm not in BEES:
            raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; secure attack needs a bee plan.")
        chk = check_plan(plan)
        if not chk["ok"]:
            _refuse(plan, chk, f"secure attack --plan {plan_file}")
        return plan
    if planner == "localizer-bee":
        q = Area.parse(area or "500x500")
        _guard_localizer(q, range_ or 100.0, altitude)
        return plan_localizer_bee(q, range_ or 100.0, altitude, seed=seed, tsp=tsp)
    if planner in ("verifier-bee", "precise-verifier-bee"):
        pri = _priors(nodes_file, nodes, area or "1000x1000", seed)
        if planner == "verifier-bee":
            return plan_verifier_bee(pri, range_ or 150.0, altitude, prior_precision, seed=seed, tsp=tsp, eps_s=eps_s)
        return plan_precise_verifier_bee(pri, range_ or 150.0, altitude, prior_precision, eps_s=eps_s, seed=seed,
                                         tsp=tsp)
    raise ParameterError(f"Unknown planner {planner!r}; use {', '.join(BEES)}.")


def cmd_attack(
    planner: Annotated[str, typer.Option("--planner", help="localizer-bee, verifier-bee or precise-verifier-bee.")] = "localizer-bee",
    plan_file: Annotated[Path | None, typer.Option("--plan", help="Attack this plan (JSON from secure plan --out) instead of planning one.")] = None,
    area: Annotated[str | None, typer.Option("--area", help="Area QXxQY (default 500x500 for localizer-bee, 1000x1000 otherwise).")] = None,
    altitude: AltitudeOpt = 30.0,
    range_: Annotated[float | None, typer.Option("--range", "-r", help="Range r (default 100 for localizer-bee, 150 otherwise).")] = None,
    nodes: NNodesOpt = 50, nodes_file: NodesFileOpt = None, prior_precision: PriorOpt = 1.0,
    attacks: Annotated[int, typer.Option("--attacks", help="Number of attacks.")] = 10_000,
    honest: Annotated[int | None, typer.Option("--honest-nodes", help="Honest nodes for the acceptance (default min(attacks, 10000)).")] = None,
    strategy: Annotated[list[str] | None, typer.Option("--strategy", help="Attack strategy (repeat); default all, 'optimizing' the strongest.")] = None,
    thesis_rule: Annotated[bool, typer.Option("--thesis-rule", help="Accept on the thesis's rules only (no certified bound).")] = False,
    threat: ThreatOpt = "field", eps_s: EpsSOpt = None, node_height_max: NodeHeightOpt = None,
    gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None, distance_reduction: ReductionOpt = None,
    error_bound: ErrorBoundOpt = None, tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False,
) -> None:
    """Attack a secure plan in a world obeying the threat model: count rejected, accepted-displaced (must be 0) and accepted-honest positions, with the honest acceptance beside them."""
    from ..secure.attack import simulate_attacks

    if attacks < 1:
        raise ParameterError(f"--attacks must be >= 1. Got {attacks} instead.")
    if plan_file is None:
        _check_unused(planner, nodes_file, prior_precision)
    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    plan = _attack_plan(planner, plan_file, area, altitude, range_, nodes, nodes_file, prior_precision,
                        model.eps_s, seed, tsp)
    t0 = time.perf_counter()
    res = simulate_attacks(plan, attacks=attacks, seed=seed, error_bound=error_bound,
                           strategies=tuple(strategy) if strategy else None, certify=not thesis_rule,
                           honest=honest, model=model)
    res["seconds"] = time.perf_counter() - t0
    res["path_length_m"] = plan.length
    if json_:
        emit_json(res)
        return
    rows = [(k, v) for k, v in res.items() if not isinstance(v, (dict, list))]
    hon = res["honest"]
    rows.append(("honest nodes accepted", f"{100 * hon['accepted_rate']:.1f} % of {hon['nodes']}"))
    q = hon["certified_bound_quantiles_m"]
    if q:
        rows.append(("honest certified bound q10 / q50 / q90 (m)", f"{q['q10']:.2f} / {q['q50']:.2f} / {q['q90']:.2f}"))
    rows.append(("threat model", model.name))
    print_table(f"attacks on {plan.algorithm}", ["quantity", "value"], rows)
    print_table("by strategy", ["strategy", "attacks", "rejected", "accepted_displaced", "accepted_honest"],
                [(k, v["attacks"], v["rejected"], v["accepted_displaced"], v["accepted_honest"])
                 for k, v in res["by_strategy"].items()])


def cmd_tsp(
    points: Annotated[int, typer.Option("--points", help="Random waypoints (home included).")] = 100,
    area: AreaOpt = "500x500",
    method: Annotated[list[str] | None, typer.Option("--method", help="Backend (repeat); default all available.")] = None,
    time_limit: Annotated[float | None, typer.Option(
        "--time-limit", min=1e-3, max=3600.0, help="Seconds per solve (anytime backends).")] = None,
    seed: SeedOpt = 0, json_: JsonOpt = False,
) -> None:
    """Compare TSP backends on random waypoints: closed tour length from home and CPU time."""
    from ..planning.tsp import EXACT_MAX_POINTS, available_tsp_methods, solve_tsp
    from ..scenario import Area, deploy_uniform

    if points < 1:
        raise ParameterError(f"--points must be >= 1. Got {points} instead.")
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
    json_: JsonOpt = False, threat: ThreatOpt = "field", eps_s: EpsSOpt = None,
    node_height_max: NodeHeightOpt = None, gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None,
    distance_reduction: ReductionOpt = None,
) -> None:
    """Re-check a saved bee plan with the independent checker (coverage or per-node triangles); exit 2 when it fails."""
    from ..planning.plan import Plan

    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    plan = Plan.load(plan_file)
    if plan.algorithm not in BEES:
        raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; secure check needs a bee plan.")
    chk = check_plan(plan)
    payload = plan_payload(plan, float(plan.params.get("solve_seconds", 0.0)), chk)
    payload.pop("waypoints")
    payload.update({k: chk[k] for k in ("failed_nodes", "reasons", "uncovered") if k in chk})
    payload["assumptions"] = model.assumptions()
    if json_:
        emit_json(payload)
    else:
        print_table(f"check of {plan_file}", ["quantity", "value"],
                    [(k, v) for k, v in payload.items() if k != "assumptions"])
    if not chk["ok"]:
        _refuse(plan, chk, f"secure check {plan_file}")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """``skyloc secure plan|attack|tsp|check`` and the bees in the shared ``skyloc plan`` group."""
    secure = typer.Typer(help="Secure localization and verification (ch. 5)." + THREAT_HELP, no_args_is_help=True)
    plan = typer.Typer(help="Plan a secure localization or verification path.", no_args_is_help=True)

    def helped(fn):
        return (fn.__doc__ or "").strip() + THREAT_HELP

    for grp in (plan, groups["plan"]):
        grp.command("localizer-bee", help=helped(cmd_localizer_bee))(cmd_localizer_bee)
        grp.command("verifier-bee", help=helped(cmd_verifier_bee))(cmd_verifier_bee)
        grp.command("precise-verifier-bee", help=helped(cmd_precise_verifier_bee))(cmd_precise_verifier_bee)
    secure.add_typer(plan, name="plan")
    secure.command("attack", help=helped(cmd_attack))(cmd_attack)
    secure.command("tsp")(cmd_tsp)
    secure.command("check", help=helped(cmd_check))(cmd_check)
    app.add_typer(secure, name="secure")


__all__ = ["BEES", "check_plan", "plan_payload", "register"]
