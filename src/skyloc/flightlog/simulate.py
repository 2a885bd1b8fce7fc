"""A drone flying waypoints with GPS error, its raw logs written as a real flight would leave them.

:func:`fly` follows the waypoints at ``speed`` (climb at the first one, ``hold`` seconds at each),
samples the *actual* path at ``rate`` Hz on the flight clock, and adds a GPS error (first-order
Gauss-Markov, time constant ``tau_s``, horizontal RMS radius ``sigma_h``, vertical ``sigma_v``) to
give the *logged* path; :func:`range_nodes` ranges nodes from the actual path (noise within
+-eps_s, a fraction lengthened as NLOS with their first-path / total power gap) and stamps the
rows on a ranging clock ``clock_offset`` seconds behind the flight clock. Writers:
:func:`write_tlog` (MAVLink telemetry, through pymavlink's encoder), :func:`write_dataflash`
(DataFlash: FMT messages and POS / GPA / ATT / ORGN records packed by hand, the format of
ArduPilot's ``AP_Logger``), :func:`write_ranges_csv` (the generic ranging CSV).
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._io import atomic_output
from .._validate import KeywordSettings

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame
    from ..planning.plan import Plan
    from ..scenario import Scenario

__all__ = ["Flight", "FlightSettings", "fly", "range_nodes", "raw_logs_of", "write_dataflash", "write_ranges_csv",
           "write_raw_logs", "write_tlog", "write_ulog"]


@dataclass
class Flight:
    """The actual and logged path (local metres, z above take-off) on the flight clock."""

    t: np.ndarray
    actual: np.ndarray   # (n, 3)
    logged: np.ndarray   # (n, 3)
    yaw: np.ndarray      # compass heading (rad)
    sigma_h: float
    sigma_v: float
    frame: LocalFrame
    boot_unix_s: float = 1.7e9


def _origin_alt(frame: LocalFrame) -> float:
    """The origin's altitude AMSL, which the frame of a simulated flight always has."""
    if frame.origin_alt_amsl is None:
        raise ValueError("a simulated flight's frame needs its origin altitude (AMSL)")
    return frame.origin_alt_amsl

@dataclass(frozen=True)
class FlightSettings(KeywordSettings):
    """How :func:`fly` flies a path and logs it (module docstring): the simulated autopilot and GPS.

    One object instead of ten keywords (issue 22); :func:`fly` still takes them as keywords
    (applied over the object) for one release.

    Attributes
    ----------
    speed : float
        Cruise speed between waypoints (m/s).
    hold : float
        Seconds held at each waypoint.
    rate : float
        Position samples per second (Hz) on the flight clock.
    sigma_h, sigma_v : float
        GPS error: horizontal RMS radius and vertical standard deviation (m).
    tau_s : float
        Time constant (s) of the first-order Gauss-Markov GPS error.
    t0 : float
        Flight-clock time (s) of the take-off.
    seed : int
        Seed of the GPS error.
    origin : (lat, lon, alt_amsl)
        The take-off point (degrees WGS84, metres AMSL).
    yaw_deg : float, optional
        Compass heading held during the flight (as a DIR flight does); None: along the velocity.

    Examples
    --------
    >>> FlightSettings(speed=8.0).with_keywords({"seed": 2}).seed
    2
    """

    _where: ClassVar[str] = "fly"

    speed: float = 5.0
    hold: float = 1.0
    rate: float = 10.0
    sigma_h: float = 0.3
    sigma_v: float = 0.2
    tau_s: float = 30.0
    t0: float = 40.0
    seed: int = 0
    origin: tuple[float, float, float] = (43.0921, 12.3884, 185.0)
    yaw_deg: float | None = None


