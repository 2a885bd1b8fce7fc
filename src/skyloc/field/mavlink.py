"""MAVLink mission items of a route: take-off, speed, one waypoint per route vertex, return to launch.

The numbers are MAVLink's common message set (the tests compare them with pymavlink's):

* commands: MAV_CMD_NAV_WAYPOINT = 16 (param 1 = hold time s, param 4 = yaw deg),
  MAV_CMD_NAV_RETURN_TO_LAUNCH = 20, MAV_CMD_NAV_TAKEOFF = 22, MAV_CMD_CONDITION_YAW = 115,
  MAV_CMD_DO_CHANGE_SPEED = 178 (param 1 = 1 ground speed, param 2 = m/s, param 3 = -1 no throttle change);
* frames: MAV_FRAME_GLOBAL = 0 (altitude above mean sea level), MAV_FRAME_MISSION = 2 (no position),
  MAV_FRAME_GLOBAL_RELATIVE_ALT = 3 (altitude above home), MAV_FRAME_GLOBAL_TERRAIN_ALT = 10 (above the
  ground; terrain plans only) -- common.xml's values, re-read in docs/decisions/terrain.md sec. 6;
* autopilots: MAV_AUTOPILOT_ARDUPILOTMEGA = 3, MAV_AUTOPILOT_PX4 = 12; vehicle MAV_TYPE_QUADROTOR = 2.

Choices (docs/decisions/field.md, sec. 6): the speed item makes the vehicle fly at the speed the
flight estimate assumes (the ``cruiseSpeed``/``hoverSpeed`` of a .plan are only QGroundControl's
own estimates); yaw is left to the autopilot (NaN on PX4, 0 = ignored on ArduPilot) except for DIR,
whose six sectors are fixed to the area's axes (Table 7.1, psi = 0 along +x): the nose is held at
the x axis' bearing (param 4 on PX4; one CONDITION_YAW after take-off on ArduPilot, which also
needs WP_YAW_BEHAVIOR = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError

__all__ = [
    "MissionItem",
    "Home",
    "mission_items",
    "ALTITUDE_FRAMES",
    "FIRMWARES",
    "MAV_CMD_NAV_WAYPOINT",
    "MAV_CMD_NAV_RETURN_TO_LAUNCH",
    "MAV_CMD_NAV_TAKEOFF",
    "MAV_CMD_CONDITION_YAW",
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_FRAME_GLOBAL",
    "MAV_FRAME_MISSION",
    "MAV_FRAME_GLOBAL_RELATIVE_ALT",
    "MAV_FRAME_GLOBAL_TERRAIN_ALT",
    "TERRAIN_FRAME",
    "MAV_TYPE_QUADROTOR",
    "ITEM_LIMITS",
]

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_CONDITION_YAW = 115
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_TYPE_QUADROTOR = 2

#: --firmware -> MAV_AUTOPILOT
FIRMWARES = {"px4": 12, "ardupilot": 3}
#: --altitude-frame -> (MAV_FRAME, what the altitude means)
ALTITUDE_FRAMES = {
    "relative": (
        MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT = 3)",
    ),
    "amsl": (MAV_FRAME_GLOBAL, "above mean sea level (MAV_FRAME_GLOBAL = 0)"),
}
#: The terrain frame (issue 26): only terrain plans (field/terrain_export.py) are written in it.
TERRAIN_FRAME = {"terrain": (MAV_FRAME_GLOBAL_TERRAIN_ALT,
                             "above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT = 10)")}
#: Largest mission a flight controller stores (items; ``skyloc export --max-items`` defaults,
#: docs/decisions/field.md sec. 8). PX4: NUM_MISSIONS_SUPPORTED on NuttX boards was 2000 until
#: PX4-Autopilot PR #18827 (v1.13, Dec 2021: "reduce NUM_MISSIONS_SUPPORTED from 2000->500 so RAM
#: backend is viable"); PR #24252 (2025) raised it to 1000 except on RAM_CONSTRAINED_SYSTEM boards,
#: which keep 500, and it is now a board Kconfig value: 500 is the figure every current board stores.
#: ArduPilot: the board's storage, (bytes - 4) / 15 per item (AP_Mission.cpp): "AC3.3 supports
#: something like 700+ waypoints" on Pixhawk (ArduPilot issue #1132), "on pixhawk if I have more then
#: 700 waypoints I might drop some" (issue #2391; 107 on an APM2); beyond it the last item is
#: overwritten (issue #7254), i.e. the mission is silently truncated. BRD_SD_MISSION raises it.
ITEM_LIMITS = {"px4": 500, "ardupilot": 700}


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (params 5-7 = lat, lon, alt for positional commands; NaN allowed)."""

    command: int
    frame: int
    params: tuple[float, float, float, float, float, float, float]
    autocontinue: bool = True


