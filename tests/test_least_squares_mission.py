"""The streaming generic mission (simulate_least_squares) against its collecting reference, and its pair generator."""

from __future__ import annotations

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.mission.flight import pairs_in_range_reference, reach
from skyloc.mission.least_squares import (
    pairs_by_node,
    simulate_least_squares,
    simulate_least_squares_reference,
)
from skyloc.planning import baselines as bl
from skyloc.planning.plan import Plan
from skyloc.reasons import Reason
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform


def _same(fast, ref):
    """Bit-identical per-node results and counts."""
    assert np.array_equal(fast.estimates, ref.estimates, equal_nan=True)
    assert np.array_equal(fast.reason, ref.reason)
    assert np.array_equal(fast.trilaterations, ref.trilaterations)
    assert np.array_equal(fast.waypoints_used, ref.waypoints_used)
    assert np.array_equal(fast.extra["ranges_used"], ref.extra["ranges_used"])
    assert fast.measurements == ref.measurements


def _plan(points) -> Plan:
    w = np.asarray(points, float)
    return Plan("grid", w, -np.ones(len(w), int), -np.ones(len(w), int), np.vstack([w, w[:1]]), 15.0)


SC = Scenario(Area(400.0, 300.0), Radio(150.0, 0.10), Drone(15.0, gamma_d=0.5, gamma_h=0.4))


@pytest.mark.parametrize("planner, options", [
    ("scan", {"beacon_interval": 6.0}),
    ("hilbert", {"beacon_interval": 6.0}),
    ("lmat", {"beacon_interval": 6.0}),
    ("random-waypoint", {"beacon_interval": 6.0, "legs": 6, "seed": 3}),
])
def test_streaming_equals_the_reference_bit_for_bit_whatever_the_block(planner, options):
    plan = bl.BASELINES[planner].make_plan(SC, **options)
    nodes = np.vstack([deploy_uniform(SC.area, 150, 5),
                       [[-140.0, 150.0], [-1e3, -1e3], [400.0, 300.0], [0.0, 0.0]]])  # border, far, corners
    ref = simulate_least_squares_reference(plan, nodes, SC, seed=11)
    assert ref.reason[-3] == Reason.OUT_OF_RANGE
    assert ref.localized.sum() > 100
    for chunk in (1, 97, 10 ** 6):   # a node per block, a few nodes, everything in one block
        _same(simulate_least_squares(plan, nodes, SC, seed=11, chunk_pairs=chunk), ref)


@pytest.mark.parametrize("d_min", [0.0, 40.0, 120.0, 1e3])
def test_d_min_filter_equals_the_reference(d_min):
    plan = bl.plan_scan(SC, spacing=100.0, beacon_interval=8.0)
    nodes = deploy_uniform(SC.area, 80, 2)
    ref = simulate_least_squares_reference(plan, nodes, SC, seed=4, d_min=d_min)
    fast = simulate_least_squares(plan, nodes, SC, seed=4, d_min=d_min, chunk_pairs=500)
    _same(fast, ref)
    if d_min == 1e3:  # no range is that long: every heard node is TOO_FEW, the count of exchanges unchanged
        assert (fast.reason == Reason.TOO_FEW).all()
        assert fast.measurements == simulate_least_squares(plan, nodes, SC, seed=4).measurements


def test_degenerate_and_too_few_outcomes_match_the_reference():
    # waypoints on one line: every node in range sees collinear anchors (the mirror alias, Fig. 3.8a);
    # two waypoints only: fewer than three ranges
    sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.05), Drone(15.0))
    line = _plan([[x, 150.0] for x in np.arange(0.0, 301.0, 10.0)])
    pair = _plan([[100.0, 100.0], [200.0, 100.0]])
    nodes = deploy_uniform(sc.area, 40, 9)
    for plan, reason in ((line, Reason.DEGENERATE), (pair, Reason.TOO_FEW)):
        ref = simulate_least_squares_reference(plan, nodes, sc, seed=0)
        fast = simulate_least_squares(plan, nodes, sc, seed=0, chunk_pairs=50)
        _same(fast, ref)
        heard = fast.reason != Reason.OUT_OF_RANGE
        assert heard.any() and (fast.reason[heard] == reason).all()


