"""The fused kernel (split evaluation, rows read through indices) is bit for bit its previous form.

``trilaterate_csr`` / ``trilaterate_rows`` / ``solve_node`` against ``trilaterate_csr_reference`` /
``solve_node_reference`` (the kernel as it was: one pass over a node's rows per evaluation), on
ragged nodes with NaN and infinite ranges, too few rows, anchors on a line (with and without a side
hint), repeated anchors, nodes exactly on an anchor (rho = 0 at the solution) and rows left out by a
``skip`` mask.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.exceptions import ParameterError
from skyloc.model import trilateration as tri
from skyloc.model.kernels import serial_kernels_here

FIELDS = ("position", "residual", "status", "iterations")


def _assert_bits(a, b):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape, f
        assert x.tobytes() == y.tobytes(), f      # bit for bit (NaN payloads and signed zeros too)


@st.composite
def _node(draw):
    """One node's anchors, ranges and hint: exact, noisy, unusable, collinear or degenerate."""
    k = draw(st.integers(0, 9))
    kind = draw(st.sampled_from(["plain", "line", "repeat", "on_anchor", "big"]))
    grid = st.integers(-6, 6)
    px, py = draw(grid), draw(grid)
    if kind == "line":      # collinear anchors: COLLINEAR unless hinted
        sx, sy = draw(st.sampled_from([(1, 0), (0, 1), (1, 1), (2, -1)]))
        t = np.array([draw(grid) for _ in range(k)], float)
        a = np.column_stack([sx * t, sy * t]) * 10.0
    elif kind == "repeat":  # few distinct anchors
        pts = [(draw(grid), draw(grid)) for _ in range(2)]
        a = np.array([pts[draw(st.integers(0, 1))] for _ in range(k)], float).reshape(k, 2) * 10.0
    else:
        a = np.array([(draw(grid), draw(grid)) for _ in range(k)], float).reshape(k, 2) * 10.0
    if kind == "on_anchor" and k:
        px, py = a[0] / 10.0
    if kind == "big":       # UTM-sized coordinates
        a = a + [512_345.0, 4_987_654.0]
        px, py = px + 51_234.5, py + 498_765.4
    d = np.hypot(a[:, 0] - 10.0 * px, a[:, 1] - 10.0 * py)
    noise = draw(st.sampled_from([0.0, 0.0, 0.5, 5.0]))
    if noise:
        d = d + noise * np.array([draw(st.floats(-1, 1)) for _ in range(k)])
    for i in range(k):      # unusable ranges, skipped by the kernel
        d[i] = draw(st.sampled_from([d[i]] * 6 + [math.nan, math.inf, -math.inf]))
    hint = draw(st.sampled_from([(math.nan, math.nan), (10.0 * px + 3.0, 10.0 * py - 2.0),
                                 (10.0 * px + 3.0, math.nan)]))
    return a, d, hint


def _csr(nodes):
    a = np.concatenate([n[0] for n in nodes]).reshape(-1, 2)
    d = np.concatenate([n[1] for n in nodes])
    off = np.r_[0, np.cumsum([len(n[1]) for n in nodes])].astype(np.int64)
    return a, d, off, np.array([n[2] for n in nodes], float).reshape(-1, 2)


@settings(max_examples=300, deadline=None)
@given(st.lists(_node(), min_size=1, max_size=12), st.booleans(), st.randoms(use_true_random=False))
def test_kernel_bit_identical_to_reference(nodes, hinted, rnd):
    a, d, off, hint = _csr(nodes)
    x0 = hint if hinted else None
    ref = tri.trilaterate_csr_reference(a, d, off, x0=x0)
    _assert_bits(tri.trilaterate_csr(a, d, off, x0=x0), ref)
    # the same nodes as rows of shuffled columns, read through the indices
    perm = np.arange(len(d))
    rnd.shuffle(perm)
    cols = np.empty_like(a)
    dcol = np.empty_like(d)
    cols[perm], dcol[perm] = a, d
    _assert_bits(tri.trilaterate_rows(cols[:, 0], cols[:, 1], dcol, perm, off, x0=x0), ref)
    # rows left out by a mask (a log's outliers) are as unusable ranges to the previous kernel
    out = np.array([rnd.random() < 0.2 for _ in range(len(d))], bool)
    skip = np.empty_like(out)
    skip[perm] = out
    _assert_bits(tri.trilaterate_rows(cols[:, 0], cols[:, 1], dcol, perm, off, x0=x0, skip=skip),
                 tri.trilaterate_csr_reference(a, np.where(out, np.nan, d), off, x0=x0))
    # the one-node solver the fused mission kernel calls
    tri.KERNELS.ensure()
    tri.REFERENCE_KERNELS.ensure()
    for j in range(len(nodes)):
        hx, hy = hint[j] if hinted else (math.nan, math.nan)
        got = tri.solve_node(a, d, off[j], off[j + 1], hx, hy, tri.MAX_ITER, tri.TOL)
        want = tri.solve_node_reference(a, d, off[j], off[j + 1], hx, hy, tri.MAX_ITER, tri.TOL)
        assert np.array(got, float).tobytes() == np.array(want, float).tobytes()


