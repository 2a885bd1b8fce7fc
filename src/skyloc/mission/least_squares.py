"""The generic range-based mission: any plan, every waypoint ranges, least squares over all ranges.

The baseline protocol against which OMNI and DIR are measured (Secs. 2.2.1, 7.5): the drone
ranges every node in range at every waypoint of the plan; each node's position is the
least-squares solution of Eq. (3.8) over all its ground distances (optionally only those at
d >= d_min, the distances the ch. 3 model trusts, Definition 1). No guarantee is claimed.

Two implementations compute the very same numbers (``tests/test_least_squares_mission.py``
checks they are bit-identical):

* :func:`localize_least_squares` -- the protocol, literally, on any
  :class:`~skyloc.mission.source.RangeSource` (simulated or a replayed log): every candidate pair
  of the source's pair generator, measured, filtered, collected, then one ragged batch of
  trilaterations (:func:`trilaterate_ragged`). It holds every range of the mission at once; it
  is the reference, and the path for logs. :func:`simulate_least_squares_reference` runs it on a
  :class:`~skyloc.mission.source.SimulatedSource`.
* :func:`simulate_least_squares` -- the simulator, one fused numba kernel per node: its
  candidate waypoints come in flight order from a grid over the waypoints (the walk of
  :func:`pairs_by_node`, the node-major counterpart of :func:`~skyloc.mission.flight.pairs_in_range`),
  each pair is measured by the keyed model of :func:`~skyloc.model.ranging.measure_keyed_at`
  (the same noise per pair whatever the batching), the usable ranges are kept in a scratch array
  of the node's own, and Eq. (3.8) is solved over them by the node solver of
  :func:`~skyloc.model.trilateration.trilaterate_csr`. Nothing is stored per pair outside the
  kernel: memory is O(nodes + waypoints) whatever the ranging density, and the nodes are run in
  launches of about ``chunk_pairs`` candidate pairs (the Ctrl-C granularity; the results do not
  depend on it). Each node's usable ranges meet the solver in the same order as in the reference,
  so the two agree bit for bit. The Gaussian error law, which the kernel does not draw, runs the
  same steps unfused in blocks of whole nodes (:func:`_localize_in_blocks`, bit-identical too).

docs/decisions/baselines.md (sec. 10) gives the design, the benchmark and what dominates its time.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..model import kernels, ranging, trilateration
from ..model.kernels import LazyKernels, parallel_lock, serial_kernels
from ..model.trilateration import (
    COLLINEAR,
    MAX_ITER,
    NOT_CONVERGED,
    OK,
    TOL,
    TOO_FEW,
    trilaterate,
    trilaterate_csr,
)
from ..model.trilateration import PARALLEL_MIN_NODES as TRILATERATION_PARALLEL_MIN_NODES
from ..planning.plan import Plan
from ..reasons import Reason
from ..scenario import Scenario
from .flight import reach
from .result import Localization, MissionResult
from .source import RangeSource, SimulatedSource

__all__ = ["localize_least_squares", "simulate_least_squares", "simulate_least_squares_reference",
           "trilaterate_ragged", "pairs_by_node", "PairBlock"]

#: Trilateration status -> Reason, as a lookup array indexed by the status code.
_REASON_OF_STATUS = np.empty(4, np.int64)
_REASON_OF_STATUS[[OK, COLLINEAR, NOT_CONVERGED, TOO_FEW]] = [Reason.LOCALIZED, Reason.DEGENERATE,
                                                               Reason.NOT_CONVERGED, Reason.TOO_FEW]

#: Candidate pairs are a superset of those in range by this margin (m); ``measure`` decides.
_PAD = 1e-9


def _outcome(status: np.ndarray, heard: np.ndarray) -> np.ndarray:
    """Reason per node: from the trilateration status; no range at all is OUT_OF_RANGE."""
    reason = _REASON_OF_STATUS[status.astype(np.int64)]
    reason[(status == TOO_FEW) & ~heard] = Reason.OUT_OF_RANGE
    return reason


# ----------------------------------------------------------------------------------------------
# The reference: the protocol on any RangeSource, everything collected, then solved
# ----------------------------------------------------------------------------------------------

def trilaterate_ragged(anchors: np.ndarray, ranges: np.ndarray, node: np.ndarray, n: int
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (3.8) for nodes with different numbers of ranges.

    ``anchors`` (m, 2), ``ranges`` (m,) and ``node`` (m,) list the ranges of all nodes (any order;
    a node's ranges keep their relative order). Nodes with the same number of ranges k are solved
    together as one dense (n_k, k) batch, so no padding is wasted. Returns ``(position (n, 2),
    status (n,), count (n,))``; nodes without a range get status ``TOO_FEW``.
    """
    order = np.argsort(node, kind="stable")
    a, d, nd = anchors[order], ranges[order], node[order]
    count = np.bincount(nd, minlength=n)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    pos = np.full((n, 2), np.nan)
    status = np.full(n, TOO_FEW, np.int8)
    for k in np.unique(count[count > 0]):
        who = np.flatnonzero(count == k)
        rows = start[who][:, None] + np.arange(k)[None, :]
        res = trilaterate(a[rows], d[rows])
        pos[who], status[who] = res.position, res.status
    return pos, status, count


