import numpy as np

from skyloc.mission.flight import pairs_in_range, pairs_in_range_reference, reach
from skyloc.scenario import Area, Drone, Radio, Scenario


def test_pairs_match_bruteforce_in_flight_order():
    rng = np.random.default_rng(1)
    W, P = rng.random((700, 2)) * 500, rng.random((300, 2)) * 500
    got = [np.concatenate(x) for x in zip(*pairs_in_range(W, P, 150.0, chunk_waypoints=64))]
    ref = pairs_in_range_reference(W, P, 150.0)
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    assert np.all(np.diff(got[0]) >= 0)


def test_reach_covers_position_errors():
    s = Scenario(Area(100, 100), Radio(r=150), Drone(h=15, gamma_d=1, gamma_h=0.5))
    assert reach(s) >= s.d_max + 1


def _scan_pair_set(plan, nodes, r):
    from skyloc.mission.flight import ScanLayout, scan_pairs

    until = np.full(len(nodes), np.iinfo(np.int64).max)
    wi, ni = [np.concatenate(x) for x in zip(*scan_pairs(ScanLayout.of(plan), nodes, r, until, chunk_pairs=500))]
    d = np.hypot(*(plan.waypoints[wi] - nodes[ni]).T)
    keep = d <= r  # scan_pairs may add pairs within 1e-9 m beyond the reach
    return set(zip(wi[keep].tolist(), ni[keep].tolist())), wi, ni


def test_scan_pairs_equal_bruteforce_on_omni_and_dir_plans():
    from skyloc.planning.dir import plan_dir
    from skyloc.planning.omni import plan_omni
    from skyloc.scenario import deploy_uniform

    sc = Scenario(Area(300, 200), Radio(r=100), Drone(h=15))
    nodes = deploy_uniform(sc.area, 150, seed=2)
    for plan in (plan_omni(sc, 0.6, 5), plan_dir(sc, 0.6, 5)):
        got, wi, ni = _scan_pair_set(plan, nodes, 90.0)
        ref = pairs_in_range_reference(plan.waypoints, nodes, 90.0)
        assert got == set(zip(ref[0].tolist(), ref[1].tolist()))
        # per node, the pairs come in flight order
        for j in np.unique(ni)[:20]:
            assert np.all(np.diff(wi[ni == j]) > 0)


def test_scan_layout_refuses_other_plans():
    import pytest

    from skyloc.exceptions import ParameterError
    from skyloc.planning.plan import Plan

    plan = Plan("tour", np.random.default_rng(0).random((10, 2)), np.zeros(10, int), np.arange(10),
                np.zeros((2, 2)), 30.0)
    from skyloc.mission.flight import ScanLayout

    with pytest.raises(ParameterError, match="vertical scans"):
        ScanLayout.of(plan)
