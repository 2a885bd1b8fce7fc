"""The results' trip from a pool worker to the caller: pickled dicts vs columns (issue 27).

    python benchmarks/bench_localize_dicts.py [rows] [ranges_per_node] [--buckets B] [--repeat N]

On one bucket of the synthetic log of ``bench_localize.py`` (written if missing; default 10^6
rows, 300 ranges per node: 3,333 nodes), the CPU time (best of N, the two ways alternating in this
process) of building and shipping the nodes' results:

- worker, per bucket: "dicts" = the result dicts made in the worker (``node_dicts``) and pickled
  (the former ``_solve_bucket_pickled``); "columns" = ``node_columns``, the re-check's reads
  (``x`` of every node, 9 sampled dicts, through ``_lazy_dicts``) and the columns pickled;
- caller, over B buckets (default 12, as a 10^7-row run), with Python's garbage collector on as
  in ``localize_log``: "dicts" = each bucket's dicts unpickled with the collector paused (the
  former ``_unpickle_results``); "columns" = the columns unpickled and ``columns_dicts``; then
  the young collection the caller is left with (``gc.collect(1)``: every result reaches the old
  generation), and what one full collection costs more with the results than without.

Prints each side and the total (B workers' buckets + the caller), and the ratio columns / dicts.
Figures in docs/decisions/perf.md sec. 12f.
"""

from __future__ import annotations

import gc
import pickle
import sys
import time
from pathlib import Path

import numpy as np


def _cpu(f) -> float:
    t = time.process_time()
    f()
    return time.process_time() - t


def _former_unpickle(blob: bytes) -> list[dict]:
    """The former ``_unpickle_results``: the dicts unpickled with the collector paused."""
    was = gc.isenabled()
    gc.disable()
    try:
        return pickle.loads(blob)
    finally:
        if was:
            gc.enable()


def _caller(make, blob: bytes, buckets: int) -> tuple[float, float, float]:
    """CPU of the caller's result loop over ``buckets`` copies of ``blob``, its leftover young collection, and
    the extra cost of a full collection holding the results."""
    gc.collect()
    results: list = []

    def loop():
        for _ in range(buckets):
            results.extend(make(pickle.loads(blob)[2]))
            [[i] for i in range(300)]  # the caller's own allocations between buckets

    t_loop = _cpu(loop)
    t_left = _cpu(lambda: gc.collect(1))
    t_full = _cpu(gc.collect)
    results.clear()
    gc.collect()
    return t_loop, t_left, t_full - _cpu(gc.collect)


def main(rows: int = 1_000_000, per_node: int = 300, buckets: int = 12, repeat: int = 5) -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_localize import bench_records

    from skyloc.localize import LocalizeOptions, solve

    rec, names = bench_records(rows, per_node)
    o = solve._localize_out(rec, LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2), names)
    empty = np.empty(0, np.int64)

    def worker_dicts() -> bytes:
        return pickle.dumps((empty, empty, pickle.dumps(solve.node_dicts(o), pickle.HIGHEST_PROTOCOL), 9),
                            pickle.HIGHEST_PROTOCOL)

    def worker_columns() -> bytes:
        cols = solve.node_columns(o)
        loc = [d for d in solve._lazy_dicts(cols, names) if d["x"] is not None]  # what check_bounds reads
        for i in np.random.default_rng(0).choice(len(loc), size=min(9, len(loc)), replace=False):
            loc[i]["certifying_lines"]
        return pickle.dumps((empty, empty, cols, 9), pickle.HIGHEST_PROTOCOL)

    ways = {"dicts": (worker_dicts, _former_unpickle),
            "columns": (worker_columns, lambda c: solve.columns_dicts(c, names))}
    blobs = {name: w() for name, (w, _) in ways.items()}
    assert ways["dicts"][1](pickle.loads(blobs["dicts"])[2]) == ways["columns"][1](pickle.loads(blobs["columns"])[2])
    work: dict = {name: [] for name in ways}
    call: dict = {name: [] for name in ways}
    for _ in range(repeat):
        for name, (w, make) in ways.items():
            work[name].append(_cpu(w))
            call[name].append(_caller(make, blobs[name], buckets))
    print(f"{len(rec):,} rows, {len(o.k):,} nodes a bucket, {buckets} buckets; CPU ms, best of {repeat}, alternating")
    total = {}
    for name in ways:
        w = min(work[name])
        loop, left, full = (min(c[i] for c in call[name]) for i in range(3))
        total[name] = buckets * w + loop + left
        print(f"  {name:8s} worker {1e3 * w:6.2f} a bucket | caller loop {1e3 * loop:6.1f} + young collection "
              f"left {1e3 * left:5.1f} | total {1e3 * total[name]:6.1f} | a full collection +{1e3 * full:5.1f} "
              "with the results")
    print(f"  ratio columns / dicts: {total['columns'] / total['dicts']:.3f}")


if __name__ == "__main__":
    argv = sys.argv[1:]
    opt = {}
    for flag in ("--buckets", "--repeat"):
        if flag in argv:
            i = argv.index(flag)
            opt[flag[2:]] = int(argv[i + 1])
            del argv[i:i + 2]
    main(*(int(a) for a in argv[:2]), **opt)
