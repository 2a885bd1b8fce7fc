"""``skyloc plan auto``: the mission with the shortest flight time that keeps the guarantee.

Searches algorithm x I_w x altitude (:func:`skyloc.planning.auto.plan_auto`), prints the winner, its
independent check and its Monte Carlo verification, and the runners-up with why they lost; ``--out``
writes the winning plan in the layout of ``skyloc plan NAME --out`` (loadable with ``Plan.load``),
with the search under ``auto``. A request no configuration can meet exits 2 with the reason.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..planning.params import AREA, EPS_S, GAMMA_D, GAMMA_H, PRECISION, RANGE
from ..planning.registry import Param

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
    "antenna_switch_s": Param("antenna_switch_s", "--antenna-switch-s", float, None, "Antenna switch.", "s", ge=0,
                              le=60),
    "endurance_s": Param("endurance_s", "--endurance", float, None, "Endurance.", "s", gt=0, le=1e6),
    "battery_reserve": Param("battery_reserve", "--reserve", float, None, "Reserve.", "", ge=0, lt=1),
}

#: The scenario's options are the registry's (same constraints and messages as ``plan omni|dir``).
_P = {
    "area": AREA, "precision": PRECISION, "r": RANGE, "eps_s": EPS_S, "gamma_d": GAMMA_D, "gamma_h": GAMMA_H,
    "h_lo": Param("h_lo", "--altitude-min", float, 15.0, "Lowest altitude allowed (m).", "m", ge=0, le=1e4),
    "h_hi": Param("h_hi", "--altitude-max", float, 30.0, "Highest altitude allowed (m).", "m", ge=0, le=1e4),
    "iw_min": Param("iw_min", "--iw-min", float, 1.0, "Smallest I_w (m).", "m", gt=0, le=1e4),
    "iw_max": Param("iw_max", "--iw-max", float, None, "Largest I_w (m).", "m", gt=0, le=1e4),
    "drones": Param("drones", "--drones", int, 1, "Drones flying at once.", ge=1, le=1000),
    "battery_m": Param("battery_m", "--battery-m", float, None, "Distance per charge (m).", "m", gt=0, le=1e7),
    "verify": Param("verify", "--verify", int, 5, "Monte Carlo missions.", ge=1, le=10000),
    "verify_nodes": Param("verify_nodes", "--verify-nodes", int, 100, "Nodes per mission.", ge=1, le=100000),
    "seed": Param("seed", "--seed", int, 0, "Master seed.", ge=0),
    "search_seconds": Param("search_seconds", "--search-seconds", float, 5.0, "Search budget (s).", "s", gt=0,
                            le=3600),
}


def _home(text: str):
    from ..planning.catalog import parse_home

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


def _run(area, precision, r, eps_s, gamma_d, gamma_h, h_lo, h_hi, antennas, iw_min, iw_max, drones, battery_m,
         home, verify, verify_nodes, seed, drone_values, json_, out, area_file=None, origin=None, heading=None,
         search_seconds=5.0) -> None:
    from .._io import check_writable
    from ..planning.auto import plan_auto
    from ..scenario import Area
    from .output import emit_json, report_written, settings, write_json
    from .planners import plan_payload

    if out is not None:
        check_writable(out, "--out")
    v = {k: _P[k].check(val) for k, val in dict(area=area, precision=precision, r=r, eps_s=eps_s, gamma_d=gamma_d,
                                                 gamma_h=gamma_h, h_lo=h_lo, h_hi=h_hi, iw_min=iw_min,
                                                 iw_max=iw_max, drones=drones, battery_m=battery_m, verify=verify,
                                                 verify_nodes=verify_nodes, seed=seed,
                                                 search_seconds=search_seconds).items()}
    field = None
    if area_file is not None:  # the same reading as `skyloc plan omni|dir --area-file`
        from .planners import _load_field

        kw = {"field": area_file}
        _load_field(kw, origin, heading)
        field = kw["field"]
    say = _progress(json_ or settings.quiet)
    res = plan_auto(Area.parse(v["area"]), v["precision"], v["r"], v["eps_s"], v["gamma_d"], v["gamma_h"],
                    (v["h_lo"], v["h_hi"]), antennas, _drone(drone_values), v["iw_min"], v["iw_max"], v["verify"],
                    v["verify_nodes"], v["seed"], drones=v["drones"], battery_m=v["battery_m"], home=_home(home),
                    field=field, search_seconds=v["search_seconds"], progress=say)
    payload = res.to_dict()
    written = []
    if out is not None:
        written.append(write_json(out, {**plan_payload(res.entry, res.plan, res.check), "auto": payload}))
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        _print(res)
    report_written(written)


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
    """Add ``plan auto`` to the ``plan`` group."""

    @groups["plan"].command("auto")
    def auto(
        area: Annotated[str, typer.Option("--area", help="Deployment area QXxQY in metres.")] = "500x500",
        area_file: Annotated[Optional[Path], typer.Option(
            "--area-file", help="Field polygon (GeoJSON or KML, WGS84, holes allowed) instead of --area.")] = None,
        origin: Annotated[Optional[str], typer.Option(
            "--origin", help="LAT,LON[,ALT_AMSL] of the local origin (0, 0), for --area-file.")] = None,
        heading: Annotated[Optional[float], typer.Option(
            "--heading", help="Compass bearing of the local x axis, degrees [default: 90, x east].")] = None,
        precision: Annotated[float, typer.Option("--precision", help="Required precision eps_L (m).")] = 0.3,
        range_: Annotated[float, typer.Option("--range", "-r", help="Communication range r (m).")] = 150.0,
        eps_s: Annotated[float, typer.Option("--eps-s", help="Instrumental slant precision eps_s (m).")] = 0.10,
        gamma_d: Annotated[float, typer.Option("--gamma-d", help="Rolling (GPS) precision gamma_d (m).")] = 0.0,
        gamma_h: Annotated[float, typer.Option("--gamma-h", help="Altitude precision gamma_h (m).")] = 0.0,
        altitude_min: Annotated[float, typer.Option("--altitude-min", help="Lowest altitude allowed (m).")] = 15.0,
        altitude_max: Annotated[float, typer.Option("--altitude-max", help="Highest altitude allowed (m).")] = 30.0,
        antennas: Annotated[str, typer.Option("--antennas", help="omni, dir or both: the algorithms that may fly.")
                            ] = "both",
        iw_min: Annotated[float, typer.Option("--iw-min", help="Smallest inter-waypoint distance I_w (m).")] = 1.0,
        iw_max: Annotated[Optional[float], typer.Option("--iw-max", help="Largest I_w (m) [default: d_max/2].")
                          ] = None,
        drones: Annotated[int, typer.Option("--drones", help="Drones flying at once (makespan).")] = 1,
        battery_m: Annotated[Optional[float], typer.Option(
            "--battery-m", help="Distance per charge (m) [default: the flight model: endurance, reserve].")] = None,
        home: Annotated[str, typer.Option("--home", help="Take-off point of the sorties: auto, start, center or X,Y.")
                        ] = "auto",
        verify: Annotated[int, typer.Option("--verify", help="Monte Carlo missions the winner must pass.")] = 5,
        verify_nodes: Annotated[int, typer.Option("--verify-nodes", help="Nodes per verification mission.")] = 100,
        seed: Annotated[int, typer.Option("--seed", help="Master seed of the verification missions.")] = 0,
        search_seconds: Annotated[float, typer.Option(
            "--search-seconds", help="Time budget of the search on the cheap designs (s).")] = 5.0,
        speed: Annotated[Optional[float], typer.Option("--speed", help="Cruise speed (m/s) [default: 7].")] = None,
        accel: Annotated[Optional[float], typer.Option("--accel", help="Acceleration (m/s^2) [default: 2.5].")] = None,
        climb_rate: Annotated[Optional[float], typer.Option("--climb-rate", help="Climb rate (m/s) [default: 5].")
                              ] = None,
        descent_rate: Annotated[Optional[float], typer.Option(
            "--descent-rate", help="Descent rate (m/s) [default: 3].")] = None,
        takeoff_s: Annotated[Optional[float], typer.Option("--takeoff-s", help="Take-off time (s) [default: 5].")
                             ] = None,
        landing_s: Annotated[Optional[float], typer.Option("--landing-s", help="Landing time (s) [default: 5].")
                             ] = None,
        antenna_switch_s: Annotated[Optional[float], typer.Option(
            "--antenna-switch-s", help="DIR: hover seconds per antenna orientation at a waypoint (a drone that "
                                       "turns one antenna: 0.5) [default: 0, an antenna array].")] = None,
        endurance: Annotated[Optional[float], typer.Option("--endurance", help="Battery endurance (s) [default: 1800].")
                             ] = None,
        reserve: Annotated[Optional[float], typer.Option("--reserve", help="Endurance fraction in reserve [default: 0.2].")
                           ] = None,
        json_: Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")] = False,
        out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Write the winning plan (JSON) to this file.")
                       ] = None,
    ) -> None:
        """Search algorithm x I_w x altitude for the mission with the shortest flight time that keeps the
        guarantee (with GPS errors); verified by the independent checker and Monte Carlo missions."""
        dv = dict(cruise_speed=speed, accel=accel, climb_rate=climb_rate, descent_rate=descent_rate,
                  takeoff_s=takeoff_s, landing_s=landing_s, antenna_switch_s=antenna_switch_s,
                  endurance_s=endurance, battery_reserve=reserve)
        _run(area, precision, range_, eps_s, gamma_d, gamma_h, altitude_min, altitude_max, antennas, iw_min, iw_max,
             drones, battery_m, home, verify, verify_nodes, seed, dv, json_, out, area_file, origin, heading,
             search_seconds)
