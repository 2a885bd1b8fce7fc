"""Read a field polygon drawn on a map: GeoJSON, KML, KMZ or an ESRI Shapefile, one outer ring, holes allowed.

Only the file formats live here: each reader returns the rings as (lon, lat) arrays and raises
:class:`~skyloc.exceptions.InputFileError` with one line naming the file and the problem. The
geometry checks (self-intersection, size, ...) are in :mod:`skyloc.field.areas`.

Accepted GeoJSON (RFC 7946): a ``Polygon``, a ``Feature`` holding one, a ``FeatureCollection``
holding exactly one such ``Feature``, or a ``MultiPolygon`` with exactly one part (what many GIS
tools write for a single field). KML: one ``<Polygon>`` anywhere in the document
(``outerBoundaryIs`` / ``innerBoundaryIs`` rings; an ``innerBoundaryIs`` holding several
``<LinearRing>`` gives one hole each, as some tools write them); KMZ: the same inside the zip's
``doc.kml`` or first ``.kml``. ESRI Shapefile (``.shp`` with its ``.shx``/``.dbf``, read by pyshp):
one polygon record; its ``.prj`` (WKT) gives the coordinate system, turned into WGS84 by pyproj
(without a ``.prj`` the coordinates are taken as WGS84 lon/lat, and a projected file then fails
the coordinate-range check of :mod:`skyloc.field.areas`).

A file holding several polygons (KML/KMZ placemarks, GeoJSON features, shapefile records) is
refused unless ``polygon`` names one: the ``<name>`` of its KML ``<Placemark>``, the ``name``
property of its GeoJSON feature, the ``name`` attribute (any case) of its shapefile record.
"""

from __future__ import annotations

import json
import struct
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import InputFileError

__all__ = ["FieldRings", "read_field_rings", "parse_geojson_polygon", "parse_kml_polygon", "read_shapefile_polygon"]


@dataclass(frozen=True)
class FieldRings:
    """The rings of a field polygon in WGS84 degrees: ``exterior`` (n, 2) and ``holes`` as (lon, lat)."""

    exterior: np.ndarray
    holes: tuple[np.ndarray, ...]
    source: str


def read_field_rings(path: str | Path, polygon: str | None = None) -> FieldRings:
    """Read the polygon of ``path`` (format from the suffix: .geojson/.json, .kml, .kmz, .shp).

    Parameters
    ----------
    path : path
        The field file.
    polygon : str, optional
        Name of the polygon to read when the file holds several (``--polygon NAME``).

    Returns
    -------
    FieldRings
        The exterior and the holes, (lon, lat) WGS84 degrees.

    Raises
    ------
    InputFileError
        Missing or unreadable file, unknown suffix, not a polygon, several polygons and no (or an
        unknown) ``polygon`` name, empty.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> kml = (b'<kml><Document><Placemark><name>North</name><Polygon><outerBoundaryIs><LinearRing>'
    ...        b'<coordinates>12,43 12.01,43 12.01,43.01 12,43</coordinates></LinearRing>'
    ...        b'</outerBoundaryIs></Polygon></Placemark><Placemark><name>South</name><Polygon>'
    ...        b'<outerBoundaryIs><LinearRing><coordinates>12,42 12.01,42 12.01,42.01 12,42'
    ...        b'</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></Document></kml>')
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "fields.kml"
    >>> _ = path.write_bytes(kml)
    >>> read_field_rings(path, polygon="South").exterior[0].tolist()
    [12.0, 42.0]
    """
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"Field file {path} does not exist.")
    suffix = path.suffix.lower()
    try:
        if suffix in (".geojson", ".json"):
            text = path.read_text(encoding="utf-8")
            try:
                doc = json.loads(text)
            except json.JSONDecodeError as exc:
                raise InputFileError(
                    f"{path} is not valid GeoJSON ({exc.msg} at line {exc.lineno})."
                ) from None
            ext, holes = parse_geojson_polygon(doc, str(path), polygon)
        elif suffix == ".kml":
            ext, holes = parse_kml_polygon(path.read_bytes(), str(path), polygon)
        elif suffix == ".kmz":
            ext, holes = parse_kml_polygon(_kml_from_kmz(path), str(path), polygon)
        elif suffix == ".shp":
            ext, holes = read_shapefile_polygon(path, polygon)
        else:
            raise InputFileError(
                f"{path}: unknown field format {suffix or '(no suffix)'!r}; use a .geojson, "
                ".kml, .kmz or .shp file."
            )
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path} cannot be read ({exc.__class__.__name__}: {exc}).") from None
    return FieldRings(ext, tuple(holes), str(path))


def _kml_from_kmz(path: Path) -> bytes:
    try:
        with zipfile.ZipFile(path) as z:
            names = [n for n in z.namelist() if n.lower().endswith(".kml")]
            if not names:
                raise InputFileError(f"{path}: the KMZ archive holds no .kml file.")
            return z.read("doc.kml" if "doc.kml" in names else names[0])
    except zipfile.BadZipFile:
        raise InputFileError(f"{path} is not a KMZ (zip) archive.") from None


