"""Issue 27: a log's pyarrow blocks parsed ahead in threads, and buckets spilled by a writer thread,
give exactly what one thread gives (records, node numbering, bad rows, counts, every node's result)."""

import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_localize_fastread import HEADER, TOKENS, _good_rows

from skyloc.localize import LocalizeOptions, localize_log
from skyloc.localize.rangelog import RangeLogReader

pytest.importorskip("pyarrow")


def _read(path, chunk_rows, threads):
    r = RangeLogReader(path, chunk_rows, threads=threads)
    rec = np.concatenate(list(r.chunks()) or [np.empty(0)])
    return rec.tobytes(), r.node_names, r.bad_rows, r.n_bad, r.rows, r.n_good, r.n_fast_rows


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n_bad=st.integers(0, 6), chunk_rows=st.integers(1, 40),
       threads=st.integers(2, 4))
def test_threaded_blocks_read_exactly_as_one_thread(tmp_path_factory, seed, n_bad, chunk_rows, threads):
    """Blocks of fast (pyarrow) and reference (pandas, a bad row) kinds mixed: the same everything."""
    rng = np.random.default_rng(seed)
    rows = _good_rows(120, seed=seed)
    for i in rng.choice(len(rows), n_bad, replace=False):
        f = rows[i].split(",")
        f[int(rng.integers(0, 8))] = TOKENS[int(rng.integers(len(TOKENS)))]
        rows[i] = ",".join(f)
    p = tmp_path_factory.mktemp("log") / "log.csv"
    p.write_text(HEADER + "\n".join(rows) + "\n", encoding="utf-8")
    assert _read(p, chunk_rows, threads) == _read(p, chunk_rows, 1)


def test_an_abandoned_threaded_read_stops_its_threads(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text(HEADER + "\n".join(_good_rows(200)) + "\n")
    before = threading.active_count()
    it = RangeLogReader(p, 10, threads=3).chunks()
    assert next(it).size > 0 and threading.active_count() > before
    it.close()  # the generator's finally shuts its pool down
    assert threading.active_count() == before


def test_threads_and_spill_writer_change_no_result(tmp_path):
    """Spilled buckets (writer thread) and threaded reading against one thread, no spilling."""
    rng = np.random.default_rng(4)
    lines = []
    for j in range(12):
        P = rng.uniform(0, 300, 2)
        ang = rng.uniform(0, 2 * np.pi, 40)
        w = P + 40 * np.column_stack([np.cos(ang), np.sin(ang)])
        s = np.hypot(40.0, 15.0) + rng.uniform(-0.1, 0.1, 40)
        s[:2] += 5.0  # NLOS
        lines += [f"{t},n{j},{x:.3f},{y:.3f},15,{r:.4f}" for t, (x, y), r in zip(range(40), w, s)]
    order = rng.permutation(len(lines))
    p = tmp_path / "log.csv"
    p.write_text("time,node,x,y,z,range\n" + "\n".join(lines[i] for i in order) + "\n")
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    one = localize_log(p, opts, chunk_rows=1_000_000, bucket_rows=10_000_000, workers=1)
    many = localize_log(p, opts, chunk_rows=37, bucket_rows=100, workers=3)
    assert many.nodes == one.nodes and many.rows == one.rows and many.bad_rows == one.bad_rows


@settings(max_examples=50, deadline=None)
@given(n=st.integers(0, 300), seed=st.integers(0, 1000), step=st.integers(1, 3))
def test_take_records_is_fancy_indexing(n, seed, step):
    """Issue 27: the byte-row gather of records equals ``rec[idx]`` (a strided view falls back to it)."""
    from skyloc.localize.rangelog import RECORD_DTYPE, take_records

    rng = np.random.default_rng(seed)
    rec = np.zeros(n, RECORD_DTYPE)
    for f in RECORD_DTYPE.names:
        rec[f] = rng.integers(-5, 5, n) if RECORD_DTYPE[f].kind in "iu" else rng.normal(size=n)
    rec = rec[::step]
    idx = rng.integers(0, len(rec), 2 * len(rec)) if len(rec) else np.zeros(0, np.int64)
    out = take_records(rec, idx)
    assert out.dtype == RECORD_DTYPE and out.tobytes() == rec[idx].tobytes()
