"""The simplified altitude profile of terrain missions and its split by --max-items (issue 26).

Every simplified profile is compared with the slow references: the clearance walked point by point
along every leg (:func:`leg_clearance_reference`, one DEM call per point, finer than the profile's
own sampling) and the unsimplified route (same horizontal path, never fewer items).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skyloc import Area, Drone, Radio, Scenario
from skyloc.exceptions import CheckFailedError, InfeasibleError
from skyloc.field.geodesy import LocalFrame
from skyloc.field.polyline import arc_positions
from skyloc.field.terrain import local_dem, open_dem
from skyloc.field.terrain_export import export_terrain_plan, simplified_route
from skyloc.field.terrain_profile import (
    fixed_vertices,
    leg_clearance,
    leg_clearance_reference,
    simplify_profile,
)
from skyloc.planning.relief import check_terrain_plan, plan_on_terrain, relief_of

pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")

FRAME = LocalFrame(43.0921, 12.3884, 200.0)
SC = Scenario(Area(120, 100), Radio(60, 0.1), Drone(10))


class Analytic:
    """A ground given by a function (no raster): what the algorithm sees of a DEM, exactly."""

    accuracy = 0.0
    flat = False

    def __init__(self, fn, pixel=5.0):
        self.fn, self.pixel_m = fn, pixel

    def height(self, xy):
        p = np.asarray(xy, float)
        return self.fn(p[..., 0], p[..., 1])


def _hill(x, y):
    return 200.0 + 0.10 * x + 15.0 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / (2 * 30.0 ** 2))


def _cliff(x, y):
    return 200.0 + 20.0 / (1.0 + np.exp(-(x - 60.0) / 0.5))  # a 20 m cliff over ~3 m at x = 60


@pytest.fixture(scope="module")
def dems(tmp_path_factory):
    d = tmp_path_factory.mktemp("dem")
    return {name: open_dem(local_dem(d / f"{name}.tif", FRAME, fn, (-250, -250, 400, 400), pixel=4.0), FRAME,
                           accuracy=0.05)
            for name, fn in (("hill", _hill), ("cliff", _cliff))}


def test_a_straight_leg_over_a_plane_keeps_its_two_ends():
    ground = Analytic(lambda x, y: 100.0 + 0.2 * x - 0.05 * y)
    xy = np.column_stack([np.linspace(0, 200, 101), np.linspace(0, 50, 101)])
    z = ground.height(xy) + 15.0
    idx, alt = simplify_profile(xy, z, ground, 15.0)
    assert list(idx) == [0, 100]
    assert alt[1] == pytest.approx(z[-1], abs=0.01)
    assert leg_clearance(xy[idx], alt, ground) >= 15.0


def test_turns_and_hovers_stay():
    xy = np.array([[0, 0], [10, 0], [20, 0], [20, 10], [20, 20], [10, 20], [0, 20.0]])
    hold = np.array([0, 0, 0, 0, 3.0, 0, 0])
    assert list(np.flatnonzero(fixed_vertices(xy, hold))) == [0, 2, 4, 6]
    back = np.array([[0, 0], [10, 0], [5, 0.0]])  # a reversal is a turn
    assert fixed_vertices(back).all()


@pytest.mark.parametrize("name", ["hill", "cliff"])
def test_profile_over_rasters_keeps_the_clearance_against_the_slow_reference(dems, name):
    dem = dems[name]
    xy = np.column_stack([np.linspace(0, 120, 61), np.full(61, 50.0)])
    z = dem.height(xy) + 10.0  # the dense profile (vertices only: its legs may dip over convex ground)
    idx, alt = simplify_profile(xy, z, dem, 10.0)
    assert 2 <= len(idx) < len(xy)
    ref = leg_clearance_reference(xy[idx], alt, dem, step=dem.pixel_m / 40)
    assert ref >= 10.0 - 1e-3
    assert leg_clearance(xy[idx], alt, dem) == pytest.approx(ref, abs=0.01)


def test_the_design_band_is_kept_and_an_impossible_band_refused():
    ground = Analytic(lambda x, y: 100.0 + 20.0 * np.exp(-((x - 100) ** 2) / (2 * 25.0 ** 2)))
    xy = np.column_stack([np.linspace(0, 200, 101), np.zeros(101)])
    z = ground.height(xy) + 10.0
    idx0, alt0 = simplify_profile(xy, z, ground, 10.0)
    s = np.hypot(*np.diff(xy, axis=0).T).cumsum()
    s = np.r_[0.0, s]
    # a waypoint at s = 60 m whose band tops out 1 m above the clearance there: the free profile is higher
    hi = float(ground.height(np.array([[60.0, 0.0]]))[0]) + 11.0
    assert np.interp(60.0, s[idx0], alt0) > hi
    idx, alt = simplify_profile(xy, z, ground, 10.0, band_s=[60.0], band_lo=[0.0], band_hi=[hi])
    assert np.interp(60.0, s[idx], alt) <= hi + 1e-9 and len(idx) > len(idx0)
    assert leg_clearance_reference(xy[idx], alt, ground, 0.1) >= 10.0 - 1e-3
    with pytest.raises(CheckFailedError, match="band"):
        simplify_profile(xy, z, ground, 10.0, band_s=[60.0], band_lo=[0.0], band_hi=[hi - 2.0])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amp=st.floats(-25, 25), sigma=st.floats(5, 60), cx=st.floats(0, 150), slope=st.floats(-0.3, 0.3),
       clearance=st.floats(5, 30), n=st.integers(3, 80))
def test_property_any_hill_any_route(amp, sigma, cx, slope, clearance, n):
    ground = Analytic(lambda x, y: 300.0 + slope * x + amp * np.exp(-((x - cx) ** 2 + (y - 20) ** 2)
                                                                   / (2 * sigma ** 2)), pixel=2.0)
    xy = np.column_stack([np.linspace(0, 150, n), np.linspace(0, 40, n)])
    z = ground.height(xy) + clearance
    idx, alt = simplify_profile(xy, z, ground, clearance, land_at=z[-1])
    assert idx[0] == 0 and idx[-1] == n - 1 and np.all(np.diff(idx) > 0) and z[0] <= alt[0] <= z[0] + 0.01
    assert leg_clearance_reference(xy[idx], alt, ground, 0.1) >= clearance - 2e-3


def test_fast_leg_clearance_equals_the_reference():
    plane = Analytic(lambda x, y: 50.0 + 0.1 * x + 0.3 * y)
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 100, (12, 2))
    z = plane.height(xy) + rng.uniform(5, 20, 12)
    # over a plane the ground is linear along a leg: the minimum is at a vertex, both find it exactly
    assert leg_clearance(xy, z, plane) == pytest.approx(leg_clearance_reference(xy, z, plane, 0.05), abs=1e-9)
    hill = Analytic(lambda x, y: 50.0 + 20.0 * np.exp(-((x - 50) ** 2 + (y - 50) ** 2) / 200.0), pixel=2.0)
    zh = hill.height(xy) + 1.0
    fast, slow = leg_clearance(xy, zh, hill), leg_clearance_reference(xy, zh, hill, 0.01)
    assert fast >= slow - 1e-9 and fast - slow < 0.02


@pytest.mark.parametrize("alg,mode,r,eps", [("omni", "follow", 100.0, 1.5), ("dir", "amsl", 60.0, 2.0),
                                            ("dir", "follow", 60.0, 2.0)])  # OMNI at constant AMSL: refused here
def test_simplified_terrain_plans_pass_the_plans_own_check(dems, alg, mode, r, eps):
    """The simplified profile against the unsimplified route (the reference) and the independent checker."""
    dem = dems["hill"]
    drone = Drone(10, antenna_switch_s=1.0)  # DIR hovers: its waypoints stay vertices
    tp = plan_on_terrain(alg, dataclasses.replace(SC, drone=drone, radio=Radio(r, 0.1)), eps, 2.0, dem, mode)
    dense = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", drone, max_items=10 ** 6, simplify=False)
    ex = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", drone, max_items=10 ** 6)
    assert ex.n_items < dense.n_items == ex.n_items_unsimplified
    xy, hold, z, n = simplified_route(tp, dem, drone)
    assert n == dense.n_items - (ex.n_items - len(xy))
    # same horizontal path: every vertex of the plan's route lies on the simplified polyline
    s_dense = arc_positions(xy, tp.route_xy)
    assert s_dense[-1] == pytest.approx(float(np.hypot(*np.diff(xy, axis=0).T).sum()))
    assert (hold > 0).sum() == (tp.plan.n_waypoints if alg == "dir" else 0)
    if mode == "amsl":
        assert z.min() >= tp.route_z.min() - 1e-9  # level flight stays at (or above) its altitude
    # the slow references: clearance along every leg, relative heights within the design, the plan's checker
    assert leg_clearance_reference(xy, z, dem, dem.pixel_m / 8) >= tp.clearance - 0.01
    s = np.r_[0.0, np.hypot(*np.diff(xy, axis=0).T).cumsum()]
    z_w = np.interp(arc_positions(xy, tp.plan.waypoints), s, z)
    assert relief_of(tp.plan.waypoints, z_w, dem, tp.relief.radius, tp.antenna).worst <= tp.h_design + 0.01
    chk = check_terrain_plan(dataclasses.replace(tp, z=z_w, route_xy=xy, route_z=z), dem)
    assert chk.ok, chk.failures


def test_split_by_max_items_into_flyable_files(dems, tmp_path):
    from skyloc.planning.terrain_mission import export_terrain_mission

    dem = dems["hill"]
    drone = Drone(10, antenna_switch_s=1.0)
    tp = plan_on_terrain("dir", dataclasses.replace(SC, drone=drone), 2.0, 2.0, dem, "follow")
    one, sp = export_terrain_mission(tp, dem, FRAME, tmp_path / "all.plan", drone=drone, max_items=10 ** 4)
    assert sp is None and len(one) == 1 and (tmp_path / "all.plan").exists()
    limit = 600  # ~1020 hover stops (one item each): 3 files (DIR's cuts share scans, so fewer items fail)
    assert one[0].n_items > limit
    exports, sp = export_terrain_mission(tp, dem, FRAME, tmp_path / "m.plan", drone=drone, max_items=limit)
    assert sp is not None and sp.check.ok and len(exports) == len(sp) >= 3
    width = len(str(len(exports)))
    assert [e.path for e in exports] == [str(tmp_path / f"m_{i:0{width}d}.plan") for i in range(1, len(exports) + 1)]
    assert not (tmp_path / "m.plan").exists()
    covered = set()
    for e, sortie in zip(exports, sp):
        doc = json.loads(open(e.path).read())["mission"]
        items = doc["items"]
        assert e.n_items == len(items) <= limit and e.min_clearance_m >= tp.clearance - 0.01
        take = items[0]
        nav = [it for it in items if it["command"] == 16]
        home = doc["plannedHomePosition"]
        # take-off at home climbing to the first vertex's altitude, the route back home, RTL
        assert take["command"] == 22 and take["params"][4:6] == pytest.approx(home[:2])
        assert take["params"][6] == pytest.approx(nav[0]["params"][6]) and items[-1]["command"] == 20
        assert nav[0]["params"][4:6] == pytest.approx(home[:2]) and nav[-1]["params"][4:6] == pytest.approx(home[:2])
        assert sum(it["params"][0] > 0 for it in nav) == sortie.plan.n_waypoints  # every hover stop kept
        covered |= set(int(i) for i in sortie.waypoints)
    assert covered == set(range(tp.plan.n_waypoints))
    with pytest.raises(InfeasibleError, match="files of at most 8 items"):
        export_terrain_mission(tp, dem, FRAME, tmp_path / "x.plan", drone=drone, max_items=8)
    assert not list(tmp_path.glob("x*.plan"))


def test_readme_dem_line_is_not_refused(tmp_path):
    """The README's "With your own files" DEM export: a PX4 board stores it (bench_terrain's relief)."""
    import contextlib
    import io

    from skyloc.cli.main import main

    dem = local_dem(tmp_path / "field_dem.tif", LocalFrame(43.09, 12.39),
                    lambda x, y: 300.0 + 0.10 * x + 15.0 * np.exp(-((x - 100) ** 2 + (y - 100) ** 2) / 3200.0),
                    (-500, -500, 700, 700), pixel=5.0)
    out = tmp_path / "hill.plan"
    argv = ["plan", "dir", "--area", "200x200", "--precision", "2", "--iw", "2", "--dem", str(dem),
            "--dem-accuracy", "0.1", "--origin", "43.09,12.39", "--export", str(out)]
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            main(argv)
            code = 0
        except SystemExit as e:
            code = int(e.code or 0)
    assert code == 0, err.getvalue()
    items = json.loads(out.read_text())["mission"]["items"]
    assert len(items) <= 500 and math.isfinite(items[0]["params"][6])


#: A public 1-arc-second DEM tile (WGS84, int16, 720 x 360 px: 47.80-47.90 N, 121.40-121.60 W, the Skykomish
#: valley, Washington): ``tests/test_data/dem.tif`` of github.com/dankluskiewicz/insolation_model at commit
#: 72a5be7e142c4a9141b467a8147e32ef00088c21 (183 577 bytes). The repository states no licence, so the tile is
#: not committed here: set SKYLOC_PUBLIC_DEM to its path to run this test (docs/decisions/terrain.md sec. 11).
PUBLIC_DEM = "SKYLOC_PUBLIC_DEM"


def test_a_public_dem_tile(tmp_path):
    import os

    path = os.environ.get(PUBLIC_DEM)
    if not path or not os.path.exists(path):
        pytest.skip(f"{PUBLIC_DEM} not set (the public tile is not committed: no licence stated)")
    from skyloc.planning.terrain_mission import export_terrain_mission

    frame = LocalFrame(47.84993, -121.50744)  # a 200 m field on the valley floor
    dem = open_dem(path, frame, bounds=(-500, -500, 700, 700))
    assert dem.crs.is_geographic and dem.pixel_m == pytest.approx(30.9, abs=0.5) and dem.accuracy == 2.0
    assert 200.0 < float(dem.height(np.array([[100.0, 100.0]]))[0]) < 260.0
    sc = Scenario(Area(200, 200), Radio(150, 0.1), Drone(15))
    tp = plan_on_terrain("omni", sc, 3.0, 2.0, dem, "follow")
    assert check_terrain_plan(tp, dem).ok
    (ex,), sp = export_terrain_mission(tp, dem, LocalFrame(47.84993, -121.50744), tmp_path / "m.plan")
    assert sp is None and ex.n_items <= 500 < ex.n_items_unsimplified and ex.min_clearance_m >= 15.0 - 0.01
    xy, _, z, _ = simplified_route(tp, dem, Drone(15))
    assert leg_clearance_reference(xy, z, dem, dem.pixel_m / 16) >= 15.0 - 0.01


def test_cli_export_splits_by_max_items(dems, tmp_path):
    """``skyloc export PLAN --dem --max-items N``: one line per file, JSON with every file and the split."""
    from cli_helpers import run_cli as run

    dem = local_dem(tmp_path / "r.tif", FRAME, _hill, (-250, -250, 400, 400), pixel=4.0)
    origin = f"{FRAME.origin_lat},{FRAME.origin_lon}"
    plan = tmp_path / "p.json"
    code, _, err = run(["plan", "dir", "--area", "120x100", "--range", "60", "--altitude", "10", "--iw", "2",
                        "--precision", "2", "--dem", str(dem), "--origin", origin, "--dem-accuracy", "0.05",
                        "--terrain-mode", "follow", "--out", str(plan)])
    assert code == 0, err
    base = ["export", str(plan), "--origin", origin, "--dem", str(dem), "--dem-accuracy", "0.05",
            "--altitude-frame", "amsl"]
    code, out, err = run([*base, "-o", str(tmp_path / "one.plan"), "--json"])
    assert code == 0, err
    whole = json.loads(out)
    assert whole["n_files"] == 1 and whole["items"] < whole["items_unsimplified"] and whole["flight_time_s"] > 0
    limit = whole["items"] - 5
    code, out, err = run([*base, "-o", str(tmp_path / "m.plan"), "--max-items", str(limit), "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["n_files"] == len(d["exports"]) == d["split"]["n_sorties"] >= 2 and d["split"]["check"]["ok"]
    for i, e in enumerate(d["exports"], start=1):
        assert e["path"] == str(tmp_path / f"m_{i}.plan") and e["items"] <= limit and e["min_clearance_m"] >= 9.99
        assert len(json.loads(open(e["path"]).read())["mission"]["items"]) == e["items"]
    code, out, err = run([*base, "-o", str(tmp_path / "t.plan"), "--max-items", str(limit)])
    assert code == 0 and f"split into {d['n_files']} files" in out and out.count("wrote ") == d["n_files"]


def test_terrain_frame_is_simplified_in_the_height_above_the_ground(dems):
    """MAV_FRAME_GLOBAL_TERRAIN_ALT: the autopilot flies ground + a height linear between items (not a 3-D line)."""
    dem = dems["hill"]
    sc = dataclasses.replace(SC, radio=Radio(100, 0.1))
    tp = plan_on_terrain("omni", sc, 1.5, 2.0, dem, "follow")
    xy, _, z, n = simplified_route(tp, dem, sc.drone, altitude_frame="terrain")
    agl = z - dem.height(xy)
    assert len(xy) < n and agl.min() >= tp.clearance  # linear between items: the vertices bound every leg
    s = np.r_[0.0, np.hypot(*np.diff(xy, axis=0).T).cumsum()]
    z_w = dem.height(tp.plan.waypoints) + np.interp(arc_positions(xy, tp.plan.waypoints), s, agl)
    assert relief_of(tp.plan.waypoints, z_w, dem, tp.relief.radius, tp.antenna).worst <= tp.h_design + 0.01
    ex = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "terrain", sc.drone)
    assert ex.min_clearance_m >= tp.clearance - 0.01 and ex.n_items < ex.n_items_unsimplified


def test_hover_option_reaches_the_terrain_file(dems):
    """``skyloc export --dem --hover S``: S at every ranging waypoint, each a vertex of the file."""
    dem = dems["hill"]
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    plain = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", SC.drone)
    held = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", SC.drone, max_items=10 ** 4, hover_s=3.0)
    holds = [it["params"][0] for it in json.loads(held.text)["mission"]["items"] if it["command"] == 16]
    assert sorted(set(holds)) == [0.0, 3.0] and holds.count(3.0) == tp.plan.n_waypoints
    assert plain.n_items < tp.plan.n_waypoints < held.n_items


def test_landing_comes_down_to_the_planned_altitude():
    """A hill before home: the lowest walk ends high; ``land_at`` rejoins a last leg down to home (one vertex more)."""
    ground = Analytic(lambda x, y: 100.0 + 30.0 * np.exp(-((x - 150) ** 2) / (2 * 12.0 ** 2)), pixel=2.0)
    xy = np.column_stack([np.linspace(0, 200, 201), np.zeros(201)])
    z = ground.height(xy) + 10.0
    idx0, alt0 = simplify_profile(xy, z, ground, 10.0)
    assert alt0[-1] > z[-1] + 1.0  # the tangent over the hill arrives high
    idx, alt = simplify_profile(xy, z, ground, 10.0, land_at=z[-1])
    assert alt[-1] == pytest.approx(z[-1], abs=0.01) and len(idx) <= len(idx0) + 1
    assert leg_clearance_reference(xy[idx], alt, ground, 0.05) >= 10.0 - 1e-3
    assert np.abs(np.diff(alt)).sum() + alt[-1] < np.abs(np.diff(alt0)).sum() + alt0[-1]
