"""The route a drone flies for a :class:`~skyloc.planning.plan.Plan`: vertices in order, with hold times.

A plan has a polyline (the path, back home included) and ranging waypoints in flight order that
lie on it. Where the drone hovers to range (DIR's six antenna switches, bee waypoints), the
waypoint must be a vertex of the flown route with its hold time; where it ranges on the fly
(OMNI), the route is the polyline alone. :func:`build_route` merges the two by walking the
polyline once (waypoints are in flight order, so each one is found at or after the previous one).

Hover rules (:func:`plan_hover_s`, docs/decisions/field.md, sec. 5). A plan says how its drone
hovers in its own ``params`` (written by its planner, docs/plan-format.md): ``antenna_switches``
antenna switches of ``drone.antenna_switch_s`` plus ``ranging_hovers`` hovers of
``drone.ranging_hover_s`` at every ranging waypoint. Plans written before those keys existed get
the rule by the plan's algorithm name (the one compatibility table,
:func:`skyloc._compat.legacy_plan_params`):

* ``dir``: 6 x ``drone.antenna_switch_s`` at every waypoint (the six orientations, Sec. 7.2,
  emulated by turning one antenna or the drone itself, which must hover);
* ``omni``: 0, beacons on the fly (Sec. 4.3: the drone does not stop);
* bee plans (``*-bee``): ``drone.ranging_hover_s`` (distance bounding from a known position);
* anything else: 0 (ranging on the fly), with the plan's algorithm named in the estimate.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._compat import legacy_plan_params, plan_params
from ..exceptions import InputFileError, ParameterError
from ..scenario import Drone

if TYPE_CHECKING:
    from ..planning.plan import Plan

__all__ = ["Route", "build_route", "plan_hover_s", "hover_params", "hover_s", "default_hover_s", "dedupe_vertices",
           "N_ORIENTATIONS", "HOVER_KEYS"]

#: DIR's six antenna orientations per waypoint (Table 7.1).
N_ORIENTATIONS = 6

#: A waypoint farther than this from the polyline is a broken plan (m).
ON_PATH_TOL = 1e-6


#: The ``Plan.params`` keys that say how long the drone hovers at each ranging waypoint.
HOVER_KEYS = ("antenna_switches", "ranging_hovers")


def hover_params(antenna_switches: int = 0, ranging_hovers: int = 0) -> dict[str, int]:
    """The ``params`` entries a planner writes for its hover rule (module docstring).

    Parameters
    ----------
    antenna_switches : int, default 0
        Antenna switches at each ranging waypoint (DIR: :data:`N_ORIENTATIONS`).
    ranging_hovers : int, default 0
        Hovers of ``drone.ranging_hover_s`` at each ranging waypoint (bees: 1).

    Returns
    -------
    dict
        ``{"antenna_switches": ..., "ranging_hovers": ...}``.
    """
    return {"antenna_switches": int(antenna_switches), "ranging_hovers": int(ranging_hovers)}


def plan_hover_s(plan: Plan, drone: Drone) -> float:
    """Hover time (s) at each ranging waypoint of ``plan`` flown by ``drone``.

    Parameters
    ----------
    plan : Plan
        Its ``params`` carry the hover rule (:data:`HOVER_KEYS`); a key a plan lacks (a file written
        before the planners wrote it) is taken by its algorithm name
        (:func:`skyloc._compat.legacy_plan_params`).
    drone : Drone
        Gives ``antenna_switch_s`` and ``ranging_hover_s``.

    Returns
    -------
    float
        ``antenna_switches * drone.antenna_switch_s + ranging_hovers * drone.ranging_hover_s``.
    """
    return hover_s(plan_params(plan), drone)


def default_hover_s(algorithm: str, drone: Drone) -> float:
    """The hover time per waypoint of a plan of ``algorithm`` that does not carry :data:`HOVER_KEYS`.

    The rule by name of :func:`skyloc._compat.legacy_plan_params` (COMPATIBILITY: old plan files).
    New code reads the plan (:func:`plan_hover_s`), or before a plan exists the registry entry's
    ``hover_rule`` (``plan auto``).
    """
    return hover_s(legacy_plan_params(algorithm), drone)


def hover_s(params: Mapping[str, Any], drone: Drone) -> float:
    """Hover time (s) at each ranging waypoint under a hover rule (:func:`hover_params`) flown by ``drone``."""
    return (int(params["antenna_switches"]) * float(drone.antenna_switch_s)
            + int(params["ranging_hovers"]) * float(drone.ranging_hover_s))


@dataclass(frozen=True)
class Route:
    """Vertices of the flown route, in order.

    Attributes
    ----------
    points : ndarray (k, 2)
        Local metres; first = the plan's start (home), last = back home.
    hold_s : ndarray (k,)
        Hover time at each vertex (0 where the drone does not stop to range).
    waypoint : ndarray (k,) of int
        Index into ``plan.waypoints`` of the ranging waypoint at this vertex, -1 for a pure path vertex.
    """

    points: np.ndarray
    hold_s: np.ndarray
    waypoint: np.ndarray

    @property
    def length(self) -> float:
        """Length of the route polyline (m)."""
        return (
            float(np.hypot(*np.diff(self.points, axis=0).T).sum()) if len(self.points) > 1 else 0.0
        )

    @property
    def n_hover(self) -> int:
        """Number of vertices where the drone hovers (hold > 0)."""
        return int(np.count_nonzero(self.hold_s > 0))


def build_route(plan: Plan, hover_s: float) -> Route:
    """Route of ``plan`` with ``hover_s`` seconds at every ranging waypoint (0: the polyline alone).

    Raises
    ------
    InputFileError
        A waypoint does not lie on the polyline in flight order (a plan file edited by hand?).
    """
    hover_s = float(hover_s)
    if not (np.isfinite(hover_s) and hover_s >= 0):
        raise ParameterError(f"--hover must be >= 0 seconds. Got {hover_s!r} instead.")
    poly = dedupe_vertices(np.asarray(plan.polyline, float))
    if len(poly) < 2:
        raise InputFileError(
            "The plan's path has fewer than two distinct vertices; nothing to fly."
        )
    if hover_s == 0 or plan.n_waypoints == 0:
        return Route(poly, np.zeros(len(poly)), np.full(len(poly), -1))
    seg, t = _locate(poly, np.asarray(plan.waypoints, float))
    pts, hold, wp = [poly[0]], [0.0], [-1]
    j = 0
    for s in range(len(poly) - 1):
        while j < len(seg) and seg[j] == s:
            p = poly[s] + t[j] * (poly[s + 1] - poly[s])
            on_vertex = wp[-1] < 0 and np.hypot(*(p - pts[-1])) <= ON_PATH_TOL
            if on_vertex:  # the waypoint is a path vertex (a corner, home): hold there
                hold[-1], wp[-1] = hover_s, j
            else:
                pts.append(p)
                hold.append(hover_s)
                wp.append(j)
            j += 1
        if np.hypot(*(poly[s + 1] - pts[-1])) > ON_PATH_TOL:
            pts.append(poly[s + 1])
            hold.append(0.0)
            wp.append(-1)
    return Route(np.array(pts), np.array(hold), np.array(wp, int))


def dedupe_vertices(p: np.ndarray) -> np.ndarray:
    """``p`` without vertices repeating the previous one (within ``ON_PATH_TOL``)."""
    keep = np.ones(len(p), bool)
    keep[1:] = np.hypot(*np.diff(p, axis=0).T) > ON_PATH_TOL
    return p[keep]


def _locate(
    poly: np.ndarray, wps: np.ndarray, tol: float = ON_PATH_TOL
) -> tuple[np.ndarray, np.ndarray]:
    """Segment index and parameter t in [0, 1] of each waypoint, walking the polyline forward once.

    Hand-written (no shapely) because the order matters: a later waypoint must be found at or after
    the previous one, also where the path passes the same place twice.
    """
    a, b = poly[:-1], poly[1:]
    d = b - a
    L2 = np.einsum("ij,ij->i", d, d)
    seg = np.empty(len(wps), int)
    tt = np.empty(len(wps))
    s, t_prev = 0, 0.0
    for i, w in enumerate(wps):
        while True:
            t = float(np.clip(np.dot(w - a[s], d[s]) / L2[s], 0.0, 1.0))
            if t >= t_prev - 1e-12 and np.hypot(*(a[s] + t * d[s] - w)) <= tol:
                break
            s, t_prev = s + 1, 0.0
            if s == len(a):
                raise InputFileError(
                    f"Ranging waypoint {i} at ({w[0]:.2f}, {w[1]:.2f}) m does not lie on the "
                    "plan's path in flight order: the plan file is inconsistent; plan again."
                )
        seg[i], tt[i], t_prev = s, t, t
    return seg, tt
