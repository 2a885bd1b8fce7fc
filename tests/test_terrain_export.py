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
#: A mission store that holds these test plans (DIR follow: ~1200 items); the default limits are tested below
BOARD = 20000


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
    ex = export_terrain_plan(tp, dem, FRAME, "qgc", "px4", alt_frame, max_items=BOARD)
    doc = json.loads(ex.text)["mission"]
    assert doc["globalPlanAltitudeMode"] == qgc_mode
    assert {it["frame"] for it in doc["items"] if it["command"] in (16, 22)} == {code}
    assert ex.min_clearance_m >= 10.0 - 0.01 and ex.max_altitude_error_m <= 0.01
    if mode == "amsl":
        assert ex.min_clearance_m > 10.0 - 0.01
    warned = " ".join(ex.warnings)
    assert ("take-off point" in warned) == (alt_frame == "relative" and mode == "follow")
    assert ("its own terrain data" in warned) == (alt_frame == "terrain")
    wpl = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", alt_frame, max_items=BOARD)
    assert wpl.min_clearance_m == pytest.approx(ex.min_clearance_m, abs=1e-3)


def test_pymavlink_reads_the_terrain_frame(dem, tmp_path):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    for simplify in (False, True):
        ex = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "terrain", max_items=BOARD, simplify=simplify)
        p = tmp_path / "m.waypoints"
        p.write_text(ex.text)
        loader = mavwp.MAVWPLoader()
        loader.load(str(p))
        frames = {loader.wp(i).frame for i in range(1, loader.count()) if loader.wp(i).command == 16}
        assert frames == {10}
        alts = [loader.wp(i).z for i in range(1, loader.count()) if loader.wp(i).command == 16]
        # at least 10 m above the DEM at every vertex; every vertex of the unsimplified route at DEM + 10 m
        # (lifted where a straight leg over a convex hill would dip)
        assert min(alts) >= 10.0 - 1e-3
        if not simplify:
            assert np.median(alts) == pytest.approx(10.0, abs=1e-3)


def test_scalar_altitude_unchanged():
    items = mission_items(np.array([43.0, 43.001]), np.array([12.0, 12.0]), np.zeros(2), 15.0,
                          Home(43.0, 12.0, 0.0, False), "px4", "relative", 7.0)
    assert [it.params[6] for it in items if it.command in (16, 22)] == [15.0, 15.0, 15.0]


def test_dir_holds_the_nose_like_the_flat_exporter(dem):
    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    px4 = json.loads(export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", max_items=BOARD).text)
    px4 = px4["mission"]["items"]
    assert {it["params"][3] for it in px4 if it["command"] == 16} == {FRAME.heading_deg % 360.0}
    ap = json.loads(export_terrain_plan(tp, dem, FRAME, "qgc", "ardupilot", "amsl", max_items=BOARD).text)
    ap = ap["mission"]["items"]
    assert any(it["command"] == 115 for it in ap)  # CONDITION_YAW after take-off


def test_too_many_items_refused_like_the_flat_exporter(dem, tmp_path, capsys):
    """Issue 24 sec. 5: never a file the vehicle truncates; the flat exporter's rule and message."""
    from skyloc.cli.main import main
    from skyloc.exceptions import InfeasibleError
    from skyloc.field.mavlink import ITEM_LIMITS

    tp = plan_on_terrain("dir", SC, 2.0, 2.0, dem, "follow")
    ok = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "amsl", max_items=BOARD, simplify=False)
    assert ok.items_ok and ok.item_limit == ok.to_dict()["item_limit"] == BOARD
    assert ok.n_items == len(ok.text.strip().splitlines()) - 1  # WPL: header, then home and the items, all stored
    assert ok.n_items > ITEM_LIMITS["ardupilot"]  # this plan is too long for a default board: refused
    with pytest.raises(InfeasibleError) as e:
        export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "amsl", simplify=False)
    msg = str(e.value)
    assert f"{ok.n_items} mission items exceed the 700 a ardupilot flight controller stores" in msg
    assert "nothing written" in msg and "--max-items 700" in msg and "splits it" in msg and "\n" not in msg
    with pytest.raises(InfeasibleError, match=f"exceed the {ok.n_items - 1} a ardupilot"):
        export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "amsl", max_items=ok.n_items - 1, simplify=False)
    with pytest.raises(InfeasibleError, match="exceed the 500 a px4"):
        export_terrain_plan(tp, dem, FRAME, "qgc", "px4", "amsl", simplify=False)
    assert export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "amsl", max_items=ok.n_items,
                               simplify=False).items_ok
    small = export_terrain_plan(tp, dem, FRAME, "wpl", "ardupilot", "amsl")  # simplified: fits a default board
    assert small.items_ok and small.n_items < ok.n_items == small.n_items_unsimplified

    # the CLI: one line, exit 2, no file
    dem_path = local_dem(tmp_path / "r.tif", FRAME, ground, (-250, -250, 400, 400), pixel=4.0)
    plan = tmp_path / "p.json"
    base = ["--area", "120x100", "--range", "60", "--altitude", "10", "--iw", "2", "--precision", "2"]
    origin = f"{FRAME.origin_lat},{FRAME.origin_lon}"
    assert _main(main, ["plan", "dir", *base, "--dem", str(dem_path), "--origin", origin, "--dem-accuracy",
                        "0.05", "--out", str(plan)]) == 0
    capsys.readouterr()
    out = tmp_path / "m.plan"
    assert _main(main, ["export", str(plan), "-o", str(out), "--origin", origin, "--dem", str(dem_path),
                        "--dem-accuracy", "0.05", "--max-items", "8"]) == 2
    err = capsys.readouterr().err.strip()
    assert not out.exists() and not list(tmp_path.glob("m_*.plan")) and len(err.splitlines()) == 1
    assert "files of at most 8 items" in err and "nothing written" in err and "--max-items" in err


def _main(main, argv) -> int:
    try:
        main(argv)
    except SystemExit as e:
        return int(e.code or 0)
    return 0
