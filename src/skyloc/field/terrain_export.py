"""Mission files of a terrain plan, one altitude per vertex, read back and checked (issue 26).

``--altitude-frame`` for a :class:`~skyloc.planning.relief.TerrainPlan`:

* ``amsl`` -- MAV_FRAME_GLOBAL (0), QGC AltitudeMode 2 (absolute): the plan's own AMSL altitudes;
  the frame the guarantee is computed in (recommended);
* ``relative`` -- MAV_FRAME_GLOBAL_RELATIVE_ALT (3), AltitudeMode 1: AMSL minus the DEM's height at
  the take-off (the route's first vertex). Correct only if the drone takes off there: **warned**
  for a terrain-following plan (a take-off elsewhere shifts every waypoint, and a reader who takes
  "relative" for "above the ground" is wrong by the relief);
* ``terrain`` -- MAV_FRAME_GLOBAL_TERRAIN_ALT (10), AltitudeMode 4 (terrain frame): AMSL minus the
  DEM under each vertex. The autopilot follows *its own* terrain data (ArduPilot's terrain
  database, SRTM; PX4 a distance sensor), not this DEM: **warned**, the guarantee holds to within
  their difference.

The route exported is the plan's densified route (``TerrainPlan.route_xy``) with the hover stops of
:func:`~skyloc.field.route.build_route`, **simplified** (:func:`~skyloc.field.terrain_profile.simplify_profile`):
the fewest vertices (greedily) whose straight legs keep the clearance above the DEM (sampled finer
than its pixel) and, at every ranging waypoint, an altitude within the design's band -- the
altitudes whose relative height to every node of the waypoint's reach stays within the plan's
h_design (``tp.relief``: U = z - h_hi + h_design, L = z - h_lo - h_design), which is what the plan's
independent check accepts; a constant-AMSL plan keeps its altitude as a floor (it stays level). The
horizontal path and the hover stops are unchanged. Every file is read back from its text
(:func:`~skyloc.field.readback.read_back`): positions within ``TOL_M``, the frame codes the
requested ones, the altitudes, brought back to AMSL, within 1 cm of the simplified profile; the
minimum clearance above the DEM along the read-back legs (:func:`~skyloc.field.terrain_profile.leg_clearance`,
sampled every quarter pixel) is reported and refused below the plan's, and every waypoint's
read-back altitude must lie in the band. In the ``terrain`` frame the autopilot flies its own terrain
data plus a height interpolated between the items, so the profile is simplified, and checked, in that
height (:func:`simplified_route`). A mission longer than the flight controller stores is
refused as by the flat exporter (``field.export._require_items``, ``item_budget``);
:func:`skyloc.planning.terrain_mission.export_terrain_mission` splits it into sorties first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._compat import plan_params
from ..exceptions import CheckFailedError
from .export import _require_items, item_budget
from .geodesy import LocalFrame
from .mavlink import ALTITUDE_FRAMES, FIRMWARES, TERRAIN_FRAME, Home, check_choice, mission_items
from .polyline import arc_positions
from .qgc import qgc_plan_document, qgc_plan_text, wpl_text
from .readback import TOL_M, read_back
from .route import build_route, plan_hover_s
from .terrain import FlatGround
from .terrain_profile import fixed_vertices, leg_clearance, simplify_profile

if TYPE_CHECKING:  # annotations only (planning and the scenario sit above field)
    from numpy.typing import ArrayLike

    from ..planning.relief import TerrainPlan
    from ..scenario import Drone
    from .terrain import Ground

__all__ = ["TerrainExport", "export_terrain_plan", "design_band", "simplified_route", "FRAMES"]

FRAMES = {**ALTITUDE_FRAMES, **TERRAIN_FRAME}

#: The way out of a terrain mission too long for one file (``export_terrain_plan`` writes one).
TERRAIN_SPLIT_HINT = ("skyloc export PLAN --dem DEM --max-items {limit} (planning.terrain_mission) splits it into "
                      "sorties of at most {limit} items, each from home back home, or raise I_w.")
#: Read-back tolerance (m) of the altitudes, the clearance and the band.
ALT_TOL_M = 0.01


@dataclass(frozen=True)
class TerrainExport:
    """The text written, its frame, warnings, and what the read-back found."""

    text: str
    fmt: str
    altitude_frame: str
    frame_code: int
    warnings: tuple
    min_clearance_m: float
    max_altitude_error_m: float
    n_items: int
    firmware: str = "px4"
    item_limit: int | None = None
    n_items_unsimplified: int | None = None
    path: str | None = None
    route_xy: np.ndarray | None = field(default=None, repr=False, compare=False)  # the legs written (local m)
    route_z: np.ndarray | None = field(default=None, repr=False, compare=False)  # their AMSL altitudes
    flight_time_s: float | None = None

    @property
    def items_ok(self) -> bool:
        """The flight controller stores every item (``field.export.item_budget``)."""
        return self.item_limit is None or self.n_items <= self.item_limit

    def to_dict(self) -> dict:
        """JSON form (without the text)."""
        return {**({} if self.path is None else {"path": self.path}), "format": self.fmt,
                "altitude_frame": self.altitude_frame, "frame_code": self.frame_code,
                "warnings": list(self.warnings), "min_clearance_m": self.min_clearance_m,
                "max_altitude_error_m": self.max_altitude_error_m, "items": self.n_items,
                "item_limit": self.item_limit, "items_unsimplified": self.n_items_unsimplified,
                **({} if self.flight_time_s is None else {"flight_time_s": self.flight_time_s})}


def _dense_route(tp, drone, hover_s: float | None = None):
    """The plan's route with its hover stops.

    The vertices of ``tp.route_xy`` (whose altitude profile the plan checked) merged with those of
    :func:`~skyloc.field.route.build_route` (the hovers).
    """
    route = build_route(tp.plan, plan_hover_s(tp.plan, drone) if hover_s is None else hover_s)
    s_tp = arc_positions(tp.route_xy, tp.route_xy)
    s_rt = arc_positions(tp.route_xy, np.asarray(route.points, float))
    s_all = np.concatenate([s_tp, s_rt])
    hold = np.concatenate([np.zeros(len(s_tp)), np.asarray(route.hold_s, float)])
    order = np.lexsort((-hold, s_all))
    s_all, hold = s_all[order], hold[order]
    keep = np.r_[True, np.diff(s_all) > 1e-6]
    grp = np.cumsum(keep) - 1
    hold_k = np.zeros(keep.sum())
    np.maximum.at(hold_k, grp, hold)
    s_k = s_all[keep]
    xy = np.column_stack([np.interp(s_k, s_tp, tp.route_xy[:, 0]), np.interp(s_k, s_tp, tp.route_xy[:, 1])])
    return xy, hold_k, np.interp(s_k, s_tp, tp.route_z)


def design_band(tp: TerrainPlan, xy: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc positions along ``xy`` of ``tp``'s ranging waypoints and the lowest / highest altitude of each.

    From the plan's relief at its own altitudes (``relative height = z - ground - antenna`` over the
    waypoint's reach, h_lo <= it <= h_hi): flown at z', the relative heights are shifted by z' - z, so
    max(z' - z + h_hi, z - z' - h_lo) <= h_design is L = z - h_lo - h_design <= z' <= z - h_hi + h_design = U.
    """
    s_w = arc_positions(xy, tp.plan.waypoints)
    z = np.asarray(tp.z, float)
    return s_w, z - tp.relief.h_lo - tp.h_design, z - tp.relief.h_hi + tp.h_design


