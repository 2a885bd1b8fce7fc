"""compare_planners: every planner on the same deployments and noise, the keys of `skyloc compare`
(today's OMNI/DIR keys included), RF's adaptive length, per-planner options, errors, the plot."""

import json
import math

import numpy as np
import pytest

from skyloc._json import to_jsonable
from skyloc.exceptions import ParameterError
from skyloc.mission.campaign import run_campaign
from skyloc.mission.comparison import (
    PLANNER_KEYS,
    compare_planners,
    path_seed,
    save_comparison_plot,
)
from skyloc.mission.dir import simulate_dir
from skyloc.mission.metrics import summarize_missions
from skyloc.planning.registry import get_planner
from skyloc.scenario import Area, Drone, Radio, Scenario

SC = Scenario(Area(220.0, 180.0), Radio(100.0, 0.1), Drone(15.0))
LEGACY = {"d_min", "path_length_m", "scans", "n_waypoints", "mean_worst_error", "ci95", "localized_fraction",
          "measurements_per_node", "trilaterations_per_node", "all_within_precision"}


@pytest.fixture(scope="module")
def summary():
    return compare_planners(["omni", "dir", "scan", "lmat", "rf", "random-waypoint"], SC,
                            {"precision": 0.6, "i_w": 5.0, "rf": {"min_chord": 40.0, "max_legs": 3000}},
                            n_nodes=12, missions=3, seed=4)


def test_keys_and_legacy_keys(summary):
    assert summary["planners"] == ["omni", "dir", "scan", "lmat", "rf", "random-waypoint"]
    for name in summary["planners"]:
        assert set(PLANNER_KEYS) <= set(summary[name]), name
    for name in ("omni", "dir"):
        assert LEGACY <= set(summary[name])
        assert summary[name]["guarantee"] == 0.6 and summary[name]["all_within_precision"]
    assert summary["same_deployments"] is True and summary["seed"] == 4
    assert math.isclose(summary["dir_path_gain"],
                        1 - summary["dir"]["path_length_m"] / summary["omni"]["path_length_m"])
    assert math.isclose(summary["omni_path_excess"],
                        summary["omni"]["path_length_m"] / summary["dir"]["path_length_m"] - 1)
    assert summary["scan"]["guarantee"] is None and summary["scan"]["all_within_precision"] is None
    json.dumps(to_jsonable(summary))


def test_same_deployments_and_noise_as_a_campaign(summary):
    plan = get_planner("dir").make_plan(SC, precision=0.6, i_w=5.0)  # the registry's plan (scan direction auto)
    alone = summarize_missions(run_campaign(simulate_dir, plan, SC, 12, 3, seed=4), 0.6)
    assert summary["dir"]["mission_worst_errors"] == alone["mission_worst_errors"]
    assert summary["dir"]["measurements_per_node"] == alone["measurements_per_node"]


def test_range_based_baselines_range_every_i_w(summary):
    assert summary["scan"]["params"]["beacon_interval"] == 5.0
    assert "beacon_interval" not in summary["rf"]["params"]  # RF keeps its own b_i (1 m)


def test_random_paths_are_drawn_per_mission(summary):
    rw = summary["random-waypoint"]
    assert rw["path_lengths_m"] is not None and len(set(rw["path_lengths_m"])) == 3
    assert math.isclose(rw["path_length_m"], np.mean(rw["path_lengths_m"]))
    assert path_seed(4, 0) != path_seed(4, 1)


def test_rf_reports_its_flown_length(summary):
    rf = summary["rf"]
    assert rf["measurements"] == 0 and rf["gave_up"] == 0 and rf["localized_fraction"] == 1.0
    assert rf["beacons_sent"] > 0 and rf["chords_kept_per_node"] >= 2
    assert rf["path_length_m"] < 3000 * 100  # far below the envelope of 3000 legs
    assert math.isclose(rf["path_length_m"], np.mean(rf["path_lengths_m"]))


def test_sim_options_reach_the_planner():
    out = compare_planners(["scan"], SC, {"i_w": 5.0}, n_nodes=8, missions=1, seed=1,
                           sim_options={"scan": {"d_min": 30.0}})
    base = compare_planners(["scan"], SC, {"i_w": 5.0}, n_nodes=8, missions=1, seed=1)
    assert out["scan"]["d_min"] == 30.0 and out["scan"]["measurements"] == base["scan"]["measurements"]
    assert out["scan"]["mission_worst_errors"] != base["scan"]["mission_worst_errors"]


@pytest.mark.parametrize("names,params,sim,match", [
    (["omni", "nope"], None, None, "Unknown planner 'nope'"),
    (["verifier-bee"], None, None, "no mission simulator"),
    (["dir", "dir"], None, None, "named twice"),
    ([], None, None, "at least one planner"),
    (["scan"], {"dir": {"i_w": 3}}, None, "not compared"),
    (["scan"], {"scan": {"spacing": -1}}, None, "--spacing"),
    (["scan"], None, {"scan": {"bogus": 1}}, "no option 'bogus'"),
])
def test_errors(names, params, sim, match):
    with pytest.raises(ParameterError, match=match):
        compare_planners(names, SC, params, n_nodes=5, missions=1, sim_options=sim)


def test_plot(summary, tmp_path):
    path = save_comparison_plot(summary, tmp_path / "cmp.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["cmp.png"]  # no temporary file left


def test_planner_keys_are_those_of_simulate(summary):
    """compare adds each planner's own campaign keys, the very ones of `simulate NAME --json`."""
    assert math.isclose(summary["dir"]["theta_deg"], math.degrees(get_planner("dir").make_plan(
        SC, precision=0.6, i_w=5.0).guarantee["theta"]))
    assert {"gave_up", "localized_when_gave_up", "beacons_sent", "flown_length_m"} <= set(summary["rf"])
    assert summary["rf"]["localized_when_gave_up"] == []


def test_compare_warns_on_stderr_when_rf_gave_up(monkeypatch):
    from typer.testing import CliRunner

    import skyloc.mission.rf as rf
    from skyloc.cli.main import app

    real = rf.rf_campaign_summary
    monkeypatch.setattr(rf, "rf_campaign_summary",
                        lambda plan, results: {**real(plan, results), "gave_up": 1, "localized_when_gave_up": [7]})
    res = CliRunner().invoke(app, ["compare", "dir", "rf", "--area", "300x300", "--nodes", "12", "--missions", "2",
                                   "--json"])
    assert res.exit_code == 0
    assert json.loads(res.stdout)["rf"]["gave_up"] == 1
    assert "warning: rf gave up at its step limit in 1 of 2 missions (localized 7 of 12 nodes" in res.stderr
