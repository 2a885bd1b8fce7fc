"""``skyloc plan NAME``, ``skyloc simulate NAME`` and ``skyloc compare``, generated from the planner registry.

Each registered planner (:mod:`skyloc.workflows.registry`) gets its commands with no code of its
own here: the options come from its declarative parameters (the same definitions validate the
values and write the help), the payloads from its registry entry. A plan is printed or written
only after its independent checker passed; otherwise the command exits 2 naming what failed.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from .._io import check_writable
from ..exceptions import ParameterError
from ..field.terrain import FLAT_STATEMENT
from ..planning.contract import Param
from ..planning.params import (
    ALTITUDE,
    AREA,
    BATTERY_M,
    CELL,
    DEM,
    DEM_ACCURACY,
    DRONES,
    EPS_S,
    GAMMA_D,
    GAMMA_H,
    HEADING,
    HOME,
    IW,
    MISSIONS,
    NODES,
    ORIGIN,
    PRECISION,
    RANGE,
    SEED,
    TERRAIN_MODE,
)
from ..workflows.registry import PlannerEntry, get_planner, planners
from ..workflows.run import (
    CampaignRequest,
    PlanRequest,
    campaign_payload,
    checked_plan,
    plan_payload,
    plan_run,
    simulate_run,
    worst_mission,
)
from .choices import completer, simulated_planners
from .common import build_scenario, fixed_option, generated_command, option, param_option
from .output import emit_json, print_sorties, print_table, progress, report_written, write_json
from .terrain import (
    SIM_TERRAIN_OPTS,
    TERRAIN_OPTS,
    TERRAIN_PLANNERS,
    terrain_plan_run,
    terrain_simulate_run,
)

__all__ = ["register", "plan_payload", "campaign_payload", "checked_plan"]

#: Options every generated command shares: (python name, typer annotation, default).
_JSON = ("json_", Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")], False)
_OUT = ("out", Annotated[Path | None, typer.Option("--out", "-o", help="Write the result (JSON) to this file.")],
        None)
_PLOT = ("plot", Annotated[Path | None, typer.Option("--plot", help="Write a PNG plot to this file.")], None)
_CAMPAIGN = (
    ("nodes", option(NODES), NODES.default),
    ("missions", option(MISSIONS), MISSIONS.default),
    ("seed", option(SEED, help="Master seed; mission i is reproducible alone."), 0),
    ("deployment", Annotated[Literal["cells", "uniform"], typer.Option(
        "--deployment", help="'cells' (one per cell, Sec. 4.4) or 'uniform'.")], "cells"),
    ("cell", option(CELL), CELL.default),
    ("nodes_file", Annotated[Path | None, typer.Option(
        "--nodes-file", help="CSV deployment (x,y per line) instead of random ones.")], None),
)
_LOG_OUT = ("log_out", Annotated[Path | None, typer.Option(
    "--log-out", help="Write the ranges mission 0 measured as a range log (the format `skyloc localize` reads), "
                      "and its truth beside it (LOG.truth.csv).")], None)
_RAW_LOG_OUT = ("raw_log_out", Annotated[Path | None, typer.Option(
    "--raw-log-out", help="Write what a real flight of the plan leaves (flight.tlog/.bin/.ulg with GPS error, "
                          "ranges.csv on a clock a few seconds off, truth.csv) into this folder: `skyloc join`'s "
                          "input.")], None)
_FIELD_OPTS = (
    ("origin", option(ORIGIN, help="LAT,LON[,ALT_AMSL] of the local origin (0, 0), for --area-file and --export."),
     None),
    ("heading", option(HEADING, help="Compass bearing of the local x axis, degrees clockwise from north; "
                                      "default 90 (x east)."), None),
    ("export", Annotated[Path | None, typer.Option(
        "--export", help="Also write a mission file (.plan, .waypoints, .kml, .geojson, .csv by its suffix).")],
     None),
    ("export_format", Annotated[str | None, typer.Option(
        "--format", help="Format of --export: qgc|wpl|kml|geojson|csv [default: from its suffix; any other "
                         "suffix needs it].")], None),
    ("require_battery", Annotated[bool, typer.Option(
        "--require-battery", help="Exit 2 (nothing written) when one battery does not suffice.")], False),
    ("battery_m", option(BATTERY_M, help="Distance one charge flies (m); when the plan does not fit, it is split "
                                         "into sorties that each do (one mission file each with --export)."), None),
    ("drones", option(DRONES), DRONES.default),
    ("home", option(HOME, help="X,Y (m) where every sortie takes off and lands; default: the path's start.",
                    optional=True), None),
)
#: on every command taking --area-file (the planners with the FIELD parameter; `plan auto` declares its own)
_POLYGON = ("polygon", Annotated[str | None, typer.Option(
    "--polygon", help="Name of the polygon to plan when the --area-file holds several (KML/KMZ placemark, "
                      "GeoJSON feature or shapefile record name).")], None)
_PLAN_SCENARIO = (AREA, ALTITUDE, RANGE, EPS_S)
#: simulations, and the plans of scan planners (whose guarantee holds under these drone position errors, Eq. 3.7)
_WORLD_SCENARIO = (AREA, ALTITUDE, RANGE, EPS_S, GAMMA_D, GAMMA_H)


# the generated commands' parameters (cli/common.py; cli/secure.py builds its commands with them too)
_option, _fixed, _command = param_option, fixed_option, generated_command


def _split(kw: dict, names) -> dict:
    return {n: kw.pop(n) for n in list(names) if n in kw}


def _checked(values: dict, params) -> dict:
    """The scenario options checked against their declared constraints (one line naming the option)."""
    return {p.name: p.check(values[p.name]) for p in params if p.name in values}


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
    if fld["export"] is not None:  # an unknown suffix without --format: exit 2 before any work
        from ..field.export import format_from_suffix

        fld["export_format"] = format_from_suffix(fld["export"], fld["export_format"])
    _load_field(kw, fld["origin"], fld["heading"])
    ter = _split(kw, [o[0] for o in TERRAIN_OPTS])
    if ter.get("dem") is not None:  # issue 26: the plan over a DEM (cli/terrain.py)
        return terrain_plan_run(entry, scenario, kw, ter, fld, json_, out, plot)
    home = None
    if fld["battery_m"] is not None or fld["drones"] > 1:
        from ..workflows.catalog import parse_home

        home = parse_home(fld["home"])
    rep = plan_run(entry, PlanRequest(scenario, kw, battery_m=fld["battery_m"], drones=fld["drones"], home=home,
                                      require_battery=fld["require_battery"], export=fld["export"],
                                      origin=fld["origin"], heading=fld["heading"],
                                      export_format=fld["export_format"]))
    payload, written = rep.payload, list(rep.written)
    payload["terrain"] = FLAT_STATEMENT
    if out is not None:
        written.append(write_json(out, payload))
    if plot is not None:
        from ..plotting import save_plan_plot

        written.append(save_plan_plot(rep.plan, plot))
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        print_table(f"{entry.title} ({entry.section})", ["quantity", "value"],
                    entry.plan_rows(payload) + _field_rows(payload)
                    + ([("where", rep.where.summary())] if rep.where is not None else [])
                    + [("independent check", f"passed on {rep.check.samples} points"), ("flight", rep.verdict)])
        if rep.sorties is not None:
            print_sorties(payload["sorties"])
    if not rep.battery_ok:
        from .output import err_console

        err_console.print(f"warning: {rep.verdict}", highlight=False)
    if rep.where is not None and rep.where.swap_warning():
        from .output import err_console

        err_console.print(f"warning: {rep.where.swap_warning()}", highlight=False, soft_wrap=True)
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


def _simulate_run(entry: PlannerEntry, kw: dict) -> None:
    json_, out, plot, log_out = kw.pop("json_"), kw.pop("out"), kw.pop("plot"), kw.pop("log_out")
    raw_log_out = kw.pop("raw_log_out")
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
    ter = _split(kw, [o[0] for o in SIM_TERRAIN_OPTS])
    if ter.get("dem") is not None:  # issue 26: missions over a DEM (cli/terrain.py)
        return terrain_simulate_run(entry, world, kw, ter, camp, json_, out)
    rep = simulate_run(entry, CampaignRequest(world, kw, sim, camp["nodes"], camp["missions"], camp["seed"],
                                              camp["deployment"], camp["cell"], fixed, log_out),
                       progress=progress(not json_))
    s, results, written = rep.payload, rep.results, list(rep.written)
    s["terrain"] = FLAT_STATEMENT
    if raw_log_out is not None:
        from ..flightlog.simulate import raw_logs_of

        written += raw_logs_of(rep.plan, world, results[0].nodes, camp["seed"], raw_log_out)
    if out is not None:
        from ..viewer import mission_results_payload

        worst = rep.worst
        written.append(write_json(out, {**s, "mission_results": {**mission_results_payload(results[worst]),
                                                                 "mission": worst}}))
    if plot is not None:
        written.append(_plot_worst(entry, rep.plan, results, plot))
    if json_:
        emit_json({**s, "files": [str(p) for p in written]})
    else:
        _print_campaign(entry, s)
    report_written(written)
    if rep.failure is not None:   # the outputs are written; the exit code says the campaign failed
        from ..exceptions import InfeasibleError

        raise InfeasibleError(rep.failure, constraint="step limit")


def _plot_worst(entry, plan, results, path: Path) -> Path:
    from ..plotting import save_plan_plot

    worst = worst_mission(results)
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
    from ..workflows.compare import compare_planners, guard_comparison, save_comparison_plot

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
    terrain = _compare_terrain(kw.pop("dem"), kw.pop("dem_accuracy"), kw.pop("terrain_mode"), kw.pop("origin"))
    guard_comparison([e.name for e in entries], scenario, params, n_nodes, camp["missions"])
    summary = compare_planners([e.name for e in entries], scenario, params, n_nodes=camp["nodes"],
                               missions=camp["missions"], seed=camp["seed"],
                               sim_options={"omni": {"p_hat_err": p_hat_err}} if p_hat_err else None,
                               deployment=camp["deployment"], cell=camp["cell"], fixed_nodes=fixed,
                               progress=progress(not json_), terrain=terrain)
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
        typer.echo(f"terrain: {summary['terrain']}"
                   + "".join(f"; {e.name.upper()} flies {summary[e.name]['terrain']['mode']} (design altitude "
                             f"{summary[e.name]['terrain']['h_design_m']:.1f} m)" for e in entries
                             if isinstance(summary[e.name].get("terrain"), dict)) + ".")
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


def _compare_terrain(dem, accuracy, mode, origin):
    """``compare --dem``'s request (:class:`skyloc.workflows.terrain.TerrainRequest`), or None."""
    if dem is None:
        if accuracy is not None or mode != TERRAIN_MODE.default or origin is not None:
            raise ParameterError("--dem-accuracy, --terrain-mode and --origin go with --dem: give the DEM too, or "
                                 "drop them.")
        return None
    if origin is None:
        raise ParameterError("--dem needs --origin LAT,LON (where the area's corner (0, 0) is on the DEM).")
    from ..field.geodesy import LocalFrame
    from ..workflows.terrain import TerrainRequest

    return TerrainRequest(Path(dem), LocalFrame.parse(origin, 90.0), accuracy, mode)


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
                       + [_fixed(*o) for o in (TERRAIN_OPTS if entry.name in TERRAIN_PLANNERS else ())]
                       + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT)])
        groups["plan"].command(entry.name)(_command(
            lambda e=entry, **kw: _plan_run(e, kw), plan_params,
            f"{entry.title} ({entry.section}): the plan, its guarantee and the independent check."))
        if entry.simulate is not None:
            sim_params = ([_option(p) for p in _WORLD_SCENARIO] + mine + [_option(p) for p in entry.sim_params]
                          + [_fixed(*c) for c in _CAMPAIGN]
                          + [_fixed(*o) for o in (SIM_TERRAIN_OPTS if entry.name in TERRAIN_PLANNERS else ())]
                          + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT), _fixed(*_LOG_OUT),
                             _fixed(*_RAW_LOG_OUT)])
            groups["simulate"].command(entry.name)(_command(
                lambda e=entry, **kw: _simulate_run(e, kw), sim_params,
                f"Simulate {entry.name.upper()} missions ({entry.section}) on random deployments: "
                "worst error per mission, mean and 95 % CI."))

    compare_params = ([_option(p) for p in (*_PLAN_SCENARIO, PRECISION, IW, EntryParam.p_hat_err)]
                      + [_fixed(*c) for c in _CAMPAIGN]
                      + [_fixed("dem", option(DEM, help="Ground elevation (any raster rasterio reads): OMNI and DIR "
                                                        "are planned and flown over it; needs --origin."), None),
                         _option(DEM_ACCURACY), _option(TERRAIN_MODE),
                         _fixed("origin", option(ORIGIN, help="With --dem: LAT,LON of the area's corner (0, 0) on "
                                                              "the DEM."), None)]
                      + [_fixed(*_JSON), _fixed(*_OUT), _fixed(*_PLOT)])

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
