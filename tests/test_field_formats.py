"""Field formats users already have: shapefiles (with their .prj), KML holes sharing one innerBoundaryIs,
files of several polygons picked by name (``--polygon NAME``). Every fixture is written here."""

import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from skyloc.exceptions import InputFileError
from skyloc.field.areas import load_field
from skyloc.field.fieldfile import read_field_rings

OUTER = [(12.3880, 43.0920), (12.3905, 43.0920), (12.3905, 43.0935), (12.3880, 43.0935), (12.3880, 43.0920)]
HOLE_A = [(12.3885, 43.0923), (12.3885, 43.0926), (12.3888, 43.0926), (12.3888, 43.0923), (12.3885, 43.0923)]
HOLE_B = [(12.3895, 43.0928), (12.3895, 43.0931), (12.3899, 43.0931), (12.3899, 43.0928), (12.3895, 43.0928)]


def _coords(ring) -> str:
    return " ".join(f"{lon},{lat},0" for lon, lat in ring)


def _placemark(name, outer, inner_rings=(), one_inner=True) -> str:
    rings = [f"<LinearRing><coordinates>{_coords(r)}</coordinates></LinearRing>" for r in inner_rings]
    inner = (f"<innerBoundaryIs>{''.join(rings)}</innerBoundaryIs>" if one_inner
             else "".join(f"<innerBoundaryIs>{r}</innerBoundaryIs>" for r in rings)) if rings else ""
    title = f"<name>{name}</name>" if name else ""
    return (f"<Placemark>{title}<Polygon><outerBoundaryIs><LinearRing><coordinates>{_coords(outer)}"
            f"</coordinates></LinearRing></outerBoundaryIs>{inner}</Polygon></Placemark>")


def _kml(*placemarks) -> bytes:
    return ('<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
            + "".join(placemarks) + "</Document></kml>").encode()


def _shifted(ring, dlat):
    return [(lon, lat + dlat) for lon, lat in ring]


# ------------------------------------------------------------------------------ KML holes
def test_kml_several_rings_in_one_inner_boundary_are_all_holes(tmp_path):
    one = tmp_path / "one_inner.kml"
    one.write_bytes(_kml(_placemark("field", OUTER, [HOLE_A, HOLE_B], one_inner=True)))
    apart = tmp_path / "two_inner.kml"
    apart.write_bytes(_kml(_placemark("field", OUTER, [HOLE_A, HOLE_B], one_inner=False)))
    rings = read_field_rings(one)
    assert len(rings.holes) == 2
    np.testing.assert_allclose(rings.holes[1], np.array(HOLE_B))
    # the same field as with one innerBoundaryIs per hole (the KML reference form)
    f1, f2 = load_field(one), load_field(apart)
    assert len(f1.polygon.interiors) == 2
    assert f1.area_m2 == pytest.approx(f2.area_m2, rel=1e-12)
    no_holes = tmp_path / "no_holes.kml"
    no_holes.write_bytes(_kml(_placemark("field", OUTER)))
    assert load_field(no_holes).area_m2 - f1.area_m2 > 500  # both holes (~700 m^2 together) are cut


# ------------------------------------------------------------------------------ several polygons
def test_kml_of_several_polygons_is_picked_by_name(tmp_path):
    path = tmp_path / "farm.kml"
    path.write_bytes(_kml(_placemark("North", _shifted(OUTER, 0.01)), _placemark("South", OUTER, [HOLE_A])))
    with pytest.raises(InputFileError, match=r"holds 2 polygons; pick one with --polygon NAME \(North, South\)"):
        read_field_rings(path)
    south = read_field_rings(path, polygon="South")
    np.testing.assert_allclose(south.exterior, np.array(OUTER))
    assert len(south.holes) == 1
    north = load_field(path, polygon="North")
    assert north.lonlat.bounds[1] == pytest.approx(43.1020)
    with pytest.raises(InputFileError, match=r"no polygon named 'East' \(its named polygons: North, South\)"):
        read_field_rings(path, polygon="East")


def test_kmz_of_several_polygons_is_picked_by_name(tmp_path):
    path = tmp_path / "farm.kmz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("doc.kml", _kml(_placemark("A", OUTER), _placemark("B", _shifted(OUTER, -0.01))))
    assert read_field_rings(path, polygon="B").exterior[0].tolist() == [12.3880, 43.0820]


def test_geojson_features_are_picked_by_name(tmp_path):
    feats = [{"type": "Feature", "properties": {"name": n},
              "geometry": {"type": "Polygon", "coordinates": [[list(p) for p in _shifted(OUTER, d)]]}}
             for n, d in (("North", 0.01), ("South", 0.0))]
    path = tmp_path / "farm.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    with pytest.raises(InputFileError, match="pick one with --polygon NAME"):
        read_field_rings(path)
    assert read_field_rings(path, polygon="North").exterior[0].tolist() == [12.3880, 43.1020]


# ------------------------------------------------------------------------------ ESRI Shapefile
def _write_shp(base, records, shape_type=None):
    shapefile = pytest.importorskip("shapefile")
    w = shapefile.Writer(str(base), shapeType=shape_type or shapefile.POLYGON)
    w.field("NAME", "C")
    for name, rings in records:
        if shape_type == shapefile.POINT:
            w.point(*rings[0][0])
        else:
            w.poly([list(r) for r in rings])
        w.record(name)
    w.close()
    return base.with_suffix(".shp")