def simplified_route(tp: TerrainPlan, ground: Ground, drone: Drone, step: float | None = None,
                     altitude_frame: str = "amsl", hover_s: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The route exported: dense vertices, hover times, AMSL altitudes, and the dense vertex count (module doc).

    In the ``terrain`` frame the autopilot flies each leg at its terrain data plus the height above
    it interpolated linearly between the items, not a straight 3-D line: the profile is simplified in
    that height (over flat ground, the clearance a lower bound, the band shifted by the ground under
    each waypoint) and returned in AMSL at the kept vertices.
    """
    xy, hold, z = _dense_route(tp, drone, hover_s)
    s_w, lo, hi = design_band(tp, xy)
    keep, floor = fixed_vertices(xy, hold), (z if tp.mode == "amsl" else None)
    if altitude_frame == "terrain":
        g, g_w = ground.height(xy), ground.height(tp.plan.waypoints)
        idx, agl = simplify_profile(xy, z - g, FlatGround(0.0), tp.clearance, keep, s_w, lo - g_w, hi - g_w,
                                    floor=None if floor is None else floor - g, step=step, land_at=z[-1] - g[-1])
        return xy[idx], hold[idx], agl + g[idx], len(xy)
    idx, zs = simplify_profile(xy, z, ground, tp.clearance, keep, s_w, lo, hi, floor=floor, step=step, land_at=z[-1])
    return xy[idx], hold[idx], zs, len(xy)


def export_terrain_plan(tp: TerrainPlan, ground: Ground, frame: LocalFrame, fmt: str = "qgc", firmware: str = "px4",
                        altitude_frame: str = "amsl", drone: Drone | None = None, max_items: int | None = None,
                        simplify: bool = True, require_items: bool = True,
                        hover_s: float | None = None) -> TerrainExport:
    """Write ``tp`` as a QGC ``.plan`` (``fmt="qgc"``) or ``QGC WPL 110`` (``"wpl"``) text (module doc).

    ``simplify=False`` writes every vertex of the densified route (the reference the tests compare with);
    ``require_items=False`` returns a mission over the item limit (``items_ok`` False) instead of raising;
    ``hover_s`` replaces the plan's hover rule at every ranging waypoint (``skyloc export --hover``).

    Raises
    ------
    ParameterError
        unknown format, firmware or altitude frame.
    InfeasibleError
        more mission items than the flight controller stores (``max_items``, default per firmware:
        ``field.mavlink.ITEM_LIMITS``); :func:`skyloc.planning.terrain_mission.export_terrain_mission` splits.
    CheckFailedError
        the text read back differs from the plan (positions, frames, altitudes), its legs come closer
        to the DEM than the plan's clearance, or a waypoint's altitude leaves the design's band.
    """
    from ..scenario import Drone

    drone = drone or Drone()
    fmt = check_choice("--format", fmt, ("qgc", "wpl"))
    firmware = check_choice("--firmware", firmware, FIRMWARES)
    altitude_frame = check_choice("--altitude-frame", altitude_frame, FRAMES)
    code = FRAMES[altitude_frame][0]
    if simplify:
        xy, hold, z, n_dense = simplified_route(tp, ground, drone, altitude_frame=altitude_frame, hover_s=hover_s)
    else:
        xy, hold, z = _dense_route(tp, drone, hover_s)
        n_dense = len(xy)
    g = ground.height(xy)
    home_amsl = float(tp.home_ground)
    alt = {"amsl": z, "relative": z - home_amsl, "terrain": z - g}[altitude_frame]
    warnings = []
    if altitude_frame == "relative" and tp.mode == "follow":
        warnings.append(f"relative altitudes of a terrain-following plan are above the take-off point (DEM height "
                        f"{home_amsl:.1f} m AMSL), not above the ground: take off exactly at the planned home, or "
                        "export --altitude-frame amsl.")
    if altitude_frame == "terrain":
        warnings.append("the autopilot follows its own terrain data (ArduPilot's terrain database, PX4's distance "
                        "sensor), not this DEM: the guarantee holds only within their difference; prefer amsl.")
    lat, lon = frame.to_wgs84(xy)
    home = Home(float(lat[0]), float(lon[0]), home_amsl, True)
    # DIR's six sectors are fixed to the area's axes: hold the nose as the flat exporter does (field.md sec. 6)
    fixed_yaw = plan_params(tp.plan)["yaw"] == "x-axis"
    yaw = frame.heading_deg if fixed_yaw else None
    items = mission_items(lat, lon, hold, alt, home, firmware, altitude_frame, drone.cruise_speed,
                          fixed_yaw_deg=yaw)
    if fixed_yaw and firmware.lower() == "ardupilot":
        warnings.append(f"{tp.plan.algorithm.upper()} on ArduPilot: set WP_YAW_BEHAVIOR = 0 so the nose (and the "
                        f"antennas) keep the x-axis bearing {frame.heading_deg:g} deg set after take-off.")
    if fmt == "qgc":
        text = qgc_plan_text(qgc_plan_document(items, home, firmware, altitude_frame, drone.cruise_speed))
    else:
        text = wpl_text(items, home)
    clearance, alt_err = _read_back_check(tp, ground, frame, fmt, text, code, altitude_frame, xy, z)
    n_items, limit = item_budget(items, fmt, firmware, max_items)
    ex = TerrainExport(text, fmt, altitude_frame, code, tuple(warnings), clearance, alt_err, n_items, firmware, limit,
                       n_items + n_dense - len(xy), route_xy=xy, route_z=z)
    # the flat exporter's rule (issue 24): the caller writes nothing a flight controller would truncate
    if require_items:
        _require_items(ex, way_out=TERRAIN_SPLIT_HINT)
    return ex


def _read_back_check(tp, ground, frame, fmt, text, code, altitude_frame, xy, z) -> tuple[float, float]:
    """The file's text parsed again: frames, positions, AMSL altitudes, clearance along its legs, the band.

    Returns the minimum clearance (m) above the DEM along the read-back legs and the largest altitude
    difference to the profile written; raises :class:`CheckFailedError` otherwise (module doc).
    """
    back = read_back(fmt, text)
    if back.frames != {code}:
        raise CheckFailedError(f"Read back: altitude frames {sorted(back.frames)}, not {code}; nothing written.")
    bxy = frame.from_wgs84(back.path[:, 0], back.path[:, 1])
    if len(bxy) != len(xy):
        raise CheckFailedError(f"Read back: {len(bxy)} waypoints, not {len(xy)}; nothing written.")
    pos_err = float(np.hypot(*(bxy - xy).T).max())
    if pos_err > TOL_M:
        raise CheckFailedError(f"Read back: positions {pos_err:.3f} m off the plan (> {TOL_M} m); nothing written.")
    b_alt = np.asarray(back.alt, float)[1:]  # item 0 is the take-off
    assert back.home is not None  # the two formats written here (qgc, wpl) always carry the home position
    amsl_back = {"amsl": b_alt, "relative": b_alt + float(back.home[2]),
                 "terrain": b_alt + ground.height(bxy)}[altitude_frame]
    alt_err = float(np.abs(amsl_back - z).max())
    s_w, lo, hi = design_band(tp, xy)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    if altitude_frame == "terrain":
        # the autopilot holds its terrain data + the height above it, linear between the items
        clearance = leg_clearance(bxy, b_alt, FlatGround(0.0))
        z_w = ground.height(tp.plan.waypoints) + np.interp(s_w, s, b_alt)
    else:
        # straight lines between the items, altitude linear: the ground along every leg
        clearance = leg_clearance(bxy, amsl_back, ground)
        z_w = np.interp(s_w, s, amsl_back)
    band_err = float(max((lo - z_w).max(), (z_w - hi).max(), 0.0)) if len(z_w) else 0.0
    if alt_err > ALT_TOL_M or clearance < tp.clearance - ALT_TOL_M or band_err > ALT_TOL_M:
        raise CheckFailedError(f"Read back: altitudes {alt_err:.3f} m off the plan, minimum clearance "
                               f"{clearance:.2f} m above the DEM (plan: {tp.clearance:g} m), waypoint altitudes "
                               f"{band_err:.3f} m outside the design's band; nothing written.")
    return clearance, alt_err
