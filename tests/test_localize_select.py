"""The certification pass's in-place selection against the gathered one and the numpy reference, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.localize import solve
from skyloc.localize.outliers import (
    _key_bin,
    _key_bin_fast,
    select_certifying,
    select_certifying_reference,
    select_certifying_rows,
)


def _gathered(select, offsets, nodes, is_out, wx, wy, low, up, g, ref, pb, ol):
    """What ``_certify_pass`` did before: gather the live rows of ``nodes``, select, map back."""
    k = offsets[nodes + 1] - offsets[nodes]
    rows = np.concatenate([np.arange(offsets[j], offsets[j + 1]) for j in nodes]) if len(nodes) else np.zeros(0, int)
    local = np.repeat(np.arange(len(nodes)), k)
    live = ~is_out[rows]
    rl, local = rows[live], local[live]
    if not rl.size:  # (the reference's gathers need a row)
        return np.full((len(nodes), 12 * pb + ol), -1, np.int64)
    with np.errstate(invalid="ignore"):  # infinite upper bounds (the reference's keys)
        s = select(local, wx[rl], wy[rl], low[rl], up[rl], g[rl], ref, pb, ol)
    return np.where(s >= 0, rl[np.maximum(s, 0)], -1)


@st.composite
def _batches(draw):
    n = draw(st.integers(1, 7))
    k = np.array(draw(st.lists(st.integers(0, 25), min_size=n, max_size=n)), np.int64)
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    m = int(offsets[-1])
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    grid = draw(st.sampled_from([1.0, 5.0, 0.0]))  # waypoints on a coarse grid: ties of keys and of directions
    wx, wy = rng.uniform(-40, 40, m), rng.uniform(-40, 40, m)
    if grid:
        wx, wy = np.round(wx / grid) * grid, np.round(wy / grid) * grid
    low = np.round(rng.uniform(0, 50, m), int(draw(st.integers(0, 3))))
    up = low + np.round(rng.uniform(0, 2, m), 1)
    up[rng.random(m) < draw(st.sampled_from([0.0, 0.1, 0.5]))] = np.inf  # infinite keys
    g = (low + up) / 2 + rng.normal(0, 0.3, m)
    g[~np.isfinite(g)] = low[~np.isfinite(g)]
    is_out = rng.random(m) < draw(st.sampled_from([0.0, 0.2, 0.7, 1.0]))  # dead rows
    ref = np.round(rng.uniform(-40, 40, (n, 2)))
    on = np.flatnonzero((rng.random(n) < 0.2) & (k > 0))
    ref[on, 0], ref[on, 1] = wx[offsets[on]], wy[offsets[on]]  # on a waypoint: dx = dy = 0
    if draw(st.booleans()):  # every key the same (width 1, no excess): ties in every bin and off-line score
        node = np.repeat(np.arange(n), k)
        low = np.round(low)
        up, g = low + 1.0, np.hypot(ref[node, 0] - wx, ref[node, 1] - wy)
    nodes = np.flatnonzero(rng.random(n) < 0.8)
    ref = ref[nodes]
    pb = draw(st.integers(1, 3))
    ol = draw(st.sampled_from([0, 1, 4]))
    return offsets, nodes, is_out, wx, wy, low, up, g, ref, pb, ol


@settings(max_examples=400, deadline=None)
@given(_batches())
def test_in_place_selection_equals_the_gathered_selection_and_its_reference(batch):
    offsets, nodes, is_out, wx, wy, low, up, g, ref, pb, ol = batch
    got = select_certifying_rows(offsets, nodes, is_out, wx, wy, low, up, g, ref, pb, ol)
    assert got.shape == (len(nodes), 12 * pb + ol) and got.dtype == np.int64
    np.testing.assert_array_equal(got, _gathered(select_certifying, *batch))
    np.testing.assert_array_equal(got, _gathered(select_certifying_reference, *batch))
    assert not is_out[got[got >= 0]].any()


def test_in_place_selection_on_a_large_batch():
    rng = np.random.default_rng(5)
    n = 400
    k = rng.integers(0, 120, n)
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    m = int(offsets[-1])
    wx, wy = np.round(rng.uniform(-100, 100, m)), rng.uniform(-100, 100, m)
    low = rng.uniform(0, 80, m)
    up = low + rng.uniform(0, 2, m)
    up[::37] = np.inf
    g = (low + up) / 2 + rng.normal(0, 0.5, m)
    g[::37] = low[::37]
    is_out = rng.random(m) < 0.1
    nodes = np.flatnonzero(rng.random(n) < 0.9)
    ref = rng.uniform(-60, 60, (len(nodes), 2))
    for pb, ol in ((1, 4), (2, 3), (1, 0)):
        batch = (offsets, nodes, is_out, wx, wy, low, up, g, ref, pb, ol)
        got = select_certifying_rows(*batch)
        assert (got >= 0).sum() > 5 * len(nodes)
        np.testing.assert_array_equal(got, _gathered(select_certifying, *batch))


_finite = st.floats(-1e3, 1e3, allow_nan=False)
_any = st.one_of(_finite, st.sampled_from([0.0, -0.0, np.inf, -np.inf, np.nan, 1e-160, 1e200]))


@settings(max_examples=3000, deadline=None)
@given(rx=_finite, ry=_finite, r=st.one_of(st.floats(0.0, 300.0), st.sampled_from([0.0, 1e-300, 1e-155, 1e155])),
       sector=st.integers(-1, 12), eps=st.sampled_from([0.0, 1e-16, -1e-16, 1e-13, -1e-13, 1e-10, -1e-10, 1e-8, -1e-8,
                                                        0.3, -0.2]),
       lo=st.one_of(st.floats(0.0, 300.0), _any), width=st.one_of(st.floats(0.0, 3.0), _any),
       gap=st.sampled_from([0.0, 1e-15, -1e-15, 1e-11, -1e-11, 1e-7, -1e-7, 0.4, -0.3]), side=st.sampled_from([1, -1]),
       g_raw=st.one_of(st.none(), _any))
def test_fast_key_and_bin_are_the_exact_ones_wherever_sure(rx, ry, r, sector, eps, lo, width, gap, side, g_raw):
    """Directions on and a hair off the bin boundaries, distances a hair inside and outside the clamp."""
    ang = sector * np.pi / 6 + eps
    x, y = rx - r * np.cos(ang), ry - r * np.sin(ang)
    with np.errstate(invalid="ignore", over="ignore"):
        dist = float(np.hypot(rx - x, ry - y))
        up = lo + width
        g = g_raw if g_raw is not None else dist + side * (width / 2 + gap)
    q, v, bin_sure, key_sure = _key_bin_fast(rx, ry, x, y, lo, up, g)
    want = _key_bin(rx, ry, x, y, lo, up, g)
    assert (not bin_sure or q == want[0]) and (not key_sure or v == want[1])


def test_fast_key_and_bin_are_sure_for_most_ranges_and_exact_there():
    rng = np.random.default_rng(3)
    m = 20_000
    rx, ry = rng.uniform(-1e3, 1e3, (2, m))
    ang = rng.uniform(0, 2 * np.pi, m)
    ang[::5] = np.pi / 6 * rng.integers(0, 12, len(ang[::5])) + rng.normal(0, 1e-9, len(ang[::5]))  # near boundaries
    r = rng.uniform(0, 150, m)
    x, y = rx - r * np.cos(ang), ry - r * np.sin(ang)
    lo = rng.uniform(0, 150, m)
    up = lo + rng.uniform(0, 2, m)
    g = r + rng.normal(0, 0.5, m)
    edge = np.hypot(rx - x, ry - y) + (up - lo) / 2.0  # the clamp's edge, to the last bit (libm's hypot)
    g[1::3] = np.nextafter(edge, np.where(rng.random(m) < 0.5, np.inf, -np.inf))[1::3]
    g[2::9] = edge[2::9]
    got = [_key_bin_fast(*a) for a in zip(rx, ry, x, y, lo, up, g)]
    bin_sure, key_sure = np.array([s[2:] for s in got]).T
    assert 0.7 < bin_sure.mean() < 0.99 and 0.3 < key_sure.mean() < 0.99
    for t in range(m):
        want = _key_bin(rx[t], ry[t], x[t], y[t], lo[t], up[t], g[t])
        assert (not bin_sure[t] or got[t][0] == want[0]) and (not key_sure[t] or got[t][1] == want[1])


@settings(max_examples=400, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), gap=st.sampled_from([0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-8, -1e-8, 0.5]),
       b=st.one_of(st.floats(0.0, 5.0), st.sampled_from([0.0, np.inf, np.nan])),
       special=st.sampled_from([None, 0.0, np.inf, np.nan, 1e-200]))
def test_long_rows_kernel_equals_its_reference_a_hair_from_the_bounds(seed, gap, b, special):
    """Lower and upper bounds placed a hair (gap) from dist + B and dist - B: the fast test must defer."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    k = rng.integers(0, 30, n)
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    m = int(offsets[-1])
    est = np.round(rng.uniform(-50, 50, (n, 2)), 1)
    node = np.repeat(np.arange(n), k)
    wx, wy = est[node, 0] + rng.uniform(-80, 80, m), est[node, 1] + rng.uniform(-80, 80, m)
    if special is not None and m:
        wx[rng.integers(0, m)] = special if special != 1e-200 else est[node[0], 0] + special
    bnd = np.full(n, b)
    bnd[rng.random(n) < 0.3] = rng.uniform(0, 2)
    with np.errstate(invalid="ignore"):
        dist = np.hypot(est[node, 0] - wx, est[node, 1] - wy)
        up = rng.uniform(0, 200, m)
        low = up - rng.uniform(0, 3, m)
        at_low, at_up = rng.random(m) < 0.4, rng.random(m) < 0.4
        low[at_low] = (dist + bnd[node])[at_low] * (1 + 1e-6) + 1e-6 + gap  # ~ dist + B = low - slack
        up[at_up] = (dist - bnd[node])[at_up] * (1 - 1e-6) - 1e-6 + gap  # ~ dist - B = up + slack
    good = np.flatnonzero(rng.random(n) < 0.8)
    in_s, is_out = rng.random(m) < 0.1, rng.random(m) < 0.1
    with np.errstate(invalid="ignore"):
        a = solve._provably_long_rows(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up)
        r = solve._provably_long_rows_reference(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up)
    assert np.array_equal(a[0], r[0]) and np.array_equal(a[1], r[1])


