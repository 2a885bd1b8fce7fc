"""``skyloc plan omni|dir --dem`` (issue 26, CLI step): JSON, export, refusals on one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import run_cli

from skyloc.field.geodesy import LocalFrame
from skyloc.field.terrain import local_dem

ORIGIN = "43.0921,12.3884"
BASE = ["--area", "120x100", "--range", "60", "--altitude", "10", "--iw", "2"]


_run = run_cli


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    f = LocalFrame(43.0921, 12.3884)
    return str(local_dem(tmp_path_factory.mktemp("d") / "r.tif", f,
                         lambda x, y: 300 + 0.1 * x + 15 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / 1800),
                         (-300, -300, 450, 450), pixel=5.0))


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_plan_dir_with_dem_json_and_export(dem, tmp_path):
    args = ["plan", "dir", *BASE, "--precision", "2", "--dem", dem, "--origin", ORIGIN, "--dem-accuracy", "0.05"]
    code, out, err = _run([*args, "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["coverage_ok"] and d["terrain"]["mode"] == "follow" and d["terrain"]["dem_accuracy_m"] == 0.05
    # ~1000 route vertices, simplified to a mission a PX4 board stores (field/terrain_export.py)
    code, out, err = _run([*args, "--export", str(tmp_path / "m.plan"), "--json"])
    assert code == 0, err
    ex = json.loads(out)["export"]
    assert (tmp_path / "m.plan").exists() and ex["n_files"] == 1 and ex["items"] <= ex["item_limit"] == 500
    assert ex["items_unsimplified"] > 500 and ex["min_clearance_m"] >= 10 - 0.01


def test_flat_plan_says_so():
    code, out, _ = _run(["plan", "dir", *BASE, "--precision", "2", "--json"])
    assert code == 0 and json.loads(out)["terrain"] == "assumes flat ground at the take-off altitude"


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
@pytest.mark.parametrize("extra,needle", [
    (["--precision", "0.5"], "relief cannot be absorbed"),
    (["--precision", "2", "--terrain-mode", "sideways"], "--terrain-mode"),
])
def test_refusals_one_line_exit_2(dem, extra, needle):
    code, _, err = _run(["plan", "dir", *BASE, *extra, "--dem", dem, "--origin", ORIGIN, "--dem-accuracy", "0.05"])
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_dem_needs_origin(dem):
    code, _, err = _run(["plan", "omni", *BASE, "--precision", "2", "--dem", dem])
    assert code == 2 and "--origin" in err


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_simulate_dir_on_the_dem(dem):
    code, out, err = _run(["simulate", "dir", *BASE, "--precision", "2", "--dem", dem, "--origin", ORIGIN,
                           "--dem-accuracy", "0.05", "--nodes", "40", "--missions", "2", "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["within_precision"] and d["worst_error"] <= 2.0 and d["localized"] == 80


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
@pytest.mark.parametrize("alt_frame,code", [("amsl", 0), ("relative", 3), ("terrain", 10)])
def test_export_a_saved_terrain_plan(dem, tmp_path, alt_frame, code):
    plan = tmp_path / "p.json"
    c, _, err = _run(["plan", "dir", *BASE, "--precision", "2", "--dem", dem, "--origin", ORIGIN,
                      "--dem-accuracy", "0.05", "--terrain-mode", "follow", "--out", str(plan)])
    assert c == 0, err
    c, out, err = _run(["export", str(plan), "-o", str(tmp_path / "m.waypoints"), "--origin", ORIGIN,
                        "--dem", dem, "--dem-accuracy", "0.05", "--altitude-frame", alt_frame, "--json"])
    assert c == 0, err
    d = json.loads(out)
    assert d["frame_code"] == code and d["min_clearance_m"] >= 10 - 0.01 and d["n_files"] == 1
    assert ("take-off point" in err) == (alt_frame == "relative")  # relative frame of a terrain plan: warned
    # a flat plan over a DEM is refused on one line
    flat = tmp_path / "flat.json"
    assert _run(["plan", "dir", *BASE, "--precision", "2", "--out", str(flat)])[0] == 0
    c, _, err = _run(["export", str(flat), "-o", str(tmp_path / "f.plan"), "--origin", ORIGIN, "--dem", dem])
    assert c == 2 and "planned on flat ground" in err and len(err.strip().splitlines()) == 1
