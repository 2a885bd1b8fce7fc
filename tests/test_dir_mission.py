"""DIR missions (Algorithms 2-3): the vectorized simulator against the literal reference, and the guarantee."""

import math

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.mission.campaign import run_campaign
from skyloc.mission.dir import simulate_dir, simulate_dir_reference
from skyloc.model.antennas import orientation_types
from skyloc.model.geometry import beta_min
from skyloc.planning.dir import plan_dir, waypoint_path_distance
from skyloc.planning.plan import Plan
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_cells, deploy_uniform

SMALL = Scenario(Area(200, 140), Radio(60, 0.10), Drone(15))
DISCRETE = ["beacons_heard", "acks", "localized_at_waypoint", "register_filled", "orientations_used",
            "collinear_waypoints", "measurements_per_node"]


def _same(a, b):
    assert a.measurements == b.measurements
    assert np.array_equal(a.localized, b.localized) and np.array_equal(a.reason, b.reason)
    assert np.array_equal(a.waypoints_used, b.waypoints_used)
    assert np.array_equal(a.trilaterations, b.trilaterations)
    for k in DISCRETE:
        assert np.array_equal(a.extra[k], b.extra[k]), k
    assert np.allclose(a.extra["path_distance"], b.extra["path_distance"], equal_nan=True)
    # Same measurements; the two least-squares solvers (numpy LM, scipy) agree to 1e-7 m.
    assert np.allclose(a.estimates, b.estimates, atol=1e-7, equal_nan=True)


@pytest.mark.parametrize("seed, error, n, iw, e", [
    (1, "uniform", 60, 2, 0.3), (2, "gaussian", 60, 5, 0.6), (3, "uniform", 40, 10, 0.9),
])
def test_fast_equals_reference(seed, error, n, iw, e):
    sc = Scenario(SMALL.area, Radio(60, 0.10, error=error), SMALL.drone)
    plan = plan_dir(sc, e, iw)
    nodes = deploy_uniform(sc.area, n, seed)
    fast = simulate_dir(plan, nodes, sc, seed * 7919, chunk_pairs=17)
    ref = simulate_dir_reference(plan, nodes, sc, seed * 7919)
    _same(fast, ref)
    assert fast.localized.all()


def test_fast_equals_reference_with_nodes_outside_and_noisy_drone():
    # Rolling and altitude errors (outside DIR's assumptions) and nodes out of reach: still the same.
    sc = Scenario(SMALL.area, Radio(60, 0.3), Drone(15, gamma_d=0.5, gamma_h=0.3))
    plan = plan_dir(Scenario(SMALL.area, Radio(60, 0.3), Drone(15)), 1.0, 2)
    nodes = np.concatenate([deploy_uniform(sc.area, 30, 5), [[-500.0, -500.0], [100.0, 300.0]]])
    fast = simulate_dir(plan, nodes, sc, 99, chunk_pairs=50)
    ref = simulate_dir_reference(plan, nodes, sc, 99)
    _same(fast, ref)
    assert fast.reason[-2] == 4  # out of range of every waypoint
    assert not fast.localized[-2]


def test_chunking_does_not_matter():
    plan = plan_dir(SMALL, 0.3, 2)
    nodes = deploy_uniform(SMALL.area, 80, 4)
    a = simulate_dir(plan, nodes, SMALL, 5, chunk_pairs=1)
    b = simulate_dir(plan, nodes, SMALL, 5, chunk_pairs=10_000)
    _same(a, b)
    assert np.array_equal(a.estimates, b.estimates, equal_nan=True)


