import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.model.trilateration import COLLINEAR, OK, TOO_FEW, trilaterate, trilaterate_reference


def _ranges(A, P):
    return np.hypot(A[..., 0] - P[:, None, 0], A[..., 1] - P[:, None, 1])


def test_batched_matches_scipy_reference_with_noise():
    rng = np.random.default_rng(0)
    n = 400
    P = rng.random((n, 2)) * 200
    A = rng.random((n, 4, 2)) * 200
    d = _ranges(A, P) + rng.uniform(-0.1, 0.1, (n, 4))
    fast, ref = trilaterate(A, d), trilaterate_reference(A, d)
    assert np.array_equal(fast.status, ref.status)
    ok = fast.ok
    assert ok.mean() > 0.99
    assert np.allclose(fast.position[ok], ref.position[ok], atol=1e-5)
    assert np.allclose(fast.residual[ok], ref.residual[ok], atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-500, 500), min_size=8, max_size=8))
def test_noise_free_recovers_exact_position(v):
    P = np.array([v[:2]])
    A = np.array(v[2:]).reshape(1, 3, 2)
    # Well-conditioned triangles only: degenerate ones must be flagged instead (next test).
    a, b = A[0, 1] - A[0, 0], A[0, 2] - A[0, 0]
    area2 = abs(a[0] * b[1] - a[1] * b[0])
    longest = max(np.sum(a * a), np.sum(b * b), np.sum((A[0, 2] - A[0, 1]) ** 2))
    if longest < 1 or area2 / longest < 0.05:
        return
    r = trilaterate(A, _ranges(A, P))
    assert r.status[0] == OK
    assert np.allclose(r.position, P, atol=1e-6 * max(1.0, np.abs(v).max()))


@settings(max_examples=50, deadline=None)
@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(1, 50), st.floats(-3, 3))
def test_collinear_anchors_are_reported_never_a_point(px, py, spacing, slope):
    # Anchors on a line: P and its mirror image fit equally (Fig. 3.8a alias).
    xs = np.array([0.0, spacing, 2.5 * spacing])
    A = np.stack([xs, slope * xs], 1)[None]
    P = np.array([[px, py]])
    r = trilaterate(A, _ranges(A, P))
    assert r.status[0] == COLLINEAR and np.isnan(r.position).all()


def test_too_few_and_mask():
    A = np.array([[[0, 0], [10, 0], [0, 10], [10, 10.0]]])
    P = np.array([[3.0, 4.0]])
    d = _ranges(A, P)
    r = trilaterate(A, d, mask=np.array([[True, True, False, False]]))
    assert r.status[0] == TOO_FEW
    r = trilaterate(A, d, mask=np.array([[True, False, True, True]]))
    assert r.status[0] == OK and np.allclose(r.position, P)
    d2 = d.copy()
    d2[0, 1] = np.nan  # unusable range ignored
    assert np.allclose(trilaterate(A, d2).position, P)


def test_side_hint_resolves_collinear_alias():
    # Three anchors on the line x = 0; the node is east of it. Hints on either side pick P or its mirror.
    A = np.array([[[0, -20], [0, 0], [0, 25.0]]] * 2)
    P = np.array([[30.0, 4.0]] * 2)
    d = _ranges(A, P)
    x0 = np.array([[10.0, 0.0], [-10.0, 0.0]])
    r = trilaterate(A, d, x0=x0)
    ref = trilaterate_reference(A, d, x0=x0)
    assert np.array_equal(r.status, [OK, OK])
    assert np.allclose(r.position[0], [30, 4], atol=1e-6) and np.allclose(r.position[1], [-30, 4], atol=1e-6)
    assert np.allclose(r.position, ref.position, atol=1e-6)
    # Non-collinear nodes ignore the hint.
    B = np.array([[[0, 0], [50, 0], [0, 50.0]]])
    assert np.allclose(trilaterate(B, _ranges(B, P[:1]), x0=[[-99.0, -99.0]]).position, P[:1], atol=1e-6)
