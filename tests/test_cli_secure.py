"""CLI of ch. 5: secure plan (and plan ...), secure attack, secure tsp; bad input exits with 2."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from skyloc.cli.main import app, main
from skyloc.planning.plan import Plan

runner = CliRunner()


def _json(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_localizer_bee_fig5_5(tmp_path):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    d = _json(["secure", "plan", "localizer-bee", "--area", "500x500", "--range", "100", "--altitude", "30",
               "--json", "--out", str(out), "--plot", str(png)])
    for k in ("waypoints", "path_length_m", "solve_seconds", "tsp", "constraints_ok"):
        assert k in d
    assert round(d["t_x"], 2) == 83.33 and round(d["t_y"], 2) == 83.33
    assert d["constraints_ok"] and len(d["waypoints"]) == 52
    assert Plan.load(out).algorithm == "localizer-bee" and png.stat().st_size > 1000
    # the same command sits in the shared plan group
    d2 = _json(["plan", "localizer-bee", "--area", "500x500", "--range", "100", "--altitude", "30", "--json",
                "--tsp", "ortools"])
    assert d2["tsp"] == "ortools" and d2["constraints_ok"]


def test_verifier_bees_from_file(tmp_path):
    f = tmp_path / "prior.csv"
    rng = np.random.default_rng(0)
    np.savetxt(f, rng.random((12, 2)) * 400, delimiter=",", header="x,y", comments="")
    v = _json(["plan", "verifier-bee", "--nodes-file", str(f), "--prior-precision", "2", "--json"])
    p = _json(["secure", "plan", "precise-verifier-bee", "--nodes-file", str(f), "--prior-precision", "2",
               "--precision-factor", "5", "--json"])
    assert v["constraints_ok"] and p["constraints_ok"]
    assert v["nodes"] == p["nodes"] == 12 and v["r_tol"] == 2
    assert p["eps_L"] == pytest.approx(0.5) and p["d_min"] > 0
    assert v["path_length_m"] <= p["path_length_m"]


def test_attack_json(tmp_path):
    d = _json(["secure", "attack", "--planner", "localizer-bee", "--attacks", "700", "--seed", "0", "--json",
               "--honest-nodes", "500"])
    for k in ("attacks", "rejected", "accepted_displaced", "accepted_honest", "honest", "assumptions"):
        assert k in d
    assert d["attacks"] == 700 and d["accepted_displaced"] == 0 and "optimizing" in d["strategies"]
    a = d["assumptions"]
    assert a["threat_model"] == "field" and a["parameters"]["node_height_max"] == 2.0
    assert any("height" in x for x in a["adversary_can"]) and any("key" in x for x in a["adversary_cannot"])
    assert d["error_bound_m"] == 5.0 and 0 < d["honest"]["accepted_rate"] <= 1
    t = _json(["secure", "attack", "--planner", "localizer-bee", "--attacks", "70", "--threat-model", "thesis",
               "--z-max", "0.5", "--json", "--honest-nodes", "100"])
    assert t["assumptions"]["threat_model"] == "custom" and t["assumptions"]["parameters"]["node_height_max"] == 0.5
    out = tmp_path / "p.json"
    runner.invoke(app, ["secure", "plan", "precise-verifier-bee", "--nodes", "10", "--area", "400x400",
                        "--out", str(out)])
    d = _json(["secure", "attack", "--plan", str(out), "--attacks", "350", "--json", "--honest-nodes", "200"])
    assert d["planner"] == "precise-verifier-bee" and d["accepted_displaced"] == 0
    c = _json(["secure", "check", str(out), "--json"])
    assert c["constraints_ok"] and c["nodes"] == 10 and c["assumptions"]["threat_model"] == "field"


def test_tsp_benchmark_json():
    d = _json(["secure", "tsp", "--points", "9", "--method", "exact", "--method", "two-opt", "--json"])
    r = {x["method"]: x["length_m"] for x in d["results"]}
    assert r["two-opt"] == pytest.approx(r["exact"], rel=0.01)


@pytest.mark.parametrize("args,needle", [
    (["secure", "plan", "verifier-bee", "--prior-precision", "-1"], "--prior-precision"),
    (["secure", "plan", "localizer-bee", "--altitude", "200", "--range", "100"], "Altitude"),
    (["secure", "plan", "localizer-bee", "--tsp", "concorde"], "Unknown TSP method"),
    (["secure", "attack", "--planner", "nope"], "is not one of"),  # a choice (issue 28)
    (["secure", "attack", "--attacks", "0"], "attacks"),
    (["secure", "plan", "verifier-bee", "--nodes-file", "/nonexistent.csv"], "does not exist"),
    (["secure", "attack", "--planner", "localizer-bee", "--strategy", "liar", "--attacks", "5"], "does not apply"),
    (["secure", "attack", "--gamma-d", "-1", "--attacks", "5"], "--gamma-d"),
    (["secure", "attack", "--threat-model", "paranoid", "--attacks", "5"], "--threat-model"),
    (["secure", "attack", "--node-height-max", "40", "--attacks", "5"], "--node-height-max"),
    (["secure", "plan", "precise-verifier-bee", "--beta-min", "60", "--nodes", "3"], "beta_min"),
    (["secure", "plan", "localizer-bee", "--out", "/nonexistent/dir/p.json"], "does not exist"),
])
def test_bad_input_exit_code_2(args, needle, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err.replace("\n", " ")
    assert "Traceback" not in err


def test_prior_precision_5_is_checked_and_passes(tmp_path):
    """Issue 10: --prior-precision 5 returned constraints_ok: false with exit 0; now the start is
    robust and the plan passes its checker."""
    d = _json(["secure", "plan", "precise-verifier-bee", "--nodes", "25", "--area", "1000x1000",
               "--prior-precision", "5", "--json", "--honest-nodes", "0"])
    assert d["constraints_ok"] and d["constraint_failures"] == 0 and "assumptions" in d


def test_check_exits_2_on_a_failing_plan(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert runner.invoke(app, ["secure", "plan", "verifier-bee", "--nodes", "6", "--area", "400x400", "--out", str(out),
                               "--honest-nodes", "0"]).exit_code == 0
    bad = json.loads(out.read_text())
    bad["waypoints"] = [[x + 300.0, y] for x, y in bad["waypoints"]]      # tampered: triangles moved away
    out.write_text(json.dumps(bad))
    with pytest.raises(SystemExit) as exc:
        main(["secure", "check", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "fails its independent check" in err and "nodes 0" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as exc:
        main(["secure", "attack", "--plan", str(out), "--attacks", "10"])
    assert exc.value.code == 2


def test_help_states_the_threat_model():
    for cmd in (["secure", "attack"], ["secure", "plan", "precise-verifier-bee"], ["secure", "check"]):
        res = runner.invoke(app, cmd + ["--help"])
        text = " ".join(res.output.split())
        assert res.exit_code == 0 and "--node-height-max" in text and "--distance-reduction" in text
        assert "cannot shorten more" in text and "move during the flight" in text


def test_bee_waypoints_routed_into_sorties_that_fit_the_battery():
    """``--battery-m`` on a bee plan: every waypoint flown once, each sortie within the charge (issue 16)."""
    out = _json(["plan", "verifier-bee", "--nodes", "20", "--area", "1000x1000", "--battery-m", "4000",
                 "--honest-nodes", "0", "--json"])
    sorties = out["sorties"]["sorties"]
    assert len(sorties) > 1
    assert all(s["length_m"] <= 4000 + 1e-6 for s in sorties)
    assert sum(s["n_waypoints"] for s in sorties) == out["n_waypoints"]
    assert out["sorties"]["check"]["ok"] and out["sorties"]["total_length_m"] >= out["path_length_m"]


def test_verification_verdicts_state_what_verified_means():
    """Issue 24, sec. 4: a verification campaign prints ``verified_within_m`` and counts verification displacements."""
    d = _json(["secure", "attack", "--planner", "precise-verifier-bee", "--nodes", "6", "--area", "300x300",
               "--attacks", "40", "--honest-nodes", "20", "--strategy", "liar", "--json"])
    assert d["verified_within_m"] == d["eps_p"] + d["slack_m"] + d["error_bound_m"]
    assert d["honest"]["verified_within_m"] == d["verified_within_m"]
    assert d["verified_beyond_eps_p"] >= 0 and d["accepted_displaced"] == 0
    human = runner.invoke(app, ["secure", "attack", "--planner", "precise-verifier-bee", "--nodes", "6", "--area",
                                "300x300", "--attacks", "20", "--honest-nodes", "10", "--strategy", "liar"],
                          terminal_width=200)
    assert human.exit_code == 0 and "verified_within_m" in human.stdout
