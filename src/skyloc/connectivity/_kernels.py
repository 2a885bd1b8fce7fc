"""Numba kernels of the directional random geometric graphs (ch. 6). Internal: use :mod:`.graphs`.

All builders share ONE link predicate, :func:`linked`, always called with the smaller node index
first, so the brute-force, naive and fast builders take bit-identical decisions on every pair they
examine; they differ only in which pairs they examine.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "MODEL_FADING",
    "MODEL_IDEAL",
    "MODEL_OMNI",
    "beam_pairs",
    "brute_pairs",
    "find_roots",
    "grid_pairs",
    "linked",
    "union_edges",
]

MODEL_OMNI = 0
MODEL_FADING = 1
MODEL_IDEAL = 2

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def linked(xu, yu, oxu, oyu, xv, yv, oxv, oyv, model, r2max, n, cos_t):
    """Eq. (6.7): ``d^2 <= alpha r_o^2 G(beta_u) G(beta_v)``, with ``r2max = alpha r_o^2 G(0)^2``.

    ``(ox, oy)`` is the unit orientation vector; ``cos(beta_u) = (v - u).o_u / d`` and
    ``cos(beta_v) = (u - v).o_v / d``. Fading: ``d^2 <= r2max (cos b_u cos b_v)^n`` with both
    cosines > 0; ideal: ``d^2 <= r2max`` and both ``|beta| <= theta``; omni: ``d^2 <= r2max``.
    Coincident nodes (``d = 0``, probability 0) are not linked.
    """
    dx = xv - xu
    dy = yv - yu
    d2 = dx * dx + dy * dy
    if d2 > r2max or d2 == 0.0:
        return False
    if model == MODEL_OMNI:
        return True
    pu = dx * oxu + dy * oyu
    pv = -(dx * oxv + dy * oyv)
    if pu <= 0.0 or pv <= 0.0:
        return False
    d = math.sqrt(d2)
    if model == MODEL_IDEAL:
        return pu >= cos_t * d and pv >= cos_t * d
    cu = pu / d
    cv = pv / d
    return d2 <= r2max * (cu * cv) ** n


@njit(cache=True)
def brute_pairs(x, y, ox, oy, model, r2max, n, cos_t, i_begin, i_end, out_i, out_j):
    """All pairs ``i < j`` with ``i`` in ``[i_begin, i_end)``; returns ``(count, next_i)``.

    Stops before a row that might not fit in the output buffer (restart from ``next_i``).
    """
    m = x.shape[0]
    cap = out_i.shape[0]
    cnt = 0
    for i in range(i_begin, i_end):
        if cap - cnt < m - i:
            return cnt, i
        xi = x[i]
        yi = y[i]
        oxi = ox[i]
        oyi = oy[i]
        for j in range(i + 1, m):
            if linked(xi, yi, oxi, oyi, x[j], y[j], ox[j], oy[j], model, r2max, n, cos_t):
                out_i[cnt] = i
                out_j[cnt] = j
                cnt += 1
    return cnt, i_end


@njit(cache=True)
def grid_pairs(xs, ys, oxs, oys, ids, start, nxc, nyc, rho2, model, r2max, n, cos_t,
               c_begin, c_end, out_i, out_j):
    """Pairs at distance ``d^2 <= rho2`` via a square grid (cell side >= rho), cells ``[c_begin, c_end)``.

    Nodes are sorted by cell ``ix * nyc + iy`` (``start`` is the CSR offset array). Each pair is
    seen once (same cell ``a < b``, or one of four forward neighbour cells). Returns
    ``(count, next_cell)``; a cell that does not fit in the buffer is left for the next call.
    """
    cap = out_i.shape[0]
    cnt = 0
    for c in range(c_begin, c_end):
        ix = c // nyc
        iy = c - ix * nyc
        cnt_c = cnt
        for a in range(start[c], start[c + 1]):
            xa = xs[a]
            ya = ys[a]
            ia = ids[a]
            for nb in range(5):
                if nb == 0:
                    jx = ix
                    jy = iy
                elif nb == 1:
                    jx = ix + 1
                    jy = iy
                elif nb == 2:
                    jx = ix - 1
                    jy = iy + 1
                elif nb == 3:
                    jx = ix
                    jy = iy + 1
                else:
                    jx = ix + 1
                    jy = iy + 1
                if jx < 0 or jx >= nxc or jy >= nyc:
                    continue
                cc = jx * nyc + jy
                b0 = start[cc]
                if nb == 0:
                    b0 = a + 1
                for b in range(b0, start[cc + 1]):
                    dx = xs[b] - xa
                    dy = ys[b] - ya
                    if dx * dx + dy * dy > rho2:
                        continue
                    ib = ids[b]
                    if ia < ib:
                        ok = linked(xa, ya, oxs[a], oys[a], xs[b], ys[b], oxs[b], oys[b],
                                    model, r2max, n, cos_t)
                        lo = ia
                        hi = ib
                    else:
                        ok = linked(xs[b], ys[b], oxs[b], oys[b], xa, ya, oxs[a], oys[a],
                                    model, r2max, n, cos_t)
                        lo = ib
                        hi = ia
                    if ok:
                        if cnt == cap:
                            return cnt_c, c
                        out_i[cnt] = lo
                        out_j[cnt] = hi
                        cnt += 1
    return cnt, c_end


@njit(cache=True, inline="always")
def _clip_y(px, py, xa, xb):
    """y-extent of the convex polygon ``(px, py)`` inside the strip ``xa <= x <= xb``."""
    ylo = np.inf
    yhi = -np.inf
    k = px.shape[0]
    for e in range(k):
        p0x = px[e]
        p0y = py[e]
        p1x = px[(e + 1) % k]
        p1y = py[(e + 1) % k]
        ddx = p1x - p0x
        if ddx == 0.0:
            if p0x >= xa and p0x <= xb:
                ylo = min(ylo, p0y, p1y)
                yhi = max(yhi, p0y, p1y)
            continue
        ta = (xa - p0x) / ddx
        tb = (xb - p0x) / ddx
        tlo = max(0.0, min(ta, tb))
        thi = min(1.0, max(ta, tb))
        if tlo <= thi:
            ddy = p1y - p0y
            y0 = p0y + tlo * ddy
            y1 = p0y + thi * ddy
            ylo = min(ylo, y0, y1)
            yhi = max(yhi, y0, y1)
    return ylo, yhi


@njit(cache=True)
def beam_pairs(xs, ys, oxs, oys, xis, ids, start, g0x, cell, nxc, nyc, nbins,
               sh_lo2, sh_hi2, sh_b, sh_half, sh_dori, apex_back, model, r2max, n, cos_t,
               u_begin, u_end, out_i, out_j):
    """Pairs found inside each node's beam, over a grid of (orientation bin, x cell, y cell).

    Nodes are sorted by key ``(k * nxc + ix) * nyc + iy`` (orientation bin ``k``), so for one
    bin and one x column the nodes of a y-range are contiguous. For node ``u`` and each distance
    shell ``s`` (pairs with ``sh_lo2[s] < d^2 <= sh_hi2[s]``) a linked ``v`` must lie in the
    sector of radius ``sh_b[s]`` and half-angle ``sh_half[s]`` around ``u``'s orientation and
    have an orientation within ``sh_dori[s]`` of the opposite direction (bounds derived in
    :mod:`.graphs`, with slack). The sector is covered by a convex pentagon; each x column of
    the grid is clipped to it. Each pair is emitted once, by its smaller original index.
    Returns ``(count, next_u)``.
    """
    cap = out_i.shape[0]
    cnt = 0
    px = np.empty(5)
    py = np.empty(5)
    nsh = sh_b.shape[0]
    wbin = TWO_PI / nbins
    for u in range(u_begin, u_end):
        cnt_u = cnt
        xu = xs[u]
        yu = ys[u]
        oxu = oxs[u]
        oyu = oys[u]
        iu = ids[u]
        xiu = xis[u]
        for s in range(nsh):
            half = sh_half[s]
            b = sh_b[s]
            lo2 = sh_lo2[s]
            hi2 = sh_hi2[s]
            ax = xu - apex_back * oxu
            ay = yu - apex_back * oyu
            bb = b + 2.0 * apex_back
            bt = bb / math.cos(0.5 * half)
            px[0] = ax
            py[0] = ay
            px[1] = ax + bb * math.cos(xiu - half)
            py[1] = ay + bb * math.sin(xiu - half)
            px[2] = ax + bt * math.cos(xiu - 0.5 * half)
            py[2] = ay + bt * math.sin(xiu - 0.5 * half)
            px[3] = ax + bt * math.cos(xiu + 0.5 * half)
            py[3] = ay + bt * math.sin(xiu + 0.5 * half)
            px[4] = ax + bb * math.cos(xiu + half)
            py[4] = ay + bb * math.sin(xiu + half)
            pxmin = px.min()
            pxmax = px.max()
            # orientation bins within sh_dori of xi_u + pi
            cen = xiu + math.pi
            k0 = int(math.floor((cen - sh_dori[s]) / wbin))
            k1 = int(math.floor((cen + sh_dori[s]) / wbin))
            if k1 - k0 + 1 >= nbins:
                k0 = 0
                k1 = nbins - 1
            ix0 = int(math.floor((pxmin - g0x) / cell))
            ix1 = int(math.floor((pxmax - g0x) / cell))
            ix0 = max(ix0, 0)
            ix1 = min(ix1, nxc - 1)
            for ix in range(ix0, ix1 + 1):
                xa = g0x + ix * cell
                ylo, yhi = _clip_y(px, py, xa, xa + cell)
                if ylo > yhi:
                    continue
                iy0 = int(math.floor((ylo - g0x) / cell))
                iy1 = int(math.floor((yhi - g0x) / cell))
                iy0 = max(iy0, 0)
                iy1 = min(iy1, nyc - 1)
                if iy0 > iy1:
                    continue
                for kk in range(k0, k1 + 1):
                    k = kk % nbins
                    base = (k * nxc + ix) * nyc
                    for v in range(start[base + iy0], start[base + iy1 + 1]):
                        iv = ids[v]
                        if iv <= iu:
                            continue
                        dx = xs[v] - xu
                        dy = ys[v] - yu
                        d2 = dx * dx + dy * dy
                        if d2 <= lo2 or d2 > hi2:
                            continue
                        if linked(xu, yu, oxu, oyu, xs[v], ys[v], oxs[v], oys[v],
                                  model, r2max, n, cos_t):
                            if cnt == cap:
                                return cnt_u, u
                            out_i[cnt] = iu
                            out_j[cnt] = iv
                            cnt += 1
    return cnt, u_end


@njit(cache=True, inline="always")
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def union_edges(parent, size, ei, ej):
    """Union–find (path halving, union by size) over the edges ``(ei[k], ej[k])``; in place."""
    for k in range(ei.shape[0]):
        a = _find(parent, ei[k])
        b = _find(parent, ej[k])
        if a == b:
            continue
        if size[a] < size[b]:
            a, b = b, a
        parent[b] = a
        size[a] += size[b]


@njit(cache=True)
def find_roots(parent):
    """Root of every node (compresses ``parent`` fully)."""
    m = parent.shape[0]
    roots = np.empty(m, dtype=parent.dtype)
    for a in range(m):
        roots[a] = _find(parent, a)
    return roots
