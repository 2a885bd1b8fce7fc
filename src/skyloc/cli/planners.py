"""``skyloc plan NAME``, ``skyloc simulate NAME`` and ``skyloc compare``, generated from the planner registry.

Each registered planner (:mod:`skyloc.planning.registry`) gets its commands with no code of its
own here: the options come from its declarative parameters (the same definitions validate the
values and write the help), the payloads from its registry entry. A plan is printed or written
only after its independent checker passed; otherwise the command exits 2 naming what failed.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
from typing import Annotated, Any, Literal, Optional

import typer

from .._io import check_writable
from ..exceptions import CheckFailedError, ParameterError
from ..planning.params import ALTITUDE, AREA, EPS_S, GAMMA_D, GAMMA_H, HEADING, IW, PRECISION, RANGE
from ..planning.registry import Param, PlannerEntry, get_planner, planners
from .choices import completer, simulated_planners
from .common import build_scenario
from .output import emit_json, print_sorties, print_table, progress, report_written, write_json

__all__ = ["register", "plan_payload", "campaign_payload", "checked_plan"]

#: Options every generated command shares: (python name, typer annotation, default).
_JSON = ("json_", Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")], False)
_OUT = ("out", Annotated[Optional[Path], typer.Option("--out", "-o", help="Write the result (JSON) to this file.")],
        None)
_PLOT = ("plot", Annotated[Optional[Path], typer.Option("--plot", help="Write a PNG plot to this file.")], None)
_CAMPAIGN = (
    ("nodes", Annotated[int, typer.Option("--nodes", "-n", help="Sensors per deployment.")], 100),
    ("missions", Annotated[int, typer.Option("--missions", help="Missions (deployments) to simulate.")], 35),
    ("seed", Annotated[int, typer.Option("--seed", min=0, help="Master seed; mission i is reproducible alone.")], 0),
    ("deployment", Annotated[Literal["cells", "uniform"], typer.Option("--deployment", help="'cells' (one per cell, Sec. 4.4) or 'uniform'.")],
     "cells"),
    ("cell", Annotated[float, typer.Option("--cell", min=1e-3, max=1e5, help="Cell side (m) for --deployment cells.")],
     5.0),
    ("nodes_file", Annotated[Optional[Path], typer.Option(
        "--nodes-file", help="CSV deployment (x,y per line) instead of random ones.")], None),
)
_LOG_OUT = ("log_out", Annotated[Optional[Path], typer.Option(
    "--log-out", help="Write the ranges mission 0 measured as a range log (the format `skyloc localize` reads), "
                      "and its truth beside it (LOG.truth.csv).")], None)
_FIELD_OPTS = (
    ("origin", Annotated[Optional[str], typer.Option(
        "--origin", help="LAT,LON[,ALT_AMSL] of the local origin (0, 0), for --area-file and --export.")], None),
    ("heading", Annotated[Optional[float], typer.Option(
        "--heading", help="Compass bearing of the local x axis, degrees clockwise from north [default: 90, x east].")],
     None),
    ("export", Annotated[Optional[Path], typer.Option(
        "--export", help="Also write a mission file (.plan, .waypoints, .kml, .geojson, .csv by its suffix).")],
     None),
    ("require_battery", Annotated[bool, typer.Option(
        "--require-battery", help="Exit 2 (nothing written) when one battery does not suffice.")], False),
    ("battery_m", Annotated[Optional[float], typer.Option(
        "--battery-m", min=1.0, max=1e6,
        help="Distance one charge flies (m); when the plan does not fit, it is split into sorties that each do "
             "(one mission file each with --export).")], None),
    ("drones", Annotated[int, typer.Option(
        "--drones", min=1, max=100, help="Drones flying the sorties at once (the split minimizes the makespan).")],
     1),
    ("home", Annotated[Optional[str], typer.Option(
        "--home", help="X,Y (m) where every sortie takes off and lands [default: the path's start].")], None),
)
#: on every command taking --area-file (the planners with the FIELD parameter; `plan auto` declares its own)
_POLYGON = ("polygon", Annotated[Optional[str], typer.Option(
    "--polygon", help="Name of the polygon to plan when the --area-file holds several (KML/KMZ placemark, "
                      "GeoJSON feature or shapefile record name).")], None)
_PLAN_SCENARIO = (AREA, ALTITUDE, RANGE, EPS_S)
#: simulations, and the plans of scan planners (whose guarantee holds under these drone position errors, Eq. 3.7)
_WORLD_SCENARIO = (AREA, ALTITUDE, RANGE, EPS_S, GAMMA_D, GAMMA_H)


def _option(p: Param) -> inspect.Parameter:
    """A typer option for a registry parameter (help gets the constraint and unit)."""
    rule = p.rule()
    help_ = p.help + (f" [{rule}]" if rule else "")
    if p.kind is bool:
        ann: Any = Annotated[bool, typer.Option(f"{p.option}/--no-{p.option[2:]}", help=help_)]
    else:
        kind = p.kind if p.kind in (int, float, str) else str
        ann = Annotated[Optional[kind] if p.default is None else kind, typer.Option(p.option, *p.aliases, help=help_,
                                                                              autocompletion=completer(p.choices) if p.choices else None)]
    return inspect.Parameter(p.name, inspect.Parameter.KEYWORD_ONLY, default=p.default, annotation=ann)


def _fixed(name: str, ann: Any, default: Any) -> inspect.Parameter:
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=ann)


def _command(fn, params: list[inspect.Parameter], doc: str):
    """A function typer can read: keyword-only parameters in ``params``, calling ``fn(**values)``."""
    seen: dict[str, inspect.Parameter] = {}
    for p in params:
        seen.setdefault(p.name, p)

    def command(**kw: Any) -> None:
        fn(**kw)

    command.__signature__ = inspect.Signature(list(seen.values()))  # type: ignore[attr-defined]
    command.__doc__ = doc
    return command


def _split(kw: dict, names) -> dict:
    return {n: kw.pop(n) for n in list(names) if n in kw}


def _checked(values: dict, params) -> dict:
    """The scenario options checked against their declared constraints (one line naming the option)."""
    return {p.name: p.check(values[p.name]) for p in params if p.name in values}


def checked_plan(entry: PlannerEntry, scenario, params: dict):
    """Plan, then run the independent checker: a plan that fails it is never returned as a success."""
    plan = entry.make_plan(scenario, **params)
    check = entry.check(plan)
    if not check.ok:
        example = f" (e.g. {check.failures[0]})" if check.failures else ""
        raise CheckFailedError(
            f"The {entry.name} plan fails its independent check: {check.constraint}{example}; "
            "nothing was written. Change the parameters (e.g. a smaller --iw) or report this as a bug.")
    return plan, check


def plan_payload(entry: PlannerEntry, plan, check=None) -> dict:
    """What ``plan NAME --json`` prints and ``--out`` writes: the plan file (loadable with
    ``Plan.load``) with the planner's summary keys and the checker's verdict (``coverage_ok``)."""
    out = entry.plan_summary(plan)
    out.update(plan.to_dict())
    out["n_waypoints"] = plan.n_waypoints
    if check is not None:
        out["check"] = check.to_dict()
        out["coverage_ok"] = bool(check.ok)
    return out


def _load_field(kw: dict, origin: str | None, heading: float | None) -> None:
    """Replace ``kw["field"]`` (the --area-file path) by the field, in local metres."""
    path, polygon = kw.get("field"), kw.pop("polygon", None)
    if polygon is not None and path is None:
        raise ParameterError(f"--polygon {polygon!r} names a polygon of an --area-file: give the --area-file too.")
    if path is None or not isinstance(path, (str, Path)):
        return
    from ..field.areas import load_field
    from ..field.geodesy import LocalFrame

    frame = LocalFrame.parse(origin, 90.0 if heading is None else heading) if origin is not None else None
    kw["field"] = load_field(path, heading_deg=90.0 if heading is None else heading, frame=frame, polygon=polygon)


def _flight(plan, drone) -> dict:
    """Flight time and battery verdict of a plan at the drone's flight model (skyloc.field.flight_time)."""
    from ..field.flight_time import flight_estimate

    est = flight_estimate(plan, drone)
    return {"flight_time_s": est.flight_time_s, "battery_ok": est.battery_ok, "battery_margin_s": est.margin_s,
            "battery_margin_fraction": est.margin_fraction, "flight": est.to_dict(), "_summary": est.summary()}


