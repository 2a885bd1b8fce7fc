"""Benchmarks of ch. 5: TSP backends against Held-Karp, the bees at 100 nodes, and batched
verifiable multilateration against its per-node reference.

    python benchmarks/bench_tsp.py [--quick]

Every timing is compared with a reference measured in the same run.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from skyloc.planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
from skyloc.planning.tsp import EXACT_MAX_POINTS, available_tsp_methods, solve_tsp
from skyloc.scenario import Area, deploy_uniform
from skyloc.secure.multilateration import (
    verifiable_multilateration,
    verifiable_multilateration_reference,
)
from skyloc.secure.verification import check_verification_path


def bench_tsp(sets: int) -> None:
    print(f"TSP on {EXACT_MAX_POINTS} random points of 500 x 500, {sets} sets (reference: Held-Karp)")
    methods = [m for m in available_tsp_methods() if m != "exact"]
    solve_tsp(deploy_uniform(Area(500, 500), 20, 0), method="two-opt")      # numba warm-up
    t_ref, opt = 0.0, []
    pts = [deploy_uniform(Area(500, 500), EXACT_MAX_POINTS, s) for s in range(sets)]
    for p in pts:
        t0 = time.perf_counter()
        opt.append(solve_tsp(p, method="exact").length)
        t_ref += time.perf_counter() - t0
    for m in methods:
        t, gap = 0.0, []
        for p, o in zip(pts, opt):
            t0 = time.perf_counter()
            gap.append(solve_tsp(p, method=m).length / o - 1)
            t += time.perf_counter() - t0
        print(f"  {m:13s} worst gap {100 * max(gap):6.3f} %  time {t / sets * 1e3:8.2f} ms  "
              f"speed ratio vs Held-Karp {t_ref / t:7.2f}x")


def bench_bees(n: int, sets: int) -> None:
    r, h, eps_p = 150.0, 30.0, 1.0
    lb = plan_localizer_bee(Area(1000, 1000), r, h)
    print(f"\nBees on 1000 x 1000, r = {r:g}, h = {h:g}, eps_P = {eps_p:g}, n = {n}, {sets} sets "
          f"(thesis, MATLAB: PreciseVerifierBee ~40 s and max 8.4 km at 100 nodes); LocalizerBee {lb.length:.0f} m")
    for name, fn in (("verifier-bee", plan_verifier_bee), ("precise-verifier-bee", plan_precise_verifier_bee)):
        ts, ls, ok = [], [], True
        for s in range(sets):
            pri = deploy_uniform(Area(1000, 1000), n, s)
            t0 = time.perf_counter()
            pl = fn(pri, r, h, eps_p, seed=s)
            ts.append(time.perf_counter() - t0)
            ls.append(pl.length)
            g = pl.guarantee
            ok &= check_verification_path(pl.waypoints, pri, r, h, g["r_tol"], g.get("d_min", 0.0),
                                          math.radians(g.get("beta_min_deg", 0.0)))["ok"]
        print(f"  {name:21s} mean {np.mean(ts):5.2f} s (max {max(ts):5.2f} s)  length mean {np.mean(ls):6.0f} m "
              f"max {max(ls):6.0f} m  constraints ok: {ok}  speed ratio vs thesis 40 s: {40 / np.mean(ts):5.1f}x")


def bench_multilateration(n: int) -> None:
    rng = np.random.default_rng(0)
    p = rng.random((n, 2)) * 100
    w = p[:, None, :] + rng.normal(0, 60, (n, 8, 2))
    g = np.hypot(*(w - p[:, None]).transpose(2, 0, 1))
    s = np.sqrt(g ** 2 + 900) + rng.uniform(-0.1, 0.1, g.shape) + np.where(rng.random(g.shape) < 0.3, 5.0, 0.0)
    mask = np.ones(g.shape, bool)
    t0 = time.perf_counter()
    a = verifiable_multilateration(w, s, mask, 30.0, 0.1, 1.0)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    b = verifiable_multilateration_reference(w, s, mask, 30.0, 0.1, 1.0)
    t_ref = time.perf_counter() - t0
    print(f"\nVerifiable multilateration, {n} nodes x 8 ranges: batched {t_fast * 1e3:.1f} ms, reference "
          f"{t_ref * 1e3:.1f} ms, speed ratio {t_ref / t_fast:.1f}x, same verdicts: {np.array_equal(a.reason, b.reason)}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    bench_tsp(3 if args.quick else 20)
    bench_bees(30 if args.quick else 100, 2 if args.quick else 5)
    bench_multilateration(300 if args.quick else 3000)
