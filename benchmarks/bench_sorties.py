"""Sortie splitting's leg matrix (issue 27): the vectorised, blocked ``_leg_matrix`` against the
former ``np.vectorize(path_time)`` (``_leg_matrix_reference``), measured in the same run.

    python benchmarks/bench_sorties.py [--ref-size 600] [--sizes 600,3000,10000]

Prints the time of both at ``--ref-size`` waypoints (and that they agree), then the new one alone
at each of ``--sizes`` (the reference would take minutes there) with its peak memory.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from skyloc.planning.sorties import _leg_matrix, _leg_matrix_reference


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref-size", type=int, default=600)
    ap.add_argument("--sizes", default="600,3000,10000")
    a = ap.parse_args()
    v, acc = 12.0, 2.5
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
    for n in map(int, a.sizes.split(",")):
        pts = np.random.default_rng(n).random((n + 1, 2)) * 3000
        t0 = time.process_time()
        _leg_matrix(pts, v, acc)
        t = time.process_time() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{n} waypoints: _leg_matrix {t:.3f} s CPU, peak RSS {rss:.0f} MiB (two float64 {n + 1}^2 matrices)")


if __name__ == "__main__":
    main()