def _plan_run(entry: PlannerEntry, kw: dict) -> None:
    json_, out, plot = kw.pop("json_"), kw.pop("out"), kw.pop("plot")
    fld = _split(kw, [o[0] for o in _FIELD_OPTS])
    for path, opt, suf in ((out, "--out", ()), (plot, "--plot", (".png",)), (fld["export"], "--export", ())):
        if path is not None:
            check_writable(path, opt, suf)
    world = entry.has("scan")  # the scan planners' guarantees account for drone position errors
    params = _WORLD_SCENARIO if world else _PLAN_SCENARIO
    sc = _checked(_split(kw, [p.name for p in params]), params)
    scenario = build_scenario(sc["area"], sc["h"], sc["r"], sc["eps_s"], sc.get("gamma_d", 0.0),
                              sc.get("gamma_h", 0.0))
    fld["heading"] = HEADING.check(fld["heading"])
    _load_field(kw, fld["origin"], fld["heading"])
    plan, check = checked_plan(entry, scenario, kw)
    payload = plan_payload(entry, plan, check)
    flight = _flight(plan, scenario.drone)
    verdict = flight.pop("_summary")
    payload.update(flight)
    sorties = None
    if fld["battery_m"] is not None or fld["drones"] > 1:
        from ..planning.catalog import parse_home
        from ..planning.sorties import split_plan

        sorties = split_plan(plan, scenario.drone, battery_m=fld["battery_m"], drones=fld["drones"],
                             home=parse_home(fld["home"]))
        payload["sorties"] = sorties.to_dict()
        # the whole plan on one battery (the flight model's, and --battery-m's distance)
        payload["single_charge_ok"] = bool(flight["battery_ok"] and (fld["battery_m"] is None
                                                                     or plan.length <= fld["battery_m"]))
        flight["battery_ok"] = payload["battery_ok"] = True  # every sortie fits (split_plan checked it)
    if fld["require_battery"] and not flight["battery_ok"]:
        from ..exceptions import InfeasibleError

        raise InfeasibleError(f"--require-battery: {verdict}; nothing was written. Split the mission "
                              "(skyloc plan auto), raise --iw or plan a smaller field.", constraint="battery")
    written = []
    if fld["export"] is not None:
        from ..field.export import export_plan, export_plans
        from .export import resolve_frame

        frame = resolve_frame(plan, fld["origin"], fld["heading"])
        if sorties is not None and len(sorties) > 1:  # one mission file per sortie
            results = export_plans(sorties.plans, frame, None, fld["export"], drone=scenario.drone)
        else:
            results = [export_plan(plan, frame, None, fld["export"], drone=scenario.drone)]
        files = [{"path": str(r.path), "format": r.format, "altitude_line": r.altitude_line()} for r in results]
        payload["export"] = files[0]  # the plan's file (the first sortie's when split), as before sorties
        payload["exports"] = files  # every file written, one per sortie
        written += [Path(r.path) for r in results]
    if out is not None:
        written.append(write_json(out, payload))
    if plot is not None:
        from ..plotting import save_plan_plot

        written.append(save_plan_plot(plan, plot))
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        print_table(f"{entry.title} ({entry.section})", ["quantity", "value"],
                    entry.plan_rows(payload) + _field_rows(payload)
                    + [("independent check", f"passed on {check.samples} points"), ("flight", verdict)])
        if sorties is not None:
            print_sorties(payload["sorties"])
    if not flight["battery_ok"]:
        from .output import err_console

        err_console.print(f"warning: {verdict}", highlight=False)
    report_written(written)


