"""Buckets in memory (the reserved mapping and its numba scatter) hold exactly what the spill files hold."""

import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.localize import LocalizeOptions, _buckets, localize_log
from skyloc.localize._buckets import MIN_ROW_BYTES, Buckets, in_memory_rows, load_bucket
from skyloc.localize.rangelog import RECORD_DTYPE
from skyloc.localize.simlog import EXAMPLE

LOG = Path(__file__).resolve().parents[1] / "examples" / "range_log.csv"
OPTS = LocalizeOptions(eps_s=EXAMPLE["eps_s"], gamma_d=EXAMPLE["gamma_d"], gamma_h=EXAMPLE["gamma_h"])
needs_memory = pytest.mark.skipif(in_memory_rows(10**6, 10**9) is None, reason="no reservable mapping here")


def _chunk(rng, size, nodes):
    rec = np.zeros(size, RECORD_DTYPE)
    for f in RECORD_DTYPE.names:
        rec[f] = rng.uniform(-1e6, 1e6, size).astype(RECORD_DTYPE[f])
    rec["node"] = rng.integers(0, nodes, size)
    rec["quality"][rng.random(size) < 0.3] = np.nan
    return rec


def _stored(chunks, n, rows):
    b = Buckets(n, None, None, rows)
    try:
        assert b.in_memory == (rows is not None)
        for rec in chunks:
            b.add(rec)
        return [load_bucket(p).tobytes() for p in b.parts()]
    finally:
        b.close()


@needs_memory
@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 9), sizes=st.lists(st.integers(0, 700), min_size=1, max_size=6),
       nodes=st.integers(1, 60), seed=st.integers(0, 2**32 - 1))
def test_buckets_in_memory_hold_the_files_bytes(n, sizes, nodes, seed):
    """Any chunks, any bucket count: each bucket in memory = its spill file (the reference path) =
    that bucket's rows of every chunk in order (``rec[node % n == b]``), bit for bit."""
    rng = np.random.default_rng(seed)
    chunks = [_chunk(rng, size, nodes) for size in sizes]
    want = [np.concatenate([rec[rec["node"] % n == b] for rec in chunks]).tobytes() for b in range(n)]
    assert _stored(chunks, n, sum(sizes) + 1) == _stored(chunks, n, None) == want


def test_the_rule_keeps_in_memory_only_what_fits_at_worst():
    rows = 10**6 // MIN_ROW_BYTES + 1                                   # the most rows 1 MB can hold
    worst = rows * RECORD_DTYPE.itemsize
    if in_memory_rows(10**6, 10**12) is None:
        pytest.skip("no reservable mapping here")
    assert in_memory_rows(10**6, int(worst / _buckets.MEMORY_SHARE) + 1) == rows
    assert in_memory_rows(10**6, int(worst / _buckets.MEMORY_SHARE) - 100) is None   # files
    assert in_memory_rows(10**6, 0) is None


@needs_memory
def test_a_full_bucket_is_an_error_not_lost_rows():
    rec = _chunk(np.random.default_rng(3), 5, 1)          # 5 rows, all in bucket 0 of 2, room for 3
    b = Buckets(2, None, None, 3)
    try:
        b.add(rec)
        with pytest.raises(RuntimeError, match="bucket is full"):
            b.parts()
    finally:
        b.close()


@needs_memory
def test_parts_stop_the_writer_and_close_leaves_a_held_part_readable():
    rec = _chunk(np.random.default_rng(4), 300, 20)
    before = threading.active_count()
    b = Buckets(3, None, None, 400)
    b.add(rec)
    parts = b.parts()
    assert threading.active_count() == before                # nothing of ours runs at the fork
    assert all(type(p) is np.ndarray and p.dtype == RECORD_DTYPE and p.flags.writeable for p in parts)
    held = parts[1]
    del parts
    b.close()                                                 # the mapping stays while a part is held
    assert held.tobytes() == rec[rec["node"] % 3 == 1].tobytes()


@pytest.mark.parametrize("workers", [1, 2])
def test_files_and_memory_give_the_same_results(monkeypatch, workers):
    mem = localize_log(LOG, OPTS, bucket_rows=60, workers=workers)
    monkeypatch.setattr(_buckets, "MEMORY_SHARE", 0.0)        # the log "too big for memory": files
    files = localize_log(LOG, OPTS, bucket_rows=60, workers=workers)
    assert mem.nodes == files.nodes and mem.checked == files.checked > 0 and mem.rows == files.rows


