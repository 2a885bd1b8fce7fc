"""Batched trilateration vs the per-node scipy reference, same inputs, same run.

    python benchmarks/bench_trilateration.py [n_nodes]

Prints nodes/second for both and the speed ratio; checks the answers agree.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from skyloc.model.trilateration import trilaterate, trilaterate_reference


def main(n: int = 200_000, n_ref: int = 2_000) -> None:
    rng = np.random.default_rng(0)
    P = rng.random((n, 2)) * 500
    A = P[:, None, :] + rng.uniform(-150, 150, (n, 3, 2))
    d = np.hypot(*(A - P[:, None, :]).transpose(2, 0, 1)) + rng.uniform(-0.1, 0.1, (n, 3))
    t = time.perf_counter()
    fast = trilaterate(A, d)
    t_fast = time.perf_counter() - t
    t = time.perf_counter()
    ref = trilaterate_reference(A[:n_ref], d[:n_ref])
    t_ref = time.perf_counter() - t
    ok = fast.ok[:n_ref] & ref.ok
    diff = np.abs(fast.position[:n_ref][ok] - ref.position[ok]).max()
    rate_fast, rate_ref = n / t_fast, n_ref / t_ref
    print(f"batched : {n:>8d} nodes in {t_fast:7.3f} s  ({rate_fast:,.0f} nodes/s)")
    print(f"scipy   : {n_ref:>8d} nodes in {t_ref:7.3f} s  ({rate_ref:,.0f} nodes/s)")
    print(f"speed ratio batched/reference: {rate_fast / rate_ref:.1f}x   max |difference| {diff:.2e} m")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
