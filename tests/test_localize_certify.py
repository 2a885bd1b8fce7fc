"""The certified region: exact annuli, the numba kernel against the plain-Python oracle and a dense grid,
the certifying-set selection and the Eq. (3.9) triple against their references."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.localize.certify import (
    annulus_bounds,
    build_constraints,
    region_kernel,
    region_reference,
)
from skyloc.localize.outliers import select_certifying, select_certifying_reference
from skyloc.localize.solve import (
    LocalizeOptions,
    _reference_constraints,
    best_triples,
    best_triples_reference,
)
from skyloc.model.errors import ground_error_combined


@settings(max_examples=300, deadline=None)
@given(d=st.floats(0.0, 200.0), h=st.floats(0.0, 60.0), eps=st.floats(0.0, 0.5), gd=st.floats(0.0, 3.0),
       gh=st.floats(0.0, 3.0), u=st.tuples(*[st.floats(0.0, 1.0)] * 4))
def test_annulus_contains_the_truth_for_every_admissible_error(d, h, eps, gd, gh, u):
    """Any drone position in the cylinder and any |e_s| <= eps_s give a range whose annulus holds d."""
    rho, phi = gd * math.sqrt(u[0]), 2 * math.pi * u[1]
    eh = gh * (2 * u[2] - 1)
    es = eps * (2 * u[3] - 1)
    s = math.sqrt((d - rho * math.cos(phi)) ** 2 + (rho * math.sin(phi)) ** 2 + (h + eh) ** 2) + es
    lo, up = annulus_bounds(max(s, 0.0), h, eps, gd, gh)
    assert lo - 1e-6 * (1 + up) <= d <= up + 1e-6 * (1 + up)  # sqrt(s^2 - h^2) near s = h: ~1e-7 m


@pytest.mark.parametrize("d, h, eps, gd, gh", [(40, 15, 0.1, 1, 0.5), (5, 30, 0.1, 0.5, 1), (80, 10, 0.2, 0, 0)])
def test_annulus_is_tight(d, h, eps, gd, gh):
    """The bounds are attained: the extreme drone positions and errors reproduce the measured range."""
    lo, up = annulus_bounds(np.array([30.0]), h, eps, gd, gh)
    # a node at U: drone rolled toward it and lowered, e_s = -eps gives exactly s = 30
    s_at_up = math.hypot(up[0] - gd, max(h - gh, 0)) - eps
    s_at_lo = math.hypot(lo[0] + gd, h + gh) + eps
    assert s_at_up == pytest.approx(30.0)
    if lo[0] > 0:  # else every distance down to 0 is possible
        assert s_at_lo == pytest.approx(30.0)


def test_annulus_half_width_tends_to_eq_3_6():
    """(U - L)/2 is Theorem 1's E_d to first order (small errors, d not small)."""
    h, eps, gd, gh = 15.0, 0.1, 0.2, 0.1
    d = np.array([30.0, 60.0, 120.0])
    lo, up = annulus_bounds(np.hypot(d, h), h, eps, gd, gh)
    np.testing.assert_allclose((up - lo) / 2, ground_error_combined(d, h, eps, gd, gh), rtol=0.02)


def _instance(rng, k, orient, outliers=0):
    P = rng.uniform(-20, 20, 2)
    w = P + rng.uniform(-60, 60, (k, 2))
    z = np.full(k, 15.0)
    s = np.hypot(np.hypot(*(w - P).T), z) + rng.uniform(-0.1, 0.1, k)
    s[:outliers] += rng.uniform(0.5, 4, outliers)
    lo, up = annulus_bounds(s, z, 0.1, 0.4, 0.2)
    o = np.full(k, -1)
    if orient:
        ang = np.arctan2(P[1] - w[:, 1], P[0] - w[:, 0])
        o = np.mod(np.rint(ang / (np.pi / 3)).astype(int), 6)
    return P, w, lo, up, o


