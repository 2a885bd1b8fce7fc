"""The least squares of a localize bucket against the previous kernel and its gathered copies (issue 27).

    python benchmarks/bench_localize_lsq.py [rows] [ranges_per_node] [--repeat N]

On one bucket of the synthetic log of ``bench_localize.py`` (written if missing, default 10^6 rows,
300 ranges per node, the size a worker solves), with the serial kernels of a pool worker, the CPU
time (best of N, both alternating in this process) of:

- each least-squares call of :func:`~skyloc.localize.solve.localize_records` (the spread start, the
  certifying sets' re-solves, the final solve over every non-outlier): ``solve_least_squares``
  (``trilaterate_rows``: the bucket's columns read through row indices, outliers skipped in the
  kernel) vs what it replaced: the kept rows and their offsets built in numpy, the gathered
  ``wx[r]``, ``wy[r]``, ``ground[r]``, ``np.column_stack`` and the previous kernel
  (``trilaterate_csr_reference``), which a test compares with the new one bit for bit;
- the whole bucket (``_solve_bucket``) with either, and whether its results are the same bytes.

Prints each ratio (new / previous; the machine is shared, so the ratio is the number to read).
Figures: docs/decisions/trilateration-kernel.md.
"""

from __future__ import annotations

import pickle
import sys
import time
from pathlib import Path

import numpy as np


def _previous(wx, wy, ground, offsets, x0, max_batch=2_000_000, rows=None, skip=None):
    """``solve_least_squares`` as it was: kept rows and offsets, gathered copies, the previous kernel."""
    from skyloc.model.trilateration import trilaterate_csr_reference

    offsets = np.asarray(offsets, np.int64)
    if skip is not None:
        keep = ~skip[rows]
        kept = np.add.reduceat(keep.astype(np.int64), offsets[:-1])
        offsets = np.r_[0, np.cumsum(kept)].astype(np.int64)
        rows = rows[keep]
    if rows is not None:
        wx, wy, ground = wx[rows], wy[rows], ground[rows]
    res = trilaterate_csr_reference(np.column_stack([wx, wy]), ground, offsets, x0=x0)
    return res.position, res.status, res.residual


def _cpu(f) -> float:
    t = time.process_time()
    f()
    return time.process_time() - t


def main(rows: int = 1_000_000, per_node: int = 300, repeat: int = 5) -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_localize import bench_records

    from skyloc.localize import LocalizeOptions, solve

    rec, names = bench_records(rows, per_node)
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    solve._worker_init(opts)              # as a pool worker: serial kernels, loaded
    new = solve.solve_least_squares
    calls = []

    def recording(*a, **k):
        calls.append((a, k))
        return new(*a, **k)

    task = (rec, 0, 1, names, opts, True, False, 9, False)
    solve.solve_least_squares = recording
    try:
        solve._solve_bucket(task)
    finally:
        solve.solve_least_squares = new
    print(f"{len(rec):,} rows; CPU ms, best of {repeat}, alternating (serial kernels, as in a worker)")
    tot_n = tot_p = 0.0
    for i, (a, k) in enumerate(calls):
        _previous(*a, **k)
        tn = tp = np.inf
        for _ in range(repeat):
            tn = min(tn, _cpu(lambda: new(*a, **k)))            # noqa: B023 - called in this iteration
            tp = min(tp, _cpu(lambda: _previous(*a, **k)))      # noqa: B023
        same = all(np.asarray(x).tobytes() == np.asarray(y).tobytes() for x, y in zip(new(*a, **k), _previous(*a, **k)))
        tot_n, tot_p = tot_n + tn, tot_p + tp
        print(f"  call {i + 1} ({len(a[3]) - 1:,} nodes) new {1e3 * tn:6.1f}  previous {1e3 * tp:6.1f}  "
              f"ratio {tn / tp:.2f}  same bytes {same}")
    print(f"  least squares total new {1e3 * tot_n:6.1f}  previous {1e3 * tot_p:6.1f}  ratio {tot_n / tot_p:.2f}")
    best = {"new": np.inf, "previous": np.inf}
    out = {}
    for _ in range(repeat):
        for name, f in (("new", new), ("previous", _previous)):
            solve.solve_least_squares = f
            try:
                t = time.process_time()
                out[name] = solve._solve_bucket(task)
                best[name] = min(best[name], time.process_time() - t)
            finally:
                solve.solve_least_squares = new
    same = pickle.dumps(out["new"]) == pickle.dumps(out["previous"])
    print(f"  bucket (_solve_bucket) new {1e3 * best['new']:6.1f}  previous {1e3 * best['previous']:6.1f}  "
          f"ratio {best['new'] / best['previous']:.3f}  saved {1e3 * (best['previous'] - best['new']):.1f} ms  "
          f"same bytes {same}")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    if "--repeat" in sys.argv:
        args.remove(str(rep))
    main(*(int(a) for a in args[:2]), repeat=rep)
