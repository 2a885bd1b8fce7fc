"""Per-planner behaviour comes from registry-entry fields and hooks, not from tags (issue 22)."""

import pathlib

import pytest

from skyloc.field.route import HOVER_KEYS
from skyloc.workflows.registry import get_planner, planners

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "skyloc"


def test_random_paths_and_the_iw_parameter_are_entry_fields():
    random = {e.name for e in planners() if e.random_path}
    assert random == {"random-waypoint", "rf"}
    assert random == {e.name for e in planners() if "random-path" in e.tags}   # the tag lists the field
    spaced = {e.name: e.iw_param for e in planners() if e.iw_param is not None}
    assert spaced == dict.fromkeys(("scan", "double-scan", "hilbert", "s-curves", "lmat", "random-waypoint"),
                                   "beacon_interval")
    assert get_planner("rf").flown is not None


@pytest.mark.parametrize("name", ["omni", "dir"])
def test_the_hover_rule_of_the_entry_is_the_one_its_plans_carry(name):
    entry = get_planner(name)
    sc_kw, kw = entry.example()
    from skyloc.scenario import Area, Drone, Radio, Scenario

    sc = Scenario(Area(*sc_kw["area"]), Radio(r=sc_kw["r"]), Drone(h=sc_kw["h"]))
    plan = entry.make_plan(sc, **kw)
    assert dict(entry.hover_rule()) == {k: plan.params[k] for k in HOVER_KEYS}


@pytest.mark.parametrize("path", ["workflows/compare.py", "experiments/missions.py", "workflows/auto.py"])
def test_no_tag_or_name_switch_left(path):
    text = (SRC / path).read_text()
    for switch in ('"random-path" in', '"adaptive" in', '"range-free" not in', "default_hover_s("):
        assert switch not in text, (path, switch)