# ---------------------------------------------------------------------------------------- GeoJSON
def _pick(named: list[tuple[str | None, object]], polygon: str | None, source: str, what: str):
    """The one item of ``named`` ((name, item) pairs): the only one, or the one called ``polygon``."""
    names = [n for n, _ in named if n]
    if polygon is not None:
        hits = [item for n, item in named if n == polygon]
        if not hits:
            known = f"its named polygons: {', '.join(names)}" if names else "it names none"
            raise InputFileError(f"{source}: no polygon named {polygon!r} ({known}).")
        if len(hits) > 1:
            raise InputFileError(f"{source}: {len(hits)} polygons are named {polygon!r}; rename one.")
        return hits[0]
    if len(named) > 1:
        hint = (f"pick one with --polygon NAME ({', '.join(names)})" if names
                else "keep only the field, or name the polygons and pick one with --polygon NAME")
        raise InputFileError(f"{source}: the file holds {len(named)} {what}; {hint}.")
    return named[0][1]


def parse_geojson_polygon(doc: object, source: str = "GeoJSON",
                          polygon: str | None = None) -> tuple[np.ndarray, list[np.ndarray]]:
    """The (exterior, holes) rings, (lon, lat) degrees, of a GeoJSON object holding one polygon.

    A FeatureCollection of several features gives the one whose ``properties.name`` is ``polygon``.
    """
    if not isinstance(doc, dict) or "type" not in doc:
        raise InputFileError(
            f"{source}: not a GeoJSON object (no 'type'); expected a Polygon or a Feature."
        )
    kind = doc["type"]
    if kind == "FeatureCollection":
        feats = doc.get("features")
        if not isinstance(feats, list) or not feats:
            raise InputFileError(
                f"{source}: the FeatureCollection is empty; it must hold the field polygon."
            )
        named = [(_feature_name(f), f) for f in feats]
        return parse_geojson_polygon(_pick(named, polygon, source, "features"), source)
    if kind == "Feature":
        geom = doc.get("geometry")
        if geom is None:
            raise InputFileError(
                f"{source}: the Feature has no geometry (empty); draw the field polygon."
            )
        return parse_geojson_polygon(geom, source)
    coords = doc.get("coordinates")
    if kind == "MultiPolygon":
        if not isinstance(coords, list) or not coords:
            raise InputFileError(f"{source}: the MultiPolygon is empty; draw the field polygon.")
        if len(coords) != 1:
            raise InputFileError(
                f"{source}: a MultiPolygon of {len(coords)} parts; skyloc plans one field "
                "polygon at a time: save each part as its own Polygon."
            )
        coords = coords[0]
    elif kind != "Polygon":
        raise InputFileError(
            f"{source}: the geometry is a {kind}, not a Polygon; draw the field as a polygon."
        )
    if not isinstance(coords, list) or not coords:
        raise InputFileError(f"{source}: the Polygon has no coordinates (empty).")
    rings = [_ring(r, source, i) for i, r in enumerate(coords)]
    return rings[0], rings[1:]


def _feature_name(feat) -> str | None:
    props = feat.get("properties") if isinstance(feat, dict) else None
    name = props.get("name") if isinstance(props, dict) else None
    return str(name) if name is not None else None


def _ring(raw, source: str, i: int) -> np.ndarray:
    name = "outer ring" if i == 0 else f"hole {i}"
    try:
        a = np.array([[float(p[0]), float(p[1])] for p in raw], dtype=float)
    except (TypeError, ValueError, IndexError):
        raise InputFileError(f"{source}: the {name} is not a list of [lon, lat] numbers.") from None
    if len(a) == 0:
        raise InputFileError(f"{source}: the {name} is empty.")
    return a


# ---------------------------------------------------------------------------------------- KML
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _kml_coords(el, source: str, name: str) -> np.ndarray:
    for sub in el.iter():
        if _local(sub.tag) == "coordinates":
            tuples = (sub.text or "").split()
            try:
                a = np.array([[float(v) for v in t.split(",")[:2]] for t in tuples], dtype=float)
            except ValueError:
                raise InputFileError(
                    f"{source}: the {name} has coordinates that are not lon,lat[,alt] numbers."
                ) from None
            if a.size == 0:
                raise InputFileError(f"{source}: the {name} is empty.")
            if a.ndim != 2 or a.shape[1] != 2:
                raise InputFileError(
                    f"{source}: the {name} has coordinates that are not lon,lat[,alt] tuples."
                )
            return a
    raise InputFileError(f"{source}: the {name} has no <coordinates>.")


