"""Fields: a polygon drawn on a map, checked and turned into local metres (shapely 2).

:func:`load_field` reads a GeoJSON/KML/KMZ polygon (:mod:`skyloc.field.fieldfile`), checks it in
WGS84 (coordinate ranges, antimeridian, self-intersection, holes inside the outer ring) and maps it
into a :class:`~skyloc.field.geodesy.LocalFrame`. Default origin: **the south-west corner of the
polygon's bounding box in the local frame of the requested heading** (the corner of least x and
least y), so the field lies in x >= 0, y >= 0 like the thesis's Q = [0, Q_x] x [0, Q_y] (Sec. 4.2)
and its bounding rectangle is exactly a thesis area. The corner is found in a provisional frame at
the first vertex and then made the origin; the polygon's local bounding box then starts at (0, 0)
to within the projection's sub-millimetre scale error.

:meth:`Field.long_axis` is the long side of the minimum rotated rectangle (shapely), the scan
direction coverage planners prefer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from ..exceptions import InputFileError
from ..scenario import MIN_AREA_M2  # smaller fields are refused (a slip); also --area's minimum
from .fieldfile import FieldRings, read_field_rings
from .geodesy import LocalFrame

__all__ = [
    "Field",
    "LongAxis",
    "load_field",
    "field_from_rings",
    "long_axis",
    "polygon_from_dict",
    "MIN_AREA_M2",
    "MIN_WIDTH_M",
    "MAX_EXTENT_M",
]

#: Fields with no part wider than this are refused (the polygon shrunk by half of it is empty).
MIN_WIDTH_M = 2.0
#: Fields reaching farther than this from the origin are refused: a field is a few km at most, and
#: a larger extent is almost always lon/lat swapped or a stray vertex (the frame itself stays
#: sub-millimetre accurate over 10 km, docs/decisions/field.md).
MAX_EXTENT_M = 50_000.0


@dataclass(frozen=True)
class LongAxis:
    """The long axis of a polygon: long side of its minimum rotated rectangle.

    Attributes
    ----------
    angle : float
        Direction of the long side in the local frame, radians from +x counter-clockwise, in [0, pi).
    length, width : float
        Long and short side of the rectangle (m).
    rectangle : shapely.Polygon
        The minimum rotated rectangle (local metres).
    """

    angle: float
    length: float
    width: float
    rectangle: Polygon

    @property
    def direction(self) -> np.ndarray:
        """Unit vector (cos angle, sin angle) of the long axis, local metres."""
        return np.array([math.cos(self.angle), math.sin(self.angle)])


def long_axis(poly: Polygon) -> LongAxis:
    """Long axis of ``poly`` from ``shapely.minimum_rotated_rectangle`` (ties: the first side)."""
    rect = shapely.minimum_rotated_rectangle(poly)
    c = np.asarray(rect.exterior.coords)[:4]
    e1, e2 = c[1] - c[0], c[2] - c[1]
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    edge, length, width = (e1, l1, l2) if l1 >= l2 else (e2, l2, l1)
    angle = math.atan2(edge[1], edge[0]) % math.pi
    if math.isclose(angle, math.pi, abs_tol=1e-12):
        angle = 0.0
    return LongAxis(angle, length, width, rect)


@dataclass(frozen=True)
class Field:
    """A field in local metres.

    Attributes
    ----------
    polygon : shapely.Polygon
        Local metres, exterior counter-clockwise, holes clockwise.
    frame : LocalFrame
        The frame that maps it to WGS84.
    lonlat : shapely.Polygon
        The polygon as read, (lon, lat) degrees.
    source : str
        File it came from.
    """

    polygon: Polygon
    frame: LocalFrame
    lonlat: Polygon
    source: str = ""

    @property
    def area_m2(self) -> float:
        """Area of the polygon (m^2, holes excluded)."""
        return float(self.polygon.area)

    @property
    def area_ha(self) -> float:
        """Area of the polygon (hectares)."""
        return self.area_m2 / 1e4

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(min x, min y, max x, max y) of the polygon, local metres."""
        x0, y0, x1, y1 = (float(v) for v in self.polygon.bounds)
        return x0, y0, x1, y1

    def long_axis(self) -> LongAxis:
        """Long axis of the polygon (:func:`long_axis`)."""
        return long_axis(self.polygon)

    def long_axis_bearing_deg(self) -> float:
        """Compass bearing of the long axis (degrees clockwise from north, in [0, 180))."""
        return self.frame.bearing_deg(self.long_axis().angle) % 180.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: local rings (m), frame, area; read back with :func:`polygon_from_dict`."""
        return {
            "exterior": np.asarray(self.polygon.exterior.coords).tolist(),
            "holes": [np.asarray(r.coords).tolist() for r in self.polygon.interiors],
            "frame": self.frame.to_dict(),
            "area_m2": self.area_m2,
            "source": self.source,
        }


def polygon_from_dict(d: dict[str, Any]) -> Polygon:
    """The local polygon stored by :meth:`Field.to_dict` (e.g. in a plan's ``params["field"]``)."""
    try:
        return Polygon(d["exterior"], d.get("holes", []))
    except (KeyError, TypeError, ValueError) as exc:
        raise InputFileError(
            f"Not a field polygon ({exc}); expected 'exterior' and 'holes' in metres."
        ) from None


def load_field(
    path: str | Path,
    heading_deg: float = 90.0,
    frame: LocalFrame | None = None,
    origin_alt_amsl: float | None = None,
    min_area: float = MIN_AREA_M2,
    min_width: float = MIN_WIDTH_M,
    polygon: str | None = None,
) -> Field:
    """Read and check a field polygon, then map it to local metres.

    Parameters
    ----------
    path : path
        GeoJSON (.geojson/.json), KML, KMZ (WGS84) or an ESRI Shapefile (.shp, its .prj's CRS).
    heading_deg : float
        Compass bearing of the local x axis (used when ``frame`` is None).
    frame : LocalFrame, optional
        Use this frame (e.g. from ``--origin``) instead of the default origin.
    origin_alt_amsl : float, optional
        Ground altitude AMSL of the default origin.
    min_area, min_width : float
        Refuse smaller or thinner polygons (m^2, m).
    polygon : str, optional
        Name of the polygon to read when the file holds several (``--polygon NAME``; see
        :func:`skyloc.field.fieldfile.read_field_rings`).

    Returns
    -------
    Field
        The polygon in local metres (``polygon``), its :class:`LocalFrame` (default origin: the
        south-west corner of the field's bounding box), the polygon as read (``lonlat``) and the
        source file. A planner covers it with ``field=`` (:func:`skyloc.planning.fields.plan_over_field`).

    Raises
    ------
    InputFileError
        One line per problem: unreadable, not a polygon, several polygons, empty, coordinates out
        of range, self-intersecting or otherwise invalid, too small, too thin, too large.

    Examples
    --------
    >>> import json, os, tempfile
    >>> ring = [[12.3880, 43.0920], [12.3905, 43.0920], [12.3905, 43.0935], [12.3880, 43.0935],
    ...         [12.3880, 43.0920]]
    >>> path = os.path.join(tempfile.mkdtemp(), "field.geojson")
    >>> with open(path, "w") as fh:
    ...     json.dump({"type": "Polygon", "coordinates": [ring]}, fh)
    >>> f = load_field(path)
    >>> round(f.area_ha, 2), [round(v, 1) for v in f.bounds]
    (3.39, [0.0, 0.0, 203.5, 166.6])
    >>> f.frame.origin_lat, f.frame.origin_lon
    (43.092, 12.388)
    """
    return field_from_rings(
        read_field_rings(path, polygon), heading_deg, frame, origin_alt_amsl, min_area, min_width
    )


def field_from_rings(
    rings: FieldRings,
    heading_deg: float = 90.0,
    frame: LocalFrame | None = None,
    origin_alt_amsl: float | None = None,
    min_area: float = MIN_AREA_M2,
    min_width: float = MIN_WIDTH_M,
) -> Field:
    """:func:`load_field` on rings already read (see there)."""
    src = rings.source or "field"
    ext = _clean_ring(rings.exterior, src, "outer ring")
    holes = [_clean_ring(h, src, f"hole {i + 1}") for i, h in enumerate(rings.holes)]
    lonlat = Polygon(ext, holes)
    reason = shapely.is_valid_reason(lonlat)
    if reason != "Valid Geometry":
        raise InputFileError(
            f"{src}: the polygon is not valid ({_explain(reason)}); redraw it so that no edges "
            "cross and every hole lies inside the outer ring."
        )
    given = frame is not None
    if frame is None:
        frame = _corner_frame(ext, heading_deg, origin_alt_amsl)
    ext_xy = frame.from_wgs84(ext[:, 1], ext[:, 0])
    if given:  # a far --origin is a typing slip (lat/lon swapped): docs/decisions/field.md sec. 10
        from .location import check_origin_near

        check_origin_near(Polygon(ext_xy), frame)
    far = float(np.max(np.hypot(*ext_xy.T)))
    if far > MAX_EXTENT_M:
        raise InputFileError(
            f"{src}: a vertex lies {far / 1000:.0f} km from the origin; a field must lie within "
            f"{MAX_EXTENT_M / 1000:.0f} km (are lon and lat swapped? GeoJSON and KML use lon,lat)."
        )
    holes_xy = [frame.from_wgs84(h[:, 1], h[:, 0]) for h in holes]
    poly = orient(Polygon(ext_xy, holes_xy), sign=1.0)
    if poly.area < min_area:
        raise InputFileError(
            f"{src}: the field covers only {poly.area:.1f} m^2, less than {min_area:g} m^2: too "
            "small for any scan (is it the right polygon?)."
        )
    if poly.buffer(-min_width / 2.0).is_empty:
        raise InputFileError(
            f"{src}: the field is nowhere wider than {min_width:g} m: too thin for any scan."
        )
    return Field(poly, frame, lonlat, src)


def _corner_frame(
    ext: np.ndarray, heading_deg: float, alt: float | None, tol: float = 1e-5
) -> LocalFrame:
    """Frame whose origin is the (least x, least y) corner of the ring's local bounding box.

    Moving the origin also turns the local axes by the meridian convergence between the old and
    the new origin (about 4e-5 rad per 300 m east-west at 43 deg N: 1 cm over 400 m), so the corner
    is found again in the new frame until it sits at (0, 0) within ``tol`` metres (2-3 rounds).
    """
    frame = LocalFrame(float(ext[0, 1]), float(ext[0, 0]), alt, heading_deg)
    for _ in range(8):
        xy = frame.from_wgs84(ext[:, 1], ext[:, 0])
        corner = xy.min(axis=0)
        if np.hypot(*corner) <= tol:
            break
        lat, lon = frame.to_wgs84(corner[None])
        frame = LocalFrame(float(lat[0]), float(lon[0]), alt, heading_deg)
    return frame


def _clean_ring(ring: np.ndarray, src: str, name: str) -> np.ndarray:
    r = np.asarray(ring, float)
    if not np.all(np.isfinite(r)):
        raise InputFileError(f"{src}: the {name} has coordinates that are not finite numbers.")
    bad = np.flatnonzero(np.abs(r[:, 1]) > 90)
    if bad.size:
        raise InputFileError(
            f"{src}: {name} vertex {bad[0] + 1} has latitude {r[bad[0], 1]:g}, outside [-90, 90] "
            "degrees (GeoJSON and KML write lon,lat)."
        )
    bad = np.flatnonzero(np.abs(r[:, 0]) > 180)
    if bad.size:
        raise InputFileError(
            f"{src}: {name} vertex {bad[0] + 1} has longitude {r[bad[0], 0]:g}, outside "
            "[-180, 180] degrees."
        )
    if r[:, 0].max() - r[:, 0].min() > 180:
        raise InputFileError(
            f"{src}: the {name} crosses the antimeridian (longitudes span more than 180 "
            "degrees); such fields are not supported."
        )
    if len(r) > 1 and np.array_equal(r[0], r[-1]):
        r = r[:-1]
    keep = np.ones(len(r), bool)
    keep[1:] = np.any(np.diff(r, axis=0) != 0, axis=1)  # drop repeated consecutive vertices
    r = r[keep]
    if len(r) < 3:
        raise InputFileError(
            f"{src}: the {name} has {len(r)} distinct vertices; a polygon needs at least 3 "
            "(empty or degenerate)."
        )
    return r


def _explain(reason: str) -> str:
    # shapely's reason is e.g. "Self-intersection[12.41 43.05]": say where in lat, lon order
    name, _, where = reason.partition("[")
    try:
        lon, lat = (float(v) for v in where.rstrip("]").split()[:2])
        return f"{name.strip().lower()} near lat {lat:.6f}, lon {lon:.6f}"
    except ValueError:
        return name.strip().lower()
