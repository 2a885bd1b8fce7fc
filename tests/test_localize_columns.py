"""The result dicts made from a worker's columns equal the per-node reference loop, bit for bit.

A pool worker sends each bucket's results as :class:`~skyloc.localize.solve._Columns` (arrays) and
the caller makes the dicts (``columns_dicts``); the dicts must be exactly those of
``node_dicts_reference``: the same keys in the same order, the same types (lists stay lists), the
same float bits (NaN, signed zeros).
"""

import gc
import math
import pickle
import struct

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import skyloc.localize.solve as solve
from skyloc.localize import LocalizeOptions
from skyloc.reasons import Reason


def same(a, b) -> bool:
    """``a == b`` with the same types all the way down, keys in the same order and floats bit for bit."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    return a == b


def test_same_tells_types_order_and_bits_apart():
    assert same([{"a": 1.0, "b": [1]}], [{"a": 1.0, "b": [1]}]) and same(math.nan, math.nan)
    assert not same(0.0, -0.0) and not same([1], (1,)) and not same({"a": 1, "b": 2}, {"b": 2, "a": 1})
    assert not same(1, 1.0) and not same(1, True)


wild = st.one_of(st.floats(-1e4, 1e4), st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300]))


@st.composite
def outs(draw):
    """A random batch's per-node results (:class:`~skyloc.localize.solve._Out`), every optional part drawn."""
    n = draw(st.integers(1, 25))
    k = np.asarray(draw(st.lists(st.integers(1, 7), min_size=n, max_size=n)), np.int64)
    m = int(k.sum())
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)

    def floats(size, elements=wild):
        return np.asarray(draw(st.lists(elements, min_size=size, max_size=size)), float)

    def bools(size):
        return np.asarray(draw(st.lists(st.booleans(), min_size=size, max_size=size)), bool)

    ids = np.sort(np.asarray(draw(st.lists(st.integers(0, 60), min_size=n, max_size=n, unique=True)), np.int64))
    reason = np.asarray(draw(st.lists(st.sampled_from([int(r) for r in Reason]), min_size=n, max_size=n)), np.int64)
    loc = reason == Reason.LOCALIZED
    s = draw(st.integers(1, 6))
    sel = np.asarray(draw(st.lists(st.integers(-1, m - 1), min_size=n * s, max_size=n * s)), np.int64).reshape(n, s)
    trip = np.asarray(draw(st.lists(st.integers(0, m - 1), min_size=3 * n, max_size=3 * n)), np.int64).reshape(n, 3)
    trip[~bools(n)] = -1
    why = {j: f"why {j}" for j in draw(st.sets(st.integers(0, n - 1)))}
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.3, gamma_h=0.1, precision=draw(st.one_of(st.none(), st.floats(0.9, 5))))
    secure = ls_pos = None
    if draw(st.booleans()):
        secure = [{"accepted": bool(a), "verdict": "v", "bound_m": b} for a, b in zip(bools(n), floats(n))]
        ls_pos = floats(2 * n).reshape(n, 2)
        ls_pos[bools(n)] = math.nan
    names = [f"n{i}" for i in range(61)] if draw(st.booleans()) else None
    n_used = np.asarray(draw(st.lists(st.integers(0, 9), min_size=n, max_size=n)), np.int64)
    return solve._Out(
        ids=ids, names=names, k=k, offsets=offsets, line=np.asarray(draw(st.lists(
            st.integers(2, 10**12), min_size=m, max_size=m)), np.int64),
        wx=floats(m), wy=floats(m), z=floats(m, st.floats(-5, 200)), reason=reason, why=why, is_out=bools(m),
        loc=loc, pos=floats(2 * n).reshape(n, 2), bound=floats(n), n_used=n_used, rms=floats(n), sel=sel,
        keep_s=bools(n * s).reshape(n, s),
        trip=trip, beta=floats(n), tdmin=floats(n), eq39=floats(n), edmax=floats(n), secure=secure, opts=opts,
        ls_pos=ls_pos)


@settings(max_examples=200, deadline=None)
@given(outs(), st.data())
def test_dicts_from_columns_equal_the_per_node_reference(o, data):
    with np.errstate(all="ignore"):  # wild values in implied_d_min, as in the reference
        ref = solve.node_dicts_reference(o)
        cols = solve.node_columns(o)
    assert same(solve.node_dicts(o), ref)
    sent = pickle.loads(pickle.dumps(cols, pickle.HIGHEST_PROTOCOL))  # as a pool worker sends them
    assert same(solve.columns_dicts(sent, o.names), ref)
    # the columns of some nodes alone give those nodes' dicts (what a worker's re-check reads)
    idx = sorted(data.draw(st.sets(st.integers(0, len(ref) - 1))))
    assert same(solve.columns_dicts(solve._take_columns(cols, idx), o.names), [ref[j] for j in idx])
    lazy = solve._lazy_dicts(cols, o.names)
    assert same([d["x"] for d in lazy], [d["x"] for d in ref])
    for j in idx:
        assert all(same(lazy[j][key], value) for key, value in ref[j].items())


def test_no_node_gives_no_dict_and_the_collector_is_left_as_it_was():
    was = gc.isenabled()
    try:
        for on in (True, False):
            gc.enable() if on else gc.disable()
            assert solve.columns_dicts(solve._EMPTY, ["a"]) == []
            assert gc.isenabled() == on
    finally:
        gc.enable() if was else gc.disable()
