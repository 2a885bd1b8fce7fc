"""Trilateration (Eq. 3.8): skyloc's fused kernel vs a vectorized-numpy peer vs per-node scipy.

    python benchmarks/bench_trilateration.py [--n 10000 100000 1000000] [--threads 1]
                                             [--scipy-nodes 2000] [--repeat 3]

Random nodes in 500 m x 500 m, anchors uniform within +-150 m of each node, ranges with uniform
+-0.1 m noise; k = 3 ranges per node (padded input, :func:`trilaterate`) and k uniform in 3..10
(ragged input, :func:`trilaterate_csr`; the numpy peer gets it padded to 10 with a mask).

* **numpy peer**: what a strong user writes in numpy -- the linear initial guess and 3 Gauss-Newton
  steps, vectorized over nodes (no convergence test, no status).
* **scipy**: ``least_squares(method="lm")`` per node, on the first ``--scipy-nodes`` nodes (its
  rate is per node, so a subset measures it).

Every timing is the best of ``--repeat`` runs in this process, with ``--threads`` numba threads
("per core" = 1 thread). Wall-clock and CPU (process) times are both printed: on a shared machine
the CPU time is the fairer per-core measure: the target and "x numpy" (numpy CPU / skyloc CPU)
use it; "x scipy" compares wall-clock rates. Printed: times, nodes/s, the ratios to both peers measured here, the
targets of issue 17 (>= 5e6 nodes/s per core at k = 3, >= 2e6 at k <= 10), and the unconverged
count: skyloc's NOT_CONVERGED nodes, and among them those on which scipy converges (target 0).
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np

from skyloc.model.trilateration import (
    NOT_CONVERGED,
    OK,
    trilaterate,
    trilaterate_csr,
    trilaterate_reference,
)

TARGETS = {"3": 5e6, "3-10": 2e6}


def make_nodes(n: int, kmode: str, seed: int = 0):
    """CSR problem: anchors (m, 2), ranges (m,), offsets (n + 1,), true positions (n, 2)."""
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2)) * 500.0
    k = np.full(n, 3) if kmode == "3" else rng.integers(3, 11, n)
    offsets = np.concatenate([[0], np.cumsum(k)])
    owner = np.repeat(np.arange(n), k)
    a = p[owner] + rng.uniform(-150.0, 150.0, (offsets[-1], 2))
    d = np.hypot(*(a - p[owner]).T) + rng.uniform(-0.1, 0.1, offsets[-1])
    return a, d, offsets, p


def padded(a, d, offsets, kmax):
    """(n, kmax, 2) anchors, (n, kmax) ranges and mask from CSR."""
    n = len(offsets) - 1
    k = np.diff(offsets)
    col = np.arange(len(d)) - np.repeat(offsets[:-1], k)
    row = np.repeat(np.arange(n), k)
    A = np.zeros((n, kmax, 2))
    D = np.zeros((n, kmax))
    M = np.zeros((n, kmax), bool)
    A[row, col], D[row, col], M[row, col] = a, d, True
    return A, D, M


def numpy_peer(A, D, M, steps: int = 3):
    """Linear initial guess + ``steps`` Gauss-Newton steps, vectorized over nodes (the peer)."""
    w = M.astype(float)
    k = w.sum(1)
    mean = (A * w[..., None]).sum(1) / k[:, None]
    u = (A - mean[:, None]) * w[..., None]
    q = (np.sum(u * u, -1) - D * D) * w
    qbar = q.sum(1) / k
    sxx, syy, sxy = (u[..., 0] ** 2).sum(1), (u[..., 1] ** 2).sum(1), (u[..., 0] * u[..., 1]).sum(1)
    b1 = 0.5 * ((u[..., 0] * q).sum(1) - qbar * u[..., 0].sum(1))
    b2 = 0.5 * ((u[..., 1] * q).sum(1) - qbar * u[..., 1].sum(1))
    det = sxx * syy - sxy * sxy
    x = np.stack([(syy * b1 - sxy * b2) / det, (sxx * b2 - sxy * b1) / det], 1) + mean
    for _ in range(steps):
        diff = x[:, None] - A
        rho = np.hypot(diff[..., 0], diff[..., 1])
        r = (rho - D) * w
        J = diff / np.where(rho > 0, rho, 1.0)[..., None] * w[..., None]
        h11, h12, h22 = (J[..., 0] ** 2).sum(1), (J[..., 0] * J[..., 1]).sum(1), (J[..., 1] ** 2).sum(1)
        g1, g2 = (J[..., 0] * r).sum(1), (J[..., 1] * r).sum(1)
        det = h11 * h22 - h12 * h12
        x = x - np.stack([(h22 * g1 - h12 * g2) / det, (h11 * g2 - h12 * g1) / det], 1)
    return x


def best_of(fn, repeat):
    """Best wall-clock and best CPU (process) time of ``repeat`` runs, and the last result."""
    wall, cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--threads", type=int, default=1, help="numba threads (1 = per core)")
    ap.add_argument("--scipy-nodes", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    import numba

    numba.set_num_threads(args.threads)
    a, d, off, _ = make_nodes(100, "3-10")
    trilaterate_csr(a, d, off)                                           # load / compile, serial
    trilaterate_csr(*make_nodes(5000, "3")[:3])                          # and parallel kernels
    print(f"numba threads: {args.threads}; best of {args.repeat}; scipy on the first "
          f"{args.scipy_nodes} nodes of each set")
    print(f"{'k':>5} {'n':>8} | {'skyloc s':>9} {'cpu s':>7} {'nodes/cpu-s':>11} | {'numpy s':>8} {'x numpy':>8} | "
          f"{'scipy n/s':>9} {'x scipy':>8} | {'|d| vs scipy':>12} {'not conv':>8} {'scipy conv':>10} | target")
    for kmode in ("3", "3-10"):
        for n in args.n:
            a, d, off, _ = make_nodes(n, kmode)
            A, D, M = padded(a, d, off, 3 if kmode == "3" else 10)
            # partial binds this iteration's arrays (a lambda would read the loop variables when called)
            if kmode == "3":
                t_sky, c_sky, res = best_of(partial(trilaterate, A, D), args.repeat)
            else:
                t_sky, c_sky, res = best_of(partial(trilaterate_csr, a, d, off), args.repeat)
            t_np, c_np, _ = best_of(partial(numpy_peer, A, D, M), args.repeat)
            m = min(n, args.scipy_nodes)
            t0 = time.perf_counter()
            ref = trilaterate_reference(A[:m], D[:m], mask=M[:m])
            t_sp = time.perf_counter() - t0
            both = res.ok[:m] & ref.ok
            diff = float(np.abs(res.position[:m][both] - ref.position[both]).max()) if both.any() else np.nan
            bad = np.flatnonzero(res.status == NOT_CONVERGED)
            scipy_conv = int((trilaterate_reference(A[bad], D[bad], mask=M[bad]).status == OK).sum()) if bad.size else 0
            rate = n / c_sky                      # nodes per CPU second, all threads counted
            ok = rate >= TARGETS[kmode]
            print(f"{kmode:>5} {n:>8d} | {t_sky:9.4f} {c_sky:7.3f} {rate:11.3e} | {t_np:8.3f} {c_np / c_sky:7.1f}x | "
                  f"{m / t_sp:9.0f} {(n / t_sky) / (m / t_sp):7.0f}x | {diff:12.2e} {bad.size:8d} {scipy_conv:10d} | "
                  f">= {TARGETS[kmode]:.0e}/core {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