def _field_rows(s: dict) -> list[tuple[str, str]]:
    rows = [("scan direction", str(s.get("scan_direction", "y")))]
    if s.get("field_area_m2") is not None:
        rows.append(("field", f"{s['field_area_m2'] / 1e4:.2f} ha"))
        if s.get("saving_vs_bounding_rectangle") is not None:
            rows.append(("saving vs bounding rectangle",
                         f"{100 * s['saving_vs_bounding_rectangle']:.1f} % "
                         f"({s['bounding_rectangle_length_m'] / 1000:.2f} km)"))
    return rows


def _load_nodes(nodes_file):
    if nodes_file is None:
        return None
    from ..scenario import load_deployment_csv

    return load_deployment_csv(nodes_file)


def _check_counts(nodes: int, missions: int) -> None:
    from ..exceptions import ParameterError

    if nodes < 1:
        raise ParameterError(f"--nodes must be an integer >= 1. Got {nodes}.")
    if missions < 1:
        raise ParameterError(f"--missions must be an integer >= 1. Got {missions}.")


def _guard_campaign(plan, scenario, n_nodes: int, missions: int) -> None:
    """Refuse campaigns too large to finish (issue: guard the work), before they start."""
    from ..guards import check_memory, check_pairs, estimate_pairs
    from ..mission.flight import reach

    check_memory(n_nodes * 400.0, f"A mission of {n_nodes:,} nodes", "use fewer --nodes")
    lo, hi = plan.waypoints.min(axis=0), plan.waypoints.max(axis=0)
    area = float(np.prod(np.maximum(hi - lo, 1.0)))
    check_pairs(estimate_pairs(plan.n_waypoints, n_nodes, reach(scenario), area, missions))


