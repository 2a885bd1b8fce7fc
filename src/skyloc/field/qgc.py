"""QGroundControl ``.plan`` (JSON) and MAVLink ``QGC WPL 110`` (text) from mission items.

The ``.plan`` layout follows QGroundControl's loader (PlanMasterController::loadFromFile,
MissionController::_loadJsonMissionFileV2, MissionItem::load, GeoFenceController::load,
QGCFencePolygon::loadFromJson, RallyPointController::load):

* root: ``fileType`` "Plan", ``version`` 1, ``groundStation`` (string), and the objects
  ``mission``, ``geoFence``, ``rallyPoints`` (all three required);
* ``mission``: ``version`` 2, ``firmwareType`` (MAV_AUTOPILOT, required), ``vehicleType``,
  ``cruiseSpeed``, ``hoverSpeed``, ``globalPlanAltitudeMode`` (1 relative, 2 absolute, 4 terrain frame:
  QGroundControlQmlGlobal::AltMode, re-read at the source in docs/decisions/terrain.md sec. 6),
  ``plannedHomePosition`` [lat, lon, AMSL alt] (required, altitude required), ``items``;
* each item: ``type`` "SimpleItem", ``command``, ``frame``, ``params`` (exactly 7; NaN as null),
  ``autoContinue`` (bool), ``doJumpId`` (1, 2, ...; home is 0 and not an item);
* ``geoFence``: ``version`` 2, ``circles`` [], ``polygons`` [{``version`` 1, ``inclusion``,
  ``polygon`` [[lat, lon], ...]}]; ``rallyPoints``: ``version`` 2, ``points`` [[lat, lon, alt], ...]
  (RallyPointController::save; the altitude is relative to home, as QGroundControl uploads rally
  points in MAV_FRAME_GLOBAL_RELATIVE_ALT).

WPL (read by pymavlink's ``MAVWPLoader`` and QGroundControl's ``_loadTextMissionFile``): the line
``QGC WPL 110``, then one tab-separated line per item: index, current, frame, command, p1..p4, lat,
lon, alt, autocontinue; item 0 is home (frame 0, AMSL). Latitudes and longitudes are written with
9 decimals (0.1 mm); pymavlink's own writer uses 6 (0.11 m), too coarse for a 1 cm round trip.
"""

from __future__ import annotations

import json
import math

import numpy as np

from .mavlink import FIRMWARES, MAV_FRAME_GLOBAL, MAV_TYPE_QUADROTOR, Home, MissionItem

__all__ = ["qgc_plan_document", "qgc_plan_text", "wpl_text", "PLAN_FILE_VERSION", "MISSION_VERSION"]

PLAN_FILE_VERSION = 1
MISSION_VERSION = 2
GEOFENCE_VERSION = 2
FENCE_POLYGON_VERSION = 1
RALLY_VERSION = 2
#: QGroundControlQmlGlobal::AltMode
_ALT_MODE = {"relative": 1, "amsl": 2, "terrain": 4}  # 4 = AltitudeModeTerrainFrame (issue 26)


def _json_num(v: float):
    return None if math.isnan(v) else float(v)


def qgc_plan_document(
    items: list[MissionItem],
    home: Home,
    firmware: str,
    altitude_frame: str,
    speed: float,
    fence_latlon: np.ndarray | None = None,
    rally_latlon: np.ndarray | None = None,
    rally_alt: float = 0.0,
) -> dict:
    """The ``.plan`` JSON object (module docstring).

    ``fence_latlon`` (n, 2) adds an inclusion polygon, ``rally_latlon`` (n, 2) rally points at
    ``rally_alt`` metres above home.
    """
    polygons = []
    if fence_latlon is not None:
        polygons.append(
            {
                "version": FENCE_POLYGON_VERSION,
                "inclusion": True,
                "polygon": [[float(a), float(b)] for a, b in np.asarray(fence_latlon)],
            }
        )
    return {
        "fileType": "Plan",
        "version": PLAN_FILE_VERSION,
        "groundStation": "skyloc",
        "mission": {
            "version": MISSION_VERSION,
            "firmwareType": FIRMWARES[firmware],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "cruiseSpeed": float(speed),
            "hoverSpeed": float(speed),
            "globalPlanAltitudeMode": _ALT_MODE[altitude_frame],
            "plannedHomePosition": [home.lat, home.lon, home.alt_amsl],
            "items": [
                {
                    "type": "SimpleItem",
                    "command": it.command,
                    "frame": it.frame,
                    "params": [_json_num(p) for p in it.params],
                    "autoContinue": bool(it.autocontinue),
                    "doJumpId": i,
                }
                for i, it in enumerate(items, start=1)
            ],
        },
        "geoFence": {"circles": [], "polygons": polygons, "version": GEOFENCE_VERSION},
        "rallyPoints": {"points": [[float(a), float(b), float(rally_alt)] for a, b in
                                   (np.zeros((0, 2)) if rally_latlon is None else np.asarray(rally_latlon))],
                        "version": RALLY_VERSION},
    }


def qgc_plan_text(doc: dict) -> str:
    """JSON text of a .plan document (NaN never appears: it is null)."""
    return json.dumps(doc, indent=4, allow_nan=False) + "\n"


def _f(v: float, digits: int) -> str:
    return "nan" if math.isnan(v) else f"{v:.{digits}f}"


def wpl_text(items: list[MissionItem], home: Home) -> str:
    """``QGC WPL 110`` text: home as item 0 (frame 0, AMSL), then the items."""
    lines = ["QGC WPL 110"]
    rows = [
        MissionItem(16, MAV_FRAME_GLOBAL, (0.0, 0.0, 0.0, 0.0, home.lat, home.lon, home.alt_amsl))
    ] + list(items)
    for i, it in enumerate(rows):
        p = it.params
        lines.append(
            "\t".join(
                [
                    str(i),
                    "1" if i == 0 else "0",
                    str(it.frame),
                    str(it.command),
                    *(_f(v, 6) for v in p[:4]),
                    _f(p[4], 9),
                    _f(p[5], 9),
                    _f(p[6], 3),
                    "1" if it.autocontinue else "0",
                ]
            )
        )
    return "\n".join(lines) + "\n"