def test_long_rows_kernel_on_the_bounds_to_the_last_bit():
    """L - slack and U + slack equal to dist + B and dist - B, or one ulp off (slack 0): sqrt is not hypot there."""
    rng = np.random.default_rng(9)
    n, k = 200, 50
    offsets = np.arange(0, n * k + 1, k, dtype=np.int64)
    node = np.repeat(np.arange(n), k)
    est = rng.uniform(-500, 500, (n, 2))
    wx, wy = est[node, 0] + rng.normal(0, 80, n * k), est[node, 1] + rng.normal(0, 80, n * k)
    bnd = rng.uniform(0, 2, n)
    dist = np.hypot(est[node, 0] - wx, est[node, 1] - wy)  # numpy's hypot is libm's, as numba's math.hypot
    step = rng.integers(-1, 2, (2, n * k))  # one ulp down, on, one ulp up
    to = np.where(step > 0, np.inf, -np.inf)
    low = np.where(step[0] == 0, dist + bnd[node], np.nextafter(dist + bnd[node], to[0]))
    up = np.where(step[1] == 0, dist - bnd[node], np.nextafter(dist - bnd[node], to[1]))
    far = rng.random(n * k) < 0.97
    up[far] = low[far] + 1.0  # most rows far from too short
    good = np.arange(n)
    none = np.zeros(n * k, bool)
    long_, short = solve._long_rows_kernel(offsets, good, none, none, est, bnd, wx, wy, low, up, 0.0)
    assert np.array_equal(long_, dist + bnd[node] < low)
    assert np.array_equal(short, np.bincount(node, weights=dist - bnd[node] > up, minlength=n) > 0)
    assert 0 < long_.mean() < 0.5 and 0 < short.mean() < 1


@settings(max_examples=300, deadline=None)
@given(k=st.lists(st.integers(0, 6), min_size=1, max_size=12), data=st.data())
def test_sub_csr_equals_the_concatenated_runs(k, data):
    """Any node list (consecutive runs take the range shortcut, others the general repeat)."""
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    n = len(k)
    a = data.draw(st.integers(0, n - 1))
    nodes = np.array(data.draw(st.one_of(st.just(list(range(a, data.draw(st.integers(a, n))))),
                                         st.lists(st.integers(0, n - 1), max_size=8))), np.int64)
    off, rows = solve._sub_csr(offsets, nodes)
    want = [np.arange(offsets[j], offsets[j + 1]) for j in nodes]
    assert np.array_equal(off, np.r_[0, np.cumsum([len(w) for w in want])])
    assert rows.dtype == np.int64 and np.array_equal(rows, np.concatenate(want) if want else np.zeros(0))
