"""Where a plan is on the map, and how far it leaves its field (issue 24, docs/decisions/field.md sec. 10).

A field typed or drawn wrong still plans: a GeoJSON written lat,lon instead of lon,lat (both in
range) lands in another continent, and nothing in local metres can tell. So every geographic
output says **where the field is** (:func:`locate`: its centroid in lat/lon and its area in ha),
flags the places where the swapped reading is valid too (|longitude| <= 90: the centroid read as
lon,lat is also a point on Earth), and says how far the route and the take-off point leave the
field (OMNI's and DIR's scans start outside Q on purpose, Secs. 4.3.1/7.3.1, and planners keep
the waypoints within reach of the field, docs/decisions/fields.md).

:func:`check_origin_near` refuses an ``--origin`` farther than :data:`MAX_ORIGIN_DISTANCE_M` from
the field's polygon: the origin only places local metres on the map, so a far one is almost
always a typing slip (lat and lon swapped, a sign lost).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import Polygon

from ..exceptions import ParameterError
from .geodesy import LocalFrame

__all__ = ["FieldLocation", "locate", "outside_m", "check_origin_near", "MAX_ORIGIN_DISTANCE_M"]

#: An --origin farther than this from the field polygon is refused (m). The thesis's fields are
#: 500 m across and a multicopter flies 13 km per charge (Sec. 5.8): an origin 5 km from the field is
#: farther than any take-off point a sortie could start from and come back (half a charge is 6.5 km),
#: while a lat/lon swap or a lost sign moves a point by hundreds of km almost everywhere.
MAX_ORIGIN_DISTANCE_M = 5000.0


@dataclass(frozen=True)
class FieldLocation:
    """Where the field is and how far the route leaves it.

    Attributes
    ----------
    centroid_lat, centroid_lon : float
        The field polygon's centroid (degrees WGS84).
    area_ha : float
        The field's area (hectares, holes excluded).
    route_outside_field_m : float
        Largest distance of a route vertex from the field (0: the route stays inside).
    takeoff_outside_field_m : float
        Distance of the take-off point (the route's first vertex, home) from the field.
    swapped_valid : bool
        Read with latitude and longitude swapped, the centroid is a valid place too.
    swapped_lat, swapped_lon : float or None
        That place (None when the swap is impossible).
    """

    centroid_lat: float
    centroid_lon: float
    area_ha: float
    route_outside_field_m: float
    takeoff_outside_field_m: float
    swapped_valid: bool
    swapped_lat: float | None
    swapped_lon: float | None

    def to_dict(self) -> dict:
        """JSON keys (flat: merged into a plan's or an export's JSON)."""
        return asdict(self)

    def summary(self) -> str:
        """One line for people: where the field is, its size, and the route's excursion."""
        return (f"field at {_deg(self.centroid_lat, 'NS')}, {_deg(self.centroid_lon, 'EW')} "
                f"({self.area_ha:.2f} ha); route up to {self.route_outside_field_m:.0f} m outside it, "
                f"take-off {self.takeoff_outside_field_m:.0f} m outside")

    def swap_warning(self) -> str | None:
        """A warning when the swapped reading is a valid place too (None otherwise)."""
        if not self.swapped_valid:
            return None
        return (f"the field is at lat {self.centroid_lat:.5f}, lon {self.centroid_lon:.5f}; with latitude and "
                f"longitude swapped it would be at lat {self.swapped_lat:.5f}, lon {self.swapped_lon:.5f}: check "
                "the place on a map (--origin is LAT,LON; GeoJSON and KML write lon,lat).")


def _deg(v: float, hemis: str) -> str:
    return f"{abs(v):.5f} {hemis[0] if v >= 0 else hemis[1]}"


def outside_m(poly: Polygon, points: ArrayLike) -> np.ndarray:
    """Distance (m) of each point from the closed polygon (0 inside or on it)."""
    p = np.asarray(points, float).reshape(-1, 2)
    return shapely.distance(poly, shapely.points(p[:, 0], p[:, 1]))


def locate(poly: Polygon, frame: LocalFrame, route_points: ArrayLike) -> FieldLocation:
    """Where the field ``poly`` (local metres of ``frame``) is, and how far ``route_points`` leave it.

    Parameters
    ----------
    poly : shapely.Polygon
        The field in local metres (the polygon, or the rectangle Q of a plan over ``--area``).
    frame : LocalFrame
        Places the local metres on WGS84.
    route_points : array_like (k, 2)
        The flown route's vertices, local metres; the first is the take-off point (home).

    Returns
    -------
    FieldLocation
    """
    c = poly.centroid
    lat, lon = (float(v[0]) for v in frame.to_wgs84(np.array([[c.x, c.y]])))
    pts = np.asarray(route_points, float).reshape(-1, 2)
    far = takeoff = 0.0
    if len(pts):
        takeoff = float(outside_m(poly, pts[:1])[0])
        # the route between vertices too (a leg can bridge a concave notch): every 0.5 m along it
        dense = pts if len(pts) < 2 else shapely.get_coordinates(shapely.segmentize(shapely.LineString(pts), 0.5))
        far = float(outside_m(poly, dense).max())
    swapped = abs(lon) <= 90.0
    return FieldLocation(lat, lon, float(poly.area) / 1e4, far, takeoff, swapped, lon if swapped else None,
                         lat if swapped else None)


def check_origin_near(poly: Polygon, frame: LocalFrame, what: str = "--origin",
                      limit: float = MAX_ORIGIN_DISTANCE_M) -> float:
    """Refuse an origin farther than ``limit`` from the field (``poly`` in the origin's local metres).

    Returns the distance (m). Raises :class:`ParameterError` naming both places and the likely slip.
    """
    d = float(poly.distance(shapely.Point(0.0, 0.0)))
    if not math.isfinite(d) or d > limit:
        c = poly.centroid
        lat, lon = (float(v[0]) for v in frame.to_wgs84(np.array([[c.x, c.y]])))
        raise ParameterError(
            f"{what} {frame.origin_lat:g},{frame.origin_lon:g} lies {d / 1000:.1f} km from the field "
            f"(centroid lat {lat:.5f}, lon {lon:.5f}), more than {limit / 1000:g} km: are latitude and longitude "
            "swapped? --origin is LAT,LON; give a point in or near the field, or drop --origin.")
    return d
