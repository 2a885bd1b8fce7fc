"""PX4 ULog (``.ulg``) through pyulog: the EKF's position, its accuracy, the heading.

Position, in order of preference (docs/decisions/join.md, Sec. 1):

1. ``vehicle_global_position`` (``lat``, ``lon``, ``alt`` AMSL, ``eph``, ``epv``): the EKF's fused
   estimate, what PX4 itself flies on;
2. ``vehicle_local_position`` (``x`` north, ``y`` east, ``z`` down from ``ref_lat``, ``ref_lon``,
   ``ref_alt``; ``eph``, ``epv``) where it has a global reference (``xy_global``), else as local
   metres without one;
3. ``vehicle_gps_position`` / ``sensor_gps`` (``lat``/``lon`` in 1e-7 deg and ``alt`` in mm, or
   ``latitude_deg``/``longitude_deg``/``altitude_msl_m`` in newer PX4; ``eph``/``epv`` in metres;
   fixes with ``fix_type`` >= 3 only).

The take-off point is ``home_position`` (its first valid sample) where logged, else the EKF origin
(``ref_*``), else the first fix. Heading: ``vehicle_local_position.heading`` (``yaw`` in older logs).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InputFileError, ParameterError
from .track import FlightTrack, make_track

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame

__all__ = ["read_ulog"]

_TOPICS = ["vehicle_global_position", "vehicle_local_position", "vehicle_gps_position", "sensor_gps",
           "home_position"]


def _first(ulog, name):
    for d in ulog.data_list:
        if d.name == name and d.multi_id == 0 and len(d.data.get("timestamp", ())):
            return d.data
    return None


def read_ulog(path: str | os.PathLike, frame: LocalFrame | None = None) -> FlightTrack:
    """Read a PX4 ULog into a :class:`FlightTrack` (module docstring for the messages used)."""
    try:
        from pyulog import ULog
    except ImportError:  # pragma: no cover - depends on the install
        raise ParameterError("reading a PX4 ULog needs pyulog: pip install 'skyloc[logs]'.") from None
    try:
        ulog = ULog(str(path), _TOPICS, disable_str_exceptions=True)
    except Exception as exc:  # pyulog raises bare exceptions on damaged files
        raise InputFileError(f"{path}: not a readable ULog ({type(exc).__name__}: {exc}); "
                             "the file is damaged or cut short before its definitions.") from None
    gpos, lpos, home = _first(ulog, "vehicle_global_position"), _first(ulog, "vehicle_local_position"), \
        _first(ulog, "home_position")
    gps = _first(ulog, "vehicle_gps_position") or _first(ulog, "sensor_gps")
    origin, kind = None, "first-fix"
    if home is not None and "lat" in home:
        ok = np.flatnonzero((home.get("valid_hpos", np.ones(1)) > 0) & (home.get("valid_alt", np.ones(1)) > 0))
        if len(ok):
            i = ok[0]
            origin, kind = (float(home["lat"][i]), float(home["lon"][i]), float(home["alt"][i])), "home"
    if origin is None and lpos is not None and "ref_lat" in lpos:
        g = np.flatnonzero((lpos["xy_global"] > 0) & (lpos["z_global"] > 0) & np.isfinite(lpos["ref_lat"]))
        if len(g):
            i = g[0]
            origin, kind = (float(lpos["ref_lat"][i]), float(lpos["ref_lon"][i]), float(lpos["ref_alt"][i])), \
                "ekf-origin"
    yaw_t = yaw = None
    if lpos is not None:
        h = lpos.get("heading", lpos.get("yaw"))
        if h is not None:
            yaw_t, yaw = lpos["timestamp"] * 1e-6, np.asarray(h, float)
    common: dict[str, Any] = dict(origin=origin, origin_kind=kind, yaw_t=yaw_t, yaw=yaw, frame=frame)
    if gpos is not None:
        return make_track(path, "ulog", "vehicle_global_position", gpos["timestamp"] * 1e-6, gpos["lat"],
                          gpos["lon"], gpos["alt"], gpos["eph"], gpos["epv"], **common)
    ok = np.zeros(0, bool) if lpos is None else \
        (lpos["xy_global"] > 0) & (lpos["z_global"] > 0) & (lpos["xy_valid"] > 0) & (lpos["z_valid"] > 0)
    if ok.sum() >= 2:
        from ..field.geodesy import LocalFrame

        lat = np.full(len(ok), np.nan)
        lon, alt = lat.copy(), lat.copy()
        # one reference at a time (PX4 may reset it): each sample through its own reference
        refs = np.column_stack([lpos["ref_lat"], lpos["ref_lon"], lpos["ref_alt"]])
        for r in np.unique(refs[ok], axis=0):
            sel = ok & np.all(refs == r, axis=1)
            la, lo = LocalFrame(float(r[0]), float(r[1]), None, 90.0).to_wgs84(
                np.column_stack([lpos["y"][sel], lpos["x"][sel]]))
            lat[sel], lon[sel], alt[sel] = la, lo, r[2] - lpos["z"][sel]
        return make_track(path, "ulog", "vehicle_local_position", lpos["timestamp"] * 1e-6, lat, lon, alt,
                          lpos["eph"], lpos["epv"], **common)
    if gps is not None:
        fix = gps["fix_type"] >= 3
        if "latitude_deg" in gps:
            lat, lon, alt = gps["latitude_deg"], gps["longitude_deg"], gps["altitude_msl_m"]
        else:
            lat, lon, alt = gps["lat"] * 1e-7, gps["lon"] * 1e-7, gps["alt"] * 1e-3
        lat = np.where(fix, lat, np.nan)
        return make_track(path, "ulog", "vehicle_gps_position", gps["timestamp"] * 1e-6, lat, lon, alt,
                          gps["eph"], gps["epv"], **common)
    if lpos is not None and ((lpos["xy_valid"] > 0) & (lpos["z_valid"] > 0)).sum() >= 2:  # local, no geo reference
        ok = (lpos["xy_valid"] > 0) & (lpos["z_valid"] > 0)
        z0 = float(home["z"][0]) if home is not None and "z" in home else 0.0
        e = np.where(ok, lpos["y"], np.nan)
        common.pop("origin")
        common.pop("origin_kind")
        return make_track(path, "ulog", "vehicle_local_position (no global reference)", lpos["timestamp"] * 1e-6,
                          eph=lpos["eph"], epv=lpos["epv"], local=(e, lpos["x"], z0 - lpos["z"]), **common)
    raise InputFileError(f"{path}: the ULog holds no valid position (no vehicle_global_position, no "
                         "vehicle_local_position with xy_valid, no vehicle_gps_position with a 3D fix); "
                         "log one of them (SDLOG_PROFILE) and fly with a position estimate.")
