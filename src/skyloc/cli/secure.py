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

import time
from pathlib import Path
from typing import Annotated, Literal

import typer

from ..exceptions import InputFileError, ParameterError
from ..planning.params import (
    AREA,
    BATTERY_M,
    BETA_MIN_DEG,
    DRONES,
    EPS_S,
    GAMMA_D,
    GAMMA_H,
    HOME,
    NODES,
    PRECISION_FACTOR,
    PRIOR_PRECISION,
    RANGE,
    TSP,
)
from ..secure.threat import threat_model
from ..workflows.secure import BEES, bee_scenario, plan_bee, refuse, secure_payload, verdict
from .choices import attack_strategies, completer, tsp_backends
from .common import (
    AltitudeOpt,
    AreaOpt,
    JsonOpt,
    NodesFileOpt,
    OutOpt,
    PlotOpt,
    RangeOpt,
    SeedOpt,
    option,
)
from .output import emit_json, print_sorties, print_table

TspOpt = option(TSP, complete=tsp_backends, help="TSP backend: two-opt (default: seeded, reproducible), fast-tsp (the fastest, not seeded), "
                          "ortools, lkh (needs elkai), christofides, exact.")
PriorOpt = option(PRIOR_PRECISION)


def _check_unused(planner: str, nodes_file, prior_precision: float) -> None:
    """Options a planner does not use are still checked (a typo is never silently ignored)."""
    PRIOR_PRECISION.check(prior_precision)
    if planner == "localizer-bee" and nodes_file is not None:
        raise ParameterError("--nodes-file gives the priors of a verification; localizer-bee covers the area and "
                             "takes none: drop it, or use --planner verifier-bee.")
NNodesOpt = option(NODES, help="Random prior positions when no --nodes-file is given.")
HomeOpt = option(HOME)

# --- the threat model (skyloc.secure.threat) -----------------------------------------------
ThreatOpt = Annotated[Literal["field", "thesis"], typer.Option(  # secure.threat.PRESETS
    "--threat-model", "--preset",
    help="Threat model preset: 'field' (default; antennas up to 2 m, drone errors 1 m, PHY gain 0.3 m) or "
         "'thesis' (ground nodes, exact drone, ideal distance bounding: the reproduction). Flags below override it.")]
EpsSOpt = option(EPS_S, help="Instrumental slant precision eps_s (m); preset: 0.1.", optional=True)
NodeHeightOpt = Annotated[float | None, typer.Option(
    "--node-height-max", "--z-max", max=1e3, help="Highest antenna of a node above the ground z_max (m); field 2, thesis 0.")]
GammaDOpt = option(GAMMA_D, help="Drone horizontal (GPS) precision gamma_d (m); field 1, thesis 0.", optional=True)
GammaHOpt = option(GAMMA_H, help="Drone altitude precision gamma_h (m); field 1, thesis 0.", optional=True)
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
    from ..scenario import Area

    q = Area.parse(area)
    check_waypoints(estimate_localizer_bee_waypoints(q.qx, q.qy, r, h), "The LocalizerBee plan",
                    "plan a smaller --area or use a longer --range")


def check_plan(plan) -> dict:
    """The registered checker's verdict on a bee plan (:func:`skyloc.workflows.secure.verdict`)."""
    return verdict(plan)


def plan_payload(plan, seconds: float, chk: dict | None = None) -> dict:
    """The JSON of a secure plan (:func:`skyloc.workflows.secure.secure_payload`)."""
    return secure_payload(plan, seconds, chk)


def _emit_plan(plan, seconds, json_, out, plot, model, error_bound, honest_nodes, seed, battery_m=None, drones=1):
    from ..secure.attack import honest_acceptance

    chk = check_plan(plan)
    if not chk["ok"]:
        refuse(plan, chk, "secure plan")
    payload = plan_payload(plan, seconds, chk)
    sorties = None
    if battery_m is not None or drones > 1:  # a capacitated routing of the waypoints (planning/sorties.py)
        from ..scenario import Drone
        from ..workflows.sorties import split_sorties

        sorties = split_sorties(plan, Drone(h=plan.altitude), battery_m=battery_m, drones=drones, seed=seed)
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
        if "verified_within_m" in h:  # what a verified prior promises (docs/decisions/ch5.md, Sec. 2)
            rows.append(("verified_within_m (eps_P + slack + error bound)", f"{h['verified_within_m']:g}"))
    rows.append(("threat model", model.name))
    rows.append(("terrain", payload["assumptions"]["terrain"]))  # issue 26: what z_max stands on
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
BatteryOpt = option(BATTERY_M, help="Distance one charge flies (m): the waypoints are routed into sorties that each "
                                   "fit, from --home.")
DronesOpt = option(DRONES, help="Drones flying the sorties at once.")


