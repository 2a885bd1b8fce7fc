"""Issue 24, sec. 1: a sortie fits one charge only if it fits BOTH the distance (--battery-m) and the
usable endurance (reserve included); ``battery_ok`` means exactly that, in the split, its check and
the CLI."""

import json
from dataclasses import replace

import pytest
from typer.testing import CliRunner

from skyloc import get_planner
from skyloc.cli.main import app
from skyloc.exceptions import InfeasibleError
from skyloc.field.flight_time import flight_estimate
from skyloc.planning import sorties as S
from skyloc.planning.sorties import check_sorties, split_plan
from skyloc.scenario import Area, Drone, Radio, Scenario

runner = CliRunner()
SC = Scenario(Area(600, 400), Radio(150, 0.1), Drone(15))
#: 720 s usable; --battery-m 12000 would allow 12000 / 7 = 1714 s under the old "distance / cruise speed" rule
SHORT = replace(Drone(15), endurance_s=900.0)


@pytest.fixture(scope="module")
def omni():
    return get_planner("omni").make_plan(SC, precision=0.6, i_w=5.0, scan_direction="y")


def _fits_both(s, length_m, time_s):
    return s.length_m <= length_m + 1e-6 and s.flight_time_s <= time_s + 1e-6


def test_battery_m_never_replaces_the_usable_endurance(omni):
    assert flight_estimate(omni, SHORT).flight_time_s > 720  # the whole plan does not fit 720 s ...
    assert omni.length < 12000  # ... but fits the distance: the old rule called it one charge
    sp = split_plan(omni, SHORT, battery_m=12000)
    assert len(sp) > 1 and sp.check.ok and sp.battery_ok
    assert sp.time_limit_s == pytest.approx(720) and sp.length_limit_m == 12000
    for s in sp:
        assert _fits_both(s, 12000, 720) and s.estimate.battery_ok
        # the sortie's verdict is the flight model's for the drone with range = battery_m
        again = flight_estimate(s.plan, replace(SHORT, range_m=12000.0))
        assert again.battery_ok and again.flight_time_s == pytest.approx(s.flight_time_s)
    d = sp.to_dict()
    assert d["battery_ok"] is True and d["length_limit_m"] == 12000 and d["time_limit_s"] == pytest.approx(720)
    assert all(x["time_margin_s"] >= 0 and x["length_margin_m"] >= 0 for x in d["sorties"])


def test_distance_limit_still_holds(omni):
    sp = split_plan(omni, Drone(15), battery_m=3500)
    assert len(sp) > 1 and all(_fits_both(s, 3500, 1440) for s in sp) and sp.battery_ok


def test_check_refuses_a_sortie_over_either_limit(omni):
    sp = split_plan(omni, SHORT, battery_m=12000)
    # the same sorties judged against a tighter endurance: the independent check must fail them
    tighter = replace(sp, time_limit_s=0.5 * max(s.flight_time_s for s in sp))
    chk = check_sorties(tighter)
    assert not chk.ok and "exceeds the battery" in chk.constraint
    shorter = replace(sp, length_limit_m=0.5 * max(s.length_m for s in sp))
    assert not check_sorties(shorter).ok


def test_limits_are_both_the_distance_and_the_usable_endurance():
    assert S._limits(Drone(15), 13000) == (13000.0, pytest.approx(1440.0))
    assert S._limits(Drone(15), None) == (13000.0, pytest.approx(1440.0))  # the drone's range_m
    assert S._limits(replace(Drone(15), range_m=None), None)[0] == float("inf")


def test_readme_sortie_command_fits_both_limits_or_refuses(tmp_path):
    """The README's command: from the corner no split fits 1440 s (ferries), so it refuses and names
    the middle as --home; from the middle every sortie fits 13 km and 1440 s."""
    base = ["plan", "dir", "--area", "2000x2000", "--battery-m", "13000", "--drones", "3", "--origin", "43,12"]
    res = runner.invoke(app, [*base, "--export", str(tmp_path / "sorties.plan")])
    assert isinstance(res.exception, InfeasibleError), res.output
    msg = str(res.exception)
    assert "1440 s" in msg and "--home 1000,1000" in msg and "\n" not in msg
    assert not list(tmp_path.iterdir())  # nothing written
    res = runner.invoke(app, [*base, "--home", "1000,1000", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    s = out["sorties"]
    assert out["battery_ok"] is True and s["battery_ok"] is True and s["check"]["ok"]
    assert s["length_limit_m"] == 13000 and s["time_limit_s"] == pytest.approx(1440)
    for x in s["sorties"]:
        assert x["battery_ok"] and x["length_m"] <= 13000 and x["flight_time_s"] <= 1440


def test_the_whole_plan_is_judged_against_battery_m_too():
    """``plan NAME --battery-m``: the whole plan's verdict uses the same distance, not the drone's 13 km."""
    res = runner.invoke(app, ["plan", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5",
                              "--battery-m", "2500", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["flight"]["range_m"] == 2500 and out["path_length_m"] > 2500
    assert out["single_charge_ok"] is False and out["battery_ok"] is True and out["sorties"]["n_sorties"] > 1
