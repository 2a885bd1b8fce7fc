"""The range-log reader's CPU against pyarrow's read of the same file (issue 27: ``localize`` within 3x pyarrow).

    python benchmarks/bench_reader.py [rows] [--repeat N]

Reads the synthetic log of ``bench_localize.py`` (written there if missing; ``rows`` default 3 000 000)
with ``RangeLogReader(path, 500_000, threads=2).chunks()`` (what ``localize_log`` does) and, as the
reference measured in the same process, alternating with it, ``pyarrow.csv.read_csv`` of the whole file
(multithreaded, its default). Prints the best CPU time (all threads) of each over ``--repeat`` runs and
their ratio: the machine is shared, the ratio is the number to compare. The reader's records,
checks, node numbering and bad rows are those of the pandas reference reader (tests/test_localize_fastread.py,
tests/test_localize_reader_fast.py); this measures only their cost. Full size: ``bench_reader.py 10000000``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path


def main(rows: int = 3_000_000, repeat: int = 5) -> dict:
    sys.path.insert(0, str(Path(__file__).parent))
    import pyarrow.csv as pacsv
    from bench_localize import make_log

    from skyloc.localize.rangelog import RangeLogReader

    root = Path(os.environ.get("TMPDIR", "/tmp")) / "skyloc-bench-localize"
    root.mkdir(exist_ok=True)
    log, truth = root / f"log_{rows}_300.csv", root / f"truth_{rows}_300.json"
    if not log.exists():
        make_log(log, truth, rows, 300)
    best = {"reader": float("inf"), "pyarrow": float("inf")}
    n = 0
    for _ in range(repeat):
        reader = RangeLogReader(log, 500_000, threads=2)  # numba's set-up (once per process) not timed
        t = time.process_time()
        n = sum(len(rec) for rec in reader.chunks())
        best["reader"] = min(best["reader"], time.process_time() - t)
        t = time.process_time()
        pacsv.read_csv(log)
        best["pyarrow"] = min(best["pyarrow"], time.process_time() - t)
    out = {"rows": n, "reader_cpu_s": best["reader"], "pyarrow_cpu_s": best["pyarrow"],
           "ratio": best["reader"] / best["pyarrow"], "load": os.getloadavg()[0]}
    print(f"{n:,} rows: reader {out['reader_cpu_s']:.3f} s CPU, pyarrow.csv.read_csv {out['pyarrow_cpu_s']:.3f} s CPU, "
          f"ratio {out['ratio']:.2f} (best of {repeat}; load {out['load']:.1f})")
    return out


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    if "--repeat" in sys.argv:
        args.remove(str(rep))
    main(int(args[0]) if args else 3_000_000, rep)
