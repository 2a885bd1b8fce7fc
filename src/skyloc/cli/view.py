"""``skyloc view PLAN.json``: the mission in a browser, one self-contained HTML file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import JsonOpt
from .output import emit_json, report_written

__all__ = ["register", "view_cmd"]


def view_cmd(
    plan_file: Annotated[Path, typer.Argument(help="A plan JSON written by `skyloc plan ... --out`.")],
    results: Annotated[Path | None, typer.Option(
        "--results", help="SIM.json of `skyloc simulate ... --out` (nodes, estimates, bounds, reasons).")] = None,
    positions: Annotated[Path | None, typer.Option(
        "--positions", help="positions.csv of `skyloc localize ... -o`.")] = None,
    nodes_file: Annotated[Path | None, typer.Option(
        "--nodes-file", help="True node positions: node,x,y (matched by id) or x,y.")] = None,
    mission: Annotated[int, typer.Option("--mission", help="Which mission of a SIM.json holding several.")] = 0,
    out: Annotated[Path, typer.Option("--out", "-o", help="HTML file to write.")] = Path("mission.html"),
    origin: Annotated[str | None, typer.Option(
        "--origin", help="LAT,LON of the plan's (0, 0), for the north arrow and the lat/lon readout "
                         "[default: the plan's own, when planned from a map].")] = None,
    heading: Annotated[float | None, typer.Option(
        "--heading", help="Compass bearing of the plan's x axis with --origin [default: 90, x east].")] = None,
    json_: JsonOpt = False,
) -> None:
    """Write the plan (area, path, waypoints) and a mission's nodes, estimates and error circles as HTML."""
    from .._io import check_writable
    from ..exceptions import ParameterError
    from ..planning.plan import Plan
    from ..viewer import read_positions, read_results, read_truth_nodes, write_mission_html

    check_writable(out, "--out", (".html", ".htm"))
    if results is not None and positions is not None:
        raise ParameterError("Give --results or --positions, not both.")
    plan = Plan.load(plan_file)
    kw: dict = {}
    if results is not None:
        kw = read_results(results, mission)
    elif positions is not None:
        kw = read_positions(positions)
    if nodes_file is not None:
        kw["nodes"] = read_truth_nodes(nodes_file, kw.get("ids") if positions is not None else None)
        if results is None and positions is None:
            kw["ids"] = None
    frame = None
    if origin is not None or heading is not None:
        from ..planning.params import HEADING
        from .export import resolve_frame

        heading = HEADING.check(heading)
        if origin is None and plan.params.get("frame") is None:
            raise ParameterError("--heading needs --origin LAT,LON: the plan was not planned from a map.")
        frame = resolve_frame(plan, origin, heading)
    carried = _carried_flight_time(plan_file)
    if carried is not None:
        kw["summary"] = {**kw.get("summary", {}), "flight_time_s": carried}
    path = write_mission_html(out, plan, frame=frame, **kw)
    if json_:
        n = (len(kw["reasons"]) if kw.get("reasons") is not None
             else len(kw["nodes"]) if kw.get("nodes") is not None else 0)
        emit_json({"html": str(path), "algorithm": plan.algorithm, "waypoints": plan.n_waypoints, "nodes": n,
                   "files": [str(path)]})
    report_written([path])


def _carried_flight_time(plan_file: Path) -> float | None:
    """``flight_time_s`` of a plan file written by ``skyloc plan NAME --out`` (the loaded Plan drops it)."""
    import json
    import math

    try:
        v = json.loads(Path(plan_file).read_text(encoding="utf-8")).get("flight_time_s")
    except (OSError, ValueError, AttributeError):
        return None
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 else None


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``skyloc view``."""
    app.command("view")(view_cmd)