def test_noise_free_ranges_give_the_nodes_back():
    sc = Scenario(Area(500.0, 500.0), Radio(150.0, 0.0), Drone(15.0))
    plan = bl.plan_scan(sc, beacon_interval=5.0)
    nodes = deploy_uniform(sc.area, 300, 1)
    res = simulate_least_squares(plan, nodes, sc, seed=0, chunk_pairs=2000)
    assert res.localized.all()
    np.testing.assert_allclose(res.estimates, nodes, atol=1e-6)


def test_empty_deployment():
    plan = bl.plan_scan(SC, beacon_interval=10.0)
    for sim in (simulate_least_squares, simulate_least_squares_reference):
        res = sim(plan, np.zeros((0, 2)), SC, 0)
        assert res.estimates.shape == (0, 2) and res.measurements == 0


def _brute(waypoints, nodes, radius, squared=False):
    """Pairs within ``radius`` by brute force, node-major, flight order: the oracle of the shared
    generator (``hypot(dx, dy) <= radius``), or (``squared``) ``dx^2 + dy^2 <= radius^2``, the
    test of :func:`pairs_by_node`, evaluated the same way; the two differ only in the last bit at
    exactly the radius."""
    if squared:
        w, p = np.asarray(waypoints, float), np.asarray(nodes, float)
        dx = p[None, :, 0] - w[:, None, 0]
        dy = p[None, :, 1] - w[:, None, 1]
        wi, ni = np.nonzero(dx * dx + dy * dy <= radius * radius)
    else:
        wi, ni = pairs_in_range_reference(waypoints, nodes, radius)
    o = np.lexsort((wi, ni))
    return wi[o], ni[o]


def _generated(waypoints, nodes, radius, chunk):
    blocks = [(b.who.copy(), b.offsets.copy(), b.wp_idx.copy(), b.node_idx.copy(), b.anchors.copy())
              for b in pairs_by_node(waypoints, nodes, radius, chunk_pairs=chunk)]
    wi, ni = [], []
    largest = 0
    for who, off, w, n, a in blocks:
        largest = max(largest, int(np.diff(off).max()))
        assert len(w) <= max(2 * chunk, largest)                           # memory bounded by the block
        assert np.array_equal(n, np.repeat(who, np.diff(off)))             # whole nodes, node-major
        for t in range(len(who)):
            assert np.all(np.diff(w[off[t]:off[t + 1]]) > 0)              # flight order within a node
        np.testing.assert_array_equal(a, np.asarray(waypoints, float)[w])  # the anchors are the waypoints
        wi.append(w)
        ni.append(n)
    seen = np.concatenate([b[0] for b in blocks]) if blocks else np.zeros(0, int)
    assert np.array_equal(np.sort(seen), np.arange(len(nodes)))            # every node exactly once
    wi, ni = np.concatenate(wi), np.concatenate(ni)
    o = np.lexsort((wi, ni))
    return wi[o], ni[o]


def test_pairs_by_node_equals_the_brute_force_oracle():
    rng = np.random.default_rng(7)
    # a path that wanders across cell borders many times, with repeated points, plus one far
    # outlier (forces coarser cells), and nodes inside, outside, and far away
    path = np.cumsum(rng.normal(0.0, 15.0, (600, 2)), axis=0)
    path = np.vstack([path, path[:50], [[5e4, -3e4]]])
    nodes = np.vstack([rng.uniform(path.min(0) - 200, path.max(0) + 200, (400, 2)), [[1e300, -1e300]]])
    for radius in (30.0, 149.25):
        expect = _brute(path, nodes, radius)
        for chunk in (1, 333, 10 ** 7):
            got = _generated(path, nodes, radius, chunk)
            assert np.array_equal(got[0], expect[0]) and np.array_equal(got[1], expect[1])


