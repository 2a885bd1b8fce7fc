"""Scan plans over fields: the scan direction that gives the shortest path, and scans only where needed.

A scan planner (OMNI, Sec. 4.3.1; DIR, Sec. 7.3.1) covers a rectangle with vertical scans. For a
field drawn on a map (a polygon with holes, :mod:`skyloc.field`) or a rectangle that is longer
than wide, :func:`plan_over_field`

1. tries scan directions -- along y and x of the area, and for a polygon also along its long axis
   (the long side of its minimum rotated rectangle) and across it, as coverage planners do -- and
   keeps the one with the shortest path (ties: along y, the thesis's layout, so the thesis's square
   areas keep their exact paths);
2. for each, plans the field's bounding rectangle in a canonical frame whose y axis is the scan
   direction (:mod:`skyloc.planning.frames`), then keeps on every scan only the waypoints within
   the drone's reach (:func:`skyloc.mission.flight.reach`) of the field, and the scans that have some.

Why the guarantee survives the clipping: a node of the field can only range waypoints within the
drone's reach, and every one of those is kept, so every node of the field sees exactly the
waypoints and measurements it would see on the bounding rectangle's plan, whose guarantee holds
for every point of the rectangle (Theorems 3-4 for OMNI, 6-8 for DIR). The planners' independent
checkers (:mod:`skyloc.planning.coverage`) confirm it on samples of the polygon (``coverage_ok``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from ..exceptions import InfeasibleError, ParameterError
from ..scenario import Area, Scenario
from .frames import PlanTransform, clip_scans, place
from .plan import Plan

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from ..field.areas import Field

__all__ = ["SCAN_DIRECTIONS", "plan_over_field", "scan_candidates"]

SCAN_DIRECTIONS = ("auto", "y", "x")
#: Two paths whose lengths differ by less than this are a tie (m): floating point, not a preference.
_TIE_M = 1e-6


def scan_candidates(polygon: Polygon | None, area: Area | None, direction: str) -> list[tuple[str, float]]:
    """(label, angle) of the scan directions to try.

    ``angle`` is the angle of the canonical frame (rad) such that the scans (canonical y) run
    along ``R(angle) (0, 1)`` in the area's frame.
    """
    if direction not in SCAN_DIRECTIONS:
        raise ParameterError(f"--scan-direction must be one of {', '.join(SCAN_DIRECTIONS)}. Got {direction!r}.")
    fixed = {"y": [("y", 0.0)], "x": [("x", -math.pi / 2)]}
    if direction != "auto":
        return fixed[direction]
    out = fixed["y"] + fixed["x"]
    if polygon is not None:
        from ..field.areas import long_axis

        phi = long_axis(polygon).angle
        out += [("long axis", phi - math.pi / 2), ("across the long axis", phi)]
    return out


def _quarter_turn_bounds(qx: float, qy: float, angle: float) -> tuple[float, float, float, float]:
    """Bounds of the rectangle [0, qx] x [0, qy] turned by -angle, for angle 0 or -pi/2.

    The scan directions of a rectangle, without importing shapely (start-up of ``skyloc plan``, issue
    27): shapely.affinity.rotate's arithmetic (|cos|, |sin| < 2.5e-16 taken as 0, x' = cos x - sin y,
    y' = sin x + cos y), whose products are exact here; ``tests/test_startup_paths.py`` compares them.
    """
    c, s = math.cos(-angle), math.sin(-angle)
    c, s = (0.0 if abs(c) < 2.5e-16 else c), (0.0 if abs(s) < 2.5e-16 else s)
    xs = [c * x - s * y + 0.0 for x, y in ((0.0, 0.0), (qx, 0.0), (qx, qy), (0.0, qy))]
    ys = [s * x + c * y + 0.0 for x, y in ((0.0, 0.0), (qx, 0.0), (qx, qy), (0.0, qy))]
    return min(xs), min(ys), max(xs), max(ys)


def _canonical_rectangle(polygon, area: Area | None, angle: float):
    """The canonical rectangle and transform for ``angle``: (Area, PlanTransform, canonical polygon).

    The canonical polygon is None for a rectangle area at a quarter turn (computed without shapely).
    """
    if polygon is None and area is not None and angle in (0.0, -math.pi / 2):
        minx, miny, maxx, maxy = _quarter_turn_bounds(float(area.qx), float(area.qy), angle)
        shifted = None
    else:
        import shapely
        from shapely import affinity

        if polygon is None:
            if area is None:
                raise TypeError("_canonical_rectangle needs a polygon or an area")
            polygon = shapely.box(0.0, 0.0, area.qx, area.qy)
        rot = affinity.rotate(polygon, -angle, origin=(0.0, 0.0), use_radians=True)
        minx, miny, maxx, maxy = rot.bounds
        shifted = affinity.translate(rot, -minx, -miny)
    c, s = math.cos(angle), math.sin(angle)
    offset = (c * minx - s * miny, s * minx + c * miny)
    if angle == 0.0 and minx == 0.0 and miny == 0.0:
        offset = (0.0, 0.0)
    return Area(maxx - minx, maxy - miny), PlanTransform(angle, offset), shifted


def plan_over_field(make: Callable[[Scenario], Plan], scenario: Scenario, field: Field | None = None,
                    scan_direction: str = "auto") -> Plan:
    """The shortest scan plan over ``field`` (a :class:`skyloc.field.Field`) or ``scenario.area``.

    Parameters
    ----------
    make : builds the plan of a rectangle, ``make(scenario) -> Plan`` (e.g. OMNI's or DIR's planner).
    scenario : radio and drone; its area is used when ``field`` is None.
    field : optional field polygon (local metres, holes allowed).
    scan_direction : ``"auto"`` (shortest; ties to ``"y"``), ``"y"`` (the thesis's layout) or ``"x"``.

    Returns
    -------
    Plan in the area's frame, with ``params["transform"]`` (when rotated), ``params["scan_direction"]``,
    and for a field ``params["field"]``, ``params["frame"]`` (its geodetic frame) and
    ``params["bounding_rectangle_length_m"]`` (the plan of its axis-aligned bounding rectangle).

    Raises
    ------
    InfeasibleError
        no scan direction gives a feasible plan (the first reason is reported).
    """
    from ..scenario import reach

    polygon = None if field is None else field.polygon
    best: tuple[float, Plan] | None = None
    first_error: InfeasibleError | None = None
    for label, angle in scan_candidates(polygon, scenario.area, scan_direction):
        rect, transform, canon_poly = _canonical_rectangle(polygon, scenario.area, angle)
        try:
            plan_c = make(replace(scenario, area=rect))
        except InfeasibleError as exc:
            first_error = first_error or exc
            continue
        extra: dict[str, Any] = {"scan_direction": label}
        if polygon is not None:
            import shapely

            near = shapely.distance(shapely.points(plan_c.waypoints), canon_poly) <= reach(scenario) + 1e-9
            if not near.any():
                continue
            plan_c = clip_scans(plan_c, near)
            assert field is not None  # polygon is the field's
            extra.update(field=field.to_dict(), frame=field.frame.to_dict())
        plan = place(plan_c, transform, **extra)
        if best is None or plan.length < best[0] - _TIE_M:
            best = (plan.length, plan)
    if best is None:
        if first_error is not None:
            raise first_error
        raise InfeasibleError("No scan of the field is within the drone's reach.", constraint="coverage")
    plan = best[1]
    if polygon is not None:
        minx, miny, maxx, maxy = polygon.bounds
        params = dict(plan.params)
        try:
            params["bounding_rectangle_length_m"] = make(replace(scenario, area=Area(maxx - minx, maxy - miny))).length
        except InfeasibleError:
            params["bounding_rectangle_length_m"] = None
        plan = Plan(plan.algorithm, plan.waypoints, plan.scan, plan.number, plan.polyline, plan.altitude,
                    replace(plan.guarantee, covers="polygon"), params)
    return plan


def design_over_field(design: Callable[[Scenario], Any], make: Callable[[Scenario], Plan], scenario: Scenario,
                      field=None, scan_direction: str = "auto") -> tuple[Any, float]:
    """The design :func:`plan_over_field` would choose, and its path length.

    Without building the plan when the area is a rectangle (``design(scenario)`` has
    ``path_length``); a field's plan is built.
    """
    if field is not None:
        plan = plan_over_field(make, scenario, field, scan_direction)
        return None, plan.length
    best = None
    first_error = None
    for _, angle in scan_candidates(None, scenario.area, scan_direction):
        rect, _, _ = _canonical_rectangle(None, scenario.area, angle)
        try:
            d = design(replace(scenario, area=rect))
        except InfeasibleError as exc:
            first_error = first_error or exc
            continue
        if best is None or d.path_length < best[1] - _TIE_M:
            best = (d, d.path_length)
    if best is None:
        if first_error is None:   # never: there is always a scan direction to try
            raise TypeError("no scan direction was tried")
        raise first_error
    return best
