"""Benchmark: DF-RGG / DI-RGG of m = 5e5 nodes at alpha*, built and its components found.

For each fading parameter n (and the matching ideal sector theta(n)) it times, in this process:

1. the fast beam-restricted builder + union–find at ``--nodes`` (default 500,000, Fig. 6.6's size);
2. the naive candidate-pair builder (every pair within the maximum range r_G(alpha), then the
   Eq. (6.7) filter) and the fast builder on the SAME graph at a size the naive one can finish
   (about ``--budget`` candidate pairs); both edge sets are checked identical and the speed
   ratio naive/fast is printed, plus the naive time extrapolated (linearly in candidate pairs) to
   ``--nodes``; for the n of ``--naive-full`` (default 16, the widest beam) the naive builder is
   also run at ``--nodes`` itself, so one ratio is measured at full size.

Peak memory is the process's ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` (an upper bound for
every configuration). Target of issue 6: <= 60 s and <= 8 GiB per configuration at m = 5e5.

Run: ``.venv/bin/python benchmarks/bench_connectivity.py [--ns 16,32,...,1024] [--json]``
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time

import numpy as np

from skyloc.connectivity import connectivity, edges_fast, edges_naive, iter_edges, sample_mesh
from skyloc.model.gain import FadingGain, IdealGain


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=500_000)
    ap.add_argument("--ns", default="16,32,64,128,256,512,1024")
    ap.add_argument("--budget", type=float, default=1.5e8, help="candidate pairs for the naive run")
    ap.add_argument("--naive-full", default="16", help="n's for which naive also runs at --nodes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    ns = [int(t) for t in args.ns.split(",")]
    naive_full = {int(t) for t in args.naive_full.split(",") if t.strip()}
    m = args.nodes
    c = math.log(math.log(m))  # the CLI's and experiments' default c(m)

    # compile the kernels outside the timings
    for g in (FadingGain(16), IdealGain.matching(16)):
        w = sample_mesh(500, g, c=c, seed=1)
        edges_fast(w), edges_naive(w)

    rows = []
    for n in ns:
        for gain in (FadingGain(n), IdealGain.matching(n)):
            label = f"fading n={n}" if gain.kind == "fading" else f"ideal theta({n})={math.degrees(gain.theta):.2f}deg"

            def run_big(gain=gain):
                mesh = sample_mesh(m, gain, None, c=c, seed=args.seed)
                return connectivity(m, iter_edges(mesh, "fast"))

            res, t_big = timed(run_big)
            # naive comparison at a size it can finish: candidates ~ m (log m + c) / gamma / 2
            m_small = m
            while m_small > 1000:
                cand = m_small * min(m_small, (math.log(m_small) + math.log(math.log(m_small))) / gain.gamma) / 2
                if cand <= args.budget:
                    break
                m_small = int(m_small / 1.25)
            cs = math.log(math.log(m_small))
            small = sample_mesh(m_small, gain, None, c=cs, seed=args.seed + 1)
            e_naive, t_naive = timed(lambda small=small: edges_naive(small))
            e_fast, t_fast = timed(lambda small=small: edges_fast(small))
            same = bool(np.array_equal(e_naive, e_fast))
            cand_small = m_small * min(m_small, (math.log(m_small) + cs) / gain.gamma) / 2
            cand_big = m * min(m, (math.log(m) + c) / gain.gamma) / 2
            row = {"model": gain.kind, "n": n, "theta_deg": math.degrees(gain.theta), "nodes": m,
                   "alpha": gain.alpha_opt, "edges": res.edges,
                   "largest_component_fraction": res.largest_component_fraction,
                   "seconds": t_big, "peak_mib": peak_mib(),
                   "naive_nodes": m_small, "naive_seconds": t_naive, "fast_seconds_same_graph": t_fast,
                   "speedup_same_graph": t_naive / t_fast if t_fast > 0 else math.inf,
                   "identical_edges": same,
                   "naive_seconds_extrapolated": t_naive * cand_big / cand_small,
                   "speedup_extrapolated": t_naive * cand_big / cand_small / t_big}
            if n in naive_full:
                def run_naive_big(gain=gain):
                    mesh = sample_mesh(m, gain, None, c=c, seed=args.seed)
                    return connectivity(m, iter_edges(mesh, "naive"))

                res_nb, t_nb = timed(run_naive_big)
                row["naive_seconds_full"] = t_nb
                row["speedup_full"] = t_nb / t_big
                row["identical_edges"] = same and res_nb.edges == res.edges and (
                    res_nb.largest_component_fraction == res.largest_component_fraction)
            rows.append(row)
            if not args.json:
                print(f"{label:28s} m={m}: {t_big:6.2f} s, {res.edges:9d} edges, largest "
                      f"{100 * res.largest_component_fraction:6.2f} %, peak {row['peak_mib']:7.0f} MiB | "
                      f"naive m={m_small}: {t_naive:6.2f} s vs fast {t_fast:5.3f} s "
                      f"(x{row['speedup_same_graph']:.0f}, identical={same}); naive at m={m} "
                      f"~{row['naive_seconds_extrapolated']:.0f} s (x{row['speedup_extrapolated']:.0f})"
                      + (f"; measured {row['naive_seconds_full']:.1f} s (x{row['speedup_full']:.1f})"
                         if "naive_seconds_full" in row else ""),
                      flush=True)
    worst = max(r["seconds"] for r in rows)
    ok = worst <= 60 and peak_mib() <= 8 * 1024 and all(r["identical_edges"] for r in rows)
    if args.json:
        print(json.dumps({"rows": rows, "worst_seconds": worst, "peak_mib": peak_mib(), "ok": ok}, indent=2))
    else:
        print(f"worst {worst:.2f} s, process peak {peak_mib():.0f} MiB -> "
              f"{'within' if ok else 'OUTSIDE'} the 60 s / 8 GiB target")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
