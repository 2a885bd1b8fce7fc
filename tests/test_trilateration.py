import numpy as np
import pytest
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


# --------------------------------------------------------------------------------------------
# the fused kernel: CSR, numpy twin, convergence on hard geometry, laziness
# --------------------------------------------------------------------------------------------

import subprocess  # noqa: E402
import sys  # noqa: E402
import textwrap  # noqa: E402

from hypothesis import target  # noqa: E402

import skyloc.model.trilateration as tri  # noqa: E402
from skyloc.exceptions import ParameterError  # noqa: E402
from skyloc.model.trilateration import (  # noqa: E402
    trilaterate_csr,
    trilaterate_numpy,
)

#: Nodes the previous solver (Marquardt-scaled Gauss-Newton accepting any decrease, commit 2543ba9)
#: left NOT_CONVERGED after 100 iterations; scipy converges on all four. Each is almost collinear
#: with its anchors as seen from P (beta_min below 1.5 degrees, Fig. 3.8b).
HARD_A = np.array([
    [[67.165034, 425.570066], [315.647039, 427.320269], [330.244241, 425.401916]],
    [[77.139567, 388.166102], [68.41526, 434.973063], [103.204474, 308.738787]],
    [[157.000717, 386.628917], [143.344364, 381.812071], [58.102717, 336.857703]],
    [[-5.26953, 341.749835], [0.710589, 411.098931], [1.685253, 257.912121]]])
HARD_D = np.array([[139.598999, 108.777767, 123.53353], [58.101628, 105.472197, 25.438901],
                   [118.759219, 104.321064, 7.986017], [68.635698, 137.77641, 15.388802]])


def _sum_sq(x, A, d, mask=None):
    r = np.hypot(x[:, None, 0] - A[..., 0], x[:, None, 1] - A[..., 1]) - d
    if mask is not None:
        r = np.where(mask, r, 0.0)
    return np.sum(r * r, 1)


def _ragged(n, seed, kmax=10):
    rng = np.random.default_rng(seed)
    P = rng.random((n, 2)) * 300
    k = rng.integers(1, kmax + 1, n)
    A = P[:, None, :] + rng.uniform(-120, 120, (n, kmax, 2))
    d = _ranges(A, P) + rng.uniform(-0.1, 0.1, (n, kmax))
    mask = np.arange(kmax)[None, :] < k[:, None]
    return A, d, mask


def _csr(A, d, mask):
    return A[mask], d[mask], np.concatenate([[0], np.cumsum(mask.sum(1))])


def _assert_same_minimum(fast, ref, A, d, mask=None):
    """Same statuses; where both solved, fast reaches scipy's minimum: a sum of squares no larger
    (up to rounding) and the same point where the minimum is well defined."""
    assert np.array_equal(fast.status, ref.status)
    ok = fast.ok
    cf, cr = _sum_sq(fast.position[ok], A[ok], d[ok], None if mask is None else mask[ok]), \
        _sum_sq(ref.position[ok], A[ok], d[ok], None if mask is None else mask[ok])
    assert np.all(cf <= cr * (1 + 1e-9) + 1e-12)
    assert np.allclose(fast.position[ok], ref.position[ok], atol=2e-5)


def test_old_solver_failures_now_converge_to_scipy_minimum():
    fast, ref = trilaterate(HARD_A, HARD_D), trilaterate_reference(HARD_A, HARD_D)
    assert np.array_equal(ref.status, [OK] * 4)
    _assert_same_minimum(fast, ref, HARD_A, HARD_D)
    assert fast.iterations.max() <= 30


@settings(max_examples=150, deadline=None)
@given(st.floats(0.0, 2 * np.pi), st.lists(st.floats(-0.04, 0.04), min_size=3, max_size=3),
       st.lists(st.booleans(), min_size=3, max_size=3),
       st.lists(st.floats(5.0, 150.0), min_size=3, max_size=3),
       st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3))
