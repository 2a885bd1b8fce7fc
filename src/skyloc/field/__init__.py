"""Plans on the map: geodesy, field polygons, flight time and mission export (issue 12).

Planning stays in local metres; this package converts only at the edges.

* :mod:`~skyloc.field.geodesy` — :class:`LocalFrame` (azimuthal equidistant at the origin, x axis at
  a compass bearing), ``--origin`` parsing.
* :mod:`~skyloc.field.fieldfile`, :mod:`~skyloc.field.areas` — GeoJSON/KML/KMZ polygons, checked,
  in local metres (shapely 2), their long axis.
* :mod:`~skyloc.field.sampling` — grid/random/boundary points for independent coverage checkers.
* :mod:`~skyloc.field.route`, :mod:`~skyloc.field.flight_time` — the flown route with hover
  times; flight time and battery verdict.
* :mod:`~skyloc.field.mavlink`, :mod:`~skyloc.field.qgc`, :mod:`~skyloc.field.geoformats`,
  :mod:`~skyloc.field.fence`, :mod:`~skyloc.field.readback`, :mod:`~skyloc.field.export` —
  mission files (QGroundControl .plan, QGC WPL 110, KML, GeoJSON, CSV), checked by reading back.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below, for type checkers; at run time each is imported on first use
    from .areas import Field, LongAxis, field_from_rings, load_field, long_axis, polygon_from_dict
    from .export import (
        ExportResult,
        export_plan,
        export_plans,
        field_from_plan,
        format_from_suffix,
        frame_from_plan,
        render_plan,
    )
    from .fence import check_fence, fence_polygon
    from .fieldfile import read_field_rings
    from .flight_time import FlightEstimate, flight_estimate
    from .geodesy import LocalFrame, frame_distortion, parse_origin
    from .route import Route, build_route, default_hover_s, plan_hover_s
    from .sampling import PolygonSample, sample_polygon

#: Where each name lives (PEP 562): ``import skyloc.field`` or one light submodule (the flight time of
#: ``skyloc plan``) must not load pyproj and shapely (issue 27).
_WHERE = {
    **dict.fromkeys(("Field", "LongAxis", "field_from_rings", "load_field", "long_axis", "polygon_from_dict"),
                    ".areas"),
    **dict.fromkeys(("ExportResult", "export_plan", "export_plans", "field_from_plan", "format_from_suffix",
                     "frame_from_plan", "render_plan"), ".export"),
    **dict.fromkeys(("check_fence", "fence_polygon"), ".fence"),
    "read_field_rings": ".fieldfile",
    **dict.fromkeys(("FlightEstimate", "flight_estimate"), ".flight_time"),
    **dict.fromkeys(("LocalFrame", "frame_distortion", "parse_origin"), ".geodesy"),
    **dict.fromkeys(("Route", "build_route", "default_hover_s", "plan_hover_s"), ".route"),
    **dict.fromkeys(("PolygonSample", "sample_polygon"), ".sampling"),
}


def __getattr__(name: str) -> Any:
    try:
        module = _WHERE[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "LocalFrame",
    "parse_origin",
    "frame_distortion",
    "Field",
    "LongAxis",
    "load_field",
    "field_from_rings",
    "long_axis",
    "polygon_from_dict",
    "read_field_rings",
    "PolygonSample",
    "sample_polygon",
    "Route",
    "build_route",
    "default_hover_s",
    "plan_hover_s",
    "FlightEstimate",
    "flight_estimate",
    "ExportResult",
    "export_plan",
    "export_plans",
    "render_plan",
    "format_from_suffix",
    "frame_from_plan",
    "field_from_plan",
    "fence_polygon",
    "check_fence",
]
