"""Mission simulators at scale, and their speed against the literal references, in one run.

    python benchmarks/bench_mission.py dir  [--nodes 100000] [--ref-nodes 2000] [--precision 0.3] [--iw 10]
    python benchmarks/bench_mission.py omni [same options]

Deploys ``--nodes`` sensors uniformly on a 2 km x 2 km area (r = 150 m, h = 15 m, eps_s = 0.10 m),
plans the static path for ``--precision`` / ``--iw``, and times one vectorized mission; then
times the vectorized simulator and the literal reference (Algorithms 2-3 for DIR, the loop of
Sec. 4.3.3 for OMNI) on ``--ref-nodes`` sensors of the same area, checks they agree, and prints
the speed ratio. The target for DIR: 10^5 nodes in <= 30 s and <= 4 GiB (peak resident memory
of this process, printed).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform


def _peak_gib() -> float:
    # ru_maxrss is in KiB on Linux.
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20


def _algorithms(name: str):
    """The planner from the registry, its simulator, and the literal reference simulator."""
    import importlib

    from skyloc.planning.registry import get_planner

    entry = get_planner(name)  # the simulators are measured; the plan is their input (no guarantee reported)
    ref = getattr(importlib.import_module(f"skyloc.mission.{name}"), f"simulate_{name}_reference")
    return (lambda sc, precision, iw: entry.make_plan(sc, precision=precision, i_w=iw)), entry.simulate, ref


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("algorithm", choices=["dir", "omni"])
    ap.add_argument("--nodes", type=int, default=100_000)
    ap.add_argument("--ref-nodes", type=int, default=2_000)
    ap.add_argument("--side", type=float, default=2000.0, help="area side (m)")
    ap.add_argument("--precision", type=float, default=0.3)
    ap.add_argument("--iw", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)

    plan_fn, fast, ref = _algorithms(a.algorithm)
    sc = Scenario(Area(a.side, a.side), Radio(150.0, 0.10), Drone(15.0))
    t0 = time.perf_counter()
    plan = plan_fn(sc, a.precision, a.iw)
    t_plan = time.perf_counter() - t0
    print(f"{a.algorithm.upper()}: area {a.side:g} x {a.side:g} m, r = 150 m, h = 15 m, eps_s = 0.10 m, "
          f"eps_L = {a.precision:g} m, I_w = {a.iw:g} m, d_min = {plan.guarantee['d_min']:.2f} m")
    print(f"plan: {plan.n_waypoints} waypoints, path {plan.length / 1000:.2f} km ({t_plan:.2f} s)")

    nodes = deploy_uniform(sc.area, a.nodes, a.seed)
    t0 = time.perf_counter()
    big = fast(plan, nodes, sc, a.seed)
    t_big = time.perf_counter() - t0
    mem = _peak_gib()
    ok = t_big <= 30.0 and mem <= 4.0
    print(f"fast      : {a.nodes:>7d} nodes in {t_big:7.2f} s, peak memory {mem:.2f} GiB, "
          f"localized {100 * big.localized_fraction:.2f} %, eps_L(M) = {big.worst_error:.4f} m "
          f"(<= {a.precision:g}: {big.worst_error <= a.precision}), "
          f"trilaterations/node {big.trilaterations.mean():.2f}  -> target (<= 30 s, <= 4 GiB) "
          f"{'met' if ok else 'MISSED'}")

    small = deploy_uniform(sc.area, a.ref_nodes, a.seed + 1)
    t0 = time.perf_counter()
    f_small = fast(plan, small, sc, a.seed)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    r_small = ref(plan, small, sc, a.seed)
    t_ref = time.perf_counter() - t0
    both = f_small.localized & r_small.localized
    diff = float(np.abs(f_small.estimates[both] - r_small.estimates[both]).max()) if both.any() else 0.0
    same = (np.array_equal(f_small.localized, r_small.localized) and f_small.measurements == r_small.measurements
            and np.array_equal(f_small.waypoints_used, r_small.waypoints_used))
    print(f"fast      : {a.ref_nodes:>7d} nodes in {t_fast:7.3f} s")
    print(f"reference : {a.ref_nodes:>7d} nodes in {t_ref:7.3f} s")
    print(f"speed ratio fast/reference at {a.ref_nodes} nodes: {t_ref / t_fast:.1f}x   "
          f"same localized/measurements/waypoints: {same}   max |estimate difference| {diff:.1e} m")
    return 0 if ok and same else 1


if __name__ == "__main__":
    sys.exit(main())