def _run_kernel(w, lo, up, o, ref, gd, given=None, tol=1):
    C = build_constraints(w[:, 0], w[:, 1], lo, up, o, np.arange(len(w))[None], gd)
    use = given is not None
    b, om, un, fe = region_kernel(*C, np.asarray(ref, float)[None], np.array([given or 0], np.int64),
                                  np.array([use]), tol, 1e-9)
    circles = [(c[0], c[1], c[2], c[3], int(bb)) for c, bb in zip(C[0], C[1])]
    lines = [(ln[0], ln[1], ln[2], int(bb)) for ln, bb in zip(C[3], C[4])]
    return (b[0], int(om[0]), bool(un[0]), bool(fe[0])), circles, lines


def test_kernel_equals_the_plain_python_oracle():
    rng = np.random.default_rng(3)
    for trial in range(150):
        k = int(rng.integers(3, 8))
        P, w, lo, up, o = _instance(rng, k, trial % 2 == 0, outliers=trial % 3)
        ref = P + rng.normal(0, 0.5, 2)
        for tol in (0, 1, 2):
            fast, circles, lines = _run_kernel(w, lo, up, o, ref, 0.4, tol=tol)
            slow = region_reference(circles, lines, ref, None, tol, 1e-9)
            assert fast[0] == pytest.approx(slow[0], abs=1e-9) and fast[1:] == slow[1:]
        # the consensus's outliers given back: the same bound
        given = _run_kernel(w, lo, up, o, ref, 0.4, given=fast[1], tol=tol)[0]
        assert given[0] == pytest.approx(fast[0], abs=1e-9)


def _grid_max(circles, lines, ref, dropped, tol, half, n=701):
    """Farthest grid point of the region (same constraints) from ref: a brute-force lower estimate."""
    g = np.linspace(-half, half, n)
    X, Y = np.meshgrid(ref[0] + g, ref[1] + g)
    x, y = X.ravel(), Y.ravel()
    ok = np.ones(x.size, bool)
    viol = {}
    for cx, cy, r, sense, bit in circles:
        d = np.hypot(x - cx, y - cy)
        bad = d > r if sense > 0 else d < r
        if bit < 0:
            ok &= ~bad
        else:
            viol[bit] = viol.get(bit, False) | bad
    for nx, ny, nb, bit in lines:
        viol[bit] = viol.get(bit, False) | (nx * x + ny * y < nb)
    count = sum((v & ~bool((dropped >> b) & 1)).astype(int) for b, v in viol.items()) if viol else 0
    inside = ok & (count <= tol)
    return (np.hypot(x[inside] - ref[0], y[inside] - ref[1]).max() if inside.any() else -1.0), 2 * half / (n - 1)


def test_oracle_bound_is_the_farthest_point_of_the_region():
    """Every grid point of the region lies within the bound, and some lies within a grid step of it."""
    rng = np.random.default_rng(8)
    for trial in range(25):
        k = int(rng.integers(3, 6))
        P, w, lo, up, o = _instance(rng, k, trial % 2 == 0, outliers=trial % 2)
        ref = P + rng.normal(0, 0.3, 2)
        (b, om, _, _), circles, lines = _run_kernel(w, lo, up, o, ref, 0.4, tol=1)
        if b < 0:
            continue
        gmax, step = _grid_max(circles, lines, ref, om, 1, b * 1.2 + 0.5, n=1001)
        assert gmax <= b + 1e-6
        assert gmax >= b - 3 * step - 0.01 * b  # the farthest point may sit at a thin tip of the region


def test_region_contains_the_truth_and_dropping_one_lower_bound_is_what_one_outlier_needs():
    rng = np.random.default_rng(11)
    for _ in range(60):
        P, w, lo, up, o = _instance(rng, 5, False, outliers=1)
        (b, om, uniq, feas), circles, lines = _run_kernel(w, lo, up, o, P + 0.2, 0.4, tol=1)
        assert feas and b >= np.hypot(*(P - (P + 0.2))) - 1e-9  # the truth is a point of the region


