"""``skyloc plot PLAN.json``: a PNG of any plan (area, path, waypoints, and the nodes of --nodes-file)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .._io import check_writable
from .common import JsonOpt, NodesFileOpt
from .output import emit_json, report_written

__all__ = ["plot_cmd", "register"]


def plot_cmd(
    plan_file: Annotated[Path, typer.Argument(help="A plan JSON written by `skyloc plan ... --out`.")],
    nodes_file: NodesFileOpt = None,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="PNG to write (default: beside the plan).")] = None,
    json_: JsonOpt = False,
) -> None:
    """PNG of a plan (any algorithm): area, path, waypoints, and the nodes of --nodes-file."""
    from ..planning.plan import Plan
    from ..plotting import save_plan_plot
    from ..scenario import load_deployment_csv

    target = check_writable(out if out is not None else plan_file.with_suffix(".png"), "--out", (".png",))
    plan = Plan.load(plan_file)
    pts = load_deployment_csv(nodes_file) if nodes_file is not None else None
    path = save_plan_plot(plan, target, nodes=pts)
    if json_:
        emit_json({"plot": str(path), "algorithm": plan.algorithm, "n_waypoints": plan.n_waypoints,
                   "path_length_m": plan.length, "files": [str(path)]})
    report_written([path])


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    app.command("plot")(plot_cmd)