def localize_least_squares(plan: Plan, source: RangeSource, d_min: float | None = None) -> Localization:
    """Least squares over every range of every node (Eq. 3.8), for any plan.

    Parameters
    ----------
    plan : any :class:`~skyloc.planning.plan.Plan`.
    source : where the ranges come from.
    d_min : use only ground distances >= ``d_min`` (None: all).

    Returns
    -------
    Localization with ``extra["ranges_used"]`` (n,) the number of ranges each node used.
    """
    n = source.n_nodes
    keep_w, keep_n, keep_d = [], [], []
    heard = np.zeros(n, bool)
    measurements = 0
    always = np.full(n, np.iinfo(np.int64).max, np.int64)
    for wi, ni in source.pairs(always, pad=_PAD):
        m = source.measure(wi, ni)
        heard[ni[m.in_range]] = True
        measurements += int(np.count_nonzero(m.in_range))
        use = m.in_range & ~m.below
        if d_min is not None:
            use &= m.ground >= d_min
        keep_w.append(wi[use])
        keep_n.append(ni[use])
        keep_d.append(m.ground[use])
    w = np.concatenate(keep_w) if keep_w else np.zeros(0, np.int64)
    nd = np.concatenate(keep_n) if keep_n else np.zeros(0, np.int64)
    d = np.concatenate(keep_d) if keep_d else np.zeros(0)
    pos, status, count = trilaterate_ragged(plan.waypoints[w], d, nd, n)
    return _localization(pos, status, count, heard, measurements)


