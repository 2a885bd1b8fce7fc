"""``plan auto`` on a large field answers within its budget, check and Monte Carlo verification included.

    python benchmarks/bench_auto.py [--area 2000x2000] [--precision 0.3] [--repeat 3] [--budget 30]

Runs :func:`skyloc.workflows.auto.plan_auto` (the search, the finalists' plans, their split over
batteries, the independent check and the default ``--verify`` Monte Carlo missions) ``--repeat``
times and prints the median wall time against the budget (the issue's 30 s), and against a
reference measured in the same run: the work no optimizer can avoid -- designing, building,
checking, splitting and verifying the winning configuration once, as ``skyloc plan NAME`` plus
``skyloc simulate NAME`` would. The ratio is the price of the search; the machine is shared, so
timings are noisy: repeat them.
"""

from __future__ import annotations

import argparse
import statistics
import time

from skyloc.planning.registry import get_planner
from skyloc.planning.sorties import split_plan
from skyloc.scenario import Area, Drone, Radio, Scenario
from skyloc.workflows.auto import _verify, plan_auto


def _reference(res, area: Area, precision: float, seed: int) -> float:
    """Design + plan + check + split + verify of the winning configuration alone (seconds)."""
    w = res.winner
    t0 = time.perf_counter()
    sc = Scenario(area, Radio(150.0, 0.10), Drone(w.h))
    entry = get_planner(w.algorithm)
    entry.make_design(sc, precision=precision, i_w=w.i_w)
    plan = entry.make_plan(sc, precision=precision, i_w=w.i_w)
    assert entry.check(plan).ok
    sp = split_plan(plan, sc.drone, home=res.sorties.home, seed=seed)
    ver = _verify(entry, plan, sc, sp, res.verification["missions"], res.verification["nodes_per_mission"], seed)
    assert ver["verified"]
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--area", default="2000x2000")
    ap.add_argument("--precision", type=float, default=0.3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--budget", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    area = Area.parse(a.area)
    runs, refs = [], []
    res = None
    for i in range(a.repeat):
        t0 = time.perf_counter()
        res = plan_auto(area, a.precision, seed=a.seed)
        runs.append(time.perf_counter() - t0)
        refs.append(_reference(res, area, a.precision, a.seed))
        w = res.winner
        print(f"run {i + 1}: {runs[-1]:.1f} s (search {res.search['search_seconds']:.1f} s, "
              f"{res.search['evaluations']} designs); reference {refs[-1]:.1f} s; winner {w.algorithm.upper()} "
              f"h = {w.h:g} m, I_w = {w.i_w:g} m, {len(res.sorties)} sortie(s), mission {w.mission_time_s:.0f} s, "
              f"verified: {res.verification['summary']}", flush=True)
    t, ref = statistics.median(runs), statistics.median(refs)
    print(f"plan auto {a.area}: median {t:.1f} s over {a.repeat} runs; budget {a.budget:g} s -> "
          f"{t / a.budget:.2f} of the budget ({'OK' if t <= a.budget else 'OVER'}); "
          f"reference (the winner alone: plan, check, split, verify) {ref:.1f} s -> ratio {t / ref:.2f}")


if __name__ == "__main__":
    main()
