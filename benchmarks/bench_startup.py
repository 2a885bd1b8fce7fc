"""CLI start-up (issue 27): ``skyloc --help`` and plan commands against ``python -c "import numpy"``.

    python benchmarks/bench_startup.py [--repeat 5] [--baselines]

``--baselines`` adds the baselines' plan commands (scan ... rf; their own work grows with the waypoints: rf
has 2 * 10^4). The bees and ``plan auto`` run numba kernels and Monte Carlo missions: not a start-up.

Each command runs in a fresh interpreter, best of ``--repeat`` wall times, interleaved with the
reference so a load change hits both. Targets: --help <= 3x, a plan command <= 5x the reference.
On a loaded machine the best times come from different moments; the median over the rounds of the
ratio to the same round's reference is printed beside it (steadier under load).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "import numpy (reference)": [sys.executable, "-c", "import numpy"],
    "skyloc --help": [sys.executable, "-m", "skyloc", "--help"],
    "skyloc plan omni --json": [sys.executable, "-m", "skyloc", "plan", "omni", "--json"],
    "skyloc plan dir --json": [sys.executable, "-m", "skyloc", "plan", "dir", "--json"],
}
BASELINES = ("scan", "double-scan", "hilbert", "s-curves", "lmat", "random-waypoint", "rf")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baselines", action="store_true", help="also the baselines' plan commands")
    a = ap.parse_args()
    if sys.flags.dont_write_bytecode:   # every run would compile skyloc's sources: 2-3x the start-up
        print("warning: PYTHONDONTWRITEBYTECODE is set, so no .pyc is cached and each run compiles the sources; "
              "unset it (env -u PYTHONDONTWRITEBYTECODE ...) for start-up numbers", file=sys.stderr)
    if a.baselines:
        COMMANDS.update({f"skyloc plan {b} --json": [sys.executable, "-m", "skyloc", "plan", b, "--json"]
                         for b in BASELINES})
    best = {k: float("inf") for k in COMMANDS}
    ratios: dict[str, list[float]] = {k: [] for k in COMMANDS}
    for _ in range(a.repeat):
        for name, cmd in COMMANDS.items():
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            t = time.perf_counter() - t0
            if name == "import numpy (reference)":
                ref_round = t
            best[name] = min(best[name], t)
            ratios[name].append(t / ref_round)
    ref = best["import numpy (reference)"]
    for name, t in best.items():
        target = 3 if "help" in name else 5
        extra = "" if "reference" in name else (f"  -> x{t / ref:.2f} (target <= {target}; median of rounds "
                                                f"x{statistics.median(ratios[name]):.2f})")
        print(f"{name:36s} {t:6.3f} s{extra}")


if __name__ == "__main__":
    main()
