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

The route exported is the plan's densified route (``TerrainPlan.route_xy``, whose straight legs
the plan checked against the DEM; autopilots interpolate altitude linearly between items) with the
hover stops of :func:`~skyloc.field.route.build_route`. Every file is read back from its text
(:func:`~skyloc.field.readback.read_back`): positions within ``TOL_M``, the frame codes the
requested ones, the altitudes, brought back to AMSL, within 1 cm of the plan's; and the minimum
clearance above the DEM along the read-back route is reported (refused if below the plan's).
A mission longer than the flight controller stores is refused as by the flat exporter
(``field.export._require_items``, ``item_budget``): a terrain plan is not split by ``--max-items``.
"""

from __future__ import annotations

from dataclasses import dataclass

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

__all__ = ["TerrainExport", "export_terrain_plan", "FRAMES"]

FRAMES = {**ALTITUDE_FRAMES, **TERRAIN_FRAME}

#: The way out of a terrain mission too long: ``--max-items`` does not split a plan over a DEM (its
#: densified route and clearance are checked as one mission; splitting them is not implemented).
TERRAIN_SPLIT_HINT = ("a plan over a DEM is not split by --max-items (its route follows the DEM as one "
                      "mission): give skyloc export --max-items N only if the flight controller stores N items "
                      "(default px4 500, ardupilot 700), or split the field.")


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

    @property
    def items_ok(self) -> bool:
        """The flight controller stores every item (``field.export.item_budget``)."""
        return self.item_limit is None or self.n_items <= self.item_limit

    def to_dict(self) -> dict:
        """JSON form (without the text)."""
        return {"format": self.fmt, "altitude_frame": self.altitude_frame, "frame_code": self.frame_code,
                "warnings": list(self.warnings), "min_clearance_m": self.min_clearance_m,
                "max_altitude_error_m": self.max_altitude_error_m, "items": self.n_items,
                "item_limit": self.item_limit}


def _dense_route(tp, drone):
    """The plan's route with its hover stops.

    The vertices of ``tp.route_xy`` (whose altitude profile the plan checked) merged with those of
    :func:`~skyloc.field.route.build_route` (the hovers).
    """
    route = build_route(tp.plan, plan_hover_s(tp.plan, drone))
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


def export_terrain_plan(tp, ground, frame: LocalFrame, fmt: str = "qgc", firmware: str = "px4",
                        altitude_frame: str = "amsl", drone=None, max_items: int | None = None) -> TerrainExport:
    """Write ``tp`` as a QGC ``.plan`` (``fmt="qgc"``) or ``QGC WPL 110`` (``"wpl"``) text (module doc).

    Raises
    ------
    ParameterError
        unknown format, firmware or altitude frame.
    InfeasibleError
        more mission items than the flight controller stores (``max_items``, default per firmware:
        ``field.mavlink.ITEM_LIMITS``); a terrain plan is not split (``TERRAIN_SPLIT_HINT``).
    CheckFailedError
        the text read back differs from the plan (positions, frames, altitudes) or its route comes
        closer to the DEM than the plan's clearance.
    """
    from ..scenario import Drone

    drone = drone or Drone()
    fmt = check_choice("--format", fmt, ("qgc", "wpl"))
    firmware = check_choice("--firmware", firmware, FIRMWARES)
    altitude_frame = check_choice("--altitude-frame", altitude_frame, FRAMES)
    code = FRAMES[altitude_frame][0]
    xy, hold, z = _dense_route(tp, drone)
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
    back = read_back(fmt, text)
    if back.frames != {code}:
        raise CheckFailedError(f"Read back: altitude frames {sorted(back.frames)}, not {code}; nothing written.")
    bxy = frame.from_wgs84(back.path[:, 0], back.path[:, 1])
    pos_err = float(np.hypot(*(bxy - xy).T).max())
    if pos_err > TOL_M:
        raise CheckFailedError(f"Read back: positions {pos_err:.3f} m off the plan (> {TOL_M} m); nothing written.")
    b_alt = np.asarray(back.alt, float)[1:]  # item 0 is the take-off
    gb = ground.height(bxy)
    amsl_back = {"amsl": b_alt, "relative": b_alt + float(back.home[2]), "terrain": b_alt + gb}[altitude_frame]
    alt_err = float(np.abs(amsl_back - z).max())
    # between items the autopilot flies straight lines, altitude linear: check the ground there too
    t = np.linspace(0.0, 1.0, 6)[:, None, None]
    seg_xy = (bxy[:-1] + t * (bxy[1:] - bxy[:-1])).reshape(-1, 2)
    seg_z = (amsl_back[:-1] + t[..., 0] * (amsl_back[1:] - amsl_back[:-1])).reshape(-1)
    clearance = float(min((amsl_back - gb).min(), (seg_z - ground.height(seg_xy)).min()))
    if alt_err > 0.01 or clearance < tp.clearance - 0.01:
        raise CheckFailedError(f"Read back: altitudes {alt_err:.3f} m off the plan, minimum clearance "
                               f"{clearance:.2f} m "
                               f"above the DEM (plan: {tp.clearance:g} m); nothing written.")
    n_items, limit = item_budget(items, fmt, firmware, max_items)
    ex = TerrainExport(text, fmt, altitude_frame, code, tuple(warnings), clearance, alt_err, n_items, firmware, limit)
    # the flat exporter's rule (issue 24): the caller writes nothing a flight controller would truncate
    _require_items(ex, way_out=TERRAIN_SPLIT_HINT)
    return ex
