"""RF, the range-free chord method on a drone (Sec. 7.5): the vectorized simulator against the literal
state machine, chord semantics on hand-made paths, the bisector geometry, giving up."""

import json
import math

import numpy as np
import pytest

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.mission.rf import (
    BeaconTrack,
    bisector_intersection,
    flown_plan,
    line_angle,
    run_rf,
    simulate_rf,
    simulate_rf_reference,
)
from skyloc.model.ranging import measure_keyed
from skyloc.planning.baselines import plan_rf, sample_polyline
from skyloc.planning.plan import Plan
from skyloc.reasons import Reason
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

COMPARED = ("chords", "chords_kept", "beacons_heard", "localized_at_beacon", "chord_pairs", "beacons_sent",
            "gave_up", "localized_count", "flown_length_m", "path_length_m")


def _same(a, b):
    for k in COMPARED:
        assert np.array_equal(np.asarray(a.extra[k]), np.asarray(b.extra[k])), k
    assert np.array_equal(a.reason, b.reason)
    assert np.array_equal(a.estimates, b.estimates, equal_nan=True)
    assert np.array_equal(a.extra["chord_angle"], b.extra["chord_angle"], equal_nan=True)


@pytest.mark.parametrize("case", range(4))
def test_fast_equals_literal_reference(case):
    gamma = (0.0, 0.0) if case < 2 else (0.7, 0.4)
    sc = Scenario(Area(180.0, 140.0), Radio(55.0 + 5 * case, 0.1), Drone(12.0, gamma_d=gamma[0], gamma_h=gamma[1]))
    nodes = deploy_uniform(sc.area, 12, seed=case)
    plan = plan_rf(sc, beacon_interval=2.0 + 0.5 * case, max_legs=45, min_chord=[None, 20.0, 0.0, 35.0][case],
                   seed=10 + case)
    ref = simulate_rf_reference(plan, nodes, sc, seed=99)
    assert ref.localized.any() and ref.extra["chords"].sum() > 0
    for chunk in (5, 97, 4096):  # runs and chords cross block boundaries
        _same(simulate_rf(plan, nodes, sc, seed=99, chunk_beacons=chunk), ref)


def test_exact_hearing_shortcut_is_measure_keyed():
    from skyloc.mission.rf import _hears

    sc = Scenario(Area(100, 100), Radio(40.0, 0.1), Drone(15.0))
    rng = np.random.default_rng(1)
    w, q = rng.random((2, 20000, 2)) * 100
    idx = np.arange(20000)
    # include points exactly on the hearing circle
    q[:50] = w[:50] + np.column_stack([np.full(50, math.sqrt(40.0 ** 2 - 15.0 ** 2)), np.zeros(50)])
    want = measure_keyed(w, q, idx, idx, sc.drone, sc.radio, 7).in_range
    assert np.array_equal(_hears(w, q, idx, idx, sc, 7), want)


def test_lazy_beacons_equal_the_sampled_path():
    sc = Scenario(Area(200, 200), Radio(60.0, 0.1), Drone(10.0))
    plan = plan_rf(sc, beacon_interval=1.5, max_legs=30, seed=2)
    track = BeaconTrack(plan)
    pts, arc = sample_polyline(plan.polyline[:-1], 1.5)
    assert track.count == len(pts) == plan.params["beacons"]
    assert np.allclose(track.at(np.arange(track.count)), pts, atol=1e-9)
    assert np.allclose(track.arclength(np.arange(track.count)), arc)
    assert plan.n_waypoints == 31 and not plan.guarantee  # the random waypoints; no promise


@pytest.mark.parametrize("seed", range(5))
def test_bisectors_of_two_chords_meet_at_the_centre(seed):
    rng = np.random.default_rng(seed)
    c, rad = rng.random(2) * 100, 5 + rng.random() * 50
    t = rng.random(4) * 2 * np.pi
    p = c + rad * np.column_stack([np.cos(t), np.sin(t)])
    assert np.allclose(bisector_intersection(p[0], p[1], p[2], p[3]), c, atol=1e-7)
    u = np.array([[1.0, 0.0]])
    assert math.isclose(float(line_angle(u, np.array([[math.cos(2.0), math.sin(2.0)]]))[0]), math.pi - 2.0)


