"""Duplicate rows: the record kernel of ``find_duplicates`` against its sort oracle, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.localize import read_range_log
from skyloc.localize.rangelog import (
    RECORD_DTYPE,
    _record_hashes,
    _row_hash,
    find_duplicates,
    find_duplicates_reference,
)

_MAX = float(np.finfo(np.float64).max)
#: Few values per field (many equal rows), with the ones equality treats specially: -0.0 (equal to
#: 0.0, other bits), NaN (equal to NaN in quality / gamma_d / gamma_h only), +-inf (there, equal to
#: +-max as np.nan_to_num makes them).
_FLOATS = (0.0, 1.0, -0.0, np.nan, np.inf, -np.inf, _MAX, -_MAX, 2.5)
_FLOAT_FIELDS = ("time", "x", "y", "z", "range", "quality", "gamma_d", "gamma_h")


@st.composite
def _records(draw):
    m = draw(st.integers(0, 120))
    r = np.zeros(m, RECORD_DTYPE)
    lines = np.arange(m) + 2
    if draw(st.booleans()):  # rows out of line order (the reference's lexsort, the kernel's argsort)
        lines = np.array(draw(st.permutations(list(lines))), np.int64)
    r["line"] = lines
    pick = st.lists(st.integers(0, 2), min_size=m, max_size=m)
    r["node"] = draw(pick)
    r["orientation"] = np.array(draw(pick), np.int8) - 1
    for f in _FLOAT_FIELDS:
        k = draw(st.integers(1, len(_FLOATS)))  # how many of the special values this field draws from
        r[f] = np.array(_FLOATS)[draw(st.lists(st.integers(0, k - 1), min_size=m, max_size=m))]
    return r


@settings(max_examples=300, deadline=None)
@given(_records())
def test_duplicate_kernel_equals_the_sort_reference_bit_for_bit(r):
    dup, first = find_duplicates(r)
    dup_r, first_r = find_duplicates_reference(r)
    assert dup.dtype == dup_r.dtype and first.dtype == first_r.dtype
    assert np.array_equal(dup, dup_r)
    assert np.array_equal(np.where(dup, first, -1), np.where(dup_r, first_r, -1))
    assert np.all(first[~dup] == -1)
    if len(r):
        h, in_order = _record_hashes(r)
        assert np.array_equal(h, _row_hash(r))   # the kernel hashes the reference's fields, in its order
        assert in_order == bool(np.all(np.diff(r["line"]) > 0))


def test_duplicates_of_many_equal_rows_in_a_large_array():
    rng = np.random.default_rng(5)
    m = 200_000  # a table of 2^19 slots: probe chains wrap around its end
    r = np.zeros(m, RECORD_DTYPE)
    r["line"] = np.cumsum(rng.integers(1, 3, m))
    r["node"] = rng.integers(0, 50, m)
    r["time"] = rng.integers(0, 100, m)
    r["quality"] = np.where(rng.random(m) < 0.5, np.nan, 1.0)
    for rows in (r, r[rng.permutation(m)], r[::3]):  # in line order, shuffled, a strided view
        dup, first = find_duplicates(rows)
        dup_r, first_r = find_duplicates_reference(rows)
        assert 0 < dup.sum() < m
        assert np.array_equal(dup, dup_r) and np.array_equal(first[dup], first_r[dup])


def test_negative_zero_and_absent_values_in_a_log_are_duplicates_whatever_the_parser(tmp_path):
    """-0 is 0 and an empty quality equals an empty one, on the pyarrow path and the pandas one."""
    p = tmp_path / "log.csv"
    p.write_text("time,node,x,y,z,range,quality\n1,A,0,0,10,20,\n1,A,-0,0,10,20,\n1,A,0.0,-0.0,10,20,\n"
                 "1,A,0,0,10,20,1\n1,A,0,0,10,20,1.0\n1,A,0,0,10,20,0\n1,A,0,0,10,20,-0\n")
    for engine in ("auto", "pandas"):
        log = read_range_log(p, engine=engine)
        assert [(b.line, b.reason) for b in log.bad_rows] == [
            (3, "duplicate of line 2"), (4, "duplicate of line 2"), (6, "duplicate of line 5"),
            (8, "duplicate of line 7")], engine
        assert not any(np.signbit(log.records[f]).any() for f in ("x", "y", "quality"))