def campaign_payload(entry: PlannerEntry, plan, results, seed: int, options: dict) -> dict:
    """The JSON of ``simulate NAME``: :func:`~skyloc.mission.metrics.summarize_missions` (mission_worst_errors,
    mean_worst_error, ci95, localized_fraction, precision, not_localized, ...), the plan's summary
    under ``plan``, the seed and protocol options, and the planner's own campaign keys."""
    from ..mission.metrics import summarize_missions

    s = summarize_missions(results, plan.guarantee.precision)
    s["algorithm"] = entry.name
    s["plan"] = entry.plan_summary(plan)
    s["seed"] = seed
    s.update(options)
    if entry.campaign_summary is not None:
        s.update(entry.campaign_summary(plan, results))
    return s


def _simulate_run(entry: PlannerEntry, kw: dict) -> None:
    from ..mission.campaign import run_campaign

    json_, out, plot, log_out = kw.pop("json_"), kw.pop("out"), kw.pop("plot"), kw.pop("log_out")
    for path, opt, suf in ((out, "--out", ()), (plot, "--plot", (".png",)), (log_out, "--log-out", (".csv",))):
        if path is not None:
            check_writable(path, opt, suf)
    camp = _split(kw, [c[0] for c in _CAMPAIGN])
    fixed = _load_nodes(camp["nodes_file"])
    _check_counts(camp["nodes"] if fixed is None else len(fixed), camp["missions"])
    sc = _checked(_split(kw, [p.name for p in _WORLD_SCENARIO]), _WORLD_SCENARIO)
    world = build_scenario(sc["area"], sc["h"], sc["r"], sc["eps_s"], sc["gamma_d"], sc["gamma_h"])
    sim_names = [p.name for p in entry.sim_params]
    sim = entry.validate(_split(kw, sim_names), sim=True)
    sim = {k: sim[k] for k in sim_names}
    if "seed" in {p.name for p in entry.params}:
        kw["seed"] = camp["seed"]
    _load_field(kw, None, None)
    plan, _ = checked_plan(entry, world, kw)
    _guard_campaign(plan, world, len(fixed) if fixed is not None else camp["nodes"], camp["missions"])
    results = run_campaign(entry.simulate, plan, world, camp["nodes"], camp["missions"], seed=camp["seed"],
                           deployment=camp["deployment"], cell=camp["cell"], progress=progress(not json_),
                           fixed_nodes=fixed, **sim)
    s = campaign_payload(entry, plan, results, camp["seed"], sim)
    written = []
    if log_out is not None:
        written += _write_log(entry, plan, world, results[0].nodes, camp["seed"], sim, log_out)
    if out is not None:
        from ..viewer import mission_results_payload

        worst = _worst(results)
        written.append(write_json(out, {**s, "mission_results": {**mission_results_payload(results[worst]),
                                                                 "mission": worst}}))
    if plot is not None:
        written.append(_plot_worst(entry, plan, results, plot))
    if json_:
        emit_json({**s, "files": [str(p) for p in written]})
    else:
        _print_campaign(entry, s)
    report_written(written)
    failure = entry.campaign_failure(plan, results) if entry.campaign_failure is not None else None
    if failure is not None:   # the outputs are written; the exit code says the campaign failed
        from ..exceptions import InfeasibleError

        raise InfeasibleError(failure, constraint="step limit")


def _worst(results) -> int:
    return max(range(len(results)), key=lambda i: -1.0 if results[i].worst_error != results[i].worst_error
               else results[i].worst_error)


