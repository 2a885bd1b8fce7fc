"""Flying a plan: which (waypoint, node) pairs can range each other, in flight order.

The shared mechanism of every mission simulator: at each waypoint the drone can exchange
messages with the nodes within slant range r. Two generators, both bounded in memory:

* :func:`scan_pairs` for plans made of vertical scans with evenly spaced waypoints (OMNI, DIR):
  on a scan the waypoints within reach of a node are a contiguous run of waypoint numbers, so
  the pairs are generated arithmetically, scan after scan, and only for nodes that still answer
  (the caller updates ``answer_until`` between blocks, so finished nodes drop out at once);
* :func:`pairs_in_range` for any plan: a k-d tree over the nodes, chunk of waypoints by chunk.

Callers filter the candidates with the simulated ``in_range`` of :mod:`skyloc.model.ranging`;
:func:`pairs_in_range_reference` is the brute-force oracle of both. The arithmetic of a scan
block is a small numba kernel (:func:`_scan_block`); :func:`_scan_block_numpy` is its numpy
statement (the tests check they yield the same pairs).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..model.kernels import LazyKernels
from ..planning.plan import Plan
from ..scenario import reach  # reach: re-exported (moved to scenario.py, issue 22)

if TYPE_CHECKING:  # scipy is imported on first use (CLI start-up, issue 27)
    from scipy.spatial import cKDTree

__all__ = ["reach", "ScanLayout", "scan_pairs", "pairs_in_range", "pairs_in_range_reference"]


def pairs_in_range(waypoints: ArrayLike, nodes: ArrayLike, reach: float, chunk_waypoints: int = 256,
                   tree: cKDTree | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``(wp_idx, node_idx)`` arrays of pairs with ground distance <= ``reach``.

    Pairs come in flight order: sorted by waypoint index, then node index, chunk after chunk.
    """
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    if len(w) == 0 or len(p) == 0:
        return
    if tree is None:
        from scipy.spatial import cKDTree

        tree = cKDTree(p)
    for start in range(0, len(w), chunk_waypoints):
        block = w[start:start + chunk_waypoints]
        hits = tree.query_ball_point(block, r=reach, return_sorted=True)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            continue
        wp_idx = np.repeat(np.arange(start, start + len(block)), counts)
        node_idx = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        yield wp_idx, node_idx