@pytest.mark.parametrize("serial", [True, False])
def test_many_nodes_serial_and_parallel_match_reference(serial):
    """Above PARALLEL_MIN_NODES (the parallel kernel unless serial), ragged random nodes."""
    rng = np.random.default_rng(7)
    n = tri.PARALLEL_MIN_NODES + 100
    k = rng.integers(0, 40, n)
    off = np.r_[0, np.cumsum(k)].astype(np.int64)
    a = rng.uniform(0, 400, (off[-1], 2))
    p = np.repeat(rng.uniform(0, 400, (n, 2)), k, axis=0)
    d = np.hypot(*(a - p).T) + rng.normal(0, 0.3, off[-1])
    d[rng.random(off[-1]) < 0.05] = np.nan
    rows = rng.permutation(off[-1])
    cols, dcol = np.empty_like(a), np.empty_like(d)
    cols[rows], dcol[rows] = a, d
    serial_kernels_here(serial)
    try:
        ref = tri.trilaterate_csr_reference(a, d, off)
        _assert_bits(tri.trilaterate_csr(a, d, off), ref)
        _assert_bits(tri.trilaterate_rows(cols[:, 0], cols[:, 1], dcol, rows, off), ref)
        out = rng.random(off[-1]) < 0.1
        skip = np.empty_like(out)
        skip[rows] = out
        _assert_bits(tri.trilaterate_rows(cols[:, 0], cols[:, 1], dcol, rows, off, skip=skip),
                     tri.trilaterate_csr_reference(a, np.where(out, np.nan, d), off))
    finally:
        serial_kernels_here(False)


def test_rows_checks_its_arguments():
    x = np.zeros(4)
    with pytest.raises(ParameterError, match="rows must index"):
        tri.trilaterate_rows(x, x, x, np.array([0, 1, 4]), [0, 3])
    with pytest.raises(ParameterError, match="offsets"):
        tri.trilaterate_rows(x, x, x, np.array([0, 1, 2]), [0, 2])
    with pytest.raises(ParameterError, match="skip"):
        tri.trilaterate_rows(x, x, x, np.array([0, 1, 2]), [0, 3], skip=np.zeros(3, bool))
    with pytest.raises(ParameterError, match="columns"):
        tri.trilaterate_rows(x, x[:3], x, np.array([0]), [0, 1])
    empty = tri.trilaterate_rows(x, x, x, np.zeros(0, np.int64), [0, 0, 0])
    assert (empty.status == tri.TOO_FEW).all()


@pytest.mark.parametrize("fused", [True, False])
def test_solve_least_squares_rows_and_skip_are_the_gathered_solve(monkeypatch, fused):
    """localize's caller: columns + rows + skip give the bytes of the gathered, outlier-free solve.

    Without the fused kernel (``fused=False``: ``trilaterate_rows`` missing) the padded fallback runs.
    """
    from skyloc.localize.solve import solve_least_squares

    rng = np.random.default_rng(11)
    n, m = 400, 30_000
    wx, wy = rng.uniform(0, 300, m), rng.uniform(0, 300, m)
    ground = rng.uniform(5, 200, m)
    ground[rng.random(m) < 0.02] = np.nan
    k = rng.integers(0, 25, n)
    off = np.r_[0, np.cumsum(k)].astype(np.int64)
    rows = rng.integers(0, m, off[-1])
    skip = rng.random(m) < 0.2
    hint = np.full((n, 2), np.nan)
    keep = ~skip[rows]
    kept_off = np.r_[0, np.cumsum(np.bincount(np.repeat(np.arange(n), k)[keep], minlength=n))].astype(np.int64)
    r = rows[keep]
    want = tri.trilaterate_csr_reference(np.column_stack([wx[r], wy[r]]), ground[r], kept_off, x0=hint)
    if not fused:
        monkeypatch.delattr(tri, "trilaterate_rows")
    pos, status, resid = solve_least_squares(wx, wy, ground, off, hint, rows=rows, skip=skip)
    assert pos.tobytes() == want.position.tobytes()
    assert status.tobytes() == want.status.tobytes()
    assert resid.tobytes() == want.residual.tobytes()
