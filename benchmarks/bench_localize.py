"""Localizing a large range log: time and peak memory (issue 13: 1e7 rows in <= 60 s, bounded memory).

    python benchmarks/bench_localize.py [rows] [ranges_per_node] [--keep] [--repeat N] [--workers W]

Writes a synthetic log (nodes on 2 km x 2 km, each ranged from ``ranges_per_node`` waypoints of
vertical scans within 120 m, drone errors gamma_d = 0.5, gamma_h = 0.2, eps_s = 0.1, 1 % of the
ranges lengthened by 1-20 m), then localizes it in a fresh process (``skyloc.localize.localize_log``)
and prints its wall time, its peak resident memory (the process, and the largest of the worker
processes that solve buckets in parallel), and as the reference measured in the same run the
time and memory of just *reading* the log with pandas in one piece (``pandas.read_csv``), before
and after each localization, and with pyarrow (``pyarrow.csv.read_csv``, issue 27's reference)
(the machine is shared: the ratio is the number to compare, with the
load average printed beside it). Every node's truth is checked against its certified bound.
skyloc's modules are compiled to bytecode first, as an installed copy's are (:func:`compiled_bytecode`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time
t = time.perf_counter()
if sys.argv[1] == "localize":
    from skyloc.localize import LocalizeOptions, localize_log
    workers = None if sys.argv[4] == "auto" else int(sys.argv[4])
    t_imp, marks = time.perf_counter(), []
    res = localize_log(sys.argv[2], LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2), skip_bad_rows=False,
                       workers=workers, progress=lambda msg: marks.append((time.perf_counter(), msg)))
    t_end = time.perf_counter()
    t_read = max((m[0] for m in marks if m[1].startswith("read")), default=t_imp)
    truth = json.load(open(sys.argv[3]))
    worst, loc, viol = 0.0, 0, 0
    for d in res.nodes:
        if d["x"] is None:
            continue
        loc += 1
        tx, ty = truth[d["node"]]
        e = ((d["x"] - tx) ** 2 + (d["y"] - ty) ** 2) ** 0.5
        viol += e > d["bound_m"]
        worst = max(worst, d["bound_m"])
    out = {"nodes": len(res.nodes), "localized": loc, "violations": viol, "worst_bound_m": worst,
           "outliers": sum(d["outliers"] for d in res.nodes), "rechecked": res.checked,
           "phases_s": [t_imp - t, t_read - t_imp, t_end - t_read],
           "seconds": t_end - t}  # imports and localize_log; not the truth check above
elif sys.argv[1] == "arrow":
    import pyarrow.csv as pacsv
    out = {"rows": pacsv.read_csv(sys.argv[2]).num_rows}
else:
    import pandas as pd
    df = pd.read_csv(sys.argv[2])
    out = {"rows": len(df)}
out.setdefault("seconds", time.perf_counter() - t)
out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
out["peak_rss_worker_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
cpu = {w: resource.getrusage(w).ru_utime + resource.getrusage(w).ru_stime
       for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)}
out["cpu_self_s"], out["cpu_workers_s"] = cpu[resource.RUSAGE_SELF], cpu[resource.RUSAGE_CHILDREN]
out["cpu_s"] = out["cpu_self_s"] + out["cpu_workers_s"]
print(json.dumps(out))
"""


