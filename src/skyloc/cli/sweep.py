"""``skyloc sweep PLANNER --param NAME=SPEC ...``: campaigns over a grid of parameters.

Any registered planner with a mission simulator; any of its numeric or choice parameters and the
scenario's altitude, range and eps_s. Same task store, executors and resume as ``skyloc
reproduce`` (:mod:`skyloc.experiments.sweep`). Writes ``sweep.csv``, ``sweep.parquet`` and
``sweep.png`` into ``--out``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from ..planning.params import ALTITUDE, AREA, EPS_S, MISSIONS, NODES, RANGE, SEED
from .choices import completer, simulated_planners
from .common import JsonOpt, option
from .output import emit_json, err_console, print_table, report_written
from .reproduce import (
    DaskLocalOpt,
    ForceOpt,
    JobsOpt,
    RetriesOpt,
    SchedulerFileOpt,
    SchedulerOpt,
    _check_out,
    running,
)

__all__ = ["register", "sweep"]


def sweep(
    planner: Annotated[str, typer.Argument(
        autocompletion=completer(simulated_planners),
        help="A registered planner with a simulator (omni, dir, rf, scan, ...).")],
    param: Annotated[list[str] | None, typer.Option(
        "--param", "-p", help="NAME=FIRST:LAST:STEP, NAME=v1,v2,... or NAME=v; a planner parameter (precision, iw, "
                              "...) or altitude, range, eps_s. Repeat for a grid.")] = None,
    nodes: option(NODES) = NODES.default,
    missions: option(MISSIONS, help="Missions (deployments) per point.") = MISSIONS.default,
    seed: option(SEED, help="Master seed: every point flies the same deployments.") = 0,
    area: option(AREA) = AREA.default,
    altitude: option(ALTITUDE, help="Flight altitude h (m), unless swept.") = ALTITUDE.default,
    range_: option(RANGE, help="Communication range r (m), unless swept.") = RANGE.default,
    eps_s: option(EPS_S, help="Instrumental slant precision eps_s (m), unless swept.") = EPS_S.default,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Folder of the table, plot and task store "
                                             "(default: results/sweep-PLANNER).")] = None,
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    scheduler_file: SchedulerFileOpt = None,
    retries: RetriesOpt = None,
    dask_local: DaskLocalOpt = False,
    force: ForceOpt = False,
    json_: JsonOpt = False,
) -> None:
    """Sweep planner and scenario parameters: one campaign per grid point, a table (CSV, Parquet) and a plot."""
    import pandas as pd

    from .._io import atomic_output
    from ..experiments.runner import Grid, run_grids
    from ..experiments.sweep import plot_sweep, sweep_axes, sweep_points, sweep_rows, sweep_tasks
    from ..scenario import Area
    from ..workflows.registry import get_planner, planner_names

    entry = get_planner(planner.lower())
    if entry.simulate is None:
        can = [n for n in planner_names() if get_planner(n).simulate is not None]
        from ..exceptions import ParameterError

        raise ParameterError(f"Planner {entry.name!r} has no mission simulator to sweep; choose from {', '.join(can)}.")
    a = Area.parse(area)
    base = {"qx": float(a.qx), "qy": float(a.qy), "r": RANGE.check(range_), "eps_s": EPS_S.check(eps_s),
            "h": ALTITUDE.check(altitude)}
    axes = sweep_axes(entry, param or [])
    points = sweep_points(axes, base, {})
    out = Path(out) if out is not None else Path("results") / f"sweep-{entry.name}"
    _check_out(out)
    tasks = sweep_tasks(entry.name, points, nodes, missions, seed)
    t0 = time.perf_counter()
    holder: dict = {}

    def done(results):
        holder["rows"] = sweep_rows(entry.name, points, nodes, missions, seed, results)

    grid = Grid(f"sweep:{entry.name}", tasks, done)
    what = f"{len(points)} points x {missions} missions of {nodes} nodes ({len(tasks)} tasks)"
    with running(jobs, scheduler, dask_local, what, out, json_, scheduler_file=scheduler_file,
                 retries=retries) as (executor, progress):
        run_grids([grid], out, seed, executor, force, progress, lock_label=f"skyloc sweep {entry.name}")
    rows = holder["rows"]
    df = pd.DataFrame(rows)
    csv, parquet, png = out / "sweep.csv", out / "sweep.parquet", out / "sweep.png"
    with atomic_output(csv) as fh:
        df.to_csv(fh, index=False)
    with atomic_output(parquet, "wb", None) as fh:
        df.to_parquet(fh, index=False)
    plot_sweep(rows, axes, entry.name, png)
    wall = time.perf_counter() - t0
    if json_:
        emit_json({"planner": entry.name, "points": len(points), "nodes": nodes, "missions": missions, "seed": seed,
                   "tasks": len(tasks), "tasks_reused": grid.reused, "seconds": round(wall, 3), "table_csv": str(csv),
                   "table_parquet": str(parquet), "plot": str(png), "rows": rows})
        return
    cols = [x.typed for x in axes] + ["eps_L_bar", "ci95_hi", "max_eps_L_M", "path_length_m", "localized_fraction"]
    print_table(f"sweep {entry.name}: {nodes} nodes, {missions} missions per point", cols,
                [[r.get(c, "") if r.get("feasible") or c in [x.typed for x in axes] else
                  ("infeasible" if c == "eps_L_bar" else "") for c in cols] for r in rows])
    report_written([csv, parquet, png])
    err_console.print(f"done in {wall:.1f} s", highlight=False)


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    app.command("sweep")(sweep)