def fly(waypoints: ArrayLike, altitude: float, settings: FlightSettings | None = None, **keywords: Any) -> Flight:
    """Fly ``waypoints`` (local x, y) at ``altitude``: the actual and the GPS-logged path (module docstring).

    The heading follows the velocity, or is held at ``settings.yaw_deg`` (compass) as a DIR flight
    does. ``settings`` (:class:`FlightSettings`; keywords of the same names applied over it) says
    how the drone flies and how its GPS errs.
    """
    from ..field.geodesy import LocalFrame

    if settings is not None and not isinstance(settings, FlightSettings):
        raise TypeError(f"fly(): settings must be a FlightSettings (or keywords speed=..., ...); got {settings!r}")
    o = (settings or FlightSettings()).with_keywords(keywords)
    speed, hold, rate, sigma_h, sigma_v, tau_s = o.speed, o.hold, o.rate, o.sigma_h, o.sigma_v, o.tau_s
    t0, seed, origin, yaw_deg = o.t0, o.seed, o.origin, o.yaw_deg

    w = np.asarray(waypoints, float).reshape(-1, 2)
    pts = [np.r_[w[0], 0.0], np.r_[w[0], altitude]]
    times = [0.0, altitude / 2.0]  # climb at 2 m/s
    for k in range(len(w)):
        if k:
            d = float(np.hypot(*(w[k] - w[k - 1])))
            pts.append(np.r_[w[k], altitude])
            times.append(times[-1] + d / speed)
        pts.append(np.r_[w[k], altitude])
        times.append(times[-1] + hold)
    corners, at = np.array(pts), np.array(times)
    t = np.arange(0.0, at[-1], 1.0 / rate)
    actual = np.column_stack([np.interp(t, at, corners[:, i]) for i in range(3)])
    rng = np.random.default_rng(seed)
    a = np.exp(-1.0 / (rate * tau_s))
    sig = np.array([sigma_h / np.sqrt(2), sigma_h / np.sqrt(2), sigma_v])
    e = np.zeros((len(t), 3))
    e[0] = rng.normal(0, sig)
    drive = rng.normal(0, sig * np.sqrt(1 - a * a), (len(t), 3))
    for i in range(1, len(t)):
        e[i] = a * e[i - 1] + drive[i]
    logged = actual + e
    v = np.gradient(actual[:, :2], t, axis=0)
    yaw = np.unwrap(np.arctan2(v[:, 0], v[:, 1]))  # compass: atan2(east, north)
    moving = np.hypot(v[:, 0], v[:, 1]) > 0.1
    yaw = np.interp(t, t[moving], yaw[moving]) if moving.any() else np.zeros(len(t))
    if yaw_deg is not None:
        yaw = np.full(len(t), np.radians(yaw_deg))
    frame = LocalFrame(origin[0], origin[1], origin[2], 90.0)
    return Flight(t=t + t0, actual=actual, logged=logged, yaw=yaw, sigma_h=sigma_h, sigma_v=sigma_v, frame=frame)


def range_nodes(flight: Flight, nodes: ArrayLike, r: float, eps_s: float = 0.1, period: float = 0.5,
                clock_offset: float = 3.0, nlos_fraction: float = 0.0, seed: int = 1) -> dict:
    """Ranges from the actual path to each node within ``r`` every ``period`` s, on the ranging clock.

    Returns a dict of columns ``time`` (ranging clock = flight clock - ``clock_offset``), ``node``,
    ``range``, ``fp_power``, ``rx_power`` and ``nlos`` (bool, the lengthened rows).
    """
    rng = np.random.default_rng(seed)
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    ts = np.arange(flight.t[0] + 0.01, flight.t[-1], period)
    pos = np.column_stack([np.interp(ts, flight.t, flight.actual[:, i]) for i in range(3)])
    d = np.sqrt(((pos[:, None, :2] - nodes[None]) ** 2).sum(-1) + pos[:, None, 2] ** 2)
    ti, ni = np.nonzero(d <= r)
    # each node answers at its own phase within the period (a TWR round robin)
    tf = ts[ti] + period * ni / max(len(nodes), 1)
    keep = tf < flight.t[-1]
    ti, ni, tf = ti[keep], ni[keep], tf[keep]
    order = np.lexsort((ni, tf))
    ti, ni, tf = ti[order], ni[order], tf[order]
    p = np.column_stack([np.interp(tf, flight.t, flight.actual[:, i]) for i in range(3)])
    s = np.sqrt(((p[:, :2] - nodes[ni]) ** 2).sum(-1) + p[:, 2] ** 2) + rng.uniform(-eps_s, eps_s, len(tf))
    nlos = rng.random(len(tf)) < nlos_fraction
    s = s + np.where(nlos, rng.uniform(1.0, 20.0, len(tf)), 0.0)
    rx = -80.0 - 0.05 * s + rng.normal(0, 1, len(tf))
    gap = np.where(nlos, rng.uniform(11.0, 20.0, len(tf)), rng.uniform(0.5, 5.0, len(tf)))
    # the antenna (sector a, at a x 60 deg counter-clockwise from the nose) facing the node
    nose = np.pi / 2 - np.interp(tf, flight.t, flight.yaw)
    body = np.arctan2(nodes[ni, 1] - p[:, 1], nodes[ni, 0] - p[:, 0]) - nose
    antenna = np.mod(np.rint(body / (np.pi / 3)), 6).astype(np.int64)
    return {"time": tf - clock_offset, "node": np.array([f"n{i}" for i in ni], object), "range": s,
            "fp_power": rx - gap, "rx_power": rx, "nlos": nlos, "antenna": antenna}


