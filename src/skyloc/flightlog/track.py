"""The one result type of every flight-log reader: :class:`FlightTrack`.

A track is what the autopilot believed about the drone, sample by sample, on the *flight clock*
(seconds since the autopilot booted: ULog ``timestamp``, DataFlash ``TimeUS``, MAVLink
``time_boot_ms``):

* ``lat, lon`` (deg, WGS84) and ``alt_amsl`` (m above mean sea level) where the log has a global
  position (NaN otherwise: a log with a local position only);
* ``x, y`` local metres of :attr:`FlightTrack.frame` (x east, y north at ``heading_deg`` 90) and
  ``z`` metres above the take-off point (the frame's origin altitude): the range log's z, the
  height above the (flat) ground the nodes lie on (docs/decisions/join.md, Sec. 2);
* ``eph, epv``: the autopilot's 1-sigma horizontal / vertical position accuracy (m) of that sample
  (NaN where the log has none);
* ``yaw``: compass heading (rad, clockwise from north) on its own time base ``yaw_t``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputFileError

if TYPE_CHECKING:
    import os

    from ..field.geodesy import LocalFrame

__all__ = ["FlightTrack", "make_track"]


@dataclass
class FlightTrack:
    """The drone's logged position over time (module docstring for the units)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    eph: np.ndarray
    epv: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt_amsl: np.ndarray
    frame: LocalFrame | None   # None: a local-only log
    origin_kind: str         # "home", "ekf-origin", "first-fix", "local", "given"
    fmt: str                 # "ulog", "dataflash", "tlog"
    source: str              # which messages the position came from
    yaw_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    yaw: np.ndarray = field(default_factory=lambda: np.zeros(0))
    truncated: bool = False
    notes: list = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last position sample."""
        return float(self.t[-1] - self.t[0])

    def summary(self) -> dict:
        """JSON-ready description (format, source, span, origin)."""
        f = self.frame
        return {"format": self.fmt, "source": self.source, "samples": int(len(self.t)),
                "t_start_s": float(self.t[0]), "t_end_s": float(self.t[-1]),
                "rate_hz": float((len(self.t) - 1) / max(self.duration, 1e-9)),
                "origin": None if f is None else {"lat": f.origin_lat, "lon": f.origin_lon,
                                                  "alt_amsl": f.origin_alt_amsl, "kind": self.origin_kind},
                "has_accuracy": bool(np.isfinite(self.eph).any()),
                "has_heading": bool(len(self.yaw)), "truncated": self.truncated, "notes": list(self.notes)}


def _clean_time(t, *cols):
    """Sort by time, keep the first of equal times, drop non-finite times (log glitches)."""
    t = np.asarray(t, float)
    ok = np.isfinite(t)
    order = np.argsort(t[ok], kind="stable")
    ts = t[ok][order]
    keep = np.r_[True, np.diff(ts) > 0] if len(ts) else np.zeros(0, bool)
    return (ts[keep],) + tuple(np.asarray(c, float)[ok][order][keep] for c in cols)


def make_track(path: str | os.PathLike, fmt: str, source: str, t: np.ndarray, lat: np.ndarray | None = None,
               lon: np.ndarray | None = None, alt_amsl: np.ndarray | None = None, eph: np.ndarray | None = None,
               epv: np.ndarray | None = None, origin: tuple[float, float, float] | None = None,
               origin_kind: str = "first-fix", local: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
               yaw_t: np.ndarray | None = None, yaw: np.ndarray | None = None, truncated: bool = False,
               frame: LocalFrame | None = None) -> FlightTrack:
    """Build a :class:`FlightTrack` from a reader's raw columns, in one place for every format.

    Parameters
    ----------
    path : the log (for messages).
    t : (n,) flight-clock seconds of the position samples.
    lat, lon, alt_amsl : global position (deg, deg, m AMSL), or None for a local-only log.
    eph, epv : 1-sigma accuracies (m) or None.
    origin : (lat, lon, alt_amsl) of the take-off point / EKF origin, or None: the first valid fix.
    local : for a local-only log, (east, north, up) metres from its origin.
    frame : a :class:`~skyloc.field.geodesy.LocalFrame` to use instead of the origin (``--origin``).

    Raises
    ------
    InputFileError
        no finite position sample, or fewer than 2.
    """
    from ..field.geodesy import LocalFrame

    n = len(np.asarray(t))
    nan = np.full(n, np.nan)
    g = lat is not None
    cols = [lat if g else nan, lon if g else nan, alt_amsl if g else nan,
            eph if eph is not None else nan, epv if epv is not None else nan]
    if local is not None:
        cols += list(local)
    else:
        cols += [nan, nan, nan]
    t, lat, lon, alt, eph, epv, le, ln, lu = _clean_time(t, *cols)
    pos = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt) if g else \
        np.isfinite(le) & np.isfinite(ln) & np.isfinite(lu)
    if g:  # 0,0 is what autopilots log before the first fix
        pos &= ~((lat == 0) & (lon == 0)) & (np.abs(lat) <= 90) & (np.abs(lon) <= 180)
    if pos.sum() < 2:
        raise InputFileError(f"{path}: the flight log holds no position (no {source} sample with a fix); "
                             "log the global or local position, or fly with GPS.")
    t, lat, lon, alt, eph, epv, le, ln, lu = (c[pos] for c in (t, lat, lon, alt, eph, epv, le, ln, lu))
    if g:
        if frame is not None:
            origin_kind = "given"
        else:
            if origin is None or not all(np.isfinite(v) for v in origin):
                origin, origin_kind = (lat[0], lon[0], alt[0]), "first-fix"
            frame = LocalFrame(float(origin[0]), float(origin[1]), float(origin[2]), 90.0)
        xy = frame.from_wgs84(lat, lon)
        x, y = xy[:, 0], xy[:, 1]
        z = alt - (frame.origin_alt_amsl if frame.origin_alt_amsl is not None else alt[0])
    else:
        x, y, z = le, ln, lu
        frame, origin_kind = None, "local"
    yt = np.zeros(0) if yaw_t is None else np.asarray(yaw_t, float)
    yw = np.zeros(0) if yaw is None else np.asarray(yaw, float)
    if len(yt):
        yt, yw = _clean_time(yt, yw)
        ok = np.isfinite(yw)
        yt, yw = yt[ok], yw[ok]
    return FlightTrack(t=t, x=x, y=y, z=z, eph=eph, epv=epv, lat=lat, lon=lon, alt_amsl=alt, frame=frame,
                       origin_kind=origin_kind, fmt=fmt, source=source, yaw_t=yt, yaw=yw, truncated=truncated)