def test_selection_kernel_equals_reference():
    rng = np.random.default_rng(0)
    for _ in range(30):
        n = int(rng.integers(1, 40))
        k = rng.integers(1, 30, n)
        node = np.repeat(np.arange(n), k)
        m = len(node)
        wx = np.round(rng.uniform(-100, 100, m) / 10) * 10
        wy = rng.uniform(-100, 100, m)
        lo = rng.uniform(0, 50, m)
        up = lo + rng.uniform(0, 2, m)
        g = (lo + up) / 2 + rng.normal(0, 0.3, m)
        ref = rng.uniform(-50, 50, (n, 2))
        for pb, ol in ((1, 4), (2, 3), (1, 0)):
            np.testing.assert_array_equal(select_certifying(node, wx, wy, lo, up, g, ref, pb, ol),
                                          select_certifying_reference(node, wx, wy, lo, up, g, ref, pb, ol))


def test_triple_kernel_equals_reference():
    rng = np.random.default_rng(2)
    n, s, m = 40, 9, 400
    wx, wy, z = rng.uniform(-80, 80, m), rng.uniform(-80, 80, m), np.full(m, 15.0)
    sel = rng.permutation(m)[:n * s].reshape(n, s)  # each range belongs to one node
    sel[::7, 6:] = -1
    keep = (sel >= 0) & (rng.random((n, s)) < 0.9)
    ref = rng.uniform(-10, 10, (n, 2))
    opts = LocalizeOptions(gamma_d=0.3)
    a = best_triples(ref, sel, keep, wx, wy, z, opts)
    b = best_triples_reference(ref, sel, keep, wx, wy, z, opts)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:]):
        np.testing.assert_allclose(x, y, rtol=1e-9)


def test_reference_constraints_match_build_constraints():
    rng = np.random.default_rng(5)
    P, w, lo, up, o = _instance(rng, 4, True)
    C = build_constraints(w[:, 0], w[:, 1], lo, up, o, np.arange(4)[None], 0.4)
    circ, lines = _reference_constraints(w, lo, up, o, 0.4)
    assert sorted(tuple(np.round(c, 9)) for c in circ) == sorted(
        tuple(np.round([*c, b], 9)) for c, b in zip(C[0], C[1]))
    assert sorted(tuple(np.round(c, 9)) for c in lines) == sorted(
        tuple(np.round([*c, b], 9)) for c, b in zip(C[3], C[4]))


def test_squared_membership_is_the_square_roots_bit_for_bit():
    """Issue 27: _classify decides on squared distances, by the square root only near equality."""
    from skyloc.localize.certify import _beyond

    rng = np.random.default_rng(9)
    r = rng.uniform(0.0, 3000.0, 4000)
    d = r * (1.0 + rng.choice([0.0, 1e-16, -1e-16, 1e-13, -1e-13, 1e-9, -1e-9, 0.3, -0.3], r.size))
    d = np.r_[d, 0.0, 0.0, np.nextafter(r[:50], np.inf)]
    r = np.r_[r, 0.0, 1.0, r[:50]]
    for di, ri in zip(d, r):
        d2 = di * di
        assert _beyond(d2, ri) == (math.sqrt(d2) > ri)
        assert _beyond(ri, d2, True) == (ri > math.sqrt(d2))


def test_the_upper_box_holds_every_point_classify_accepts():
    """The box region_kernel uses to skip candidates changes nothing: every candidate _classify accepts
    lies in it (so the skipped ones are exactly refused ones, with mask 0)."""
    from skyloc.localize import certify as C

    rng = np.random.default_rng(5)
    for trial in range(40):
        k = int(rng.integers(3, 12))
        P, w, lo, up, o = _instance(rng, k, trial % 2 == 0, outliers=trial % 4)
        ref = P + rng.normal(0, 0.5, 2)
        cons = build_constraints(w[:, 0], w[:, 1], lo, up, o, np.arange(len(w))[None], 0.4)
        circ, cb, _, lin, lb, _ = cons
        cand = C._node_candidates(circ, lin, ref[0], ref[1])
        x0, x1, y0, y1 = C._upper_box(circ, cb, 1e-9)
        for px, py in cand:
            ok, _ = C._classify(px, py, circ, cb, lin, lb, 1e-9)
            if ok:
                assert x0 <= px <= x1 and y0 <= py <= y1


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 100_000), k=st.integers(1, 9), orient=st.booleans(), outliers=st.integers(0, 3),
       tol=st.integers(0, 2), use_given=st.booleans())
