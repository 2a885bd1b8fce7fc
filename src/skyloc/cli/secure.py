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

import inspect
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from ..planning.params import (
    ALTITUDE,
    AREA,
    ATTACKS,
    BATTERY_M,
    BETA_MIN_DEG,
    DISTANCE_REDUCTION,
    DRONES,
    EPS_S,
    ERROR_BOUND,
    GAMMA_D,
    GAMMA_H,
    HOME,
    HONEST_NODES,
    NODE_HEIGHT_MAX,
    NODES,
    POINTS,
    PRECISION_FACTOR,
    PRIOR_PRECISION,
    RANGE,
    SEED,
    TIME_LIMIT,
    TSP,
)
from ..secure.threat import THREAT_PARAMS, threat_model
from ..workflows.secure import (
    BEES,
    AttackRequest,
    SecurePlanReport,
    bee_request,
    refuse,
    secure_attack_run,
    secure_check_run,
    secure_payload,
    secure_plan_run,
    tsp_compare,
    verdict,
)
from .choices import attack_strategies, completer, tsp_backends
from .common import (
    JsonOpt,
    NodesFileOpt,
    OutOpt,
    PlotOpt,
    fixed_option,
    generated_command,
    param_option,
)
from .output import emit_json, print_sorties, print_table

# --- the options, each from its one declaration (planning/params.py); commands give defaults and help --------
_TSP_HELP = ("TSP backend: two-opt (default: seeded, reproducible), fast-tsp (the fastest, not seeded), "
             "ortools, lkh (needs elkai), christofides, exact.")
_TSP = param_option(TSP, complete=tsp_backends, help=_TSP_HELP)
_SEED = param_option(SEED, help="Master seed; mission i is reproducible alone.")
_OUTPUTS = (fixed_option("json_", JsonOpt, False), fixed_option("out", OutOpt, None),
            fixed_option("plot", PlotOpt, None))
_NODES = param_option(NODES, 50, help="Random prior positions when no --nodes-file is given.")
_NODES_FILE = fixed_option("nodes_file", NodesFileOpt, None)
_PRIORS = (_NODES_FILE, _NODES)

# --- the threat model (skyloc.secure.threat) -----------------------------------------------
ThreatOpt = Annotated[Literal["field", "thesis"], typer.Option(  # secure.threat.PRESETS
    "--threat-model", "--preset",
    help="Threat model preset: 'field' (default; antennas up to 2 m, drone errors 1 m, PHY gain 0.3 m) or "
         "'thesis' (ground nodes, exact drone, ideal distance bounding: the reproduction). Flags below override it.")]
#: The threat model's options, in every command but ``tsp``; ``None`` keeps the preset's value.
THREAT_OPTS = (
    fixed_option("threat", ThreatOpt, "field"),
    param_option(EPS_S, None, help="Instrumental slant precision eps_s (m); preset: 0.1.", optional=True),
    param_option(NODE_HEIGHT_MAX),
    param_option(GAMMA_D, None, help="Drone horizontal (GPS) precision gamma_d (m); field 1, thesis 0.", optional=True),
    param_option(GAMMA_H, None, help="Drone altitude precision gamma_h (m); field 1, thesis 0.", optional=True),
    param_option(DISTANCE_REDUCTION),
)
_THREAT_KEYS = tuple(p.name for p in THREAT_PARAMS)
#: What a plan is shown to keep: the acceptance of honest nodes and the sorties of one charge.
_PLAN_RUN = (param_option(ERROR_BOUND), param_option(HONEST_NODES),
             param_option(BATTERY_M, help="Distance one charge flies (m): the waypoints are routed into sorties that "
                                          "each fit, from --home."),
             param_option(DRONES, help="Drones flying the sorties at once."))

THREAT_HELP = (" The adversary may delay, relay or drop replies, choose its ranging noise within +-eps_s, shorten "
               "distances by up to --distance-reduction (PHY) and put its antenna anywhere up to "
               "--node-height-max; the drone errs by up to --gamma-d / --gamma-h. It cannot shorten more, share "
               "keys or move during the flight. An accepted position is within --error-bound of the truth "
               "whenever the world stays within these parameters (docs/decisions/ch5.md, 'Threat model').")


