"""``plan auto``: the closed-form flight time against the flight model, the search against a brute-force
grid and the thesis's configurations, the verification that refuses refuted plans, the CLI."""

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

import skyloc.workflows.auto as auto
from skyloc.exceptions import CheckFailedError, InfeasibleError, ParameterError
from skyloc.field.flight_time import flight_estimate
from skyloc.planning.plan import Plan
from skyloc.planning.registry import get_planner
from skyloc.scenario import Area, Drone, Radio, Scenario
from skyloc.workflows.auto import plan_auto, predict_flight

SMALL = "320x260"


class _VirtualClock:
    """``time`` for the search's budget: each reading advances a fixed tick, so the same designs are
    evaluated on any machine (the wall-clock budget is plan auto's one speed-dependent input: on a
    loaded machine the default 5 s evaluated 31 to 46 designs, and a test asked for more than 100)."""

    def __init__(self, tick: float):
        self.t, self.tick = 0.0, tick

    def perf_counter(self) -> float:
        self.t += self.tick
        return self.t


@pytest.fixture(scope="module", autouse=True)
def _budget_on_a_virtual_clock():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(auto, "time", _VirtualClock(0.025))  # the default 5 s: 200 readings, about 125 designs
        yield
HOVER = replace(Drone(), antenna_switch_s=0.5)  # DIR turning one antenna: 6 x 0.5 s of hover per waypoint


@pytest.mark.parametrize("alg", ["omni", "dir"])
@pytest.mark.parametrize("area, h, iw, eps", [((500, 500), 15, 2, 0.3), ((733, 421), 27.3, 7.7, 0.9),
                                              ((320, 260), 15, 13, 0.6), ((260, 640), 22, 3.3, 0.6)])
@pytest.mark.parametrize("drone", [Drone(), HOVER])
def test_predicted_flight_equals_the_flight_model_of_the_built_plan(alg, area, h, iw, eps, drone):
    dr = replace(drone, h=h)
    sc = Scenario(Area(*area), Radio(150, 0.1), dr)
    e = get_planner(alg)
    d = e.make_design(sc, precision=eps, i_w=iw)
    assert d.feasible
    t, length = predict_flight(alg, d.details, h, dr)
    plan = e.make_plan(sc, precision=eps, i_w=iw)
    est = flight_estimate(plan, dr)
    assert t == pytest.approx(est.flight_time_s, rel=1e-12) and length == pytest.approx(plan.length, rel=1e-12)


def _true_time(alg, h, iw, eps=0.3, area=SMALL, drone=Drone()):
    sc = Scenario(Area.parse(area), Radio(150, 0.1), replace(drone, h=h))
    try:
        plan = get_planner(alg).make_plan(sc, precision=eps, i_w=iw)
    except InfeasibleError:
        return math.inf
    est = flight_estimate(plan, sc.drone)
    return est.flight_time_s if est.battery_ok else math.inf


@pytest.fixture(scope="module")
def small():
    return plan_auto(SMALL, 0.3, altitude=(15, 30), verify=2, verify_nodes=60)


def test_winner_beats_the_thesis_configurations_and_a_brute_force_grid(small):
    w = small.winner
    assert small.verified and small.check.ok and len(small.sorties) == 1
    # the thesis's configurations (Tables 4.1/7.2, I_w in {2, 5, 10}, h in {15, 30}), flown for real
    thesis = min(_true_time(a, h, iw) for a in ("omni", "dir") for h in (15, 30) for iw in (2, 5, 10))
    assert small.estimate.flight_time_s <= thesis + 1e-9
    # an independent brute force over a denser grid (real plans, real flight model)
    brute = min(_true_time(a, h, iw) for a in ("omni", "dir") for h in (15, 20, 25, 30)
                for iw in np.geomspace(1.0, 30.0, 40))
    assert small.estimate.flight_time_s <= brute * 1.002
    assert small.estimate.flight_time_s == pytest.approx(w.flight_time_s)
    assert w.algorithm in ("omni", "dir") and 15 <= w.h <= 30 and w.i_w >= 1.0
    assert w.i_w == round(w.i_w, 2) and w.h == round(w.h, 1)  # typable values


