"""The fused per-row kernels of ``localize_records`` equal the numpy functions they replace, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import skyloc.localize.solve as solve
from skyloc.localize import LocalizeOptions
from skyloc.localize.rangelog import RECORD_DTYPE

#: A log's records without the per-row precision columns (a record array of another reader).
NO_GAMMA = np.dtype([(f, RECORD_DTYPE[f]) for f in RECORD_DTYPE.names if f not in ("gamma_d", "gamma_h")])


def same_bits(a, b) -> bool:
    """Equal arrays, NaN where NaN, and the same sign on every zero."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind != "f":
        return bool(np.array_equal(a, b))
    return bool(np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b)))


finite = st.floats(-1e4, 1e4, allow_nan=False)
wild = st.one_of(finite, st.sampled_from([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-300, 1e200]))
gamma = st.one_of(st.floats(0, 5), st.just(np.nan), st.just(-0.0))


@st.composite
def batches(draw):
    m = draw(st.integers(0, 40))
    dtype = RECORD_DTYPE if draw(st.booleans()) else NO_GAMMA
    rec = np.zeros(m, dtype)
    # z and the slant: ordinary flights, impossible ranges (s' + eps_s < z), and wild values
    rec["z"] = draw(st.lists(st.one_of(st.floats(-5, 200), wild), min_size=m, max_size=m))
    rec["range"] = draw(st.lists(st.one_of(st.floats(0, 400), wild), min_size=m, max_size=m))
    rec["x"] = draw(st.lists(finite, min_size=m, max_size=m))
    rec["y"] = draw(st.lists(finite, min_size=m, max_size=m))
    rec["orientation"] = draw(st.lists(st.integers(-1, 5), min_size=m, max_size=m))
    if dtype is RECORD_DTYPE:
        rec["gamma_d"] = draw(st.lists(gamma, min_size=m, max_size=m))
        rec["gamma_h"] = draw(st.lists(gamma, min_size=m, max_size=m))
    opts = LocalizeOptions(eps_s=draw(st.floats(1e-3, 5)), gamma_d=draw(st.floats(0, 3)),
                           gamma_h=draw(st.floats(0, 3)), node_height_max=draw(st.floats(0, 10)))
    if draw(st.booleans()):  # over relief (opts.ground): a_max per row
        a_max = np.asarray(draw(st.lists(st.floats(0, 60), min_size=m, max_size=m)), float)
    else:
        a_max = opts.node_height_max
    return rec, opts, a_max


@settings(max_examples=300)
@given(batches())
def test_row_columns_kernel_equals_numpy_functions(batch):
    rec, opts, a_max = batch
    got = solve.row_columns(rec, opts, a_max)
    with np.errstate(all="ignore"):  # the wild values overflow in numpy as in the kernel
        ref = solve.row_columns_reference(rec, opts, a_max)
    for name, a, b in zip(solve._Rows._fields, got, ref):
        assert same_bits(a, b), name
        assert a.flags.c_contiguous, name


def test_row_columns_on_a_flight_with_impossible_ranges():
    rng = np.random.default_rng(5)
    m = 20_000
    rec = np.zeros(m, RECORD_DTYPE)
    rec["x"], rec["y"] = rng.uniform(-300, 300, (2, m))
    rec["z"] = rng.uniform(5, 40, m)
    rec["range"] = rng.uniform(0, 250, m)   # many below z: impossible, or with no lower bound
    rec["orientation"] = rng.integers(-1, 6, m)
    rec["gamma_d"] = np.where(rng.random(m) < 0.5, np.nan, rng.uniform(0, 2, m))
    rec["gamma_h"] = np.where(rng.random(m) < 0.5, np.nan, rng.uniform(0, 2, m))
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    for a_max in (opts.node_height_max, rng.uniform(0, 30, m)):
        got = solve.row_columns(rec, opts, a_max)
        ref = solve.row_columns_reference(rec, opts, a_max)
        assert (~got.possible).sum() > 100 and (got.low == 0).sum() > 100
        assert all(same_bits(a, b) for a, b in zip(got, ref))


@settings(max_examples=200)
@given(st.lists(st.integers(0, 12), min_size=1, max_size=12).filter(sum), st.data())  # a batch has rows
def test_residual_rms_kernel_equals_bincounts(k, data):
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    n, m = len(k), int(offsets[-1])
    pos = np.array(data.draw(st.lists(st.one_of(finite, st.just(np.nan)), min_size=2 * n, max_size=2 * n)),
                   float).reshape(n, 2)
    col = st.lists(finite, min_size=m, max_size=m)
    wx, wy, ground = (np.asarray(data.draw(col), float) for _ in range(3))
    used = np.asarray(data.draw(st.lists(st.booleans(), min_size=m, max_size=m)), bool)
    got = solve.residual_rms(offsets, pos, wx, wy, ground, used)
    ref = solve.residual_rms_reference(offsets, pos, wx, wy, ground, used)
    assert same_bits(got[0], ref[0]) and same_bits(got[1], ref[1])


def test_residual_rms_on_many_nodes():
    rng = np.random.default_rng(9)
    k = rng.integers(0, 400, 2000)
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    m = int(offsets[-1])
    pos = rng.uniform(-500, 500, (len(k), 2))
    pos[::17] = np.nan
    wx, wy = rng.uniform(-500, 500, (2, m))
    ground = rng.uniform(0, 600, m)
    used = rng.random(m) < 0.9
    got = solve.residual_rms(offsets, pos, wx, wy, ground, used)
    ref = solve.residual_rms_reference(offsets, pos, wx, wy, ground, used)
    assert np.isnan(got[1]).sum() >= len(k) // 17
    assert same_bits(got[0], ref[0]) and same_bits(got[1], ref[1])


