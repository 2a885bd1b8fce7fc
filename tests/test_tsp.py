"""Contract tests of the TSP layer, run against every backend (skipping the optional ones)."""

import itertools

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.planning.tsp import (
    EXACT_MAX_POINTS,
    MM_PER_M,
    held_karp,
    solve_tsp,
    tour_length,
    tsp_methods,
)

BACKENDS = tsp_methods()


def _need(method):
    if method == "lkh":
        pytest.importorskip("elkai")


def _points(n, seed):
    return np.random.default_rng(seed).random((n, 2)) * 500.0


def _brute_force(p, home=0):
    others = [i for i in range(len(p)) if i != home]
    best = np.inf
    for perm in itertools.permutations(others):
        best = min(best, tour_length(p, [home, *perm, home]))
    return best


def test_registry_has_the_issue_backends():
    assert {"exact", "ortools", "lkh", "christofides", "two-opt"} <= set(BACKENDS)


@pytest.mark.parametrize("method", BACKENDS)
@pytest.mark.parametrize("n,home", [(1, 0), (2, 1), (3, 2), (9, 4), (40, 7)])
def test_tour_is_closed_permutation_with_exact_length(method, n, home):
    _need(method)
    if method == "exact" and n > EXACT_MAX_POINTS:
        pytest.skip("exact is limited to small instances")
    p = _points(n, n)
    t = solve_tsp(p, home=home, method=method, seed=3)
    assert t.order[0] == home and t.order[-1] == home
    assert sorted(t.order[:-1].tolist()) == list(range(n))
    assert t.length == pytest.approx(tour_length(p, t.order), abs=1e-9)
    assert t.seconds >= 0 and t.method == method


@pytest.mark.parametrize("method", BACKENDS)
def test_seeds_reproduce(method):
    _need(method)
    # (OR-Tools stops on its deterministic solution limit well before its 2 s cap at this size)
    p = _points(10 if method == "exact" else (20 if method == "ortools" else 60), 5)
    a = solve_tsp(p, method=method, seed=42)
    b = solve_tsp(p, method=method, seed=42)
    assert np.array_equal(a.order, b.order) and a.length == b.length


@pytest.mark.parametrize("method", BACKENDS)
def test_quality_against_held_karp(method):
    """Within 1 % of the optimum on exactly solvable instances (Christofides: its 3/2 bound)."""
    _need(method)
    factor = 1.5 if method == "christofides" else 1.01
    for seed in range(5):
        p = _points(EXACT_MAX_POINTS, 100 + seed)
        opt = solve_tsp(p, method="exact").length
        assert solve_tsp(p, method=method, seed=seed).length <= factor * opt + 1e-9


def test_held_karp_is_optimal_against_brute_force():
    for seed in range(4):
        p = _points(8, seed)
        d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
        order, cost = held_karp(d)
        assert cost == pytest.approx(_brute_force(p), rel=1e-12)
        assert cost == pytest.approx(tour_length(p, list(order) + [0]), rel=1e-12)


def test_exact_refuses_large_instances():
    with pytest.raises(ParameterError, match="at most"):
        solve_tsp(_points(EXACT_MAX_POINTS + 1, 0), method="exact")


def test_bad_inputs():
    with pytest.raises(ParameterError):
        solve_tsp(np.zeros((3, 3)))
    with pytest.raises(ParameterError):
        solve_tsp(_points(4, 0), home=4)
    with pytest.raises(ParameterError, match="Unknown TSP method"):
        solve_tsp(_points(4, 0), method="concorde")
    with pytest.raises(ParameterError):
        solve_tsp(np.array([[0.0, np.nan], [1.0, 1.0]]))


def test_integer_backends_see_millimetres():
    """Points 0.4 mm apart would collapse if LKH/OR-Tools saw metres; at mm they stay distinct."""
    assert MM_PER_M == 1000.0
    p = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0], [5.0, 5.0], [5.3, 5.1]])
    opt = solve_tsp(p, method="exact").length
    assert solve_tsp(p, method="ortools").length <= opt * 1.001


def test_two_opt_initial_tour_never_gets_worse():
    p = _points(80, 9)
    init = np.arange(80)
    t = solve_tsp(p, method="two-opt", kicks=0, initial=init)
    assert t.length <= tour_length(p, list(init) + [0]) + 1e-9


def test_lkh_long_distances_do_not_overflow():
    """Found in review: millimetres times LKH's internal x100 overflow 32 bits beyond ~21 km."""
    pytest.importorskip("elkai")
    rng = np.random.default_rng(0)
    pts = rng.random((11, 2)) * 42_000
    assert solve_tsp(pts, method="lkh").length == pytest.approx(solve_tsp(pts, method="exact").length, rel=1e-9)
