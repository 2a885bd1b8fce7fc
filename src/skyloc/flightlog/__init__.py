"""Flight logs in, one :class:`~skyloc.flightlog.track.FlightTrack` out; ranging files read.

* :func:`detect_format` -- ULog, DataFlash or MAVLink telemetry from the first bytes, not the suffix;
* :func:`read_flight_log` -- the reader of that format (:mod:`.ulog` through pyulog, :mod:`.mavlog`
  through pymavlink);
* :mod:`.ranges` -- the ranging device's own file (generic CSV, arduino-dw1000 serial output).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import InputFileError
from .track import FlightTrack

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame

__all__ = ["FlightTrack", "detect_format", "read_flight_log"]

_ULOG_MAGIC = b"ULog\x01\x12\x35"
_DATAFLASH_MAGIC = b"\xa3\x95"
#: tlog timestamps (microseconds since 1970) are taken as plausible between these years' values
_TLOG_US = (946684800e6, 4102444800e6)  # 2000-01-01 .. 2100-01-01


def detect_format(path: str | os.PathLike) -> str:
    """``"ulog"``, ``"dataflash"`` or ``"tlog"`` from the file's first bytes.

    ULog starts with ``ULog`` 0x01 0x12 0x35 (PX4's file header); a DataFlash log with a message
    header 0xA3 0x95 (its first message is a FMT); a telemetry log with an 8-byte big-endian UNIX
    time in microseconds followed by a MAVLink 1 (0xFE) or 2 (0xFD) frame start.

    Raises
    ------
    InputFileError
        missing, empty or none of the three.
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileError(f"Flight log {p} does not exist.")
    with p.open("rb") as fh:
        head = fh.read(16)
    if not head:
        raise InputFileError(f"Flight log {p} is empty.")
    if head.startswith(_ULOG_MAGIC):
        return "ulog"
    if head.startswith(_DATAFLASH_MAGIC):
        return "dataflash"
    if len(head) >= 9 and head[8] in (0xFE, 0xFD):
        us = int.from_bytes(head[:8], "big")
        if _TLOG_US[0] <= us <= _TLOG_US[1]:
            return "tlog"
    raise InputFileError(
        f"{p} is not a flight log skyloc reads (PX4 ULog .ulg, ArduPilot DataFlash .bin, MAVLink telemetry "
        f".tlog): it starts with bytes {head[:9].hex(' ')}; export the autopilot's log in one of them.")


def read_flight_log(path: str | os.PathLike, frame: LocalFrame | None = None) -> FlightTrack:
    """Read a flight log of any supported format (detected from its content).

    Parameters
    ----------
    path : the ``.ulg``, ``.bin`` or ``.tlog`` file.
    frame : optional :class:`~skyloc.field.geodesy.LocalFrame` for the local metres (default: the
        take-off point, see :mod:`.track`).

    Returns
    -------
    FlightTrack

    Raises
    ------
    InputFileError
        unknown format, a damaged log, a log without position.
    """
    fmt = detect_format(path)
    if fmt == "ulog":
        from .ulog import read_ulog

        return read_ulog(path, frame)
    from .mavlog import read_dataflash, read_tlog

    return read_dataflash(path, frame) if fmt == "dataflash" else read_tlog(path, frame)