def test_protocol_invariants():
    plan = plan_dir(SMALL, 0.3, 2)
    nodes = deploy_uniform(SMALL.area, 150, 8)
    res = simulate_dir(plan, nodes, SMALL, 17)
    assert res.localized.all()
    assert np.all(res.trilaterations == 1)  # a single trilateration per node
    # The three measurements used are of the three different types (hor, up, dw), in that order.
    assert np.array_equal(orientation_types()[res.extra["orientations_used"]], np.tile([0, 1, 2], (150, 1)))
    # Each used waypoint measured the node at true ground distance in [d_min - eps, d_max].
    W = plan.waypoints[res.waypoints_used]
    dist = np.hypot(*(W - nodes[:, None, :]).transpose(2, 0, 1))
    d_min = plan.guarantee["d_min"]
    assert dist.min() >= d_min - 0.2 and dist.max() <= plan.guarantee["d_max"] + 1e-9
    # Theorem 7 on the waypoints actually used.
    assert beta_min(nodes, W).min() >= plan.guarantee["beta_min"] - 1e-9
    # Localized at the last of its three waypoints; path distance read off the plan.
    at = res.extra["localized_at_waypoint"]
    assert np.array_equal(at, res.waypoints_used.max(axis=1))
    assert np.allclose(res.extra["path_distance"], waypoint_path_distance(plan)[at])
    # At most one measurement per register slot, counted once; acks >= measurements, heard >= acks.
    per = res.extra["measurements_per_node"]
    assert res.measurements == per.sum() and np.all((per >= 3) & (per <= 6))
    assert np.all(res.extra["acks"] >= per) and np.all(res.extra["beacons_heard"] >= res.extra["acks"])


def test_guarantee_every_mission_within_precision():
    """Every simulated DIR mission has eps_L(M) <= eps_L; every node localized with one trilateration."""
    sc = Scenario(Area(500, 500), Radio(150, 0.10), Drone(15))
    for e, iw, n, seed in [(0.3, 2, 100, 1), (0.3, 10, 100, 2), (0.6, 5, 100, 3), (0.9, 10, 50, 4)]:
        plan = plan_dir(sc, e, iw)
        results = run_campaign(simulate_dir, plan, sc, n, 4, seed=seed)
        for r in results:
            assert r.localized.all() and np.all(r.trilaterations == 1)
            assert r.worst_error <= e
    sc60 = Scenario(Area(500, 500), Radio(150, 0.10), Drone(60))
    plan = plan_dir(sc60, 0.6, 2)
    for r in run_campaign(simulate_dir, plan, sc60, 100, 3, seed=5):
        assert r.localized.all() and r.worst_error <= 0.6


def test_stops_early_when_all_localized():
    sc = Scenario(Area(500, 500), Radio(150, 0.10), Drone(15))
    plan = plan_dir(sc, 0.3, 10)
    nodes = np.array([[50.0, 250.0], [60.0, 260.0]])
    res = simulate_dir(plan, nodes, sc, 1, chunk_pairs=20)
    assert res.localized.all()
    assert res.extra["chunks_flown"] * 20 < plan.n_waypoints / 2


def test_empty_and_wrong_plan():
    plan = plan_dir(SMALL, 0.3, 2)
    res = simulate_dir(plan, np.zeros((0, 2)), SMALL, 1)
    assert res.localized.size == 0 and res.measurements == 0
    other = Plan("omni", plan.waypoints, plan.scan, plan.number, plan.polyline, 15.0, plan.guarantee)
    with pytest.raises(ParameterError, match="needs a DIR plan"):
        simulate_dir(other, np.zeros((1, 2)), SMALL, 1)


def test_cells_deployment_500():
    sc = Scenario(Area(500, 500), Radio(150, 0.10), Drone(15))
    plan = plan_dir(sc, 0.3, 2)
    nodes = deploy_cells(sc.area, 500, 3)
    res = simulate_dir(plan, nodes, sc, 3)
    assert res.localized.all() and res.worst_error <= 0.3
    assert math.isclose(res.extra["d_min"], plan.guarantee["d_min"])


def test_used_triples_meet_theorem_7_on_the_thesis_setup():
    """Review: check the guarantee's geometry (not only the small realized errors) at r = 150."""
    sc = Scenario(Area(500, 500), Radio(150, 0.10), Drone(15))
    for iw in (2, 10):
        plan = plan_dir(sc, 0.3, iw)
        nodes = deploy_cells(sc.area, 300, 4)
        res = simulate_dir(plan, nodes, sc, 9)
        assert res.localized.all()
        W = plan.waypoints[res.waypoints_used]
        b = beta_min(nodes, W)
        assert np.all(b >= plan.guarantee["beta_min"] - 1e-9)
        d = np.hypot(*(W - nodes[:, None, :]).transpose(2, 0, 1))
        assert np.all(d >= plan.guarantee["d_min"] - 0.2)  # measured (noisy) ground distance >= d_min
        types = orientation_types()[np.asarray(res.extra["orientations_used"])]
        assert np.all(np.sort(types, axis=1) == [0, 1, 2])