@dataclass(frozen=True)
class Home:
    """Planned home (= the route's first vertex): degrees, and its ground altitude AMSL (0 if unknown)."""

    lat: float
    lon: float
    alt_amsl: float
    alt_known: bool


def check_choice(option: str, value: str, choices) -> str:
    v = str(value).lower()
    if v not in choices:
        raise ParameterError(f"{option} {value!r} is not one of {', '.join(choices)}.")
    return v


def mission_items(
    lat: np.ndarray,
    lon: np.ndarray,
    hold_s: np.ndarray,
    altitude: float,
    home: Home,
    firmware: str,
    altitude_frame: str,
    speed: float,
    fixed_yaw_deg: float | None = None,
) -> list[MissionItem]:
    """The mission of a route: take-off, [yaw,] speed, one NAV_WAYPOINT per vertex, RTL.

    Parameters
    ----------
    lat, lon, hold_s : arrays (k,)
        Route vertices (degrees) and hover time at each (s).
    altitude : float or array (k,)
        The altitude written in every positional item, already in ``altitude_frame`` (m); one per
        vertex for a terrain plan (take-off at the first).
    home : Home
        Take-off position.
    firmware : {"px4", "ardupilot"}
    altitude_frame : {"relative", "amsl", "terrain"}
    speed : float
        Ground speed (m/s) for the DO_CHANGE_SPEED item.
    fixed_yaw_deg : float, optional
        Hold the nose at this compass bearing (DIR); None lets the autopilot choose.
    """
    firmware = check_choice("--firmware", firmware, FIRMWARES)
    frames = {**ALTITUDE_FRAMES, **TERRAIN_FRAME}
    frame = frames[check_choice("--altitude-frame", altitude_frame, frames)][0]
    if fixed_yaw_deg is not None and firmware == "px4":
        yaw = float(fixed_yaw_deg) % 360.0
    else:
        yaw = math.nan if firmware == "px4" else 0.0
    alts = np.broadcast_to(np.asarray(altitude, float), np.shape(lat))
    alt = float(alts[0]) if alts.size else float(np.asarray(altitude, float).ravel()[0])
    items = [MissionItem(MAV_CMD_NAV_TAKEOFF, frame, (0.0, 0.0, 0.0, yaw, home.lat, home.lon, alt))]
    if fixed_yaw_deg is not None and firmware == "ardupilot":
        # absolute heading (param 4 = 0), default rate (0), the shorter way round (param 3 = 0)
        items.append(
            MissionItem(
                MAV_CMD_CONDITION_YAW,
                MAV_FRAME_MISSION,
                (float(fixed_yaw_deg) % 360.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            )
        )
    items.append(
        MissionItem(
            MAV_CMD_DO_CHANGE_SPEED,
            MAV_FRAME_MISSION,
            (1.0, float(speed), -1.0, 0.0, 0.0, 0.0, 0.0),
        )
    )
    for la, lo, hd, al in zip(
        np.asarray(lat, float), np.asarray(lon, float), np.asarray(hold_s, float), alts
    ):
        items.append(
            MissionItem(
                MAV_CMD_NAV_WAYPOINT, frame, (float(hd), 0.0, 0.0, yaw, float(la), float(lo), float(al))
            )
        )
    items.append(MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, (0.0,) * 7))
    return items