def test_numpy_region_check_is_the_plain_python_oracle(seed, k, orient, outliers, tol, use_given):
    """Issue 27: check_bounds' numpy region_check gives region_reference's masks and bound."""
    from skyloc.localize.certify import region_check

    rng = np.random.default_rng(seed)
    P, w, lo, up, o = _instance(rng, k, orient, outliers=min(outliers, k))
    ref = P + rng.normal(0, 0.5, 2)
    circles, lines = _reference_constraints(w, lo, up, o, 0.4)
    given_mask = int(rng.integers(0, 1 << k)) if use_given else None
    slow = region_reference(circles, lines, ref, given_mask, tol, 1e-9)
    fast = region_check(circles, lines, ref, given_mask, tol, 1e-9)
    assert fast[1:] == slow[1:]
    assert fast[0] == pytest.approx(slow[0], rel=1e-12, abs=1e-12)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(1, 6), orient=st.booleans(), tol=st.integers(0, 2),
       use_given=st.booleans(), snap=st.booleans())
def test_region_kernel_is_the_plain_kernel_bit_for_bit(seed, n, orient, tol, use_given, snap):
    """Issue 27: region_kernel's sure-outside pre-test changes no output bit (several nodes per call,
    of different sizes; ``snap`` puts waypoints and radii on a coarse grid: equal radii, tangencies)."""
    from skyloc.localize.certify import region_kernel_plain

    rng = np.random.default_rng(seed)
    ws, los, ups, os_, sel, refs = [], [], [], [], [], []
    for _ in range(n):
        k = int(rng.integers(1, 12))
        P, w, lo, up, o = _instance(rng, k, orient, outliers=min(k, int(rng.integers(0, 3))))
        if snap:
            w, lo, up = np.round(w), np.round(lo), np.round(up)
        ref = np.round(P) if snap else P + rng.normal(0, 0.5, 2)
        sel.append(np.r_[sum(len(x) for x in ws) + np.arange(k), -np.ones(12 - k, int)])
        ws.append(w), los.append(lo), ups.append(up), os_.append(o), refs.append(ref)
    w, lo, up, o = np.concatenate(ws), np.concatenate(los), np.concatenate(ups), np.concatenate(os_)
    C = build_constraints(w[:, 0], w[:, 1], lo, up, o, np.array(sel), 0.4)
    given_masks = rng.integers(0, 1 << 11, n).astype(np.int64)
    args = (*C, np.array(refs, float), given_masks, np.full(n, use_given), tol, 1e-9)
    fast, slow = region_kernel(*args), region_kernel_plain(*args)
    for a, b in zip(fast, slow):
        assert a.tobytes() == b.tobytes()


def _several_nodes(rng, n, orient, snap):
    """Constraints of n random nodes (as in the bit-for-bit test): build_constraints' arrays, refs."""
    ws, los, ups, os_, sel, refs = [], [], [], [], [], []
    for _ in range(n):
        k = int(rng.integers(1, 12))
        P, w, lo, up, o = _instance(rng, k, orient, outliers=min(k, int(rng.integers(0, 3))))
        if snap:
            w, lo, up = np.round(w), np.round(lo), np.round(up)
        ref = np.round(P) if snap else P + rng.normal(0, 0.5, 2)
        sel.append(np.r_[sum(len(x) for x in ws) + np.arange(k), -np.ones(12 - k, int)])
        ws.append(w), los.append(lo), ups.append(up), os_.append(o), refs.append(ref)
    w, lo, up, o = np.concatenate(ws), np.concatenate(los), np.concatenate(ups), np.concatenate(os_)
    return w, lo, up, o, np.array(sel), np.array(refs, float)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(1, 6), orient=st.booleans(), tol=st.integers(0, 2),
       snap=st.booleans(), move=st.floats(0.0, 3.0))
