"""Issue 24, sec. 5: never write a mission file the flight controller truncates. ``skyloc export
--max-items N`` (defaults: PX4 500, ArduPilot 700) splits into self-contained files of at most N
items between whole scans (the guarantee kept, checked), or refuses with nothing written."""

import json

import numpy as np
import pytest
from pymavlink import mavutil, mavwp
from typer.testing import CliRunner

from skyloc import get_planner
from skyloc.cli.main import app
from skyloc.exceptions import InfeasibleError
from skyloc.field.export import export_plan, render_plan
from skyloc.field.geodesy import LocalFrame
from skyloc.field.mavlink import ITEM_LIMITS
from skyloc.planning.dir import plan_dir
from skyloc.planning.mission_items import export_mission
from skyloc.planning.sorties import check_sorties
from skyloc.scenario import Area, Drone, Radio, Scenario

runner = CliRunner()
FRAME = LocalFrame(43.0502, 12.4237, 182.5, 90.0)
M = mavutil.mavlink


@pytest.fixture(scope="module")
def dir_plan():
    """DIR 300 x 300, I_w = 4: 7 scans of 76 waypoints; hovering 3 s each, 536 mission items."""
    return plan_dir(Scenario(Area(300, 300), Radio(r=150), Drone(h=15)), 0.3, 4.0)


def _items(path):
    """The mission items of a .plan, read by json (independent of skyloc's reader)."""
    return json.loads(path.read_text())["mission"]["items"]


def test_documented_defaults():
    assert ITEM_LIMITS == {"px4": 500, "ardupilot": 700}


def test_a_mission_over_the_limit_is_never_written(dir_plan, tmp_path):
    out = tmp_path / "m.plan"
    _, res = render_plan(dir_plan, FRAME, "qgc", hover_per_waypoint=3.0, max_items=200)
    assert res.n_items > 200 and not res.items_ok
    with pytest.raises(InfeasibleError) as e:
        export_plan(dir_plan, FRAME, None, out, hover_per_waypoint=3.0, max_items=200)
    assert "--max-items" in str(e.value) and "\n" not in str(e.value)
    assert not out.exists()


def test_split_into_self_contained_files_that_keep_the_guarantee(dir_plan, tmp_path):
    n = 250
    results, sorties = export_mission(dir_plan, FRAME, None, tmp_path / "m.plan", max_items=n,
                                      hover_per_waypoint=3.0)
    assert len(results) == len(sorties) > 1 and sorties.check.ok
    assert check_sorties(sorties).ok  # re-checked independently of the split
    files = sorted(tmp_path.glob("m_*.plan"))
    assert [str(p) for p in files] == [r.path for r in results]
    home = None
    for p, s in zip(files, sorties):
        items = _items(p)
        assert len(items) <= n
        assert items[0]["command"] == M.MAV_CMD_NAV_TAKEOFF and items[-1]["command"] == M.MAV_CMD_NAV_RETURN_TO_LAUNCH
        lat, lon = items[0]["params"][4:6]
        home = home or (lat, lon)
        assert (lat, lon) == pytest.approx(home, abs=1e-9)  # every file takes off at the same home
        # whole scans: the sortie's waypoints are the parent's scans s..e, complete
        scans = np.unique(dir_plan.scan[s.waypoints])
        assert np.array_equal(np.sort(s.waypoints), np.flatnonzero(np.isin(dir_plan.scan, scans)))
        wps = [it for it in items if it["command"] == M.MAV_CMD_NAV_WAYPOINT and it["params"][0] > 0]
        assert len(wps) == len(s.waypoints)  # each ranging waypoint a hover item with its hold
    flown = np.concatenate([s.waypoints for s in sorties])
    assert set(flown.tolist()) == set(range(dir_plan.n_waypoints))


def test_too_small_a_limit_is_refused_with_nothing_written(dir_plan, tmp_path):
    # DIR needs 3 consecutive scans per file (2 shared): 228 hovering waypoints > 150 items
    with pytest.raises(InfeasibleError) as e:
        export_mission(dir_plan, FRAME, None, tmp_path / "m.plan", max_items=150, hover_per_waypoint=3.0)
    msg = str(e.value)
    assert "150 items" in msg and "228 ranging waypoints" in msg and "--max-items" in msg and "\n" not in msg
    assert not list(tmp_path.iterdir())


def test_a_mission_within_the_limit_is_one_file(dir_plan, tmp_path):
    results, sorties = export_mission(dir_plan, FRAME, None, tmp_path / "m.plan")  # no hover: few items
    assert sorties is None and len(results) == 1 and results[0].n_items <= ITEM_LIMITS["px4"]
    assert [p.name for p in tmp_path.iterdir()] == ["m.plan"]


def test_waypoint_plans_fly_every_waypoint_once(tmp_path):
    bee = get_planner("localizer-bee").make_plan(Scenario(Area(900, 700), Radio(150, 0.1), Drone(30)))
    n = bee.n_waypoints // 2 + 3
    results, sorties = export_mission(bee, FRAME, "wpl", tmp_path / "m.waypoints", max_items=n)
    assert len(results) >= 2 and sorties.check.ok
    for r in results:
        lines = open(r.path).read().splitlines()
        assert len(lines) - 1 <= n  # the header is no item; WPL's home line is one
        wp = mavwp.MAVWPLoader()
        assert wp.load(r.path) == len(lines) - 1
    assert sorted(np.concatenate([s.waypoints for s in sorties]).tolist()) == list(range(bee.n_waypoints))


def test_cli_max_items(dir_plan, tmp_path):
    p = tmp_path / "dir.json"
    dir_plan.save(p)
    res = runner.invoke(app, ["export", str(p), "--origin", "43.05,12.42", "--hover", "3", "--max-items", "250",
                              "-o", str(tmp_path / "m.plan"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["n_files"] == len(out["exports"]) > 1 and out["split"]["check"]["ok"]
    assert all(e["n_items"] <= 250 and e["item_limit"] == 250 for e in out["exports"])
    res = runner.invoke(app, ["export", str(p), "--origin", "43.05,12.42", "--hover", "3",
                              "-o", str(tmp_path / "x.plan")])  # 536 items: more than PX4's 500
    assert res.exit_code == 0 and "more than 500 items" in res.stdout
    assert all(len(_items(f)) <= 500 for f in tmp_path.glob("x_*.plan")) and len(list(tmp_path.glob("x_*.plan"))) > 1
    assert not (tmp_path / "x.plan").exists()
    res = runner.invoke(app, ["export", str(p), "--origin", "43.05,12.42", "--hover", "3", "--max-items", "100",
                              "-o", str(tmp_path / "y.plan")])
    assert isinstance(res.exception, InfeasibleError) and not (tmp_path / "y.plan").exists()
