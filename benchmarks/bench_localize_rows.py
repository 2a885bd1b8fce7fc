"""The per-row prelude and the epilogue of ``localize_records`` against their references (issue 27).

    python benchmarks/bench_localize_rows.py [rows] [ranges_per_node] [--repeat N]

On one bucket of the synthetic log of ``bench_localize.py`` (written if missing, default 10^6 rows,
300 ranges per node, the size a worker solves), the CPU time (best of N, fused and reference
alternating in this process) of each piece that :func:`~skyloc.localize.solve.localize_records`
runs outside the certification passes, fused or vectorized, beside the numpy or per-node
reference that a test compares it with bit for bit:

- ``row_columns`` (columns, gamma_d / gamma_h, ground distance, annulus: one numba pass) vs
  ``row_columns_reference`` (the numpy functions row_precisions, ground_estimate, annulus_bounds);
- ``residual_rms`` vs ``residual_rms_reference`` (bincounts);
- ``best_triples`` (one fused loop, pruned search) vs ``best_triples_numpy`` (numpy E_d and
  ``certify.best_triple_kernel``, every triple);
- ``node_dicts`` vs ``node_dicts_reference`` (the per-node loop).

Prints each ratio (fused / reference; the machine is shared, so the ratio is the number to read).
Issue 27's figure (old main vs this code on the same bucket: 238 ms -> 69 ms of these pieces plus the
sort) is in docs/decisions/perf.md sec. 12c.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def _cpu(f, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        f()
        best = min(best, time.process_time() - t)
    return best


def main(rows: int = 1_000_000, per_node: int = 300, repeat: int = 5) -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_localize import bench_records

    from skyloc.localize import LocalizeOptions, solve

    rec, names = bench_records(rows, per_node)
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    seen: dict = {}
    originals = {name: getattr(solve, name) for name in ("best_triples", "node_dicts", "residual_rms")}

    def recording(name):
        def call(*a, **k):
            seen[name] = (a, k)
            return originals[name](*a, **k)
        return call

    for name in originals:  # the arguments of one real run
        setattr(solve, name, recording(name))
    try:
        solve.localize_records(rec, opts, names)
    finally:
        for name, f in originals.items():
            setattr(solve, name, f)
    a_max = opts.node_height_max
    targs, tkw = seen["best_triples"]
    pieces = {
        "row_columns": (lambda: solve.row_columns(rec, opts, a_max),
                        lambda: solve.row_columns_reference(rec, opts, a_max)),
        "residual_rms": (lambda: solve.residual_rms(*seen["residual_rms"][0]),
                         lambda: solve.residual_rms_reference(*seen["residual_rms"][0])),
        "best_triples": (lambda: originals["best_triples"](*targs, **tkw),
                         lambda: solve.best_triples_numpy(*targs, **tkw)),
        "node_dicts": (lambda: solve.node_dicts(*seen["node_dicts"][0]),
                       lambda: solve.node_dicts_reference(*seen["node_dicts"][0])),
    }
    print(f"{len(rec):,} rows, {len(seen['node_dicts'][0][0].k):,} nodes; CPU ms, best of {repeat}, alternating")
    tot_f = tot_r = 0.0
    for name, (fast, slow) in pieces.items():
        fast(), slow()
        tf, tr = [], []
        for _ in range(repeat):
            tf.append(_cpu(fast, 1))
            tr.append(_cpu(slow, 1))
        f, r = min(tf), min(tr)
        tot_f, tot_r = tot_f + f, tot_r + r
        print(f"  {name:13s} fused {1e3 * f:7.1f}  reference {1e3 * r:7.1f}  ratio {f / r:.2f}")
    print(f"  {'total':13s} fused {1e3 * tot_f:7.1f}  reference {1e3 * tot_r:7.1f}  ratio {tot_f / tot_r:.2f}")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    if "--repeat" in sys.argv:
        args.remove(str(rep))
    main(*(int(a) for a in args[:2]), repeat=rep)