def _write_log(entry, plan, world, nodes, seed: int, sim: dict, path: Path) -> list[Path]:
    """Fly mission 0 again with a recording source (the noise is keyed: the same ranges) and write
    its range log and truth (node,x,y) in the format of :mod:`skyloc.localize.rangelog`."""
    from .._io import atomic_output
    from ..localize import record_to_log_arrays, write_range_log
    from ..mission.campaign import campaign_noise_key
    from ..mission.source import SimulatedSource

    key = campaign_noise_key(seed, 0)
    src = SimulatedSource(plan, nodes, world, key, record=True)
    entry.simulate(plan, nodes, world, key, source=src, **sim)
    arrays = record_to_log_arrays(plan, src.record(), speed=world.drone.cruise_speed)
    arrays.pop("dropped")
    write_range_log(path, **arrays)
    truth = Path(path).with_suffix(".truth.csv")
    with atomic_output(truth) as fh:
        fh.write("node,x,y\n")
        for i, (x, y) in enumerate(nodes):
            fh.write(f"n{i},{float(x)!r},{float(y)!r}\n")
    return [Path(path), truth]


def _plot_worst(entry, plan, results, path: Path) -> Path:
    from ..plotting import save_plan_plot

    worst = _worst(results)
    r = results[worst]
    g = plan.guarantee
    title = (f"{entry.name.upper()} mission {worst} (worst of {len(results)}), {len(r.nodes)} nodes: "
             f"eps_L(M) = {r.worst_error:.3f} m" + (f" <= {g.precision:g} m?" if g.promised else ""))
    return save_plan_plot(plan, path, nodes=r.nodes, estimates=r.estimates, title=title)


def _print_campaign(entry: PlannerEntry, s: dict) -> None:
    ci = s["ci95"]
    rows = entry.plan_rows(s["plan"]) + [
        ("missions", s["missions"]), ("nodes per mission", s["nodes_per_mission"]),
        ("mean worst error eps_L_bar", f"{s['mean_worst_error']:.4f} m"),
        ("95 % CI", f"[{ci[0]:.4f}, {ci[1]:.4f}] m"),
        ("max over missions", f"{max(s['mission_worst_errors']):.4f} m")]
    if s.get("precision") is not None:
        rows += [("guarantee eps_L", f"{s['precision']:g} m"),
                 ("every mission within eps_L", "yes" if s.get("all_within_precision") else "NO")]
    if "gave_up" in s:
        rows += [("missions that gave up (step limit)", f"{s['gave_up']} of {s['missions']}")]
    rows += [("localized fraction", f"{s['localized_fraction']:.4f}"),
             ("measurements per mission", f"{s['measurements']:.0f}"),
             ("measurements per node", f"{s['measurements_per_node']:.2f}"),
             ("trilaterations per node", f"{s['trilaterations_per_node']:.2f}")]
    print_table(f"{entry.name.upper()} missions ({entry.section})", ["quantity", "value"], rows)
    if s.get("not_localized"):
        typer.echo("not localized: " + ", ".join(f"{k}: {v}" for k, v in s["not_localized"].items()))


# ---------------------------------------------------------------------------------------------
# compare
# ---------------------------------------------------------------------------------------------

