"""Buckets solved by worker processes give exactly the results of one process and of one bucket."""

from pathlib import Path

import pytest

from skyloc.exceptions import InputFileError
from skyloc.localize import LocalizeOptions, localize_log
from skyloc.localize.simlog import EXAMPLE

LOG = Path(__file__).resolve().parents[1] / "examples" / "range_log.csv"
OPTS = LocalizeOptions(eps_s=EXAMPLE["eps_s"], gamma_d=EXAMPLE["gamma_d"], gamma_h=EXAMPLE["gamma_h"])


def test_workers_and_buckets_do_not_change_any_result():
    one = localize_log(LOG, OPTS)                                   # one bucket, in memory
    serial = localize_log(LOG, OPTS, bucket_rows=60, workers=1)     # spilled buckets, this process
    par = localize_log(LOG, OPTS, bucket_rows=60, workers=2)        # spilled buckets, two workers
    assert one.nodes == serial.nodes == par.nodes
    assert serial.checked == par.checked > 0 and par.rows == one.rows


def test_bad_rows_and_duplicates_across_buckets_are_all_reported(tmp_path):
    lines = LOG.read_text().splitlines()
    body = lines[1:]
    bad = body[:40] + [body[7]] + body[40:90] + [body[3].rsplit(",", 1)[0] + ",-4"] + body[90:] + [body[100]]
    p = tmp_path / "log.csv"
    p.write_text("\n".join([lines[0]] + bad) + "\n")
    with pytest.raises(InputFileError, match="3 bad rows") as ei:
        localize_log(p, OPTS, bucket_rows=60, workers=2)
    assert [(b.line, b.reason.split(" of ")[0]) for b in ei.value.bad_rows] == [
        (42, "duplicate"), (93, "range -4 m is negative"), (len(bad) + 1, "duplicate")]
    skip2 = localize_log(p, OPTS, skip_bad_rows=True, bucket_rows=60, workers=2)
    skip1 = localize_log(p, OPTS, skip_bad_rows=True)
    assert skip2.nodes == skip1.nodes and skip2.n_bad == skip1.n_bad == 3
    # the usable rows are the clean log's (the extra ones are refused): same positions and bounds
    clean = localize_log(LOG, OPTS)
    key = [(d["node"], d["x"], d["y"], d["bound_m"], d["ranges_used"]) for d in clean.nodes]
    assert [(d["node"], d["x"], d["y"], d["bound_m"], d["ranges_used"]) for d in skip1.nodes] == key


def test_no_fork_once_numba_threads_run_here(tmp_path):
    """After an OpenMP-parallel kernel ran in this process a forked child would be killed: the buckets
    are then solved here. In a fresh process (the CLI, the benchmark) the pool is used."""
    code = f"""
import numpy as np
from skyloc.localize import LocalizeOptions, localize_log
from skyloc.localize import solve
from skyloc.model.trilateration import PARALLEL_MIN_NODES, trilaterate_csr
opts = LocalizeOptions(eps_s={OPTS.eps_s}, gamma_d={OPTS.gamma_d}, gamma_h={OPTS.gamma_h})
fresh = solve._fork_is_safe()
a = localize_log({str(LOG)!r}, opts, bucket_rows=60, workers=2)
n = PARALLEL_MIN_NODES
trilaterate_csr(np.random.default_rng(0).uniform(0, 9, (3 * n, 2)), np.full(3 * n, 5.0), np.arange(0, 3 * n + 1, 3))
import numba
layer = numba.threading_layer()
b = localize_log({str(LOG)!r}, opts, bucket_rows=60, workers=2)
print(fresh, solve._fork_is_safe() == (layer == "tbb"), a.nodes == b.nodes)
"""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["True", "True", "True"]


def test_a_mapped_bucket_file_is_the_file_read(tmp_path):
    """The workers map their bucket's file (copy-on-write) instead of reading it: same records,
    writable without touching the file; a missing file is an empty bucket."""
    import numpy as np

    from skyloc.localize import solve
    from skyloc.localize.rangelog import RECORD_DTYPE

    rec = np.zeros(1000, RECORD_DTYPE)
    rng = np.random.default_rng(1)
    for f in RECORD_DTYPE.names:
        rec[f] = rng.uniform(-1e3, 1e3, len(rec)).astype(RECORD_DTYPE[f])
    rec["quality"][::7] = np.nan
    path = tmp_path / "b0.bin"
    rec.tofile(path)
    got = solve._load_bucket(str(path))
    assert type(got) is np.ndarray and got.dtype == RECORD_DTYPE
    assert got.tobytes() == np.fromfile(path, RECORD_DTYPE).tobytes() == rec.tobytes()
    got["x"][:] = 0.0                                   # the solve's own copy, not the file
    assert np.fromfile(path, RECORD_DTYPE).tobytes() == rec.tobytes()
    missing = solve._load_bucket(str(tmp_path / "b1.bin"))
    assert missing.dtype == RECORD_DTYPE and len(missing) == 0


def test_pool_workers_run_the_serial_kernels():
    """The pool's processes are the parallelism: each runs the serial least squares (no OpenMP
    threads of its own), which gives the parallel kernel's bits (tests/test_trilateration.py).
    In a fresh process: here numba's threads may already run (then no pool is forked)."""
    code = """
from skyloc.localize import LocalizeOptions, solve
from skyloc.model.kernels import serial_kernels
pool = solve._pool(2, LocalizeOptions())
try:
    print([pool.apply(serial_kernels) for _ in range(4)], serial_kernels())
finally:
    pool.terminate()
    pool.join()
"""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["[True,", "True,", "True,", "True]", "False"]   # the caller keeps its own


def test_spilled_buckets_hold_each_nodes_rows_in_file_order():
    """Chunks of changing sizes (the writer's reused buffer grows and is reused): each bucket's
    file = that bucket's rows of every chunk, in order, as ``rec[node % n == b]`` gives them."""
    import numpy as np

    from skyloc.localize import solve
    from skyloc.localize.rangelog import RECORD_DTYPE

    rng = np.random.default_rng(2)
    chunks = []
    for size in (500, 2000, 30, 1999, 0, 700):
        rec = np.zeros(size, RECORD_DTYPE)
        rec["line"] = rng.integers(0, 1 << 40, size)
        rec["node"] = rng.integers(0, 50, size)
        rec["x"] = rng.normal(size=size)
        chunks.append(rec)
    b = solve._Buckets(7, None)
    try:
        for rec in chunks:
            b.add(rec)
        parts = b.parts()
        for i, path in enumerate(parts):
            want = np.concatenate([rec[rec["node"] % 7 == i] for rec in chunks])
            assert solve._load_bucket(path).tobytes() == want.tobytes()
    finally:
        b.close()


def test_results_come_back_as_columns_and_the_collector_as_it_was():
    import gc
    import pickle

    from skyloc.localize import read_range_log, solve

    log = read_range_log(LOG)
    want = solve.localize_records(log.records, OPTS, log.node_names)
    _, _, cols, checked = solve._solve_bucket((log.records, 0, 1, log.node_names, OPTS, True, False, 5, False))
    cols = pickle.loads(pickle.dumps(cols, pickle.HIGHEST_PROTOCOL))  # as a pool worker sends them
    assert checked == 5
    was = gc.isenabled()
    try:
        for on in (True, False):
            gc.enable() if on else gc.disable()
            assert solve.columns_dicts(cols, log.node_names) == want
            assert gc.isenabled() == on
    finally:
        gc.enable() if was else gc.disable()
