"""Battery and fleet splits (planning/sorties.py): the cuts against brute force, the overlap the
guarantee needs, the simulation of every sortie and the merge, vehicle routing of waypoint plans."""

from dataclasses import replace

import numpy as np
import pytest

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.field.flight_time import flight_estimate
from skyloc.field.route import default_hover_s
from skyloc.planning import sorties as S
from skyloc.planning.registry import get_planner
from skyloc.planning.sorties import check_sorties, split_plan
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform
from skyloc.workflows.sorties import simulate_sorties, split_sorties

SC = Scenario(Area(600, 400), Radio(150, 0.1), Drone(15))
#: per-charge distances that need 3 to 5 sorties on these plans (8.7 km OMNI, 5.7 km DIR)
BATTERY = {"omni": 3500.0, "dir": 3000.0}


@pytest.fixture(scope="module")
def plans():
    return {a: get_planner(a).make_plan(SC, precision=0.6, i_w=5.0, scan_direction="y") for a in ("omni", "dir")}


def test_a_plan_that_fits_is_its_own_single_sortie(plans):
    sp = split_plan(plans["omni"], Drone(15))
    assert len(sp) == 1 and sp[0].plan is plans["omni"] and sp.method == "one sortie"
    assert sp.total_length_m == pytest.approx(plans["omni"].length)


@pytest.mark.parametrize("alg, overlap", [("omni", 1), ("dir", 2)])
def test_scan_split_fits_the_battery_and_keeps_every_node_in_one_sortie(plans, alg, overlap):
    plan, b = plans[alg], BATTERY[alg]
    sp = split_plan(plan, Drone(15), battery_m=b)
    assert len(sp) > 1 and sp.overlap == overlap and sp.check.ok
    home = plan.polyline[0]
    flown = np.zeros(plan.n_waypoints, int)
    for s in sp:
        assert s.length_m <= b + 1e-6 and s.flight_time_s <= 1440 + 1e-6 and s.estimate.battery_ok
        assert np.allclose(s.plan.polyline[0], home) and np.allclose(s.plan.polyline[-1], home)
        assert np.array_equal(s.plan.waypoints, plan.waypoints[s.waypoints])
        flown[s.waypoints] += 1
    assert (flown >= 1).all()
    # consecutive sorties share exactly ``overlap`` scans
    for a, b in zip(sp.sorties[:-1], sp.sorties[1:]):
        assert a.scans[1] - b.scans[0] + 1 == overlap


@pytest.mark.parametrize("alg", ["omni", "dir"])
def test_the_scan_rule_is_read_from_the_plan_and_old_files_fall_back_by_name(plans, alg):
    """A plan's ``scan_rule`` / ``scan_overlap`` decide the split, not its name; a plan without them
    (a file written before the planners recorded them) is split as before, by name."""
    plan, b = plans[alg], BATTERY[alg]
    ref = split_plan(plan, Drone(15), battery_m=b)
    keys = ("scan_rule", "scan_overlap", "antenna_switches", "ranging_hovers", "yaw")
    old = replace(plan, params={k: v for k, v in plan.params.items() if k not in keys})
    renamed = replace(plan, algorithm=f"my-{alg}")  # another name, the same rules (its checker is OMNI's/DIR's own)
    for other, check in ((old, True), (renamed, False)):
        sp = split_plan(other, Drone(15), battery_m=b, check=check)
        assert sp.overlap == ref.overlap and (sp.check.ok if check else sp.check is None)
        assert [s.scans for s in sp] == [s.scans for s in ref]
        assert [s.length_m for s in sp] == [s.length_m for s in ref]
    assert S.scan_rule(old) == S.scan_rule(plan) == (plan.params["scan_rule"], plan.params["scan_overlap"])
    assert S.scan_rule(replace(old, algorithm=f"my-{alg}")) == ("waypoints", 1)  # no rule, unknown name