def _compare_run(names: list[str], kw: dict) -> None:
    from ..mission.comparison import compare_planners, save_comparison_plot

    json_, out, plot = kw.pop("json_"), kw.pop("out"), kw.pop("plot")
    for path, opt, suf in ((out, "--out", ()), (plot, "--plot", (".png",))):
        if path is not None:
            check_writable(path, opt, suf)
    camp = _split(kw, [c[0] for c in _CAMPAIGN])
    fixed = _load_nodes(camp["nodes_file"])
    n_nodes = len(fixed) if fixed is not None else camp["nodes"]
    _check_counts(n_nodes, camp["missions"])
    sc = _checked(_split(kw, [p.name for p in _PLAN_SCENARIO]), _PLAN_SCENARIO)
    scenario = build_scenario(sc["area"], sc["h"], sc["r"], sc["eps_s"])
    p_hat_err = EntryParam.p_hat_err.check(kw.pop("p_hat_err"))
    params = {"precision": PRECISION.check(kw.pop("precision")), "i_w": IW.check(kw.pop("i_w"))}
    entries = [get_planner(n.lower()) for n in names]
    for e in entries:  # a cheap look at the work before any mission flies
        if e.has("scan"):
            _guard_campaign(checked_plan(e, scenario, params)[0], scenario, n_nodes, camp["missions"])
    summary = compare_planners([e.name for e in entries], scenario, params, n_nodes=camp["nodes"],
                               missions=camp["missions"], seed=camp["seed"],
                               sim_options={"omni": {"p_hat_err": p_hat_err}} if p_hat_err else None,
                               deployment=camp["deployment"], cell=camp["cell"], fixed_nodes=fixed,
                               progress=progress(not json_))
    written = [write_json(out, summary)] if out is not None else []
    if plot is not None:
        written.append(save_comparison_plot(summary, plot))
    if json_:
        emit_json({**summary, "files": [str(p) for p in written]})
    else:
        keys = ["precision", "d_min", "path_length_m", "flight_time_s", "n_waypoints", "measurements_per_node",
                "trilaterations_per_node", "mean_worst_error", "ci95", "localized_fraction", "all_within_precision"]
        print_table(f"{' vs '.join(e.name.upper() for e in entries)}: {camp['missions']} missions of "
                    f"{n_nodes} nodes, seed {camp['seed']} (same deployments and noise)",
                    ["quantity", *(e.name for e in entries)],
                    [(k, *[_fmt(summary[e.name].get(k)) for e in entries]) for k in keys])
        if "dir_path_gain" in summary:
            typer.echo(f"DIR path is {100 * summary['dir_path_gain']:.1f} % shorter than OMNI's "
                       f"(OMNI's is {100 * summary['omni_path_excess']:.1f} % longer).")
    for e in entries:   # stderr: also under --json
        if summary[e.name].get("gave_up"):
            counts = ", ".join(str(c) for c in summary[e.name]["localized_when_gave_up"])
            typer.echo(f"warning: {e.name} gave up at its step limit in {summary[e.name]['gave_up']} of "
                       f"{camp['missions']} missions (localized {counts} of {n_nodes} nodes in those); its row "
                       "counts them as flown.", err=True)
    report_written(written)


class EntryParam:
    """Parameters of ``compare`` that are protocol options of some planners."""

    p_hat_err = Param("p_hat_err", "--p-hat-err", float, 0.0,
                      "OMNI only: extra error (m) on the first estimate (Fig. 7.14).", "m", ge=0, le=1e4)


def _fmt(v):
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """``plan NAME`` / ``simulate NAME`` for every registered planner without its own CLI, and ``compare``."""
    for entry in planners():
        if entry.has("secure"):
            continue  # the bees have their own commands (cli/secure.py)
        mine = [_option(p) for p in entry.params]
        if any(p.name == "field" for p in entry.params):
            mine.append(_fixed(*_POLYGON))
        scen = _WORLD_SCENARIO if entry.has("scan") else _PLAN_SCENARIO
        plan_params = ([_option(p) for p in scen] + mine + [_fixed(*o) for o in _FIELD_OPTS]
                       + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT)])
        groups["plan"].command(entry.name)(_command(
            lambda e=entry, **kw: _plan_run(e, kw), plan_params,
            f"{entry.title} ({entry.section}): the plan, its guarantee and the independent check."))
        if entry.simulate is not None:
            sim_params = ([_option(p) for p in _WORLD_SCENARIO] + mine + [_option(p) for p in entry.sim_params]
                          + [_fixed(*c) for c in _CAMPAIGN]
                          + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT), _fixed(*_LOG_OUT)])
            groups["simulate"].command(entry.name)(_command(
                lambda e=entry, **kw: _simulate_run(e, kw), sim_params,
                f"Simulate {entry.name.upper()} missions ({entry.section}) on random deployments: "
                "worst error per mission, mean and 95 % CI."))

    compare_params = ([_option(p) for p in (*_PLAN_SCENARIO, PRECISION, IW, EntryParam.p_hat_err)]
                      + [_fixed(*c) for c in _CAMPAIGN] + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT)])

    def compare_fn(names: list[str], **kw: Any) -> None:
        _compare_run(names, kw)

    names_param = inspect.Parameter("names", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=["omni", "dir"],
                                    annotation=Annotated[list[str], typer.Argument(
                                        autocompletion=completer(simulated_planners),
                                        help="Planners to compare on the same deployments and seeds.")])
    cmd = _command(lambda names, **kw: compare_fn(names, **kw), [names_param] + compare_params,
                   "Compare planners (any of " + ", ".join(e.name for e in planners() if e.simulate is not None)
                   + ") on the same deployments and noise seeds: path, flight time, errors, measurements, guarantee.")
    app.command("compare")(cmd)
