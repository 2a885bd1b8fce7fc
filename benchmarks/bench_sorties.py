"""Sortie splitting at field scale (issue 27): the leg matrix, and the whole split of a waypoint plan.

    python benchmarks/bench_sorties.py [--ref-size 600] [--sizes 600,3000,10000]
                                       [--split-sizes 300,1000,10000] [--battery-m 13000]

Leg matrix: the vectorised, blocked ``_leg_matrix`` against the former ``np.vectorize(path_time)``
(``_leg_matrix_reference``) at ``--ref-size`` waypoints (and that they agree), then the new one
alone at each of ``--sizes`` with its peak memory.

Whole split (``split_plan(..., check=True)``, the independent check included) of a waypoint plan:
uniform points on 3000 x 3000 m in the order of their default TSP tour, home at the middle, a
``--battery-m`` charge. At each size up to ``ROUTING_MAX_WAYPOINTS`` both OR-Tools routing (the
default there) and the cut of the flight order are timed on the same plan (total length and time
ratio in the same run); above it only the cut (OR-Tools needs two (n+1)^2 matrices and minutes).
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from skyloc.planning import sorties as S
from skyloc.planning.plan import Plan
from skyloc.planning.sorties import _leg_matrix, _leg_matrix_reference, split_plan
from skyloc.planning.tsp import solve_tsp
from skyloc.scenario import Drone


def waypoint_plan(n: int, side: float = 3000.0) -> Plan:
    """n uniform waypoints in TSP order, starting near the middle (a bee-like waypoint plan)."""
    pts = np.random.default_rng(n).random((n, 2)) * side
    pts[0] = side / 2
    order = solve_tsp(pts, seed=0).order
    w = pts[order[:-1]]
    return Plan("waypoints", w, np.full(n, -1), np.full(n, -1), np.vstack([w, w[:1]]), 30.0,
                params={"scan_rule": "waypoints", "scan_overlap": 0})


def bench_split(sizes, battery_m: float) -> None:
    drone = Drone(30)
    print(f"\nwhole split of a waypoint plan (uniform on 3000 x 3000 m, TSP order, battery {battery_m:g} m, "
          f"check included; tour cut above {S.ROUTING_MAX_WAYPOINTS} waypoints)")
    for n in sizes:
        plan = waypoint_plan(n)
        res = {}
        for how in ("ortools", "cut") if n <= S.ROUTING_MAX_WAYPOINTS else ("cut",):
            old = S.ROUTING_MAX_WAYPOINTS
            S.ROUTING_MAX_WAYPOINTS = old if how == "ortools" else 0
            try:
                t0 = time.perf_counter()
                sp = split_plan(plan, drone, battery_m=battery_m)
                res[how] = (time.perf_counter() - t0, sp)
            finally:
                S.ROUTING_MAX_WAYPOINTS = old
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        line = "  ".join(f"{how}: {t:.2f} s, {len(sp)} sorties, {sp.total_length_m / 1000:.1f} km, "
                         f"check {'ok' if sp.check.ok else 'FAILED'}" for how, (t, sp) in res.items())
        if len(res) == 2:
            line += (f"  -> cut/OR-Tools time x{res['cut'][0] / res['ortools'][0]:.3f}, "
                     f"length x{res['cut'][1].total_length_m / res['ortools'][1].total_length_m:.3f}")
        print(f"  n={n:6d} (plan {plan.length / 1000:.1f} km): {line}; peak RSS {rss:.0f} MiB", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref-size", type=int, default=600)
    ap.add_argument("--sizes", default="600,3000,10000")
    ap.add_argument("--split-sizes", default="300,1000,10000")
    ap.add_argument("--battery-m", type=float, default=13000.0)
    a = ap.parse_args()
    v, acc = 12.0, 2.5
    if a.ref_size:
        pts = np.random.default_rng(0).random((a.ref_size + 1, 2)) * 3000
        t0 = time.process_time()
        rd, rl = _leg_matrix_reference(pts, v, acc)
        t_ref = time.process_time() - t0
        t0 = time.process_time()
        d, legs = _leg_matrix(pts, v, acc)
        t_new = time.process_time() - t0
        same = bool(np.array_equal(d, rd) and np.allclose(legs, rl, rtol=1e-13, atol=0))
        print(f"{a.ref_size} waypoints: np.vectorize(path_time) {t_ref:.3f} s, _leg_matrix {t_new:.4f} s "
              f"-> x{t_ref / max(t_new, 1e-9):.0f}; same values: {same}")
    for n in (map(int, a.sizes.split(",")) if a.sizes else ()):
        pts = np.random.default_rng(n).random((n + 1, 2)) * 3000
        t0 = time.process_time()
        _leg_matrix(pts, v, acc)
        t = time.process_time() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{n} waypoints: _leg_matrix {t:.3f} s CPU, peak RSS {rss:.0f} MiB (two float64 {n + 1}^2 matrices)")
    if a.split_sizes:
        bench_split([int(x) for x in a.split_sizes.split(",")], a.battery_m)


if __name__ == "__main__":
    main()
