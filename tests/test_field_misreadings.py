"""Issue 24, sec. 5: no silent mis-reading of areas, places and files. Each case asserts its message
(one line, exit 2, nothing written) or the numbers it now reports, checked independently."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import box
from typer.testing import CliRunner

from skyloc.cli.main import app
from skyloc.exceptions import ParameterError, SkylocError
from skyloc.field.geodesy import LocalFrame
from skyloc.field.location import MAX_ORIGIN_DISTANCE_M, locate
from skyloc.scenario import Area

runner = CliRunner()
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "field.geojson"


def _fails(args, *words):
    res = runner.invoke(app, args)
    assert isinstance(res.exception, SkylocError), (res.output, res.exception)
    msg = str(res.exception)
    assert "\n" not in msg and all(w in msg for w in words), msg
    return msg


def _json(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res


# --- --area: units, and no 0.15 m^2 fields --------------------------------------------------------

@pytest.mark.parametrize("text, qx, qy", [("500x300", 500, 300), ("500mx300m", 500, 300), ("0.5kmx0.3km", 500, 300),
                                          ("0.5KMx300m", 500, 300), ("500 m x 300 m", 500, 300), ("1e3x2e2", 1000, 200),
                                          (".5kmX.3km", 500, 300)])
def test_area_units(text, qx, qy):
    a = Area.parse(text)
    assert (a.qx, a.qy) == (qx, qy)


def test_area_below_the_polygon_minimum_is_refused_with_a_hint():
    with pytest.raises(ParameterError) as e:
        Area.parse("0.5x0.3")
    msg = str(e.value)
    assert "0.15 m^2" in msg and "100 m^2" in msg and "0.5kmx0.3km" in msg and "\n" not in msg
    _fails(["plan", "omni", "--area", "0.5x0.3"], "--area", "0.5kmx0.3km")
    assert Area.parse("10x10").qx == 10  # exactly the minimum is a field


def test_area_with_km_plans_the_same_as_metres():
    a, _ = _json(["plan", "omni", "--area", "0.3kmx0.2km", "--precision", "0.6", "--iw", "5", "--json"])
    b, _ = _json(["plan", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5", "--json"])
    assert a["path_length_m"] == b["path_length_m"] and a["waypoints"] == b["waypoints"]


# --- --export with a suffix that names no format -----------------------------------------------

def test_plan_export_with_an_unknown_suffix_needs_format(tmp_path):
    out = tmp_path / "mission.txt"
    _fails(["plan", "omni", "--area", "300x200", "--origin", "43,12", "--export", str(out)],
           "mission.txt", "--format")
    assert not out.exists() and not list(tmp_path.iterdir())
    res = runner.invoke(app, ["plan", "omni", "--area", "300x200", "--origin", "43,12", "--export", str(out),
                              "--format", "wpl"])
    assert res.exit_code == 0, res.output
    assert out.read_text().startswith("QGC WPL 110")


def test_export_command_with_an_unknown_suffix_needs_format(tmp_path):
    plan = tmp_path / "p.json"
    assert runner.invoke(app, ["plan", "omni", "--area", "300x200", "--out", str(plan)]).exit_code == 0
    _fails(["export", str(plan), "--origin", "43,12", "-o", str(tmp_path / "m.txt")], "m.txt", "--format")
    assert not (tmp_path / "m.txt").exists()
    assert runner.invoke(app, ["export", str(plan), "--origin", "43,12", "-o", str(tmp_path / "m.txt"),
                               "--format", "wpl"]).exit_code == 0


def test_exit_code_2_and_one_line_through_the_console_script(tmp_path):
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "plan", "omni", "--area", "0.5x0.3"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "0.5kmx0.3km" in p.stderr


# --- where the field is ----------------------------------------------------------------------------

def _outside_reference(qx, qy, poly_xy, step=0.25):
    """Distance of the densified route from the rectangle [0, qx] x [0, qy], by hand (no shapely)."""
    pts = [poly_xy[0]]
    for a, b in zip(poly_xy[:-1], poly_xy[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        pts += [a + (b - a) * t for t in np.linspace(0, 1, n + 1)[1:]]
    p = np.asarray(pts)
    dx = np.maximum(0, np.maximum(-p[:, 0], p[:, 0] - qx))
    dy = np.maximum(0, np.maximum(-p[:, 1], p[:, 1] - qy))
    d = np.hypot(dx, dy)
    return d.max(), d[0]


def test_plan_reports_where_the_field_is_and_how_far_the_route_leaves_it(tmp_path):
    out, res = _json(["plan", "omni", "--area", "300x200", "--origin", "43,12", "--json", "--out",
                      str(tmp_path / "p.json")])
    f = LocalFrame(43, 12)
    lat, lon = f.to_wgs84(np.array([[150.0, 100.0]]))
    assert out["centroid_lat"] == pytest.approx(lat[0], abs=1e-9)
    assert out["centroid_lon"] == pytest.approx(lon[0], abs=1e-9)
    assert out["area_ha"] == pytest.approx(6.0)
    far, takeoff = _outside_reference(300, 200, np.asarray(out["polyline"], float))
    assert out["route_outside_field_m"] == pytest.approx(far, abs=0.3) and far > 100  # OMNI's scans start outside Q
    assert out["takeoff_outside_field_m"] == pytest.approx(takeoff, abs=1e-6)
    assert out["swapped_valid"] is True and out["swapped_lat"] == pytest.approx(out["centroid_lon"])
    assert "swapped" in res.stderr  # 12 N 43 E is a place too: warned
    table = runner.invoke(app, ["plan", "omni", "--area", "300x200", "--origin", "43,12"]).stdout
    assert "43.00090 N" in table and "12.00184 E" in table and "outside" in table
    # the same numbers from skyloc export
    ex, _ = _json(["export", str(tmp_path / "p.json"), "--origin", "43,12", "-o", str(tmp_path / "m.plan"), "--json"])
    assert ex["centroid_lat"] == pytest.approx(out["centroid_lat"]) and ex["area_ha"] == pytest.approx(6.0)
    assert ex["route_outside_field_m"] == pytest.approx(out["route_outside_field_m"], abs=1e-6)


def test_no_swap_warning_where_the_swapped_reading_is_impossible():
    # longitude 120 E (Western Australia): as a latitude it would be out of range
    loc = locate(box(0, 0, 300, 200), LocalFrame(-31.9, 120.0), np.array([[0.0, 0.0], [300.0, 200.0]]))
    assert not loc.swapped_valid and loc.swap_warning() is None and loc.route_outside_field_m == 0


def _swapped_field(tmp_path):
    """The example field written lat,lon instead of GeoJSON's lon,lat: both readings in range."""
    g = json.loads(EXAMPLE.read_text())

    def swap(c):
        return [swap(x) for x in c] if isinstance(c[0], list) else [c[1], c[0]]

    geom = g["features"][0]["geometry"] if g.get("type") == "FeatureCollection" else g.get("geometry", g)
    geom["coordinates"] = swap(geom["coordinates"])
    p = tmp_path / "swapped.geojson"
    p.write_text(json.dumps(g))
    return p


