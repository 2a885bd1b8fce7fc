"""``--dem`` on ``plan omni|dir`` (issue 26): the plan over the DEM, its check, flight time and export.

Also ``simulate omni|dir --dem``. Kept apart from cli/planners.py (which only dispatches here when
``--dem`` is given) so the generated commands stay small. The design and its check are the application
layer's (:mod:`skyloc.workflows.terrain`, shared with ``plan auto --dem`` and ``compare --dem``);
``localize --dem`` is :mod:`skyloc.localize.terrain` (docs/decisions/terrain.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from ..exceptions import ParameterError
from ..planning.params import DEM, DEM_ACCURACY, TERRAIN_MODE
from ..workflows.terrain import TERRAIN_PLANNERS
from .common import option

__all__ = ["TERRAIN_OPTS", "SIM_TERRAIN_OPTS", "TERRAIN_PLANNERS", "terrain_plan_run", "terrain_simulate_run",
           "terrain_export_run"]

TERRAIN_OPTS = (  # declared once in planning/params.py (DEM, DEM_ACCURACY, TERRAIN_MODE)
    ("dem", option(DEM), None),
    ("dem_accuracy", option(DEM_ACCURACY), None),
    ("terrain_mode", option(TERRAIN_MODE), TERRAIN_MODE.default),
    ("altitude_frame", Annotated[str, typer.Option(
        "--altitude-frame", help="With --dem and --export: amsl, relative or terrain (MAVLink frames 0, 3, 10).")],
     "amsl"),
)


def terrain_plan_run(entry, scenario, params: dict, ter: dict, fld: dict, json_: bool, out, plot) -> None:
    """``plan omni|dir --dem``: plan over the DEM, re-check it there, print / write the result."""
    from ..field.geodesy import LocalFrame
    from ..planning.relief import terrain_flight_time
    from ..planning.terrain_mission import export_terrain_mission
    from .output import emit_json, print_table, report_written, write_json

    if fld["origin"] is None:
        raise ParameterError("--dem needs --origin LAT,LON (where the area's corner (0, 0) is on the DEM).")
    if fld.get("battery_m") is not None or fld.get("drones", 1) > 1:
        raise ParameterError("--dem does not split into sorties yet: drop --battery-m / --drones.")
    frame = LocalFrame.parse(fld["origin"], 90.0 if fld["heading"] is None else fld["heading"])
    dem, tp, check = _checked_plan_on_dem(entry, scenario, params, ter, frame, "; nothing was written.")
    payload: dict[str, Any] = {**tp.plan.to_dict(), "terrain": tp.to_dict(), "check": check.to_dict(),
                               "coverage_ok": True, **{k: float(v) for k, v in
                                                       terrain_flight_time(tp, scenario.drone).items()}}
    written: list[Path] = []
    if fld["export"] is not None:
        suffix = Path(fld["export"]).suffix.lower()
        fmt = {".plan": "qgc", ".waypoints": "wpl", ".txt": "wpl"}.get(suffix)
        if fmt is None:
            raise ParameterError(f"--export {fld['export']}: a plan over a DEM is written as .plan or .waypoints.")
        exports, sorties = export_terrain_mission(tp, dem, frame, fld["export"], fmt, "px4", ter["altitude_frame"],
                                                  scenario.drone)
        payload["export"] = _export_payload(exports, sorties)
        for ex in exports:
            assert ex.path is not None  # export_terrain_mission sets the path of every file it wrote
            written.append(Path(ex.path))
        from .output import err_console

        for w in dict.fromkeys(w for ex in exports for w in ex.warnings):
            err_console.print(f"warning: {w}", highlight=False)
    if out is not None:
        written.append(write_json(out, payload))
    if plot is not None:
        from ..plotting import save_plan_plot

        written.append(save_plan_plot(tp.plan, plot))
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        t = payload["terrain"]
        print_table(f"{entry.title} over the DEM ({tp.mode})", ["quantity", "value"], [
            ("precision eps_L", f"{tp.plan.guarantee.precision:g} m"),
            ("relative heights over the reaches", f"{t['relative_height_min_m']:.1f} .. "
                                                  f"{t['relative_height_max_m']:.1f} m"),
            ("design altitude h (worst relative)", f"{tp.h_design:.2f} m"),
            ("vertical uncertainty gamma_v", f"{tp.gamma_v:.2f} m"),
            ("AMSL altitudes", f"{t['altitude_amsl_min_m']:.1f} .. {t['altitude_amsl_max_m']:.1f} m"),
            ("d_min / d_max", f"{tp.plan.guarantee.d_min:.2f} / {tp.plan.guarantee.d_max:.2f} m"),
            ("path length (3-D)", f"{tp.plan.length:.0f} m ({t['path_length_3d_m']:.0f} m)"),
            ("flight time", f"{payload['flight_time_s']:.0f} s"),
            ("terrain", tp.terrain),
            ("independent check", f"passed on {check.samples} points")])
    report_written(written)


#: ``simulate omni|dir`` takes the DEM options and the origin that places the area on the DEM
SIM_TERRAIN_OPTS = TERRAIN_OPTS[:3] + (
    ("origin", Annotated[str | None, typer.Option(
        "--origin", help="With --dem: LAT,LON of the area's corner (0, 0) on the DEM.")], None),
)


def terrain_simulate_run(entry, world, params: dict, ter: dict, camp: dict, json_: bool, out) -> None:
    """``simulate omni|dir --dem``: the plan over the DEM flown over it, nodes on the DEM surface.

    Each mission's nodes (``--deployment``) stand on the DEM (plus a DEM error within its accuracy);
    the drone flies the plan's AMSL altitudes (:class:`~skyloc.mission.terrain.TerrainSource`). A
    campaign whose worst error exceeds eps_L exits 2 after writing its outputs.
    """
    from ..field.geodesy import LocalFrame
    from ..mission.campaign import campaign_deployment, campaign_noise_key
    from ..mission.terrain import simulate_on_terrain
    from .output import emit_json, print_table, progress, report_written, write_json

    if ter.get("origin") is None:
        raise ParameterError("--dem needs --origin LAT,LON (where the area's corner (0, 0) is on the DEM).")
    frame = LocalFrame.parse(ter["origin"], 90.0)
    dem, tp, check = _checked_plan_on_dem(entry, world, params, ter, frame, ".")
    worst, localized, total = [], 0, 0
    for m in progress(not json_)(range(camp["missions"]), total=camp["missions"], description="missions on the DEM"):
        nodes = campaign_deployment(world, camp["nodes"], camp["seed"], m, camp["deployment"], camp["cell"])
        res = simulate_on_terrain(tp.plan, nodes, world, campaign_noise_key(camp["seed"], m), tp.z, dem, dem,
                                  tp.antenna)
        worst.append(res["max_error"])
        localized += res["n_localized"]
        total += res["n"]
    eps = float(tp.plan.guarantee.precision)
    w = float(np.nanmax(worst)) if np.isfinite(worst).any() else float("nan")
    payload = {"algorithm": entry.name, "precision": eps, "terrain": tp.to_dict(), "missions": camp["missions"],
               "worst_error_per_mission": [float(v) for v in worst], "worst_error": w,
               "localized": localized, "nodes_total": total, "within_precision": bool(localized == total and w <= eps)}
    written = [write_json(out, payload)] if out is not None else []
    if json_:
        emit_json({**payload, "files": [str(p) for p in written]})
    else:
        print_table(f"{entry.title}: missions over the DEM ({tp.mode})", ["quantity", "value"], [
            ("precision eps_L", f"{eps:g} m"), ("worst error", f"{w:.3f} m"),
            ("localized", f"{localized} / {total}"), ("design altitude h (worst relative)", f"{tp.h_design:.2f} m"),
            ("terrain", tp.terrain)])
    report_written(written)
    if not payload["within_precision"]:
        from ..exceptions import InfeasibleError

        raise InfeasibleError(f"Missions over the DEM: worst error {w:.3f} m or unlocalized nodes "
                              f"({localized}/{total}) against eps_L = {eps:g} m.", constraint="terrain simulation")


def terrain_export_run(plan_file: Path, out: Path, dem_path: Path, dem_accuracy, frame, fmt, firmware: str,
                       altitude_frame: str, drone, json_: bool, max_items: int | None = None,
                       hover: float | None = None) -> None:
    """``export PLAN --dem``: a plan made with ``plan omni|dir --dem --out`` as a terrain mission.

    The altitude profile simplified (field/terrain_export.py), in one file or, beyond ``--max-items``,
    one per sortie (planning/terrain_mission.py).
    """
    import json

    from ..field.terrain import open_dem
    from ..planning.plan import Plan
    from ..planning.relief import terrain_plan_from_saved
    from ..planning.terrain_mission import export_terrain_mission
    from .output import emit_json, err_console

    plan = Plan.load(plan_file)
    terrain = json.loads(Path(plan_file).read_text()).get("terrain")
    if not isinstance(terrain, dict):
        raise ParameterError(f"{plan_file} was planned on flat ground: plan over the DEM first "
                             "(skyloc plan omni|dir --dem ... --out plan.json), or export it without --dem.")
    qx, qy = (float(v) for v in plan.params["area"])
    pad = 3.0 * float(plan.params.get("r", 150.0))
    dem = open_dem(dem_path, frame, dem_accuracy, bounds=(-pad, -pad, qx + pad, qy + pad))
    tp = terrain_plan_from_saved(plan, terrain, dem)
    suffix = Path(out).suffix.lower()
    fmt = fmt or {".plan": "qgc", ".waypoints": "wpl", ".txt": "wpl"}.get(suffix)
    if fmt not in ("qgc", "wpl"):
        raise ParameterError(f"-o {out}: a plan over a DEM is written as .plan or .waypoints (--format qgc|wpl).")
    exports, sorties = export_terrain_mission(tp, dem, frame, out, fmt, firmware, altitude_frame, drone, max_items,
                                              hover)
    if json_:
        emit_json({**_export_payload(exports, sorties), "terrain": tp.terrain})
    else:
        ex = exports[0]
        typer.echo(f"altitude frame: {altitude_frame}, MAV_FRAME {ex.frame_code}; minimum clearance above the DEM "
                   f"{min(e.min_clearance_m for e in exports):.2f} m (read back)")
        if sorties is not None:
            check = "not run" if sorties.check is None else sorties.check.constraint  # always run by the split
            typer.echo(f"the mission holds more than {ex.item_limit} items: split into {len(exports)} files "
                       f"({sorties.method}; check: {check})")
        for e in exports:
            typer.echo(f"wrote {e.path} ({fmt}, {firmware}, {e.n_items} mission items; "
                       f"{e.n_items_unsimplified} before the altitude profile was simplified); "
                       f"flight time {e.flight_time_s:.0f} s")
    for w in dict.fromkeys(w for e in exports for w in e.warnings):
        err_console.print(f"warning: {w}", highlight=False, soft_wrap=True)


def _export_payload(exports, sorties) -> dict:
    """JSON of a terrain export: the (first) file's keys, and with a split every file and the split."""
    extra = {} if sorties is None else {"exports": [e.to_dict() for e in exports], "split": sorties.to_dict()}
    return {**exports[0].to_dict(), "n_files": len(exports), **extra}


def _checked_plan_on_dem(entry, scenario, params, ter, frame, tail):
    """The DEM over the field (padded by 3 r), the terrain plan and its independent check
    (:func:`skyloc.workflows.terrain.checked_plan_on_dem`, shared with ``plan auto`` and ``compare --dem``)."""
    from ..workflows.terrain import TerrainRequest, checked_plan_on_dem

    req = TerrainRequest(ter["dem"], frame, ter["dem_accuracy"], ter["terrain_mode"])
    dem = req.ground(scenario.area.qx, scenario.area.qy, scenario.radio.r)
    tp, check = checked_plan_on_dem(entry.name, scenario, float(params["precision"]), float(params["i_w"]), dem,
                                    req.mode, tail)
    return dem, tp, check
