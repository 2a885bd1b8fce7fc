"""The bucket workers of ``localize_log`` (issue 27): CPU of two workers solving at once, before/after.

    python benchmarks/bench_localize_workers.py [rows] [--repeat N]

Two processes forked at once (as ``localize_log``'s pool on 2 cores) each deduplicate and solve a
bucket of ``rows`` rows twice (``solve._solve_bucket``, the re-check included). "before": the
parallel least-squares kernel (one OpenMP team per worker) and the bucket read with
``np.fromfile``; "after": what the pool's workers do now (``solve._worker_init``: the serial
kernels; ``solve._load_bucket``: the file mapped). Both in the same run, alternating; the number
to compare is the ratio of the workers' CPU (best of ``--repeat``), the machine being shared.
The results of both must be equal. The log is ``bench_localize.py``'s (written if missing).
"""

from __future__ import annotations

import os
import pickle
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_localize import make_log  # noqa: E402


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def two_workers(after: bool, path: str, names: list, opts) -> tuple[float, float, bytes]:
    """Wall and CPU seconds of two forked workers solving the bucket twice each; one's results."""
    from skyloc.localize import solve
    from skyloc.localize.rangelog import RECORD_DTYPE

    wall, cpu = time.perf_counter(), _children_cpu()
    kids = []
    for _ in range(2):
        rd, wr = os.pipe()
        pid = os.fork()
        if pid == 0:  # a worker
            os.close(rd)
            if after:
                solve._worker_init(opts)
            else:
                solve._warm_up(opts)
            for _ in range(2):
                part = path if after else np.fromfile(path, RECORD_DTYPE)
                res = solve._solve_bucket((part, 0, 1, names, opts, True, False, 9, False))
            with os.fdopen(wr, "wb") as fh:
                fh.write(pickle.dumps(res[2]))
            os._exit(0)
        os.close(wr)
        kids.append((pid, rd))
    out = b""
    for pid, rd in kids:
        with os.fdopen(rd, "rb") as fh:
            out = fh.read()
        os.waitpid(pid, 0)
    return time.perf_counter() - wall, _children_cpu() - cpu, out


def main(rows: int = 1_000_000, repeat: int = 3) -> None:
    from skyloc.localize import LocalizeOptions, solve
    from skyloc.localize.multilog import open_range_logs

    folder = Path(tempfile.gettempdir()) / "skyloc-bench-localize"
    folder.mkdir(exist_ok=True)
    log = folder / f"log_{rows}_300.csv"
    if not log.exists():
        make_log(log, folder / f"truth_{rows}_300.json", rows, 300)
    reader = open_range_logs([log], 500_000, None)
    rec = np.concatenate(list(reader.chunks()))
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    with tempfile.TemporaryDirectory(prefix="skyloc-bench-") as tmp:
        path = os.path.join(tmp, "b0.bin")
        rec.tofile(path)
        del rec
        best: dict[bool, tuple[float, float]] = {}
        outs = {}
        for _ in range(repeat):
            for after in (False, True):
                wall, cpu, outs[after] = two_workers(after, path, reader.node_names, opts)
                best[after] = min(best.get(after, (wall, cpu)), (wall, cpu), key=lambda x: x[1])
    if solve.columns_dicts(pickle.loads(outs[True]), reader.node_names) != solve.columns_dicts(
            pickle.loads(outs[False]), reader.node_names):  # a bucket's results come as columns
        raise SystemExit("the results differ")
    print(f"two workers x 2 buckets of {len(reader.node_names):,} nodes / {reader.rows:,} rows, "
          f"load average {os.getloadavg()[0]:.1f} (best CPU of {repeat}):")
    for after in (False, True):
        wall, cpu = best[after]
        print(f"  {'after ' if after else 'before'}: {cpu:6.2f} s CPU (workers, warm-up included), {wall:5.2f} s wall")
    print(f"  ratio after / before (CPU): {best[True][1] / best[False][1]:.3f}; results equal")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 3
    if "--repeat" in sys.argv:
        args.remove(str(rep))
    main(int(args[0]) if args else 1_000_000, rep)
