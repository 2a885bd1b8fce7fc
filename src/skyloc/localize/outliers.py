"""Non-line-of-sight outliers: which ranges to certify with, and which are provably too long.

A UWB range in non-line-of-sight is *lengthened* (the direct path is blocked, a reflection is
longer), by 1-20 m in the field, far beyond the error model of Sec. 3.2. Two tools:

* :func:`select_certifying` picks, per node, at most ``per_bin`` ranges in each of twelve
  direction bins of 30 deg (the direction from the estimate to the waypoint: rays, not lines, so
  that waypoints on both sides are taken where they exist and a set from one straight scan, with
  its mirror alias of Fig. 3.8a, is avoided) with the narrowest annuli and the smallest residual
  excess: a small, well spread set S whose consensus and certified region are
  computed exactly (:mod:`.certify`). Any choice is sound (the region of S contains the node); a
  good one is tight.
* :func:`provably_long` flags ranges outside S that cannot be line of sight: if
  |P - P^| <= B (the certified bound) then every direct range satisfies
  L_i <= |P - w_i| <= |P^ - w_i| + B, so |P^ - w_i| + B < L_i proves range i lengthened. The
  test never rejects a direct range; it is the "residual larger than the certified bound allows"
  rule. Symmetrically |P^ - w_i| - B > U_i proves the *model* wrong (a range too short), which no
  NLOS explains: the node is then inconsistent.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["N_BINS", "provably_long", "select_certifying", "select_certifying_reference", "select_certifying_rows"]

#: Direction bins of 30 deg over the full turn.
N_BINS = 12


def _keys(node_of, wx, wy, low, up, ground, ref):
    dx = ref[:, 0][node_of] - wx  # = ref[node_of, 0] - wx; one-axis gathers are faster
    dy = ref[:, 1][node_of] - wy
    dist = np.hypot(dx, dy)
    ang = np.mod(np.arctan2(dy, dx), 2 * math.pi)
    b = np.minimum((ang / (2 * math.pi / N_BINS)).astype(np.int64), N_BINS - 1)
    width = up - low
    key = width + 2.0 * np.maximum(np.abs(ground - dist) - width / 2.0, 0.0)
    return b, np.where(np.isfinite(key), key, np.inf)


def select_certifying(node_of: ArrayLike, wx: ArrayLike, wy: ArrayLike, low: ArrayLike, up: ArrayLike,
                      ground: ArrayLike, ref: np.ndarray, per_bin: int = 1, off_line: int = 4) -> np.ndarray:
    """The certifying sets (see :func:`select_certifying_reference`), one numba loop per node.

    ``node_of`` must be sorted (the rows of each node contiguous); same result as the reference.
    """
    node_of = np.asarray(node_of, np.int64)
    n = len(ref)
    offsets = np.searchsorted(node_of, np.arange(n + 1)).astype(np.int64)
    wx, wy = np.ascontiguousarray(wx, float), np.ascontiguousarray(wy, float)
    b, key = _keys_kernel(offsets, wx, wy, np.ascontiguousarray(low, float), np.ascontiguousarray(up, float),
                          np.ascontiguousarray(ground, float), np.ascontiguousarray(ref, float))
    return _select_kernel(offsets, b, key, wx, wy, per_bin, off_line)


def select_certifying_rows(offsets: np.ndarray, nodes: ArrayLike, is_out: np.ndarray, wx: np.ndarray,
                           wy: np.ndarray, low: np.ndarray, up: np.ndarray, ground: np.ndarray, ref: np.ndarray,
                           per_bin: int = 1, off_line: int = 4) -> np.ndarray:
    """:func:`select_certifying` of the live rows of some nodes of a CSR batch, as global row indices.

    Parameters
    ----------
    offsets : (N + 1,) int, the rows of node j are ``offsets[j]:offsets[j + 1]`` of the row arrays.
    nodes : (n,) int, the nodes to select for.
    is_out : (m,) bool, rows left out (outliers already proved): never selected.
    wx, wy, low, up, ground : (m,) the row arrays of the whole batch (see :func:`select_certifying`).
    ref : (n, 2) the current estimate of each of ``nodes``.
    per_bin, off_line : as in :func:`select_certifying`.

    Returns
    -------
    (n, N_BINS * per_bin + off_line) int64, rows of ``wx`` padded with -1: the same sets as
    ``select_certifying`` on the gathered live rows ``rl`` (ascending) mapped back through ``rl``,
    in one loop per node over its rows in place (no gathered copies of the batch).
    """
    return _select_rows_kernel(np.asarray(offsets, np.int64), np.asarray(nodes, np.int64), is_out, wx, wy, low, up,
                               ground, np.ascontiguousarray(ref, float), per_bin, off_line)


@njit(cache=True)
def _key_bin(rx, ry, x, y, lo, u, g):
    """Direction bin and rank key of one range (:func:`_keys`): the row body of :func:`_keys_kernel`."""
    dx = rx - x
    dy = ry - y
    return _bin_of(dx, dy), _key_of(math.hypot(dx, dy), lo, u, g)


@njit(cache=True)
def _bin_of(dx, dy):
    """The 30-deg bin of the direction (dx, dy): ``floor(mod(atan2(dy, dx), 2 pi) / (2 pi / 12))``, at most 11.

    ``math.atan2`` may differ from numpy's (vectorized) ``arctan2`` in the last bit, which can move a
    range across a bin boundary only when its direction is within 1e-16 rad of one (any choice of
    bin is sound; the tests compare both).
    """
    ang = math.atan2(dy, dx)
    if ang < 0.0:
        ang += 2 * math.pi  # np.mod(ang, 2 pi) for ang in [-pi, pi]
    elif ang == 0.0:
        ang = 0.0  # np.mod gives +0.0 for -0.0
    q = int(ang / (2 * math.pi / N_BINS))
    return q if q < N_BINS - 1 else N_BINS - 1


@njit(cache=True)
def _key_of(dist, lo, u, g):
    """The rank key width + 2 max(|g - dist| - width/2, 0) (inf where not finite)."""
    width = u - lo
    excess = abs(g - dist) - width / 2.0
    if excess < 0.0:
        excess = 0.0
    v = width + 2.0 * excess
    return v if math.isfinite(v) else np.inf


#: Relative margin of the fast paths' decisions (:func:`_key_bin_fast`): ~1e6 times their rounding errors.
_MARGIN = 1e-9
_SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def _key_bin_fast(rx, ry, x, y, lo, u, g):
    """:func:`_key_bin` without ``atan2`` and ``hypot``, and whether each is sure to be bit for bit the same.

    Returns (bin, key, bin_sure, key_sure); where not sure (a direction near a bin boundary, a
    clamp in doubt, an infinite or NaN input: rare) the caller takes :func:`_bin_of` or
    :func:`_key_of` with ``hypot``. Branch-free (no mispredictions on the bins, no ``atan2`` call
    the compiler might compute speculatively).

    The bin: with phi = atan(|dy| / |dx|) the angle to the x axis, the signs of dx, dy (the
    quadrant) and of sqrt(3) |dy| - |dx| (phi > 30 deg) and |dy| - sqrt(3) |dx| (phi > 60 deg)
    give the 30-deg bin. It is sure when each of the four exceeds 1e-9 (|dx| + |dy|): the
    direction is then > 4e-10 rad from every bin boundary, while ``atan2``, the turn and the
    division of :func:`_bin_of` err by < 1e-14 rad, so they give the same bin.
    The key: ``sqrt(dx^2 + dy^2)`` errs from ``hypot`` by a few ulps; where |g - dist| < width/2
    with a margin of 1e-9 (|g| + dist + width) the excess is negative with either distance,
    clamped to 0, and the key is the width whatever the distance.
    """
    dx = rx - x
    dy = ry - y
    ax, ay = abs(dx), abs(dy)
    tol = _MARGIN * (ax + ay)
    scaled = (ax + ay > 1e-150) & (ax + ay < 1e150)  # no squares underflow or overflow (false for NaN)
    c30 = _SQRT3 * ay - ax
    c60 = ay - _SQRT3 * ax
    sub = np.int64(c30 > 0.0) + np.int64(c60 > 0.0)
    mirror = np.int64((dx < 0.0) != (dy < 0.0))  # quadrants 2, 4: the angle is 180 or 360 deg - phi
    q = 6 * np.int64(dy < 0.0) + sub + mirror * (5 - 2 * sub)
    width = u - lo
    dist = math.sqrt(dx * dx + dy * dy)
    excess = 0.0
    v = width + 2.0 * excess  # the same operations as _key_of's (width + 0.0 is not width for -0.0)
    bin_sure = scaled & (ax > tol) & (ay > tol) & (abs(c30) > tol) & (abs(c60) > tol)  # false for inf, NaN
    key_sure = scaled & (abs(g - dist) < width / 2.0 - _MARGIN * (abs(g) + dist + width))
    return q, (v if math.isfinite(v) else np.inf), bin_sure, key_sure


@njit(cache=True)
def _keys_kernel(offsets, wx, wy, low, up, ground, ref):
    """:func:`_keys` in one loop over the rows (no temporaries); the same operations in the same order."""
    m = wx.shape[0]
    b = np.empty(m, np.int64)
    key = np.empty(m)
    for j in range(offsets.shape[0] - 1):
        rx, ry = ref[j, 0], ref[j, 1]
        for i in range(offsets[j], offsets[j + 1]):
            b[i], key[i] = _key_bin(rx, ry, wx[i], wy[i], low[i], up[i], ground[i])
    return b, key


@njit(cache=True)
def _select_kernel(offsets, b, key, wx, wy, per_bin, off_line):
    n = len(offsets) - 1
    nb = N_BINS * per_bin
    out = np.full((n, nb + off_line), -1, np.int64)
    most = 0
    for j in range(n):
        most = max(most, offsets[j + 1] - offsets[j])
    taken = np.zeros(most, np.bool_)
    slot_key = np.empty(nb)
    for j in range(n):
        _select_node(out[j], offsets[j], offsets[j + 1], b, key, wx, wy, per_bin, off_line, taken, slot_key)
    return out


@njit(cache=True)
def _select_rows_kernel(offsets, nodes, is_out, wx, wy, low, up, ground, ref, per_bin, off_line):
    """:func:`select_certifying_rows`: per node, its rows' keys into scratch, its live rows, :func:`_select_node`.

    The keys loop has no branch and no data-dependent store (it vectorizes); the rows where
    :func:`_key_bin_fast` is not sure are redone exactly after it, then the dead rows (if any)
    are squeezed out, keeping the live ones in ascending order.
    """
    n = nodes.shape[0]
    nb = N_BINS * per_bin
    out = np.full((n, nb + off_line), -1, np.int64)
    most = 0
    for t in range(n):
        most = max(most, offsets[nodes[t] + 1] - offsets[nodes[t]])
    b = np.empty(most, np.int64)
    key = np.empty(most)
    bin_sure = np.empty(most, np.bool_)
    key_sure = np.empty(most, np.bool_)
    rows = np.empty(most, np.int64)  # the node's live rows (ascending) and their waypoints, with dead rows
    x = np.empty(most)
    y = np.empty(most)
    taken = np.zeros(most, np.bool_)
    slot_key = np.empty(nb)
    for t in range(n):
        j = nodes[t]
        rx, ry = ref[t, 0], ref[t, 1]
        lo, hi = offsets[j], offsets[j + 1]
        for i in range(lo, hi):
            b[i - lo], key[i - lo], bin_sure[i - lo], key_sure[i - lo] = _key_bin_fast(
                rx, ry, wx[i], wy[i], low[i], up[i], ground[i])
        dead = 0
        for u in range(hi - lo):
            i = lo + u
            dead += int(is_out[i])
            if not bin_sure[u]:  # the exact bin or key (whichever is in doubt), as _key_bin computes it
                b[u] = _bin_of(rx - wx[i], ry - wy[i])
            if not key_sure[u]:
                key[u] = _key_of(math.hypot(rx - wx[i], ry - wy[i]), low[i], up[i], ground[i])
        o = out[t]
        if dead == 0:
            _select_node(o, 0, hi - lo, b, key, wx[lo:hi], wy[lo:hi], per_bin, off_line, taken, slot_key)
            for q in range(nb + off_line):
                if o[q] >= 0:
                    o[q] += lo
            continue
        c = 0
        for u in range(hi - lo):  # in place (c <= u); a dead row is overwritten by the next live one
            i = lo + u
            rows[c], b[c], key[c], x[c], y[c] = i, b[u], key[u], wx[i], wy[i]
            c += int(not is_out[i])
        _select_node(o, 0, c, b, key, x, y, per_bin, off_line, taken, slot_key)
        for q in range(nb + off_line):
            if o[q] >= 0:
                o[q] = rows[o[q]]
    return out


@njit(cache=True)
def _select_node(out, lo, hi, b, key, wx, wy, per_bin, off_line, taken, slot_key):
    """Columns of one node (``out``, all -1 on entry) from its rows lo..hi of ``b``, ``key``, ``wx``, ``wy``."""
    nb = N_BINS * per_bin
    slot_key[:] = np.inf
    if per_bin == 1:  # one slot per bin (the default): the insertion below, cut down (the same picks)
        for i in range(lo, hi):
            q = b[i]
            if key[i] < slot_key[q] or out[q] < 0:
                out[q] = i
                slot_key[q] = key[i]
    else:
        for i in range(lo, hi):
            base = b[i] * per_bin
            # insert into the bin's sorted slots (stable: after equal keys)
            pos = -1
            for q in range(per_bin):
                if out[base + q] < 0 or key[i] < slot_key[base + q]:
                    pos = q
                    break
            if pos < 0:
                continue
            for q in range(per_bin - 1, pos, -1):
                out[base + q] = out[base + q - 1]
                slot_key[base + q] = slot_key[base + q - 1]
            out[base + pos] = i
            slot_key[base + pos] = key[i]
    c = 0
    mx = 0.0
    my = 0.0
    for q in range(nb):
        if out[q] >= 0:
            mx += wx[out[q]]
            my += wy[out[q]]
            c += 1
    if off_line > 0 and c > 0:
        _off_line(out, nb, off_line, lo, hi, key, wx, wy, mx / c, my / c, taken)
    # compact: valid entries first, in column order (column = bit index of the region)
    c = 0
    for q in range(nb + off_line):
        v = out[q]
        if v >= 0:
            out[q] = -1
            out[c] = v
            c += 1


@njit(cache=True)
def _off_line(out, nb, off_line, lo, hi, key, wx, wy, mx, my, taken):
    """Columns nb.. of one node's ``out``: the ranges farthest from the principal line of those chosen by bin.

    ``taken`` (all False on entry and on return) is a scratch array of at least hi - lo entries
    marking the rows chosen by bin. One scan keeps the off_line best scores in order (ties: the
    first row), the picks of off_line scans for the largest score not yet taken, in the same order.
    """
    sxy = 0.0
    sxx = 0.0
    syy = 0.0
    for q in range(nb):
        if out[q] >= 0:
            dx = wx[out[q]] - mx
            dy = wy[out[q]] - my
            sxy += dx * dy
            sxx += dx * dx
            syy += dy * dy
            taken[out[q] - lo] = True
    theta = 0.5 * math.atan2(2 * sxy, sxx - syy)
    ux, uy = math.cos(theta), math.sin(theta)
    top_s = np.empty(off_line)
    top_i = np.empty(off_line, np.int64)
    n_top = 0
    for i in range(lo, hi):
        if key[i] == np.inf or taken[i - lo]:
            continue
        off = abs((wx[i] - mx) * uy - (wy[i] - my) * ux)
        sc = np.round(off) - 1e-6 * min(key[i], 1e5)
        if n_top < off_line:
            if not sc > -np.inf:  # NaN: never the largest
                continue
            p = n_top
            n_top += 1
        elif sc > top_s[off_line - 1]:
            p = off_line - 1
        else:
            continue
        while p > 0 and sc > top_s[p - 1]:  # strictly larger only: an equal score keeps the first row first
            top_s[p] = top_s[p - 1]
            top_i[p] = top_i[p - 1]
            p -= 1
        top_s[p] = sc
        top_i[p] = i
    for t in range(n_top):
        out[nb + t] = top_i[t]
    for q in range(nb):
        if out[q] >= 0:
            taken[out[q] - lo] = False


def select_certifying_reference(node_of: ArrayLike, wx: ArrayLike, wy: ArrayLike, low: ArrayLike, up: ArrayLike,
                                ground: ArrayLike, ref: np.ndarray, per_bin: int = 1, off_line: int = 4) -> np.ndarray:
    """Indices of the certifying set S of every node, ``(n, N_BINS * per_bin)`` padded with -1.

    Parameters
    ----------
    node_of : (m,) int, local node index 0..n-1 of each range (any order).
    wx, wy, low, up, ground : (m,) ground waypoint, annulus bounds, ground distance.
    ref : (n, 2) current estimate of each node.
    per_bin : ranges kept per direction bin.
    off_line : ranges added whose waypoints lie farthest from the principal line of the ones
        chosen by bin. Waypoints of one straight scan leave the mirror image of the node across the
        scan consistent (Fig. 3.8a) unless several ranges come from elsewhere; the bins alone may
        take a single one (every direction is seen from one long scan).

    Within a bin the ranges are ranked by width + 2 max(0, |residual| - width/2): narrow annuli
    first, and ranges far from the estimate (likely outliers) last. Returns
    ``(n, N_BINS * per_bin + off_line)`` indices.
    """
    node_of = np.asarray(node_of, np.int64)
    n = len(ref)
    b, key = _keys(node_of, wx, wy, low, up, ground, ref)
    order = np.lexsort((key, b, node_of))
    g = node_of[order] * N_BINS + b[order]
    start = np.r_[True, g[1:] != g[:-1]]
    first = np.maximum.accumulate(np.where(start, np.arange(len(g)), 0))
    rank = np.arange(len(g)) - first
    keep = order[rank < per_bin]
    kn = node_of[keep]
    kb = b[keep]
    krank = rank[rank < per_bin]
    nb = N_BINS * per_bin
    out = np.full((n, nb + off_line), -1, np.int64)
    out[kn, kb * per_bin + krank] = keep
    if off_line:
        _add_off_line(out, nb, off_line, node_of, wx, wy, key)
    # compact each row (valid entries first) so that column j is a stable bit index
    valid = out >= 0
    cols = np.argsort(~valid, axis=1, kind="stable")
    return np.take_along_axis(out, cols, 1)


def _add_off_line(out, nb, off_line, node_of, wx, wy, key) -> None:
    """Fill columns nb.. of ``out`` with the ranges farthest from each node's principal waypoint line."""
    chosen = out[:, :nb]
    valid = chosen >= 0
    c = np.where(valid, chosen, 0)
    cnt = np.maximum(valid.sum(1), 1)
    mx = np.where(valid, wx[c], 0.0).sum(1) / cnt
    my = np.where(valid, wy[c], 0.0).sum(1) / cnt
    dx = np.where(valid, wx[c] - mx[:, None], 0.0)
    dy = np.where(valid, wy[c] - my[:, None], 0.0)
    theta = 0.5 * np.arctan2(2 * (dx * dy).sum(1), (dx * dx).sum(1) - (dy * dy).sum(1))
    ux, uy = np.cos(theta), np.sin(theta)
    off = np.abs((wx - mx[node_of]) * uy[node_of] - (wy - my[node_of]) * ux[node_of])
    taken = np.zeros(len(wx), bool)
    taken[chosen[valid]] = True
    # far from the line first; among equally far (one other scan), the narrowest annulus
    score = np.where(taken | ~np.isfinite(key), -np.inf, np.round(off, 0) - 1e-6 * np.minimum(key, 1e5))
    order = np.lexsort((-score, node_of))
    start = np.r_[True, node_of[order][1:] != node_of[order][:-1]]
    first = np.maximum.accumulate(np.where(start, np.arange(len(order)), 0))
    rank = np.arange(len(order)) - first
    pick = order[(rank < off_line) & np.isfinite(score[order])]
    rr = rank[(rank < off_line) & np.isfinite(score[order])]
    out[node_of[pick], nb + rr] = pick


def provably_long(dist: np.ndarray, low: np.ndarray, up: np.ndarray, bound: float | np.ndarray, tol: float = 1e-6
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(too_long, too_short) masks of ranges given their distance to the estimate and the bound B.

    too_long: |P^ - w_i| + B < L_i (NLOS for sure); too_short: |P^ - w_i| - B > U_i (the error
    model is violated). ``bound`` broadcasts against ``dist``.
    """
    slack = tol * (1.0 + np.asarray(up))
    return dist + bound < low - slack, dist - bound > up + slack
