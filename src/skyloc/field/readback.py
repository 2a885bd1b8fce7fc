"""Read skyloc's mission files back: what :func:`skyloc.field.export.export_plan` checks before writing.

Every exported text is parsed again from its characters (not from the objects that produced it)
and mapped back to local metres; the exporter refuses to write a file whose positions differ from
the plan by more than ``TOL_M`` or whose altitudes or altitude frames are not the requested ones.
The tests use fully independent readers on top (pymavlink, jsonschema, xml.etree, shapely).
"""

from __future__ import annotations

import csv
import io
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from .geoformats import CSV_ALT, KML_ALTITUDE_MODE, KML_NS
from .mavlink import MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT

__all__ = ["ReadBack", "read_back", "TOL_M"]

#: Largest position difference (m) accepted between a written file and the plan.
TOL_M = 0.01


@dataclass(frozen=True)
class ReadBack:
    """Positions read from a file: ``path`` (route or polyline) and ``points`` (waypoints), [lat, lon]."""

    path: np.ndarray
    alt: np.ndarray
    frames: set
    hold: np.ndarray | None = None
    points: np.ndarray | None = None
    home: tuple | None = None


def read_back(fmt: str, text: str) -> ReadBack:
    """Parse an exported text of format ``fmt`` (qgc, wpl, kml, geojson, csv)."""
    return _READERS[fmt](text)


def _qgc(text: str) -> ReadBack:
    m = json.loads(text)["mission"]
    nav = [it for it in m["items"] if it["command"] in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF)]
    wps = [it for it in nav if it["command"] == MAV_CMD_NAV_WAYPOINT]
    return ReadBack(
        np.array([[it["params"][4], it["params"][5]] for it in wps]),
        np.array([it["params"][6] for it in nav], float),
        {it["frame"] for it in nav},
        hold=np.array([it["params"][0] for it in wps], float),
        home=tuple(m["plannedHomePosition"]),
    )


def _wpl(text: str) -> ReadBack:
    rows = [r.split("\t") for r in text.strip().splitlines()[1:]]
    home = tuple(float(v) for v in rows[0][8:11])
    nav = [r for r in rows[1:] if int(r[3]) in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF)]
    wps = [r for r in nav if int(r[3]) == MAV_CMD_NAV_WAYPOINT]
    return ReadBack(
        np.array([[float(r[8]), float(r[9])] for r in wps]),
        np.array([float(r[10]) for r in nav]),
        {int(r[2]) for r in nav},
        hold=np.array([float(r[4]) for r in wps]),
        home=home,
    )


def _kml(text: str) -> ReadBack:
    root = ET.fromstring(text.encode())
    ns = {"k": KML_NS}
    inv = {v: k for k, v in KML_ALTITUDE_MODE.items()}

    def coords(el):
        return np.array(
            [[float(v) for v in t.split(",")] for t in el.findtext("k:coordinates", "", ns).split()]
        )

    ls = root.find(".//k:LineString", ns)
    if ls is None:
        raise ValueError("read-back: the KML has no LineString (the flown path)")
    pts = root.findall(".//k:Folder/k:Placemark/k:Point", ns)
    path = coords(ls)
    wp = np.vstack([coords(p) for p in pts]) if pts else np.empty((0, 3))
    frames = {inv.get(el.findtext("k:altitudeMode", "", ns)) for el in [ls, *pts]}
    return ReadBack(
        path[:, [1, 0]], np.concatenate([path[:, 2], wp[:, 2]]), frames, points=wp[:, [1, 0]]
    )


def _geojson(text: str) -> ReadBack:
    feats = json.loads(text)["features"]
    path = next(f for f in feats if f["properties"]["kind"] == "path")
    wps = [f for f in feats if f["properties"]["kind"] == "waypoint"]
    alt = [path["properties"]["altitude_m"]] + [f["properties"]["altitude_m"] for f in wps]
    frames = {path["properties"]["altitude_frame"]} | {
        f["properties"]["altitude_frame"] for f in wps
    }
    p = np.array(path["geometry"]["coordinates"], float)
    w = np.array([f["geometry"]["coordinates"] for f in wps], float).reshape(-1, 2)
    return ReadBack(
        p[:, [1, 0]],
        np.array(alt, float),
        frames,
        points=w[:, [1, 0]],
        hold=np.array([f["properties"]["hold_s"] for f in wps], float),
    )


def _csv(text: str) -> ReadBack:
    rows = list(csv.reader(io.StringIO(text)))
    head = rows[0]
    frame = {v: k for k, v in CSV_ALT.items()}.get(head[3])
    a = np.array(rows[1:], float).reshape(-1, 6)
    return ReadBack(a[:, 1:3], a[:, 3], {frame})


_READERS = {"qgc": _qgc, "wpl": _wpl, "kml": _kml, "geojson": _geojson, "csv": _csv}