def test_shapefile_in_wgs84_without_prj(tmp_path):
    # the shapefile convention: exterior clockwise, holes counter-clockwise (OUTER, HOLE_A are the reverse)
    shp = _write_shp(tmp_path / "field", [("field", [OUTER[::-1], HOLE_A[::-1]])])
    rings = read_field_rings(shp)
    np.testing.assert_allclose(rings.exterior, np.array(OUTER[::-1]))
    assert len(rings.holes) == 1
    kml = tmp_path / "field.kml"
    kml.write_bytes(_kml(_placemark("field", OUTER, [HOLE_A])))
    assert load_field(shp).area_m2 == pytest.approx(load_field(kml).area_m2, rel=1e-9)


def test_shapefile_prj_is_transformed_to_wgs84(tmp_path):
    pyproj = pytest.importorskip("pyproj")
    utm = pyproj.CRS.from_epsg(32633)  # UTM zone 33N: the field's zone (12.39 E)
    fwd = pyproj.Transformer.from_crs(4326, utm, always_xy=True)

    def projected(ring):
        x, y = fwd.transform([p[0] for p in ring], [p[1] for p in ring])
        return list(zip(x, y))

    shp = _write_shp(tmp_path / "utm", [("North", [projected(_shifted(OUTER, 0.01))[::-1]]),
                                        ("South", [projected(OUTER)[::-1], projected(HOLE_A)[::-1]])])
    shp.with_suffix(".prj").write_text(utm.to_wkt(pyproj.enums.WktVersion.WKT1_ESRI))
    south = read_field_rings(shp, polygon="South")
    np.testing.assert_allclose(south.exterior, np.array(OUTER[::-1]), atol=1e-9)  # back in degrees
    np.testing.assert_allclose(south.holes[0], np.array(HOLE_A[::-1]), atol=1e-9)
    with pytest.raises(InputFileError, match=r"pick one with --polygon NAME \(North, South\)"):
        read_field_rings(shp)
    # without the .prj the metres would be read as degrees: refused by the coordinate checks
    shp.with_suffix(".prj").unlink()
    with pytest.raises(InputFileError):
        load_field(shp, polygon="South")


def test_shapefile_of_points_or_broken_prj_is_one_clear_error(tmp_path):
    shapefile = pytest.importorskip("shapefile")
    pts = _write_shp(tmp_path / "pts", [("p", [[(12.0, 43.0)]])], shape_type=shapefile.POINT)
    with pytest.raises(InputFileError, match="not polygons"):
        read_field_rings(pts)
    shp = _write_shp(tmp_path / "f", [("f", [OUTER[::-1]])])
    shp.with_suffix(".prj").write_text("not a coordinate system")
    with pytest.raises(InputFileError, match="not a coordinate system pyproj can read"):
        read_field_rings(shp)


# ------------------------------------------------------------------------------ the command line
def _skyloc(*args, cwd):
    return subprocess.run([sys.executable, "-m", "skyloc", *map(str, args)], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


def test_cli_polygon_picks_the_field(tmp_path):
    big = [(12.3880, 43.0920), (12.3930, 43.0920), (12.3930, 43.0950), (12.3880, 43.0950), (12.3880, 43.0920)]
    path = tmp_path / "farm.kml"
    path.write_bytes(_kml(_placemark("North", _shifted(big, 0.01)), _placemark("South", big)))
    common = ["plan", "omni", "--area-file", path, "--altitude", "15", "--range", "150", "--precision", "0.6",
              "--iw", "5"]
    proc = _skyloc(*common, cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "--polygon NAME (North, South)" in proc.stderr
    proc = _skyloc(*common, "--polygon", "South", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["check"]["ok"] is True
    proc = _skyloc("plan", "omni", "--polygon", "South", cwd=tmp_path)
    assert proc.returncode == 2 and "give the --area-file too" in proc.stderr


# ------------------------------------------------------------------------------ rally points in the .plan
def test_rally_points_in_the_qgc_plan(tmp_path):
    from skyloc import Area, Drone, Radio, Scenario, get_planner
    from skyloc.exceptions import ParameterError
    from skyloc.field.export import export_plan
    from skyloc.field.geodesy import LocalFrame

    sc = Scenario(Area(200, 150), Radio(r=150), Drone(h=15))
    plan = get_planner("omni").make_plan(sc, precision=0.6, i_w=5.0)
    frame = LocalFrame(43.0921, 12.3884, 185.0)
    rally = [(10.0, 20.0), (150.0, 5.0)]
    res = export_plan(plan, frame, "qgc", tmp_path / "m.plan", rally=rally, fence=True)
    assert res.rally_points == 2
    doc = json.loads((tmp_path / "m.plan").read_text())
    points = doc["rallyPoints"]["points"]
    assert doc["rallyPoints"]["version"] == 2 and len(points) == 2
    lat, lon = frame.to_wgs84(np.array(rally))
    np.testing.assert_allclose([p[:2] for p in points], np.column_stack([lat, lon]), atol=1e-12)
    assert all(p[2] == plan.altitude for p in points)  # metres above home
    # back to local metres: the same points (round trip through the frame)
    np.testing.assert_allclose(frame.from_wgs84(np.array([p[0] for p in points]),
                                                np.array([p[1] for p in points])), rally, atol=1e-6)
    with pytest.raises(ParameterError, match="outside the geofence"):
        export_plan(plan, frame, "qgc", tmp_path / "far.plan", rally=[(5000.0, 0.0)], fence=True)
    with pytest.raises(ParameterError, match="carries no rally points"):
        export_plan(plan, frame, "wpl", tmp_path / "m.waypoints", rally=rally)
    assert not (tmp_path / "far.plan").exists() and not (tmp_path / "m.waypoints").exists()
    plain = json.loads(export_plan(plan, frame, "qgc", tmp_path / "p.plan") and (tmp_path / "p.plan").read_text())
    assert plain["rallyPoints"]["points"] == []
