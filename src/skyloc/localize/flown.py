"""Flown versus planned (``skyloc join --plan PLAN.json``): the waypoints a flight missed, and a re-fly plan.

A planned ranging waypoint counts as **flown** when the logged path passed within ``tol_m``
horizontally and vertically of it (at the plan's altitude); the plan's guarantee (Eq. 3.9 over its
waypoints) rests on ranges taken at every waypoint near a node, so a missed waypoint is a hole.
Waypoints flown without any range joined near them are counted as ``silent`` (no node in range
there is normal at a field's edge; many silent waypoints inside it point at the ranging device).
Missed waypoints are grouped into holes (runs in plan order); the re-fly plan is the plan restricted
to them, in the same order, with no guarantee of its own (it completes the original flight).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..flightlog.track import FlightTrack
    from ..planning.plan import Plan

__all__ = ["approximate_nodes", "flown_vs_plan", "refly_plan"]


def approximate_nodes(columns: dict, n_nodes: int) -> np.ndarray:
    """A rough ground position per node from the joined rows (the clock fit's Gauss-Newton), NaN if < 4 rows.

    Only for telling which nodes lie near a hole: the certified positions are ``skyloc localize``'s.
    """
    from .join import _algebraic_cost, _geometric_cost

    node, s = np.asarray(columns["node"]), np.asarray(columns["range"])
    wx, wy, z = (np.asarray(columns[c]) for c in ("x", "y", "z"))
    ok = np.ones(len(s), bool)
    _, p0 = _algebraic_cost(node, n_nodes, wx, wy, z, s, ok)
    _, _, p = _geometric_cost(node, n_nodes, wx, wy, z, s, ok, p0, iters=8)
    p[np.bincount(node, minlength=n_nodes) < 4] = np.nan
    return p


def flown_vs_plan(plan: Plan, track: FlightTrack, rows_xy: np.ndarray | None = None, tol_m: float | None = None,
                  nodes: dict | None = None) -> dict:
    """Compare a flight with its plan (both in the plan's local frame).

    Parameters
    ----------
    plan : :class:`~skyloc.planning.plan.Plan`.
    track : :class:`~skyloc.flightlog.track.FlightTrack` in the plan's frame.
    rows_xy : (m, 2) logged positions of the joined ranges (None: ranging not checked).
    tol_m : distance (m) within which a waypoint counts as flown; default max(2 m, 3 x the median eph).
    nodes : optional {id: (x, y)} rough node positions (:func:`approximate_nodes`): the ids within the
        plan's ground range sqrt(r^2 - h^2) of a missed waypoint are ``nodes_at_risk`` (their
        guarantee relied on ranges from there).

    Returns
    -------
    dict
        ``waypoints``, ``flown``, ``silent`` (flown, no range near), ``missed`` counts, ``missed_index`` (plan order),
        ``holes`` (runs: first/last index, count, start/end x, y), ``refly_length_m``,
        ``guarantee_kept`` (no waypoint missed), ``tolerance_m``.
    """
    from scipy.spatial import cKDTree

    w = np.asarray(plan.waypoints, float).reshape(-1, 2)
    eph = track.eph[np.isfinite(track.eph)]
    tol = float(tol_m) if tol_m is not None else max(2.0, 3.0 * float(np.median(eph)) if len(eph) else 2.0)
    d, i = cKDTree(np.column_stack([track.x, track.y])).query(w)
    flown = (d <= tol) & (np.abs(track.z[i] - plan.altitude) <= tol)
    ranged = np.ones(len(w), bool)
    if rows_xy is not None and len(rows_xy):
        _, k = cKDTree(w).query(np.asarray(rows_xy, float), distance_upper_bound=tol)
        ranged = np.bincount(k[k < len(w)], minlength=len(w)) > 0
    done = flown
    missed = np.flatnonzero(~done)
    holes = []
    if len(missed):
        cuts = np.flatnonzero(np.diff(missed) > 1) + 1
        for run in np.split(missed, cuts):
            holes.append({"first": int(run[0]), "last": int(run[-1]), "count": int(len(run)),
                          "start": [float(v) for v in w[run[0]]], "end": [float(v) for v in w[run[-1]]]})
    path = w[missed]
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    at_risk = []
    r = plan.params.get("r")
    if nodes and len(missed) and r is not None:
        reach = float(np.sqrt(max(float(r) ** 2 - plan.altitude ** 2, 0.0)))
        tree = cKDTree(w[missed])
        at_risk = sorted(k for k, xy in nodes.items()
                         if np.isfinite(xy).all() and tree.query(np.asarray(xy, float))[0] <= reach)
    return {"nodes_at_risk": at_risk, "waypoints": int(len(w)), "flown": int(flown.sum()),
            "silent": int((flown & ~ranged).sum()),
            "missed": int(len(missed)), "missed_index": missed.tolist(), "holes": holes,
            "refly_length_m": length, "guarantee_kept": bool(done.all()), "tolerance_m": tol}


def refly_plan(plan: Plan, missed_index: ArrayLike) -> Plan:
    """The plan restricted to its missed waypoints (same order, altitude and params; no guarantee)."""
    from ..planning.plan import Guarantee, Plan

    k = np.asarray(missed_index, np.int64)
    w = np.asarray(plan.waypoints, float)[k]
    params = dict(plan.params)
    params["refly_of"] = {"algorithm": plan.algorithm, "waypoints": [int(v) for v in k]}
    return Plan(algorithm=plan.algorithm, waypoints=w, scan=np.asarray(plan.scan)[k],
                number=np.asarray(plan.number)[k], polyline=w, altitude=plan.altitude, guarantee=Guarantee(),
                params=params)