@pytest.mark.parametrize("alg, too_few", [("omni", 0), ("dir", 1)])
def test_one_shared_scan_less_breaks_the_guarantee(plans, alg, too_few):
    """The overlaps are tight: with one shared scan fewer, some points of Q lose their ranging waypoints."""
    plan, b = plans[alg], BATTERY[alg]
    hover = default_hover_s(alg, Drone(15))
    table = S._scan_table(plan, Drone(15), hover, plan.polyline[0])
    cost = S._Cost(table)
    cuts = S._choose_cuts(cost, table.n, too_few, lambda s, e: cost.length(s, e) <= b, 1)
    res = S._scan_sorties(plan, table, cuts, Drone(15), b, hover, 1, too_few,
                          dict(drones=1, battery_m=b, time_limit_s=None, home=tuple(plan.polyline[0])))
    chk = check_sorties(res)
    assert not chk.ok and chk.details["points_uncovered"] > 0


@pytest.mark.parametrize("alg", ["omni", "dir"])
def test_fast_sortie_cost_bounds_the_flight_model(plans, alg):
    plan = plans[alg]
    sp = split_plan(plan, Drone(15), battery_m=BATTERY[alg])
    table = S._scan_table(plan, Drone(15), default_hover_s(alg, Drone(15)), plan.polyline[0])
    cost = S._Cost(table)
    for s in sp:
        real = flight_estimate(s.plan, Drone(15))
        assert cost.length(*s.scans) == pytest.approx(real.path_length_m, rel=1e-9)
        assert real.flight_time_s <= cost.time(*s.scans) + 1e-6  # an upper bound ...
        assert cost.time(*s.scans) <= real.flight_time_s * 1.01  # ... and a tight one


def _partitions(n, o):
    """Every chain of sorties (s, e) covering scans 0..n-1 sharing o scans (brute force)."""
    def rec(start, acc):
        for e in range(start, n):
            if e == n - 1:
                yield acc + [(start, e)]
            elif e - start + 1 >= o + 1 and (start > 0 or e >= o):
                yield from rec(e - o + 1, acc + [(start, e)])
    yield from rec(0, [])


@pytest.mark.parametrize("o", [1, 2])
def test_cut_dynamic_programs_equal_brute_force(o):
    rng = np.random.default_rng(o)
    n = 9
    t = rng.uniform(50, 150, n)

    class Cost:
        def time(self, s, e):
            return 30 + 40 * s + t[s:e + 1].sum() + 10 * (e - s)

        def length(self, s, e):
            return self.time(s, e)

    c = Cost()

    def ok(s, e):
        return c.time(s, e) <= 700

    feasible = [p for p in _partitions(n, o) if all(ok(*x) for x in p)]
    best_total = min(sum(c.time(*x) for x in p) for p in feasible)
    got = S._cuts_min_total(c, n, o, ok)
    assert sum(c.time(*x) for x in got) == pytest.approx(best_total)
    for m in (len(got), len(got) + 1):
        exact = [p for p in feasible if len(p) == m]
        r = S._cuts_min_max(c, n, o, ok, m)
        if not exact:
            assert r is None
            continue
        assert r[0] == pytest.approx(min(max(c.time(*x) for x in p) for p in exact))


def test_drones_fly_at_once_with_a_shorter_makespan(plans):
    one = split_plan(plans["omni"], Drone(15), battery_m=BATTERY["omni"])
    three = split_plan(plans["omni"], Drone(15), battery_m=BATTERY["omni"], drones=3)
    assert three.check.ok and set(s.drone for s in three) == {0, 1, 2}
    assert three.makespan_s < one.total_time_s
    assert three.makespan_s == pytest.approx(max(three.drone_times_s))
    assert sum(three.drone_times_s) == pytest.approx(three.total_time_s)
    # each drone flies its sorties left to right
    for d in range(3):
        mine = [s for s in three if s.drone == d]
        assert [s.order for s in mine] == list(range(len(mine)))


