"""CLI of DIR: plan dir, simulate dir, compare omni dir (JSON keys, errors as exit code 2)."""

import json
import math

import pytest
from typer.testing import CliRunner

from skyloc.cli.main import app, main
from skyloc.planning.plan import Plan

runner = CliRunner()
PLAN_KEYS = {"d_min", "d_max", "inter_scan", "scans", "waypoints", "path_length_m", "theta_deg"}
SIM_KEYS = {"mission_worst_errors", "mean_worst_error", "ci95", "localized_fraction", "precision"}


def _json(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_plan_dir_json(tmp_path):
    out = _json(["plan", "dir", "--precision", "0.3", "--iw", "10", "--json", "--out", str(tmp_path / "p.json")])
    assert PLAN_KEYS <= set(out)
    assert f"{out['d_min']:.2f}" == "33.25" and out["scans"] == 13
    assert math.isclose(out["theta_deg"], math.degrees(math.atan(5 / out["d_min"])))
    plan = Plan.load(tmp_path / "p.json")
    assert plan.algorithm == "dir" and math.isclose(plan.length, out["path_length_m"])


def test_plan_dir_table_and_plot(tmp_path):
    res = runner.invoke(app, ["plan", "dir", "--plot", str(tmp_path / "p.png")])
    assert res.exit_code == 0 and "d_min" in res.stdout
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_simulate_dir_json():
    out = _json(["simulate", "dir", "--area", "500x500", "--precision", "0.6", "--iw", "5", "--nodes", "40",
                 "--missions", "2", "--seed", "3", "--json"])
    assert SIM_KEYS | {"plan", "theta_deg", "nodes_per_mission", "not_localized"} <= set(out)
    assert PLAN_KEYS <= set(out["plan"])
    assert len(out["mission_worst_errors"]) == 2 and out["localized_fraction"] == 1.0
    assert out["all_within_precision"] and out["trilaterations_per_node"] == 1.0
    # Same seed, same numbers.
    again = _json(["simulate", "dir", "--area", "500x500", "--precision", "0.6", "--iw", "5", "--nodes", "40",
                   "--missions", "2", "--seed", "3", "--json"])
    assert again["mission_worst_errors"] == out["mission_worst_errors"]


def test_simulate_dir_nodes_file(tmp_path):
    f = tmp_path / "n.csv"
    f.write_text("x,y\n100,100\n250,250\n499,1\n")
    out = _json(["simulate", "dir", "--nodes-file", str(f), "--missions", "2", "--json"])
    assert out["nodes_per_mission"] == 3 and out["localized_fraction"] == 1.0


def test_infeasible_is_exit_code_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "dir", "--iw", "40"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "(d_max - d_min - 2 I_w)/2" in err and "Traceback" not in err


def test_compare_omni_dir_json():
    pytest.importorskip("skyloc.mission.omni")
    out = _json(["compare", "omni", "dir", "--nodes", "30", "--missions", "2", "--json"])
    for name in ("omni", "dir"):
        assert SIM_KEYS | {"path_length_m", "measurements_per_node", "trilaterations_per_node"} <= set(out[name])
        assert out[name]["localized_fraction"] == 1.0
    assert out["dir"]["trilaterations_per_node"] == 1.0
    assert out["omni"]["path_length_m"] > out["dir"]["path_length_m"]
    assert 0 < out["dir_path_gain"] < 1 and out["omni"]["trilaterations_per_node"] >= 1.0
    res = runner.invoke(app, ["compare", "omni", "dir", "--nodes", "20", "--missions", "1"])
    assert res.exit_code == 0 and "shorter" in res.stdout


def test_compare_rejects_other_planners():
    res = runner.invoke(app, ["compare", "omni", "bees"])
    assert res.exit_code != 0
