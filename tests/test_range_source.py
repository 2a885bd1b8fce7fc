"""The range-source seam: the protocols run unchanged on a replayed log of a simulated mission."""

import numpy as np
import pytest

from skyloc.exceptions import InputFileError
from skyloc.mission.dir import localize_dir, localize_dir_reference, simulate_dir
from skyloc.mission.least_squares import (
    localize_least_squares,
    simulate_least_squares,
    trilaterate_ragged,
)
from skyloc.mission.omni import localize_omni, simulate_omni
from skyloc.mission.source import ReplaySource, SimulatedSource
from skyloc.model.trilateration import OK, trilaterate_reference
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.planning.plan import Plan
from skyloc.reasons import Reason
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

SC = Scenario(Area(250, 200), Radio(150, 0.1), Drone(15, gamma_d=0.2, gamma_h=0.1))
PLANNERS = {"omni": (plan_omni, simulate_omni, localize_omni), "dir": (plan_dir, simulate_dir, localize_dir)}


@pytest.mark.parametrize("name", ["omni", "dir"])
def test_replayed_log_gives_identical_estimates(name):
    plan_fn, simulate, localize = PLANNERS[name]
    plan = plan_fn(Scenario(SC.area, SC.radio, Drone(15)), 0.6, 5)
    nodes = deploy_uniform(SC.area, 60, seed=4)
    src = SimulatedSource(plan, nodes, SC, key=123, record=True)
    sim = simulate(plan, nodes, SC, 123, source=src)
    record = src.record()
    assert record.wp.size == len(np.unique(record.wp * 60 + record.node))  # no duplicated pair
    replay = localize(plan, ReplaySource(plan, record, n_nodes=60))
    np.testing.assert_array_equal(replay.reason, sim.reason)
    np.testing.assert_array_equal(replay.estimates, sim.estimates)
    np.testing.assert_array_equal(replay.waypoints_used, sim.waypoints_used)
    assert replay.measurements == sim.measurements
    # the same log through its logged drone positions (what a real flight log holds)
    again = ReplaySource.from_positions(plan, plan.waypoints[record.wp], record.node, record.slant, record.altitude,
                                        record.orientation, n_nodes=60)
    np.testing.assert_array_equal(localize(plan, again).estimates, sim.estimates)


def test_dir_reference_runs_on_the_replay_too():
    plan = plan_dir(Scenario(SC.area, SC.radio, Drone(15)), 0.6, 5)
    nodes = deploy_uniform(SC.area, 20, seed=8)
    src = SimulatedSource(plan, nodes, SC, key=5, record=True)
    sim = simulate_dir(plan, nodes, SC, 5, source=src)
    ref = localize_dir_reference(plan, ReplaySource(plan, src.record(), n_nodes=20))
    np.testing.assert_array_equal(ref.reason, sim.reason)
    np.testing.assert_allclose(ref.estimates, sim.estimates, atol=1e-6)


def test_log_far_from_the_plan_is_refused():
    plan = plan_omni(Scenario(SC.area, SC.radio, Drone(15)), 0.6, 5)
    with pytest.raises(InputFileError, match="more than 0.5 m from every waypoint"):
        ReplaySource.from_positions(plan, [[1e4, 1e4]], [0], [20.0], 15.0)


def test_generic_least_squares_mission():
    w = np.array([[x, y] for x in (0.0, 100.0, 200.0) for y in (0.0, 100.0, 200.0)])
    plan = Plan("grid", w, -np.ones(9, int), -np.ones(9, int), np.vstack([w, w[:1]]), 15.0)
    sc = Scenario(Area(200, 200), Radio(150, 0.0), Drone(15))
    nodes = np.array([[50.0, 60.0], [150.0, 20.0], [1e4, 1e4]])
    res = simulate_least_squares(plan, nodes, sc, 0)
    np.testing.assert_allclose(res.estimates[:2], nodes[:2], atol=1e-6)  # noise free: exact
    assert res.reason[2] == Reason.OUT_OF_RANGE
    # a replay of its own log gives the same answer
    src = SimulatedSource(plan, nodes, sc, 0, record=True)
    localize_least_squares(plan, src)
    again = localize_least_squares(plan, ReplaySource(plan, src.record(), n_nodes=3))
    np.testing.assert_array_equal(again.estimates, res.estimates)
    # only distances >= d_min
    far = simulate_least_squares(plan, nodes, sc, 0, d_min=1e3)
    assert (far.reason[:2] == Reason.TOO_FEW).all()


def test_trilaterate_ragged_matches_scipy():
    rng = np.random.default_rng(2)
    n = 30
    k = rng.integers(3, 9, n)
    node = np.repeat(np.arange(n), k)
    p = rng.random((n, 2)) * 100
    a = p[node] + rng.uniform(-80, 80, (len(node), 2))
    d = np.hypot(*(a - p[node]).T) + rng.uniform(-0.1, 0.1, len(node))
    perm = rng.permutation(len(node))
    pos, status, count = trilaterate_ragged(a[perm], d[perm], node[perm], n + 1)
    assert (count[:n] == k).all() and count[n] == 0
    for i in range(n):
        ref = trilaterate_reference(a[node == i], d[node == i])
        assert status[i] == OK == ref.status[0]
        np.testing.assert_allclose(pos[i], ref.position[0], atol=1e-6)
