"""The generic least-squares mission on SCAN against DIR's simulator, and RF's speed, in one run.

    python benchmarks/bench_baselines.py [--nodes 100000] [--side 2000] [--iw 2] [--repeat 3]
                                         [--rf-nodes 500] [--rf-ref-nodes 8]

Deploys ``--nodes`` sensors uniformly on a ``--side`` x ``--side`` area (r = 150 m, h = 15 m,
eps_s = 0.10 m), plans DIR (eps_L = 0.3 m, I_w = ``--iw``) and SCAN (default spacing
sqrt(r^2 - h^2) / 2, a ranging waypoint every I_w metres: the same ranging density), and times
:func:`skyloc.mission.dir.simulate_dir` and :func:`skyloc.mission.least_squares.simulate_least_squares`
on the same nodes, alternately, ``--repeat`` times (the machine is shared: the best of each is
compared). Prints the ratio SCAN / DIR; the target is <= 2. Then times RF (vectorized) against its
literal reference on a small case, checks they agree, and prints that ratio too.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform


def _peak_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20  # KiB on Linux


def _time(fn) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=100_000)
    ap.add_argument("--side", type=float, default=2000.0)
    ap.add_argument("--iw", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rf-nodes", type=int, default=500)
    ap.add_argument("--rf-ref-nodes", type=int, default=8)
    a = ap.parse_args(argv)

    from skyloc.mission.dir import simulate_dir
    from skyloc.mission.least_squares import simulate_least_squares
    from skyloc.planning.baselines import plan_scan
    from skyloc.planning.dir import plan_dir

    sc = Scenario(Area(a.side, a.side), Radio(150.0, 0.10), Drone(15.0))
    dplan = plan_dir(sc, 0.3, a.iw)  # the simulators' input: their speed is measured, no guarantee reported
    splan = plan_scan(sc, beacon_interval=a.iw)
    nodes = deploy_uniform(sc.area, a.nodes, a.seed)
    print(f"{a.nodes} nodes on {a.side:g} x {a.side:g} m, r = 150 m, h = 15 m; DIR eps_L = 0.3 m, I_w = {a.iw:g} m: "
          f"{dplan.n_waypoints} waypoints, {dplan.length / 1000:.1f} km; SCAN spacing "
          f"{splan.params['spacing']:.2f} m, a waypoint every {a.iw:g} m: {splan.n_waypoints} waypoints, "
          f"{splan.length / 1000:.1f} km")
    t_dir, t_scan = [], []
    for k in range(a.repeat):
        td, rd = _time(lambda: simulate_dir(dplan, nodes, sc, a.seed))
        ts, rs = _time(lambda: simulate_least_squares(splan, nodes, sc, a.seed))
        t_dir.append(td)
        t_scan.append(ts)
        print(f"  run {k + 1}: DIR {td:6.2f} s ({rd.measurements / a.nodes:.1f} ranges/node, "
              f"eps_L(M) {rd.worst_error:.4f} m)   SCAN least squares {ts:6.2f} s "
              f"({rs.measurements / a.nodes:.0f} ranges/node, eps_L(M) {rs.worst_error:.4f} m, "
              f"localized {100 * rs.localized_fraction:.2f} %)", flush=True)
    ratio = min(t_scan) / min(t_dir)
    print(f"best of {a.repeat}: DIR {min(t_dir):.2f} s, SCAN {min(t_scan):.2f} s -> ratio SCAN / DIR = {ratio:.2f} "
          f"(target <= 2: {'met' if ratio <= 2 else 'MISSED'}); peak memory {_peak_gib():.2f} GiB")

    from skyloc.mission.rf import run_rf, simulate_rf, simulate_rf_reference
    from skyloc.planning.baselines import plan_rf

    rsc = Scenario(Area(500.0, 500.0), Radio(150.0, 0.10), Drone(15.0))
    rn = deploy_uniform(rsc.area, a.rf_nodes, a.seed)
    t_rf, (plan, res) = _time(lambda: run_rf(rsc, rn, a.seed, beacon_interval=1.0))
    print(f"RF: {a.rf_nodes} nodes on 500 x 500 m, b_i = 1 m: {t_rf:.2f} s, {res.extra['beacons_sent']} beacons, "
          f"path {res.extra['path_length_m'] / 1000:.1f} km, localized {res.extra['localized_count']}, "
          f"mean error {np.nanmean(res.errors):.3f} m")
    small_sc = Scenario(Area(200.0, 200.0), Radio(60.0, 0.10), Drone(15.0))
    sn = deploy_uniform(small_sc.area, a.rf_ref_nodes, a.seed)
    splan_rf = plan_rf(small_sc, beacon_interval=1.0, max_legs=60, min_chord=40.0, seed=a.seed)
    tf, fast = _time(lambda: simulate_rf(splan_rf, sn, small_sc, a.seed))
    tr, ref = _time(lambda: simulate_rf_reference(splan_rf, sn, small_sc, a.seed))
    same = (np.array_equal(fast.extra["localized_at_beacon"], ref.extra["localized_at_beacon"])
            and np.array_equal(fast.estimates, ref.estimates, equal_nan=True))
    print(f"RF reference ({a.rf_ref_nodes} nodes, {ref.extra['beacons_sent']} beacons): literal {tr:.2f} s, "
          f"vectorized {tf:.3f} s -> speed-up {tr / max(tf, 1e-9):.0f}x; identical results: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
