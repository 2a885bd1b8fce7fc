"""``plan auto --dem`` and ``compare --dem`` (issue 26): the terrain designs inside the application layer."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import run_cli

from skyloc.field.geodesy import LocalFrame
from skyloc.field.terrain import FLAT_STATEMENT, local_dem, open_dem
from skyloc.planning.relief import terrain_flight_time
from skyloc.scenario import Area, Drone, Radio, Scenario
from skyloc.workflows.compare import compare_planners
from skyloc.workflows.terrain import TerrainRequest, checked_plan_on_dem

pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")

FRAME = LocalFrame(43.0921, 12.3884)
ORIGIN = "43.0921,12.3884"
AUTO = ["plan", "auto", "--area", "120x100", "--range", "60", "--precision", "2", "--altitude-min", "10",
        "--altitude-max", "10", "--verify", "1", "--verify-nodes", "20", "--search-seconds", "1"]


_run = run_cli


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    return str(local_dem(tmp_path_factory.mktemp("d") / "r.tif", FRAME,
                         lambda x, y: 300 + 0.1 * x + 15 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / 1800),
                         (-300, -300, 450, 450), pixel=5.0))


@pytest.fixture(scope="module")
def gentle(tmp_path_factory):
    """5 % and a 5 m hill: OMNI and DIR both absorb it at r = 60 m, eps_L = 2 m."""
    return str(local_dem(tmp_path_factory.mktemp("g") / "g.tif", FRAME,
                         lambda x, y: 300 + 0.05 * x + 5 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / 1800),
                         (-300, -300, 450, 450), pixel=5.0))


def test_plan_auto_chooses_the_fastest_verified_terrain_design(dem):
    code, out, err = _run([*AUTO, "--dem", dem, "--dem-accuracy", "0.05", "--origin", ORIGIN, "--json"])
    assert code == 0, err
    d = json.loads(out)
    t = d["terrain"]
    assert t["mode"] in ("amsl", "follow") and t["dem_accuracy_m"] == 0.05 and t["clearance_m"] == 10
    assert d["verified"] and d["sorties"]["n_sorties"] == 1 and d["check"]["ok"]
    # the winner's flight time is the one over the relief, and no verified-feasible runner-up flies faster
    assert d["flight_time_s"] == pytest.approx(d["mission_time_s"])
    terrain_rows = [c for c in d["runners_up"] if c["origin"].startswith("terrain ")]
    assert terrain_rows and {c["origin"] for c in terrain_rows} <= {"terrain follow", "terrain amsl"}
    assert all(c["flight_time_s"] >= d["flight_time_s"] - 1e-9 for c in terrain_rows if c["status"] == "longer")


def test_plan_auto_one_mode_and_flat(dem):
    code, out, err = _run([*AUTO, "--dem", dem, "--dem-accuracy", "0.05", "--origin", ORIGIN, "--terrain-mode",
                           "follow", "--antennas", "dir", "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["terrain"]["mode"] == "follow" and d["algorithm"] == "dir"
    assert all(c["origin"] == "terrain follow" for c in d["runners_up"])
    # constant AMSL at r = 60 m: DIR's design altitude (the worst relative height, ~38 m) leaves stripes so
    # narrow that no charge flies it -- refused, naming the way out (no silent flat split)
    code, _, err = _run([*AUTO, "--dem", dem, "--dem-accuracy", "0.05", "--origin", ORIGIN, "--terrain-mode",
                         "amsl", "--antennas", "dir"])
    assert code == 2 and "not split into sorties" in err and len(err.strip().splitlines()) == 1
    code, out, _ = _run([*AUTO, "--json"])
    assert code == 0 and json.loads(out)["terrain"] == FLAT_STATEMENT


@pytest.mark.parametrize("extra,needle", [
    (["--dem", "{dem}"], "--dem needs --origin"),
    (["--terrain-mode", "follow"], "go with --dem"),
    (["--dem", "{dem}", "--origin", ORIGIN, "--drones", "2"], "not split into sorties"),
    (["--dem", "{dem}", "--origin", ORIGIN, "--home", "center"], "drop --home"),
    (["--dem", "{dem}", "--dem-accuracy", "0.05", "--origin", ORIGIN, "--battery-m", "50"], "not split into sorties"),
    (["--dem", "{dem}", "--origin", ORIGIN, "--terrain-mode", "up"], "--terrain-mode must be one of"),
    (["--dem", "{dem}", "--origin", "10,10"], "does not cover the field"),
])
def test_plan_auto_dem_refusals_are_one_line(dem, extra, needle):
    code, _, err = _run([*AUTO, *[a.format(dem=dem) for a in extra]])
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_compare_over_the_dem(dem, gentle):
    code, out, err = _run(["compare", "omni", "dir", "--area", "120x100", "--range", "60", "--altitude", "10",
                           "--precision", "2", "--iw", "2", "--missions", "2", "--nodes", "20", "--dem", gentle,
                           "--dem-accuracy", "0.05", "--origin", ORIGIN, "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["terrain"].startswith("ground from the DEM g.tif")
    for name in ("omni", "dir"):
        assert d[name]["terrain"]["mode"] in ("amsl", "follow") and d[name]["all_within_precision"]
        assert d[name]["localized_fraction"] == 1.0
    code, _, err = _run(["compare", "omni", "scan", "--area", "120x100", "--dem", dem, "--origin", ORIGIN])
    assert code == 2 and "scan has no terrain design" in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(["compare", "omni", "--area", "120x100", "--origin", ORIGIN])
    assert code == 2 and "go with --dem" in err
    # OMNI at r = 60 m cannot absorb the 10 % + 15 m relief: refused with the numbers, one line
    code, _, err = _run(["compare", "omni", "--area", "120x100", "--range", "60", "--altitude", "10", "--precision",
                         "2", "--dem", dem, "--dem-accuracy", "0.05", "--origin", ORIGIN])
    assert code == 2 and "relief cannot be absorbed by OMNI" in err and len(err.strip().splitlines()) == 1


def test_compare_flies_the_terrain_plan_over_the_dem(dem):
    """The workflow with a Ground object: the plan flown is the checked terrain design, timed over the relief."""
    g = open_dem(dem, FRAME, 0.05)
    sc = Scenario(Area(120, 100), Radio(60, 0.1), Drone(10))
    s = compare_planners(["dir"], sc, {"precision": 2.0, "i_w": 2.0}, n_nodes=20, missions=2,
                         terrain=TerrainRequest(g, mode="follow"))
    tp, _ = checked_plan_on_dem("dir", sc, 2.0, 2.0, g, "follow")
    assert s["dir"]["path_length_m"] == pytest.approx(tp.plan.length)
    assert s["dir"]["flight_time_s"] == pytest.approx(terrain_flight_time(tp, sc.drone)["flight_time_s"])
    assert s["dir"]["max_worst_error"] <= 2.0
    flat = compare_planners(["dir"], sc, {"precision": 2.0, "i_w": 2.0}, n_nodes=20, missions=1)
    assert flat["terrain"] == FLAT_STATEMENT and flat["dir"]["path_length_m"] < tp.plan.length
