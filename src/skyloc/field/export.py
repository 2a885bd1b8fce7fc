"""Mission export: a :class:`~skyloc.planning.plan.Plan` on the map as a file a ground station flies.

:func:`export_plan` reads only the Plan (polyline, waypoints, scan, number, altitude, algorithm,
and optionally ``params["frame"]`` / ``params["field"]``; its hover rule and ``params["yaw"]``:
``"x-axis"`` holds the nose on the area's x-axis bearing, DIR's antennas), a :class:`LocalFrame` and a
:class:`~skyloc.scenario.Drone`, and writes one of

======== ==================== =====================================================
format   suffix               content
======== ==================== =====================================================
qgc      .plan                QGroundControl plan (mission, geoFence, rallyPoints)
wpl      .waypoints .wpl      MAVLink ``QGC WPL 110`` (home = item 0)
kml      .kml                 path LineString, waypoint Points, fence Polygon
geojson  .geojson             the same as a FeatureCollection (2-D positions)
csv      .csv                 route vertices: index, lat, lon, alt, x, y
======== ==================== =====================================================

The altitude frame is always explicit: ``relative`` (default: MAV_FRAME_GLOBAL_RELATIVE_ALT = 3,
h above home) or ``amsl`` (MAV_FRAME_GLOBAL = 0, origin ground altitude + h; needs the origin's
altitude). Before anything is written the text is parsed back (:mod:`skyloc.field.readback`) and
must reproduce the plan within 1 cm with the requested altitudes and frames; files are written
atomically. A list of plans (sorties) gives one file each, all checked before the first is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike
from shapely.geometry import Point, Polygon, box

from .._compat import plan_params
from .._io import atomic_write_text, check_writable
from .._validate import KeywordSettings
from ..exceptions import CheckFailedError, InfeasibleError, ParameterError
from ..scenario import Drone
from .areas import polygon_from_dict
from .fence import FENCE_MARGIN_M, check_fence, fence_polygon
from .flight_time import FlightEstimate, flight_estimate
from .geodesy import LocalFrame
from .geoformats import csv_text, geojson_document, geojson_text, kml_text
from .mavlink import ALTITUDE_FRAMES, FIRMWARES, ITEM_LIMITS, Home, check_choice, mission_items
from .qgc import qgc_plan_document, qgc_plan_text, wpl_text
from .readback import TOL_M, read_back
from .route import Route, build_route, dedupe_vertices, plan_hover_s

if TYPE_CHECKING:
    from ..planning.plan import Plan

__all__ = [
    "ExportResult",
    "MissionOptions",
    "export_plan",
    "export_plans",
    "render_plan",
    "format_from_suffix",
    "frame_from_plan",
    "field_from_plan",
    "item_budget",
    "sortie_paths",
    "FORMATS",
    "SUFFIXES",
]

FORMATS = ("qgc", "wpl", "kml", "geojson", "csv")
SUFFIXES = {
    ".plan": "qgc",
    ".waypoints": "wpl",
    ".wpl": "wpl",
    ".kml": "kml",
    ".geojson": "geojson",
    ".csv": "csv",
}
_FENCE_FORMATS = ("qgc", "kml", "geojson")
_MISSION_FORMATS = ("qgc", "wpl")


def format_from_suffix(path: str | Path, fmt: str | None = None) -> str:
    """``fmt`` checked, or the format of ``path``'s suffix (table in the module docstring).

    Any other suffix -- ``.txt`` included, which holds WPL as often as anything else -- needs ``fmt``
    (issue 24: ``--export mission.txt`` once wrote WPL without saying so).
    """
    if fmt is not None:
        return check_choice("--format", fmt, FORMATS)
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise ParameterError(
            f"Cannot tell the format of {Path(path).name!r} from its suffix: give --format "
            f"{'|'.join(FORMATS)} or name it {', '.join(SUFFIXES)}."
        )
    return SUFFIXES[suffix]


def frame_from_plan(plan: Plan) -> LocalFrame | None:
    """The frame a plan was planned in (``plan.params["frame"]``, set when planned from a map), or None."""
    d = plan.params.get("frame")
    return None if d is None else LocalFrame.from_dict(d)


def field_from_plan(plan: Plan) -> Polygon | None:
    """The field of a plan: ``params["field"]`` (local rings) or the rectangle ``params["area"]``."""
    if plan.params.get("field") is not None:
        return polygon_from_dict(plan.params["field"])
    area = plan.params.get("area")
    if area is not None and len(area) == 2:
        return box(0.0, 0.0, float(area[0]), float(area[1]))
    return None


@dataclass(frozen=True)
class ExportResult:
    """What was (or would be) written, with the flight estimate and the checks' numbers."""

    format: str
    firmware: str
    altitude_frame: str
    altitude_frame_code: int
    altitude_m: float
    home: dict
    n_items: int
    item_limit: int | None
    items_ok: bool
    fence: bool
    roundtrip_max_m: float
    estimate: FlightEstimate
    frame: dict
    warnings: list = field(default_factory=list)
    path: str | None = None
    location: dict | None = None
    rally_points: int = 0

    def altitude_line(self) -> str:
        """One line naming the altitude frame and the altitude written, for the report."""
        meaning = ALTITUDE_FRAMES[self.altitude_frame][1]
        return f"altitude frame: {self.altitude_frame}, {self.altitude_m:.2f} m {meaning}"

    def to_dict(self) -> dict:
        """The JSON form (``export ... --json``), flight time and battery verdict included."""
        d = asdict(self)
        d["estimate"] = self.estimate.to_dict()
        d["flight_time_s"] = self.estimate.flight_time_s
        d["battery_ok"] = self.estimate.battery_ok
        d["altitude_line"] = self.altitude_line()
        d.update(self.location or {})  # centroid_lat, centroid_lon, area_ha, route/takeoff_outside_field_m
        return d