def test_runners_up_say_why_they_lost(small):
    ru = small.runners_up
    assert {c.status for c in ru} <= {"longer", "battery", "infeasible", "refuted"}
    thesis = [c for c in ru if c.origin == "thesis table"]
    assert len(thesis) >= 10  # 2 algorithms x 3 I_w x 2 altitudes, minus the winner
    for c in ru:
        assert c.why
        if c.status == "longer":
            assert c.flight_time_s >= small.estimate.flight_time_s - 1e-6
        if c.status == "infeasible":
            assert c.constraint and not c.feasible
    assert any(c.status == "infeasible" for c in ru)


def test_the_antennas_and_the_hover_decide_the_algorithm():
    r = plan_auto(SMALL, 0.6, altitude=(15, 20), iw_min=3.0, verify=1, verify_nodes=40)
    assert r.winner.algorithm == "dir" and r.verified  # an antenna array (the default drone): DIR's shorter path
    r = plan_auto(SMALL, 0.6, altitude=(15, 20), drone=HOVER, iw_min=3.0, verify=1, verify_nodes=40)
    assert r.winner.algorithm == "omni"  # 3 s of hover at every DIR waypoint
    assert any(c.algorithm == "dir" and c.status in ("longer", "battery") for c in r.runners_up)
    r = plan_auto(SMALL, 0.6, altitude=(15, 20), antennas="omni", iw_min=3.0, verify=1, verify_nodes=40)
    assert r.winner.algorithm == "omni"
    assert all(c.algorithm == "omni" for c in r.runners_up)


def test_gps_errors_enter_the_guarantee():
    r = plan_auto(SMALL, 1.5, gamma_d=0.5, gamma_h=0.2, altitude=(15, 30), verify=2, verify_nodes=60)
    g = r.plan.guarantee
    assert r.plan.params["gamma_d"] == 0.5 and r.plan.params["gamma_h"] == 0.2
    assert r.verification["worst_error"] <= 1.5 and r.verified
    # the design is the gamma one: its d_min gives exactly the precision with E_d of Eq. (3.7)
    from skyloc.planning.dir import dir_precision
    from skyloc.planning.omni import omni_precision

    f = omni_precision if r.winner.algorithm == "omni" else dir_precision
    assert f(g.d_min, r.winner.h, r.winner.i_w, 0.1, 0.5, 0.2) == pytest.approx(1.5, rel=1e-9)


def test_impossible_request_names_theorem_1_and_the_numbers():
    with pytest.raises(InfeasibleError) as exc:
        plan_auto("500x500", 0.3, gamma_d=0.5, gamma_h=0.2)
    e = exc.value
    assert e.constraint == "Theorem 1"
    assert "2*(eps_s + gamma_d) = 1.2 m" in str(e) and "--gamma-d below 0.05 m" in str(e)
    assert e.suggestions["precision"] == pytest.approx(1.21) and e.suggestions["gamma_d"] < 0.05


def test_a_window_where_nothing_fits_says_why():
    with pytest.raises(InfeasibleError) as exc:
        plan_auto(SMALL, 0.3, r=40.0, altitude=(30, 35))
    assert "No configuration" in str(exc.value) and exc.value.constraint == "window"


def test_a_refuted_finalist_is_never_returned(monkeypatch):
    real = auto._verify
    refuted = []

    def fake(entry, plan, scenario, sp, missions, nodes, seed):
        out = real(entry, plan, scenario, sp, missions, nodes, seed)
        if not refuted:  # the first (best) finalist: pretend a mission broke the promise
            refuted.append((plan.algorithm, plan.params["i_w"], plan.altitude))
            return {**out, "verified": False, "summary": "worst error 9 m vs eps_L = 0.3 m"}
        return out

    monkeypatch.setattr(auto, "_verify", fake)
    r = plan_auto(SMALL, 0.3, altitude=(15, 30), iw_min=3.0, verify=1, verify_nodes=20)
    assert (r.winner.algorithm, r.winner.i_w, r.winner.h) != refuted[0]
    assert any(c.status == "refuted" and "Monte Carlo" in c.why for c in r.runners_up)
    monkeypatch.setattr(auto, "_verify", lambda *a, **k: {**real(*a, **k), "verified": False, "summary": "x"})
    with pytest.raises(CheckFailedError, match="refuted"):
        plan_auto(SMALL, 0.3, altitude=(15, 30), iw_min=3.0, verify=1, verify_nodes=20)