def test_adversarial_near_collinear_geometry(theta, spread, flip, dist, noise):
    """Optimizing fuzzer: anchors within a few degrees of one line through P (beta_min -> 0,
    Fig. 3.8b), on either side; hypothesis steers towards the most iterations and the largest
    excess over scipy's sum of squares. Wherever scipy converges the kernel converges too, to a
    minimum at least as low."""
    P = np.array([[100.0, 200.0]])
    ang = theta + np.array(spread) + np.pi * np.array(flip)
    A = (P[0] + np.array(dist)[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1))[None]
    d = _ranges(A, P) + np.array(noise)
    ref = trilaterate_reference(A, d)
    fast = trilaterate(A, d)
    target(float(fast.iterations[0]), label="iterations")
    if ref.status[0] != OK:
        return                          # collinear anchors: both report it (checked below)
    assert fast.status[0] == OK, (A, d)
    excess = float(_sum_sq(fast.position, A, d)[0] - _sum_sq(ref.position, A, d)[0])
    target(excess, label="excess over scipy")
    # the kernel stops at a minimum: zero gradient, positive definite Hessian (Eq. 3.8's F)
    g, H = _gradient_hessian(fast.position[0], A[0], d[0])
    assert np.linalg.norm(g) <= 1e-7 and np.linalg.eigvalsh(H).min() > 0
    if excess > 1e-9 * float(_sum_sq(ref.position, A, d)[0]) + 1e-12:
        # nearly collinear anchors have two minima, one each side of their line (the alias of
        # Fig. 3.8a); from the same start the two solvers may settle in different ones
        assert np.linalg.norm(fast.position[0] - ref.position[0]) > 1e-3
        assert tri.anchors_collinear(A, None)[0] or _scatter_ratio(A[0]) < 0.05
    assert fast.status[0] == trilaterate_numpy(A, d).status[0]


def _gradient_hessian(x, A, d):
    """Gradient and exact Hessian of F = 1/2 sum (|x - w_i| - d_i)^2."""
    diff = x - A
    rho = np.hypot(*diff.T)
    r = rho - d
    u = diff / rho[:, None]
    perp = np.stack([-u[:, 1], u[:, 0]], 1)
    H = u.T @ u + (perp * (r / rho)[:, None]).T @ perp
    return u.T @ r, H


def _scatter_ratio(A):
    ev = np.linalg.eigvalsh(np.cov(A.T, bias=True))
    return float(np.sqrt(max(ev[0], 0) / ev[1]))


def test_kernel_numpy_and_scipy_agree_on_ragged_masked_input():
    A, d, mask = _ragged(600, 1)
    fast = trilaterate(A, d, mask=mask)
    ref = trilaterate_reference(A, d, mask=mask)
    _assert_same_minimum(fast, ref, A, d, mask)
    assert (fast.status == TOO_FEW).sum() == (mask.sum(1) < 3).sum() > 0
    npy = trilaterate_numpy(A, d, mask=mask)
    assert np.array_equal(npy.status, fast.status)
    assert np.allclose(npy.position[fast.ok], fast.position[fast.ok], atol=1e-7)
    assert np.allclose(npy.residual[fast.ok], fast.residual[fast.ok], atol=1e-9)


def test_csr_is_bit_identical_to_padded_with_mask():
    A, d, mask = _ragged(500, 2)
    pad = trilaterate(A, d, mask=mask)
    csr = trilaterate_csr(*_csr(A, d, mask))
    for f in ("position", "residual", "status", "iterations"):
        assert np.array_equal(getattr(pad, f), getattr(csr, f), equal_nan=f in ("position", "residual")), f