def _altitude(plan, frame: LocalFrame, altitude_frame: str) -> float:
    h = float(plan.altitude)
    return float(frame.amsl(h)) if altitude_frame == "amsl" else h


def _wp_props(plan, hover: float, altitude: float, altitude_frame: str) -> list[dict]:
    return [
        {
            "index": i,
            "scan": int(s),
            "number": int(n),
            "hold_s": hover,
            "altitude_m": altitude,
            "altitude_frame": altitude_frame,
        }
        for i, (s, n) in enumerate(zip(np.asarray(plan.scan), np.asarray(plan.number)))
    ]


@dataclass(frozen=True)
class MissionOptions(KeywordSettings):
    """How a plan is written as a mission file: the options of :func:`export_plan` and :func:`render_plan`.

    One object instead of eleven keywords (issue 22); the keywords of the earlier signatures are
    still accepted, applied over ``options``, for one release.

    Attributes
    ----------
    firmware : {"px4", "ardupilot"}
        ``firmwareType`` 12 / 3; yaw conventions (module :mod:`skyloc.field.mavlink`).
    altitude_frame : {"relative", "amsl"}
        Relative to home (frame 3, default) or above mean sea level (frame 0; needs the origin's altitude).
    fence : None, True or shapely.Polygon
        True: inclusion fence around the field and the route (:func:`skyloc.field.fence.fence_polygon`);
        a Polygon (local metres) is used as given after checking it contains the route.
    field : shapely.Polygon, optional
        The field for ``fence=True`` (default: :func:`field_from_plan`).
    drone : Drone
        Flight model for the estimate and the mission speed.
    hover_per_waypoint : float, optional
        Hold (s) at each ranging waypoint; default: the plan's own rule (:func:`~skyloc.field.route.plan_hover_s`:
        DIR 6 antenna switches, OMNI 0).
    require_battery : bool
        :func:`export_plan`: raise :class:`InfeasibleError` (nothing written) when the battery does
        not suffice; otherwise a warning in the result and ``estimate.battery_ok`` False.
    fence_margin : float
        Metres between route and fence.
    max_items : int, optional
        The flight controller's mission size (default per firmware, ``ITEM_LIMITS``): a mission file
        holding more is refused (nothing written; :func:`export_mission` splits it).
    rally : array_like, optional
        Rally points (n, 2), local metres (``--rally X,Y``): where the vehicle may return instead of
        home; written in the QGroundControl ``.plan`` at the plan's altitude above home, and
        refused outside the geofence or in a format without rally points.
    name : str
        The mission's name in a map file (:func:`export_plan` names it after the plan and the file).

    Examples
    --------
    >>> MissionOptions(firmware="ardupilot").with_keywords({"fence": True}).fence
    True
    """

    _where: ClassVar[str] = "export_plan"

    firmware: str = "px4"
    altitude_frame: str = "relative"
    fence: bool | Polygon | None = None
    field: Polygon | None = None
    drone: Drone = Drone()
    hover_per_waypoint: float | None = None
    require_battery: bool = False
    fence_margin: float = FENCE_MARGIN_M
    max_items: int | None = None
    rally: ArrayLike | None = None
    name: str = "skyloc mission"