# --- hand-made paths around one node ---------------------------------------------------------

RHO = 10.0  # h = 0: the hearing circle has radius r


def _path_plan(vertices, b=0.01):
    sc = Scenario(Area(100, 100), Radio(RHO, 0.1), Drone(0.0))
    wps = sample_polyline(np.asarray(vertices, float), b)[0]
    poly = np.concatenate([vertices, vertices[:1]])
    plan = Plan("test", wps, np.full(len(wps), -1), np.full(len(wps), -1), poly, 0.0,
                params={"beacon_interval": b, "area": [100, 100]})
    return sc, plan


def _run(vertices, nodes=((50.0, 50.0),), **kw):
    sc, plan = _path_plan(np.asarray(vertices, float), kw.pop("b", 0.01))
    return plan, simulate_rf(plan, np.asarray(nodes, float), sc, 0, **kw)


#: chord 1 along y = 56 (16 m), around the circle, chord 2 through (50, 53) at 60 degrees (19.77 m)
TWO_CHORDS = [(30, 56), (70, 56), (70, 30), (50 - 20 * math.cos(math.pi / 3), 53 - 20 * math.sin(math.pi / 3)),
              (50 + 20 * math.cos(math.pi / 3), 53 + 20 * math.sin(math.pi / 3))]


def test_two_crossing_chords_localize_the_node():
    v = TWO_CHORDS
    plan, res = _run(v, min_chord=5.0)
    assert res.localized.all() and res.errors[0] < 0.05  # 1 cm beacons
    assert math.isclose(res.extra["chord_angle"][0], math.pi / 3, abs_tol=2e-3)
    assert res.extra["chords_kept"][0] == 2 and not res.extra["gave_up"]
    # the drone stops one beacon after the second chord (first unheard beacon)
    k = int(res.extra["localized_at_beacon"][0])
    assert res.extra["beacons_sent"] == k + 1
    assert math.isclose(res.extra["flown_length_m"], k * 0.01)
    assert math.hypot(*(plan.waypoints[k] - (50, 50))) > RHO and math.hypot(*(plan.waypoints[k - 1] - (50, 50))) <= RHO
    fp = flown_plan(plan, res)
    assert math.isclose(fp.length, res.extra["path_length_m"], rel_tol=1e-9)


def test_chord_shorter_than_min_chord_is_not_used():
    v = TWO_CHORDS
    _, res = _run(v, min_chord=17.0)  # chord 1 is 16 m long
    assert not res.localized.any() and res.extra["gave_up"]
    assert res.extra["chords"][0] == 2 and res.extra["chords_kept"][0] == 1
    assert res.reason[0] == Reason.TOO_FEW and res.extra["localized_count"] == 0
    with pytest.raises(InfeasibleError, match="localized 0 of 1 nodes"):
        _run(v, min_chord=17.0, on_give_up="raise")


def test_parallel_chords_do_not_localize():
    v = [(30, 56), (70, 56), (70, 45), (30, 45)]  # two horizontal chords (0 degrees apart)
    _, res = _run(v, min_chord=1.0)
    assert res.extra["chords_kept"][0] == 2 and not res.localized.any()


def test_run_from_the_first_beacon_is_not_a_chord():
    # take off inside the circle: the first run is not a chord; then one crossing: still one chord
    v = [(50, 50), (50, 75), (40, 75), (40, 25)]
    _, res = _run(v, min_chord=0.0)
    assert res.extra["chords"][0] == 1


def test_node_out_of_range_and_no_nodes():
    v = [(0, 0), (20, 0), (20, 5)]
    _, res = _run(v, nodes=[(90.0, 90.0)])
    assert res.reason[0] == Reason.OUT_OF_RANGE and res.extra["beacons_heard"][0] == 0
    _, res = _run(v, nodes=np.zeros((0, 2)))
    assert res.localized.shape == (0,)


