"""The buckets of ``localize_log`` (issue 27): storing a log's rows per bucket, files vs memory, CPU.

    python benchmarks/bench_localize_spill.py [rows] [--repeat N] [--log PATH]

Reads the log's chunks once (``bench_localize.py``'s log of ``rows`` rows, written if missing),
then stores them through ``Buckets.add`` / ``parts`` / ``close`` as ``localize_log`` does, in one
file per bucket (the old path, the reference) and in memory (``_buckets.in_memory_rows``),
alternating in this process; and selects ``check_bounds``' rows of 9 sampled nodes of a 10^6-row
bucket: ``np.isin`` (the reference) vs one numba pass vs binary search (a node-sorted bucket).
Prints the CPU (this process, all threads; best of ``--repeat``) and the ratios, the machine being
shared; the buckets' bytes and the selected rows must be equal.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_localize import make_log  # noqa: E402


def _cpu(f) -> float:
    t = time.process_time()
    f()
    return time.process_time() - t


def spill(chunks: list, n: int, rows: int | None) -> list:
    """Store ``chunks`` in ``n`` buckets (in memory with room for ``rows``, else files); the buckets' bytes."""
    from skyloc.localize._buckets import Buckets, load_bucket

    b = Buckets(n, None, None, rows)
    try:
        for rec in chunks:
            b.add(rec)
        return [load_bucket(p) for p in b.parts()]
    finally:
        b.close()


def main(rows: int = 3_000_000, repeat: int = 7, log: str | None = None) -> None:
    from skyloc.localize import solve
    from skyloc.localize._buckets import in_memory_rows
    from skyloc.localize.rangelog import RangeLogReader

    if log is None:
        folder = Path(tempfile.gettempdir()) / "skyloc-bench-localize"
        folder.mkdir(exist_ok=True)
        path = folder / f"log_{rows}_300.csv"
        if not path.exists():
            make_log(path, folder / f"truth_{rows}_300.json", rows, 300)
    else:
        path = Path(log)
    chunks = [c.copy() for c in RangeLogReader(path, 500_000).chunks()]
    size = os.path.getsize(path)
    n = max(1, -(-(size // 40) // 1_000_000))  # localize_log's bucket count
    cap = in_memory_rows(size)
    if cap is None or n < 2:
        sys.exit(f"{path}: {n} bucket(s), in memory: {cap is not None}; give a larger log that fits in memory")
    files = [p.tobytes() for p in spill(chunks, n, None)]
    assert [p.tobytes() for p in spill(chunks, n, cap)] == files, "memory and files differ"
    best = {"files": 9e9, "memory": 9e9}
    for _ in range(repeat):
        best["files"] = min(best["files"], _cpu(lambda: spill(chunks, n, None)))
        best["memory"] = min(best["memory"], _cpu(lambda: spill(chunks, n, cap)))
    print(f"{path.name}: {sum(map(len, chunks)):,} rows, {n} buckets (load {os.getloadavg()[0]:.1f})")
    print(f"  store the buckets: files {best['files'] * 1e3:.1f} ms, memory {best['memory'] * 1e3:.1f} ms CPU: "
          f"ratio {best['memory'] / best['files']:.3f}")

    rec = np.concatenate(chunks)[:1_000_000]
    ordered = bool(np.all(np.diff(rec["node"]) >= 0))
    wanted = np.random.default_rng(0).choice(np.unique(rec["node"]), 9, replace=False).astype(np.int64)
    ways = {"np.isin": lambda: solve._node_rows_reference(rec, wanted),
            "numba pass": lambda: solve._node_rows(rec, wanted, False)}
    if ordered:
        ways["binary search"] = lambda: solve._node_rows(rec, wanted, True)
    want = [r.tobytes() for r in ways["np.isin"]()]
    assert all([r.tobytes() for r in f()] == want for f in ways.values()), "selections differ"
    sel = {k: min(_cpu(f) for _ in range(repeat)) for k, f in ways.items()}
    print(f"  check_bounds' rows of 9 nodes in {len(rec):,} rows (node-sorted: {ordered}): "
          + ", ".join(f"{k} {v * 1e3:.2f} ms (ratio {v / sel['np.isin']:.3f})" for k, v in sel.items()))


if __name__ == "__main__":
    args = sys.argv[1:]
    rep = int(args[args.index("--repeat") + 1]) if "--repeat" in args else 7
    log = args[args.index("--log") + 1] if "--log" in args else None
    pos = [a for i, a in enumerate(args) if not a.startswith("--") and (i == 0 or not args[i - 1].startswith("--"))]
    main(int(pos[0]) if pos else 3_000_000, rep, log)
