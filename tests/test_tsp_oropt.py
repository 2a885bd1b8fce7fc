"""The default TSP backend ``or-opt``: properties, and its tours against the two-opt reference."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.planning.tsp import (
    DEFAULT_TSP_METHOD,
    hilbert_order,
    neighbour_distances,
    neighbour_lists,
    or_opt_kicks,
    or_opt_patience,
    solve_tsp,
    tour_length,
)


def _points(n, seed, side=1000.0):
    return np.random.default_rng(seed).random((n, 2)) * side


def _valid(tour, m, home):
    assert tour.order[0] == home and tour.order[-1] == home
    assert sorted(tour.order[:-1].tolist()) == list(range(m))


def test_or_opt_is_the_default():
    assert DEFAULT_TSP_METHOD == "or-opt"


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 60), seed=st.integers(0, 2**16), dup=st.booleans(), line=st.booleans(),
       home=st.integers(0, 59))
def test_valid_deterministic_and_never_longer_than_the_construction(n, seed, dup, line, home):
    p = _points(n, seed)
    if line:
        p[:, 1] = 7.0                                   # collinear
    if dup and n > 3:
        p[n // 2:] = p[: n - n // 2]                    # duplicated points
    home = home % n
    a = solve_tsp(p, home=home, method="or-opt", seed=seed, kicks=200)
    b = solve_tsp(p, home=home, method="or-opt", seed=seed, kicks=200)
    _valid(a, n, home)
    assert np.array_equal(a.order, b.order) and a.length == b.length
    assert a.length == pytest.approx(tour_length(p, a.order))
    # never longer than the Hilbert construction, nor than an initial tour it is given
    hil = hilbert_order(p)
    hil = np.roll(hil, -int(np.flatnonzero(hil == home)[0]))
    assert a.length <= tour_length(p, np.r_[hil, home]) + 1e-6
    init = np.r_[home, np.random.default_rng(seed).permutation(np.delete(np.arange(n), home))]
    c = solve_tsp(p, home=home, method="or-opt", seed=seed, kicks=50, initial=init)
    _valid(c, n, home)
    assert c.length <= tour_length(p, np.r_[init, home]) + 1e-6


def test_seeds_matter_and_reproduce_at_size():
    p = _points(400, 3)
    a, b = solve_tsp(p, seed=1), solve_tsp(p, seed=1)
    assert np.array_equal(a.order, b.order)
    assert solve_tsp(p, seed=1, kicks=0).length >= a.length


@pytest.mark.parametrize("n,seed", [(60, 0), (200, 1), (500, 2)])
def test_no_longer_than_the_two_opt_reference(n, seed):
    """two-opt (matrix 2-opt + Or-opt, 50 double-bridge kicks) stays the reference: or-opt's
    default tours are valid and at most 0.5 % longer (in practice shorter: docs/decisions/perf.md)."""
    p = _points(n, seed)
    ref = solve_tsp(p, method="two-opt", seed=seed)
    new = solve_tsp(p, method="or-opt", seed=seed)
    _valid(new, n, 0)
    assert new.length <= ref.length * 1.005


def test_neighbour_lists_exclude_self_even_with_duplicates():
    p = np.zeros((6, 2))
    p[3:] = 1.0
    nb = neighbour_lists(p, 3)
    assert nb.shape == (6, 3)
    assert not (nb == np.arange(6)[:, None]).any()


def test_kick_schedule_is_a_count():
    assert or_opt_kicks(100) == 3000 and or_opt_kicks(1000) == 10_000 and or_opt_kicks(10_000) == 40_000
    assert or_opt_patience(100) == 1000 and or_opt_patience(1000) == 3000


def test_patience_is_a_rule_on_the_seeded_kicks_not_a_clock():
    """A huge kick cap with a small patience ends, reproducibly; patience=0 runs the whole cap."""
    p = _points(150, 8)
    a = solve_tsp(p, method="or-opt", seed=4, kicks=10**9, patience=200)
    b = solve_tsp(p, method="or-opt", seed=4, kicks=10**9, patience=200)
    assert np.array_equal(a.order, b.order)
    full = solve_tsp(p, method="or-opt", seed=4, kicks=3000, patience=0)
    assert full.length <= solve_tsp(p, method="or-opt", seed=4, kicks=0).length
    # the same seeded kicks: stopping earlier never gives a shorter tour than running them all
    assert solve_tsp(p, method="or-opt", seed=4, kicks=3000, patience=100).length >= full.length


def test_neighbour_distances_match_the_points():
    p = _points(40, 2)
    nb = neighbour_lists(p, 5)
    d = neighbour_distances(p, nb)
    assert np.allclose(d, np.linalg.norm(p[nb] - p[:, None], axis=2), rtol=0, atol=1e-12)
    assert (np.diff(d, axis=1) >= 0).all()


def test_time_limit_stops_between_chunks():
    p = _points(3000, 5)
    t = solve_tsp(p, method="or-opt", kicks=10**7, patience=0, time_limit=0.5)
    _valid(t, 3000, 0)