def cmd_localizer_bee(
    area: AreaOpt = "500x500", altitude: AltitudeOpt = 30.0, range_: RangeOpt = 100.0,
    tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False, out: OutOpt = None,
    plot: PlotOpt = None, threat: ThreatOpt = "field", eps_s: EpsSOpt = None, node_height_max: NodeHeightOpt = None,
    gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None, distance_reduction: ReductionOpt = None,
    error_bound: ErrorBoundOpt = None, honest_nodes: HonestOpt = 2000,
    battery_m: BatteryOpt = None, drones: DronesOpt = 1,
) -> None:
    """LocalizerBee (Sec. 5.5): verifiable triangles covering Q, home in the south-west corner."""
    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    _guard_localizer(area, range_, altitude)
    plan, seconds = plan_bee("localizer-bee", bee_scenario(area, range_, altitude), tsp=tsp, seed=seed)
    _emit_plan(plan, seconds, json_, out, plot, model, error_bound, honest_nodes, seed,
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
    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    pri = _priors(nodes_file, nodes, area, seed)
    plan, seconds = plan_bee("verifier-bee", bee_scenario(area, range_, altitude, model.eps_s), priors=pri,
                             eps_p=prior_precision, home=home, tsp=tsp, seed=seed)
    _emit_plan(plan, seconds, json_, out, plot, model, error_bound, honest_nodes, seed,
               battery_m, drones)


def cmd_precise_verifier_bee(
    nodes_file: NodesFileOpt = None, nodes: NNodesOpt = 50, area: AreaOpt = "1000x1000",
    prior_precision: PriorOpt = 1.0, altitude: AltitudeOpt = 30.0, range_: RangeOpt = 150.0,
    precision_factor: option(PRECISION_FACTOR) = PRECISION_FACTOR.default,
    beta_min: option(BETA_MIN_DEG) = None,
    home: HomeOpt = "0,0", tsp: TspOpt = None, seed: SeedOpt = 0, json_: JsonOpt = False,
    out: OutOpt = None, plot: PlotOpt = None, threat: ThreatOpt = "field", eps_s: EpsSOpt = None,
    node_height_max: NodeHeightOpt = None, gamma_d: GammaDOpt = None, gamma_h: GammaHOpt = None,
    distance_reduction: ReductionOpt = None, error_bound: ErrorBoundOpt = None, honest_nodes: HonestOpt = 2000,
    battery_m: BatteryOpt = None, drones: DronesOpt = 1,
) -> None:
    """PreciseVerifierBee (Sec. 5.7): VerifierBee plus d_min and beta_min, so E_L <= eps_L (Eq. 3.9, with the thesis's instrumental error on ground nodes; the certified bound of the verification covers the threat model)."""
    model = _model(threat, eps_s, node_height_max, gamma_d, gamma_h, distance_reduction)
    _check_outputs(out, plot)
    pri = _priors(nodes_file, nodes, area, seed)
    plan, seconds = plan_bee("precise-verifier-bee", bee_scenario(area, range_, altitude, model.eps_s), priors=pri,
                             eps_p=prior_precision, precision_factor=precision_factor, beta_min=beta_min, home=home,
                             tsp=tsp, seed=seed)
    _emit_plan(plan, seconds, json_, out, plot, model, error_bound, honest_nodes, seed,
               battery_m, drones)


def _attack_plan(planner, plan_file, area, altitude, range_, nodes, nodes_file, prior_precision, eps_s, seed, tsp):
    from ..planning.plan import Plan

    if plan_file is not None:
        plan = Plan.load(plan_file)
        if plan.algorithm not in BEES:
            raise InputFileError(f"{plan_file} is a {plan.algorithm} plan; secure attack needs a bee plan.")
        chk = check_plan(plan)
        if not chk["ok"]:
            refuse(plan, chk, f"secure attack --plan {plan_file}")
        return plan
    if planner == "localizer-bee":
        _guard_localizer(area or "500x500", range_ or 100.0, altitude)
        return plan_bee(planner, bee_scenario(area or "500x500", range_ or 100.0, altitude), seed=seed, tsp=tsp)[0]
    if planner in ("verifier-bee", "precise-verifier-bee"):
        pri = _priors(nodes_file, nodes, area or "1000x1000", seed)
        return plan_bee(planner, bee_scenario(area or "1000x1000", range_ or 150.0, altitude, eps_s), priors=pri,
                        eps_p=prior_precision, home=None, seed=seed, tsp=tsp)[0]
    raise ParameterError(f"Unknown planner {planner!r}; use {', '.join(BEES)}.")


def cmd_attack(
    planner: Annotated[Literal["localizer-bee", "verifier-bee", "precise-verifier-bee"], typer.Option("--planner", help="The secure planner (BEES).")] = "localizer-bee",
    plan_file: Annotated[Path | None, typer.Option("--plan", help="Attack this plan (JSON from secure plan --out) instead of planning one.")] = None,
    area: option(AREA, help="Area QXxQY (default 500x500 for localizer-bee, 1000x1000 otherwise).", optional=True) = None,
    altitude: AltitudeOpt = 30.0,
    range_: option(RANGE, help="Range r (default 100 for localizer-bee, 150 otherwise).", optional=True) = None,
    nodes: NNodesOpt = 50, nodes_file: NodesFileOpt = None, prior_precision: PriorOpt = 1.0,
    attacks: Annotated[int, typer.Option("--attacks", help="Number of attacks.")] = 10_000,
    honest: Annotated[int | None, typer.Option("--honest-nodes", help="Honest nodes for the acceptance (default min(attacks, 10000)).")] = None,
    strategy: Annotated[list[str] | None, typer.Option("--strategy", autocompletion=completer(attack_strategies), help="Attack strategy (repeat); default all, 'optimizing' the strongest.")] = None,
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
    rows.append(("terrain", model.assumptions()["terrain"]))  # issue 26: what z_max stands on
    print_table(f"attacks on {plan.algorithm}", ["quantity", "value"], rows)
    print_table("by strategy", ["strategy", "attacks", "rejected", "accepted_displaced", "accepted_honest"],
                [(k, v["attacks"], v["rejected"], v["accepted_displaced"], v["accepted_honest"])
                 for k, v in res["by_strategy"].items()])


def cmd_tsp(
    points: Annotated[int, typer.Option("--points", help="Random waypoints (home included).")] = 100,
    area: AreaOpt = "500x500",
    method: Annotated[list[str] | None, typer.Option("--method", autocompletion=completer(tsp_backends), help="Backend (repeat); default all available.")] = None,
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
        refuse(plan, chk, f"secure check {plan_file}")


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
