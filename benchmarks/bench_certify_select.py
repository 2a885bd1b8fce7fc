"""The certification pass's selection and long-range test (issue 27): in place vs gathered, CPU time.

    python benchmarks/bench_certify_select.py [rows] [--repeat N]      (default 1000000 rows, 7 repeats)

Localizes the synthetic log of ``bench_localize.py`` (``rows`` rows, 300 per node; written to the
same temporary folder if missing, else reused) in one bucket, recording the inputs of each
certification pass, then times in this process, alternating, best of ``--repeat``, CPU time:

* **select**: :func:`~skyloc.localize.outliers.select_certifying_rows` (over the live rows of the
  nodes in place, fast exact keys) against what the pass did before: gather the five columns of
  the live rows, :func:`~skyloc.localize.outliers.select_certifying`, map back to rows;
* **long rows**: ``solve._provably_long_rows`` against its numpy oracle.

Both pairs must agree bit for bit (checked). Printed: ms per bucket (both passes) and new/old.
"""

from __future__ import annotations

import copy
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_localize import make_log  # noqa: E402

from skyloc.localize import solve  # noqa: E402
from skyloc.localize.outliers import select_certifying, select_certifying_rows  # noqa: E402
from skyloc.localize.rangelog import RangeLogReader  # noqa: E402


def gathered(e, ok, pos, is_out):
    """The selection as ``_certify_pass`` did it before select_certifying_rows (the reference)."""
    rows_ok = solve._sub_csr(e.offsets, ok)[1]
    local = np.repeat(np.arange(ok.size), e.k[ok])
    live = ~is_out[rows_ok]
    rl, local = rows_ok[live], local[live]
    ssel = select_certifying(local, e.wx[rl], e.wy[rl], e.low[rl], e.up[rl], e.ground[rl], pos[ok], e.opts.per_bin,
                             e.opts.off_line)
    return np.where(ssel >= 0, rl[np.maximum(ssel, 0)], -1)


def in_place(e, ok, pos, is_out):
    return select_certifying_rows(e.offsets, ok, is_out, e.wx, e.wy, e.low, e.up, e.ground, pos[ok], e.opts.per_bin,
                                  e.opts.off_line)


def best(fs: dict, args: list, repeat: int) -> dict:
    """Best CPU time of each function over all ``args``, alternating the functions within each repeat."""
    out = {k: np.inf for k in fs}
    for _ in range(repeat):
        for name, f in fs.items():
            t = time.process_time()
            for a in args:
                f(*a)
            out[name] = min(out[name], time.process_time() - t)
    return out


def main(rows: int = 1_000_000, repeat: int = 7) -> None:
    folder = Path(tempfile.gettempdir()) / "skyloc-bench-localize"
    folder.mkdir(exist_ok=True)
    log, truth = folder / f"log_{rows}_300.csv", folder / f"truth_{rows}_300.json"
    if not log.exists():
        make_log(log, truth, rows, 300)
    reader = RangeLogReader(log, 500_000)
    rec = np.concatenate(list(reader.chunks()))
    passes, longs = [], []
    real_pass, real_long = solve._certify_pass, solve._provably_long_rows

    def record_pass(e, ok, pos, reason, why, sel, omask, is_out):
        passes.append((e, ok.copy(), pos.copy(), is_out.copy()))
        real_pass(e, ok, pos, reason, why, sel, omask, is_out)

    def record_long(*a):
        longs.append(copy.deepcopy(a))
        return real_long(*a)

    solve._certify_pass, solve._provably_long_rows = record_pass, record_long
    try:
        solve.localize_records(rec, solve.LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2), reader.node_names)
    finally:
        solve._certify_pass, solve._provably_long_rows = real_pass, real_long
    for a in passes:
        assert np.array_equal(in_place(*a), gathered(*a))
    for a in longs:
        x, y = real_long(*a), solve._provably_long_rows_reference(*a)
        assert np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1])
    sel = best({"gathered": gathered, "in place": in_place}, passes, repeat)
    lng = best({"numpy": solve._provably_long_rows_reference, "kernel": real_long}, longs, repeat)
    print(f"{rows:,} rows, {len(passes)} passes, CPU best of {repeat} (ms per bucket):")
    print(f"  select     gathered {sel['gathered'] * 1e3:7.1f}  in place {sel['in place'] * 1e3:7.1f}  "
          f"new/old {sel['in place'] / sel['gathered']:.3f}")
    print(f"  long rows  numpy    {lng['numpy'] * 1e3:7.1f}  kernel   {lng['kernel'] * 1e3:7.1f}  "
          f"new/old {lng['kernel'] / lng['numpy']:.3f}")


if __name__ == "__main__":
    argv = sys.argv[1:]
    rep = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 7
    pos_args = [a for i, a in enumerate(argv) if not a.startswith("--") and (i == 0 or argv[i - 1] != "--repeat")]
    main(int(pos_args[0]) if pos_args else 1_000_000, rep)
