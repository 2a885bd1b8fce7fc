"""Local metres <-> WGS84: the :class:`LocalFrame` that places a plan on the map.

Planning stays in local metres (x, y on the ground, z up); coordinates are converted only at the
edges (field polygons in, mission files out). The frame is

* an **azimuthal-equidistant projection** on the WGS84 ellipsoid centred at the origin
  (pyproj ``+proj=aeqd``, which PROJ evaluates with Karney's geodesics): the ground distance and
  the azimuth from the origin to any point are exactly geodesic, and the scale error elsewhere is
  about rho^2 / (6 R^2) at a distance rho from the origin (6e-8 at 5 km). The alternative, the
  topocentric ENU tangent plane (``+proj=topocentric``), is a gnomonic-like map whose radial scale
  error is about rho^2 / R^2, six times larger, and whose z = 0 plane rises d^2 / (2R) above the
  ground (7.8 m at 10 km). The measured comparison is in docs/decisions/field.md (section 2), the
  numbers from :func:`frame_distortion`.
* rotated by ``heading_deg``: **the compass bearing of the area's x axis, in degrees clockwise from
  true north** (the convention of QGroundControl, PX4 and ArduPilot for yaw). The y axis is the x
  axis turned 90 degrees counter-clockwise seen from above (a right-handed frame with z up), so
  the default heading 90 gives x east, y north: the thesis's figures on a north-up map.
* heights: z is metres above the (flat, Sec. 7.2) ground at the origin; ``origin_alt_amsl`` is the
  ground's altitude above mean sea level when known. Heights are never sent through pyproj, so an
  ellipsoidal height can never be mistaken for an AMSL or a relative one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pyproj import Geod, Transformer

from ..exceptions import ParameterError

__all__ = ["LocalFrame", "parse_origin", "check_lat_lon", "frame_distortion", "WGS84"]

#: The WGS84 ellipsoid as a pyproj geodesic solver (Karney's algorithm).
WGS84 = Geod(ellps="WGS84")

_PROJECTIONS = ("aeqd", "enu")


def check_lat_lon(lat: ArrayLike, lon: ArrayLike, what: str = "coordinate") -> None:
    """Raise :class:`ParameterError` unless every latitude is in [-90, 90] and longitude in [-180, 180].

    Parameters
    ----------
    lat, lon : float or array_like
        Degrees.
    what : str
        How the message names the value, e.g. ``"--origin"`` or ``"field.geojson vertex"``.
    """
    la, lo = np.atleast_1d(np.asarray(lat, float)), np.atleast_1d(np.asarray(lon, float))
    if not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))):
        raise ParameterError(f"{what}: latitude and longitude must be finite numbers in degrees.")
    bad = np.flatnonzero(np.abs(la) > 90)
    if bad.size:
        raise ParameterError(
            f"{what}: latitude {la[bad[0]]:g} is outside [-90, 90] degrees "
            "(is it a longitude? the order is LAT,LON; GeoJSON and KML use lon,lat)."
        )
    bad = np.flatnonzero(np.abs(lo) > 180)
    if bad.size:
        raise ParameterError(f"{what}: longitude {lo[bad[0]]:g} is outside [-180, 180] degrees.")


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_origin(text: str) -> tuple[float, float, float | None]:
    """Parse ``--origin LAT,LON[,ALT_AMSL]`` (degrees, degrees, metres above mean sea level).

    Returns
    -------
    (lat, lon, alt_amsl or None)

    Raises
    ------
    ParameterError
        One line naming the problem: not numbers, wrong count, latitude or longitude out of range.
    """
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) not in (2, 3) or not all(re.fullmatch(_NUMBER, p) for p in parts):
        raise ParameterError(
            f"--origin {text!r} is not LAT,LON or LAT,LON,ALT_AMSL in decimal degrees and "
            "metres, e.g. --origin 43.0921,12.3884,185."
        )
    lat, lon = float(parts[0]), float(parts[1])
    check_lat_lon(lat, lon, f"--origin {text}")
    alt = float(parts[2]) if len(parts) == 3 else None
    if alt is not None and not -500.0 <= alt <= 9000.0:
        raise ParameterError(
            f"--origin {text}: altitude {alt:g} m is not a ground altitude above mean sea level "
            "(expected -500 .. 9000 m)."
        )
    return lat, lon, alt


@dataclass(frozen=True)
class LocalFrame:
    """Local metres (x along the area's x axis, y, z up) on WGS84 (module docstring).

    Parameters
    ----------
    origin_lat, origin_lon : float
        Degrees (WGS84) of the local origin (0, 0).
    origin_alt_amsl : float or None
        Ground altitude at the origin above mean sea level (m), needed only for AMSL altitudes.
    heading_deg : float
        Compass bearing of the x axis, degrees clockwise from true north (90: x east, y north).
    projection : {"aeqd", "enu"}
        ``"aeqd"`` (default, the one used everywhere) or ``"enu"`` (topocentric tangent plane, kept
        for the measured comparison of docs/decisions/field.md).

    Raises
    ------
    ParameterError
        Latitude or longitude out of range, an origin within 1 degree of a pole, a non-finite
        heading or origin altitude, an unknown projection.

    Examples
    --------
    >>> f = LocalFrame(43.0921, 12.3884, 185.0)
    >>> lat, lon = f.to_wgs84([[100.0, 0.0]])
    >>> [round(float(v), 6) for v in f.from_wgs84(lat, lon)[0]]
    [100.0, 0.0]
    """

    origin_lat: float
    origin_lon: float
    origin_alt_amsl: float | None = None
    heading_deg: float = 90.0
    projection: str = "aeqd"
    _fwd: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_lat_lon(self.origin_lat, self.origin_lon, "origin")
        if abs(self.origin_lat) > 89.0:
            raise ParameterError(
                f"origin latitude {self.origin_lat:g} is within 1 degree of a pole, where the "
                "heading is undefined: fields there are not supported."
            )
        if not math.isfinite(float(self.heading_deg)):
            raise ParameterError(
                f"--heading {self.heading_deg!r} must be a finite number of degrees."
            )
        if self.origin_alt_amsl is not None and not math.isfinite(float(self.origin_alt_amsl)):
            raise ParameterError(
                "origin altitude must be a finite number of metres above mean sea level."
            )
        if self.projection not in _PROJECTIONS:
            raise ParameterError(
                f"The 'projection' parameter of LocalFrame must be one of {_PROJECTIONS}. "
                f"Got {self.projection!r} instead."
            )
        lat0, lon0 = float(self.origin_lat), float(self.origin_lon)
        if self.projection == "aeqd":
            crs = f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
            fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        else:
            pipe = (
                "+proj=pipeline +step +proj=axisswap +order=2,1 +step +proj=unitconvert +xy_in=deg "
                f"+xy_out=rad +step +proj=cart +ellps=WGS84 +step +proj=topocentric +ellps=WGS84 "
                f"+lat_0={lat0!r} +lon_0={lon0!r} +h_0=0"
            )
            fwd = Transformer.from_pipeline(pipe)
        object.__setattr__(self, "_fwd", fwd)

    # ------------------------------------------------------------------ rotation (heading)
    @property
    def _axes(self) -> tuple[float, float]:
        b = math.radians(float(self.heading_deg))
        return math.sin(b), math.cos(b)

    def local_to_en(self, xy: ArrayLike) -> np.ndarray:
        """Local (x, y) -> (east, north) metres: E = x sin b - y cos b, N = x cos b + y sin b (b = heading)."""
        p = _as_points(xy)
        s, c = self._axes
        return np.column_stack([p[:, 0] * s - p[:, 1] * c, p[:, 0] * c + p[:, 1] * s])

    def en_to_local(self, en: ArrayLike) -> np.ndarray:
        """(east, north) -> local (x, y): the inverse rotation of :meth:`local_to_en`."""
        p = _as_points(en)
        s, c = self._axes
        return np.column_stack([p[:, 0] * s + p[:, 1] * c, -p[:, 0] * c + p[:, 1] * s])

    # ------------------------------------------------------------------ projection
    def to_wgs84(self, xy: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Local (n, 2) metres -> (lat, lon) arrays in degrees (vectorized)."""
        en = self.local_to_en(xy)
        if self.projection == "aeqd":
            lon, lat = self._fwd.transform(en[:, 0], en[:, 1], direction="INVERSE")
        else:
            # the ENU point at z = 0 lies on the tangent plane; its geodetic footprint is what a map shows
            lat, lon, _ = self._fwd.transform(
                en[:, 0], en[:, 1], np.zeros(len(en)), direction="INVERSE"
            )
        return np.asarray(lat, float), np.asarray(lon, float)

    def from_wgs84(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """(lat, lon) degrees -> local (n, 2) metres (vectorized). Checks the ranges."""
        la, lo = np.atleast_1d(np.asarray(lat, float)), np.atleast_1d(np.asarray(lon, float))
        check_lat_lon(la, lo)
        if self.projection == "aeqd":
            e, n = self._fwd.transform(lo, la)
        else:
            e, n, _ = self._fwd.transform(la, lo, np.zeros(len(la)))
        return self.en_to_local(np.column_stack([e, n]))

    # ------------------------------------------------------------------ heights
    def amsl(self, z: ArrayLike) -> np.ndarray:
        """Altitude above mean sea level of local height z (m above the flat ground at the origin)."""
        if self.origin_alt_amsl is None:
            raise ParameterError(
                "AMSL altitudes need the origin's ground altitude: give --origin "
                "LAT,LON,ALT_AMSL (metres above mean sea level) or use --altitude-frame relative."
            )
        return float(self.origin_alt_amsl) + np.asarray(z, float)

    def bearing_deg(self, angle_rad: float) -> float:
        """Compass bearing (degrees clockwise from north, in [0, 360)) of a local direction.

        ``angle_rad`` is measured in the local frame from +x counter-clockwise.
        """
        return float((self.heading_deg - math.degrees(angle_rad)) % 360.0)

    # ------------------------------------------------------------------ (de)serialization
    def to_dict(self) -> dict[str, Any]:
        """The JSON form (a plan's ``params["frame"]``, the export reports)."""
        return {
            "origin_lat": float(self.origin_lat),
            "origin_lon": float(self.origin_lon),
            "origin_alt_amsl": None
            if self.origin_alt_amsl is None
            else float(self.origin_alt_amsl),
            "heading_deg": float(self.heading_deg),
            "projection": self.projection,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LocalFrame:
        """Inverse of :meth:`to_dict`; :class:`ParameterError` when ``d`` is not a frame."""
        try:
            return cls(
                float(d["origin_lat"]),
                float(d["origin_lon"]),
                None if d.get("origin_alt_amsl") is None else float(d["origin_alt_amsl"]),
                float(d.get("heading_deg", 90.0)),
                str(d.get("projection", "aeqd")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(
                f"Not a local frame ({exc}): expected origin_lat, origin_lon, "
                "origin_alt_amsl, heading_deg."
            ) from None

    @classmethod
    def parse(cls, origin: str, heading_deg: float = 90.0) -> LocalFrame:
        """Frame from the CLI's ``--origin LAT,LON[,ALT_AMSL]`` and ``--heading DEG``."""
        lat, lon, alt = parse_origin(origin)
        return cls(lat, lon, alt, float(heading_deg))

    def describe(self) -> str:
        """The frame in words: origin, ground altitude, bearing of the x axis."""
        alt = "unknown" if self.origin_alt_amsl is None else f"{self.origin_alt_amsl:g} m AMSL"
        return (
            f"origin {self.origin_lat:.7f}, {self.origin_lon:.7f} (ground {alt}); x axis at bearing "
            f"{self.heading_deg:g} deg clockwise from north"
        )


def _as_points(xy) -> np.ndarray:
    p = np.asarray(xy, dtype=float)
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] < 2:
        raise ParameterError(f"Points must have shape (n, 2); got {p.shape}.")
    return p[:, :2]


def frame_distortion(
    frame: LocalFrame, radius: float, n: int = 2000, pair: float = 150.0, seed: int = 0
) -> dict[str, float]:
    """Measured distortion of a frame: local distances against WGS84 geodesic distances (m).

    Draws ``n`` points uniformly on the disc of ``radius`` around the origin and, for each, a second
    point ``pair`` metres away in a random direction (the ranging scale: r = 150 m). Geodesics are
    :data:`WGS84` (Karney), independent of the projection.

    Returns
    -------
    dict
        ``origin_max`` (max |local distance to origin - geodesic|), ``pair_max`` (same for the
        pairs), ``pair_rel_max`` (relative), ``roundtrip_max`` (metres -> WGS84 -> metres).
    """
    rng = np.random.default_rng(seed)
    rho = radius * np.sqrt(rng.random(n))
    phi = rng.random(n) * 2 * np.pi
    a = np.column_stack([rho * np.cos(phi), rho * np.sin(phi)])
    psi = rng.random(n) * 2 * np.pi
    b = a + pair * np.column_stack([np.cos(psi), np.sin(psi)])
    lat_a, lon_a = frame.to_wgs84(a)
    lat_b, lon_b = frame.to_wgs84(b)
    lat0 = np.full(n, frame.origin_lat)
    lon0 = np.full(n, frame.origin_lon)
    _, _, d0 = WGS84.inv(lon0, lat0, lon_a, lat_a)
    _, _, dab = WGS84.inv(lon_a, lat_a, lon_b, lat_b)
    back = frame.from_wgs84(lat_a, lon_a)
    return {
        "origin_max": float(np.max(np.abs(np.hypot(a[:, 0], a[:, 1]) - d0))),
        "pair_max": float(np.max(np.abs(pair - dab))),
        "pair_rel_max": float(np.max(np.abs(pair - dab)) / pair),
        "roundtrip_max": float(np.max(np.hypot(*(back - a).T))),
    }
