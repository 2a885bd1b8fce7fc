"""The plain-block scanner against its reference, CPU per row (issue 27: the reader's share of ``localize``).

    python benchmarks/bench_scan.py [rows] [--repeat N]

Cuts the synthetic log of ``bench_localize.py`` (written there if missing; ``rows`` default 3 000 000)
into the reader's blocks of 500 000 rows and scans them, one thread, with ``_scan_kernel`` and with
``_scan_kernel_reference`` (the first scanner, its oracle) alternating in one process; checks that
both give the same records, codes and name spans; prints the best CPU time per row of each over
``--repeat`` runs and their ratio (the machine is shared: the ratio is the number to compare).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np


def main(rows: int = 3_000_000, repeat: int = 5) -> dict:
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_localize import make_log

    from skyloc.localize import rangelog as R
    from skyloc.localize._readkernels import _scan_kernel, _scan_kernel_reference

    root = Path(os.environ.get("TMPDIR", "/tmp")) / "skyloc-bench-localize"
    root.mkdir(exist_ok=True)
    log, truth = root / f"log_{rows}_300.csv", root / f"truth_{rows}_300.json"
    if not log.exists():
        make_log(log, truth, rows, 300)
    reader = R.RangeLogReader(log, 500_000)  # the header checked, numba set up
    kinds = np.array([-1 if c == "node" else R._SCAN_SLOTS.index(c) for c in reader.columns], np.int64)
    blocks = []
    for block, line, n, _ in R._line_blocks(log, 500_000 * R._BYTES_PER_ROW):
        octets = np.frombuffer(bytes(block), np.uint8)  # in memory: the page cache not measured
        octets.flags.writeable = False
        blocks.append((octets, line, n))
    n_rows = sum(n for _, _, n in blocks)
    kernels = {"scan": _scan_kernel, "reference": _scan_kernel_reference}
    outs: dict = {}
    best = dict.fromkeys(kernels, float("inf"))
    for rep in range(repeat):
        for name, kernel in kernels.items():
            bufs = [(np.zeros(n, R.RECORD_DTYPE), np.zeros(n, np.int32), np.zeros((n, 2), np.int64))
                    for _, _, n in blocks]
            t = time.process_time()
            ks = [kernel(o, kinds, rec, line, codes, spans, R._P10, R._SCAN_DIGITS, R._SCAN_MAX_MANTISSA)
                  for (o, line, _), (rec, codes, spans) in zip(blocks, bufs)]
            best[name] = min(best[name], time.process_time() - t)
            if rep == 0:
                outs[name] = [(k, rec.tobytes(), codes.tobytes(), spans[:max(k, 0)].tobytes())
                              for k, (rec, codes, spans) in zip(ks, bufs)]
    assert outs["scan"] == outs["reference"], "the scanner and its reference differ"
    out = {"rows": n_rows, "scan_ns_per_row": best["scan"] * 1e9 / n_rows,
           "reference_ns_per_row": best["reference"] * 1e9 / n_rows,
           "ratio": best["scan"] / best["reference"], "load": os.getloadavg()[0]}
    print(f"{n_rows:,} rows: scanner {out['scan_ns_per_row']:.1f} ns/row CPU, reference "
          f"{out['reference_ns_per_row']:.1f} ns/row, ratio {out['ratio']:.3f} "
          f"(best of {repeat}; load {out['load']:.1f})")
    return out


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rep = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    if "--repeat" in sys.argv:
        args.remove(str(rep))
    main(int(args[0]) if args else 3_000_000, rep)
