r"""KML, GeoJSON and CSV views of a plan on the map.

* KML 2.2: the path as a ``LineString`` Placemark, each ranging waypoint a ``Point`` Placemark with
  ``ExtendedData`` (index, scan, number, hold_s, altitude_m, altitude_frame), the fence as a
  ``Polygon``; ``altitudeMode`` is ``relativeToGround`` for relative altitudes (flat ground: above
  home = above ground) and ``absolute`` (above sea level) for AMSL ones.
* GeoJSON (RFC 7946): a FeatureCollection of the path ``LineString``, the waypoint ``Point``\ s
  (same properties) and the fence ``Polygon``. Positions are **2-D** [lon, lat]: RFC 7946 defines
  a third coordinate as height above the WGS84 *ellipsoid*, which is neither of our altitudes, so
  the altitude and its frame are properties instead.
* CSV: one row per route vertex (the mission's waypoints): ``index, lat, lon, alt_rel_m`` (or
  ``alt_amsl_m``: the header names the frame), ``x, y`` (local metres).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "kml_text",
    "geojson_document",
    "geojson_text",
    "csv_text",
    "KML_NS",
    "KML_ALTITUDE_MODE",
]

KML_NS = "http://www.opengis.net/kml/2.2"
KML_ALTITUDE_MODE = {"relative": "relativeToGround", "amsl": "absolute"}
CSV_ALT = {"relative": "alt_rel_m", "amsl": "alt_amsl_m"}


def _coords(lat, lon, alt) -> str:
    return " ".join(f"{b:.9f},{a:.9f},{alt:.3f}" for a, b in zip(lat, lon))


def _sub(parent, tag: str, text: str | None = None):
    el = ET.SubElement(parent, f"{{{KML_NS}}}{tag}")
    if text is not None:
        el.text = text
    return el


def kml_text(
    name: str,
    path_latlon: np.ndarray,
    wp_latlon: np.ndarray,
    wp_props: list[dict],
    altitude: float,
    altitude_frame: str,
    description: str,
    fence_latlon: np.ndarray | None = None,
) -> str:
    """KML document text (module docstring); ``*_latlon`` are (n, 2) [lat, lon] degrees."""
    ET.register_namespace("", KML_NS)
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(root, "Document")
    _sub(doc, "name", name)
    _sub(doc, "description", description)
    mode = KML_ALTITUDE_MODE[altitude_frame]
    pm = _sub(doc, "Placemark")
    _sub(pm, "name", "path")
    ls = _sub(pm, "LineString")
    _sub(ls, "altitudeMode", mode)
    _sub(ls, "coordinates", _coords(path_latlon[:, 0], path_latlon[:, 1], altitude))
    folder = _sub(doc, "Folder")
    _sub(folder, "name", "ranging waypoints")
    for (la, lo), props in zip(np.asarray(wp_latlon), wp_props):
        pm = _sub(folder, "Placemark")
        _sub(pm, "name", f"waypoint {props['index']}")
        ext = _sub(pm, "ExtendedData")
        for k, v in props.items():
            d = _sub(ext, "Data")
            d.set("name", k)
            _sub(d, "value", str(v))
        pt = _sub(pm, "Point")
        _sub(pt, "altitudeMode", mode)
        _sub(pt, "coordinates", _coords([la], [lo], altitude))
    if fence_latlon is not None:
        pm = _sub(doc, "Placemark")
        _sub(pm, "name", "fence (inclusion)")
        pg = _sub(pm, "Polygon")
        _sub(pg, "altitudeMode", "clampToGround")
        ring = _sub(_sub(pg, "outerBoundaryIs"), "LinearRing")
        f = np.asarray(fence_latlon)
        f = np.vstack([f, f[:1]])
        _sub(ring, "coordinates", " ".join(f"{b:.9f},{a:.9f}" for a, b in f))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def geojson_document(
    path_latlon: np.ndarray,
    wp_latlon: np.ndarray,
    wp_props: list[dict],
    path_props: dict,
    fence_latlon: np.ndarray | None = None,
    meta: dict | None = None,
) -> dict:
    """GeoJSON FeatureCollection (module docstring); ``meta`` goes into the foreign member ``skyloc``."""
    feats = [
        {
            "type": "Feature",
            "properties": {"kind": "path", **path_props},
            "geometry": {
                "type": "LineString",
                "coordinates": [[float(b), float(a)] for a, b in np.asarray(path_latlon)],
            },
        }
    ]
    for (la, lo), props in zip(np.asarray(wp_latlon), wp_props):
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": "waypoint", **props},
                "geometry": {"type": "Point", "coordinates": [float(lo), float(la)]},
            }
        )
    if fence_latlon is not None:
        f = np.asarray(fence_latlon)
        f = np.vstack([f, f[:1]])
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": "fence", "inclusion": True},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [[[float(b), float(a)] for a, b in f]],
                },
            }
        )
    doc: dict[str, Any] = {"type": "FeatureCollection", "features": feats}
    if meta:
        doc["skyloc"] = meta
    return doc


def geojson_text(doc: dict) -> str:
    """The GeoJSON document as text (strict JSON: no NaN)."""
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def csv_text(lat: Sequence[float] | np.ndarray, lon: Sequence[float] | np.ndarray,
             altitude: float, altitude_frame: str, xy: np.ndarray) -> str:
    """CSV of route vertices: index, lat, lon, alt (named by frame), x, y."""
    rows = [f"index,lat,lon,{CSV_ALT[altitude_frame]},x,y"]
    for i, (a, b, p) in enumerate(zip(lat, lon, np.asarray(xy))):
        rows.append(f"{i},{a:.9f},{b:.9f},{altitude:.3f},{p[0]:.4f},{p[1]:.4f}")
    return "\n".join(rows) + "\n"