def test_region_memo_bound_is_the_plain_kernel_bit_for_bit(seed, n, orient, tol, snap, move):
    """Issue 27: the final bound and a second consensus from the remembered one (RegionMemo,
    region_bound_memo: only the reference candidates classified again) are region_kernel_plain's, bit
    for bit, with the outliers given or by consensus, for remembered and changed certifying sets."""
    from skyloc.localize.certify import RegionMemo, region_kernel_memo, region_kernel_plain

    rng = np.random.default_rng(seed)
    w, lo, up, o, sel, refs = _several_nodes(rng, n, orient, snap)
    gd = np.full(len(w), 0.4)
    C = build_constraints(w[:, 0], w[:, 1], lo, up, o, sel, gd)
    zeros, no = np.zeros(n, np.int64), np.zeros(n, bool)
    memo = region_kernel_memo(*C, refs, zeros, no, tol, 1e-9)
    for a, b in zip(memo[:4], region_kernel_plain(*C, refs, zeros, no, tol, 1e-9)):
        assert a.tobytes() == b.tobytes()
    # from moved references, with the consensus outliers (the final call of localize_records)
    new_ref = refs + (np.round(rng.normal(0, move, refs.shape)) if snap else rng.normal(0, move, refs.shape))
    slow = region_kernel_plain(*C, new_ref, memo[1], np.ones(n, bool), tol, 1e-9)
    rm = RegionMemo()
    nodes = np.arange(n)
    cons = rm.consensus(w[:, 0], w[:, 1], lo, up, o, sel, nodes, refs, gd, tol, 1e-9)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(cons, memo[:4]))
    b, f = rm.bound(w[:, 0], w[:, 1], lo, up, o, sel, nodes, new_ref, memo[1], gd, tol, 1e-9)
    assert b.tobytes() == slow[0].tobytes() and f.tobytes() == slow[3].tobytes()
    # a node whose certifying set changed since is measured afresh (the same definition)
    sel2 = sel.copy()
    sel2[0, 0] = -1 if sel2[0, 1] >= 0 else sel2[0, 0]
    C2 = build_constraints(w[:, 0], w[:, 1], lo, up, o, sel2, gd)
    slow2 = region_kernel_plain(*C2, new_ref, memo[1], np.ones(n, bool), tol, 1e-9)
    b2, f2 = rm.bound(w[:, 0], w[:, 1], lo, up, o, sel2, nodes, new_ref, memo[1], gd, tol, 1e-9)
    assert b2.tobytes() == slow2[0].tobytes() and f2.tobytes() == slow2[3].tobytes()
    # a second pass: the consensus from the moved references (node 0 afresh, the others remembered), then
    # the final bound from other references again, over the stores of both passes
    again = rm.consensus(w[:, 0], w[:, 1], lo, up, o, sel2, nodes, new_ref, gd, tol, 1e-9)
    slow3 = region_kernel_plain(*C2, new_ref, zeros, no, tol, 1e-9)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(again, slow3))
    last_ref = new_ref + rng.normal(0, 1.0, refs.shape)
    b4, f4 = rm.bound(w[:, 0], w[:, 1], lo, up, o, sel2, nodes, last_ref, again[1], gd, tol, 1e-9)
    slow4 = region_kernel_plain(*C2, last_ref, again[1], np.ones(n, bool), tol, 1e-9)
    assert b4.tobytes() == slow4[0].tobytes() and f4.tobytes() == slow4[3].tobytes()


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 100_000), k=st.integers(1, 12), orient=st.booleans(), snap=st.booleans(),
       general=st.booleans())