def test_a_field_with_lat_and_lon_swapped_says_where_it_lands(tmp_path):
    right, _ = _json(["plan", "omni", "--area-file", str(EXAMPLE), "--json"])
    wrong, res = _json(["plan", "omni", "--area-file", str(_swapped_field(tmp_path)), "--json"])
    assert right["centroid_lat"] == pytest.approx(43.0229, abs=1e-3)
    assert right["centroid_lon"] == pytest.approx(12.4334, abs=1e-3)
    # the swapped file plans off the Horn of Africa, and says so, with the right reading beside it
    assert wrong["centroid_lat"] == pytest.approx(12.43, abs=0.01)
    assert wrong["centroid_lon"] == pytest.approx(43.02, abs=0.01)
    assert wrong["swapped_lat"] == pytest.approx(43.02, abs=0.01)
    assert "swapped" in res.stderr and "lat 12.43" in res.stderr


def test_an_origin_far_from_the_field_is_refused(tmp_path):
    _fails(["plan", "omni", "--area-file", str(EXAMPLE), "--origin", "12.43,43.02"],
           "--origin", "swapped", "km from the field")
    near, _ = _json(["plan", "omni", "--area-file", str(EXAMPLE), "--origin", "43.02,12.43", "--json"])
    assert near["area_ha"] == pytest.approx(31.32, abs=0.01)
    # 5 km is the line: 4 km away is accepted, 6 km refused (docs/decisions/field.md sec. 10)
    lat0 = 43.0229
    for km, ok in ((4.0, True), (6.0, False)):
        dlat = (km * 1000 + 400) / 111_000  # north of the field's northern edge (the field is < 800 m across)
        args = ["plan", "omni", "--area-file", str(EXAMPLE), "--origin", f"{lat0 + dlat:.5f},12.4334"]
        if ok:
            assert runner.invoke(app, args).exit_code == 0
        else:
            _fails(args, "--origin", "km from the field", "more than 5 km")
    assert MAX_ORIGIN_DISTANCE_M == 5000


def test_export_origin_far_from_a_planned_field_is_refused(tmp_path):
    """A plan with its own frame re-placed by ``export --origin``: the 5 km rule measures from its field."""
    plan = tmp_path / "p.json"
    assert runner.invoke(app, ["plan", "omni", "--area-file", str(EXAMPLE), "--out", str(plan)]).exit_code == 0
    own = json.loads(plan.read_text())["params"]["frame"]
    out = tmp_path / "m.plan"
    # the swap lands ~3000 km away: the old code re-placed the local metres there with exit 0
    _fails(["export", str(plan), "-o", str(out), "--origin", "12.43,43.02"],
           "--origin 12.43,43.02", "km from the field", "more than 5 km", "drop --origin")
    assert not out.exists()
    # near the field (the plan's own origin, or 1 km off it to add an altitude) is accepted as before
    for lat in (own["origin_lat"], own["origin_lat"] + 0.009):
        res = runner.invoke(app, ["export", str(plan), "-o", str(out), "--origin",
                                  f"{lat:.6f},{own['origin_lon']:.6f},185"])
        assert res.exit_code == 0 and out.exists(), res.output