def _model(kw: dict[str, Any]):
    """The threat model of a command's options (popped from ``kw``)."""
    return threat_model(kw.pop("threat"), **{k: kw.pop(k) for k in _THREAT_KEYS})


def check_plan(plan) -> dict:
    """The registered checker's verdict on a bee plan (:func:`skyloc.workflows.secure.verdict`)."""
    return verdict(plan)


def plan_payload(plan, seconds: float, chk: dict | None = None) -> dict:
    """The JSON of a secure plan (:func:`skyloc.workflows.secure.secure_payload`)."""
    return secure_payload(plan, seconds, chk)


def _plan_run(planner: str, kw: dict[str, Any]) -> None:
    """``secure plan NAME`` / ``plan NAME`` (a bee): the request from the options, the workflow, the output."""
    model = _model(kw)
    json_, out, plot = kw.pop("json_"), kw.pop("out"), kw.pop("plot")
    _check_outputs(out, plot)
    run = {k: kw.pop(k) for k in ("error_bound", "honest_nodes", "battery_m", "drones")}
    area, r, h = kw.pop("area"), kw.pop("r"), kw.pop("h")
    report = secure_plan_run(bee_request(planner, area, r, h, model, kw, **run))
    _emit_plan(report, json_, out, plot, model)


def _emit_plan(report: SecurePlanReport, json_: bool, out, plot, model) -> None:
    plan, payload = report.plan, report.payload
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
        rows.append((f"honest nodes accepted (error bound {h['error_bound_m']:g} m)",
                     f"{100 * h['accepted_rate']:.1f} %"))
        if "verified_within_m" in h:  # what a verified prior promises (docs/decisions/ch5.md, Sec. 2)
            rows.append(("verified_within_m (eps_P + slack + error bound)", f"{h['verified_within_m']:g}"))
    rows.append(("threat model", model.name))
    rows.append(("terrain", payload["assumptions"]["terrain"]))  # issue 26: what z_max stands on
    print_table(f"{plan.algorithm} plan", ["quantity", "value"], rows)
    if report.sorties is not None:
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


#: The bees' commands: their options in help order (a verification takes priors; PreciseVerifierBee its precision).
_VERIFY = (*_PRIORS, param_option(AREA, "1000x1000"), param_option(PRIOR_PRECISION), param_option(ALTITUDE, 30.0),
           param_option(RANGE, 150.0))
BEE_OPTIONS = {
    "localizer-bee": (param_option(AREA, "500x500"), param_option(ALTITUDE, 30.0), param_option(RANGE, 100.0),
                      _TSP, _SEED, *_OUTPUTS, *THREAT_OPTS, *_PLAN_RUN),
    "verifier-bee": (*_VERIFY, param_option(HOME), _TSP, _SEED, *_OUTPUTS, *THREAT_OPTS, *_PLAN_RUN),
    "precise-verifier-bee": (*_VERIFY, param_option(PRECISION_FACTOR), param_option(BETA_MIN_DEG),
                             param_option(HOME), _TSP, _SEED, *_OUTPUTS, *THREAT_OPTS, *_PLAN_RUN),
}
BEE_HELP = {
    "localizer-bee": "LocalizerBee (Sec. 5.5): verifiable triangles covering Q, home in the south-west corner.",
    "verifier-bee": "VerifierBee (Sec. 5.6): shortest path verifying priors known within eps_P; no precision "
                    "guarantee, so many honest nodes are rejected (prefer precise-verifier-bee in the field).",
    "precise-verifier-bee": "PreciseVerifierBee (Sec. 5.7): VerifierBee plus d_min and beta_min, so E_L <= eps_L "
                            "(Eq. 3.9, with the thesis's instrumental error on ground nodes; the certified bound of "
                            "the verification covers the threat model).",
}


