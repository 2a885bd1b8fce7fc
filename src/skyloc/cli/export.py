"""CLI of mission export: ``skyloc export PLAN.json --origin LAT,LON[,ALT] -o FILE``.

Prints the altitude frame (relative to home or AMSL, with the MAVLink frame number), the file
written, the flight time and the battery verdict; warnings go to stderr. Bad input (origin
missing, AMSL without the origin's altitude, not a skyloc plan, lat/lon out of range, battery
short with ``--require-battery``) is a :class:`~skyloc.exceptions.SkylocError`: one line, exit 2,
nothing written (cli/main.py).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Literal

import typer

from ..planning.params import HEADING, ORIGIN
from ..workflows.run import resolve_frame
from .common import JsonOpt, option
from .output import emit_json, err_console

__all__ = ["register", "resolve_frame"]

OriginOpt = option(ORIGIN, help="LAT,LON[,ALT_AMSL] of the plan's local origin (0, 0): degrees WGS84, metres above "
                                 "sea level.")
HeadingOpt = option(HEADING, help="Compass bearing of the plan's x axis, degrees clockwise from north; default 90 "
                                  "(x east).")
FormatOpt = Annotated[
    Literal["qgc", "wpl", "kml", "geojson", "csv"] | None,  # field.export.FORMATS (tests/test_cli_choices.py)
    typer.Option("--format", case_sensitive=False, help="Mission file format [default: from the suffix of -o]."),
]
FirmwareOpt = Annotated[
    Literal["px4", "ardupilot"],  # field.mavlink.FIRMWARES
    typer.Option("--firmware", case_sensitive=False, help="Autopilot firmware (QGC firmwareType 12 / 3)."),
]
AltFrameOpt = Annotated[
    Literal["relative", "amsl", "terrain"],  # field.mavlink.ALTITUDE_FRAMES + TERRAIN_FRAME
    typer.Option(
        "--altitude-frame", case_sensitive=False,
        help="relative (to home, MAV frame 3), amsl (above sea level, frame 0; needs ALT_AMSL) or terrain "
             "(above the terrain, frame 10; only with --dem).",
    ),
]
RallyOpt = Annotated[
    list[str] | None,
    typer.Option("--rally", help="Rally point X,Y (m, the plan's local frame) in the .plan; repeat for more."),
]
FenceOpt = Annotated[
    bool, typer.Option("--fence", help="Add an inclusion geofence around the field and the route.")
]
RequireOpt = Annotated[
    bool,
    typer.Option(
        "--require-battery", help="Exit 2 (nothing written) if one battery does not suffice."
    ),
]
HoverOpt = Annotated[
    float | None,
    typer.Option(
        "--hover",
        help="Hold (s) at each ranging waypoint [default: DIR 6 antenna switches, OMNI 0].",
    ),
]
SpeedOpt = Annotated[
    float | None,
    typer.Option("--speed", help="Mission ground speed (m/s) [default: the drone's]."),
]
EnduranceOpt = Annotated[
    float | None, typer.Option("--endurance", help="Battery endurance (s) [default: 1800].")
]
MaxItemsOpt = Annotated[
    int | None,
    typer.Option(
        "--max-items",
        help="Mission items the flight controller stores [default: px4 500, ardupilot 700]; a longer mission "
             "is split into files of at most this many (whole scans, each with take-off and RTL), or refused.",
    ),
]
ReserveOpt = Annotated[
    float | None,
    typer.Option("--reserve", help="Battery fraction kept in reserve [default: 0.2]."),
]


def _rally_points(values: list[str] | None) -> list[tuple[float, float]] | None:
    """``--rally X,Y`` values as (x, y) metres; a malformed one is a ParameterError naming it."""
    from ..exceptions import ParameterError

    if not values:
        return None
    out = []
    for v in values:
        try:
            x, y = (float(t) for t in v.split(","))
        except ValueError:
            raise ParameterError(f"--rally {v!r} is not X,Y in metres (e.g. --rally 10,-5).") from None
        out.append((x, y))
    return out


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``skyloc export``."""

    @app.command("export")
    def export_cmd(
        plan_file: Path = typer.Argument(
            ..., help="A skyloc plan (skyloc plan ... --out plan.json)."
        ),
        out: Path = typer.Option(..., "-o", "--output", help="Mission file to write (atomically)."),
        origin: OriginOpt = None,
        heading: HeadingOpt = None,
        fmt: FormatOpt = None,
        firmware: FirmwareOpt = "px4",
        altitude_frame: AltFrameOpt = "relative",
        fence: FenceOpt = False,
        rally: RallyOpt = None,
        require_battery: RequireOpt = False,
        hover: HoverOpt = None,
        speed: SpeedOpt = None,
        endurance: EnduranceOpt = None,
        reserve: ReserveOpt = None,
        max_items: MaxItemsOpt = None,
        json_: JsonOpt = False,
        dem: Path | None = typer.Option(None, "--dem", help="The DEM a `plan --dem` plan was made with: one "
                                                        "altitude per vertex, altitude frame amsl|relative|terrain."),
        dem_accuracy: float | None = typer.Option(None, "--dem-accuracy", min=0.0, max=100.0,
                                                  help="Vertical accuracy of the DEM (m)."),
    ) -> None:
        """Write a plan as a flyable mission (QGroundControl .plan, MAVLink WPL) or a map (KML, GeoJSON, CSV)."""
        from ..planning.mission_items import export_mission
        from ..planning.plan import Plan
        from ..scenario import Drone

        plan = Plan.load(plan_file)
        frame = resolve_frame(plan, origin, heading)
        if dem is not None:  # issue 26: a terrain plan (cli/terrain.py)
            from .terrain import terrain_export_run

            drone = Drone(**({"cruise_speed": speed} if speed is not None else {}))
            return terrain_export_run(plan_file, out, dem, dem_accuracy, frame, fmt, firmware, altitude_frame,
                                      drone, json_, max_items, hover)
        changes = {
            k: v
            for k, v in (
                ("cruise_speed", speed),
                ("endurance_s", endurance),
                ("battery_reserve", reserve),
            )
            if v is not None
        }
        drone = dataclasses.replace(Drone(h=plan.altitude), **changes)
        results, sorties = export_mission(
            plan,
            frame,
            fmt,
            out,
            max_items=max_items,
            firmware=firmware,
            altitude_frame=altitude_frame,
            fence=True if fence else None,
            drone=drone,
            hover_per_waypoint=hover,
            require_battery=require_battery,
            rally=_rally_points(rally),
        )
        res = results[0]
        if json_:
            extra = {} if sorties is None else {
                "exports": [r.to_dict() for r in results], "split": sorties.to_dict()}
            emit_json({**res.to_dict(), "n_files": len(results), **extra})
        else:
            est = res.estimate
            typer.echo(res.altitude_line())
            if sorties is not None:
                typer.echo(f"the mission holds more than {res.item_limit} items: split into {len(results)} files "
                           f"({sorties.method}; check: "
                           f"{sorties.check.constraint if sorties.check is not None else 'not run'})")
            for r in results:
                items = f", {r.n_items} mission items" if r.item_limit is not None else ""
                tail = f"; {r.estimate.summary()}" if sorties is not None else ""
                typer.echo(f"wrote {r.path} ({r.format}, {r.firmware}{items}"
                           f"{', with geofence' if r.fence else ''}){tail}")
            if sorties is None:
                typer.echo(
                    f"{plan.algorithm}: path {est.path_length_m / 1000:.2f} km, hover {est.hover_per_waypoint_s:g} s "
                    f"x {est.n_hover} waypoints, {est.n_stops} stops"
                )
                typer.echo(est.summary())
            if res.location:
                from ..field.location import FieldLocation

                typer.echo(FieldLocation(**res.location).summary())
        for w in dict.fromkeys(w for r in results for w in r.warnings):
            err_console.print(f"[yellow]warning:[/yellow] {w}", highlight=False, soft_wrap=True)
