r"""The certified error bound of a position computed from a range log (Sec. 3.2, Eqs. 3.6-3.9).

**What a range tells, exactly.** The drone logs its nominal position W = (x, y, z) and measures
s' = |W~ P| + e_s, where the actual drone W~ lies in the cylinder of radius gamma_d and half
height gamma_h around W (Fig. 3.2) and |e_s| <= eps_s (Sec. 3.2). The node's antenna is at an
unknown height a in [0, a_max] (``node_height_max``: a sensor on a stake or a box; a_max = 0 is the
thesis's ground node). Like the altitude error of Eq. (3.5), the antenna height only changes the
vertical difference, which lies in [z - gamma_h - a_max, z + gamma_h], so its absolute value lies in
[v_lo, v_hi] with v_lo = max(z - gamma_h - a_max, 0) and v_hi = max(z + gamma_h, a_max + gamma_h - z)
(the same treatment as the secure threat model's v, :func:`skyloc.secure.threat.ground_radius`).
For a node P at ground distance rho from w = (x, y) the distance |W~ P| ranges over [min, max]
with min = sqrt(max(rho - gamma_d, 0)^2 + v_lo^2) and max = sqrt((rho + gamma_d)^2 + v_hi^2)
(horizontal offset, vertical difference and height range over a connected set), so the range is
possible iff min - eps_s <= s' <= max + eps_s, i.e. (:func:`annulus_bounds`)

    L <= rho <= U,   U = gamma_d + sqrt((s' + eps_s)^2 - v_lo^2),
                     L = max(0, sqrt((s' - eps_s)^2 - v_hi^2) - gamma_d).

A range shorter than the altitude (s' < z: an elevated node right below the drone) is ordinary
inside this model; only s' + eps_s < v_lo is impossible (no height, drone error or noise explains
it), and :func:`annulus_bounds` reports it.

This is the exact form of the ground error of Theorem 1: (U - L)/2 tends to Eq. (3.6)'s E_d when
gamma_d, gamma_h, eps_s << d (tests compare). A non-line-of-sight range is *longer* than the
direct path (the first path of a UWB pulse is the shortest), so for it only rho <= U holds: the
upper bound is valid for every range, the lower bound only for line-of-sight ones. A DIR range
also tells the sector: the node heard beacon orientation d of Tab. 7.1, whose sector has half
beamwidth theta < pi/6 (the six sectors are disjoint, Sec. 7.2), so P lies in the wedge of half
angle pi/6 around psi_d = d pi/3 from the actual drone, i.e. within gamma_d of that wedge from w.

**The certified region.** For a set S of ranges and a set O of them declared outliers, P lies in

    R_t(S, O) = {Q : |Q - w_i| <= U_i for all i in S, and the lower bound and wedge of every
                 i in S \ O hold, except for at most t of them}

whenever at most t ranges of S \ O are outliers themselves. The **certified bound** of an
estimate P^ is max over R_t of |Q - P^|: no error within the model can put the node further
from P^. It holds for any estimator, in particular the least-squares estimate of Eq. (3.8) over
k > 3 ranges (docs/decisions/localize.md, Sec. 2, has the proof).

**Computing it exactly.** R_t is a compact set bounded by arcs and segments; |Q - P^| has no
local maximum inside it, nor inside an arc or segment except at the farthest point of an arc's
circle from P^, so the maximum is attained at an intersection point of two boundary curves or at
the farthest point of a circle. :func:`region_kernel` enumerates these candidates, keeps those in
R_t (with a tolerance of ``tau``) and takes the farthest one; the same candidates give the
consensus: the fewest ranges whose lower bound (or wedge) must be dropped for a point in every
disc to exist (a candidate reaches the minimum, since every cell of the arrangement has one on
its closure). :func:`region_reference` is the same definition in plain Python, one node at a
time; the tests check both against a dense grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "WEDGE_HALF_ANGLE",
    "RegionMemo",
    "best_triple_kernel",
    "annulus_bounds",
    "build_constraints",
    "build_constraints_reference",
    "vertical_range",
    "region_check",
    "region_bound_memo",
    "region_kernel",
    "region_kernel_memo",
    "region_kernel_plain",
    "region_reference",
]

#: Half angle (rad) of the sector a DIR beacon of one orientation covers at most (Tab. 7.1).
WEDGE_HALF_ANGLE = math.pi / 6


def vertical_range(z: ArrayLike, gamma_h: float | np.ndarray = 0.0, node_height_max: float | np.ndarray = 0.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """[v_lo, v_hi]: the least and largest |vertical difference| between the actual drone and the antenna.

    The drone is at z +- gamma_h (Sec. 3.2, Eq. 3.5), the antenna anywhere in [0, node_height_max]:
    v_lo = max(z - gamma_h - a_max, 0), v_hi = max(z + gamma_h, a_max + gamma_h - z) (module docstring).
    """
    z = np.asarray(z, float)
    return (np.maximum(z - gamma_h - node_height_max, 0.0),
            np.maximum(z + gamma_h, node_height_max + gamma_h - z))


def annulus_bounds(slant: ArrayLike, z: ArrayLike, eps_s: float, gamma_d: float | np.ndarray = 0.0,
                   gamma_h: float | np.ndarray = 0.0, node_height_max: float | np.ndarray = 0.0,
                   possible: bool = False) -> tuple[np.ndarray, ...]:
    """Exact interval [L, U] of the ground distance |P - w| compatible with one range (module docstring).

    Parameters
    ----------
    slant : measured slant distances s' (m), >= 0.
    z : logged drone altitudes (m).
    eps_s, gamma_d, gamma_h : instrumental, rolling and altitude precisions (Sec. 3.2); gamma_d and
        gamma_h may be arrays (one value per range: the log's own position accuracy).
    node_height_max : a_max, the highest a node's antenna may be above the ground (m).
    possible : also return where the range is possible at all (s' + eps_s >= v_lo).

    Returns
    -------
    (L, U) arrays (and ``possible`` with ``possible=True``); U is valid for a lengthened (NLOS)
    range too, L only for a direct one. Where the range is impossible U is gamma_d: no point
    satisfies the range, and the node must be reported inconsistent, not certified.
    """
    s = np.asarray(slant, float)
    v_lo, v_hi = vertical_range(z, gamma_h, node_height_max)
    reach = (s + eps_s) ** 2 - v_lo ** 2
    up = gamma_d + np.sqrt(np.maximum(reach, 0.0))
    q = (s - eps_s) ** 2 - v_hi ** 2
    low = np.where((s > eps_s) & (q > 0), np.sqrt(np.maximum(q, 0.0)) - gamma_d, 0.0)
    if possible:
        return np.maximum(low, 0.0), up, reach >= 0
    return np.maximum(low, 0.0), up


def build_constraints(wx: ArrayLike, wy: ArrayLike, low: ArrayLike, up: ArrayLike, orientation: ArrayLike,
                      sel: ArrayLike, gamma_d: float | np.ndarray,
                      half_angle: float = WEDGE_HALF_ANGLE
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Flatten the constraints of the selected ranges of each node for :func:`region_kernel`.

    Parameters
    ----------
    wx, wy, low, up : (m,) arrays over all ranges (ground waypoint, annulus bounds).
    orientation : (m,) int, register index 0..5 or -1 (no wedge).
    sel : (n, s) int indices into the ranges, -1 padding; column j of node i is bit j.
    gamma_d : rolling precision (the wedge apex may be off by that much): a number or (m,) per range.

    Returns
    -------
    circles (Mc, 4) [cx, cy, R, sense], circle bits (Mc,), circle offsets (n+1,),
    lines (Ml, 3) [nx, ny, b] meaning nx x + ny y >= b, line bits (Ml,), line offsets (n+1,).
    sense +1: inside the circle (an upper bound, bit -1: never dropped); -1: outside (a lower bound).
    """
    sel = np.ascontiguousarray(sel, np.int64)
    n, s = sel.shape
    valid = sel >= 0
    idx = np.where(valid, sel, 0)
    bit = np.broadcast_to(np.arange(s), (n, s))
    # upper circles: one per valid range, lower circles where L > 0 (one numba pass: 10x the
    # numpy of build_constraints_reference); wedges where oriented
    circles, cbit, coff, has_wedge = _circle_rows(np.asarray(wx, float), np.asarray(wy, float),
                                                  np.asarray(low, float), np.asarray(up, float),
                                                  np.asarray(orientation), sel)
    nl = 2 * has_wedge.sum(1)
    loff = np.r_[0, np.cumsum(nl)].astype(np.int64)
    lines, lbit = _wedge_lines(wx, wy, orientation, idx, has_wedge, bit, gamma_d, half_angle)
    return (np.ascontiguousarray(circles, float), cbit, coff,
            np.ascontiguousarray(lines, float), lbit, loff)


def _wedge_lines(wx, wy, orientation, idx, has_wedge, bit, gamma_d, half_angle):
    """The two half-planes of each oriented range's wedge (Tab. 7.1), as lines and their bits.

    Shared by :func:`build_constraints` and its reference (their circles differ, not their wedges).
    """
    w_rows, w_cols = np.nonzero(has_wedge)
    rw = idx[w_rows, w_cols]
    psi = np.asarray(orientation)[rw].astype(float) * (math.pi / 3)
    ax, ay = np.cos(psi - half_angle), np.sin(psi - half_angle)
    bx, by = np.cos(psi + half_angle), np.sin(psi + half_angle)
    n1 = np.column_stack([-ay, ax])      # cross(a, Q - w) >= -gamma_d
    n2 = np.column_stack([by, -bx])      # cross(Q - w, b) >= -gamma_d
    w = np.column_stack([np.asarray(wx)[rw], np.asarray(wy)[rw]])
    gd = np.broadcast_to(np.asarray(gamma_d, float), np.shape(wx))[rw]
    b1 = np.sum(n1 * w, 1) - gd
    b2 = np.sum(n2 * w, 1) - gd
    lines = np.empty((2 * len(rw), 3))
    lines[0::2, :2], lines[0::2, 2] = n1, b1
    lines[1::2, :2], lines[1::2, 2] = n2, b2
    lbit = np.repeat(bit[w_rows, w_cols], 2).astype(np.int64)
    # lines must be grouped by node: rows are already in node order from np.nonzero
    return lines, lbit


def build_constraints_reference(wx: ArrayLike, wy: ArrayLike, low: ArrayLike, up: ArrayLike, orientation: ArrayLike,
                      sel: ArrayLike, gamma_d: float | np.ndarray,
                      half_angle: float = WEDGE_HALF_ANGLE
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`build_constraints` in numpy (its reference: tests compare them); same parameters and returns."""
    sel = np.asarray(sel, np.int64)
    n, s = sel.shape
    valid = sel >= 0
    idx = np.where(valid, sel, 0)
    bit = np.broadcast_to(np.arange(s), (n, s))
    # upper circles: one per valid range; lower circles where L > 0; wedges where oriented
    has_low = valid & (np.asarray(low)[idx] > 0)
    o = np.asarray(orientation)[idx]
    has_wedge = valid & (o >= 0)
    nc = valid.sum(1) + has_low.sum(1)
    nl = 2 * has_wedge.sum(1)
    coff = np.r_[0, np.cumsum(nc)].astype(np.int64)
    loff = np.r_[0, np.cumsum(nl)].astype(np.int64)
    # order within a node: uppers then lowers (any order is fine for the kernel)
    up_rows, up_cols = np.nonzero(valid)
    lo_rows, lo_cols = np.nonzero(has_low)
    rows = np.r_[up_rows, lo_rows]
    cols = np.r_[up_cols, lo_cols]
    kind = np.r_[np.ones(len(up_rows)), -np.ones(len(lo_rows))]
    order = np.lexsort((kind * -1, rows))
    rows, cols, kind = rows[order], cols[order], kind[order]
    r = idx[rows, cols]
    circles = np.column_stack([np.asarray(wx)[r], np.asarray(wy)[r],
                               np.where(kind > 0, np.asarray(up)[r], np.asarray(low)[r]), kind])
    cbit = np.where(kind > 0, -1, bit[rows, cols]).astype(np.int64)
    lines, lbit = _wedge_lines(wx, wy, orientation, idx, has_wedge, bit, gamma_d, half_angle)
    return (np.ascontiguousarray(circles, float), cbit, coff,
            np.ascontiguousarray(lines, float), lbit, loff)


@njit(cache=True)
def _circle_rows(wx, wy, low, up, orientation, sel):
    """The circles of :func:`build_constraints`, their bits and offsets.

    Per node (row of ``sel``) its upper circles, then its lower ones (L > 0), each in column order;
    bit -1 for an upper one, the column for a lower one; and which ranges have a wedge (oriented).
    One pass over ``sel`` (the rows' values are
    gathered from all over the batch: a counting pass first cost a quarter more), into arrays of
    the largest size, returned as their filled part.
    """
    n, s = sel.shape
    coff = np.zeros(n + 1, np.int64)
    circles = np.empty((2 * n * s, 4))
    cbit = np.empty(2 * n * s, np.int64)
    has_wedge = np.zeros((n, s), np.bool_)
    k = 0
    for i in range(n):
        for j in range(s):
            r = sel[i, j]
            if r >= 0:
                circles[k, 0], circles[k, 1], circles[k, 2], circles[k, 3] = wx[r], wy[r], up[r], 1.0
                cbit[k] = -1
                k += 1
                has_wedge[i, j] = orientation[r] >= 0
        for j in range(s):
            r = sel[i, j]
            if r >= 0 and low[r] > 0:
                circles[k, 0], circles[k, 1], circles[k, 2], circles[k, 3] = wx[r], wy[r], low[r], -1.0
                cbit[k] = j
                k += 1
        coff[i + 1] = k
    return circles[:k], cbit[:k], coff, has_wedge


@njit(cache=True)
def _popcount(x):
    c = 0
    while x:
        x &= x - 1
        c += 1
    return c


@njit(cache=True)
def _node_candidates(circ, lines, refx, refy):
    """Every candidate point of one node: pairwise intersections, circle extremes, the reference."""
    nc = circ.shape[0]
    nl = lines.shape[0]
    cap = nc * (nc - 1) + 2 * nc * nl + (nl * (nl - 1)) // 2 + 2 * nc + 1
    out = np.empty((cap, 2))
    k = 0
    for a in range(nc):
        xa, ya, ra = circ[a, 0], circ[a, 1], circ[a, 2]
        for b in range(a + 1, nc):
            dx = circ[b, 0] - xa
            dy = circ[b, 1] - ya
            d = math.sqrt(dx * dx + dy * dy)
            if d <= 1e-12:
                continue
            rb = circ[b, 2]
            along = (ra * ra - rb * rb + d * d) / (2.0 * d)
            h2 = ra * ra - along * along
            # Clamped: a near-tangent pair still yields its (approximate) contact point; points
            # that are not in the region are discarded by the membership test anyway.
            h = math.sqrt(h2) if h2 > 0.0 else 0.0
            mx = xa + along * dx / d
            my = ya + along * dy / d
            out[k, 0] = mx - h * dy / d
            out[k, 1] = my + h * dx / d
            out[k + 1, 0] = mx + h * dy / d
            out[k + 1, 1] = my - h * dx / d
            k += 2
        for m in range(nl):
            nx, ny, nb = lines[m, 0], lines[m, 1], lines[m, 2]
            t = nx * xa + ny * ya - nb
            fx = xa - t * nx
            fy = ya - t * ny
            h2 = ra * ra - t * t
            h = math.sqrt(h2) if h2 > 0.0 else 0.0
            out[k, 0] = fx - h * ny
            out[k, 1] = fy + h * nx
            out[k + 1, 0] = fx + h * ny
            out[k + 1, 1] = fy - h * nx
            k += 2
        ex = xa - refx
        ey = ya - refy
        e = math.sqrt(ex * ex + ey * ey)
        if e <= 1e-12:
            ex, ey, e = 1.0, 0.0, 1.0
        out[k, 0] = xa + ra * ex / e
        out[k, 1] = ya + ra * ey / e
        out[k + 1, 0] = xa - ra * ex / e
        out[k + 1, 1] = ya - ra * ey / e
        k += 2
    for m in range(nl):
        for q in range(m + 1, nl):
            det = lines[m, 0] * lines[q, 1] - lines[m, 1] * lines[q, 0]
            if abs(det) <= 1e-12:
                continue
            out[k, 0] = (lines[m, 2] * lines[q, 1] - lines[q, 2] * lines[m, 1]) / det
            out[k, 1] = (lines[m, 0] * lines[q, 2] - lines[q, 0] * lines[m, 2]) / det
            k += 1
    out[k, 0] = refx
    out[k, 1] = refy
    k += 1
    return out[:k]


@njit(cache=True)
def _beyond(a, b, flip=False):
    """``sqrt(d2) > R`` for (a, b) = (d2, R), or ``R > sqrt(d2)`` for (a, b) = (R, d2) with ``flip``.

    Decided on squares, and by the square root itself only within 1e-12 (relative) of equality, so
    the answer is the square root's bit for bit at a fraction of its cost.
    """
    if flip:
        r, d2 = a, b
    else:
        d2, r = a, b
    r2 = r * r
    if d2 > r2 * (1.0 + 1e-12):
        return not flip
    if d2 < r2 * (1.0 - 1e-12):
        return flip
    d = math.sqrt(d2)
    return r > d if flip else d > r


@njit(cache=True)
def _classify(px, py, circ, cbit, lines, lbit, tau):
    """(in every upper disc, bitmask of the ranges whose droppable constraints px, py violates)."""
    mask = 0
    for a in range(circ.shape[0]):
        dx = px - circ[a, 0]
        dy = py - circ[a, 1]
        d2 = dx * dx + dy * dy
        r = circ[a, 2]
        tol = tau * (1.0 + r)
        if circ[a, 3] > 0:
            if _beyond(d2, r + tol):
                if cbit[a] < 0:
                    return False, 0
                mask |= 1 << cbit[a]
        elif r - tol > 0.0 and _beyond(r - tol, d2, True):
            mask |= 1 << cbit[a]
    return _line_mask(px, py, lines, lbit, tau, mask)


@njit(cache=True)
def _upper_box(circ, cbit, tau):
    """A box holding every point :func:`_classify` can accept.

    The intersection of the bounding boxes of the upper discs that are never dropped, each widened
    by its tolerance and a margin far above rounding (1e-9 relative and absolute), so the box only
    skips points _classify would refuse.
    """
    x0, x1, y0, y1 = -np.inf, np.inf, -np.inf, np.inf
    for a in range(circ.shape[0]):
        if circ[a, 3] > 0 and cbit[a] < 0:
            r = circ[a, 2]
            g = (r + tau * (1.0 + r)) * (1.0 + 1e-9) + 1e-9
            x0 = max(x0, circ[a, 0] - g)
            x1 = min(x1, circ[a, 0] + g)
            y0 = max(y0, circ[a, 1] - g)
            y1 = min(y1, circ[a, 1] + g)
    return x0, x1, y0, y1


@njit(cache=True)
def _line_mask(px, py, lines, lbit, tau, mask):
    """:func:`_classify`'s half-plane tests: (no never-dropped one violated, ``mask`` with the dropped bits)."""
    for m in range(lines.shape[0]):
        if lines[m, 0] * px + lines[m, 1] * py < lines[m, 2] - tau * (1.0 + abs(lines[m, 2])):
            if lbit[m] < 0:
                return False, 0
            mask |= 1 << lbit[m]
    return True, mask


@njit(cache=True, error_model="numpy")
def _pair_slots(circ, lines, C, X, Y, V):
    """The candidates of one node that do not depend on the reference: every pairwise intersection.

    The circle-circle, circle-line and line-line points of :func:`_node_candidates` with the same
    floating-point operations (the same values bit for bit), each pair in a fixed slot of ``X``, ``Y``
    (``V`` False where :func:`_node_candidates` skips the pair: concentric circles, parallel lines),
    so that the loops have no branch (``error_model="numpy"``: a skipped pair's division by zero
    gives inf or nan, flagged by ``V``, and no check precedes every division). The circle pairs
    first get their operands in columns of ``C`` (scratch, (6, >= nc (nc - 1) / 2)), then one flat
    loop over all of them computes the points: it vectorises (its square roots and divisions 4
    at a time), where a loop per circle (~16 pairs) did not pay. Returns the number of slots.
    """
    nc = circ.shape[0]
    nl = lines.shape[0]
    npair = nc * (nc - 1) // 2
    pxa, pya, pra, pdx, pdy, prb = C[0], C[1], C[2], C[3], C[4], C[5]
    base = 0
    for a in range(nc):
        xa, ya, ra = circ[a, 0], circ[a, 1], circ[a, 2]
        for b in range(a + 1, nc):
            i = base + b - a - 1
            pxa[i], pya[i], pra[i] = xa, ya, ra
            pdx[i] = circ[b, 0] - xa
            pdy[i] = circ[b, 1] - ya
            prb[i] = circ[b, 2]
        base += nc - a - 1
    for i in range(npair):
        xa, ya, ra, dx, dy, rb = pxa[i], pya[i], pra[i], pdx[i], pdy[i], prb[i]
        d = math.sqrt(dx * dx + dy * dy)
        V[i] = V[npair + i] = not d <= 1e-12
        along = (ra * ra - rb * rb + d * d) / (2.0 * d)
        h2 = ra * ra - along * along
        # Clamped: a near-tangent pair still yields its (approximate) contact point; points
        # that are not in the region are discarded by the membership test anyway.
        h = math.sqrt(h2) if h2 > 0.0 else 0.0
        mx = xa + along * dx / d
        my = ya + along * dy / d
        X[i] = mx - h * dy / d
        Y[i] = my + h * dx / d
        X[npair + i] = mx + h * dy / d
        Y[npair + i] = my - h * dx / d
    k = 2 * npair
    ncl = nc * nl
    for a in range(nc):
        xa, ya, ra = circ[a, 0], circ[a, 1], circ[a, 2]
        for m in range(nl):
            nx, ny, nb = lines[m, 0], lines[m, 1], lines[m, 2]
            t = nx * xa + ny * ya - nb
            fx = xa - t * nx
            fy = ya - t * ny
            h2 = ra * ra - t * t
            h = math.sqrt(h2) if h2 > 0.0 else 0.0
            i = k + a * nl + m
            X[i] = fx - h * ny
            Y[i] = fy + h * nx
            X[i + ncl] = fx + h * ny
            Y[i + ncl] = fy - h * nx
            V[i] = V[i + ncl] = True
    k += 2 * ncl
    for m in range(nl):
        for q in range(m + 1, nl):
            det = lines[m, 0] * lines[q, 1] - lines[m, 1] * lines[q, 0]
            V[k] = not abs(det) <= 1e-12
            X[k] = (lines[m, 2] * lines[q, 1] - lines[q, 2] * lines[m, 1]) / det
            Y[k] = (lines[m, 0] * lines[q, 2] - lines[q, 0] * lines[m, 2]) / det
            k += 1
    return k


@njit(cache=True, error_model="numpy")
def _ref_slots(circ, refx, refy, X, Y, V, k):
    """The candidates that depend on the reference: each circle's farthest and nearest point, the reference.

    :func:`_node_candidates`' operations, written to ``X``, ``Y`` from slot k; returns the new count.
    """
    for a in range(circ.shape[0]):
        xa, ya, ra = circ[a, 0], circ[a, 1], circ[a, 2]
        ex = xa - refx
        ey = ya - refy
        e = math.sqrt(ex * ex + ey * ey)
        if e <= 1e-12:
            ex, ey, e = 1.0, 0.0, 1.0
        X[k], Y[k] = xa + ra * ex / e, ya + ra * ey / e
        X[k + 1], Y[k + 1] = xa - ra * ex / e, ya - ra * ey / e
        V[k] = V[k + 1] = True
        k += 2
    X[k], Y[k], V[k] = refx, refy, True
    return k + 1


@njit(cache=True)
def _sure_tests(circ, cbit, tau, t):
    """One node's circles as squared-distance thresholds for :func:`_accept`, into ``t``.

    ``t`` is (9, most): rows 0-3 x, y, lo, hi of the never-dropped upper discs, rows 4-7 of the
    droppable lower circles, row 8 their bits; lo, hi = R^2 (1 -+ 2e-12) for :func:`_classify`'s
    radius R (r + tol, or r - tol; lo = hi = -inf where r - tol <= 0: never violated). Outside
    [lo, hi], :func:`_beyond` (which decides within 1e-12 of R^2 only) surely answers by the side of
    d^2; inside, the point is left to :func:`_classify`. Returns (count upper, count lower, general);
    ``general``: the node has another kind of circle (a droppable upper one, a never-dropped lower
    one), which only :func:`_classify` handles.
    """
    nh = 0
    ns = 0
    general = False
    for a in range(circ.shape[0]):
        r = circ[a, 2]
        tol = tau * (1.0 + r)
        if circ[a, 3] > 0:
            if cbit[a] >= 0:
                general = True
                continue
            rr = r + tol
            row, i = 0, nh
            nh += 1
        else:
            if cbit[a] < 0:
                general = True
                continue
            rr = r - tol
            t[8, ns] = cbit[a]
            row, i = 4, ns
            ns += 1
        t[row, i], t[row + 1, i] = circ[a, 0], circ[a, 1]
        if row == 4 and not rr > 0.0:
            t[row + 2, i], t[row + 3, i] = -np.inf, -np.inf
        else:
            r2 = rr * rr
            t[row + 2, i], t[row + 3, i] = r2 * (1.0 - 2e-12), r2 * (1.0 + 2e-12)
    return nh, ns, general


@njit(cache=True)
def _consensus_bound(ok, masks, cand, rx, ry, given_j, use_given_j, tolerate):
    """One node's outlier set O and certified bound from its classified candidates.

    Shared by :func:`region_kernel` and its reference :func:`region_kernel_plain` (they differ only
    in which candidates they classify). O is ``given_j`` where ``use_given_j``, else the consensus:
    the smallest of the minimal masks of the candidates in every upper disc (``unique`` when no
    other mask has that size). The bound is the distance from (rx, ry) to the farthest candidate
    whose mask exceeds O by at most ``tolerate`` constraints; ``feasible``: some candidate's mask
    is within O.

    Returns
    -------
    (found, O, unique, feasible, bound); found is False when no candidate is in every disc (no
    consensus), and the node keeps its defaults.
    """
    m = cand.shape[0]
    if use_given_j:
        best = given_j
        uniq = True
    else:
        best = -1
        bestn = 1 << 30
        uniq = False
        for c in range(m):
            if not ok[c]:
                continue
            pc = _popcount(masks[c])
            if pc < bestn:
                bestn, best, uniq = pc, masks[c], True
            elif pc == bestn and masks[c] != best:
                uniq = False
                best = min(best, masks[c])  # deterministic: the smallest minimal mask
        if best < 0:
            return False, best, uniq, False, -1.0
    feasible = False
    far = -1.0
    for c in range(m):
        if not ok[c]:
            continue
        extra = masks[c] & ~best
        if extra == 0:
            feasible = True
        if _popcount(extra) <= tolerate:
            dx = cand[c, 0] - rx
            dy = cand[c, 1] - ry
            d = math.sqrt(dx * dx + dy * dy)
            if d > far:
                far = d
    return True, best, uniq, feasible, far


@njit(cache=True)
def _upper_diagonals(circ, cbit, tau):
    """:func:`_upper_box` turned by 45 degrees: bounds on x + y and x - y of every point _classify accepts.

    The never-dropped upper disc of centre c and widened radius g (:func:`_upper_box`'s) holds
    |(x + y) - (cx + cy)| <= sqrt(2) g and the same for x - y; the margin adds 1e-9 (1 + |cx| + |cy|)
    for the rounding of the sums (a few 1e-16 relative), so only refused points fall outside.
    Returns (s0, s1, d0, d1): s0 <= x + y <= s1, d0 <= x - y <= d1.
    """
    s0, s1, d0, d1 = -np.inf, np.inf, -np.inf, np.inf
    for a in range(circ.shape[0]):
        if circ[a, 3] > 0 and cbit[a] < 0:
            r = circ[a, 2]
            cx, cy = circ[a, 0], circ[a, 1]
            g = (r + tau * (1.0 + r)) * (1.0 + 1e-9) + 1e-9
            g2 = g * math.sqrt(2.0) * (1.0 + 1e-9) + 1e-9 * (1.0 + abs(cx) + abs(cy))
            s0 = max(s0, cx + cy - g2)
            s1 = min(s1, cx + cy + g2)
            d0 = max(d0, cx - cy - g2)
            d1 = min(d1, cx - cy + g2)
    return s0, s1, d0, d1


@njit(cache=True)
def _upper_skews(circ, cbit, tau):
    """:func:`_upper_box` turned by about 26.6 and 63.4 degrees: bounds on 2x + y, x + 2y, 2x - y, x - 2y.

    With :func:`_upper_box` and :func:`_upper_diagonals` a 16-gon around the never-dropped upper
    discs (152 instead of 264 points per node left on the benchmark log). The disc of centre c and
    widened radius g holds |(2x + y) - (2cx + cy)| <= sqrt(5) g (and the like); the margin adds
    1e-9 (1 + 2|cx| + 2|cy| + g) for the rounding of the sums (a few 1e-16 relative), so only
    refused points fall outside. Returns the lower bounds of the four, then the upper ones.
    """
    k0 = k1 = k2 = k3 = -np.inf
    h0 = h1 = h2 = h3 = np.inf
    for a in range(circ.shape[0]):
        if circ[a, 3] > 0 and cbit[a] < 0:
            r = circ[a, 2]
            cx, cy = circ[a, 0], circ[a, 1]
            g = (r + tau * (1.0 + r)) * (1.0 + 1e-9) + 1e-9
            g5 = g * math.sqrt(5.0) * (1.0 + 1e-9) + 1e-9 * (1.0 + 2.0 * abs(cx) + 2.0 * abs(cy) + g)
            p0, p1, p2, p3 = 2.0 * cx + cy, cx + 2.0 * cy, 2.0 * cx - cy, cx - 2.0 * cy
            k0, k1, k2, k3 = max(k0, p0 - g5), max(k1, p1 - g5), max(k2, p2 - g5), max(k3, p3 - g5)
            h0, h1, h2, h3 = min(h0, p0 + g5), min(h1, p1 + g5), min(h2, p2 + g5), min(h3, p3 + g5)
    return k0, k1, k2, k3, h0, h1, h2, h3


@njit(cache=True)
def _accept(X, Y, V, lo, hi, circ, cb, lin, lb, tau, t, G, GI, out, amb, MK, K, KM, KI, nk):
    """:func:`_classify` of the candidate slots ``lo:hi``; appends the accepted ones to K, KM, KI.

    The same (accepted, mask) as :func:`_classify` for every slot, by the cheapest sure test. Out of
    the box of :func:`_upper_box` or its turned twins (:func:`_upper_diagonals`, :func:`_upper_skews`:
    a 16-gon): refused. The rest, gathered (``G``, ``GI``), meets branch-free passes (numba vectorises
    them over the candidates) over the squared-distance thresholds :func:`_sure_tests` puts in ``t``
    (the squared distances are :func:`_classify`'s own expressions): beyond an upper disc's hi,
    refused; the others (compacted in place) within every lo and no lower circle's [lo, hi] band:
    accepted with the bits of the lower circles it is inside (below lo, ``MK``: scratch) and of the
    half-planes (:func:`_line_mask`). Only the rest (within 2e-12 of a threshold), and every point of
    a node with other kinds of circles, goes through :func:`_classify`. ``K`` (x, y), ``KM`` (mask),
    ``KI`` (slot) from row ``nk``; returns the new nk.
    """
    x0, x1, y0, y1 = _upper_box(circ, cb, tau)
    s0, s1, d0, d1 = _upper_diagonals(circ, cb, tau)
    k0, k1, k2, k3, h0, h1, h2, h3 = _upper_skews(circ, cb, tau)
    for c in range(lo, hi):  # the slots in the boxes (``amb`` as scratch: it vectorises)
        px, py = X[c], Y[c]
        sp, dp = px + py, px - py
        q0, q1, q2, q3 = 2.0 * px + py, px + 2.0 * py, 2.0 * px - py, px - 2.0 * py
        amb[c] = V[c] & ~((px < x0) | (px > x1) | (py < y0) | (py > y1) | (sp < s0) | (sp > s1) | (dp < d0)
                          | (dp > d1) | (q0 < k0) | (q0 > h0) | (q1 < k1) | (q1 > h1) | (q2 < k2) | (q2 > h2)
                          | (q3 < k3) | (q3 > h3))
    n = 0
    for c in range(lo, hi):  # branch-free compaction
        G[0, n], G[1, n], GI[n] = X[c], Y[c], c
        n += amb[c]
    nh, ns, general = _sure_tests(circ, cb, tau, t)
    gx, gy = G[0, :n], G[1, :n]
    out[:n] = general
    amb[:n] = general
    for u in range(nh):
        ux, uy, ulo, uhi = t[0, u], t[1, u], t[2, u], t[3, u]
        for i in range(n):
            dx = gx[i] - ux
            dy = gy[i] - uy
            d2 = dx * dx + dy * dy
            out[i] |= d2 > uhi
            amb[i] |= d2 >= ulo
    if general:
        for i in range(n):
            o, mk = _classify(gx[i], gy[i], circ, cb, lin, lb, tau)
            if o:
                K[nk, 0], K[nk, 1], KM[nk], KI[nk] = gx[i], gy[i], mk, GI[i]
                nk += 1
        return nk
    n2 = 0
    for i in range(n):  # in place, branch-free: the points not surely outside an upper disc
        gx[n2], gy[n2], GI[n2], amb[n2] = gx[i], gy[i], GI[i], amb[i]
        n2 += not out[i]
    mk = MK[:n2]
    mk[:] = 0
    for v in range(ns):  # the lower circles' mask bits and bands, one circle at a time (vectorises)
        vx, vy, vlo, vhi, vb = t[4, v], t[5, v], t[6, v], t[7, v], np.int64(t[8, v])
        for i in range(n2):
            dx = gx[i] - vx
            dy = gy[i] - vy
            d2 = dx * dx + dy * dy
            mk[i] |= np.int64(d2 < vlo) << vb
            amb[i] |= (d2 >= vlo) & (d2 <= vhi)
    for i in range(n2):
        px, py = gx[i], gy[i]
        if amb[i]:
            o, m_ = _classify(px, py, circ, cb, lin, lb, tau)
        else:
            o, m_ = _line_mask(px, py, lin, lb, tau, mk[i])
        if o:
            K[nk, 0], K[nk, 1], KM[nk], KI[nk] = px, py, m_, GI[i]
            nk += 1
    return nk


@njit(cache=True)
def _scratch(cap, most):
    """Scratch arrays of :func:`_accept` for nodes of at most ``cap`` candidates and ``most`` circles."""
    return (np.empty(cap), np.empty(cap), np.empty(cap, np.bool_), np.empty((6, most * (most - 1) // 2)),
            np.empty((9, most)),
            np.empty((2, cap)), np.empty(cap, np.int64), np.empty(cap, np.bool_), np.empty(cap, np.bool_),
            np.empty(cap, np.int64), np.empty((cap, 2)), np.empty(cap, np.int64), np.empty(cap, np.int64),
            np.ones(cap, np.bool_))


@njit(cache=True)
def _store(kxy, kmask, nk, K, KM, KI, na, mf):
    """Append the accepted candidates of slots below ``mf`` to the store (kxy, kmask, nk); returns it.

    K, KM, KI hold ``na`` rows (:func:`_accept`); the store grows as needed. A function of its
    own: growing the store inside the node loop of :func:`_region` cost that loop 60 % (the arrays
    it reassigns being possible aliases).
    """
    if nk + na > kxy.shape[0]:
        size = 2 * (nk + na) + 64
        kxy2 = np.empty((size, 2))
        kmask2 = np.empty(size, np.int64)
        kxy2[:nk] = kxy[:nk]
        kmask2[:nk] = kmask[:nk]
        kxy, kmask = kxy2, kmask2
    for e in range(na):
        if KI[e] < mf:
            kxy[nk, 0], kxy[nk, 1] = K[e, 0], K[e, 1]
            kmask[nk] = KM[e]
            nk += 1
    return kxy, kmask, nk


@njit(cache=True)
def _capacity(nc, nl):
    """The most candidates a node of nc circles and nl lines has (:func:`_node_candidates`)."""
    return nc * (nc - 1) + 2 * nc * nl + (nl * (nl - 1)) // 2 + 2 * nc + 1


@njit(cache=True)
def _region(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau, memo):
    """:func:`region_kernel`, and with ``memo`` what :func:`region_kernel_memo` returns besides.

    The accepted reference-free candidates of each node: coordinates, masks, CSR offsets.
    """
    n = ref.shape[0]
    bound = np.full(n, -1.0)
    outl = np.zeros(n, np.int64)
    unique = np.zeros(n, np.bool_)
    feasible = np.zeros(n, np.bool_)
    most, cap = 1, 1
    for j in range(n):
        nc = coff[j + 1] - coff[j]
        most = max(most, nc)
        cap = max(cap, _capacity(nc, loff[j + 1] - loff[j]))
    X, Y, V, C, t, G, GI, out, amb, MK, K, KM, KI, yes = _scratch(cap, most)
    kxy = np.empty((64 * n if memo else 0, 2))
    kmask = np.empty(kxy.shape[0], np.int64)
    koff = np.zeros(n + 1, np.int64)
    nk = 0
    for j in range(n):
        circ = circles[coff[j]:coff[j + 1]]
        cb = cbit[coff[j]:coff[j + 1]]
        lin = lines[loff[j]:loff[j + 1]]
        lb = lbit[loff[j]:loff[j + 1]]
        rx, ry = ref[j, 0], ref[j, 1]
        mf = _pair_slots(circ, lin, C, X, Y, V)
        m = _ref_slots(circ, rx, ry, X, Y, V, mf)
        na = _accept(X, Y, V, 0, m, circ, cb, lin, lb, tau, t, G, GI, out, amb, MK, K, KM, KI, 0)
        if memo:
            kxy, kmask, nk = _store(kxy, kmask, nk, K, KM, KI, na, mf)
            koff[j + 1] = nk
        found, best, uniq, feas, far = _consensus_bound(yes[:na], KM[:na], K[:na], rx, ry, given[j],
                                                        use_given[j], tolerate)
        if not found:
            continue
        outl[j] = best
        unique[j] = uniq
        feasible[j] = feas
        bound[j] = far
    return bound, outl, unique, feasible, kxy[:nk], kmask[:nk], koff


@njit(cache=True)
def region_kernel(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau):
    """Consensus and certified bound of every node (module docstring), one loop per node.

    :func:`region_kernel_plain` with cheaper steps, the same results bit for bit: the candidates in
    fixed slots (:func:`_pair_slots`, :func:`_ref_slots`), those in a 16-gon around the never-dropped
    upper discs gathered, then branch-free passes over squared-distance thresholds
    (:func:`_accept`; numba vectorises them) decide each one where no distance is within 2e-12
    (relative) of a radius, which :func:`_classify` decides by the same side of the same squares;
    only the rest goes through :func:`_classify`'s loop (docs/decisions/region-kernel.md).

    Parameters
    ----------
    circles, cbit, coff, lines, lbit, loff : from :func:`build_constraints`.
    ref : (n, 2) estimates P^ the bound is measured from.
    given : (n,) int64 outlier bitmasks used where ``use_given`` (else found by consensus).
    use_given : (n,) bool.
    tolerate : t, undetected outliers tolerated among the ranges kept.
    tau : relative membership tolerance (a constraint of radius R holds within tau (1 + R) m).

    Returns
    -------
    bound (n,) : max |Q - P^| over R_t(S, O) (-1 where no candidate is in every disc);
    outliers (n,) : the bitmask O (consensus, or ``given``);
    unique (n,) : the consensus O is the only minimal one (True where ``given``);
    feasible (n,) : some point lies in every upper disc and satisfies every kept constraint.
    """
    b, o, u, f, _, _, _ = _region(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau,
                                  False)
    return b, o, u, f


@njit(cache=True)
def region_kernel_memo(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau):
    """:func:`region_kernel`, and what :func:`region_bound_memo` needs to measure the bound again.

    That is, the bound of the same constraints from another reference point.

    Returns
    -------
    bound, outliers, unique, feasible : :func:`region_kernel`'s.
    kxy (K, 2), kmask (K,), koff (n+1,) : per node (CSR), the pairwise intersections (the candidates
    that do not depend on ``ref``) that are in every never-dropped disc, and their masks.
    """
    return _region(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau, True)


@njit(cache=True)
def region_bound_memo(circles, cbit, coff, lines, lbit, loff, kxy, kmask, koff, idx, ref, given, use_given, tolerate,
                      tau):
    """:func:`region_kernel` from new references, for constraints :func:`region_kernel_memo` has seen.

    The candidates are the pairwise intersections, which do not depend on the reference, and the
    circles' extremes from it and the reference itself (:func:`_node_candidates`); the first ones'
    classification is :func:`region_kernel_memo`'s (``kxy``, ``kmask``, ``koff``, on the same
    constraints and ``tau``), so only the 2 nc + 1 others are classified here. The consensus, the
    bound (a max) and feasibility (an any) do not depend on the candidates' order
    (:func:`_consensus_bound`): the results are :func:`region_kernel`'s bit for bit (tests compare).

    Parameters
    ----------
    circles, cbit, coff, lines, lbit, loff : the constraints given to :func:`region_kernel_memo`.
    kxy, kmask, koff : its candidates.
    idx : (q,) int64 the nodes (rows of its ``ref``) to measure.
    ref : (q, 2) the new references; given, use_given : (q,) as for :func:`region_kernel`.
    tolerate, tau : as for :func:`region_kernel` (``tau`` the memo's).

    Returns
    -------
    bound, outliers, unique, feasible (q,) : as :func:`region_kernel`'s.
    """
    q = idx.shape[0]
    bound = np.full(q, -1.0)
    outl = np.zeros(q, np.int64)
    unique = np.zeros(q, np.bool_)
    feasible = np.zeros(q, np.bool_)
    most, cap = 1, 1
    for t in range(q):
        j = idx[t]
        nc = coff[j + 1] - coff[j]
        most = max(most, nc)
        cap = max(cap, koff[j + 1] - koff[j] + 2 * nc + 1)
    X, Y, V, _, tests, G, GI, out, amb, MK, K, KM, KI, yes = _scratch(cap, most)
    for t in range(q):
        j = idx[t]
        circ = circles[coff[j]:coff[j + 1]]
        cb = cbit[coff[j]:coff[j + 1]]
        lin = lines[loff[j]:loff[j + 1]]
        lb = lbit[loff[j]:loff[j + 1]]
        rx, ry = ref[t, 0], ref[t, 1]
        mf = koff[j + 1] - koff[j]
        for c in range(mf):
            K[c, 0], K[c, 1] = kxy[koff[j] + c, 0], kxy[koff[j] + c, 1]
            KM[c] = kmask[koff[j] + c]
        m = _ref_slots(circ, rx, ry, X, Y, V, 0)
        na = _accept(X, Y, V, 0, m, circ, cb, lin, lb, tau, tests, G, GI, out, amb, MK, K, KM, KI, mf)
        found, best, uniq, feas, far = _consensus_bound(yes[:na], KM[:na], K[:na], rx, ry, given[t], use_given[t],
                                                        tolerate)
        if not found:
            continue
        outl[t] = best
        unique[t] = uniq
        feasible[t] = feas
        bound[t] = far
    return bound, outl, unique, feasible


class RegionMemo:
    """Each node's last consensus (constraints, accepted pairwise intersections), to measure it again.

    The candidates of a node's region are its pairwise intersections, which do not depend on the
    reference point, and 2 nc + 1 that do (:func:`_node_candidates`). ``localize_records`` measures
    the final bound of every node from its final estimate with the certifying set and outliers of
    the node's last pass: that pass's constraints, only the reference moved; and a second pass often
    picks the same certifying set again around the new estimate (2041 of 3163 nodes on the 10^6-row
    benchmark log). :meth:`consensus` and :meth:`bound` classify only the reference candidates of a
    node whose ``sel`` row, arrays and ``tau`` are the remembered ones (:func:`region_bound_memo`),
    and run :func:`build_constraints` + :func:`region_kernel_memo` for the others (remembering them):
    the same results either way.
    """

    def __init__(self) -> None:
        self._passes: list[tuple] = []
        self._pass = np.zeros(0, np.int64)    # per node: the store holding its constraints (-1 none), its row
        self._row = np.zeros(0, np.int64)

    def _measure(self, arrays: tuple, sel: np.ndarray, nodes: np.ndarray, ref: np.ndarray, given: np.ndarray,
                 use_given: np.ndarray, tolerate: int, tau: float, memo: bool) -> tuple[np.ndarray, ...]:
        """:func:`region_kernel`'s 4 arrays for ``nodes``, from the stores where they match."""
        nodes = np.asarray(nodes, np.int64)
        ref = np.ascontiguousarray(ref, float)
        sel = np.asarray(sel)
        q = nodes.size
        res = (np.full(q, -1.0), np.zeros(q, np.int64), np.zeros(q, np.bool_), np.zeros(q, np.bool_))
        todo = np.ones(q, np.bool_)
        last = np.full(q, -1, np.int64)
        known = nodes < self._pass.size
        last[known] = self._pass[nodes[known]]
        for p, (inputs, tau_p, rows, cons, kxy, kmask, koff) in enumerate(self._passes):
            if tau_p != tau or any(a is not b for a, b in zip(inputs, arrays)):
                continue
            t = np.flatnonzero(last == p)
            r = self._row[nodes[t]]
            same = (rows[r] == sel[nodes[t]]).all(1)
            t, r = t[same], r[same]
            if t.size:
                circles, cbit, coff, lines, lbit, loff = cons
                out = region_bound_memo(circles, cbit, coff, lines, lbit, loff, kxy, kmask, koff, r, ref[t],
                                        given[t], use_given[t], tolerate, tau)
                for a, b in zip(res, out):
                    a[t] = b
                todo[t] = False
        if todo.any():
            t = np.flatnonzero(todo)
            fresh = nodes[t]
            rows = sel[fresh]
            wx, wy, low, up, orientation, gamma_d = arrays
            cons = build_constraints(wx, wy, low, up, orientation, rows, gamma_d)
            out = region_kernel_memo(*cons, ref[t], given[t], use_given[t], tolerate, tau)
            for a, b in zip(res, out[:4]):
                a[t] = b
            if memo:
                need = int(fresh.max()) + 1
                if need > self._pass.size:
                    self._pass = np.r_[self._pass, np.full(need - self._pass.size, -1, np.int64)]
                    self._row = np.r_[self._row, np.zeros(need - self._row.size, np.int64)]
                self._pass[fresh] = len(self._passes)
                self._row[fresh] = np.arange(fresh.size)
                self._passes.append((arrays, tau, rows, cons, *out[4:]))
        return res

    def consensus(self, wx: np.ndarray, wy: np.ndarray, low: np.ndarray, up: np.ndarray, orientation: np.ndarray,
                  sel: np.ndarray, nodes: np.ndarray, ref: np.ndarray, gamma_d: np.ndarray, tolerate: int,
                  tau: float) -> tuple[np.ndarray, ...]:
        """:func:`region_kernel`'s consensus (no given outliers) of the nodes ``nodes``, remembered.

        Certifying sets ``sel[nodes]``, references ``ref``, the other arguments those of
        :func:`build_constraints` and :func:`region_kernel`. Returns the kernel's 4 arrays.
        """
        q = np.size(nodes)
        return self._measure((wx, wy, low, up, orientation, gamma_d), sel, nodes, ref, np.zeros(q, np.int64),
                             np.zeros(q, np.bool_), tolerate, tau, True)

    def bound(self, wx: np.ndarray, wy: np.ndarray, low: np.ndarray, up: np.ndarray, orientation: np.ndarray,
              sel: np.ndarray, nodes: np.ndarray, ref: np.ndarray, given: np.ndarray, gamma_d: np.ndarray,
              tolerate: int, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(bound, feasible) of :func:`region_kernel` with the outliers ``given`` (``use_given``).

        For the nodes ``nodes`` of certifying sets ``sel[nodes]``, from the references ``ref``.
        """
        q = np.size(nodes)
        b, _, _, f = self._measure((wx, wy, low, up, orientation, gamma_d), sel, nodes, ref,
                                   np.asarray(given, np.int64), np.ones(q, np.bool_), tolerate, tau, False)
        return b, f


@njit(cache=True)
def region_kernel_plain(circles, cbit, coff, lines, lbit, loff, ref, given, use_given, tolerate, tau):
    """Consensus and certified bound of every node (module docstring), one loop per node.

    Every candidate in the box is classified in full: the bit-for-bit reference of
    :func:`region_kernel` (tests compare them); its parameters and returns are :func:`region_kernel`'s.
    """
    n = ref.shape[0]
    bound = np.full(n, -1.0)
    outl = np.zeros(n, np.int64)
    unique = np.zeros(n, np.bool_)
    feasible = np.zeros(n, np.bool_)
    for j in range(n):
        circ = circles[coff[j]:coff[j + 1]]
        cb = cbit[coff[j]:coff[j + 1]]
        lin = lines[loff[j]:loff[j + 1]]
        lb = lbit[loff[j]:loff[j + 1]]
        rx, ry = ref[j, 0], ref[j, 1]
        cand = _node_candidates(circ, lin, rx, ry)
        m = cand.shape[0]
        ok = np.zeros(m, np.bool_)
        masks = np.zeros(m, np.int64)
        x0, x1, y0, y1 = _upper_box(circ, cb, tau)
        for c in range(m):
            px, py = cand[c, 0], cand[c, 1]
            if px < x0 or px > x1 or py < y0 or py > y1:
                continue        # outside an upper disc: _classify would return (False, 0)
            o, mk = _classify(px, py, circ, cb, lin, lb, tau)
            ok[c] = o
            masks[c] = mk
        found, best, uniq, feas, far = _consensus_bound(ok, masks, cand, rx, ry, given[j], use_given[j], tolerate)
        if not found:
            continue
        outl[j] = best
        unique[j] = uniq
        feasible[j] = feas
        bound[j] = far
    return bound, outl, unique, feasible


def region_reference(circles: Sequence[tuple[float, float, float, float, int]],
                     lines: Sequence[tuple[float, float, float, int]], ref: Sequence[float] | np.ndarray,
                     given: int | None = None, tolerate: int = 1, tau: float = 1e-9
                     ) -> tuple[float, int, bool, bool]:
    """One node in plain Python: the same definition as :func:`region_kernel` (the oracle).

    ``circles`` is a list of (cx, cy, R, sense, bit) (bit -1 never dropped), ``lines`` a list of
    (nx, ny, b, bit) for nx x + ny y >= b. Enumerates the candidate points with
    ``itertools``-style loops, the consensus by brute force over the candidates' masks.
    Returns (bound, outliers mask, unique, feasible) like the kernel.
    """
    rx, ry = float(ref[0]), float(ref[1])
    pts = [(rx, ry)]
    for a, (xa, ya, ra, _, _) in enumerate(circles):
        for xb, yb, rb, _, _ in circles[a + 1:]:
            d = math.hypot(xb - xa, yb - ya)
            if d <= 1e-12:
                continue
            t = (ra * ra - rb * rb + d * d) / (2 * d)
            h = math.sqrt(max(ra * ra - t * t, 0.0))
            ux, uy = (xb - xa) / d, (yb - ya) / d
            pts += [(xa + t * ux - h * uy, ya + t * uy + h * ux), (xa + t * ux + h * uy, ya + t * uy - h * ux)]
        for nx, ny, nb, _ in lines:
            t = nx * xa + ny * ya - nb
            h = math.sqrt(max(ra * ra - t * t, 0.0))
            fx, fy = xa - t * nx, ya - t * ny
            pts += [(fx - h * ny, fy + h * nx), (fx + h * ny, fy - h * nx)]
        e = math.hypot(xa - rx, ya - ry)
        ex, ey = ((xa - rx) / e, (ya - ry) / e) if e > 1e-12 else (1.0, 0.0)
        pts += [(xa + ra * ex, ya + ra * ey), (xa - ra * ex, ya - ra * ey)]
    for m, (n1x, n1y, b1, _) in enumerate(lines):
        for n2x, n2y, b2, _ in lines[m + 1:]:
            det = n1x * n2y - n1y * n2x
            if abs(det) > 1e-12:
                pts.append(((b1 * n2y - b2 * n1y) / det, (n1x * b2 - n2x * b1) / det))

    def classify(px, py):
        mask = 0
        for cx, cy, r, sense, bit in circles:
            d = math.hypot(px - cx, py - cy)
            tol = tau * (1 + r)
            bad = d > r + tol if sense > 0 else d < r - tol
            if bad:
                if bit < 0:
                    return None
                mask |= 1 << bit
        for nx, ny, nb, bit in lines:
            if nx * px + ny * py < nb - tau * (1 + abs(nb)):
                if bit < 0:
                    return None
                mask |= 1 << bit
        return mask

    masks = [(p, classify(*p)) for p in pts]
    masks = [(p, mk) for p, mk in masks if mk is not None]
    if given is None:
        if not masks:
            return -1.0, 0, False, False
        fewest = min(bin(mk).count("1") for _, mk in masks)
        minimal = {mk for _, mk in masks if bin(mk).count("1") == fewest}
        best = min(minimal)
        unique = len(minimal) == 1
    else:
        best, unique = int(given), True
    kept = [p for p, mk in masks if bin(mk & ~best).count("1") <= tolerate]
    feasible = any(mk & ~best == 0 for _, mk in masks)
    bound = max((math.hypot(px - rx, py - ry) for px, py in kept), default=-1.0)
    return bound, best, unique, feasible


def region_check(circles: Sequence[tuple[float, float, float, float, int]],
                 lines: Sequence[tuple[float, float, float, int]], ref: Sequence[float] | np.ndarray,
                 given: int | None = None, tolerate: int = 1, tau: float = 1e-9
                 ) -> tuple[float, int, bool, bool]:
    """:func:`region_reference`'s definition with numpy over the candidates (the re-check's speed).

    The same candidates (every pair of circles, circle and line, pair of lines, each circle's
    nearest and farthest point from ``ref``, ``ref`` itself) and the same membership test, as
    whole-array expressions instead of Python loops; no code shared with :func:`region_kernel`.
    :func:`~skyloc.localize.solve.check_bounds` runs it (12 ms a node in plain Python, ~1 ms here);
    tests compare it with :func:`region_reference`. Returns (bound, outliers mask, unique, feasible).
    """
    rx, ry = float(ref[0]), float(ref[1])
    C = np.asarray([c[:4] for c in circles], float).reshape(-1, 4)
    cbits = np.asarray([c[4] for c in circles], np.int64)
    L = np.asarray([ln[:3] for ln in lines], float).reshape(-1, 3)
    lbits = np.asarray([ln[3] for ln in lines], np.int64)
    xs, ys = [np.array([rx])], [np.array([ry])]
    a, b = np.triu_indices(len(C), 1)
    xa, ya, ra = C[a, 0], C[a, 1], C[a, 2]
    dx, dy = C[b, 0] - xa, C[b, 1] - ya
    d = np.hypot(dx, dy)
    k = d > 1e-12
    xa, ya, ra, dx, dy, d, rb = xa[k], ya[k], ra[k], dx[k], dy[k], d[k], C[b[k], 2]
    t = (ra * ra - rb * rb + d * d) / (2 * d)
    h = np.sqrt(np.maximum(ra * ra - t * t, 0.0))
    ux, uy = dx / d, dy / d
    xs += [xa + t * ux - h * uy, xa + t * ux + h * uy]
    ys += [ya + t * uy + h * ux, ya + t * uy - h * ux]
    if len(L) and len(C):
        ci, li = np.divmod(np.arange(len(C) * len(L)), len(L))
        cx, cy, cr = C[ci, 0], C[ci, 1], C[ci, 2]
        nx, ny, nb = L[li, 0], L[li, 1], L[li, 2]
        t = nx * cx + ny * cy - nb
        h = np.sqrt(np.maximum(cr * cr - t * t, 0.0))
        fx, fy = cx - t * nx, cy - t * ny
        xs += [fx - h * ny, fx + h * ny]
        ys += [fy + h * nx, fy - h * nx]
    e = np.hypot(C[:, 0] - rx, C[:, 1] - ry)
    far = e > 1e-12
    ex = np.where(far, (C[:, 0] - rx) / np.where(far, e, 1.0), 1.0)
    ey = np.where(far, (C[:, 1] - ry) / np.where(far, e, 1.0), 0.0)
    xs += [C[:, 0] + C[:, 2] * ex, C[:, 0] - C[:, 2] * ex]
    ys += [C[:, 1] + C[:, 2] * ey, C[:, 1] - C[:, 2] * ey]
    m, q = np.triu_indices(len(L), 1)
    det = L[m, 0] * L[q, 1] - L[m, 1] * L[q, 0]
    k = np.abs(det) > 1e-12
    m, q, det = m[k], q[k], det[k]
    xs.append((L[m, 2] * L[q, 1] - L[q, 2] * L[m, 1]) / det)
    ys.append((L[m, 0] * L[q, 2] - L[q, 0] * L[m, 2]) / det)
    px, py = np.concatenate(xs), np.concatenate(ys)
    # membership: bad[i, c] where point i violates constraint c
    dist = np.hypot(px[:, None] - C[:, 0], py[:, None] - C[:, 1])
    tol = tau * (1 + C[:, 2])
    bad_c = np.where(C[:, 3] > 0, dist > C[:, 2] + tol, dist < C[:, 2] - tol)
    bad_l = L[:, 0] * px[:, None] + L[:, 1] * py[:, None] < L[:, 2] - tau * (1 + np.abs(L[:, 2]))
    bad = np.concatenate([bad_c, bad_l], axis=1)
    bits = np.concatenate([cbits, lbits])
    inside = ~bad[:, bits < 0].any(1)
    mask = np.zeros(len(px), np.int64)
    for bit in np.unique(bits[bits >= 0]):
        mask |= bad[:, bits == bit].any(1).astype(np.int64) << int(bit)
    mask, px, py = mask[inside], px[inside], py[inside]
    pop = _popcounts(mask)
    if given is None:
        if not len(mask):
            return -1.0, 0, False, False
        minimal = np.unique(mask[pop == pop.min()])
        best, unique = int(minimal[0]), len(minimal) == 1
    else:
        best, unique = int(given), True
    extra = mask & ~best
    kept = _popcounts(extra) <= tolerate
    feasible = bool((extra == 0).any())
    bound = float(np.hypot(px[kept] - rx, py[kept] - ry).max()) if kept.any() else -1.0
    return bound, best, unique, feasible


def _popcounts(mask: np.ndarray) -> np.ndarray:
    """The number of set bits of each int64 mask (masks use bits 0..61)."""
    return ((mask[:, None] >> np.arange(63)) & 1).sum(1)


@njit(cache=True)
def _line_angle(dx, dy):
    """The direction in [0, pi) of the line through P and a waypoint at (dx, dy) from it; NaN on P."""
    if dx == 0.0 and dy == 0.0:
        return np.nan
    return math.atan2(dy, dx) % math.pi


@njit(cache=True)
def _triple_beta_min(t1, t2, t3):
    """beta_min (Sec. 2.5, Fig. 2.9; Eq. 3.9) of three line directions in [0, pi): their smallest gap, mod pi."""
    if t1 > t2:
        t1, t2 = t2, t1
    if t2 > t3:
        t2, t3 = t3, t2
    if t1 > t2:
        t1, t2 = t2, t1
    return min(t2 - t1, t3 - t2, math.pi - (t3 - t1))


@njit(cache=True)
def best_triple_kernel(ref, sel, keep, wx, wy, ed):
    """Per node, the triple of kept certifying ranges minimizing Eq. (3.9), E_d / sin(beta_min / 2).

    ``ed`` (m,) is each range's ground error E_d (Eq. 3.6) at the estimate; a triple's E_d is the
    largest of its three (Eq. 3.7 at the triple's smallest distance when the altitudes agree);
    beta_min is the smallest of the three angles the lines P w_i make at P = ``ref`` (Fig. 2.9).
    Returns (columns (n, 3) into ``sel`` or -1, beta_min (n,), value (n,), inf where none).
    """
    n, s = sel.shape
    cols = np.full((n, 3), -1, np.int64)
    beta = np.full(n, np.nan)
    val = np.full(n, np.inf)
    th = np.empty(s)
    for j in range(n):
        px, py = ref[j, 0], ref[j, 1]
        for a in range(s):
            if keep[j, a]:
                th[a] = _line_angle(wx[sel[j, a]] - px, wy[sel[j, a]] - py)
        for a in range(s):
            if not keep[j, a] or th[a] != th[a]:
                continue
            for b in range(a + 1, s):
                if not keep[j, b] or th[b] != th[b]:
                    continue
                for c in range(b + 1, s):
                    if not keep[j, c] or th[c] != th[c]:
                        continue
                    bmin = _triple_beta_min(th[a], th[b], th[c])
                    if bmin <= 1e-9:
                        continue
                    e = max(ed[sel[j, a]], ed[sel[j, b]], ed[sel[j, c]])
                    v = e / math.sin(bmin / 2.0)
                    if v < val[j]:
                        val[j] = v
                        beta[j] = bmin
                        cols[j, 0], cols[j, 1], cols[j, 2] = a, b, c
    return cols, beta, val
