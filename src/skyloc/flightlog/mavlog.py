"""ArduPilot DataFlash (``.bin``) and MAVLink telemetry logs (``.tlog``) through pymavlink.

MAVLink telemetry (what QGroundControl and Mission Planner save: each message preceded by an
8-byte big-endian microsecond timestamp), flight clock ``time_boot_ms``:

* position: ``GLOBAL_POSITION_INT`` (``lat``, ``lon`` 1e-7 deg, ``alt`` mm AMSL, ``relative_alt``
  mm above home): the EKF's fused estimate;
* accuracy: ``GPS_RAW_INT`` ``h_acc``/``v_acc`` (mm, MAVLink 2 extension) where non-zero, else
  ``eph``/``epv`` (HDOP/VDOP x 100) times :data:`UERE_M` (docs/decisions/join.md, Sec. 3); held
  from one GPS message to the next (they carry no boot time);
* heading: ``ATTITUDE.yaw`` (rad); take-off point: ``HOME_POSITION``, else the home altitude
  ``alt - relative_alt`` at the first fix.

DataFlash (the ``.bin`` the autopilot writes to its SD card), flight clock ``TimeUS``:

* position: ``POS`` (``Lat``, ``Lng``, ``Alt`` AMSL, ``RelHomeAlt``), else ``GPS`` (``Status`` >= 3);
* accuracy: ``GPA`` ``HAcc``/``VAcc`` (m), else ``GPS.HDop`` x :data:`UERE_M`;
* heading: ``ATT.Yaw`` (deg); take-off point: ``ORGN`` of type 1 (home) where logged, else the home
  altitude ``Alt - RelHomeAlt`` at the first sample.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputFileError, ParameterError
from .track import FlightTrack, make_track

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame

__all__ = ["UERE_M", "read_dataflash", "read_tlog"]

#: User-equivalent range error (m, 1 sigma) of a single-frequency GPS, multiplied by the DOP where a
#: log gives no accuracy in metres (a conservative textbook value; receivers report h_acc instead).
UERE_M = 5.0


def _pymavlink():
    """pymavlink, or one line saying how to install it (it is the ``logs`` extra: 90 MB with lxml)."""
    try:
        import pymavlink  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the install
        raise ParameterError("reading ArduPilot DataFlash / MAVLink telemetry logs needs pymavlink: "
                             "pip install 'skyloc[logs]'.") from None


def _held(src_t, src_v, at_t):
    """Sample-and-hold: the last value of ``src_v`` at or before each ``at_t`` (the first before)."""
    if not len(src_t):
        return np.full(len(at_t), np.nan)
    i = np.clip(np.searchsorted(src_t, at_t, side="right") - 1, 0, len(src_t) - 1)
    return np.asarray(src_v, float)[i]


def read_tlog(path: str | os.PathLike, frame: LocalFrame | None = None) -> FlightTrack:
    """Read a MAVLink telemetry log into a :class:`FlightTrack` (module docstring)."""
    _pymavlink()
    from pymavlink import mavutil

    try:
        mlog = mavutil.mavlogfile(str(path), robust_parsing=True)
    except Exception as exc:
        raise InputFileError(f"{path}: not a readable MAVLink telemetry log ({exc}).") from None
    pos, gps, att, home = [], [], [], None
    boot = np.nan  # the latest boot time seen: GPS_RAW_INT carries a UTC or boot time of its own
    try:
        while True:
            m = mlog.recv_match(type=["GLOBAL_POSITION_INT", "GPS_RAW_INT", "ATTITUDE", "HOME_POSITION"])
            if m is None:
                break
            k = m.get_type()
            if k == "GLOBAL_POSITION_INT":
                boot = m.time_boot_ms * 1e-3
                pos.append((boot, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3, m.relative_alt * 1e-3))
            elif k == "ATTITUDE":
                boot = m.time_boot_ms * 1e-3
                att.append((boot, m.yaw))
            elif k == "GPS_RAW_INT":
                h, v = getattr(m, "h_acc", 0) or 0, getattr(m, "v_acc", 0) or 0
                eph = h * 1e-3 if h else (m.eph * 0.01 * UERE_M if m.eph not in (0, 65535) else np.nan)
                epv = v * 1e-3 if v else (m.epv * 0.01 * UERE_M if m.epv not in (0, 65535) else np.nan)
                gps.append((boot, eph, epv, m.fix_type))
            elif home is None:
                home = (m.latitude * 1e-7, m.longitude * 1e-7, m.altitude * 1e-3)
    except Exception as exc:  # pymavlink raises on damaged frames it cannot skip
        raise InputFileError(f"{path}: damaged MAVLink telemetry log ({type(exc).__name__}: {exc}).") from None
    finally:
        mlog.close()
    if not pos:
        raise InputFileError(f"{path}: the telemetry log has no GLOBAL_POSITION_INT message: it holds no "
                             "position; stream the position (SR*_POSITION / MAV_DATA_STREAM_POSITION).")
    p = np.array(pos)
    eph = epv = None
    if gps:
        g = np.array(gps)
        g = g[np.isfinite(g[:, 0])]
        order = np.argsort(g[:, 0], kind="stable")
        g = g[order]
        eph, epv = _held(g[:, 0], g[:, 1], p[:, 0]), _held(g[:, 0], g[:, 2], p[:, 0])
    origin, kind = None, "first-fix"
    if home is not None:
        origin, kind = home, "home"
    else:
        ok = (p[:, 1] != 0) | (p[:, 2] != 0)
        if ok.any():
            i = int(np.flatnonzero(ok)[0])
            origin = (p[i, 1], p[i, 2], float(np.median(p[ok, 3] - p[ok, 4])))
            kind = "home"
    a = np.array(att) if att else np.zeros((0, 2))
    return make_track(path, "tlog", "GLOBAL_POSITION_INT", p[:, 0], p[:, 1], p[:, 2], p[:, 3], eph, epv,
                      origin=origin, origin_kind=kind, yaw_t=a[:, 0], yaw=a[:, 1], frame=frame)


def read_dataflash(path: str | os.PathLike, frame: LocalFrame | None = None) -> FlightTrack:
    """Read an ArduPilot DataFlash log into a :class:`FlightTrack` (module docstring)."""
    _pymavlink()
    from pymavlink import DFReader

    try:
        log = DFReader.DFReader_binary(str(path), zero_time_base=True)
    except Exception as exc:
        raise InputFileError(f"{path}: not a readable DataFlash log ({type(exc).__name__}: {exc}).") from None
    rows: dict[str, list] = {"POS": [], "GPS": [], "GPA": [], "ATT": [], "ORGN": []}
    try:
        while True:
            m = log.recv_match(type=list(rows))
            if m is None:
                break
            k = m.get_type()
            if getattr(m, "I", 0) not in (0, None) and k in ("GPS", "GPA"):
                continue  # a second receiver
            t = m.TimeUS * 1e-6
            if k == "POS":
                rows[k].append((t, m.Lat, m.Lng, m.Alt, m.RelHomeAlt))
            elif k == "GPS":
                rows[k].append((t, m.Lat, m.Lng, m.Alt, m.HDop, m.Status))
            elif k == "GPA":
                rows[k].append((t, m.HAcc, m.VAcc))
            elif k == "ATT":
                rows[k].append((t, np.radians(m.Yaw)))
            elif getattr(m, "Type", None) == 1:  # ORGN type 1: the AHRS home
                rows[k].append((m.Lat, m.Lng, m.Alt))
    except Exception as exc:
        raise InputFileError(f"{path}: damaged DataFlash log ({type(exc).__name__}: {exc}).") from None
    truncated = getattr(log, "data_len", 0) - getattr(log, "offset", 0) > 0
    r = {k: np.array(v, float) for k, v in rows.items()}
    acc_t, eph, epv = np.zeros(0), np.zeros(0), np.zeros(0)
    if len(r["GPA"]):
        acc_t, eph, epv = r["GPA"][:, 0], r["GPA"][:, 1], r["GPA"][:, 2]
    elif len(r["GPS"]):
        acc_t, eph = r["GPS"][:, 0], r["GPS"][:, 4] * UERE_M
        epv = eph * 1.5  # VDOP is not in the GPS message; vertical GPS error is typically 1.5x horizontal
    a = r["ATT"] if len(r["ATT"]) else np.zeros((0, 2))
    home = tuple(r["ORGN"][0]) if len(r["ORGN"]) else None
    origin: tuple | None
    if len(r["POS"]):
        p = r["POS"]
        origin = home or (p[0, 1], p[0, 2], float(np.median(p[:, 3] - p[:, 4])))
        src = "POS"
    elif len(r["GPS"]):
        p = r["GPS"][r["GPS"][:, 5] >= 3]
        origin, src = home, "GPS"
        if not len(p):
            raise InputFileError(f"{path}: the DataFlash log has GPS messages but no 3D fix: it holds no position.")
    else:
        raise InputFileError(f"{path}: the DataFlash log has no POS or GPS message: it holds no position; "
                             "enable position logging (LOG_BITMASK).")
    order = np.argsort(acc_t, kind="stable")
    e, v = (None, None) if not len(acc_t) else (_held(acc_t[order], eph[order], p[:, 0]),
                                               _held(acc_t[order], epv[order], p[:, 0]))
    return make_track(path, "dataflash", src, p[:, 0], p[:, 1], p[:, 2], p[:, 3], e, v, origin=origin,
                      origin_kind="home", yaw_t=a[:, 0], yaw=a[:, 1], truncated=bool(truncated), frame=frame)
