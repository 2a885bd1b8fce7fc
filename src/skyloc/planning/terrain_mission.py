"""Terrain missions written in as many files as the flight controller needs (issue 26).

:func:`export_terrain_mission` writes a :class:`~skyloc.planning.relief.TerrainPlan` with the
simplified altitude profile of :mod:`skyloc.field.terrain_export`. When the mission still holds more
items than the flight controller stores (``--max-items``, default per firmware), the plan is split
exactly as the flat exporter splits it (:func:`skyloc.planning.mission_items._split_for_items`, i.e.
:func:`~skyloc.planning.sorties.split_plan` with a waypoint cap lowered until every file fits, its
independent check :func:`~skyloc.planning.sorties.check_sorties`), and the files are named as the
flat exporter's (:func:`skyloc.field.export.sortie_paths`). Each file is a complete flyable mission:
take-off at home climbing to the first vertex's altitude, the sortie's route home -> scans -> home
following the terrain (its ferry legs too, checked for the clearance), RTL at home.

A sortie's terrain plan (:func:`sortie_terrain_plan`) keeps, for each of its waypoints, the parent's
altitude and relief (so the design's band of every waypoint is the parent's); its route gets the
parent flight's profile (terrain following at the clearance, or the parent's constant AMSL altitude
as a floor). It lives in ``planning`` because it needs the split; ``field`` sits below
(docs/architecture.md, Layers).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import atomic_write_text, check_writable
from ..exceptions import ParameterError
from ..field.export import format_from_suffix, sortie_paths
from ..field.mavlink import FIRMWARES, ITEM_LIMITS, check_choice
from ..field.polyline import densify
from ..field.terrain_export import TerrainExport, export_terrain_plan
from ..scenario import Drone
from .relief import Relief, TerrainPlan, follow_profile

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame
    from ..field.terrain import Ground
    from .sorties import Sortie, Sorties

__all__ = ["export_terrain_mission", "sortie_terrain_plan"]


def sortie_terrain_plan(tp: TerrainPlan, sortie: Sortie, ground: Ground) -> TerrainPlan:
    """The terrain plan of one :class:`~skyloc.planning.sorties.Sortie` of ``tp.plan`` (module doc)."""
    idx = np.asarray(sortie.waypoints, int)
    step = float(np.hypot(*np.diff(tp.route_xy, axis=0).T).max())  # the parent's vertex spacing
    route = densify(sortie.plan.polyline, step)
    if tp.mode == "follow":
        rz = follow_profile(route, ground, tp.clearance)
    else:  # constant AMSL: the parent's altitude, a floor the simplified profile keeps (lifted if a ferry needs it)
        rz = np.full(len(route), float(tp.route_z[0]))
    rel = Relief(tp.relief.h_lo[idx], tp.relief.h_hi[idx], tp.relief.slope, tp.relief.radius)
    return replace(tp, plan=sortie.plan, z=np.asarray(tp.z, float)[idx], route_xy=route, route_z=rz, relief=rel,
                   extra={**tp.extra, "sortie": int(sortie.order)})


def export_terrain_mission(tp: TerrainPlan, ground: Ground, frame: LocalFrame, path: str | Path,
                           fmt: str | None = None, firmware: str = "px4",
                           altitude_frame: str = "amsl", drone: Drone | None = None,
                           max_items: int | None = None, hover_s: float | None = None
                           ) -> tuple[list[TerrainExport], Sorties | None]:
    """Write ``tp`` to ``path`` (``.plan`` or ``.waypoints``), or one file per sortie when it holds too many items.

    ``hover_s`` replaces the plan's hover rule (s at each ranging waypoint, ``skyloc export --hover``).

    Returns
    -------
    (exports, sorties)
        The files written (``path`` set on each) and the :class:`~skyloc.planning.sorties.Sorties`
        (None: one file).

    Raises
    ------
    ParameterError
        a format other than qgc/wpl, ``max_items`` < 8.
    InfeasibleError
        no split keeps every file within the limit (the numbers, the way out).
    CheckFailedError
        a file fails its read-back check (positions, altitudes, clearance, band), or the single-file
        mission the plan's own checker (:func:`~skyloc.planning.relief.check_terrain_plan`) on the
        profile written; nothing is written unless every file passed.
    """
    from .mission_items import _split_for_items

    drone = drone or Drone()
    fmt = format_from_suffix(path, fmt)
    if fmt not in ("qgc", "wpl"):
        raise ParameterError(f"-o {path}: a plan over a DEM is written as .plan or .waypoints (--format qgc|wpl).")
    firmware = check_choice("--firmware", firmware, FIRMWARES)
    if max_items is not None and int(max_items) < 8:
        raise ParameterError(f"--max-items must be >= 8 (take-off, speed, yaw, a few waypoints, RTL). Got {max_items}.")
    limit = ITEM_LIMITS[firmware] if max_items is None else int(max_items)
    check_writable(path, "-o")

    def export(t):
        return export_terrain_plan(t, ground, frame, fmt, firmware, altitude_frame, drone, limit, require_items=False,
                                   hover_s=hover_s)

    whole = export(tp)
    if whole.items_ok:
        _check_whole(tp, whole, ground)
        return [_write(whole, path, tp, drone, hover_s)], None
    opts = {"drone": drone, "firmware": firmware, "hover_per_waypoint": hover_s}
    sp = _split_for_items(tp.plan, frame, fmt, limit, whole.n_items, opts,
                          count=lambda s: export(sortie_terrain_plan(tp, s, ground)).n_items)
    paths = [check_writable(p, "-o") for p in sortie_paths(path, len(sp))]
    tps = [sortie_terrain_plan(tp, s, ground) for s in sp]
    exports = [export_terrain_plan(t, ground, frame, fmt, firmware, altitude_frame, drone, limit, hover_s=hover_s)
               for t in tps]  # each read back, checked and within the limit, or raised: nothing written yet
    return [_write(ex, p, t, drone, hover_s) for ex, p, t in zip(exports, paths, tps)], sp


def _flown(tp: TerrainPlan, ex: TerrainExport) -> TerrainPlan:
    """``tp`` with the profile written: the file's legs, and each waypoint's altitude on them."""
    from ..field.polyline import arc_positions

    xy, z = np.asarray(ex.route_xy, float), np.asarray(ex.route_z, float)  # set by export_terrain_plan
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    z_w = np.interp(arc_positions(xy, tp.plan.waypoints), s, z)
    return replace(tp, z=z_w, route_xy=xy, route_z=z)


def _check_whole(tp: TerrainPlan, ex: TerrainExport, ground) -> None:
    """The plan's own independent checker (:func:`~.relief.check_terrain_plan`) on the profile written."""
    from ..exceptions import CheckFailedError
    from .relief import check_terrain_plan

    check = check_terrain_plan(_flown(tp, ex), ground)
    if not check.ok:
        raise CheckFailedError(f"The simplified terrain mission fails the plan's check: "
                               f"{'; '.join(map(str, check.failures[:2]))}; nothing written.")


def _write(ex: TerrainExport, path, tp: TerrainPlan, drone: Drone, hover_s: float | None) -> TerrainExport:
    """Write the checked text; the result carries its path and the flight time of the profile written."""
    from ..field.route import plan_hover_s
    from .relief import terrain_flight_time

    atomic_write_text(path, ex.text)
    t = float(terrain_flight_time(_flown(tp, ex), drone)["flight_time_s"])
    if hover_s is not None:  # the estimate hovers by the plan's rule: the difference at every ranging waypoint
        t += tp.plan.n_waypoints * (float(hover_s) - plan_hover_s(tp.plan, drone))
    return replace(ex, path=str(Path(path)), flight_time_s=t)
