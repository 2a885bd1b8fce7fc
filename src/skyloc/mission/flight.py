"""Flying a plan: which (waypoint, node) pairs can range each other, in flight order.

The shared mechanism of every mission simulator: at each waypoint the drone can exchange
messages with the nodes within slant range r. Two generators, both bounded in memory:

* :func:`scan_pairs` for plans made of vertical scans with evenly spaced waypoints (OMNI, DIR):
  on a scan the waypoints within reach of a node are a contiguous run of waypoint numbers, so
  the pairs are generated arithmetically, scan after scan, and only for nodes that still answer
  (the caller updates ``answer_until`` between blocks, so finished nodes drop out at once);
* :func:`pairs_in_range` for any plan: a k-d tree over the nodes, chunk of waypoints by chunk.

Callers filter the candidates with the simulated ``in_range`` of :mod:`skyloc.model.ranging`;
:func:`pairs_in_range_reference` is the brute-force oracle of both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np
from scipy.spatial import cKDTree

from ..exceptions import ParameterError
from ..planning.plan import Plan
from ..scenario import Scenario

__all__ = ["reach", "ScanLayout", "scan_pairs", "pairs_in_range", "pairs_in_range_reference"]


def reach(scenario: Scenario) -> float:
    """Largest ground distance at which a node may still be in slant range of the actual drone.

    sqrt(r^2 - (h - gamma_h)^2) + gamma_d: a safe superset of Eq. (4.1)'s d_max under position errors.
    """
    h_low = max(scenario.drone.h - scenario.drone.gamma_h, 0.0)
    return math.sqrt(max(scenario.radio.r ** 2 - h_low ** 2, 0.0)) + scenario.drone.gamma_d


def pairs_in_range(waypoints, nodes, reach: float, chunk_waypoints: int = 256,
                   tree: cKDTree | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``(wp_idx, node_idx)`` arrays of pairs with ground distance <= ``reach``.

    Pairs come in flight order: sorted by waypoint index, then node index, chunk after chunk.
    """
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    if len(w) == 0 or len(p) == 0:
        return
    tree = tree if tree is not None else cKDTree(p)
    for start in range(0, len(w), chunk_waypoints):
        block = w[start:start + chunk_waypoints]
        hits = tree.query_ball_point(block, r=reach, return_sorted=True)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            continue
        wp_idx = np.repeat(np.arange(start, start + len(block)), counts)
        node_idx = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        yield wp_idx, node_idx


def pairs_in_range_reference(waypoints, nodes, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs by brute force (oracle for :func:`pairs_in_range`)."""
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    d = np.hypot(w[:, None, 0] - p[None, :, 0], w[:, None, 1] - p[None, :, 1])
    wi, ni = np.nonzero(d <= reach)
    return wi, ni


@dataclass(frozen=True)
class ScanLayout:
    """Waypoints on vertical scans: scan k at x = ``scans_x[k]``, waypoint number j at
    y = ``y0 + j * spacing`` (j = 0..per_scan-1), even scans flown bottom-up and odd scans
    top-down, so number j of scan k has flight index k*per_scan + j (even k) or
    k*per_scan + per_scan-1-j (odd k). The layout of OMNI (Sec. 4.3.1) and DIR (Sec. 7.3.1) plans.
    """

    scans_x: np.ndarray
    y0: float
    spacing: float
    per_scan: int

    def waypoints(self) -> np.ndarray:
        """The waypoints in flight order (for checks)."""
        j = np.arange(self.per_scan)
        out = []
        for k, x in enumerate(self.scans_x):
            jj = j if k % 2 == 0 else j[::-1]
            out.append(np.column_stack([np.full(self.per_scan, x), self.y0 + jj * self.spacing]))
        return np.concatenate(out) if out else np.zeros((0, 2))

    @classmethod
    def of(cls, plan: Plan) -> "ScanLayout":
        """The layout of ``plan``; ParameterError if its waypoints are not such a lattice."""
        w = np.asarray(plan.waypoints, float)
        per = int(np.max(plan.number)) + 1 if len(w) else 0
        k = int(np.max(plan.scan)) + 1 if len(w) else 0
        if per < 2 or k * per != len(w):
            raise ParameterError(f"A {plan.algorithm!r} plan is not made of evenly spaced vertical scans.")
        grid = w.reshape(k, per, 2)
        lay = cls(grid[:, 0, 0].copy(), float(w[:, 1].min()), float((w[:, 1].max() - w[:, 1].min()) / (per - 1)), per)
        if not np.allclose(lay.waypoints(), w, atol=1e-6):
            raise ParameterError(f"A {plan.algorithm!r} plan is not made of evenly spaced vertical scans.")
        return lay


def scan_pairs(layout: ScanLayout, nodes, reach: float, answer_until: np.ndarray,
               chunk_pairs: int = 1_000_000) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``(wp_idx, node_idx)`` of the pairs at ground distance <= ``reach``, scan after scan.

    Within a yielded block the pairs are grouped by node and in flight order for each node;
    blocks come in flight order of their scan. Nodes whose ``answer_until`` (last flight index
    they answer; read when the scan is reached, so updates made by the caller in between count)
    lies before the scan are skipped. Same pairs as :func:`pairs_in_range` up to a 1e-9 m margin
    (a superset the caller filters with ``in_range``), found arithmetically instead of with a tree.
    """
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    if len(nodes) == 0:
        return
    m, iw, y0 = layout.per_scan, layout.spacing, layout.y0
    order = np.argsort(nodes[:, 0], kind="stable")
    px = nodes[order, 0]
    rr = reach + 1e-9
    per_node = int(2 * rr / iw) + 2
    block = max(1, chunk_pairs // per_node)
    for k, xk in enumerate(layout.scans_x):
        lo, hi = np.searchsorted(px, xk - rr, "left"), np.searchsorted(px, xk + rr, "right")
        cand = order[lo:hi]
        cand = np.sort(cand[answer_until[cand] >= k * m])
        for b in range(0, len(cand), block):
            ni = cand[b : b + block]
            c = np.sqrt(np.maximum(rr * rr - (nodes[ni, 0] - xk) ** 2, 0.0))
            y = nodes[ni, 1] - y0
            j_lo = np.maximum(np.ceil((y - c) / iw - 1e-9), 0).astype(np.int64)
            j_hi = np.minimum(np.floor((y + c) / iw + 1e-9), m - 1).astype(np.int64)
            cnt = np.maximum(j_hi - j_lo + 1, 0)
            total = int(cnt.sum())
            if total == 0:
                continue
            off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            node_idx = np.repeat(ni, cnt)
            if k % 2 == 0:  # bottom-up: numbers increase along the flight
                wp_idx = k * m + np.repeat(j_lo, cnt) + off
            else:  # top-down: number j is flown as index k*m + (m-1-j)
                wp_idx = k * m + (m - 1 - np.repeat(j_hi, cnt)) + off
            yield wp_idx, node_idx
