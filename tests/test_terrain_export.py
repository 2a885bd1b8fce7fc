"""Terrain plans written as mission files in the three altitude frames and read back (issue 26)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skyloc import Area, Drone, Radio, Scenario
from skyloc.field.geodesy import LocalFrame
from skyloc.field.mavlink import Home, mission_items
from skyloc.field.terrain import local_dem, open_dem
from skyloc.field.terrain_export import export_terrain_plan
from skyloc.planning.relief import plan_on_terrain

FRAME = LocalFrame(43.0921, 12.3884, 200.0)
SC = Scenario(Area(120, 100), Radio(60, 0.1), Drone(10))


def ground(x, y):
    return 200.0 + 0.10 * x + 15.0 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / (2 * 30.0 ** 2))


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    p = local_dem(tmp_path_factory.mktemp("dem") / "r.tif", FRAME, ground, (-250, -250, 400, 400), pixel=4.0)
    return open_dem(p, FRAME, accuracy=0.05)


@pytest.mark.parametrize("mode", ["amsl", "follow"])
@pytest.mark.parametrize("alt_frame,code,qgc_mode", [("amsl", 0, 2), ("relative", 3, 1), ("terrain", 10, 4)])
def test_frames_read_back_with_clearance(dem, mode, alt_frame, code, qgc_mode):
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, mode)
    ex = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", alt_frame)
    doc = json.loads(ex.text)["mission"]
    assert doc["globalPlanAltitudeMode"] == qgc_mode
    assert {it["frame"] for it in doc["items"] if it["command"] in (16, 22)} == {code}
    assert ex.min_clearance_m >= 10.0 - 0.01 and ex.max_altitude_error_m <= 0.01
    if mode == "amsl":
        assert ex.min_clearance_m > 10.0 - 0.01
    warned = " ".join(ex.warnings)
    assert ("take-off point" in warned) == (alt_frame == "relative" and mode == "follow")
    assert ("its own terrain data" in warned) == (alt_frame == "terrain")
    wpl = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", alt_frame)
    assert wpl.min_clearance_m == pytest.approx(ex.min_clearance_m, abs=1e-3)


def test_pymavlink_reads_the_terrain_frame(dem, tmp_path):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    ex = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "terrain")
    p = tmp_path / "m.waypoints"
    p.write_text(ex.text)
    loader = mavwp.MAVWPLoader()
    loader.load(str(p))
    frames = {loader.wp(i).frame for i in range(1, loader.count()) if loader.wp(i).command == 16}
    assert frames == {10}
    alts = [loader.wp(i).z for i in range(1, loader.count()) if loader.wp(i).command == 16]
    # terrain following at 10 m above the DEM, lifted where a straight leg over a convex hill would dip
    assert min(alts) >= 10.0 - 1e-3 and np.median(alts) == pytest.approx(10.0, abs=1e-3)


def test_scalar_altitude_unchanged():
    items = mission_items(np.array([43.0, 43.001]), np.array([12.0, 12.0]), np.zeros(2), 15.0,
                          Home(43.0, 12.0, 0.0, False), "px4", "relative", 7.0)
    assert [it.params[6] for it in items if it.command in (16, 22)] == [15.0, 15.0, 15.0]


def test_dir_holds_the_nose_like_the_flat_exporter(dem):
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    px4 = json.loads(export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl").text)["mission"]["items"]
    assert {it["params"][3] for it in px4 if it["command"] == 16} == {FRAME.heading_deg % 360.0}
    ap = json.loads(export_terrain_plan(tp, dem, FRAME, "qgc", "ardupilot", "amsl").text)["mission"]["items"]
    assert any(it["command"] == 115 for it in ap)  # CONDITION_YAW after take-off