@pytest.mark.parametrize("alg", ["omni", "dir"])
def test_every_node_localized_with_its_guarantee_when_flown_as_sorties(plans, alg):
    plan = plans[alg]
    sp = split_plan(plan, Drone(15), battery_m=BATTERY[alg])
    nodes = deploy_uniform(SC.area, 150, 3)
    m = simulate_sorties(sp, nodes, SC, 11)
    assert m.all_localized and m.merged.worst_error <= 0.6 and m.worst_any <= 0.6
    which = m.merged.extra["sortie"]
    for i, r in enumerate(m.per_sortie):  # the kept estimate is the first sortie's that localized the node
        first = which == i
        assert np.allclose(m.merged.estimates[first], r.estimates[first])
    assert (m.merged.extra["times_localized"] >= 1).all()


@pytest.mark.parametrize("alg", ["omni", "dir"])
def test_rotated_plans_are_cut_and_checked_in_their_own_frame(alg):
    """A plan scanned along x (params["transform"]): the cuts, the check and the simulation hold."""
    plan = get_planner(alg).make_plan(SC, precision=0.6, i_w=5.0, scan_direction="x")
    assert plan.params.get("transform")
    sp = split_plan(plan, Drone(15), battery_m=4500)
    assert len(sp) > 1 and sp.check.ok
    m = simulate_sorties(sp, deploy_uniform(SC.area, 120, 5), SC, 3)
    assert m.all_localized and m.worst_any <= 0.6


def test_home_is_where_every_sortie_starts_and_ends(plans):
    sp = split_plan(plans["dir"], Drone(15), battery_m=BATTERY["dir"], home=(300.0, 200.0))
    assert sp.check.ok and sp.home == (300.0, 200.0)
    for s in sp:
        assert np.allclose(s.plan.polyline[[0, -1]], [[300, 200], [300, 200]])


def test_flight_model_limit_and_impossible_batteries(plans):
    short = replace(Drone(15), endurance_s=900.0)  # 720 s usable
    sp = split_plan(plans["omni"], short)
    assert len(sp) > 1 and all(s.flight_time_s <= 720 + 1e-6 for s in sp) and sp.battery_m is None
    # DIR hovering 3 s at each waypoint: the charge is spent on time, not on metres (usable 2880 s)
    turning = replace(Drone(15), antenna_switch_s=0.5, endurance_s=3600.0)
    hover = split_plan(plans["dir"], turning, battery_m=12000)
    assert all(s.flight_time_s <= 2880 + 1e-6 for s in hover) and len(hover) > 1  # the usable endurance
    assert len(split_plan(plans["dir"], Drone(15), battery_m=12000)) == 1  # 5.7 km flown through: one charge
    with pytest.raises(InfeasibleError, match="alone"):
        split_plan(plans["omni"], Drone(15), battery_m=500)
    with pytest.raises(ParameterError, match="--drones"):
        split_plan(plans["omni"], Drone(15), drones=0)
    with pytest.raises(ParameterError, match="--battery-m"):
        split_plan(plans["omni"], Drone(15), battery_m=-1)


def test_waypoint_plans_are_routed_with_a_distance_limit_per_vehicle():
    bee = get_planner("localizer-bee").make_plan(Scenario(Area(900, 700), Radio(150, 0.1), Drone(30)))
    limit = 0.45 * bee.length
    for drones in (1, 2):
        sp = split_sorties(bee, Drone(30), battery_m=limit, drones=drones, time_limit=1.0)
        assert len(sp) >= 3 and sp.check.ok and sp.method.startswith("vehicle routing")
        assert sp.check.samples == 41 * 41  # the pooled waypoints passed LocalizerBee's own checker
        seen = np.concatenate([s.waypoints for s in sp])
        assert np.array_equal(np.sort(seen), np.arange(bee.n_waypoints))  # every waypoint exactly once
        for s in sp:
            assert s.length_m <= limit + 1e-6
            assert np.allclose(s.plan.polyline[[0, -1]], [bee.polyline[0]] * 2)
        assert sp.total_length_m >= bee.length * 0.95  # routing cannot beat the tour by much