def _options(options: Any, keywords: dict[str, Any], where: str) -> MissionOptions:
    if options is not None and not isinstance(options, MissionOptions):
        raise TypeError(f"{where}(): pass the mission options as a MissionOptions or as keywords "
                        f"(firmware=..., ...), not positionally; got {options!r}")
    return (options or MissionOptions()).with_keywords(keywords, where)


def render_plan(plan: Plan, frame: LocalFrame, fmt: str, options: MissionOptions | None = None,
                **keywords: Any) -> tuple[str, ExportResult]:
    """The file text of :func:`export_plan` and its result, checked, without writing (see there)."""
    o = _options(options, keywords, "render_plan")
    firmware, altitude_frame, fence, field, drone = o.firmware, o.altitude_frame, o.fence, o.field, o.drone
    hover_per_waypoint, fence_margin, max_items, name, rally = (o.hover_per_waypoint, o.fence_margin,
                                                                 o.max_items, o.name, o.rally)
    fmt = check_choice("--format", fmt, FORMATS)
    firmware = check_choice("--firmware", firmware, FIRMWARES)
    altitude_frame = check_choice("--altitude-frame", altitude_frame, ALTITUDE_FRAMES)
    if not isinstance(frame, LocalFrame):
        raise ParameterError(
            "A geographic export needs the plan's origin: give --origin LAT,LON[,ALT_AMSL]."
        )
    alt = _altitude(plan, frame, altitude_frame)
    if hover_per_waypoint is None:
        hover = plan_hover_s(plan, drone)
    else:
        hover = float(hover_per_waypoint)
    route: Route = build_route(plan, hover)
    est = flight_estimate(plan, drone, hover, route=route)
    fence_xy = _fence_xy(plan, route, fmt, fence, field, fence_margin)

    r_ll = _latlon(frame, route.points)
    home = Home(
        float(r_ll[0, 0]),
        float(r_ll[0, 1]),
        0.0 if frame.origin_alt_amsl is None else float(frame.origin_alt_amsl),
        frame.origin_alt_amsl is not None,
    )
    yaw = frame.heading_deg if plan_params(plan)["yaw"] == "x-axis" else None
    items = mission_items(r_ll[:, 0], r_ll[:, 1], route.hold_s, alt, home, firmware,
                          altitude_frame, drone.cruise_speed, fixed_yaw_deg=yaw)
    n_items, limit = item_budget(items, fmt, firmware, max_items)
    items_ok = limit is None or n_items <= limit

    poly_xy = dedupe_vertices(np.asarray(plan.polyline, float))
    wp_xy = np.asarray(plan.waypoints, float).reshape(-1, 2)
    fence_ll = None if fence_xy is None else _latlon(frame, fence_xy)
    rally_xy = _rally_xy(rally, fmt, fence_xy)
    if fmt == "qgc":
        doc = qgc_plan_document(items, home, firmware, altitude_frame, drone.cruise_speed, fence_ll,
                                None if rally_xy is None else _latlon(frame, rally_xy), float(plan.altitude))
        text = qgc_plan_text(doc)
    elif fmt == "wpl":
        text = wpl_text(items, home)
    elif fmt == "csv":
        text = csv_text(r_ll[:, 0], r_ll[:, 1], alt, altitude_frame, route.points)
    else:
        text = _map_text(fmt, plan, frame, poly_xy, wp_xy, hover, alt, altitude_frame, est, fence_ll,
                         name)
    err = _verify(fmt, text, frame, route, poly_xy, wp_xy, alt, altitude_frame)

    warnings = _warnings(plan, frame, fmt, firmware, est, n_items, limit, home)
    where = _where(plan, frame, route, field)
    if where is not None and where.swap_warning():
        warnings.append(where.swap_warning())
    res = ExportResult(
        format=fmt,
        firmware=firmware,
        altitude_frame=altitude_frame,
        altitude_frame_code=ALTITUDE_FRAMES[altitude_frame][0],
        altitude_m=alt,
        home=asdict(home),
        n_items=n_items,
        item_limit=limit,
        items_ok=items_ok,
        fence=fence_xy is not None,
        rally_points=0 if rally_xy is None else len(rally_xy),
        roundtrip_max_m=err,
        estimate=est,
        frame=frame.to_dict(),
        warnings=warnings,
        location=None if where is None else where.to_dict(),
    )
    return text, res


