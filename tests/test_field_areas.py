"""Fields from a map: GeoJSON/KML/KMZ polygons, checks with one-line errors, default origin, long axis, sampler."""

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from skyloc.exceptions import InputFileError
from skyloc.field import LocalFrame, load_field, long_axis, polygon_from_dict, sample_polygon
from skyloc.field.sampling import BOUNDARY, GRID, RANDOM

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "field.geojson"
FRAME = LocalFrame(43.02, 12.43)


def _lonlat(xy):
    lat, lon = FRAME.to_wgs84(np.asarray(xy, float))
    return [[float(a), float(b)] for a, b in zip(lon, lat)]


def _ring(xy):
    r = _lonlat(xy)
    return r + [r[0]]


SQUARE = [(0, 0), (300, 0), (300, 200), (0, 200)]
POND = [(100, 50), (100, 120), (180, 120), (180, 50)]  # clockwise


def _geojson(tmp_path, obj, name="f.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps(obj))
    return p


def _polygon(*rings):
    return {"type": "Polygon", "coordinates": [_ring(r) for r in rings]}


def _kml(rings, extra=""):
    def coords(r):
        return " ".join(f"{lo:.10f},{la:.10f},0" for lo, la in _ring(r))

    inner = "".join(
        f"<innerBoundaryIs><LinearRing><coordinates>{coords(h)}</coordinates></LinearRing></innerBoundaryIs>"
        for h in rings[1:]
    )
    return (
        '<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark><name>f</name>'
        f"<Polygon><outerBoundaryIs><LinearRing><coordinates>{coords(rings[0])}</coordinates></LinearRing>"
        f"</outerBoundaryIs>{inner}</Polygon></Placemark>{extra}</Document></kml>"
    )


def test_geojson_kml_kmz_read_the_same_polygon(tmp_path):
    fields = []
    for wrap in ("polygon", "feature", "collection", "multipolygon"):
        g = _polygon(SQUARE, POND)
        obj = {
            "polygon": g,
            "feature": {"type": "Feature", "properties": {}, "geometry": g},
            "collection": {
                "type": "FeatureCollection",
                "features": [{"type": "Feature", "geometry": g}],
            },
            "multipolygon": {"type": "MultiPolygon", "coordinates": [g["coordinates"]]},
        }[wrap]
        fields.append(load_field(_geojson(tmp_path, obj, f"{wrap}.geojson")))
    (tmp_path / "f.kml").write_text(_kml([SQUARE, POND]))
    fields.append(load_field(tmp_path / "f.kml"))
    with zipfile.ZipFile(tmp_path / "f.kmz", "w") as z:
        z.writestr("doc.kml", _kml([SQUARE, POND]))
    fields.append(load_field(tmp_path / "f.kmz"))
    for f in fields:
        assert f.area_m2 == pytest.approx(300 * 200 - 80 * 70, rel=1e-6)
        assert len(f.polygon.interiors) == 1
        assert f.polygon.exterior.is_ccw and not f.polygon.interiors[0].is_ccw
        x0, y0, x1, y1 = f.bounds
        assert abs(x0) < 1e-4 and abs(y0) < 1e-4  # default origin: the bbox's south-west corner
        assert x1 == pytest.approx(300, abs=1e-3) and y1 == pytest.approx(200, abs=1e-3)
        assert (
            f.polygon.symmetric_difference(fields[0].polygon).area < 1e-2
        )  # KML: 1e-10 deg digits


def test_explicit_frame_and_heading(tmp_path):
    p = _geojson(tmp_path, _polygon(SQUARE))
    f = load_field(p, frame=FRAME)
    assert Polygon(SQUARE).symmetric_difference(f.polygon).area < 1e-4
    # heading 0: x points north, so the 300 m east side becomes y. The default origin is then the
    # south-east corner, 300 m east of FRAME's: the axes differ by the meridian convergence between
    # the two origins (4.4e-5 rad), which widens the bounding box by 1.3 cm.
    g = load_field(p, heading_deg=0.0)
    x0, y0, x1, y1 = g.bounds
    assert x1 - x0 == pytest.approx(200, abs=0.02) and y1 - y0 == pytest.approx(300, abs=0.02)
    assert g.frame.heading_deg == 0.0 and abs(x0) < 1e-4 and abs(y0) < 1e-4


def test_example_field_is_20_to_50_ha_concave_with_a_hole():
    f = load_field(EXAMPLE)
    assert 20 <= f.area_ha <= 50
    assert len(f.polygon.interiors) == 1
    assert (
        f.polygon.convex_hull.area - Polygon(f.polygon.exterior).area > 1e4
    )  # the notch: a concave side
    assert 35 < abs(f.frame.origin_lat) < 60  # somewhere plausible (Umbria)


def test_long_axis_of_rotated_rectangle():
    for deg in (0.0, 20.0, 75.0, 110.0, 160.0):
        a = math.radians(deg)
        R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        poly = Polygon(np.array([(0, 0), (400, 0), (400, 100), (0, 100)], float) @ R.T)
        ax = long_axis(poly)
        assert ax.length == pytest.approx(400, rel=1e-9) and ax.width == pytest.approx(
            100, rel=1e-9
        )
        diff = (ax.angle - a) % math.pi
        assert min(diff, math.pi - diff) < 1e-9 and 0 <= ax.angle < math.pi
    f = load_field(EXAMPLE)
    # the example field's long side is drawn at bearing 70 degrees (20 degrees north of east)
    assert abs(f.long_axis_bearing_deg() - 70.0) < 2.0


BAD = {
    "bowtie": (_polygon([(0, 0), (300, 200), (300, 0), (0, 200)]), "not valid (self-intersection"),
    "hole_outside": (_polygon(SQUARE, [(400, 50), (400, 120), (480, 120), (480, 50)]), "not valid"),
    "empty_collection": ({"type": "FeatureCollection", "features": []}, "empty"),
    "two_features": (
        {
            "type": "FeatureCollection",
            "features": [{"type": "Feature", "geometry": _polygon(SQUARE)}] * 2,
        },
        "2 features",
    ),
    "null_geometry": ({"type": "Feature", "geometry": None}, "no geometry"),
    "empty_polygon": ({"type": "Polygon", "coordinates": []}, "empty"),
    "point": ({"type": "Point", "coordinates": [12.4, 43.0]}, "is a Point, not a Polygon"),
    "line": ({"type": "LineString", "coordinates": [[12.4, 43.0], [12.5, 43.0]]}, "not a Polygon"),
    "multi": (
        {"type": "MultiPolygon", "coordinates": [_polygon(SQUARE)["coordinates"]] * 2},
        "MultiPolygon of 2",
    ),
    "tiny": (_polygon([(0, 0), (5, 0), (5, 5), (0, 5)]), "too small"),
    "thin": (_polygon([(0, 0), (500, 0), (500, 1.5), (0, 1.5)]), "too thin"),
    "lat": (
        {"type": "Polygon", "coordinates": [[[12, 43], [12.1, 95], [12.2, 43], [12, 43]]]},
        "latitude 95",
    ),
    "lon": (
        {"type": "Polygon", "coordinates": [[[190, 43], [12.1, 43.1], [12.2, 43], [190, 43]]]},
        "longitude 190",
    ),
    "two_vertices": (
        {"type": "Polygon", "coordinates": [[[12, 43], [12.1, 43.1], [12, 43]]]},
        "2 distinct vertices",
    ),
    "not_numbers": (
        {"type": "Polygon", "coordinates": [[["a", 43], [12.1, 43.1], [12.2, 43]]]},
        "not a list of [lon, lat]",
    ),
    "not_geojson": ([1, 2, 3], "not a GeoJSON object"),
    "far": (
        {"type": "Polygon", "coordinates": [[[12, 43], [12.01, 43], [13, 44], [12, 43]]]},
        "from the origin",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_geojson_one_line_each(tmp_path, case):
    obj, word = BAD[case]
    with pytest.raises(InputFileError) as exc:
        load_field(_geojson(tmp_path, obj))
    msg = str(exc.value)
    assert word in msg and "\n" not in msg and "f.geojson" in msg


@pytest.mark.parametrize(
    "name,content,word",
    [
        ("missing.geojson", None, "does not exist"),
        ("broken.geojson", "{not json", "not valid GeoJSON"),
        ("f.shp", "x", "not a readable shapefile"),
        ("f.gpx", "x", "unknown field format"),
        ("broken.kml", "<kml><Polygon>", "not valid KML"),
        (
            "nopoly.kml",
            '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Point><coordinates>12,43</coordinates>'
            "</Point></Placemark></kml>",
            "no <Polygon>",
        ),
        ("two.kml", None, "2 polygons"),
        ("bad.kmz", "not a zip", "not a KMZ"),
        ("latin1.geojson", b"\xff\xfe{", "cannot be read"),
    ],
)
def test_unreadable_files_one_line(tmp_path, name, content, word):
    p = tmp_path / name
    if name == "two.kml":
        coords = _kml([SQUARE]).split("<coordinates>")[1].split("</coordinates>")[0]
        extra = (f"<Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>{coords}</coordinates>"
                 "</LinearRing></outerBoundaryIs></Polygon></Placemark>")
        p.write_text(_kml([SQUARE], extra))
    elif isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    with pytest.raises(InputFileError) as exc:
        load_field(p)
    assert word in str(exc.value) and "\n" not in str(exc.value)


def test_field_dict_roundtrip(tmp_path):
    f = load_field(_geojson(tmp_path, _polygon(SQUARE, POND)))
    d = json.loads(json.dumps(f.to_dict()))
    assert polygon_from_dict(d).equals(f.polygon)
    assert LocalFrame.from_dict(d["frame"]) == f.frame


# ------------------------------------------------------------------------------------ sampler
def _even_odd(poly: Polygon, p) -> bool:
    """Independent point-in-polygon: even-odd ray casting over all rings (holes flip parity)."""
    x, y = p
    inside = False
    for ring in [poly.exterior, *poly.interiors]:
        c = np.asarray(ring.coords)
        for (x1, y1), (x2, y2) in zip(c[:-1], c[1:]):
            if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
                inside = not inside
    return inside


def _dist_to_boundary(poly, p):
    from shapely.geometry import Point

    return poly.boundary.distance(Point(p))


def test_sampler_inside_holes_excluded_boundary_included():
    f = load_field(EXAMPLE)
    s = sample_polygon(f.polygon, n_grid=1500, n_random=400, n_boundary=300, seed=7)
    c = s.counts()
    assert c["random"] == 400 and 1200 < c["grid"] < 1800 and c["boundary"] >= 300
    hole = Polygon(f.polygon.interiors[0])
    for p, k in zip(s.points, s.kind):
        if k == BOUNDARY:
            assert _dist_to_boundary(f.polygon, p) < 1e-6
        else:
            assert _even_odd(f.polygon, p), p
            assert not hole.contains(__import__("shapely").geometry.Point(p))
    # boundary samples reach the pond's edge too
    pond_d = [
        hole.boundary.distance(__import__("shapely").geometry.Point(p))
        for p in s.points[s.kind == BOUNDARY]
    ]
    assert min(pond_d) < 1e-6
    # reproducible with the seed, different without
    again = sample_polygon(f.polygon, n_grid=1500, n_random=400, n_boundary=300, seed=7)
    assert np.array_equal(again.points, s.points)
    other = sample_polygon(f.polygon, n_grid=1500, n_random=400, n_boundary=300, seed=8)
    assert not np.array_equal(other.points[other.kind == RANDOM], s.points[s.kind == RANDOM])
    assert np.array_equal(other.points[other.kind == GRID], s.points[s.kind == GRID])