def test_forked_workers_see_the_buckets_in_memory():
    """In a fresh process (here numba's threads may run, then no pool is forked): the workers read
    the parent's buckets as the parent holds them, without the task carrying them."""
    code = """
import hashlib, numpy as np
from skyloc.localize import LocalizeOptions, solve
from skyloc.localize._buckets import Buckets
from skyloc.localize.rangelog import RECORD_DTYPE
def digest(b):
    part = solve._INHERITED_PARTS[b]
    return part.dtype == RECORD_DTYPE, hashlib.sha256(part.tobytes()).hexdigest()
rec = np.zeros(5000, RECORD_DTYPE)
rec["node"] = np.arange(5000) % 37
rec["x"] = np.arange(5000) * 0.5
b = Buckets(4, None, None, 5000)
b.add(rec)
parts = b.parts()
assert b.in_memory
pool = solve._pool(2, LocalizeOptions(), parts)
try:
    got = [pool.apply(digest, (i,)) for i in range(4)]
finally:
    pool.terminate()
    pool.join()
print(got == [(True, hashlib.sha256(p.tobytes()).hexdigest()) for p in parts])
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["True"]


@needs_memory
@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 6), sizes=st.lists(st.integers(0, 300), min_size=1, max_size=4),
       sort=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_buckets_know_when_their_node_ids_never_decrease(n, sizes, sort, seed):
    rng = np.random.default_rng(seed)
    chunks = [_chunk(rng, size, 40) for size in sizes]
    if sort:  # a log written node by node
        whole = np.sort(np.concatenate(chunks), order="node", kind="stable")
        chunks = np.split(whole, np.cumsum(sizes)[:-1])
    b = Buckets(n, None, None, sum(sizes) + 1)
    try:
        for rec in chunks:
            b.add(rec)
        parts = b.parts()
        assert b.node_sorted() == [bool(np.all(np.diff(p["node"]) >= 0)) for p in parts]
    finally:
        b.close()


@settings(max_examples=60, deadline=None)
@given(size=st.integers(0, 2000), nodes=st.integers(1, 80), k=st.integers(0, 12), sort=st.booleans(),
       seed=st.integers(0, 2**32 - 1))
def test_check_bounds_selects_the_rows_np_isin_selects(size, nodes, k, sort, seed):
    """The re-check's rows of its sampled nodes: one numba pass, or binary search in a node-sorted
    bucket, give the rows ``np.isin`` gives (the reference), in order, bit for bit; absent ids none."""
    from skyloc.localize import solve

    rng = np.random.default_rng(seed)
    rec = _chunk(rng, size, nodes)
    if sort:
        rec = np.sort(rec, order="node", kind="stable")
    wanted = rng.choice(nodes + 5, size=min(k, nodes + 5), replace=False).astype(np.int64)
    want = [r.tobytes() for r in solve._node_rows_reference(rec, wanted)]
    assert [r.tobytes() for r in solve._node_rows(rec, wanted, False)] == want
    if sort:
        assert [r.tobytes() for r in solve._node_rows(rec, wanted, True)] == want


def test_a_cgroup_limit_bounds_the_memory_taken(tmp_path):
    """In a container the machine's free memory is not ours: the room under the memory cgroup's
    limit (v2 or v1) caps what counts as available; no limit (or "max") leaves it alone."""
    from skyloc.localize._buckets import _cgroup_room

    proc = tmp_path / "cgroup"
    (tmp_path / "fs" / "job").mkdir(parents=True)
    proc.write_text("0::/job\n")
    (tmp_path / "fs" / "job" / "memory.max").write_text("4000000000\n")
    (tmp_path / "fs" / "job" / "memory.current").write_text("1000000000\n")
    assert _cgroup_room(str(proc), str(tmp_path / "fs")) == 3_000_000_000
    (tmp_path / "fs" / "job" / "memory.max").write_text("max\n")
    assert _cgroup_room(str(proc), str(tmp_path / "fs")) is None
    proc.write_text("4:memory:/box\n0::/\n")                                     # v1
    (tmp_path / "fs" / "memory" / "box").mkdir(parents=True)
    (tmp_path / "fs" / "memory" / "box" / "memory.limit_in_bytes").write_text("2000000000\n")
    (tmp_path / "fs" / "memory" / "box" / "memory.usage_in_bytes").write_text("500000000\n")
    assert _cgroup_room(str(proc), str(tmp_path / "fs")) == 1_500_000_000
    assert _cgroup_room(str(tmp_path / "missing"), str(tmp_path / "fs")) is None
