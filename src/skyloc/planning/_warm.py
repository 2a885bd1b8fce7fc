"""Compile the numba kernels once into their on-disk caches: ``python -m skyloc.planning._warm``.

``make venv`` runs it after installing, so the first solve of a user does not pay numba's
compilation (the or-opt TSP kernels: about 105 s cold on a loaded 2-core machine, 9 s from the
cache, docs/decisions/perf.md sec. 11). Add a line here for any other ``cache=True`` kernel.
"""

from __future__ import annotations

import time

import numpy as np


def main() -> None:
    from .tsp import solve_tsp

    t0 = time.perf_counter()
    pts = np.random.default_rng(0).random((40, 2)) * 100.0
    for method in ("or-opt", "two-opt"):
        solve_tsp(pts, method=method)
    print(f"skyloc: numba kernels compiled and cached in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