def pairs_in_range_reference(waypoints: ArrayLike, nodes: ArrayLike, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs by brute force (oracle for :func:`pairs_in_range`)."""
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    d = np.hypot(w[:, None, 0] - p[None, :, 0], w[:, None, 1] - p[None, :, 1])
    wi, ni = np.nonzero(d <= reach)
    return wi, ni


@dataclass(frozen=True)
class ScanLayout:
    """Waypoints on vertical scan segments, flown one after the other.

    Segment k lies on x = ``scans_x[k]`` and holds the waypoint numbers ``lo[k]..hi[k]`` at
    y = ``y0 + j * spacing``; it is flown bottom-up when ``up[k]`` (number j at flight index
    ``start[k] + j - lo[k]``), top-down otherwise (``start[k] + hi[k] - j``). The layout of OMNI
    (Sec. 4.3.1) and DIR (Sec. 7.3.1) plans, full or clipped to a field (:mod:`skyloc.planning.frames`).
    """

    scans_x: np.ndarray
    y0: float
    spacing: float
    lo: np.ndarray
    hi: np.ndarray
    start: np.ndarray
    up: np.ndarray

    @classmethod
    def full(cls, scans_x: Sequence[float] | np.ndarray, y0: float, spacing: float, per_scan: int) -> ScanLayout:
        """Every scan with numbers 0..per_scan-1, even scans up and odd scans down (the full plans)."""
        k = len(scans_x)
        return cls(np.asarray(scans_x, float), float(y0), float(spacing), np.zeros(k, np.int64),
                   np.full(k, per_scan - 1, np.int64), np.arange(k, dtype=np.int64) * per_scan,
                   np.arange(k) % 2 == 0)

    def waypoints(self) -> np.ndarray:
        """The waypoints in flight order (for checks)."""
        out = []
        for x, lo, hi, up in zip(self.scans_x, self.lo, self.hi, self.up):
            j = np.arange(lo, hi + 1) if up else np.arange(hi, lo - 1, -1)
            out.append(np.column_stack([np.full(j.size, x), self.y0 + j * self.spacing]))
        return np.concatenate(out) if out else np.zeros((0, 2))

    @classmethod
    def of(cls, plan: Plan, y0: float | None = None, spacing: float | None = None) -> ScanLayout:
        """The layout of ``plan`` (in its canonical frame).

        Raises ParameterError if its waypoints are not runs of consecutive numbers on vertical scans.
        ``y0``, ``spacing``: the lattice's, when the planner knows them exactly (else fitted to the
        waypoints).
        """
        from ..planning.frames import canonical, scan_segments

        cp = canonical(plan)
        w, num = cp.waypoints, cp.number
        bad = ParameterError(f"A {plan.algorithm!r} plan is not made of evenly spaced vertical scans.")
        if len(w) < 2 or (num < 0).any():
            raise bad
        if spacing is None:
            n_lo, n_hi = int(num.min()), int(num.max())
            if n_hi == n_lo:
                raise bad
            y_lo, y_hi = w[num == n_lo, 1].min(), w[num == n_hi, 1].max()
            spacing = float((y_hi - y_lo) / (n_hi - n_lo))
            y0 = float(y_lo - n_lo * spacing)
        if y0 is None:
            raise TypeError("ScanLayout.of: give y0 with spacing (or neither)")
        segs = scan_segments(cp)
        xs, lo, hi, start, up = [], [], [], [], []
        for a, b in segs:
            n = num[a:b]
            step = np.diff(n)
            if not (np.all(step == 1) or np.all(step == -1)) and b - a > 1:
                raise bad
            xs.append(float(w[a, 0]))
            lo.append(int(n.min()))
            hi.append(int(n.max()))
            start.append(a)
            up.append(bool(b - a == 1 or step[0] == 1))
        lay = cls(np.array(xs), float(y0), float(spacing), np.array(lo, np.int64), np.array(hi, np.int64),
                  np.array(start, np.int64), np.array(up, bool))
        if not np.allclose(lay.waypoints(), w, atol=1e-6):
            raise bad
        return lay


def scan_pairs(layout: ScanLayout, nodes: ArrayLike, reach: float, answer_until: np.ndarray,
               chunk_pairs: int = 1_000_000, reference: bool = False,
               order: np.ndarray | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``(wp_idx, node_idx)`` of the pairs at ground distance <= ``reach``, scan after scan.

    Within a yielded block the pairs are grouped by node (increasing index) and in flight order
    for each node; blocks come in flight order of their scan. Only pairs (w, j) with
    w <= ``answer_until[j]`` are yielded, read when the block is generated (so updates the caller
    makes in between count; nodes that no longer answer on a scan are skipped at once). Same pairs
    as :func:`pairs_in_range` up to a 1e-9 m margin (a superset the caller filters with
    ``in_range``), found arithmetically instead of with a tree. ``reference``: the numpy statement
    of the block arithmetic instead of the kernel (same pairs; for the tests). ``order``: the
    nodes' stable argsort by x, if the caller keeps it (:class:`~skyloc.mission.source.SimulatedSource` does).
    """
    nodes = np.ascontiguousarray(nodes, dtype=float).reshape(-1, 2)
    if len(nodes) == 0:
        return
    iw, y0 = layout.spacing, layout.y0
    order = np.argsort(nodes[:, 0], kind="stable") if order is None else order
    px = nodes[order, 0]
    rr = reach + 1e-9
    per_node = int(2 * rr / iw) + 2
    block = max(1, chunk_pairs // per_node)
    if not reference:
        _KERNELS.ensure()
    run = _scan_block_numpy if reference else _scan_block
    for k, xk in enumerate(layout.scans_x):
        first, j_min, j_max, up = int(layout.start[k]), int(layout.lo[k]), int(layout.hi[k]), bool(layout.up[k])
        lo, hi = np.searchsorted(px, xk - rr, "left"), np.searchsorted(px, xk + rr, "right")
        cand = order[lo:hi]
        cand = np.sort(cand[answer_until[cand] >= first])
        for b in range(0, len(cand), block):
            wp_idx, node_idx = run(nodes, cand[b: b + block], answer_until, float(xk), float(y0), float(iw),
                                   float(rr), j_min, j_max, first, up)
            if wp_idx.size:
                yield wp_idx, node_idx


def _scan_block_numpy(nodes, ni, answer_until, xk, y0, iw, rr, j_min, j_max, first, up):
    """The pairs of nodes ``ni`` on one scan (x = xk, numbers j_min..j_max flown from index ``first``).

    On the scan the waypoints within ``rr`` of node P are the numbers j with
    |y0 + j iw - P_y| <= c, c = sqrt(rr^2 - (P_x - xk)^2): a contiguous run, clipped to the scan
    and to the node's ``answer_until``.
    """
    c = np.sqrt(np.maximum(rr * rr - (nodes[ni, 0] - xk) ** 2, 0.0))
    y = nodes[ni, 1] - y0
    j_lo = np.maximum(np.ceil((y - c) / iw - 1e-9), j_min).astype(np.int64)
    j_hi = np.minimum(np.floor((y + c) / iw + 1e-9), j_max).astype(np.int64)
    cnt = np.maximum(j_hi - j_lo + 1, 0)
    # bottom-up: numbers increase along the flight; top-down: number j is flown as first + (j_max - j)
    start = first + (j_lo - j_min) if up else first + (j_max - j_hi)
    until = answer_until[ni]
    cnt = np.where(until < start + cnt - 1, np.maximum(until - start + 1, 0), cnt)
    total = int(cnt.sum())
    off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return np.repeat(start, cnt) + off, np.repeat(ni, cnt)


_KERNELS = LazyKernels(globals())


@_KERNELS.register(nogil=True)
def _scan_block(nodes, ni, answer_until, xk, y0, iw, rr, j_min, j_max, first, up):
    """Kernel of :func:`_scan_block_numpy` (same operations in the same order): count, then fill."""
    m = ni.shape[0]
    start = np.empty(m, np.int64)
    cnt = np.empty(m, np.int64)
    total: np.int64 | int = 0  # numba types it int64; np.int64(0) in max keeps mypy's type int64 (not a protocol)
    for t in range(m):
        j = ni[t]
        dx = nodes[j, 0] - xk
        c = math.sqrt(max(rr * rr - dx * dx, 0.0))
        y = nodes[j, 1] - y0
        lo = np.ceil((y - c) / iw - 1e-9)
        if lo < j_min:
            lo = j_min
        hi = np.floor((y + c) / iw + 1e-9)
        if hi > j_max:
            hi = j_max
        jl = np.int64(lo)
        jh = np.int64(hi)
        n_t = max(jh - jl + 1, np.int64(0))
        s_t = first + (jl - j_min) if up else first + (j_max - jh)
        until = answer_until[j]
        if until < s_t + n_t - 1:       # written so that answer_until = int64 max cannot overflow
            n_t = max(until - s_t + 1, np.int64(0))
        start[t] = s_t
        cnt[t] = n_t
        total += n_t
    wp = np.empty(total, np.int64)
    node = np.empty(total, np.int64)
    p = 0
    for t in range(m):
        for o in range(cnt[t]):
            wp[p] = start[t] + o
            node[p] = ni[t]
            p += 1
    return wp, node
