"""The generic least-squares mission on SCAN against the DIR mission, same deployment, in one run.

    python benchmarks/bench_generic_mission.py [--nodes 100000] [--side 2000] [--iw 2] [--repeat 3]
                                               [--threads 0] [--chunk-pairs 16777216] [--profile 12]
                                               [--check-nodes 4096] [--time-reference] [--stages]
                                               [--stage-pairs 1000000]

Deploys ``--nodes`` sensors uniformly on a ``--side`` x ``--side`` area (r = 150 m, h = 15 m,
eps_s = 0.10 m), plans DIR (eps_L = 0.3 m, I_w = ``--iw``) and SCAN (default spacing
sqrt(r^2 - h^2) / 2, a ranging waypoint every I_w metres: the same ranging density), and times
:func:`skyloc.mission.dir.simulate_dir` and :func:`skyloc.mission.least_squares.simulate_least_squares`
on the same nodes, alternately, ``--repeat`` times. The machine is shared, so both the wall time
and the CPU time of the process (all its threads) are printed, with the load average; the ratio
SCAN / DIR of the best of each is the result (target <= 2 in wall time). ``--threads N`` sets
numba's thread count (0: numba's default, i.e. all cores); with 1 the wall and CPU ratios both
measure the work. Before timing, the fused mission is checked bit for bit against its
collecting reference on ``--check-nodes`` nodes (exit 1 if they differ; 4096 by default, above the
2048 nodes of a parallel launch). ``--profile K``
prints the top K entries (by own time) of a cProfile of one more SCAN run. ``--time-reference``
also times the collecting reference (the first implementation, which holds every range) once on all
nodes, last (it holds every range at once: several GiB at 10^5 nodes). ``--stages`` times the
same work unfused (the pipeline before the fused kernel: pairs_by_node in blocks of
``--stage-pairs`` pairs, the keyed measurement, a numpy filter, trilaterate_csr), stage by stage in
process CPU, and checks it gives the fused mission's estimates. Reports the peak RSS.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import resource
import time

import numpy as np

from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform


def _peak_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20  # KiB on Linux


def _time(fn) -> tuple[float, float, object]:
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def _stages(plan, nodes, sc, seed, chunk_pairs, scan_cpu, dir_cpu) -> None:
    """Process CPU of each stage of the same work *unfused*, built from the public pieces the fused
    kernel inlines (pairs_by_node, SimulatedSource.measure, a numpy filter, trilaterate_csr: the
    pipeline before the fused kernel), checked to give the fused mission's estimates."""
    from skyloc.mission import least_squares as ls
    from skyloc.mission.flight import reach
    from skyloc.mission.source import SimulatedSource
    from skyloc.model.trilateration import trilaterate_csr

    clock = time.process_time
    spent = dict.fromkeys(("pairs_by_node", "measure (keyed)", "usable filter", "trilaterate_csr"), 0.0)
    for _ in ls.pairs_by_node(plan.waypoints, nodes[:4096], reach(sc), chunk_pairs):   # compile outside the timing
        pass
    src = SimulatedSource(plan, nodes, sc, seed)
    pos = np.full((len(nodes), 2), np.nan)
    blocks = ls.pairs_by_node(plan.waypoints, nodes, reach(sc) + ls._PAD, chunk_pairs)
    t0 = clock()
    while True:
        t = clock()
        blk = next(blocks, None)
        spent["pairs_by_node"] += clock() - t
        if blk is None:
            break
        t = clock()
        m = src.measure(blk.wp_idx, blk.node_idx)
        spent["measure (keyed)"] += clock() - t
        t = clock()
        dist = np.where(m.in_range & ~m.below, m.ground, np.nan)   # the CSR kernel skips NaN
        spent["usable filter"] += clock() - t
        t = clock()
        pos[blk.who] = trilaterate_csr(blk.anchors, dist, blk.offsets).position
        spent["trilaterate_csr"] += clock() - t
    total = clock() - t0
    same = np.array_equal(pos, ls.simulate_least_squares(plan, nodes, sc, seed).estimates, equal_nan=True)
    print(f"the same work unfused, in blocks of {chunk_pairs} pairs (process cpu), estimates == fused mission: {same}")
    for k, v in spent.items():
        print(f"  {k:18s} {v:6.2f} s  {100 * v / total:4.0f} %  {v / dir_cpu:4.2f} x DIR")
    print(f"  {'total':18s} {total:6.2f} s        {total / dir_cpu:4.2f} x DIR   (fused: {scan_cpu:.2f} s, "
          f"{scan_cpu / dir_cpu:.2f} x DIR)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=100_000)
    ap.add_argument("--side", type=float, default=2000.0)
    ap.add_argument("--iw", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--chunk-pairs", type=int, default=1 << 24)
    ap.add_argument("--stage-pairs", type=int, default=1_000_000)
    ap.add_argument("--profile", type=int, default=12)
    ap.add_argument("--check-nodes", type=int, default=4096)
    ap.add_argument("--time-reference", action="store_true")
    ap.add_argument("--stages", action="store_true")
    a = ap.parse_args(argv)

    import numba

    from skyloc.mission.dir import simulate_dir
    from skyloc.mission.least_squares import (
        simulate_least_squares,
        simulate_least_squares_reference,
    )
    from skyloc.planning.baselines import plan_scan
    from skyloc.planning.dir import plan_dir

    if a.threads:
        numba.set_num_threads(a.threads)
    sc = Scenario(Area(a.side, a.side), Radio(150.0, 0.10), Drone(15.0))
    dplan = plan_dir(sc, 0.3, a.iw)  # the simulators' input: their speed is measured, no guarantee reported
    splan = plan_scan(sc, beacon_interval=a.iw)
    nodes = deploy_uniform(sc.area, a.nodes, a.seed)
    print(f"{a.nodes} nodes on {a.side:g} x {a.side:g} m, r = 150 m, h = 15 m; DIR eps_L = 0.3 m, I_w = {a.iw:g} m: "
          f"{dplan.n_waypoints} waypoints, {dplan.length / 1000:.1f} km; SCAN spacing "
          f"{splan.params['spacing']:.2f} m, a waypoint every {a.iw:g} m: {splan.n_waypoints} waypoints, "
          f"{splan.length / 1000:.1f} km; numba threads {numba.get_num_threads()}; {_load()}", flush=True)

    sub = nodes[: a.check_nodes]
    fast = simulate_least_squares(splan, sub, sc, a.seed, chunk_pairs=a.chunk_pairs)   # also compiles
    ref = simulate_least_squares_reference(splan, sub, sc, a.seed)
    same = (np.array_equal(fast.estimates, ref.estimates, equal_nan=True) and np.array_equal(fast.reason, ref.reason)
            and fast.measurements == ref.measurements)
    print(f"fused mission == collecting reference on {len(sub)} nodes, bit for bit: {same}", flush=True)
    simulate_dir(dplan, sub, sc, a.seed)   # compile DIR's kernels outside the timings

    t_dir, t_scan = [], []
    for k in range(a.repeat):
        wd, cd, rd = _time(lambda: simulate_dir(dplan, nodes, sc, a.seed))
        ws, cs, rs = _time(lambda: simulate_least_squares(splan, nodes, sc, a.seed, chunk_pairs=a.chunk_pairs))
        t_dir.append((wd, cd))
        t_scan.append((ws, cs))
        print(f"  run {k + 1}: DIR {wd:6.2f} s wall {cd:6.2f} s cpu ({rd.measurements / a.nodes:.1f} ranges/node, "
              f"eps_L(M) {rd.worst_error:.4f} m) | SCAN least squares {ws:6.2f} s wall {cs:6.2f} s cpu "
              f"({rs.measurements / a.nodes:.0f} ranges/node, eps_L(M) {rs.worst_error:.4f} m, "
              f"localized {100 * rs.localized_fraction:.2f} %); {_load()}", flush=True)
    d, s = np.array(t_dir), np.array(t_scan)
    ratio = s[:, 0].min() / d[:, 0].min()
    cpu_ratio = s[:, 1].min() / d[:, 1].min()
    print(f"best of {a.repeat}: DIR {d[:, 0].min():.2f} s wall / {d[:, 1].min():.2f} s cpu, SCAN {s[:, 0].min():.2f} s "
          f"wall / {s[:, 1].min():.2f} s cpu -> ratio SCAN / DIR = {ratio:.2f} wall "
          f"(target <= 2: {'met' if ratio <= 2 else 'MISSED'}), {cpu_ratio:.2f} cpu; "
          f"peak memory {_peak_gib():.2f} GiB", flush=True)

    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        simulate_least_squares(splan, nodes, sc, a.seed, chunk_pairs=a.chunk_pairs)
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(a.profile)
        print("profile of one SCAN run (own time):")
        print("\n".join(line for line in buf.getvalue().splitlines() if line.strip())[:6000])
    if a.stages:
        _stages(splan, nodes, sc, a.seed, a.stage_pairs, float(s[:, 1].min()), float(d[:, 1].min()))
    if a.time_reference:
        wr, cr, _ = _time(lambda: simulate_least_squares_reference(splan, nodes, sc, a.seed))
        print(f"collecting reference on all nodes: {wr:.2f} s wall, {cr:.2f} s cpu -> the fused mission is "
              f"{wr / s[:, 0].min():.1f}x faster (wall); peak memory now {_peak_gib():.2f} GiB; {_load()}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