def write_ranges_csv(path: str | os.PathLike, cols: dict, antenna: bool = False) -> None:
    """The generic ranging CSV ``time,node,range,fp_power,rx_power[,antenna]``."""
    with atomic_output(path, "w") as fh:
        fh.write("time,node,range,fp_power,rx_power" + (",antenna" if antenna else "") + "\n")
        ant = cols["antenna"] if antenna else [None] * len(cols["time"])
        for row in zip(cols["time"], cols["node"], cols["range"], cols["fp_power"], cols["rx_power"], ant):
            fh.write(f"{row[0]:.4f},{row[1]},{row[2]:.4f},{row[3]:.2f},{row[4]:.2f}"
                     + (f",{row[5]}" if antenna else "") + "\n")


def _global(flight: Flight):
    lat, lon = flight.frame.to_wgs84(flight.logged[:, :2])
    return np.atleast_1d(lat), np.atleast_1d(lon), flight.frame.origin_alt_amsl + flight.logged[:, 2]


def write_tlog(path: str | os.PathLike, flight: Flight, gps_every: int = 2) -> None:
    """Write a MAVLink 2 telemetry log of ``flight`` (pymavlink's encoder).

    HOME_POSITION, then per sample GLOBAL_POSITION_INT and ATTITUDE, a GPS_RAW_INT (with h_acc,
    v_acc) every ``gps_every`` samples; each message after its 8-byte timestamp.
    """
    from pymavlink.dialects.v20 import common as mav

    lat, lon, alt = _global(flight)
    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    with atomic_output(path, "wb", encoding=None) as fh:
        def put(msg, t):
            fh.write(struct.pack(">Q", int((flight.boot_unix_s + t) * 1e6)) + msg.pack(link))

        o = flight.frame
        put(mav.MAVLink_home_position_message(int(round(o.origin_lat * 1e7)), int(round(o.origin_lon * 1e7)),
                                              int(round(_origin_alt(o) * 1e3)), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0,
                                              0), flight.t[0])
        for k, t in enumerate(flight.t):
            ms = int(round(t * 1e3))
            put(mav.MAVLink_global_position_int_message(
                ms, int(round(lat[k] * 1e7)), int(round(lon[k] * 1e7)), int(round(alt[k] * 1e3)),
                int(round(flight.logged[k, 2] * 1e3)), 0, 0, 0, 65535), t)
            put(mav.MAVLink_attitude_message(ms, 0.0, 0.0, float(np.angle(np.exp(1j * flight.yaw[k]))), 0, 0, 0), t)
            if k % gps_every == 0:
                put(mav.MAVLink_gps_raw_int_message(
                    int((flight.boot_unix_s + t) * 1e6), 3, int(round(lat[k] * 1e7)), int(round(lon[k] * 1e7)),
                    int(round(alt[k] * 1e3)), 80, 120, 0, 0, 12, 0, int(round(flight.sigma_h * 1e3)),
                    int(round(flight.sigma_v * 1e3)), 0, 0, 0), t)