def _blank(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-node outputs before any range: (position NaN, status TOO_FEW, ranges used 0, heard 0)."""
    return np.full((n, 2), np.nan), np.full(n, TOO_FEW, np.int8), np.zeros(n, np.int64), np.zeros(n, np.int64)


def _localization(pos, status, used, heard, measurements: int) -> Localization:
    """The mission's :class:`Localization` from its per-node outputs.

    ``heard``: the ranges in range, or whether any was. The reference and both simulators build it here.
    """
    n = len(pos)
    return Localization(estimates=pos, reason=_outcome(status, heard > 0), waypoints_used=np.full((n, 3), -1, np.int64),
                        trilaterations=(used >= 3).astype(np.int64), measurements=measurements,
                        extra={"ranges_used": used})


def simulate_least_squares_reference(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int,
                                     d_min: float | None = None) -> MissionResult:
    """:func:`localize_least_squares` on a :class:`SimulatedSource`: the reference of :func:`simulate_least_squares`.

    It takes the same parameters, but ``source`` and ``chunk_pairs``.
    """
    nodes = _checked_nodes(nodes)
    return MissionResult.of(localize_least_squares(plan, SimulatedSource(plan, nodes, scenario, seed), d_min), nodes)


# ----------------------------------------------------------------------------------------------
# Node-major candidate pairs: a grid over the waypoints
# ----------------------------------------------------------------------------------------------

#: Grid cells per reach K (cells of side reach / K): a node's candidates are the waypoints of the
#: cells its reach disc touches, about (2 + 1/K)^2 reach^2 of area against the disc's pi reach^2
#: (K = 2: twice the pairs kept; finer cells give more pieces per node to sort, for little gain).
_CELLS_PER_REACH = 2

#: At most this many grid cells (a plan with far outliers gets coarser cells, not a huge grid).
_MAX_CELLS = 1 << 22


class _WaypointGrid:
    """The path cut into *pieces* at the borders of square cells of side ``cell``.

    A piece is a maximal run of consecutive waypoint numbers in one cell (``first[p]`` to
    ``first[p + 1]``); the pieces are numbered in flight order and listed cell by cell, column-
    major (``cell_pieces``, CSR ``cell_start``), so that the pieces of a column of cells are one
    contiguous run. A node's candidates are the pieces of the cells its reach touches; visited in
    increasing piece number, their hits come in flight order without sorting the hits.
    """

    def __init__(self, waypoints: np.ndarray, radius: float):
        w = np.ascontiguousarray(waypoints, dtype=float).reshape(-1, 2)
        if not (np.isfinite(w).all() and math.isfinite(radius)):
            raise ParameterError("The plan has a waypoint with a non-finite coordinate; re-plan or fix the plan file.")
        self.lo = w.min(axis=0) if len(w) else np.zeros(2)
        span = (w.max(axis=0) - self.lo) if len(w) else np.zeros(2)
        cell = max(radius / _CELLS_PER_REACH, 1e-9)
        while (math.floor(span[0] / cell) + 1) * (math.floor(span[1] / cell) + 1) > _MAX_CELLS:
            cell *= 2.0
        self.cell = cell
        # the nodes' cell ranges reach this much further than ``radius``: a waypoint at exactly
        # ``radius`` whose cell rounding disagrees with the node's is still a candidate
        self.margin = 1e-9 * (1.0 + radius + float(np.abs(w).max(initial=0.0)))
        self.nx, self.ny = int(span[0] // cell) + 1, int(span[1] // cell) + 1
        cx = np.minimum(((w[:, 0] - self.lo[0]) // cell).astype(np.int64), self.nx - 1)
        cy = np.minimum(((w[:, 1] - self.lo[1]) // cell).astype(np.int64), self.ny - 1)
        cid = cx * self.ny + cy
        new = np.ones(len(w), bool)
        new[1:] = cid[1:] != cid[:-1]
        self.first = np.append(np.flatnonzero(new), len(w)).astype(np.int64)     # piece p: first[p]:first[p+1]
        pcell = cid[self.first[:-1]]
        self.cell_pieces = np.argsort(pcell, kind="stable").astype(np.int64)    # increasing within a cell
        self.cell_start = np.searchsorted(pcell[self.cell_pieces], np.arange(self.nx * self.ny + 1)).astype(np.int64)
        self.xy = w
        # each piece's bounding box: pieces wholly inside or outside a node's disc skip the point tests
        self.box = np.zeros((len(pcell), 4))
        if len(w):
            lo = self.first[:-1]
            for col, (fn, axis) in enumerate(((np.minimum, 0), (np.maximum, 0), (np.minimum, 1), (np.maximum, 1))):
                self.box[:, col] = fn.reduceat(w[:, axis], lo)

    def args(self) -> tuple:
        """The grid as the kernels read it.

        Returns (xy, first, cell_pieces, cell_start, x0, y0, 1 / cell, margin, nx, ny, box).
        """
        return (self.xy, self.first, self.cell_pieces, self.cell_start, float(self.lo[0]), float(self.lo[1]),
                1.0 / self.cell, self.margin, int(self.nx), int(self.ny), self.box)

    def node_order(self, nodes: np.ndarray) -> np.ndarray:
        """The nodes column of cells by column, by y within a column: consecutive nodes share candidates."""
        cx = np.clip((nodes[:, 0] - self.lo[0]) // self.cell, -1, self.nx).astype(np.int64)
        return np.lexsort((nodes[:, 1], cx))


def pairs_by_node(waypoints: ArrayLike, nodes: ArrayLike, radius: float, chunk_pairs: int = 1_000_000,
                  order: np.ndarray | None = None) -> Iterator[PairBlock]:
    """Yield the pairs (waypoint, node) at ground distance <= ``radius``, node after node, in blocks.

    Each :class:`PairBlock` holds whole nodes ``who`` (in ``order``, default a spatial order) and
    their pairs, node ``who[t]`` owning ``offsets[t]:offsets[t + 1]`` in increasing waypoint
    number (flight order), with the waypoints' coordinates. A block holds about ``chunk_pairs``
    pairs (at least one node; up to twice as many to reach the trilateration kernel's parallel
    threshold of nodes); its arrays are views of buffers that the next block overwrites
    (copy what must outlive the iteration). The same pairs as :func:`~skyloc.mission.flight.pairs_in_range`
    (the tests compare them with its brute-force oracle), found by a grid over the waypoints
    instead of a k-d tree over the nodes, so that a node's ranges come together and no Python
    list is built; the walk over the grid is the one the fused mission kernel does per node.
    """
    W = np.ascontiguousarray(waypoints, dtype=float).reshape(-1, 2)
    P = np.ascontiguousarray(nodes, dtype=float).reshape(-1, 2)
    if len(W) == 0 or len(P) == 0:
        return
    grid = _WaypointGrid(W, radius)
    order = grid.node_order(P) if order is None else np.ascontiguousarray(order, np.int64)
    g = grid.args()
    counts = _candidate_counts(g, P, order, radius)
    bounds, ends = _node_blocks(counts, chunk_pairs)
    cap = int(np.diff(np.concatenate([[0], ends])[np.array(bounds)]).max())   # the largest block's pairs
    # one set of buffers for all blocks: fresh pages for every block would cost more than filling them
    wp_buf, node_buf, anchor_buf = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty((cap, 2))
    for a, b in zip(bounds[:-1], bounds[1:]):
        who = order[a:b]
        offsets = np.empty(b - a + 1, np.int64)
        offsets[0] = 0
        np.cumsum(counts[a:b], out=offsets[1:])
        m = int(offsets[-1])
        wp_idx, node_idx, anchors = wp_buf[:m], node_buf[:m], anchor_buf[:m]
        bad = np.zeros(1, np.int64)
        _launch(_fill_serial, _fill_parallel, len(who), g, P, who, float(radius), offsets, wp_idx, node_idx, anchors,
                bad)
        _check_walk(bad)
        yield PairBlock(who, offsets, wp_idx, node_idx, anchors)


def _candidate_counts(g: tuple, P: np.ndarray, order: np.ndarray, radius: float) -> np.ndarray:
    """Per node ``order[t]``, how many waypoints lie within ``radius`` (the grid ``g`` = :meth:`_WaypointGrid.args`)."""
    _KERNELS.ensure()
    counts = np.empty(len(order), np.int64)
    _launch(_count_serial, _count_parallel, len(order), g, P, order, float(radius), counts)
    return counts


def _check_walk(bad: np.ndarray) -> None:
    if bad[0]:
        raise RuntimeError("internal error: the candidate count and the grid walk of pairs_by_node disagree "
                           "(skyloc.mission.least_squares); please report it with the plan and the nodes.")


def _node_blocks(counts: np.ndarray, chunk_pairs: int) -> tuple[list[int], np.ndarray]:
    """Cut nodes with ``counts`` candidate pairs into blocks of about ``chunk_pairs`` pairs.

    A block holds at least one node, and up to twice the budget to reach the kernels' parallel
    threshold of nodes.

    Returns the block bounds (node positions, from 0 to ``len(counts)``) and the running pair count.
    """
    ends = np.cumsum(counts)
    bounds = [0]
    while bounds[-1] < len(counts):
        a = bounds[-1]
        base = ends[a] - counts[a]
        b = max(int(np.searchsorted(ends, base + chunk_pairs, "right")), a + 1)
        b2 = int(np.searchsorted(ends, base + 2 * chunk_pairs, "right"))
        bounds.append(max(b, min(a + TRILATERATION_PARALLEL_MIN_NODES, b2, len(counts))))
    return bounds, ends


@dataclass(frozen=True)
class PairBlock:
    """Candidate pairs of whole nodes (:func:`pairs_by_node`).

    who : (k,) the nodes; offsets : (k + 1,) CSR bounds of each node's pairs; wp_idx, node_idx :
    (m,) the pairs, node-major, flight order within a node; anchors : (m, 2) ``waypoints[wp_idx]``.
    """

    who: np.ndarray
    offsets: np.ndarray
    wp_idx: np.ndarray
    node_idx: np.ndarray
    anchors: np.ndarray


_KERNELS = LazyKernels(globals())
_prange = range

#: Below this many nodes a kernel runs serially (a parallel launch costs more than it saves).
PARALLEL_MIN_NODES = 2048

#: Nodes per task of the parallel fill (each task allocates its scratch arrays once).
_FILL_GROUP = 256


def _launch(serial, parallel, n_items: int, *args) -> None:
    """Run ``parallel`` for large jobs outside the worker threads of a parallel mission, else ``serial``.

    The parallel launches are serialized, see :class:`~skyloc.model.kernels.LazyKernels`.
    """
    if n_items >= PARALLEL_MIN_NODES and not serial_kernels():
        with parallel_lock():
            parallel(*args)
    else:
        serial(*args)


@_KERNELS.register(inline="always")
def _cell_range(p, lo, inv_cell, reach_cells, n_cells):
    """First and last cell index touched by [p - reach_cells, p + reach_cells].

    Clipped to the grid before the conversion to an integer; empty for a non-finite p.
    """
    a = math.floor((p - reach_cells - lo) * inv_cell)
    b = math.floor((p + reach_cells - lo) * inv_cell)
    if not a >= 0.0:
        a = 0.0
    if a > n_cells:
        a = float(n_cells)
    if not b >= -1.0:
        b = -1.0
    if b > n_cells - 1.0:
        b = n_cells - 1.0
    return np.int64(a), np.int64(b)


@_KERNELS.register(inline="always")
def _node_cells(G, px, py, radius):
    """The cell columns ax..bx and rows ay..by that the reach disc of (px, py) touches."""
    ax, bx = _cell_range(px, G[4], G[6], radius + G[7], G[8])
    ay, by = _cell_range(py, G[5], G[6], radius + G[7], G[9])
    return ax, bx, ay, by


@_KERNELS.register(inline="always")
def _piece_side(box, pc, px, py, r2):
    """1 if every waypoint of piece pc passes the test dx^2 + dy^2 <= r2, -1 if none does, 0 if undecided.

    Decided from the farthest and nearest points of the piece's bounding box; 0 means the points
    must be tested one by one. Exact in floating point (subtraction, squares and sums are
    monotonic), so the three cases give the very pairs of the point-by-point test.
    """
    x0 = box[pc, 0]
    x1 = box[pc, 1]
    y0 = box[pc, 2]
    y1 = box[pc, 3]
    fx = max(abs(px - x0), abs(px - x1))
    fy = max(abs(py - y0), abs(py - y1))
    if fx * fx + fy * fy <= r2:
        return 1
    nx = max(x0 - px, px - x1, 0.0)
    ny = max(y0 - py, py - y1, 0.0)
    if nx * nx + ny * ny > r2:
        return -1
    return 0


@_KERNELS.register(inline="always")
def _count_node(G, px, py, radius):
    """Number of waypoints within ``radius`` of (px, py): the candidates of the touched cells.

    ``G`` is :meth:`_WaypointGrid.args`.
    """
    xy, first, cell_pieces, cell_start, ny = G[0], G[1], G[2], G[3], G[9]
    r2 = radius * radius
    ax, bx, ay, by = _node_cells(G, px, py, radius)
    c = 0
    for cx in range(ax, bx + 1):
        for s in range(cell_start[cx * ny + ay], cell_start[cx * ny + by + 1]):
            pc = cell_pieces[s]
            side = _piece_side(G[10], pc, px, py, r2)
            if side > 0:
                c += first[pc + 1] - first[pc]
            elif side == 0:
                for q in range(first[pc], first[pc + 1]):
                    dx = px - xy[q, 0]
                    dy = py - xy[q, 1]
                    if dx * dx + dy * dy <= r2:
                        c += 1
    return c


@_KERNELS.register(nogil=True)
def _count_serial(G, P, who, radius, counts):
    for t in range(who.shape[0]):
        counts[t] = _count_node(G, P[who[t], 0], P[who[t], 1], radius)


@_KERNELS.register(parallel=True)
def _count_parallel(G, P, who, radius, counts):
    for t in _prange(who.shape[0]):
        counts[t] = _count_node(G, P[who[t], 0], P[who[t], 1], radius)


@_KERNELS.register(inline="always")
def _gather_pieces(G, px, py, radius, pieces):
    """The pieces of the cells that the reach of (px, py) touches, into ``pieces[:n]``; returns n.

    Sorted by number: pieces are disjoint runs of consecutive waypoint numbers, numbered in flight
    order.
    """
    cell_pieces, cell_start, ny = G[2], G[3], G[9]
    ax, bx, ay, by = _node_cells(G, px, py, radius)
    n_p = 0
    for cx in range(ax, bx + 1):
        for s in range(cell_start[cx * ny + ay], cell_start[cx * ny + by + 1]):
            pieces[n_p] = cell_pieces[s]
            n_p += 1
    pieces[:n_p].sort()
    return n_p


@_KERNELS.register(inline="always")
def _walk_pieces(G, px, py, radius, pieces, n_p, out, k):
    """The waypoints of ``pieces[:n_p]`` within ``radius`` of (px, py), in flight order, into ``out[k:]``.

    These are the very pairs :func:`_count_node` counts. Returns the index after the last. Never
    writes past ``out``'s end (numba does not check bounds): a caller whose count and walk
    disagree sees a returned index beyond it.
    """
    xy, first = G[0], G[1]
    r2 = radius * radius
    for i in range(n_p):
        pc = pieces[i]
        side = _piece_side(G[10], pc, px, py, r2)
        if side < 0:
            continue
        for q in range(first[pc], first[pc + 1]):
            if side == 0:
                dx = px - xy[q, 0]
                dy = py - xy[q, 1]
                if not dx * dx + dy * dy <= r2:
                    continue
            if k < out.shape[0]:
                out[k] = q
            k += 1
    return k


@_KERNELS.register(nogil=True)
def _fill_group(t0, t1, G, P, who, radius, offsets, wp_idx, node_idx, anchors, bad):
    """Nodes who[t0:t1]: the waypoints counted by :func:`_count_node` at offsets[t]:offsets[t + 1].

    In flight order; ``bad[0]`` is set if a node's walk and count disagree.
    """
    xy = G[0]
    pieces = np.empty(G[2].shape[0], np.int64)
    for t in range(t0, t1):
        j = who[t]
        px = P[j, 0]
        py = P[j, 1]
        n_p = _gather_pieces(G, px, py, radius, pieces)
        end = _walk_pieces(G, px, py, radius, pieces, n_p, wp_idx[:offsets[t + 1]], offsets[t])
        if end != offsets[t + 1]:
            bad[0] = 1
            end = min(end, offsets[t + 1])
        for k in range(offsets[t], end):
            node_idx[k] = j
            anchors[k, 0] = xy[wp_idx[k], 0]
            anchors[k, 1] = xy[wp_idx[k], 1]


@_KERNELS.register(nogil=True)
def _fill_serial(G, P, who, radius, offsets, wp_idx, node_idx, anchors, bad):
    _fill_group(0, who.shape[0], G, P, who, radius, offsets, wp_idx, node_idx, anchors, bad)


@_KERNELS.register(parallel=True)
def _fill_parallel(G, P, who, radius, offsets, wp_idx, node_idx, anchors, bad):
    n = who.shape[0]
    for g in _prange((n + _FILL_GROUP - 1) // _FILL_GROUP):
        _fill_group(g * _FILL_GROUP, min(n, (g + 1) * _FILL_GROUP), G, P, who, radius, offsets, wp_idx, node_idx,
                    anchors, bad)


# ----------------------------------------------------------------------------------------------
# The fused mission kernel: pairs, measurement and least squares of a node in one pass of its own
# ----------------------------------------------------------------------------------------------
# It calls kernels of other files (skyloc.model.kernels: the measurement of ranging, the solver of
# trilateration), and numba's on-disk cache does not see changes in other files (numba#1833): each kernel below closes
# over a hash of those files' sources, which is part of numba's cache key (the closure's contents).

def _sources_hash(*modules) -> int:
    h = hashlib.sha256()
    for mod in modules:
        h.update(Path(mod.__file__).read_bytes())
    return int.from_bytes(h.digest()[:7], "little")


def _fused_kernels(stamp: int):
    """The fused kernel of one node group and its serial and parallel launchers (module comment above).

    The launchers call the group kernel by its module name, i.e. the compiled one.
    """

    def group(t0, t1, G, P, who, radius, khash, gd, gh, h, eps, r, d_min, cap, max_iter, tol, pos, status, heard,
              used, bad):
        """Nodes who[t0:t1]: candidate walk, keyed measurement, usable ranges and Eq. (3.8), fused.

        Their candidate waypoints (:func:`_walk_pieces`, flight order), each pair measured by the
        keyed model (:func:`skyloc.model.kernels.pair_measurement`, the noise of
        :func:`~skyloc.model.ranging.measure_keyed_at`), the usable ranges (in range, s' >= h,
        d >= d_min) kept in order in a scratch array of ``cap`` entries, and Eq. (3.8) solved over
        them by :func:`skyloc.model.kernels.solve_node`, the kernel of
        :func:`~skyloc.model.trilateration.trilaterate_csr`: the arithmetic
        of the reference, pair by pair and node by node, with nothing written per pair outside.
        """
        if stamp < 0:   # never: the closure's contents key numba's cache (module comment above)
            return
        xy = G[0]
        pieces = np.empty(G[2].shape[0], np.int64)
        cand = np.empty(cap, np.int64)
        anchors = np.empty((cap, 2))
        dist = np.empty(cap)
        for t in range(t0, t1):
            j = who[t]
            px = P[j, 0]
            py = P[j, 1]
            n_p = _gather_pieces(G, px, py, radius, pieces)
            c = _walk_pieces(G, px, py, radius, pieces, n_p, cand, 0)
            if c > cap:   # the count that sized ``cand`` and the walk disagree: a bug, reported
                bad[0] = 1
                c = cap
            nhash = kernels.node_hash(np.uint64(j))
            n_heard = 0
            u = 0
            for i in range(c):
                q = cand[i]
                wx = xy[q, 0]
                wy = xy[q, 1]
                base = kernels.pair_key(khash, np.uint64(q), nhash)
                _, ground, below, ok = kernels.pair_measurement(wx, wy, px, py, base, gd, gh, h, eps, r)
                if ok:
                    n_heard += 1
                    if not below and ground >= d_min:
                        anchors[u, 0] = wx
                        anchors[u, 1] = wy
                        dist[u] = ground
                        u += 1
            x, y, _, st, _ = kernels.solve_node(anchors, dist, 0, u, math.nan, math.nan, max_iter, tol)
            pos[j, 0] = x
            pos[j, 1] = y
            status[j] = st
            heard[j] = n_heard
            used[j] = u

    def serial(G, P, who, radius, khash, gd, gh, h, eps, r, d_min, cap, max_iter, tol, pos, status, heard, used,
               bad):
        if stamp < 0:
            return
        _solve_group(0, who.shape[0], G, P, who, radius, khash, gd, gh, h, eps, r, d_min, cap, max_iter, tol,
                     pos, status, heard, used, bad)

    def parallel(G, P, who, radius, khash, gd, gh, h, eps, r, d_min, cap, max_iter, tol, pos, status, heard, used,
                 bad):
        if stamp < 0:
            return
        n = who.shape[0]
        for g in _prange((n + _SOLVE_GROUP - 1) // _SOLVE_GROUP):
            _solve_group(g * _SOLVE_GROUP, min(n, (g + 1) * _SOLVE_GROUP), G, P, who, radius, khash, gd, gh, h, eps,
                         r, d_min, cap, max_iter, tol, pos, status, heard, used, bad)

    for fn, name in ((group, "_solve_group"), (serial, "_solve_serial"), (parallel, "_solve_parallel")):
        fn.__name__ = name
    return group, serial, parallel


#: Nodes per task of the fused kernel (each task allocates its scratch arrays once; small groups
#: balance the two threads on the last nodes of a launch).
_SOLVE_GROUP = 64

_solve_group, _solve_serial, _solve_parallel = _fused_kernels(_sources_hash(kernels, ranging, trilateration))
_KERNELS.register(nogil=True)(_solve_group)
_KERNELS.register(nogil=True)(_solve_serial)
_KERNELS.register(parallel=True)(_solve_parallel)


# ----------------------------------------------------------------------------------------------
# The simulator
# ----------------------------------------------------------------------------------------------

def simulate_least_squares(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int,
                           d_min: float | None = None, source: SimulatedSource | None = None,
                           chunk_pairs: int = 1 << 24) -> MissionResult:
    """Simulate the generic mission: every waypoint ranges every node in range, Eq. (3.8) over all.

    Each node's estimate is the least-squares solution of Eq. (3.8) (Sec. 3.2.2) over all its
    ground distances d = sqrt(s'^2 - h^2) (Sec. 3.2), or only those with d >= ``d_min``; ranges
    with s' < h have no ground distance and are dropped (Sec. 3.3.2). One fused kernel per node
    (module docstring); bit-identical to :func:`simulate_least_squares_reference` for every
    ``chunk_pairs``.

    Parameters
    ----------
    plan : Plan
        Any plan; every waypoint is a ranging point.
    nodes : (n, 2) array_like
        True node positions (m).
    scenario : Scenario
        Radio (r, eps_s, error law) and drone (h, gamma_d, gamma_h) of the mission.
    seed : int
        Key of the measurement noise: pair (waypoint, node) always gets the same noise.
    d_min : float, optional
        Use only ground distances >= ``d_min`` (m); default all.
    source : SimulatedSource, optional
        A prepared source (e.g. recording the ranges for a log), used as it is by the reference
        protocol :func:`localize_least_squares` (not streamed).
    chunk_pairs : int, default 2**24
        About how many candidate pairs one launch of the fused kernel visits (how soon a Ctrl-C is
        seen; memory does not depend on it, nor do the results).

    Returns
    -------
    MissionResult
        Per node the estimate and its :class:`~skyloc.reasons.Reason` (``OUT_OF_RANGE`` when no
        waypoint heard it, ``TOO_FEW`` below three usable ranges, ``DEGENERATE`` for collinear
        waypoints); ``measurements`` counts the ranges answered (in range), ``trilaterations``
        is 1 per node with at least three usable ranges, ``extra["ranges_used"]`` the usable
        ranges per node. ``waypoints_used`` is -1 (all ranges are used, not three).

    Examples
    --------
    Four SCAN lines over a 300 m x 300 m area, a range every 10 m; noise-free ranges give the
    nodes back:

    >>> from skyloc.planning.baselines import plan_scan
    >>> from skyloc.scenario import Area, Drone, Radio, Scenario
    >>> sc = Scenario(Area(300.0, 300.0), Radio(150.0, 0.0), Drone(15.0))
    >>> plan = plan_scan(sc, spacing=75.0, beacon_interval=10.0)
    >>> nodes = np.array([[40.0, 50.0], [260.0, 200.0]])
    >>> res = simulate_least_squares(plan, nodes, sc, seed=1)
    >>> res.estimates.round(6), res.localized_fraction
    (array([[ 40.,  50.],
           [260., 200.]]), 1.0)
    >>> bool(res.extra["ranges_used"].min() > 3)
    True
    """
    nodes = _checked_nodes(nodes)
    if source is not None:
        return MissionResult.of(localize_least_squares(plan, source, d_min), nodes)
    if scenario.radio.error != "uniform":   # the fused kernel draws the uniform law only
        return MissionResult.of(_localize_in_blocks(plan, nodes, scenario, seed, d_min,
                                                    min(int(chunk_pairs), _BLOCK_PAIRS)), nodes)
    return MissionResult.of(_localize_fused(plan, nodes, scenario, seed, d_min, chunk_pairs), nodes)


#: Pairs per block of :func:`_localize_in_blocks` (it holds about 60 bytes per pair).
_BLOCK_PAIRS = 1_000_000


def _checked_nodes(nodes) -> np.ndarray:
    nodes = np.ascontiguousarray(np.asarray(nodes, float).reshape(-1, 2))
    bad = int(np.count_nonzero(~np.isfinite(nodes).all(axis=1)))
    if bad:
        raise ParameterError(f"{bad} node position(s) are not finite (NaN or inf); fix the deployment.")
    return nodes


def _localize_in_blocks(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int, d_min: float | None,
                        chunk_pairs: int) -> Localization:
    """The mission unfused, in blocks of whole nodes (memory: about ``chunk_pairs`` pairs).

    :func:`pairs_by_node`, the source's keyed measurement (any error law), the usable ranges (the
    others NaN, which the CSR kernel skips: the arithmetic of the compacted ranges) and
    :func:`~skyloc.model.trilateration.trilaterate_csr`. The path of the Gaussian law.
    """
    n = len(nodes)
    src = SimulatedSource(plan, nodes, scenario, seed)
    pos, status, used, heard = _blank(n)
    for blk in pairs_by_node(plan.waypoints, nodes, reach(scenario) + _PAD, max(int(chunk_pairs), 1)):
        m = src.measure(blk.wp_idx, blk.node_idx)
        use = m.in_range & ~m.below
        if d_min is not None:
            use &= m.ground >= d_min
        res = trilaterate_csr(blk.anchors, np.where(use, m.ground, np.nan), blk.offsets)
        pos[blk.who], status[blk.who] = res.position, res.status
        for counts, flags in ((heard, m.in_range), (used, use)):
            c = np.concatenate([[0], np.cumsum(flags)])
            counts[blk.who] = c[blk.offsets[1:]] - c[blk.offsets[:-1]]
    return _localization(pos, status, used, heard, int(heard.sum()))


def _localize_fused(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int, d_min: float | None,
                    chunk_pairs: int) -> Localization:
    """The fused kernel over the nodes, in launches of about ``chunk_pairs`` candidate pairs."""
    n = len(nodes)
    pos, status, used, heard = _blank(n)
    W = np.ascontiguousarray(plan.waypoints, dtype=float).reshape(-1, 2)
    if n and len(W):
        radius = reach(scenario) + _PAD
        grid = _WaypointGrid(W, radius)
        g = grid.args()
        order = grid.node_order(nodes)
        counts = _candidate_counts(g, nodes, order, radius)
        bounds, _ = _node_blocks(counts, max(int(chunk_pairs), 1))
        kernels.ensure_compiled()      # the fused kernel calls the model's kernels
        drone, radio = scenario.drone, scenario.radio
        model = (ranging.key_hash(seed), float(drone.gamma_d), float(drone.gamma_h), float(drone.h),
                 float(radio.eps_s), float(radio.r), -math.inf if d_min is None else float(d_min))
        bad = np.zeros(1, np.int64)
        for a, b in zip(bounds[:-1], bounds[1:]):
            cap = max(int(counts[a:b].max()), 1)
            _launch(_solve_serial, _solve_parallel, b - a, g, nodes, order[a:b], radius, *model, cap,
                    MAX_ITER, TOL, pos, status, heard, used, bad)
        _check_walk(bad)
    return _localization(pos, status, used, heard, int(heard.sum()))