ATTACK_OPTIONS = (
    fixed_option("planner", Annotated[Literal["localizer-bee", "verifier-bee", "precise-verifier-bee"], typer.Option(
        "--planner", help="The secure planner (BEES).")], "localizer-bee"),
    fixed_option("plan_file", Annotated[Path | None, typer.Option(
        "--plan", help="Attack this plan (JSON from secure plan --out) instead of planning one.")], None),
    param_option(AREA, None, help="Area QXxQY (default 500x500 for localizer-bee, 1000x1000 otherwise).",
                 optional=True),
    param_option(ALTITUDE, 30.0),
    param_option(RANGE, None, help="Range r (default 100 for localizer-bee, 150 otherwise).", optional=True),
    _NODES, _NODES_FILE, param_option(PRIOR_PRECISION), param_option(ATTACKS),
    param_option(HONEST_NODES, None, help="Honest nodes for the acceptance (default min(attacks, 10000)).",
                 optional=True),
    fixed_option("strategy", Annotated[list[str] | None, typer.Option(
        "--strategy", autocompletion=completer(attack_strategies),
        help="Attack strategy (repeat); default all, 'optimizing' the strongest.")], None),
    fixed_option("thesis_rule", Annotated[bool, typer.Option(
        "--thesis-rule", help="Accept on the thesis's rules only (no certified bound).")], False),
    *THREAT_OPTS, param_option(ERROR_BOUND), _TSP, _SEED, fixed_option("json_", JsonOpt, False),
)


_ATTACK_HELP = ("Attack a secure plan in a world obeying the threat model: count rejected, accepted-displaced "
                "(must be 0) and accepted-honest positions, with the honest acceptance beside them.")


def _attack_run(kw: dict[str, Any]) -> None:
    """``secure attack``: the request from the options, the workflow, the output (:data:`_ATTACK_HELP`)."""
    model = _model(kw)
    json_, strategy, thesis_rule = kw.pop("json_"), kw.pop("strategy"), kw.pop("thesis_rule")
    plan, res = secure_attack_run(AttackRequest(model, strategies=strategy, certify=not thesis_rule, **kw))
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


TSP_OPTIONS = (
    param_option(POINTS), param_option(AREA, "500x500"),
    fixed_option("method", Annotated[list[str] | None, typer.Option(
        "--method", autocompletion=completer(tsp_backends), help="Backend (repeat); default all available.")], None),
    param_option(TIME_LIMIT), _SEED, fixed_option("json_", JsonOpt, False),
)


def _tsp_run(kw: dict[str, Any]) -> None:
    """Compare TSP backends on random waypoints: closed tour length from home and CPU time."""
    json_, points, area = kw.pop("json_"), kw["points"], kw["area"]
    report = tsp_compare(methods=kw.pop("method"), **kw)
    if json_:
        emit_json(report)
        return
    print_table(f"TSP on {points} random points of {area}", ["method", "length_m", "cpu_s", "optimal"],
                [tuple(r.values()) for r in report["results"]])


CHECK_OPTIONS = (
    fixed_option("plan_file", Annotated[Path, typer.Argument(help="A bee plan (JSON from secure plan --out).")],
                 inspect.Parameter.empty),
    fixed_option("json_", JsonOpt, False), *THREAT_OPTS,
)


def _check_run(kw: dict[str, Any]) -> None:
    """Re-check a saved bee plan with the independent checker (coverage or per-node triangles); exit 2 when it fails."""
    model = _model(kw)
    plan_file = kw["plan_file"]
    plan, chk, payload = secure_check_run(plan_file, model)
    if kw["json_"]:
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

    for name, options in BEE_OPTIONS.items():
        cmd = generated_command(lambda _name=name, **kw: _plan_run(_name, kw), options, BEE_HELP[name])
        for grp in (plan, groups["plan"]):
            grp.command(name, help=BEE_HELP[name] + THREAT_HELP)(cmd)
    secure.add_typer(plan, name="plan")
    secure.command("attack", help=_ATTACK_HELP + THREAT_HELP)(
        generated_command(lambda **kw: _attack_run(kw), ATTACK_OPTIONS, _ATTACK_HELP))
    secure.command("tsp", help=(_tsp_run.__doc__ or "").strip())(
        generated_command(lambda **kw: _tsp_run(kw), TSP_OPTIONS, _tsp_run.__doc__ or ""))
    secure.command("check", help=(_check_run.__doc__ or "").strip() + THREAT_HELP)(
        generated_command(lambda **kw: _check_run(kw), CHECK_OPTIONS, _check_run.__doc__ or ""))
    app.add_typer(secure, name="secure")


__all__ = ["BEES", "check_plan", "plan_payload", "register"]