def test_bad_settings():
    sc, plan = _path_plan(np.array([(0, 0), (20, 0), (20, 5)], float))
    with pytest.raises(ParameterError, match="--min-chord"):
        simulate_rf(plan, [(1.0, 1.0)], sc, 0, min_chord=2 * RHO)
    with pytest.raises(ParameterError, match="--min-angle"):
        simulate_rf(plan, [(1.0, 1.0)], sc, 0, min_angle=0.0)


def test_rf_mission_localizes_everyone_and_reports_length():
    sc = Scenario(Area(200.0, 200.0), Radio(60.0, 0.1), Drone(15.0))
    nodes = deploy_uniform(sc.area, 20, seed=1)
    plan, res = run_rf(sc, nodes, seed=3, beacon_interval=1.0, max_legs=2000, min_chord=40.0)
    assert res.localized.all() and not res.extra["gave_up"]
    assert res.extra["path_length_m"] < plan.length
    assert math.isclose(flown_plan(plan, res).length, res.extra["path_length_m"], rel_tol=1e-9)
    # the stop is at the last localization, and every node localized after hearing two chords
    assert res.extra["beacons_sent"] == res.extra["localized_at_beacon"].max() + 1
    assert (res.extra["chords_kept"] >= 2).all()
    assert (res.extra["chord_angle"] >= math.radians(15) - 1e-12).all()
    assert np.nanmax(res.errors) < 10.0


def test_simulate_rf_that_gives_up_writes_its_outputs_then_exits_2_with_the_count(tmp_path):
    """The issue: a random path that cannot localize every node within its step limit is one line and
    exit 2, and says how many nodes it localized; the campaign's outputs are written first."""
    import subprocess
    import sys

    out = tmp_path / "rf.json"
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "simulate", "rf", "--max-legs", "3", "--nodes", "40",
                        "--missions", "2", "--json", "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 2
    err = [line for line in p.stderr.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "RF gave up in 2 of 2 missions" in err[0] and "of 40 nodes" in err[0]
    assert "--max-legs" in err[0] and "Traceback" not in p.stderr
    d = json.loads(p.stdout)
    assert d["gave_up"] == 2 and len(d["localized_when_gave_up"]) == 2
    assert f"localized {d['localized_when_gave_up'][0]}, {d['localized_when_gave_up'][1]} of 40" in err[0]
    assert json.loads(out.read_text())["gave_up"] == 2
    table = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "simulate", "rf", "--max-legs", "3", "--nodes",
                            "40", "--missions", "2"], capture_output=True, text=True)
    assert table.returncode == 2 and "missions that gave up (step limit)" in table.stdout
    assert [line for line in table.stderr.splitlines() if line.startswith("error:")] == err
    ok = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "simulate", "rf", "--area", "300x300", "--nodes",
                         "20", "--missions", "2", "--json"], capture_output=True, text=True)
    assert ok.returncode == 0 and json.loads(ok.stdout)["gave_up"] == 0


def test_rf_campaign_summary_counts_the_missions_that_gave_up():
    from skyloc.mission.rf import rf_campaign_summary, rf_give_up

    sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.1), Drone(15.0))
    nodes = deploy_uniform(sc.area, 30, 2)
    short = plan_rf(sc, beacon_interval=2.0, max_legs=2, seed=1)
    long_ = plan_rf(sc, beacon_interval=2.0, max_legs=5000, seed=1)
    res = [simulate_rf(short, nodes, sc, 0), simulate_rf(long_, nodes, sc, 0)]
    s = rf_campaign_summary(short, res)
    assert s["gave_up"] == 1 and s["localized_when_gave_up"] == [res[0].extra["localized_count"]]
    assert s["localized_when_gave_up"][0] < 30
    assert "gave up in 1 of 2 missions" in rf_give_up(short, res) and rf_give_up(long_, res[1:]) is None