def _rally_xy(rally, fmt: str, fence_xy) -> np.ndarray | None:
    """Rally points (local metres, (n, 2)) checked: a .plan carries them, inside the fence if there is one."""
    if rally is None or len(rally) == 0:
        return None
    if fmt != "qgc":
        raise ParameterError(f"--rally: the {fmt} format carries no rally points; use --format qgc.")
    xy = np.asarray(rally, float).reshape(-1, 2)
    if not np.isfinite(xy).all():
        raise ParameterError("--rally: a rally point is not a finite X,Y (m).")
    if fence_xy is not None:
        fpoly = Polygon(fence_xy)
        out = [i for i, p in enumerate(xy) if not fpoly.covers(Point(p))]
        if out:
            x, y = xy[out[0]]
            raise ParameterError(f"--rally {x:g},{y:g} lies outside the geofence: move it inside, or drop --fence.")
    return xy


def _where(plan, frame: LocalFrame, route: Route, field: Polygon | None):
    """Where the field is and how far the route leaves it (:mod:`skyloc.field.location`), if known."""
    from .location import locate

    poly = field if field is not None else field_from_plan(plan)
    return None if poly is None else locate(poly, frame, route.points)


def _latlon(frame: LocalFrame, xy) -> np.ndarray:
    return np.column_stack(frame.to_wgs84(xy))


def _fence_xy(plan, route: Route, fmt: str, fence, field, margin: float) -> np.ndarray | None:
    """Vertices (local metres) of the inclusion fence, or None; checked to contain the route."""
    if fence is None or fence is False:
        return None
    if fmt not in _FENCE_FORMATS:
        raise ParameterError(
            f"--fence: the {fmt} format carries no geofence; use --format qgc (or kml/geojson "
            "to view it)."
        )
    if isinstance(fence, Polygon):
        fpoly = fence
    else:
        fpoly = fence_polygon(route.points, field if field is not None else field_from_plan(plan),
                              margin)
    check_fence(fpoly, route.points, margin=0.0)
    return np.asarray(fpoly.exterior.coords)[:-1]


def _map_text(fmt, plan, frame, poly_xy, wp_xy, hover, alt, altitude_frame, est, fence_ll,
              name) -> str:
    """KML or GeoJSON text: the path, the waypoints with their properties, the fence."""
    meaning = ALTITUDE_FRAMES[altitude_frame][1]
    path_ll, wp_ll = _latlon(frame, poly_xy), _latlon(frame, wp_xy)
    props = _wp_props(plan, hover, alt, altitude_frame)
    if fmt == "kml":
        desc = (f"{plan.algorithm} plan, {plan.length / 1000:.3f} km; altitude {alt:.2f} m "
                f"{meaning}; {frame.describe()}")
        return kml_text(name, path_ll, wp_ll, props, alt, altitude_frame, desc, fence_ll)
    meta = {"algorithm": plan.algorithm, "frame": frame.to_dict(), "altitude_frame": altitude_frame,
            "altitude_m": alt, "altitude_meaning": meaning, "flight_time_s": est.flight_time_s,
            "battery_ok": est.battery_ok}
    path_props = {"algorithm": plan.algorithm, "altitude_m": alt, "altitude_frame": altitude_frame,
                  "length_m": plan.length}
    return geojson_text(geojson_document(path_ll, wp_ll, props, path_props, fence_ll, meta))