def test_pairs_by_node_at_exactly_the_radius_and_on_cell_borders():
    # integer lattice: many pairs at exactly 5 m (3-4-5), waypoints on cell borders (cells of 2.5 m)
    w = np.array([[x, y] for x in range(0, 21) for y in range(0, 21)], float)
    w = w[np.lexsort((w[:, 1], w[:, 0]))]
    nodes = np.array([[x, y] for x in range(-6, 27, 3) for y in range(-6, 27, 3)], float)
    got = _generated(w, nodes, 5.0, 64)
    expect = _brute(w, nodes, 5.0)
    assert np.array_equal(got[0], expect[0]) and np.array_equal(got[1], expect[1])
    # the boundary pairs are there
    d = np.hypot(*(w[got[0]] - nodes[got[1]]).T)
    assert np.count_nonzero(d == 5.0) > 100


def _on_the_edge(centres, angles, inside):
    """Per angle, the point farthest from its centre (cycling through ``centres``) along that
    direction for which ``inside(centre, point)`` still holds: a bisection to the last bit."""
    out = []
    for k, a in enumerate(angles):
        c = centres[k % len(centres)]
        u = np.array([np.cos(a), np.sin(a)])
        lo, hi = 0.0, 1e3
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            lo, hi = (mid, hi) if inside(c, c + mid * u) else (lo, mid)
        out.append(c + lo * u)
    return np.array(out)


def test_pair_search_adversary_finds_no_missed_pair():
    """An optimizing adversary: nodes pushed to the last bit inside the radius of waypoints placed
    on cell corners (where the rounding of the cell index and of the distance disagree most)."""
    radius = reach(SC)
    cell = radius / 2
    w = np.array([[i * cell, j * cell] for i in range(4) for j in range(4)]) + [[1e5, 2e5]]  # large coordinates
    angles = np.random.default_rng(1).uniform(0, 2 * np.pi, 300)

    def inside(c, p):
        d = p - c
        return d[0] * d[0] + d[1] * d[1] <= radius * radius

    nodes = _on_the_edge(w, angles, inside)
    got = _generated(w, nodes, radius, 10 ** 6)
    expect = _brute(w, nodes, radius, squared=True)
    assert np.array_equal(got[0], expect[0]) and np.array_equal(got[1], expect[1])
    # the shared generator's oracle (hypot) differs only at exactly the radius
    loose = _brute(w, nodes, radius * (1 + 1e-12))
    assert set(zip(*got)) <= set(zip(*loose))


def test_mission_adversary_on_the_range_limit():
    """Nodes placed, to the last bit, where the model's in_range flips (|W P| = r) for some
    waypoint: the streaming mission and the reference still see the same pairs and agree."""
    sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.10), Drone(15.0))
    plan = bl.plan_scan(sc, spacing=120.0, beacon_interval=15.0)
    from skyloc.model.ranging import measure_keyed

    def inside(c, p):
        return bool(measure_keyed(c, p, 0, 0, sc.drone, sc.radio, 0).in_range)

    picks = plan.waypoints[:: max(1, plan.n_waypoints // 25)]
    nodes = _on_the_edge(picks, np.random.default_rng(3).uniform(0, 2 * np.pi, 120), inside)
    ref = simulate_least_squares_reference(plan, nodes, sc, seed=2)
    _same(simulate_least_squares(plan, nodes, sc, seed=2, chunk_pairs=300), ref)


def test_non_finite_waypoints_are_refused():
    with pytest.raises(ParameterError, match="non-finite"):
        next(pairs_by_node([[0.0, 0.0], [np.nan, 1.0]], [[0.0, 0.0]], 10.0))


def test_mission_adversary_at_large_coordinates_and_cell_corners():
    """The range-limit adversary on waypoints at cell corners far from the origin (UTM-like
    coordinates), where the grid's cell rounding and the model's in_range disagree most."""
    sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.10), Drone(15.0))
    cell = reach(sc) / 2
    w = np.array([[i * cell, j * cell] for i in range(4) for j in range(4)]) + [[4.5e5, 5.2e6]]
    from skyloc.model.ranging import measure_keyed

    def inside(c, p):
        return bool(measure_keyed(c, p, 0, 0, sc.drone, sc.radio, 0).in_range)

    nodes = _on_the_edge(w, np.random.default_rng(4).uniform(0, 2 * np.pi, 200), inside)
    plan = _plan(w)
    ref = simulate_least_squares_reference(plan, nodes, sc, seed=5)
    assert ref.measurements > 200
    _same(simulate_least_squares(plan, nodes, sc, seed=5, chunk_pairs=64), ref)


