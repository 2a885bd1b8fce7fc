"""Duplicate rows of a range log's records: ``find_duplicates`` against its oracle (issue 27).

    python benchmarks/bench_duplicates.py [rows] [--repeat N] [--log PATH]

Records like a bucket of ``bench_localize.py``'s logs (rows in file order, a few thousand nodes,
1 % of the rows repeating an earlier one), or those of a range log (``--log``, read with
:class:`~skyloc.localize.rangelog.RangeLogReader`). Prints the CPU time (best of ``--repeat``,
the functions alternating in one process: the machine is shared) of ``find_duplicates``, of its
oracle ``find_duplicates_reference`` and of ``np.copy`` of the records (one pass over their
bytes, the allocation included), per 1e6 rows and as ratios, for the rows in file order and
shuffled; the two results are checked equal. Issue 27's target: at most ~0.04 s per 1e6 rows in file order.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from skyloc.localize.rangelog import (
    RECORD_DTYPE,
    RangeLogReader,
    find_duplicates,
    find_duplicates_reference,
)


def synthetic(n: int, seed: int = 0) -> np.ndarray:
    """``n`` records in file order, 1 % of them repeating a row up to 1000 rows earlier."""
    rng = np.random.default_rng(seed)
    rec = np.zeros(n, RECORD_DTYPE)
    rec["line"] = np.arange(n) + 2
    rec["node"] = rng.integers(0, max(1, n // 300), n)
    rec["time"] = np.arange(n) * 0.01
    for f in ("x", "y"):
        rec[f] = rng.uniform(0, 2000, n)
    rec["z"], rec["range"] = rng.uniform(10, 120, n), rng.uniform(10, 200, n)
    rec["orientation"], rec["quality"], rec["gamma_d"], rec["gamma_h"] = -1, np.nan, np.nan, np.nan
    rep = rng.choice(np.arange(1000, n), n // 100, replace=False) if n > 1000 else np.zeros(0, np.int64)
    src = rep - rng.integers(1, 1000, len(rep))
    fields = [f for f in RECORD_DTYPE.names if f != "line"]
    rec[fields][rep] = rec[fields][src]
    return rec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", nargs="?", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--log", type=Path, default=None)
    a = ap.parse_args()
    rec = (np.concatenate(list(RangeLogReader(a.log, 500_000).chunks())) if a.log else synthetic(a.rows))
    shuffled = rec[np.random.default_rng(1).permutation(len(rec))]
    funcs = {"find_duplicates": find_duplicates, "reference": find_duplicates_reference, "copy": np.copy}
    print(f"{len(rec):,} rows ({a.log or 'synthetic'}), load average {os.getloadavg()[0]:.1f}")
    for name, r in (("file order", rec), ("shuffled", shuffled)):
        dup, first = find_duplicates(r)
        dup_r, first_r = find_duplicates_reference(r)
        assert np.array_equal(dup, dup_r) and np.array_equal(first[dup], first_r[dup_r]), name
        best = dict.fromkeys(funcs, float("inf"))
        for _ in range(a.repeat):
            for k, f in funcs.items():
                t = time.process_time()
                f(r)
                best[k] = min(best[k], time.process_time() - t)
        per = {k: v * 1e6 / len(r) for k, v in best.items()}
        print(f"{name}: {int(dup.sum()):,} duplicates; CPU s per 1e6 rows: find_duplicates "
              f"{per['find_duplicates']:.4f}, reference {per['reference']:.4f}, copy {per['copy']:.4f}; "
              f"reference / find_duplicates x{best['reference'] / best['find_duplicates']:.1f}, "
              f"find_duplicates / copy x{best['find_duplicates'] / best['copy']:.2f}")


if __name__ == "__main__":
    main()
