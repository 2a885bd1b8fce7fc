"""Benchmarks of ch. 5: TSP backends against Held-Karp and against each other at n = 100 ... 1000,
fast-tsp's budget, the bees at 100 nodes with two TSP backends, and batched verifiable
multilateration against its per-node reference.

    python benchmarks/bench_tsp.py [--quick] [--sizes 100 200 500 1000] [--sets 5]
                                   [--only tsp-small,tsp-sizes,budget,bees,multilateration,default]
                                   [--full]   (default: 100, 1000, 3000, 10^4 points)

Every timing is compared with a reference measured in the same run. "Gap to the best tour" is
the excess over the shortest tour any backend found on that instance (LKH, when elkai is
installed, is within a fraction of a per cent of optimal at these sizes). Times are wall-clock
(``perf_counter``) per solve, each backend with its default stopping rule
(``solve_tsp(time_limit=None)``).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from skyloc.planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
from skyloc.planning.tsp import (
    DEFAULT_TSP_METHOD,
    EXACT_MAX_POINTS,
    available_tsp_methods,
    fast_tsp_budget,
    solve_tsp,
)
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


def bench_sizes(sizes, sets: int, too_slow: float = 10.0) -> None:
    """Every available backend at each size: mean / max gap to the best tour found, mean time.
    A backend slower than ``too_slow`` seconds per tour at one size is skipped at larger ones."""
    methods = [m for m in available_tsp_methods() if m != "exact"]
    for m in methods:                                   # imports, numba compilation
        solve_tsp(deploy_uniform(Area(1000, 1000), 30, 0), method=m)
    print(f"\nTSP on n random points of 1000 x 1000 m, {sets} sets per n; gap to the best tour of any "
          f"backend; default stopping rules (default backend: {DEFAULT_TSP_METHOD})")
    print(f"  {'n':>5} {'backend':13s} {'mean gap':>9} {'max gap':>9} {'mean time':>10} {'x fastest':>9}")
    for n in sizes:
        res = {m: [] for m in methods}
        for s in range(sets):
            p = deploy_uniform(Area(1000, 1000), n, 100 + s)
            for m in methods:
                t0 = time.perf_counter()
                length = solve_tsp(p, method=m, seed=s).length
                res[m].append((length, time.perf_counter() - t0))
        best = np.min([[v[0] for v in res[m]] for m in methods], axis=0)
        times = {m: np.mean([v[1] for v in res[m]]) for m in methods}
        fastest = min(times.values())
        for m in methods:
            gap = np.array([v[0] for v in res[m]]) / best - 1
            print(f"  {n:5d} {m:13s} {100 * gap.mean():8.3f}% {100 * gap.max():8.3f}% {times[m]:9.3f}s "
                  f"{times[m] / fastest:8.1f}x", flush=True)
        for m in [m for m in methods if times[m] > too_slow]:
            print(f"        {m} skipped at larger n (> {too_slow:g} s per tour)")
            methods.remove(m)


def bench_budget(sizes, sets: int) -> None:
    """fast-tsp's quality against its wall-clock budget (the reference: LKH when installed, else
    fast-tsp with 2 s), to choose the default budget rule."""
    have_lkh = "lkh" in available_tsp_methods()
    budgets = (0.02, 0.05, 0.1, 0.2, 0.5)
    print(f"\nfast-tsp mean gap vs budget ({sets} sets; reference {'LKH' if have_lkh else 'fast-tsp 2 s'}, "
          f"best of both); default budget = fast_tsp_budget(n)")
    print("  " + f"{'n':>5} " + " ".join(f"{b:>7g}s" for b in budgets) + "   default")
    for n in sizes:
        gaps = {b: [] for b in (*budgets, "default")}
        for s in range(sets):
            p = deploy_uniform(Area(1000, 1000), n, 200 + s)
            ref = solve_tsp(p, method="lkh").length if have_lkh else np.inf
            runs = {b: solve_tsp(p, method="fast-tsp", time_limit=b).length for b in budgets}
            runs["default"] = solve_tsp(p, method="fast-tsp").length
            ref = min(ref, *runs.values(), solve_tsp(p, method="fast-tsp", time_limit=2.0).length)
            for b, v in runs.items():
                gaps[b].append(v / ref - 1)
        print("  " + f"{n:5d} " + " ".join(f"{100 * np.mean(gaps[b]):7.3f}%" for b in budgets)
              + f"   {100 * np.mean(gaps['default']):7.3f}% ({fast_tsp_budget(n):g} s)")


def bench_bees(n: int, sets: int, backends=("two-opt", "fast-tsp")) -> None:
    r, h, eps_p = 150.0, 30.0, 1.0
    print(f"\nBees on 1000 x 1000, r = {r:g}, h = {h:g}, eps_P = {eps_p:g}, n = {n}, {sets} sets, per TSP backend "
          f"(thesis, MATLAB: PreciseVerifierBee ~40 s and max 8.4 km at 100 nodes)")
    for tsp in backends:
        t0 = time.perf_counter()
        lb = plan_localizer_bee(Area(1000, 1000), r, h, tsp=tsp)
        print(f"  [{tsp}] localizer-bee         {time.perf_counter() - t0:5.2f} s  length {lb.length:6.0f} m")
        for name, fn in (("verifier-bee", plan_verifier_bee), ("precise-verifier-bee", plan_precise_verifier_bee)):
            ts, ls, ok = [], [], True
            for s in range(sets):
                pri = deploy_uniform(Area(1000, 1000), n, s)
                t0 = time.perf_counter()
                pl = fn(pri, r, h, eps_p, seed=s, tsp=tsp)
                ts.append(time.perf_counter() - t0)
                ls.append(pl.length)
                g = pl.guarantee
                ok &= check_verification_path(pl.waypoints, pri, r, h, g["r_tol"], g.get("d_min", 0.0),
                                              math.radians(g.get("beta_min_deg", 0.0)))["ok"]
            print(f"  [{tsp}] {name:21s} mean {np.mean(ts):5.2f} s (max {max(ts):5.2f} s)  length mean "
                  f"{np.mean(ls):6.0f} m max {max(ls):6.0f} m  constraints ok: {ok}  "
                  f"speed ratio vs thesis 40 s: {40 / np.mean(ts):5.1f}x")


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
          f"{t_ref * 1e3:.1f} ms, speed ratio {t_ref / t_fast:.1f}x, "
          f"same verdicts: {np.array_equal(a.reason, b.reason)}")


def bench_default(sizes, sets: int, full: bool) -> None:
    """The default (or-opt) against fast-tsp at its default budget: length and time ratios (issue 27).

    Wall time per solve, the same instances, interleaved; the target is length <= 1.005 and time
    <= 3 x fast-tsp's, from 100 to 10^4 points. ``--full`` runs the sizes 100, 1000, 3000, 10000.
    fast-tsp stops on a wall-clock budget, the default on a kick count: on a shared core the wall
    ratio grows with the load (the default gets a share of the core, fast-tsp its budget anyway),
    so the run also prints the default's CPU time over fast-tsp's budget (what fast-tsp takes on an
    idle core) and the CPU share the default got (CPU / wall).
    """
    sizes = [100, 1000, 3000, 10000] if full else sizes
    print(f"default TSP ({DEFAULT_TSP_METHOD}) vs fast-tsp (default budget), {sets} sets of uniform points on "
          "1000 x 1000 m; two-opt (the reference) where it takes under a minute")
    solve_tsp(deploy_uniform(Area(500, 500), 50, 0), method=DEFAULT_TSP_METHOD)
    solve_tsp(deploy_uniform(Area(500, 500), 50, 0), method="fast-tsp")
    for n in sizes:
        lr, tr, cr, share, l2 = [], [], [], [], []
        for s in range(sets):
            p = deploy_uniform(Area(1000, 1000), n, 7000 + s)
            t0 = time.perf_counter()
            f = solve_tsp(p, method="fast-tsp")
            tf = time.perf_counter() - t0
            t0, c0 = time.perf_counter(), time.process_time()
            d = solve_tsp(p, method=DEFAULT_TSP_METHOD, seed=s)
            td, cd = time.perf_counter() - t0, time.process_time() - c0
            lr.append(d.length / f.length)
            tr.append(td / tf)
            cr.append(cd / fast_tsp_budget(n))
            share.append(cd / td)
            if n <= 1000:
                l2.append(solve_tsp(p, method="two-opt", seed=s).length / f.length)
        extra = f"; two-opt length x{np.mean(l2):.4f}" if l2 else ""
        print(f"  n={n:6d}: length x{np.mean(lr):.4f} (worst x{max(lr):.4f}), time x{np.mean(tr):.2f} "
              f"(worst x{max(tr):.2f}) vs fast-tsp; CPU x{np.mean(cr):.2f} (worst x{max(cr):.2f}) of its "
              f"{fast_tsp_budget(n):g} s budget, CPU share {np.mean(share):.0%}{extra}", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sizes", type=int, nargs="+", default=None)
    ap.add_argument("--sets", type=int, default=None)
    ap.add_argument("--only", default="tsp-small,tsp-sizes,budget,bees,multilateration,default")
    ap.add_argument("--full", action="store_true", help="default: sizes 100, 1000, 3000, 10000")
    args = ap.parse_args()
    only = set(args.only.split(","))
    sizes = args.sizes or ([100, 200] if args.quick else [100, 200, 500, 1000])
    sets = args.sets or (2 if args.quick else 5)
    if "tsp-small" in only:
        bench_tsp(3 if args.quick else 20)
    if "tsp-sizes" in only:
        bench_sizes(sizes, sets)
    if "budget" in only:
        bench_budget(sizes, sets)
    if "bees" in only:
        bench_bees(30 if args.quick else 100, 2 if args.quick else 5)
    if "multilateration" in only:
        bench_multilateration(300 if args.quick else 3000)
    if "default" in only:
        bench_default(args.sizes or ([100, 1000] if args.quick else [100, 1000, 3000]), args.sets or 2, args.full)
