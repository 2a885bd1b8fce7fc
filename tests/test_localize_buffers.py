"""Issue 27: memory reused across a log's blocks (RecordPool), the spill's reused sort buffer, pyarrow
imported only when a block needs it, and a pool worker's malloc keeping what it freed. None of
them may change a byte of what is read, spilled or solved."""

import platform
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_localize_fastread import HEADER, TOKENS, _good_rows

from skyloc.localize.rangelog import RECORD_DTYPE, RangeLogReader, RecordPool, take_records

pytest.importorskip("pyarrow")


def test_a_pool_hands_back_what_it_was_given_and_ignores_other_arrays():
    pool = RecordPool()
    a = pool.take(100)
    base = a.base
    assert a.shape == (100,) and a.dtype == RECORD_DTYPE and len(base) >= 100
    pool.give(a)
    b = pool.take(90)
    assert b.base is base and len(b) == 90
    assert pool.take(100).base is not base  # the pool was empty: a new one
    pool.give(np.empty(10, RECORD_DTYPE))  # not the pool's: ignored
    pool.give(b)
    pool.give(b)  # given twice: held once
    assert pool.take(50).base is base
    assert pool.take(50).base is not base


def test_a_pool_lets_too_small_arrays_go_and_keys_by_dtype_and_width():
    pool = RecordPool()
    small = pool.take(10)
    pool.give(small)
    big = pool.take(10_000)  # too small to serve: dropped, a new one made
    assert big.base is not small.base and not any(m is small.base for m in pool._made)
    spans = pool.take(20, np.int64, 2)
    assert spans.shape == (20, 2) and spans.dtype == np.int64 and spans.flags.c_contiguous
    pool.give(spans)
    assert pool.take(5, np.int32).base is not spans.base  # another key
    assert pool.take(7, np.int64, 2).base is spans.base
    for n in range(1, 200):  # a consumer that gives each chunk back: one array serves them all
        c = pool.take(n % 37 + 1)
        pool.give(c)
    assert sum(m.dtype == RECORD_DTYPE for m in pool._made) <= 3


def test_a_pool_without_reuse_makes_exact_new_arrays():
    pool = RecordPool(reuse=False)
    a = pool.take(12)
    assert a.base is None and a.shape == (12,)
    pool.give(a)
    assert pool.take(12) is not a and pool.take(3, np.int64, 2).shape == (3, 2)


def _read(path, chunk_rows, threads, pool):
    r = RangeLogReader(path, chunk_rows, threads=threads, buffers=pool)
    parts = []
    for rec in r.chunks():
        parts.append(rec.copy())  # the consumer's copy: the chunk itself goes back to the pool
        if pool is not None:
            pool.give(rec)
    rec = np.concatenate(parts or [np.empty(0, RECORD_DTYPE)])
    return rec.tobytes(), r.node_names, r.bad_rows, r.n_bad, r.rows, r.n_good, r.n_fast_rows


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n_bad=st.integers(0, 4), n_exp=st.integers(0, 3),
       chunk_rows=st.integers(1, 40), threads=st.integers(1, 3))
def test_reading_into_reused_arrays_reads_exactly_as_new_ones(tmp_path_factory, seed, n_bad, n_exp, chunk_rows,
                                                              threads):
    """Blocks of every kind mixed (the scanner's, pyarrow's for an exponent, the reference's for a bad
    row), parsed ahead in threads into reused arrays: the same records, names, bad rows, counts."""
    rng = np.random.default_rng(seed)
    rows = _good_rows(150, seed=seed)
    for i in rng.choice(len(rows), n_exp, replace=False):
        f = rows[i].split(",")
        f[3] = f"{float(f[3]) / 10:.4f}e1"  # a number the scanner leaves to pyarrow
        rows[i] = ",".join(f)
    for i in rng.choice(len(rows), n_bad, replace=False):
        f = rows[i].split(",")
        f[int(rng.integers(0, 8))] = TOKENS[int(rng.integers(len(TOKENS)))]
        rows[i] = ",".join(f)
    p = tmp_path_factory.mktemp("log") / "log.csv"
    p.write_text(HEADER + "\n".join(rows) + "\n", encoding="utf-8")
    pool = RecordPool()
    assert _read(p, chunk_rows, threads, pool) == _read(p, chunk_rows, threads, None)
    assert len(pool._made) <= 3 * (threads + 3)  # no more than were out at once, whatever the blocks


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 300), seed=st.integers(0, 1000), strided=st.booleans())
def test_take_records_into_an_array_equals_the_gather(n, seed, strided):
    rng = np.random.default_rng(seed)
    rec = np.zeros(2 * n if strided else n, RECORD_DTYPE)
    for name in RECORD_DTYPE.names:
        rec[name] = rng.integers(-1000, 1000, len(rec)).astype(RECORD_DTYPE[name])
    rec = rec[::2] if strided else rec
    idx = rng.permutation(n)
    out = np.empty(n + 5, RECORD_DTYPE)[:n]
    got = take_records(rec, idx, out)
    assert got is out and got.tobytes() == rec[idx].tobytes() == take_records(rec, idx).tobytes()


def test_pyarrow_is_imported_only_for_a_block_that_needs_it(tmp_path):
    plain, other = tmp_path / "plain.csv", tmp_path / "exp.csv"
    rows = _good_rows(50)
    plain.write_text(HEADER + "\n".join(rows) + "\n")
    rows[7] = rows[7].replace(",10,", ",1e1,", 1)  # z = 1e1: pyarrow's block
    other.write_text(HEADER + "\n".join(rows) + "\n")
    code = ("import sys\nfrom skyloc.localize.rangelog import RangeLogReader\n"
            "r = RangeLogReader(sys.argv[1], 20)\nn = sum(len(c) for c in r.chunks())\n"
            "print(n, r.n_fast_rows, 'pyarrow' in sys.modules)")
    out = [subprocess.run([sys.executable, "-c", code, str(p)], capture_output=True, text=True,
                          check=True).stdout.split() for p in (plain, other)]
    assert out == [["50", "50", "False"], ["50", "50", "True"]]


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc's mallopt")
def test_a_worker_keeps_freed_arrays_instead_of_new_zeroed_pages():
    """A bucket's arrays, freed together, then the next bucket's: page faults (each a page the kernel
    zeroes) with glibc's defaults, which give the freed heap back; none once the worker keeps it."""
    code = ("import resource, sys, numpy as np\nfrom skyloc.localize import solve\n"
            "def faults():\n    f = resource.getrusage(resource.RUSAGE_SELF).ru_minflt\n"
            "    for _ in range(10):\n        held = [np.ones(500_000) for _ in range(12)]\n        del held\n"
            "    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f\n"
            "faults()\nif sys.argv[1] == 'keep':\n    solve._keep_freed_memory()\nfaults()\nprint(faults())")
    run = [int(subprocess.run([sys.executable, "-c", code, how], capture_output=True, text=True, check=True).stdout)
           for how in ("default", "keep")]
    assert run[0] >= 100 and run[1] <= run[0] // 20, run  # (4 KiB pages here: ~10^5 and 0)
