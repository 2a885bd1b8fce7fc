"""VerifierBee / PreciseVerifierBee at field scale (issue 27): time against 4x the priors at the
same density, the all-pairs reference at the small size, and the independent checker. Times are
CPU seconds of this process (the machine is shared).

    python benchmarks/bench_bees_scale.py [--n 300] [--planners verifier,precise] [--tsp or-opt]
                                          [--reference] [--full-rounds] [--full]

Density of the issue's measurement: 300 priors on 3000 x 3000 m (r = 150, h = 30, eps_P = 1);
n and 4 n priors on sides 3000 sqrt(n / 300) m. ``--reference`` also plans n priors with the
former all-pairs searches (``indexed=False``, the slow reference), same TSP, and checks the plan
is identical. ``--full-rounds`` plans n priors regenerating every waypoint's candidates every round
(``incremental=False``, the round cache off) and checks the plan is identical. ``--full`` runs n = 2500
(10^4 priors at 4 n). Every ratio is measured in this run.
"""

from __future__ import annotations

import argparse
import math
import resource
import time

import numpy as np

from skyloc.planning.bees import _plan_verifier
from skyloc.scenario import Area, deploy_uniform
from skyloc.secure.verification import check_verification_path


def _plan(n, precise, tsp, indexed=True, seed=0, incremental=None):
    side = 3000.0 * math.sqrt(n / 300)
    pri = deploy_uniform(Area(side, side), n, seed)
    t0 = time.process_time()
    pl = _plan_verifier(pri, 150.0, 30.0, 1.0, precise=precise, eps_s=0.1, eps_l=None, beta_min=None, home=None,
                        tsp=tsp, seed=seed, max_iterations=50, min_gain=1e-3, indexed=indexed,
                        incremental=incremental)
    t = time.process_time() - t0
    g = pl.guarantee
    t0 = time.process_time()
    chk = check_verification_path(pl.waypoints, pri, 150.0, 30.0, g["r_tol"], g.get("d_min", 0.0),
                                  g.get("beta_min", 0.0))
    tc = time.process_time() - t0
    return pl, t, tc, chk["ok"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--planners", default="verifier,precise")
    ap.add_argument("--tsp", default=None, help="TSP backend (default: the library default)")
    ap.add_argument("--reference", action="store_true", help="also run the all-pairs reference at n")
    ap.add_argument("--full-rounds", action="store_true", help="also plan n without the round cache")
    ap.add_argument("--full", action="store_true", help="n = 2500, i.e. 10^4 priors at 4 n")
    a = ap.parse_args()
    n = 2500 if a.full else a.n
    _plan(12, True, a.tsp)                                       # numba compilation outside the timings
    for name in a.planners.split(","):
        precise = name == "precise"
        p1, t1, c1, ok1 = _plan(n, precise, a.tsp)
        p4, t4, c4, ok4 = _plan(4 * n, precise, a.tsp)
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{name:8s} n={n:5d}: plan {t1:7.2f} s  check {c1:6.2f} s  ok={ok1}  {p1.length:9.0f} m  "
              f"{p1.n_waypoints} wp")
        print(f"{name:8s} n={4 * n:5d}: plan {t4:7.2f} s  check {c4:6.2f} s  ok={ok4}  {p4.length:9.0f} m  "
              f"{p4.n_waypoints} wp")
        print(f"{name:8s} 4x priors -> plan time x{t4 / t1:.2f}, check time x{c4 / c1:.2f} (target <= 6); "
              f"peak RSS so far {rss:.0f} MiB")
        if a.full_rounds:
            pf, tf, _, _ = _plan(n, precise, a.tsp, incremental=False)
            same = np.array_equal(pf.waypoints, p1.waypoints) and pf.params["triangles"] == p1.params["triangles"]
            print(f"{name:8s} n={n:5d}: every candidate every round {tf:7.2f} s -> the round cache is x{tf / t1:.2f} "
                  f"faster; same plan: {same}")
        if a.reference:
            pr, tr, _, _ = _plan(n, precise, a.tsp, indexed=False)
            same = np.array_equal(pr.waypoints, p1.waypoints) and pr.params["triangles"] == p1.params["triangles"]
            print(f"{name:8s} n={n:5d}: all-pairs reference {tr:7.2f} s -> indexed is x{tr / t1:.2f} faster; "
                  f"same plan: {same}")


if __name__ == "__main__":
    main()
