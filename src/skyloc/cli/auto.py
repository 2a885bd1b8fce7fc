"""``skyloc plan auto``: the mission with the shortest flight time that keeps the guarantee.

Searches algorithm x I_w x altitude (:func:`skyloc.workflows.auto.plan_auto`), prints the winner, its
independent check and its Monte Carlo verification, and the runners-up with why they lost; ``--out``
writes the winning plan in the layout of ``skyloc plan NAME --out`` (loadable with ``Plan.load``),
with the search under ``auto``. A request no configuration can meet exits 2 with the reason.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated, Any

import typer

from ..planning.contract import Param
from ..planning.params import (
    AREA,
    BATTERY_M,
    DEM,
    DEM_ACCURACY,
    DRONES,
    EPS_S,
    GAMMA_D,
    GAMMA_H,
    HEADING,
    HOME,
    ORIGIN,
    PRECISION,
    RANGE,
    SEED,
    TERRAIN_MODE,
)
from .choices import completer
from .common import option

__all__ = ["register", "DRONE_OPTIONS"]

#: Flight-model options of :class:`~skyloc.scenario.Drone`, declared once (validation and messages); the
#: upper bounds refuse typos (a 1e300 m/s drone), not real drones.
DRONE_OPTIONS = {
    "cruise_speed": Param("cruise_speed", "--speed", float, None, "Cruise speed.", "m/s", gt=0, le=100),
    "accel": Param("accel", "--accel", float, None, "Acceleration.", "m/s^2", gt=0, le=100),
    "climb_rate": Param("climb_rate", "--climb-rate", float, None, "Climb rate.", "m/s", gt=0, le=100),
    "descent_rate": Param("descent_rate", "--descent-rate", float, None, "Descent rate.", "m/s", gt=0, le=100),
    "takeoff_s": Param("takeoff_s", "--takeoff-s", float, None, "Take-off time.", "s", ge=0, le=3600),
    "landing_s": Param("landing_s", "--landing-s", float, None, "Landing time.", "s", ge=0, le=3600),
    "antenna_switch_s": Param("antenna_switch_s", "--antenna-switch-s", float, None,
                              "DIR: hover seconds per antenna orientation at a waypoint (a drone that turns one "
                              "antenna: 0.5; 0: an antenna array).", "s", ge=0, le=60),
    "endurance_s": Param("endurance_s", "--endurance", float, None, "Battery endurance.", "s", gt=0, le=1e6),
    "battery_reserve": Param("battery_reserve", "--reserve", float, None, "Endurance fraction in reserve.", "", ge=0,
                             lt=1),
}

#: The options of ``plan auto``: the shared ones are :mod:`skyloc.planning.params`' (same names, bounds and
#: messages as ``plan omni|dir``), the search's own are declared here, once.
_P = {
    "area": AREA, "precision": PRECISION, "r": RANGE, "eps_s": EPS_S, "gamma_d": GAMMA_D, "gamma_h": GAMMA_H,
    "h_lo": Param("h_lo", "--altitude-min", float, 15.0, "Lowest altitude allowed (m).", "m", ge=0, le=1e4),
    "h_hi": Param("h_hi", "--altitude-max", float, 30.0, "Highest altitude allowed (m).", "m", ge=0, le=1e4),
    "iw_min": Param("iw_min", "--iw-min", float, 1.0, "Smallest inter-waypoint distance I_w (m).", "m", gt=0,
                    le=1e4),
    "iw_max": Param("iw_max", "--iw-max", float, None, "Largest I_w (m); default d_max / 2.", "m", gt=0, le=1e4),
    "drones": DRONES,
    "battery_m": BATTERY_M,
    "verify": Param("verify", "--verify", int, 5, "Monte Carlo missions the winner must pass.", ge=1, le=10000),
    "verify_nodes": Param("verify_nodes", "--verify-nodes", int, 100, "Nodes per verification mission.", ge=1,
                          le=100000),
    "seed": SEED,
    "search_seconds": Param("search_seconds", "--search-seconds", float, 5.0,
                            "Time budget of the search on the cheap designs (s).", "s", gt=0, le=3600),
}
#: Help of the shared options where ``plan auto`` gives them a meaning of its own.
_HELP = {
    "battery_m": "Distance per charge (m); default: the flight model's (endurance, reserve).",
    "drones": "Drones flying at once (makespan).",
    "seed": "Master seed of the verification missions.",
}


def _home(text: str):
    from ..workflows.catalog import parse_home

    t = str(text).strip().lower()
    if t in ("auto", "start", "center", "centre"):
        return t
    return parse_home(text)


def _drone(values: dict):
    """The default drone with the flight-model options the user gave."""
    from dataclasses import replace

    from ..scenario import Drone

    given = {f: DRONE_OPTIONS[f].check(v) for f, v in values.items() if v is not None}
    return replace(Drone(), **given)


def _progress(quiet: bool, every: float | None = None):
    """One-line progress on stderr: at once on a terminal, else only once the work has lasted ``every``
    seconds (default ``settings.every``, as :func:`skyloc.cli.output.progress` does)."""
    import time

    from .output import err_console, progress_line, settings

    if quiet:
        return lambda m: None
    t0 = time.monotonic()
    gap = settings.every if every is None else every

    def say(msg: str) -> None:
        if err_console.is_terminal:
            err_console.print(msg, highlight=False, soft_wrap=True)
        elif time.monotonic() - t0 >= gap:
            progress_line(msg)

    return say


def _run(kw: dict) -> None:
    from dataclasses import replace

    from .._io import check_writable
    from ..scenario import Area
    from ..workflows.auto import AutoRequest, plan_auto
    from .output import emit_json, report_written, settings, write_json
    from .planners import plan_payload

    json_, out = kw.pop("json_"), kw.pop("out")
    if out is not None:
        check_writable(out, "--out")
    v = {k: _P[k].check(kw.pop(k)) for k in _P}  # (each was checked while parsing; None stays None)
    field = None
    area_file, origin, heading = kw.pop("area_file"), kw.pop("origin"), kw.pop("heading")
    polygon = kw.pop("polygon")
    if polygon is not None and area_file is None:
        from ..exceptions import ParameterError

        raise ParameterError(f"--polygon {polygon!r} names a polygon of an --area-file: give the --area-file too.")
    if area_file is not None:  # the same reading as `skyloc plan omni|dir --area-file`
        from .planners import _load_field

        fkw = {"field": area_file, "polygon": polygon}
        _load_field(fkw, origin, heading)
        field = fkw["field"]
    terrain = _terrain(kw.pop("dem"), kw.pop("dem_accuracy"), kw.pop("terrain_mode"), origin, heading)
    antennas, home = kw.pop("antennas"), kw.pop("home")
    drone = _drone({f: kw.pop(f) for f in DRONE_OPTIONS})
    say = _progress(json_ or settings.quiet)
    req = AutoRequest(area=Area.parse(v["area"]), altitude=(v.pop("h_lo"), v.pop("h_hi")), antennas=antennas,
                      drone=drone, home=_home(home), field=field, terrain=terrain)
    req = replace(req, **{k: val for k, val in v.items() if k != "area"})
    res = plan_auto(req, progress=say)
    payload = res.to_dict()  # its "terrain": the DEM plan's, or the flat-ground statement
    written = []
    if out is not None:
        written.append(write_json(out, {**plan_payload(res.entry, res.plan, res.check), "auto": payload}))
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        _print(res)
    report_written(written)


def _terrain(dem, accuracy, mode, origin, heading):
    """The ``--dem`` request (:class:`skyloc.workflows.terrain.TerrainRequest`), or None."""
    from ..exceptions import ParameterError

    if dem is None:
        if accuracy is not None or mode != TERRAIN_MODE.default:
            raise ParameterError("--dem-accuracy and --terrain-mode go with --dem: give the DEM too, or drop them.")
        return None
    if origin is None:
        raise ParameterError("--dem needs --origin LAT,LON (where the area's corner (0, 0) is on the DEM).")
    from ..field.geodesy import LocalFrame
    from ..workflows.terrain import TerrainRequest

    return TerrainRequest(Path(dem), LocalFrame.parse(origin, 90.0 if heading is None else heading), accuracy, mode)


def _print(res) -> None:
    from .output import print_table

    w, p, ver, sp = res.winner, res.plan, res.verification, res.sorties
    rows = [("algorithm", w.algorithm.upper()), ("altitude h", f"{w.h:g} m"), ("I_w", f"{w.i_w:g} m"),
            ("d_min", f"{p.guarantee.d_min:.2f} m"), ("guarantee eps_L", f"{p.guarantee.precision:g} m"),
            ("path length", f"{p.length / 1000:.2f} km"), ("flight time (one sortie)",
                                                           f"{res.estimate.flight_time_s:.0f} s "
                                                           f"({res.estimate.flight_time_s / 60:.1f} min)")]
    if len(sp) > 1:
        rows += [("sorties", f"{len(sp)} ({sp.method}; home {sp.home[0]:.0f}, {sp.home[1]:.0f} m)"),
                 ("total length", f"{sp.total_length_m / 1000:.2f} km"),
                 ("mission time", f"{w.mission_time_s:.0f} s ({w.mission_time_s / 3600:.2f} h)"
                  + (f", makespan of {sp.drones} drones" if sp.drones > 1 else ""))]
    else:
        rows.append(("battery", "one sortie"))
    if res.terrain is not None:
        t = res.terrain.to_dict()
        rows += [("over the DEM", f"{t['mode']}: design altitude {t['h_design_m']:.1f} m (worst relative height), "
                                  f"AMSL {t['altitude_amsl_min_m']:.1f} .. {t['altitude_amsl_max_m']:.1f} m, "
                                  f"3-D path {t['path_length_3d_m'] / 1000:.2f} km"),
                 ("terrain", t["terrain"])]
    else:
        from ..field.terrain import FLAT_STATEMENT

        rows.append(("terrain", FLAT_STATEMENT))
    rows += [("independent check", f"passed on {res.check.samples} points"),
             ("Monte Carlo", f"{ver['missions']} missions x {ver['nodes_per_mission']} nodes: {ver['summary']}"),
             ("search", f"{res.search['evaluations']} designs, {res.search['seconds']:.1f} s")]
    print_table("plan auto: the shortest mission that keeps the guarantee", ["quantity", "value"], rows)
    rr = [(c.algorithm.upper(), f"{c.h:.3g}", f"{c.i_w:.3g}", "" if c.d_min is None else f"{c.d_min:.2f}",
           "" if c.flight_time_s is None else f"{c.flight_time_s:.0f}", c.status, _short(c))
          for c in res.runners_up[:MAX_ROWS]]
    print_table("runners-up and why they lost (all of them in --json)",
                ["algorithm", "h (m)", "I_w (m)", "d_min (m)", "flight (s)", "verdict", "why"], rr)


#: Runners-up printed in the table (``--json`` lists every one).
MAX_ROWS = 14


def _short(c) -> str:
    """The reason in a table cell: the failing constraint of an infeasible design, else the reason."""
    if c.status == "infeasible" and c.constraint:
        return f"{c.constraint} fails"
    return c.why


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``plan auto`` to the ``plan`` group (its options generated from their declarations)."""
    from ..scenario import Drone


    def kw_only(name: str, ann: Any, default: Any) -> inspect.Parameter:
        return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=ann)

    shared = [kw_only(k, option(p, help=_HELP.get(k)), p.default) for k, p in _P.items()]
    drone_defaults = Drone()
    flight = [kw_only(f, option(p, help=f"{p.help[:-1]}; the flight model's default: {getattr(drone_defaults, f):g}"
                                          f"{' ' + p.unit if p.unit else ''}."), None)
              for f, p in DRONE_OPTIONS.items()]
    params = [
        shared[0],
        kw_only("area_file", Annotated[Path | None, typer.Option(
            "--area-file", help="Field polygon (GeoJSON, KML/KMZ or ESRI Shapefile; holes allowed) instead of "
                                "--area.")], None),
        kw_only("origin", option(ORIGIN, help="LAT,LON[,ALT_AMSL] of the local origin (0, 0), for --area-file "
                                              "and --dem."), None),
        kw_only("heading", option(HEADING, help="Compass bearing of the local x axis, degrees; default 90 (x east)."),
                None),
        kw_only("polygon", Annotated[str | None, typer.Option(
            "--polygon", help="Name of the polygon to plan when the --area-file holds several.")], None),
        *shared[1:],
        kw_only("antennas", Annotated[str, typer.Option(
            "--antennas", autocompletion=completer(("omni", "dir", "both")),
            help="omni, dir or both: the algorithms that may fly.")], "both"),
        kw_only("home", option(HOME, help="Take-off point of the sorties: auto, start, center or X,Y."), "auto"),
        kw_only("dem", option(DEM, help="Ground elevation (any raster rasterio reads): the best designs are planned "
                                        "over it (the altitudes become the clearance); needs --origin."), None),
        kw_only("dem_accuracy", option(DEM_ACCURACY), None),
        kw_only("terrain_mode", option(TERRAIN_MODE), TERRAIN_MODE.default),
        *flight,
        kw_only("json_", Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")], False),
        kw_only("out", Annotated[Path | None, typer.Option(
            "--out", "-o", help="Write the winning plan (JSON) to this file.")], None),
    ]

    def auto(**kw: Any) -> None:
        _run(kw)

    auto.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    auto.__doc__ = ("Search algorithm x I_w x altitude for the mission with the shortest flight time that keeps the "
                    "guarantee (with GPS errors); verified by the independent checker and Monte Carlo missions.")
    groups["plan"].command("auto")(auto)
