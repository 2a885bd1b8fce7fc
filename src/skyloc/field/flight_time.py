"""Flight time and battery verdict of a plan (docs/decisions/field.md, secs. 4-5).

The model is kinematic and deliberately simple; each term is reported in the breakdown:

    T = takeoff_s + h / climb_rate + T_path + sum(hold) + h / descent_rate + landing_s

The path is flown as **legs between stops**. The drone stops (speed 0) at the start, at the end,
at every vertex where the path turns sharply (by more than ``TURN_TOL`` = 30 degrees; OMNI's and
DIR's corners are 90 degrees, a multicopter brakes there, whereas the gentle bends of a curved path
such as S-CURVES' arcs are flown through, as autopilots do between pass-through waypoints) and at
every vertex where it hovers to range. Between two
stops it accelerates at ``accel`` to ``cruise_speed``, cruises and brakes at ``accel``: a
trapezoidal speed profile, or a triangular one when the leg is too short to reach cruise speed,

    t(L) = L / v + v / a          if L >= v^2 / a,
    t(L) = 2 sqrt(L / a)          otherwise.

Ranging waypoints flown through (OMNI) cost nothing. Hovering draws about the power of slow
cruise on a multicopter, so the battery is a time budget: ``battery_ok`` needs
``T <= (1 - battery_reserve) * endurance_s`` and, when ``range_m`` is set, the path length
``<= range_m`` (a practical figure that already includes a reserve, Sec. 5.8).

:func:`path_time_reference` integrates the same motion step by step (no closed form), the slow
reference of the tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..scenario import Drone
from .route import Route, build_route, plan_hover_s

if TYPE_CHECKING:
    from ..planning.plan import Plan

__all__ = [
    "FlightEstimate",
    "flight_estimate",
    "path_time",
    "path_time_reference",
    "route_stops",
    "TURN_TOL",
]

#: A vertex where the path turns by more than this (radians, 30 degrees) is a stop; gentler bends
#: (a polyline approximating a curve) are flown through at cruise speed.
TURN_TOL = math.radians(30.0)


@dataclass(frozen=True)
class FlightEstimate:
    """Flight time (s), its breakdown and the battery verdict of one sortie."""

    algorithm: str
    flight_time_s: float
    battery_ok: bool
    margin_s: float
    margin_fraction: float
    usable_endurance_s: float
    path_length_m: float
    range_m: float | None
    range_margin_m: float | None
    limiting: str
    hover_per_waypoint_s: float
    n_hover: int
    n_stops: int
    breakdown: dict

    def to_dict(self) -> dict:
        """The JSON form: every field."""
        return asdict(self)

    def summary(self) -> str:
        """One line for people: distance, flight time, battery verdict."""
        verdict = "OK" if self.battery_ok else "NOT ENOUGH"
        rng = (
            ""
            if self.range_m is None
            else f", path {self.path_length_m / 1000:.2f} km of {self.range_m / 1000:g} km range"
        )
        return (
            f"flight time {self.flight_time_s / 60:.1f} min ({self.flight_time_s:.0f} s) of "
            f"{self.usable_endurance_s / 60:.1f} min usable{rng}: battery {verdict} "
            f"(margin {self.margin_s:+.0f} s, {100 * self.margin_fraction:+.0f} %; limit: {self.limiting})"
        )


def route_stops(points: np.ndarray, hold_s: np.ndarray, tol: float = TURN_TOL) -> np.ndarray:
    """Boolean mask of the route's stops: ends, turning vertices, hover vertices (module docstring)."""
    p = np.asarray(points, float)
    stop = np.asarray(hold_s, float) > 0
    stop[0] = stop[-1] = True
    if len(p) > 2:
        d = np.diff(p, axis=0)
        cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
        dot = np.einsum("ij,ij->i", d[:-1], d[1:])
        stop[1:-1] |= np.abs(np.arctan2(cross, dot)) > tol
    return stop


def _leg_times(lengths: np.ndarray, v: float, a: float) -> np.ndarray:
    L = np.asarray(lengths, float)
    return np.where(L >= v * v / a, L / v + v / a, 2.0 * np.sqrt(np.maximum(L, 0.0) / a))