def _triple_instance(rng, n, s, m, ties):
    wx, wy = rng.uniform(-80, 80, m), rng.uniform(-80, 80, m)
    if ties:  # waypoints on a coarse grid: equal angles, equal distances, a node right on a waypoint
        wx, wy = np.round(wx / 40) * 40, np.round(wy / 40) * 40
    sel = rng.permutation(m)[:n * s].reshape(n, s)
    sel[::5, s - 3:] = -1
    keep = (sel >= 0) & (rng.random((n, s)) < 0.85)
    ref = rng.uniform(-20, 20, (n, 2))
    ref[::7] = 0.0
    z = rng.choice([0.0, 15.0, 40.0], m) if ties else rng.uniform(0, 60, m)
    return ref, sel, keep, wx, wy, z


def _precisions(rng, m, kind):
    """gd, gh as best_triples takes them: None (the options), or one value per range (some 0, ties)."""
    if kind == 0:
        return None, None
    return np.round(rng.uniform(0, 1, m), kind), np.round(rng.uniform(0, 1, m), kind)


def test_fused_triple_search_equals_numpy_and_the_kernel():
    rng = np.random.default_rng(4)
    for trial in range(8):
        ties = trial % 2 == 1
        ref, sel, keep, wx, wy, z = _triple_instance(rng, 300, 16, 300 * 16 + 7, ties)
        opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
        gd, gh = _precisions(rng, len(wx), trial % 3)
        got = solve.best_triples(ref, sel, keep, wx, wy, z, opts, gd, gh)
        with np.errstate(all="ignore"):
            ref_ = solve.best_triples_numpy(ref, sel, keep, wx, wy, z, opts, gd, gh)
        assert (got[0][:, 0] >= 0).sum() > 200
        assert all(same_bits(a, b) for a, b in zip(got, ref_))


@settings(max_examples=150)
@given(st.integers(0, 2**32 - 1), st.integers(1, 20), st.integers(3, 12), st.booleans(), st.integers(0, 2),
       st.sampled_from([0.0, 0.3, 1.0]))
def test_fused_triple_search_equals_numpy_hypothesis(seed, n, s, ties, kind, gamma):
    rng = np.random.default_rng(seed)
    ref, sel, keep, wx, wy, z = _triple_instance(rng, n, s, n * s, ties)
    opts = LocalizeOptions(eps_s=0.1, gamma_d=gamma, gamma_h=gamma)
    gd, gh = _precisions(rng, len(wx), kind)
    got = solve.best_triples(ref, sel, keep, wx, wy, z, opts, gd, gh)
    with np.errstate(all="ignore"):
        ref_ = solve.best_triples_numpy(ref, sel, keep, wx, wy, z, opts, gd, gh)
    assert all(same_bits(a, b) for a, b in zip(got, ref_))


def _starts(node):
    return np.flatnonzero(np.r_[True, node[1:] != node[:-1]]) if len(node) else np.zeros(0, np.int64)


def test_records_in_order_are_not_sorted_again():
    rng = np.random.default_rng(1)
    for m in (0, 1, 2, 500, 5000):
        r = np.zeros(m, RECORD_DTYPE)
        r["line"] = np.cumsum(rng.integers(1, 3, m))
        r["node"] = np.sort(rng.integers(0, 3000, m))   # a log written node by node (runs of 1 to many)
        start = solve._node_runs(r)
        assert start is not None and np.array_equal(start, _starts(r["node"]))
        assert np.array_equal(solve._by_node_then_line(r), np.arange(m))
    for broken in ("node", "line"):
        s = r.copy()
        s[broken][[10, 11]] = s[broken][[11, 10]] if s[broken][10] != s[broken][11] else (s[broken][11] + 1, 0)
        assert solve._node_runs(s) is None
        assert np.array_equal(solve._node_runs(s, check=False), _starts(s["node"]))
    s = r.copy()
    s["line"][5] = s["line"][4]   # equal lines: the general sort decides
    assert solve._node_runs(s) is None


def test_records_in_any_order_give_the_same_results():
    rng = np.random.default_rng(6)
    nodes = rng.uniform(0, 200, (30, 2))
    wp = np.stack(np.meshgrid(np.arange(0, 201, 40.0), np.arange(0, 201, 40.0)), -1).reshape(-1, 2)
    node = np.repeat(np.arange(30), len(wp)).astype(np.int32)
    w = np.tile(wp, (30, 1))
    rec = np.zeros(len(node), RECORD_DTYPE)
    rec["line"], rec["node"] = np.arange(len(node)) + 2, node
    rec["x"], rec["y"], rec["z"] = w[:, 0], w[:, 1], 15.0
    d = np.hypot(*(w - nodes[node]).T)
    rec["range"] = np.hypot(d, 14.0) + rng.uniform(-0.1, 0.1, len(d)) + np.where(rng.random(len(d)) < 0.05, 9.0, 0)
    rec["orientation"], rec["quality"], rec["gamma_d"], rec["gamma_h"] = -1, np.nan, np.nan, np.nan
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    names = [f"n{i}" for i in range(30)]
    assert solve._node_runs(rec) is not None
    in_order = solve.localize_records(rec, opts, names)
    shuffled = solve.localize_records(rec[rng.permutation(len(rec))], opts, names)
    assert sum(r["x"] is not None for r in in_order) >= 25 and sum(r["outliers"] for r in in_order) > 10
    assert shuffled == in_order