def _kml_polygons(root) -> list[tuple[str | None, object]]:
    """(name of the enclosing ``<Placemark>``, ``<Polygon>``) for every polygon of a KML document."""
    out: list[tuple[str | None, object]] = []
    inside: set[int] = set()
    for pm in (el for el in root.iter() if _local(el.tag) == "Placemark"):
        name = next((c.text.strip() for c in pm if _local(c.tag) == "name" and c.text), None)
        for el in pm.iter():
            if _local(el.tag) == "Polygon" and id(el) not in inside:
                inside.add(id(el))
                out.append((name, el))
    out += [(None, el) for el in root.iter() if _local(el.tag) == "Polygon" and id(el) not in inside]
    return out


def _kml_rings(boundary) -> list:
    """The ``<LinearRing>`` elements of a boundary (several in one ``innerBoundaryIs``: one hole each)."""
    rings = [el for el in boundary.iter() if _local(el.tag) == "LinearRing"]
    return rings or [boundary]


def parse_kml_polygon(data: bytes, source: str = "KML",
                      polygon: str | None = None) -> tuple[np.ndarray, list[np.ndarray]]:
    """The (exterior, holes) rings, (lon, lat) degrees, of the ``<Polygon>`` of a KML document.

    With several polygons, the one whose ``<Placemark>`` is named ``polygon``.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputFileError(f"{source} is not valid KML/XML ({exc}).") from None
    polys = _kml_polygons(root)
    if not polys:
        others = sorted(
            {_local(el.tag) for el in root.iter()} & {"Point", "LineString", "LinearRing", "Model"}
        )
        what = f" (found {', '.join(others)})" if others else ""
        raise InputFileError(
            f"{source}: no <Polygon> in the KML{what}; draw the field as a polygon."
        )
    poly = _pick(polys, polygon, source, "polygons")
    outer = [el for el in poly if _local(el.tag) == "outerBoundaryIs"]
    if len(outer) != 1:
        raise InputFileError(f"{source}: the <Polygon> must have exactly one <outerBoundaryIs>.")
    ext = _kml_coords(outer[0], source, "outer ring")
    inner = [ring for e in poly if _local(e.tag) == "innerBoundaryIs" for ring in _kml_rings(e)]
    holes = [_kml_coords(el, source, f"hole {i + 1}") for i, el in enumerate(inner)]
    return ext, holes


# ---------------------------------------------------------------------------------------- Shapefile
def read_shapefile_polygon(path: Path, polygon: str | None = None) -> tuple[np.ndarray, list[np.ndarray]]:
    """The (exterior, holes) rings, (lon, lat) WGS84 degrees, of a polygon record of an ESRI Shapefile.

    pyshp reads the geometry (parts become a GeoJSON Polygon or MultiPolygon, read as above) and
    the ``name`` attribute; the ``.prj`` beside it, when present, is the coordinate system pyproj
    transforms from (to EPSG:4326, lon/lat order).
    """
    import shapefile  # pyshp

    source = str(path)
    try:
        with shapefile.Reader(str(path)) as shp:
            kinds = {shapefile.POLYGON, shapefile.POLYGONZ, shapefile.POLYGONM}
            if shp.shapeType not in kinds:
                raise InputFileError(f"{source}: the shapefile holds {shp.shapeTypeName} shapes, not polygons; "
                                     "draw the field as a polygon.")
            fields = [f[0] for f in shp.fields[1:]]
            key = next((f for f in fields if f.lower() == "name"), None)
            named = [(str(rec.record[key]).strip() if key else None, rec.shape.__geo_interface__)
                     for rec in shp.iterShapeRecords()]
    except (shapefile.ShapefileException, struct.error, ValueError, IndexError) as exc:  # pyshp on a broken file
        raise InputFileError(f"{source} is not a readable shapefile ({exc.__class__.__name__}: {exc}).") from None
    if not named:
        raise InputFileError(f"{source}: the shapefile holds no polygon; draw the field polygon.")
    ext, holes = parse_geojson_polygon(_pick(named, polygon, source, "polygons"), source)
    prj = path.with_suffix(".prj")
    if not prj.is_file():
        return ext, holes
    to_wgs84 = _prj_transformer(prj)
    return (ext, holes) if to_wgs84 is None else (to_wgs84(ext), [to_wgs84(h) for h in holes])


def _prj_transformer(prj: Path):
    """A function (x, y) array -> (lon, lat) array for the CRS of a ``.prj``; None when it is WGS84 already."""
    from pyproj import CRS, Transformer
    from pyproj.exceptions import CRSError

    try:
        crs = CRS.from_wkt(prj.read_text(encoding="utf-8", errors="replace"))
    except CRSError as exc:
        raise InputFileError(f"{prj}: not a coordinate system pyproj can read ({exc}).") from None
    wgs84 = CRS.from_epsg(4326)
    if crs.equals(wgs84, ignore_axis_order=True):
        return None
    tr = Transformer.from_crs(crs, wgs84, always_xy=True)

    def to_wgs84(a: np.ndarray) -> np.ndarray:
        lon, lat = tr.transform(a[:, 0], a[:, 1])
        return np.column_stack([lon, lat])

    return to_wgs84
