"""Missions that scale (issue 17, part 3): OMNI and DIR at constant density, 10^3 .. 10^6 nodes.

    python benchmarks/bench_mission_scale.py [--sizes 1000,10000,100000,1000000] [--algorithms omni,dir]
        [--baseline-src DIR] [--repeat 2] [--threads-check 100000]

The area grows with n at the density of 10^5 nodes on 2 km x 2 km (side = 2000 sqrt(n / 10^5) m;
r = 150 m, h = 15 m, eps_s = 0.10 m, eps_L = 0.3 m, I_w = 10 m, uniform deployment). Each
mission runs in a fresh process (after a small warm-up mission, so numba's compilation is not
timed) that reports its wall time and its own peak resident memory. With ``--baseline-src`` the
same missions are run with another checkout of the library (e.g. main:
``git archive main src | tar -x -C /tmp/skyloc-main``, then ``--baseline-src /tmp/skyloc-main/src``),
measured in the same run, and the table prints the ratio baseline / this tree, the nodes each
leaves not localized, and whether both give the same results (a fingerprint of estimates,
reasons, waypoints used and measurements; a protocol change such as OMNI's recovery makes it differ).
The targets: 10^6 nodes in <= 8 s (OMNI), <= 5 s (DIR), <= 4 GiB. ``--threads-check N`` also
runs N nodes with 1 and with 2 threads and checks the results are bit-identical (and prints
numba's threading layer). The machine is shared: repeat (``--repeat``, the best is kept) and read
``uptime`` beside the numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

_CHILD = r"""
import hashlib, inspect, json, resource, sys, time
import numpy as np
from skyloc.planning.registry import get_planner
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

alg, n, side, threads, seed = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4], int(sys.argv[5])
entry = get_planner(alg)
sim = entry.simulate
kw = {}
if threads != "default":
    import importlib
    f = getattr(importlib.import_module(f"skyloc.mission.{alg}"), f"simulate_{alg}")
    if "threads" in inspect.signature(f).parameters:
        sim, kw = f, {"threads": int(threads)}
def mission(side, n, seed):
    sc = Scenario(Area(side, side), Radio(150.0, 0.10), Drone(15.0))
    plan = entry.make_plan(sc, precision=0.3, i_w=10.0)  # the simulators' input: their speed is measured
    return plan, sc, deploy_uniform(sc.area, n, seed)
p, sc, nodes = mission(300.0, 200, seed + 1)          # warm-up: numba compilation, imports
sim(p, nodes, sc, seed, **kw)
plan, sc, nodes = mission(side, n, seed)
t0 = time.perf_counter()
r = sim(plan, nodes, sc, seed, **kw)
t = time.perf_counter() - t0
h = hashlib.sha256()
for a in (r.estimates, r.reason, r.waypoints_used):
    h.update(np.ascontiguousarray(a).tobytes())
h.update(str(r.measurements).encode())
import numba
try:
    layer = str(numba.threading_layer())
except ValueError:  # no parallel kernel ran in this process (the strips run the serial ones)
    layer = "none ran"
layer += f" (configured {numba.config.THREADING_LAYER!r})"
print(json.dumps({"time": t, "rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
                  "fingerprint": h.hexdigest()[:16], "localized": float(r.localized.mean()),
                  "lost": int((~r.localized).sum()),
                  "worst": float(r.worst_error), "waypoints": int(plan.n_waypoints), "layer": layer}))
"""

TARGETS = {"omni": 8.0, "dir": 5.0}


def side_of(n: int) -> float:
    """Area side (m) at the density of 10^5 nodes on 2 km x 2 km."""
    return 2000.0 * math.sqrt(n / 1e5)


def run_child(alg: str, n: int, src: str | None, threads: str = "default", seed: int = 1) -> dict:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.path.abspath(src) + os.pathsep + env.get("PYTHONPATH", "")
    if threads != "default":
        env["SKYLOC_MISSION_THREADS"] = threads
    out = subprocess.run([sys.executable, "-c", _CHILD, alg, str(n), str(side_of(n)), threads, str(seed)],
                         capture_output=True, text=True, env=env, cwd="/tmp")
    if out.returncode != 0:
        raise SystemExit(f"mission {alg} n={n} ({src or 'this tree'}) failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def best_of(alg: str, n: int, src: str | None, repeat: int) -> dict:
    runs = [run_child(alg, n, src) for _ in range(repeat)]
    best = min(runs, key=lambda r: r["time"])
    assert len({r["fingerprint"] for r in runs}) == 1, "the same mission gave different results"
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,10000,100000,1000000")
    ap.add_argument("--algorithms", default="omni,dir")
    ap.add_argument("--baseline-src", default=None, help="src/ folder of the code to compare against")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--threads-check", type=int, default=0, help="nodes of the 1-vs-2-threads check (0: none)")
    a = ap.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}; "
          f"cores {len(os.sched_getaffinity(0))}", flush=True)
    met = True
    for alg in a.algorithms.split(","):
        print(f"\n{alg.upper()}  (eps_L = 0.3 m, I_w = 10 m, density 0.025 / m^2)")
        head = f"{'n':>8} {'side m':>7} {'time s':>8} {'peak GiB':>8} {'lost':>5}"
        if a.baseline_src:
            head += f" {'base s':>8} {'base GiB':>8} {'lost':>5} {'ratio':>6} {'same':>5}"
        print(head, flush=True)
        for n in sizes:
            t0 = time.perf_counter()
            r = best_of(alg, n, None, a.repeat)
            line = f"{n:>8d} {side_of(n):>7.0f} {r['time']:>8.2f} {r['rss_gib']:>8.2f} {r['lost']:>5d}"
            if a.baseline_src:
                b = best_of(alg, n, a.baseline_src, a.repeat)
                line += (f" {b['time']:>8.2f} {b['rss_gib']:>8.2f} {b['lost']:>5d} {b['time'] / r['time']:>5.2f}x"
                         f" {str(b['fingerprint'] == r['fingerprint']):>5}")
            if n >= 1_000_000:
                ok = r["time"] <= TARGETS[alg] and r["rss_gib"] <= 4.0
                met &= ok
                line += f"   target <= {TARGETS[alg]:g} s, <= 4 GiB: {'met' if ok else 'MISSED'}"
            print(line + f"   ({time.perf_counter() - t0:.0f} s wall)", flush=True)
        if a.threads_check:
            one = run_child(alg, a.threads_check, None, "1")
            two = run_child(alg, a.threads_check, None, "2")
            same = one["fingerprint"] == two["fingerprint"]
            met &= same
            print(f"threads: {a.threads_check} nodes, 1 thread {one['time']:.2f} s, 2 threads {two['time']:.2f} s,"
                  f" identical results: {same}; numba threading layer with 1 thread: {one['layer']},"
                  f" with 2: {two['layer']}", flush=True)
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
