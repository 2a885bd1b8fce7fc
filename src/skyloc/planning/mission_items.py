"""Missions split to fit a flight controller's item limit (issue 24; docs/decisions/field.md sec. 8).

A flight controller stores a bounded number of mission items (:data:`~skyloc.field.mavlink.ITEM_LIMITS`)
and silently drops the rest; :func:`~skyloc.field.export.export_plan` therefore refuses a file over the
limit, and :func:`export_mission` writes a longer mission as several self-contained files, cut where
the plan's guarantee survives: the sorties of :func:`~skyloc.planning.sorties.split_plan`. It lives in
``planning`` (not ``field``) because it needs both the exporter and the split, and ``field`` sits
below ``planning`` (docs/architecture.md, Layers).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from .._io import check_writable
from ..exceptions import CheckFailedError, InfeasibleError, ParameterError
from ..field.export import ExportResult, export_plan, export_plans, format_from_suffix, render_plan
from ..field.geodesy import LocalFrame
from ..field.mavlink import FIRMWARES, ITEM_LIMITS, check_choice
from ..scenario import Drone
from .plan import Plan
from .sorties import Sorties, cut_between_scans, scan_rule, split_plan

__all__ = ["export_mission"]


def export_mission(plan: Plan, frame: LocalFrame, fmt: str | None, path: str | Path, max_items: int | None = None,
                   **kwargs) -> tuple[list[ExportResult], Sorties | None]:
    """:func:`export_plan`, or one file per sortie of at most ``max_items`` items (:func:`export_plans`).

    The second when the mission holds more than ``max_items`` items (default: the firmware's).

    The split is :func:`~skyloc.planning.sorties.split_plan`'s (docs/decisions/gps.md sec. 7): scan plans
    are cut between whole scans, consecutive files sharing the scans the guarantee needs, waypoint plans
    are routed with every waypoint flown once; the split passes :func:`~skyloc.planning.sorties.check_sorties`
    and every file starts at home with its take-off and ends with RTL. The battery is not what is split
    for (each file's flight estimate and warnings are its own). Nothing is written unless every file
    fits.

    Returns
    -------
    (results, sorties)
        The files written, and the :class:`~skyloc.planning.sorties.Sorties` (None: one file).

    Raises
    ------
    InfeasibleError
        No split fits (e.g. one scan alone holds more items), or the split fails its check.
    """
    fmt = format_from_suffix(path, fmt)
    firmware = check_choice("--firmware", kwargs.get("firmware", "px4"), FIRMWARES)
    if max_items is not None and int(max_items) < 8:
        raise ParameterError(f"--max-items must be >= 8 (take-off, speed, yaw, a few waypoints, RTL). Got {max_items}.")
    limit = ITEM_LIMITS[firmware] if max_items is None else int(max_items)
    check_writable(path, "-o")
    opts = {k: v for k, v in kwargs.items() if k != "require_battery"}
    _, whole = render_plan(plan, frame, fmt, max_items=limit, **opts)
    if whole.items_ok:
        return [export_plan(plan, frame, fmt, path, max_items=limit, **kwargs)], None
    sorties = _split_for_items(plan, frame, fmt, limit, whole.n_items, opts)
    return export_plans(sorties.plans, frame, fmt, path, max_items=limit, **kwargs), sorties


def _split_for_items(plan, frame, fmt, limit: int, n_items: int, opts: dict, count=None):
    """Sorties whose rendered missions hold at most ``limit`` items.

    ``count(sortie)`` gives the items of one sortie's file (default: the flat mission of its plan;
    ``planning.terrain_mission`` counts its terrain file).

    Split with a waypoint cap, render, and lower the cap by the excess until every file fits (the items
    are the route's vertices plus 4-5 fixed ones; a cap on waypoints bounds them on hovering plans and,
    through fewer scans, on others).
    """
    drone = opts.get("drone", Drone())
    free = replace(drone, endurance_s=1e12, range_m=None)  # split for the items, not the battery
    fixed = 6  # take-off, speed, yaw, RTL, WPL's home, and the ferry vertex from home

    def scaled(cap: int, items: int) -> int:  # the waypoints that would fill ``limit`` at this density
        return min(cap - 1, int(cap * (limit - fixed) / max(1, items - fixed)))

    cap = max(1, scaled(plan.n_waypoints, n_items))
    last = None
    for _ in range(40):
        try:
            sp = split_plan(plan, free, max_waypoints=cap, hover_per_waypoint=opts.get("hover_per_waypoint"))
        except (InfeasibleError, CheckFailedError):
            raise InfeasibleError(f"The {plan.algorithm} mission cannot be split into files of at most {limit} items "
                                  f"that keep the plan's guarantee{_smallest_file(plan)}; nothing written: raise "
                                  "--max-items (BRD_SD_MISSION on ArduPilot), raise I_w or hover less.",
                                  constraint="mission items") from None
        chk = sp.check
        if chk is None:   # never: split_plan checks its split by default
            raise TypeError("split_plan returned a split without its check")
        if not chk.ok:
            raise InfeasibleError(f"The split into files of at most {limit} items fails its check "
                                  f"({chk.constraint}); nothing written.", constraint="mission items")
        counts = [render_plan(s.plan, frame, fmt, max_items=limit, **opts)[1].n_items if count is None else count(s)
                  for s in sp]
        if max(counts) <= limit:
            return sp
        last = max(counts)
        cap = scaled(cap, last)
        if cap < 1:
            break
    raise InfeasibleError(f"No split of the mission keeps every file within {limit} items (the fullest "
                          f"holds {last}); raise --max-items or I_w.", constraint="mission items")


def _smallest_file(plan) -> str:
    """Why a scan plan cannot be cut finer: the fewest waypoints a file between whole scans holds."""
    scan = np.asarray(plan.scan)
    if not scan.size or not cut_between_scans(plan):
        return ""
    o = scan_rule(plan)[1]
    counts = np.unique(scan, return_counts=True)[1]
    if len(counts) <= o:
        return ""
    need = int(min(counts[i:i + o + 1].sum() for i in range(len(counts) - o)))
    return (f" (a file between whole scans holds at least {o + 1} consecutive scans, {o} of them shared with the "
            f"next for the guarantee: {need} ranging waypoints here, one mission item each where the drone hovers)")