def make_log(path: Path, truth_path: Path, rows: int, per_node: int, seed: int = 0) -> dict:
    """Write the synthetic log in blocks of nodes (bounded memory); return its NLOS count."""
    from skyloc.localize import write_range_log  # noqa: F401  (format reference)

    rng = np.random.default_rng(seed)
    n = max(1, rows // per_node)
    nodes = rng.uniform(0, 2000, (n, 2))
    h, eps, gd, gh = 15.0, 0.1, 0.5, 0.2
    nlos_total = 0
    truth = {}
    with open(path, "w") as fh:
        fh.write("time,node,x,y,z,range\n")
        for lo in range(0, n, 2000):
            P = nodes[lo:lo + 2000]
            m = len(P)
            # waypoints on vertical scans every 40 m, 5 m apart along them, within 120 m of P
            sx = np.floor(P[:, None, 0] / 40) * 40 + 40 * rng.integers(-3, 4, (m, per_node))
            wy = np.round((P[:, None, 1] + rng.uniform(-120, 120, (m, per_node))) / 5) * 5
            wx = sx
            roll = gd * np.sqrt(rng.random((m, per_node)))
            ang = rng.uniform(0, 2 * np.pi, (m, per_node))
            ax, ay = wx + roll * np.cos(ang), wy + roll * np.sin(ang)
            az = h + rng.uniform(-gh, gh, (m, per_node))
            s = (np.sqrt((ax - P[:, None, 0]) ** 2 + (ay - P[:, None, 1]) ** 2 + az ** 2)
                 + rng.uniform(-eps, eps, (m, per_node)))
            nlos = rng.random((m, per_node)) < 0.01
            s = s + np.where(nlos, rng.uniform(1, 20, (m, per_node)), 0.0)
            nlos_total += int((nlos & (s >= h)).sum())
            t = np.arange(per_node)[None, :] + 1000.0 * np.arange(lo, lo + m)[:, None]
            ids = np.repeat([f"n{i}" for i in range(lo, lo + m)], per_node)
            block = np.column_stack([t.ravel(), wx.ravel(), wy.ravel(), np.full(m * per_node, h), s.ravel()])
            ok = block[:, 4] >= h  # a range below the altitude has no ground distance: not logged
            lines = [f"{a:.1f},{i},{b:.3f},{c:.3f},{d:.1f},{e:.4f}\n"
                     for i, (a, b, c, d, e) in zip(ids[ok], block[ok])]
            fh.writelines(lines)
            truth.update({f"n{i}": [float(x), float(y)] for i, (x, y) in zip(range(lo, lo + m), P)})
    truth_path.write_text(json.dumps(truth))
    return {"nodes": n, "rows": n * per_node, "nlos": nlos_total}  # rows: before the below-altitude ones


def bench_log(rows: int, per_node: int = 300) -> Path:
    """The synthetic log of ``rows`` rows in the temp folder (written by :func:`make_log` if absent, then kept)."""
    folder = Path(tempfile.gettempdir()) / "skyloc-bench-localize"
    folder.mkdir(exist_ok=True)
    log = folder / f"log_{rows}_{per_node}.csv"
    if not log.exists():
        t = time.perf_counter()
        info = make_log(log, folder / f"truth_{rows}_{per_node}.json", rows, per_node)
        print(f"wrote {log} ({info['rows']:,} rows, {info['nodes']:,} nodes, {info['nlos']:,} NLOS) "
              f"in {time.perf_counter() - t:.0f} s; {log.stat().st_size / 1e6:.0f} MB")
    return log


def bench_records(rows: int, per_node: int = 300) -> tuple[np.ndarray, list[str]]:
    """The records of :func:`bench_log`'s log in one array, and its node names (the benchmarks of a bucket)."""
    from skyloc.localize.rangelog import RangeLogReader

    reader = RangeLogReader(bench_log(rows, per_node), 500_000)
    return np.concatenate(list(reader.chunks())), reader.node_names


def compiled_bytecode() -> None:
    """Compile skyloc's modules to bytecode once, as ``pip install`` does for an installed package.

    A checkout run with PYTHONDONTWRITEBYTECODE set (as in some sandboxes) would otherwise compile
    every skyloc source again in each fresh process (~0.08 s of the imports), which no installed
    copy does; numpy, numba and pyarrow are compiled at their install.
    """
    import compileall

    import skyloc

    compileall.compile_dir(Path(skyloc.__file__).parent, quiet=1)


def run(kind: str, log: Path, truth: Path, workers: str = "auto") -> dict:
    r = subprocess.run([sys.executable, "-c", CHILD, kind, str(log), str(truth), workers], capture_output=True,
                       text=True)
    if r.returncode:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(rows: int = 10_000_000, per_node: int = 300, keep: bool = False, repeat: int = 1,
         workers: str = "auto") -> None:
    log = bench_log(rows, per_node)
    truth = log.with_name(f"truth_{rows}_{per_node}.json")
    compiled_bytecode()
    for rep in range(repeat):
        load0 = os.getloadavg()[0]
        ref = run("read", log, truth)
        loc = run("localize", log, truth, workers)
        ref2 = run("read", log, truth)
        arrow = [run("arrow", log, truth) for _ in range(2)]
        arrow_s = min(a["seconds"] for a in arrow)
        read_s = (ref["seconds"] + ref2["seconds"]) / 2
        print(f"run {rep + 1}/{repeat}, load average {load0:.1f} -> {os.getloadavg()[0]:.1f} (2 cores shared)")
        print(f"  pandas.read_csv (whole file) : {ref['seconds']:7.1f} s before, {ref2['seconds']:.1f} s after "
              f"({ref['cpu_s']:.1f} s, {ref2['cpu_s']:.1f} s CPU), peak RSS {ref['peak_rss_mb']:7.0f} MB")
        print(f"  skyloc localize_log          : {loc['seconds']:7.1f} s ({loc['cpu_s']:.1f} s CPU: "
              f"{loc['cpu_self_s']:.1f} s this process, {loc['cpu_workers_s']:.1f} s workers), peak RSS "
              f"{loc['peak_rss_mb']:7.0f} MB + largest worker {loc['peak_rss_worker_mb']:.0f} MB (workers={workers})")
        imp, rd, sv = loc["phases_s"]
        print(f"  phases: imports {imp:.2f} s, read and spill {rd:.2f} s, solve {sv:.2f} s")
        print(f"  {loc['localized']:,}/{loc['nodes']:,} nodes localized, {loc['outliers']:,} outliers found, "
              f"{loc['violations']} truths outside their bound, worst bound {loc['worst_bound_m']:.3f} m, "
              f"{loc['rechecked']} bounds re-checked")
        read_cpu = (ref["cpu_s"] + ref2["cpu_s"]) / 2
        print(f"  time ratio localize/read: {loc['seconds'] / read_s:.2f}x wall, {loc['cpu_s'] / read_cpu:.2f}x CPU; "
              f"memory ratio: {loc['peak_rss_mb'] / ref['peak_rss_mb']:.2f}x; target <= 60 s")
        print(f"  pyarrow.csv.read_csv (whole file, best of 2, fresh process): {arrow_s:.1f} s "
              f"({min(a['cpu_s'] for a in arrow):.1f} s CPU) -> localize/pyarrow {loc['seconds'] / arrow_s:.2f}x wall, "
              f"{loc['cpu_s'] / min(a['cpu_s'] for a in arrow):.2f}x CPU (issue 27 target <= 3x)")
        if loc["violations"]:
            raise SystemExit("a truth lies outside its certified bound")
    if not keep:
        os.unlink(log)


if __name__ == "__main__":
    argv = sys.argv[1:]
    opt = {k: argv[i + 1] for i, k in enumerate(argv[:-1]) if k in ("--repeat", "--workers")}
    args = [a for i, a in enumerate(argv) if not a.startswith("--") and (i == 0 or argv[i - 1] not in opt)]
    main(int(args[0]) if args else 10_000_000, int(args[1]) if len(args) > 1 else 300, "--keep" in argv,
         int(opt.get("--repeat", 1)), opt.get("--workers", "auto"))