def test_parallel_and_serial_kernels_bit_identical_and_chunking_free():
    A, d, mask = _ragged(tri.PARALLEL_MIN_NODES + 300, 3)
    whole = trilaterate(A, d, mask=mask)                                   # parallel kernel
    parts = [trilaterate(A[i:i + 500], d[i:i + 500], mask=mask[i:i + 500])  # serial kernel
             for i in range(0, len(d), 500)]
    for f in ("position", "residual", "status", "iterations"):
        got = np.concatenate([getattr(p, f) for p in parts])
        assert np.array_equal(getattr(whole, f), got, equal_nan=f in ("position", "residual")), f


def test_large_coordinates_are_translation_invariant():
    """UTM-sized coordinates (the kernel centres each node on its anchors' mean)."""
    A, d, mask = _ragged(300, 4)
    shift = np.array([512_345.0, 4_987_654.0])
    a = trilaterate(A, d, mask=mask)
    b = trilaterate(A + shift, d, mask=mask)
    assert np.array_equal(a.status, b.status)
    assert np.allclose(b.position[a.ok] - shift, a.position[a.ok], atol=1e-6)


def test_no_solution_keeps_its_reason():
    """Eq. (3.8) always has a minimum with >= 3 ranges (F grows without bound), so "no solution"
    means degenerate input: too few ranges, collinear or broken anchors -- never a point."""
    A = np.array([[[0, 0], [10, 0], [0, 10.0]]] * 4)
    d = np.array([[5.0, 6, 7]] * 4)
    A[1, 2] = np.inf                       # a broken anchor: no geometry at all
    d[2, 0] = np.nan                       # two usable ranges
    A[3, :, 1] = 0.0                       # collinear, no hint
    r = trilaterate(A, d)
    assert r.status.tolist() == [OK, COLLINEAR, TOO_FEW, COLLINEAR]
    assert np.isnan(r.position[1:]).all() and np.isfinite(r.position[0]).all()
    assert np.array_equal(trilaterate_numpy(A, d).status, r.status)
    assert np.array_equal(trilaterate_reference(A, d).status, r.status)
    d[0, 1] = np.inf                       # NaN/inf ranges are skipped, not propagated
    assert trilaterate(A[:1], d[:1]).status[0] == TOO_FEW


def test_csr_rejects_inconsistent_offsets():
    a, d = np.zeros((6, 2)), np.ones(6)
    for off in ([0, 3, 5], [1, 6], [0, 4, 2, 6]):
        with pytest.raises(ParameterError, match="offsets"):
            trilaterate_csr(a, d, off)
    with pytest.raises(ParameterError, match="anchors"):
        trilaterate_csr(np.zeros((6, 3)), d, [0, 6])
    empty = trilaterate_csr(np.zeros((0, 2)), np.zeros(0), [0])
    assert empty.position.shape == (0, 2)


def test_side_hint_through_csr_and_unhinted_rows():
    A = np.array([[0, -20], [0, 0], [0, 25.0]] * 2)
    P = np.array([30.0, 4.0])
    d = np.hypot(*(A - P).T)
    r = trilaterate_csr(A, d, [0, 3, 6], x0=[[10.0, 0.0], [np.nan, np.nan]])
    assert r.status.tolist() == [OK, COLLINEAR]
    assert np.allclose(r.position[0], P, atol=1e-6)


def test_import_does_not_load_numba():
    """numba loads on the first solve only (the package __init__ is bypassed with a stub)."""
    import skyloc

    code = textwrap.dedent(f"""
        import sys, types
        pkg = types.ModuleType("skyloc"); pkg.__path__ = [{skyloc.__path__[0]!r}]
        sys.modules["skyloc"] = pkg
        import skyloc.model.trilateration as t
        assert "numba" not in sys.modules, "imported numba eagerly"
        assert "scipy" not in sys.modules, "imported scipy eagerly"
        import numpy as np
        r = t.trilaterate(np.array([[0, 0], [10, 0], [0, 10.0]]), np.array([5.0, 8.06225775, 6.70820393]))
        assert "numba" in sys.modules and r.status[0] == 0
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