def path_time(points: ArrayLike, hold_s: np.ndarray, v: float, a: float) -> tuple[float, int]:
    """Time (s) to fly the route's path with stop-and-go legs (no hovering), and the number of stops."""
    p = np.asarray(points, float)
    stop = route_stops(p, hold_s)
    seg = np.hypot(*np.diff(p, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    at = cum[np.flatnonzero(stop)]
    return float(_leg_times(np.diff(at), v, a).sum()), int(stop.sum())


def path_time_reference(points: Sequence[ArrayLike] | np.ndarray, hold_s: Sequence[float] | np.ndarray,
                        v: float, a: float, dt: float = 1e-3) -> float:
    """Slow reference of :func:`path_time`: integrate the motion in steps of ``dt`` seconds.

    Vertex by vertex: stop where the heading changes or the drone hovers, and in between move with
    speed = min(v, speed + a dt, sqrt(2 a * remaining)) (accelerate, cruise, brake in time to stop).
    """
    p = [np.asarray(q, float) for q in points]
    hold = list(map(float, hold_s))
    stops = [0]
    for i in range(1, len(p) - 1):
        d1, d2 = p[i] - p[i - 1], p[i + 1] - p[i]
        turn = math.atan2(d1[0] * d2[1] - d1[1] * d2[0], float(np.dot(d1, d2)))
        if hold[i] > 0 or abs(turn) > TURN_TOL:
            stops.append(i)
    stops.append(len(p) - 1)
    total = 0.0
    for i0, i1 in zip(stops[:-1], stops[1:]):
        L = sum(float(np.hypot(*(p[k + 1] - p[k]))) for k in range(i0, i1))
        x = speed = t = 0.0
        while L - x > 1e-9:
            speed = min(v, speed + a * dt, math.sqrt(2 * a * (L - x)))
            step = min(speed * dt, L - x)
            x += step
            t += step / speed
        total += t
    return total


def flight_estimate(
    plan: Plan,
    drone: Drone = Drone(),
    hover_per_waypoint: float | None = None,
    route: Route | None = None,
) -> FlightEstimate:
    """Flight time and battery verdict of ``plan`` flown by ``drone``.

    Parameters
    ----------
    plan : Plan
        Read: ``polyline``, ``waypoints``, ``altitude`` (climb and descent), ``algorithm``.
    drone : Drone
        Flight model (speeds, rates, acceleration, fixed times, battery).
    hover_per_waypoint : float, optional
        Hover (s) at every ranging waypoint; default: the plan's own rule
        (:func:`~skyloc.field.route.plan_hover_s`: DIR 6 antenna switches, OMNI 0, bees
        ``ranging_hover_s``).
    route : Route, optional
        A route already built with that hover (the exporter passes its own, so both agree).

    Returns
    -------
    FlightEstimate
        ``flight_time_s`` = take-off + climb + path + hover + descent + landing (breakdown in s);
        ``battery_ok`` when it fits in the usable endurance (``endurance_s`` less the reserve) and
        the path in ``drone.range_m`` (the thesis's 13 km per charge, Sec. 5.8).

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario, get_planner
    >>> sc = Scenario(Area(200, 150), Radio(r=150), Drone(h=15))
    >>> plan = get_planner("omni").make_plan(sc, precision=0.6, i_w=5.0)
    >>> est = flight_estimate(plan)
    >>> round(est.flight_time_s), est.battery_ok, est.limiting
    (352, True, 'endurance')
    """
    hover = (
        plan_hover_s(plan, drone)
        if hover_per_waypoint is None
        else float(hover_per_waypoint)
    )
    if route is None:
        route = build_route(plan, hover)
    v, a = float(drone.cruise_speed), float(drone.accel)
    t_path, n_stops = path_time(route.points, route.hold_s, v, a)
    h = float(plan.altitude)
    length = route.length
    parts = {
        "takeoff_s": float(drone.takeoff_s),
        "climb_s": h / float(drone.climb_rate),
        "cruise_s": length / v,
        "stops_s": t_path - length / v,
        "hover_s": float(route.hold_s.sum()),
        "descent_s": h / float(drone.descent_rate),
        "landing_s": float(drone.landing_s),
    }
    total = float(sum(parts.values()))
    usable = float(drone.endurance_s) * (1.0 - float(drone.battery_reserve))
    margin = usable - total
    frac_time = margin / usable
    limiting = "endurance"
    range_margin = None
    ok = margin >= 0
    if drone.range_m is not None:
        range_margin = float(drone.range_m) - length
        ok = ok and range_margin >= 0
        if range_margin / float(drone.range_m) < frac_time:
            limiting = "range"
    return FlightEstimate(
        algorithm=plan.algorithm,
        flight_time_s=total,
        battery_ok=bool(ok),
        margin_s=margin,
        margin_fraction=frac_time,
        usable_endurance_s=usable,
        path_length_m=length,
        range_m=None if drone.range_m is None else float(drone.range_m),
        range_margin_m=range_margin,
        limiting=limiting,
        hover_per_waypoint_s=hover,
        n_hover=route.n_hover,
        n_stops=n_stops,
        breakdown=parts,
    )