def test_no_single_sortie_uses_the_split_and_verifies_every_sortie():
    # 1500 m: the 2.2 km DIR plan needs sorties (the usable endurance, 1440 s, is not the limit here)
    r = plan_auto(SMALL, 0.6, altitude=(15, 15), battery_m=1500, verify=1, verify_nodes=60)
    assert len(r.sorties) > 1 and r.verified
    assert all(s.length_m <= 1500 + 1e-6 and s.estimate.battery_ok for s in r.sorties)
    assert r.winner.mission_time_s == pytest.approx(r.sorties.total_time_s)
    assert r.sorties.check.ok and r.verification["sorties"] == len(r.sorties)


def test_search_is_cheap_and_plans_only_finalists(monkeypatch):
    built = []
    entry = get_planner("omni")
    real = type(entry).make_plan

    def spy(self, *a, **k):
        built.append(self.name)
        return real(self, *a, **k)

    monkeypatch.setattr(type(entry), "make_plan", spy)
    r = plan_auto(SMALL, 0.3, altitude=(15, 30), verify=1, verify_nodes=20)
    assert r.search["evaluations"] > 100 and len(built) <= 6


runner = CliRunner()


def _app():
    import typer

    from skyloc.cli import auto as cli_auto

    app = typer.Typer()
    plan = typer.Typer()
    app.add_typer(plan, name="plan")
    cli_auto.register(app, {"plan": plan})
    return app


def test_cli_json_keys_and_out_file(tmp_path):
    out = tmp_path / "plan.json"
    res = runner.invoke(_app(), ["plan", "auto", "--area", SMALL, "--precision", "0.3", "--verify", "1",
                                 "--verify-nodes", "30", "--iw-min", "3", "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    for k in ("algorithm", "altitude", "iw", "d_min", "path_length_m", "flight_time_s", "guarantee", "verified"):
        assert k in d, k
    assert d["verified"] is True and d["guarantee"]["precision"] == 0.3
    saved = json.loads(out.read_text())
    plan = Plan.load(out)
    assert plan.algorithm == d["algorithm"] and plan.guarantee.d_min == pytest.approx(d["d_min"])
    assert saved["check"]["ok"] and saved["auto"]["verified"] and saved["n_waypoints"] == plan.n_waypoints
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically


def test_cli_human_output_and_drone_options():
    res = runner.invoke(_app(), ["plan", "auto", "--area", SMALL, "--precision", "0.6", "--verify", "1",
                                 "--verify-nodes", "20", "--antenna-switch-s", "0.5", "--altitude-max", "20",
                                 "--iw-min", "3"])
    assert res.exit_code == 0, res.output
    assert "OMNI" in res.stdout and "runners-up" in res.stdout and "Monte Carlo" in res.stdout


@pytest.mark.parametrize("args, text", [
    (["--gamma-d", "0.5", "--gamma-h", "0.2"], "2*(eps_s + gamma_d) = 1.2 m"),
    (["--antennas", "laser"], "--antennas must be one of"),
    (["--verify", "0"], "--verify must be"),
    (["--reserve", "1.5"], "--reserve must be"),
    (["--altitude-min", "40", "--altitude-max", "20"], "--altitude-min/--altitude-max"),
])
def test_cli_user_mistakes_are_one_line_exit_2(args, text, capsys):
    from skyloc.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["plan", "auto", "--area", SMALL, *args])
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and err.strip().splitlines()[-1] == errors[0]  # progress lines, then one error
    assert text in errors[0] and "Traceback" not in err


def test_cli_entry_point_exit_2():
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "plan", "auto", "--precision", "0.3",
                        "--gamma-d", "0.5", "--gamma-h", "0.2"], capture_output=True, text=True)
    assert p.returncode == 2 and "Theorem 1" in p.stderr and "Traceback" not in p.stderr


def test_a_field_polygon_is_planned_and_verified_inside_it():
    from pathlib import Path

    import shapely

    from skyloc.field.areas import load_field
    from skyloc.planning.auto import _deployment

    fld = load_field(Path(__file__).parent.parent / "examples" / "field.geojson")
    r = plan_auto(precision=0.6, field=fld, antennas="omni", iw_min=4.0, iw_max=8.0, altitude=(15, 20),
                  verify=1, verify_nodes=40)
    assert r.verified and r.plan.guarantee.covers == "polygon" and r.check.ok
    nodes = _deployment(r.plan, None, 200, 0, 0)
    assert shapely.contains_xy(fld.polygon, nodes[:, 0], nodes[:, 1]).all()  # nodes of the field only


def test_a_bad_home_is_refused_before_the_search():
    said = []
    with pytest.raises(ParameterError, match="--home"):
        plan_auto(home="nowhere", progress=said.append)
    assert said == []
