"""The certified-region kernels of ``localize`` against their references (issue 27), CPU time.

    python benchmarks/bench_region.py [rows]        (default 300000; the issue's log: 1000000)

Writes ``bench_localize.py``'s synthetic log (kept in /tmp/skyloc-bench-localize/, like its
``--keep``), localizes it in one bucket (``solve.localize_records``) while recording the inputs of
each region call, then times, alternating in this process, best of 5 CPU times (the machine is
shared: the ratio is the number to compare):

- each pass's consensus: ``region_kernel_memo`` (what ``localize_records`` runs for a new certifying
  set) vs ``region_kernel_plain`` (the bit-for-bit reference: every candidate in the box classified in
  full); for the second pass also ``RegionMemo`` (the first pass's classification reused where the
  certifying set is the same) vs the reference kernels from scratch;
- the final bound: ``RegionMemo.bound`` (the last consensus remembered, only the reference candidates
  classified again) vs ``build_constraints_reference`` + ``region_kernel_plain`` from scratch;
- ``build_constraints`` vs ``build_constraints_reference``.

Every pair's outputs are compared bit for bit first.
"""

from __future__ import annotations

import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))


def _best(fns: dict, repeat: int = 5) -> dict:
    for f in fns.values():
        f()  # compile / warm
    t = {k: [] for k in fns}
    for _ in range(repeat):
        for k, f in fns.items():
            t0 = time.process_time()
            f()
            t[k].append(time.process_time() - t0)
    return {k: min(v) for k, v in t.items()}


def _same(a, b) -> bool:
    return all(np.asarray(x).tobytes() == np.asarray(y).tobytes() for x, y in zip(a, b))


def main(rows: int = 300_000) -> None:
    from bench_localize import make_log

    from skyloc.localize import certify as C
    from skyloc.localize import solve as S
    from skyloc.localize.rangelog import RangeLogReader

    d = Path(tempfile.gettempdir()) / "skyloc-bench-localize"
    d.mkdir(exist_ok=True)
    log = d / f"log_{rows}_300.csv"
    if not log.exists():
        make_log(log, d / f"truth_{rows}_300.json", rows, 300)
    reader = RangeLogReader(log, 500_000)
    rec = np.concatenate(list(reader.chunks()))
    opts = S.LocalizeOptions(eps_s=0.1, gamma_d=0.5, gamma_h=0.2)
    calls: list = []

    class Recording(C.RegionMemo):
        def consensus(self, *a):
            calls.append(("consensus", (*a[:5], a[5].copy(), *a[6:]), self))  # sel: changed in place later
            return super().consensus(*a)

        def bound(self, *a):
            calls.append(("bound", a, self))
            return super().bound(*a)

    env = S._Env
    S._Env = type("_RecEnv", (env,), {"__init__": lambda self, *a: env.__init__(self, *a, regions=Recording())})
    try:
        S.localize_records(rec, opts, reader.node_names)
    finally:
        S._Env = env
    print(f"rows {len(rec)}, region calls: {[c[0] for c in calls]}")
    for i, c in enumerate(list(calls)):  # (the timed calls below are recorded too)
        if c[0] == "consensus":
            _consensus(C, *c[1])
            if i:
                _second(C, calls[0][1], c[1])
        else:
            _final(C, c[2], c[1])


def _consensus(C, wx, wy, low, up, o, sel, nodes, ref, gd, tol, tau) -> None:
    cons = C.build_constraints(wx, wy, low, up, o, sel[nodes], gd)
    args = (*cons, np.ascontiguousarray(ref), np.zeros(nodes.size, np.int64), np.zeros(nodes.size, bool), tol, tau)
    assert _same(C.region_kernel_memo(*args)[:4], C.region_kernel_plain(*args)), "consensus differs"
    t = _best({"new": partial(C.region_kernel_memo, *args), "ref": partial(C.region_kernel_plain, *args)})
    print(f"consensus of {nodes.size} nodes: region_kernel_memo {t['new'] * 1e3:.1f} ms, "
          f"region_kernel_plain {t['ref'] * 1e3:.1f} ms: ratio {t['new'] / t['ref']:.3f}")
    bc = (wx, wy, low, up, o, sel[nodes], gd)
    assert _same(C.build_constraints(*bc), C.build_constraints_reference(*bc)), "constraints differ"
    t = _best({"new": partial(C.build_constraints, *bc), "ref": partial(C.build_constraints_reference, *bc)})
    print(f"  build_constraints {t['new'] * 1e3:.1f} ms, build_constraints_reference "
          f"{t['ref'] * 1e3:.1f} ms: ratio {t['new'] / t['ref']:.3f}")


def _second(C, first, args) -> None:
    """A later pass's consensus with RegionMemo as in the run: primed with the first pass only."""
    wx, wy, low, up, o, sel, nodes, ref, gd, tol, tau = args

    def primed():
        m = C.RegionMemo()
        m.consensus(*first)
        return m

    memos = [primed() for _ in range(7)]  # one per timed call: a call remembers its new sets
    mine = lambda: memos.pop().consensus(*args)  # noqa: E731
    z, f = np.zeros(nodes.size, np.int64), np.zeros(nodes.size, bool)
    cons = C.build_constraints_reference(wx, wy, low, up, o, sel[nodes], gd)
    ref_ = partial(C.region_kernel_plain, *cons, np.ascontiguousarray(ref), z, f, tol, tau)
    assert _same(mine(), ref_()), "second consensus differs"
    t = _best({"new": mine, "ref": ref_})
    print(f"  with the first pass remembered (RegionMemo): {t['new'] * 1e3:.1f} ms, reference kernels from scratch "
          f"{t['ref'] * 1e3:.1f} ms: ratio {t['new'] / t['ref']:.3f}")


def _scratch_bound(C, wx, wy, low, up, o, sel, nodes, ref, given, gd, tol, tau):
    cons = C.build_constraints_reference(wx, wy, low, up, o, sel[nodes], gd)
    b, _, _, f = C.region_kernel_plain(*cons, np.ascontiguousarray(ref), given, np.ones(nodes.size, bool), tol, tau)
    return b, f


def _final(C, memo, args) -> None:
    assert _same(memo.bound(*args), _scratch_bound(C, *args)), "final bound differs"
    t = _best({"new": partial(memo.bound, *args), "ref": partial(_scratch_bound, C, *args)})
    print(f"final bound of {args[6].size} nodes: RegionMemo.bound {t['new'] * 1e3:.1f} ms, from scratch "
          f"(reference kernels) {t['ref'] * 1e3:.1f} ms: ratio {t['new'] / t['ref']:.3f}")

if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
