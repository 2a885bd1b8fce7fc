"""Verifiable multilateration: batched rules against the per-node reference, noise-free security,
and the certified bound."""

import numpy as np
import pytest

from skyloc.secure.multilateration import (
    ACCEPTED,
    REJ_OUTSIDE,
    REJ_TRILATERATION,
    certified_bound,
    verifiable_multilateration,
    verifiable_multilateration_reference,
)

H, EPS = 30.0, 0.1


def _random_case(n, k, seed, eps=EPS, spread=60.0):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2)) * 100
    w = p[:, None, :] + rng.normal(0, spread, (n, k, 2))
    g = np.hypot(*(w - p[:, None]).transpose(2, 0, 1))
    s = np.sqrt(g ** 2 + H ** 2) + rng.uniform(-eps, eps, (n, k))
    mask = rng.random((n, k)) < 0.85
    return p, w, s, mask


@pytest.mark.parametrize("certify", [True, False])
def test_fast_matches_reference(certify):
    _, w, s, mask = _random_case(300, 6, 1)
    rng = np.random.default_rng(2)
    s = s + np.where(rng.random(s.shape) < 0.3, rng.uniform(0, 20, s.shape), 0.0)
    a = verifiable_multilateration(w, s, mask, H, EPS, 1.0, certify=certify)
    b = verifiable_multilateration_reference(w, s, mask, H, EPS, 1.0, certify=certify)
    assert np.array_equal(a.reason, b.reason)
    assert np.array_equal(a.in_triangle, b.in_triangle)
    assert np.array_equal(a.consistent, b.consistent)
    fin = np.isfinite(a.bound)
    assert np.array_equal(fin, np.isfinite(b.bound))
    assert np.allclose(a.bound[fin], b.bound[fin], rtol=1e-9, atol=1e-9)


def test_certified_bound_contains_the_truth_under_any_enlargement():
    p, w, s, mask = _random_case(2000, 7, 3)
    rng = np.random.default_rng(4)
    s = s + np.where(rng.random(s.shape) < 0.5, rng.exponential(5.0, s.shape), 0.0)
    res = verifiable_multilateration(w, s, mask, H, EPS, 1.0)
    err = np.hypot(*(res.position - p).T)
    fin = np.isfinite(res.bound) & np.isfinite(err)
    assert fin.sum() > 100
    assert np.all(err[fin] <= res.bound[fin] + 1e-9)
    acc = res.accepted
    assert np.all(err[acc] <= 1.0)


def test_noise_free_thesis_rule_is_secure():
    """With exact distance bounding an accepted position cannot move (Sec. 5.3), whatever is enlarged."""
    p, w, s, mask = _random_case(3000, 5, 5, eps=0.0)
    rng = np.random.default_rng(6)
    s = s + np.where(rng.random(s.shape) < 0.5, rng.uniform(0, 30, s.shape), 0.0)
    res = verifiable_multilateration(w, s, mask, H, 0.0, 1e-6, certify=False)
    err = np.hypot(*(res.position - p).T)
    assert res.accepted.any()
    assert np.all(err[res.accepted] <= 1e-3)


def test_honest_inside_accepted_outside_rejected():
    tri = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 90.0]])
    pts = np.array([[50.0, 30.0], [50.0, -20.0]])
    w = np.broadcast_to(tri, (2, 3, 2))
    g = np.hypot(*(w - pts[:, None]).transpose(2, 0, 1))
    s = np.sqrt(g ** 2 + H ** 2)
    res = verifiable_multilateration(w, s, np.ones((2, 3), bool), H, EPS, 1.0)
    assert res.reason[0] == ACCEPTED and np.allclose(res.position[0], pts[0], atol=1e-6)
    assert res.reason[1] == REJ_OUTSIDE


def test_degenerate_inputs_rejected():
    w = np.array([[[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]], [[0.0, 0.0], [50.0, 0.0], [100.0, 10.0]]])
    s = np.full((2, 3), 60.0)
    mask = np.array([[True, True, True], [True, True, False]])
    res = verifiable_multilateration(w, s, mask, H, EPS, 1.0)
    assert (res.reason == REJ_TRILATERATION).all() and not res.accepted.any()


def test_certified_bound_regular_triangle():
    """Exact ranges from a regular triangle: polygon = triangle of inradius c, farthest vertex 2 c."""
    ang = np.pi / 2 + np.array([0, 2, 4]) * np.pi / 3
    w = (50 * np.stack([np.cos(ang), np.sin(ang)], 1))[None]
    est = np.zeros((1, 2))
    upper = np.full((1, 3), 50.0 + 0.2)
    b = certified_bound(est, w, upper, np.ones((1, 3), bool))
    c = ((50.2) ** 2 - 50 ** 2) / (2 * 50)
    assert b[0] == pytest.approx(2 * c)
    # two waypoints only: unbounded
    assert np.isinf(certified_bound(est, w, upper, np.array([[True, True, False]]))[0])


from hypothesis import given, settings
from hypothesis import strategies as st


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(-140, 140), st.floats(-140, 140), st.floats(-0.1, 0.1),
                          st.floats(0, 40), st.booleans()), min_size=3, max_size=8),
       st.floats(0.2, 3.0))
def test_property_accepted_means_within_bound(rows, bound):
    """Whatever waypoints, noise, enlargements and suppressions: accepted => |P_hat - P| <= bound."""
    w = np.array([[x, y] for x, y, *_ in rows])[None]
    g = np.hypot(w[0, :, 0], w[0, :, 1])
    s = np.sqrt(g ** 2 + H ** 2) + np.array([e for *_, e, _, _ in rows]) + np.array([d for *_, d, _ in rows])
    mask = np.array([[keep for *_, keep in rows]])
    res = verifiable_multilateration(w, s[None], mask, H, EPS, bound)
    if res.accepted[0]:
        assert np.hypot(*res.position[0]) <= bound + 1e-9
    if np.isfinite(res.bound[0]) and np.all(np.isfinite(res.position[0])):
        assert np.hypot(*res.position[0]) <= res.bound[0] + 1e-7