def test_gaussian_error_law_runs_the_unfused_blocks_and_equals_the_reference(monkeypatch):
    from skyloc.mission import least_squares as ls

    sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.10, error="gaussian"), Drone(15.0, gamma_d=0.3))
    plan = bl.plan_scan(sc, beacon_interval=10.0)
    nodes = np.vstack([deploy_uniform(sc.area, 60, 3), [[-1e3, -1e3]]])

    def no_fused(*a, **k):
        raise AssertionError("the fused kernel draws the uniform law only")

    monkeypatch.setattr(ls, "_localize_fused", no_fused)
    ref = simulate_least_squares_reference(plan, nodes, sc, seed=1, d_min=20.0)
    for chunk in (1, 97, 10 ** 6):
        _same(simulate_least_squares(plan, nodes, sc, seed=1, d_min=20.0, chunk_pairs=chunk), ref)
    assert ref.localized[:-1].all() and ref.reason[-1] == Reason.OUT_OF_RANGE


def test_parallel_kernels_equal_the_reference(monkeypatch):
    """The parallel launches (>= 2048 nodes in a launch by default) on a small deployment: the
    threshold lowered to 1 so that every launch of the fused kernel and of the pair walk is parallel."""
    from skyloc.mission import least_squares as ls

    monkeypatch.setattr(ls, "PARALLEL_MIN_NODES", 1)
    plan = bl.plan_scan(SC, spacing=90.0, beacon_interval=7.0)
    nodes = deploy_uniform(SC.area, 300, 8)
    for d_min in (None, 50.0):
        ref = simulate_least_squares_reference(plan, nodes, SC, seed=3, d_min=d_min)
        for chunk in (500, 10 ** 7):
            _same(simulate_least_squares(plan, nodes, SC, seed=3, d_min=d_min, chunk_pairs=chunk), ref)
    got = _generated(plan.waypoints, nodes, reach(SC), 2000)
    expect = _brute(plan.waypoints, nodes, reach(SC), squared=True)
    assert np.array_equal(got[0], expect[0]) and np.array_equal(got[1], expect[1])


def test_non_finite_nodes_are_refused():
    plan = bl.plan_scan(SC, beacon_interval=10.0)
    for sim in (simulate_least_squares, simulate_least_squares_reference):
        with pytest.raises(ParameterError, match="1 node position"):
            sim(plan, [[10.0, 10.0], [np.nan, 5.0]], SC, 0)


def test_fused_kernels_are_cached_under_the_sources_they_call():
    """numba's cache does not notice a change in another file (numba#1833): every fused kernel
    closes over a hash of kernels.py, ranging.py and trilateration.py, and numba's cache key (its index key:
    the bytecode and the closure's contents) changes with that hash."""
    from numba.core.caching import FunctionCache

    from skyloc.mission import least_squares as ls
    from skyloc.model import kernels, ranging, trilateration

    stamp = ls._sources_hash(kernels, ranging, trilateration)
    for kernel in (ls._solve_group, ls._solve_serial, ls._solve_parallel):
        fn = getattr(kernel, "py_func", kernel)
        assert [c.cell_contents for c in fn.__closure__] == [stamp]
    codegen = type("Codegen", (), {"magic_tuple": lambda self: ("test",)})()

    def key(fn):
        return FunctionCache(fn)._index_key((), codegen)

    for one, two, one_again in zip(ls._fused_kernels(1), ls._fused_kernels(2), ls._fused_kernels(1)):
        assert key(one) != key(two) and key(one) == key(one_again)