def _warnings(plan, frame, fmt, firmware, est, n_items, limit, home) -> list[str]:
    out = []
    if not est.battery_ok:
        out.append(f"battery: {est.summary()}; split the mission over batteries, raise I_w or fly "
                   "a smaller field.")
    if fmt in _MISSION_FORMATS and not home.alt_known:
        out.append("home altitude unknown: written as 0 m AMSL (relative altitudes do not depend "
                   "on it; the autopilot sets home at arming).")
    if plan_params(plan)["yaw"] == "x-axis" and firmware == "ardupilot" and fmt in _MISSION_FORMATS:
        out.append(f"{plan.algorithm.upper()} on ArduPilot: set WP_YAW_BEHAVIOR = 0 so the nose (and the "
                   f"antennas) keep the x-axis bearing {frame.heading_deg:g} deg set after take-off.")
    return out


def _verify(
    fmt, text, frame: LocalFrame, route: Route, poly_xy, wp_xy, alt, altitude_frame
) -> float:
    """Parse ``text`` back; raise CheckFailedError unless it reproduces the plan (1 cm) and its altitudes."""
    rb = read_back(fmt, text)
    code = ALTITUDE_FRAMES[altitude_frame][0]
    want_frames = {code} if fmt in _MISSION_FORMATS else {altitude_frame}
    if rb.frames != want_frames:
        raise CheckFailedError(
            f"internal check failed: the {fmt} file's altitude frames {sorted(map(str, rb.frames))} "
            f"are not {altitude_frame}; nothing written."
        )
    if rb.alt.size == 0 or np.max(np.abs(rb.alt - alt)) > 1e-3:
        raise CheckFailedError(
            f"internal check failed: the {fmt} file's altitudes are not {alt:.3f} m; nothing written."
        )
    pairs = [(rb.path, route.points if fmt in ("qgc", "wpl", "csv") else poly_xy)]
    if rb.points is not None:
        pairs.append((rb.points, wp_xy))
    err = 0.0
    for got, want in pairs:
        if len(got) != len(want):
            raise CheckFailedError(
                f"internal check failed: the {fmt} file holds {len(got)} positions, the plan "
                f"{len(want)}; nothing written."
            )
        if len(want):
            back = frame.from_wgs84(got[:, 0], got[:, 1])
            err = max(err, float(np.max(np.hypot(*(back - want).T))))
    if (
        rb.hold is not None
        and fmt in _MISSION_FORMATS
        and not np.allclose(rb.hold, route.hold_s, atol=1e-6)
    ):
        raise CheckFailedError(
            f"internal check failed: the {fmt} file's hold times differ from the route's."
        )
    if err > TOL_M:
        raise CheckFailedError(
            f"internal check failed: the {fmt} file is {err * 1000:.1f} mm off the plan "
            f"(more than {TOL_M * 1000:g} mm); nothing written."
        )
    return err


def export_plan(plan: Plan, frame: LocalFrame, fmt: str | None, path: str | Path,
                options: MissionOptions | None = None, **keywords: Any) -> ExportResult:
    """Write ``plan`` as a mission file on the map.

    Parameters
    ----------
    plan : Plan
        The plan, in local metres (any planner).
    frame : LocalFrame
        Places the plan's local metres on WGS84 (``--origin``, ``--heading``).
    fmt : {"qgc", "wpl", "kml", "geojson", "csv"} or None
        None: from the suffix of ``path``.
    path : path
        Output file (written atomically).
    options : MissionOptions, optional
        How the mission is written: firmware, altitude frame, fence, drone, hover, battery rule,
        item limit, rally points, name (each described in :class:`MissionOptions`). Keywords of the
        same names are applied over it (the earlier signature, kept for one release).

    Returns
    -------
    ExportResult
        Format, firmware, altitude frame, home, number of mission items, the read-back error
        (``roundtrip_max_m``), the flight estimate and any warnings.

    Raises
    ------
    ParameterError, InputFileError, InfeasibleError, CheckFailedError, OutputError
        Bad options, AMSL without origin altitude, a fence that cuts the route, an insufficient
        battery with ``require_battery``, a failed read-back check, an unwritable path; nothing is
        written.

    Examples
    --------
    >>> import json, os, tempfile
    >>> from skyloc import Area, Drone, Radio, Scenario, get_planner
    >>> sc = Scenario(Area(200, 150), Radio(r=150), Drone(h=15))
    >>> plan = get_planner("omni").make_plan(sc, precision=0.6, i_w=5.0)
    >>> path = os.path.join(tempfile.mkdtemp(), "mission.plan")
    >>> res = export_plan(plan, LocalFrame(43.0921, 12.3884, 185.0), None, path)   # QGC from .plan
    >>> res.format, res.n_items, res.roundtrip_max_m < 1e-6
    ('qgc', 12, True)
    >>> with open(path) as fh:
    ...     json.load(fh)["fileType"]
    'Plan'
    """
    o = _options(options, keywords, "export_plan")
    fmt = format_from_suffix(path, fmt)
    check_writable(path, "-o")
    text, res = render_plan(plan, frame, fmt, replace(o, name=f"skyloc {plan.algorithm}: {Path(path).stem}"))
    _require_battery(res, o.require_battery)
    _require_items(res)
    atomic_write_text(path, text)
    return _with_path(res, path)