def test_sure_classification_is_classify_bit_for_bit(seed, k, orient, snap, general):
    """Issue 27: _accept (boxes, branch-free threshold passes, _classify only near a threshold) accepts
    exactly the candidates _classify accepts, with its masks, also points put exactly on and 1 ulp
    around the radii (``snap``) and nodes with droppable upper circles (``general``: _classify's path);
    and the slots of _pair_slots/_ref_slots are _node_candidates' points."""
    from skyloc.localize import certify as C

    rng = np.random.default_rng(seed)
    P, w, lo, up, o = _instance(rng, k, orient, outliers=min(k, int(rng.integers(0, 3))))
    if snap:
        w, lo, up = np.round(w), np.round(lo), np.round(up)
    circ, cb, _, lin, lb, _ = build_constraints(w[:, 0], w[:, 1], lo, up, o, np.arange(k)[None], 0.4)
    if general:
        cb = cb.copy()
        cb[0] = 11      # an upper bound that may be dropped
    ref = P + rng.normal(0, 0.5, 2)
    nc, nl = len(circ), len(lin)
    cap = C._capacity(nc, nl)
    X, Y, V, Cs, t, G, GI, out, amb, MK, K, KM, KI, _ = C._scratch(cap + 51 * nc, max(nc, 1))
    mf = C._pair_slots(circ, lin, Cs, X, Y, V)
    m = C._ref_slots(circ, ref[0], ref[1], X, Y, V, mf)
    cand = C._node_candidates(circ, lin, ref[0], ref[1])
    slots = np.column_stack([X[:m], Y[:m]])[V[:m]]
    key = lambda a: sorted(map(tuple, a.tolist()))  # noqa: E731
    assert key(slots) == key(cand)  # the same points (bit for bit), in another order
    # points on each circle's tolerance radius, and the floats just inside and outside
    tau = 1e-9
    phi = rng.uniform(0, 2 * np.pi, nc)
    rad = circ[:, 2] + np.where(circ[:, 3] > 0, 1, -1) * tau * (1 + circ[:, 2])
    on = np.column_stack([circ[:, 0] + rad * np.cos(phi), circ[:, 1] + rad * np.sin(phi)])
    # and where the boxes of _accept touch the discs: the normals of the 16-gon (_upper_box,
    # _upper_diagonals, _upper_skews)
    normals = np.arctan2(*np.array([[0, 1], [1, 0], [1, 1], [1, -1], [1, 2], [2, 1], [-1, 2], [-2, 1]]).T)
    ang = np.r_[normals, normals + np.pi]
    on = np.r_[on, (circ[:, None, :2] + rad[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], 1)[None]
                    ).reshape(-1, 2)]
    extra = np.r_[on, np.nextafter(on, np.inf), np.nextafter(on, -np.inf)]
    X[m:m + len(extra)], Y[m:m + len(extra)], V[m:m + len(extra)] = extra[:, 0], extra[:, 1], True
    m += len(extra)
    na = C._accept(X, Y, V, 0, m, circ, cb, lin, lb, tau, t, G, GI, out, amb, MK, K, KM, KI, 0)
    want = {}
    for c in range(m):
        if V[c]:
            o_, mk = C._classify(X[c], Y[c], circ, cb, lin, lb, tau)
            if o_:
                want[c] = mk
    assert dict(zip(KI[:na].tolist(), KM[:na].tolist())) == want
    assert all(K[e, 0] == X[KI[e]] and K[e, 1] == Y[KI[e]] for e in range(na))


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(0, 8), s=st.integers(1, 12), per_row=st.booleans())
def test_build_constraints_is_its_numpy_reference(seed, n, s, per_row):
    """Issue 27: build_constraints (its circles in one numba pass) gives build_constraints_reference's
    arrays, bit for bit: padding, ranges without a lower bound or a wedge, gamma_d per range or one."""
    from skyloc.localize.certify import build_constraints_reference

    rng = np.random.default_rng(seed)
    m = 40
    wx, wy = rng.uniform(-100, 100, (2, m))
    up = rng.uniform(1, 80, m)
    low = np.where(rng.random(m) < 0.3, 0.0, up - rng.uniform(0, 3, m))
    o = np.where(rng.random(m) < 0.5, -1, rng.integers(0, 6, m))
    sel = np.where(rng.random((n, s)) < 0.25, -1, rng.integers(0, m, (n, s)))
    gd = rng.uniform(0, 1, m) if per_row else 0.4
    fast = build_constraints(wx, wy, low, up, o, sel, gd)
    slow = build_constraints_reference(wx, wy, low, up, o, sel, gd)
    for a, b in zip(fast, slow):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
