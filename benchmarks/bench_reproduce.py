"""Benchmark of `skyloc reproduce`: where the time goes, and what the worker pool buys.

Two modes:

* ``python benchmarks/bench_reproduce.py [--ids fig4.6,fig6.5] [--full] [--jobs 2]`` runs the
  experiments twice into fresh stores -- serially (the reference, measured in the same run) and on
  a pool of ``--jobs`` processes -- prints both wall times and their ratio, and checks that both
  runs stored the same results (timing fields aside). Default: every experiment at --quick sizes.
* ``python benchmarks/bench_reproduce.py --store results`` reads the store of a finished run and
  prints, per experiment, its tasks, their summed and longest compute time, and the lower bound of
  the wall time on N workers, max(sum / N, longest task): the experiments worth splitting finer
  are those whose longest task approaches that bound.

The machine is shared: repeat the measurement, and read ratios, not absolute times.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

#: Result fields that are measurements of the machine (CPU time), not reproducible numbers.
TIMING_KEYS = {"seconds", "cpu_s"}


def _strip_timing(value):
    if isinstance(value, dict):
        return {k: _strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [_strip_timing(v) for v in value]
    return value


def _rows(out: Path) -> dict:
    db = sqlite3.connect(out / "tasks.sqlite")
    try:
        return {k: (fn, v) for k, fn, v in db.execute("SELECT key, fn, value FROM results")}
    finally:
        db.close()


def _comparable(rows: dict) -> dict:
    # TSP and bee tasks carry CPU times inside lists ([length, seconds, ...]): compare their lengths only
    out = {}
    for k, (fn, v) in rows.items():
        val = _strip_timing(json.loads(v))
        if fn.endswith("fig5_3_tours"):  # {method: [length, CPU s, curve]}; OR-Tools is time-limited
            val = {m: x[0] for m, x in val.items() if m != "ortools"}
        elif fn.endswith("fig5_7_plan"):  # [length, CPU s, waypoints, ok]
            val = [val[0], val[2], val[3]]
        out[k] = val
    return out


def run(ids: list[str], quick: bool, jobs: int) -> int:
    from skyloc.experiments.executors import ProcessExecutor, SerialExecutor
    from skyloc.experiments.runner import run_experiments

    base = Path(tempfile.mkdtemp(prefix="bench-reproduce-"))
    times = {}
    for name, make in (("serial", SerialExecutor), (f"pool x{jobs}", lambda: ProcessExecutor(jobs))):
        t0 = time.perf_counter()
        with make() as ex:
            run_experiments(ids, out=base / name.split()[0], quick=quick, executor=ex)
        times[name] = time.perf_counter() - t0
        print(f"{name:>10}: {times[name]:8.1f} s", flush=True)
    a, b = _comparable(_rows(base / "serial")), _comparable(_rows(base / "pool"))
    same = a == b
    ratio = times["serial"] / times[f"pool x{jobs}"]
    print(f"speed-up of the pool over serial: {ratio:.2f}x on {jobs} workers ({len(a)} tasks, "
          f"{'identical' if same else 'DIFFERENT'} results)")
    print(f"stores in {base}")
    return 0 if same else 1


def analyze(store: Path, workers: list[int]) -> int:
    db = sqlite3.connect(f"file:{store / 'tasks.sqlite'}?mode=ro", uri=True)
    rows = db.execute("SELECT experiment, COUNT(*), SUM(seconds), MAX(seconds) FROM results GROUP BY experiment "
                      "ORDER BY SUM(seconds) DESC").fetchall()
    total = sum(r[2] or 0 for r in rows)
    longest = max((r[3] or 0 for r in rows), default=0.0)
    print(f"{'experiment':<12}{'tasks':>7}{'sum (s)':>10}{'longest (s)':>13}{'share':>8}")
    for exp, n, s, mx in rows:
        print(f"{exp:<12}{n:>7}{s or 0:>10.1f}{mx or 0:>13.2f}{100 * (s or 0) / max(total, 1e-9):>7.1f}%")
    print(f"{'all':<12}{sum(r[1] for r in rows):>7}{total:>10.1f}{longest:>13.2f}")
    for w in workers:
        print(f"lower bound of the task time on {w} workers: max({total:.0f} / {w}, {longest:.1f}) = "
              f"{max(total / w, longest):.0f} s (plus start-up and the reduce steps)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ids", default="all", help="comma-separated experiment ids, or all")
    ap.add_argument("--full", action="store_true", help="full sizes (default: --quick sizes)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--store", type=Path, help="analyze the store of this results folder instead of running")
    a = ap.parse_args(argv)
    if a.store is not None:
        return analyze(a.store, sorted({1, a.jobs, 2, 4, 8}))
    from skyloc.experiments import all_experiments

    ids = [e.id for e in all_experiments()] if a.ids == "all" else a.ids.split(",")
    return run(ids, not a.full, a.jobs)


if __name__ == "__main__":
    sys.exit(main())