def export_plans(plans: Sequence[Plan], frame: LocalFrame, fmt: str | None, path: str | Path,
                 options: MissionOptions | None = None, **keywords: Any) -> list[ExportResult]:
    """One file per plan (sorties): ``stem_1.ext``, ``stem_2.ext``, ...; all checked before any is written.

    ``options`` (and keywords of the same names) are those of :func:`export_plan`;
    ``require_battery`` applies to every sortie.
    """
    o = _options(options, keywords, "export_plans")
    plans = list(plans)
    if not plans:
        raise ParameterError("export_plans needs at least one plan.")
    path = Path(path)
    fmt = format_from_suffix(path, fmt)
    rendered = []
    for i, (plan, out) in enumerate(zip(plans, sortie_paths(path, len(plans))), start=1):
        out = check_writable(out, "-o")
        text, res = render_plan(plan, frame, fmt, replace(o, name=f"skyloc {plan.algorithm}: sortie {i}"))
        _require_battery(res, o.require_battery, f"sortie {i}: ")
        _require_items(res, f"sortie {i}: ")
        rendered.append((out, text, res))
    return [_with_path(res, atomic_write_text(out, text)) for out, text, res in rendered]


def sortie_paths(path: str | Path, n: int) -> list[Path]:
    """The files of a mission split in ``n``: ``stem_1.ext`` ... ``stem_n.ext``, zero-padded to ``n``'s width."""
    path = Path(path)
    width = len(str(n))
    return [path.with_name(f"{path.stem}_{i:0{width}d}{path.suffix}") for i in range(1, n + 1)]


def item_budget(items: Sequence, fmt: str, firmware: str, max_items: int | None = None) -> tuple[int, int | None]:
    """Mission items the vehicle stores for ``items`` written as ``fmt``, and its limit (None: not a mission).

    A WPL file's line 0 (home) is stored too. The limit is ``max_items`` (``--max-items``), else
    ``ITEM_LIMITS[firmware]``; every mission writer (flat and terrain) counts here.
    """
    limit = None
    if fmt in _MISSION_FORMATS:
        limit = ITEM_LIMITS[firmware] if max_items is None else int(max_items)
    return len(items) + (1 if fmt == "wpl" else 0), limit


#: The way out of a mission too long, for a plan ``skyloc export --max-items`` splits.
SPLIT_HINT = ("skyloc export --max-items {limit} splits the mission into self-contained files "
              "(planning/mission_items.py), or raise I_w.")


def _require_items(res, prefix: str = "", way_out: str = SPLIT_HINT) -> None:
    """Never write a mission the flight controller would truncate (issue 24).

    ``res`` has ``items_ok``, ``n_items``, ``item_limit``, ``firmware`` (an :class:`ExportResult`, a
    terrain export); ``way_out`` ends the message (``{limit}`` is filled in).
    """
    if not res.items_ok:
        raise InfeasibleError(
            f"{prefix}{res.n_items} mission items exceed the {res.item_limit} a {res.firmware} flight controller "
            f"stores (--max-items); nothing written: {way_out.format(limit=res.item_limit)}",
            constraint="mission items")


def _require_battery(res: ExportResult, require: bool, prefix: str = "") -> None:
    if require and not res.estimate.battery_ok:
        raise InfeasibleError(
            f"{prefix}--require-battery: {res.estimate.summary()}; nothing written."
        )


def _with_path(res: ExportResult, path) -> ExportResult:
    from dataclasses import replace

    return replace(res, path=str(path))