#: DataFlash format characters used here -> struct codes (ArduPilot's AP_Logger / pymavlink DFReader)
_DF = {"Q": "Q", "L": "i", "f": "f", "B": "B", "C": "H", "e": "i", "n": "4s", "N": "16s", "Z": "64s"}
_MSGS = {  # type id: (name, format, columns)
    129: ("POS", "QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    130: ("GPA", "QBCCC", "TimeUS,I,VDop,HAcc,VAcc"),
    131: ("ATT", "Qffffff", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw"),
    132: ("ORGN", "QBLLe", "TimeUS,Type,Lat,Lng,Alt"),
}


def _df_pack(mtype: int, fmt: str, *values) -> bytes:
    return b"\xa3\x95" + bytes([mtype]) + struct.pack("<" + "".join(_DF[c] for c in fmt), *values)


def write_dataflash(path: str | os.PathLike, flight: Flight) -> None:
    """DataFlash log: FMT records (the FMT of FMT first), ORGN (home), then POS, ATT and GPA (HAcc, VAcc)."""
    lat, lon, alt = _global(flight)
    with atomic_output(path, "wb", encoding=None) as fh:
        def fmt_record(mtype, name, fmt, cols, length):
            fh.write(_df_pack(128, "BBnNZ", mtype, length, name.encode(), fmt.encode(), cols.encode()))

        fmt_record(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns", 89)
        for mtype, (name, fmt, cols) in _MSGS.items():
            fmt_record(mtype, name, fmt, cols, 3 + struct.calcsize("<" + "".join(_DF[c] for c in fmt)))
        o = flight.frame
        us0 = int(flight.t[0] * 1e6)
        fh.write(_df_pack(132, "QBLLe", us0, 1, int(round(o.origin_lat * 1e7)), int(round(o.origin_lon * 1e7)),
                          int(round(_origin_alt(o) * 100))))
        for k, t in enumerate(flight.t):
            us = int(round(t * 1e6))
            fh.write(_df_pack(129, "QLLfff", us, int(round(lat[k] * 1e7)), int(round(lon[k] * 1e7)), alt[k],
                              flight.logged[k, 2], flight.logged[k, 2]))
            fh.write(_df_pack(131, "Qffffff", us, 0, 0, 0, 0, 0, float(np.degrees(flight.yaw[k]) % 360)))
            if k % 2 == 0:
                fh.write(_df_pack(130, "QBCCC", us, 0, 120, int(round(flight.sigma_h * 100)),
                                  int(round(flight.sigma_v * 100))))


#: ULog field types -> struct codes (PX4's ULog file format, "Definitions" section)
_UL = {"uint64_t": "Q", "double": "d", "float": "f", "uint8_t": "B"}
_ULOG_TOPICS = {  # msg_id: (name, [(type, field)])
    0: ("vehicle_global_position", [("uint64_t", "timestamp"), ("double", "lat"), ("double", "lon"),
                                    ("float", "alt"), ("float", "eph"), ("float", "epv")]),
    1: ("vehicle_local_position", [("uint64_t", "timestamp"), ("float", "x"), ("float", "y"), ("float", "z"),
                                   ("double", "ref_lat"), ("double", "ref_lon"), ("float", "ref_alt"),
                                   ("float", "eph"), ("float", "epv"), ("float", "heading"),
                                   ("uint8_t", "xy_valid"), ("uint8_t", "z_valid"), ("uint8_t", "xy_global"),
                                   ("uint8_t", "z_global")]),
    2: ("home_position", [("uint64_t", "timestamp"), ("double", "lat"), ("double", "lon"), ("float", "alt"),
                          ("float", "x"), ("float", "y"), ("float", "z"), ("uint8_t", "valid_alt"),
                          ("uint8_t", "valid_hpos")]),
}


def write_ulog(path: str | os.PathLike, flight: Flight) -> None:
    """Write a minimal PX4 ULog of ``flight`` (the documented file format, packed by hand).

    File header (magic ``ULog`` 0x01 0x12 0x35, version 1, start time), the flag bits message
    ('B'), one format message ('F') and one subscription ('A') per topic, then data messages ('D'):
    ``vehicle_global_position`` (lat, lon, alt AMSL, eph, epv), ``vehicle_local_position`` (north,
    east, down from the home; heading) and one ``home_position``.
    """
    lat, lon, alt = _global(flight)
    o = flight.frame
    with atomic_output(path, "wb", encoding=None) as fh:
        def msg(kind: bytes, payload: bytes) -> None:
            fh.write(struct.pack("<HB", len(payload), kind[0]) + payload)

        fh.write(b"ULog\x01\x12\x35" + b"\x01" + struct.pack("<Q", int(flight.t[0] * 1e6)))
        msg(b"B", bytes(16) + bytes(24))
        for _, (name, fields) in _ULOG_TOPICS.items():
            msg(b"F", (name + ":" + "".join(f"{ty} {fn};" for ty, fn in fields)).encode())
        for mid, (name, _) in _ULOG_TOPICS.items():
            msg(b"A", struct.pack("<BH", 0, mid) + name.encode())

        def data(mid: int, *values) -> None:
            codes = "".join(_UL[ty] for ty, _ in _ULOG_TOPICS[mid][1])
            msg(b"D", struct.pack("<H", mid) + struct.pack("<" + codes, *values))

        data(2, int(flight.t[0] * 1e6), o.origin_lat, o.origin_lon, o.origin_alt_amsl, 0.0, 0.0, 0.0, 1, 1)
        for k, t in enumerate(flight.t):
            us = int(round(t * 1e6))
            data(0, us, float(lat[k]), float(lon[k]), float(alt[k]), flight.sigma_h, flight.sigma_v)
            e, n, u = flight.logged[k]
            data(1, us, float(n), float(e), float(-u), o.origin_lat, o.origin_lon, o.origin_alt_amsl,
                 flight.sigma_h, flight.sigma_v, float(np.angle(np.exp(1j * flight.yaw[k]))), 1, 1, 1, 1)


def write_raw_logs(folder: str | os.PathLike, waypoints: ArrayLike, altitude: float, nodes: ArrayLike, r: float,
                   eps_s: float = 0.1, sigma_h: float = 0.3, sigma_v: float = 0.2, speed: float = 5.0,
                   clock_offset: float = 3.0,
                   seed: int = 0, nlos_fraction: float = 0.03) -> list[Path]:
    """Write what a real flight of ``waypoints`` leaves into ``folder``; return the files.

    ``flight.tlog``, ``flight.bin``, ``flight.ulg`` (the same logged path in the three formats),
    ``ranges.csv`` on a clock ``clock_offset`` s behind, and ``truth.csv`` (node,x,y): the input of
    ``skyloc join`` (``simulate ... --raw-log-out DIR``).
    """
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    flight = fly(waypoints, altitude, speed=speed, sigma_h=sigma_h, sigma_v=sigma_v, seed=seed)
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    written = []
    for name, writer in (("flight.tlog", write_tlog), ("flight.bin", write_dataflash), ("flight.ulg", write_ulog)):
        writer(d / name, flight)
        written.append(d / name)
    write_ranges_csv(d / "ranges.csv", range_nodes(flight, nodes, r, eps_s, clock_offset=clock_offset,
                                                   nlos_fraction=nlos_fraction, seed=seed + 1))
    with atomic_output(d / "truth.csv") as fh:
        fh.write("node,x,y\n")
        for i, (x, y) in enumerate(nodes):
            fh.write(f"n{i},{x:.6f},{y:.6f}\n")
    return written + [d / "ranges.csv", d / "truth.csv"]


def raw_logs_of(plan: Plan, world: Scenario, nodes: ArrayLike, seed: int, folder: str | os.PathLike) -> list[Path]:
    """:func:`write_raw_logs` for a simulated campaign's plan, world and mission-0 nodes.

    The GPS error's 3-sigma equals the world's gamma_d / gamma_h (sigma at least 0.1 / 0.05 m: a real
    receiver is never exact); the clock offset is 2-6 s, drawn from ``seed``.
    """
    off = float(np.random.default_rng(seed).uniform(2.0, 6.0)) * (1 if seed % 2 == 0 else -1)
    return write_raw_logs(folder, plan.waypoints, world.drone.h, nodes, world.radio.r, world.radio.eps_s,
                          sigma_h=max(world.drone.gamma_d / 3.0, 0.1), sigma_v=max(world.drone.gamma_h / 3.0, 0.05),
                          speed=world.drone.cruise_speed, clock_offset=off, seed=seed)