def test_sorties_export_one_file_each(plans, tmp_path):
    from skyloc.field.export import export_plans
    from skyloc.field.geodesy import LocalFrame

    sp = split_plan(plans["dir"], Drone(15), battery_m=BATTERY["dir"])
    frame = LocalFrame(43.07, 12.62)
    out = export_plans(sp.plans, frame, "qgc", tmp_path / "mission.plan")
    assert len(out) == len(sp) and all(r.roundtrip_max_m < 0.01 for r in out)
    assert sorted(p.name for p in tmp_path.glob("mission_*.plan")) == [f"mission_{i:d}.plan" if len(sp) < 10
                                                                       else f"mission_{i:02d}.plan"
                                                                       for i in range(1, len(sp) + 1)]


def test_leg_matrix_is_the_path_time_reference():
    """Issue 27: the vectorised, blocked leg matrix gives np.vectorize(path_time)'s values."""
    from skyloc.planning import sorties as S

    pts = np.random.default_rng(4).random((70, 2)) * 800.0
    pts[5] = pts[6]                                            # a zero-length leg
    old = S._LEG_BLOCK_ROWS
    try:
        S._LEG_BLOCK_ROWS = 16                                 # several blocks, a ragged last one
        dist, legs = S._leg_matrix(pts, 12.0, 2.5)
    finally:
        S._LEG_BLOCK_ROWS = old
    rd, rl = S._leg_matrix_reference(pts, 12.0, 2.5)
    np.testing.assert_array_equal(dist, rd)
    np.testing.assert_allclose(legs, rl, rtol=1e-13, atol=0)


@pytest.mark.parametrize("seed,hover,cap", [(0, 0.0, 1000), (1, 4.0, 1000), (2, 0.0, 5), (3, 2.0, 7)])
def test_tour_cuts_are_the_all_pieces_reference(seed, hover, cap):
    """Issue 27: the windowed dynamic program over the flight order equals the O(n^2) reference."""
    rng = np.random.default_rng(seed)
    W = rng.random((60, 2)) * 900.0
    home = np.array([450.0, 450.0])
    args = (W, home, 12.0, 2.5, hover, 95.0, 3500.0, 900.0 if hover else np.inf, cap)
    fast, ref = S._tour_cuts(*args), S._tour_cuts_reference(*args)
    assert fast == ref
    assert [i for i, _ in fast] == [0] + [j + 1 for _, j in fast[:-1]] and fast[-1][1] == 59
    assert all(j - i + 1 <= cap for i, j in fast)


def test_large_waypoint_plans_are_cut_along_their_flight_order(monkeypatch):
    bee = get_planner("localizer-bee").make_plan(Scenario(Area(900, 700), Radio(150, 0.1), Drone(30)))
    monkeypatch.setattr(S, "ROUTING_MAX_WAYPOINTS", 10)
    limit = 0.45 * bee.length
    for drones, cap in ((1, None), (2, 9)):
        sp = split_sorties(bee, Drone(30), battery_m=limit, drones=drones, max_waypoints=cap)
        assert sp.check.ok and sp.method.startswith("cut along the flight order")
        assert sp.check.samples == 41 * 41  # the pooled waypoints passed LocalizerBee's own checker
        seen = np.concatenate([s.waypoints for s in sp])
        assert np.array_equal(seen, np.arange(bee.n_waypoints))  # consecutive pieces of the flight order
        assert all(s.length_m <= limit + 1e-6 and (cap is None or len(s.waypoints) <= cap) for s in sp)
        assert {s.drone for s in sp} == set(range(drones))


def test_a_large_plan_that_fits_one_battery_still_gets_a_sortie_per_drone(monkeypatch):
    bee = get_planner("localizer-bee").make_plan(Scenario(Area(900, 700), Radio(150, 0.1), Drone(30)))
    monkeypatch.setattr(S, "ROUTING_MAX_WAYPOINTS", 10)
    sp = split_sorties(bee, Drone(30), battery_m=3 * bee.length, drones=3)
    assert sp.check.ok and len(sp) >= 3 and {s.drone for s in sp} == {0, 1, 2}
    assert np.array_equal(np.concatenate([s.waypoints for s in sp]), np.arange(bee.n_waypoints))
    single = split_sorties(bee, Drone(30), battery_m=3 * bee.length, drones=1)
    assert len(single) == 1 and sp.makespan_s < single.makespan_s
