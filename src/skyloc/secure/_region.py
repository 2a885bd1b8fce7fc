"""Compiled kernels for the feasible region F = intersection of ground discs D(w_i, R_i) (ch. 5).

One node at a time inside a numba loop (hand-written because the candidate sets are tiny and
ragged: numpy over padded arrays spent most of its time on padding). Used by
:mod:`skyloc.secure.multilateration`; :func:`skyloc.secure.multilateration.certified_bound_reference`
is the plain-Python oracle the tests compare them with.

Farthest point of F from c (exact): F is compact and convex, its boundary is made of circular
arcs; along an arc the distance to c has its only interior maximum at the circle's point farthest
from c, so max_{q in F} |q - c| is reached at a vertex of F (a pairwise circle intersection lying in
every disc) or at a circle's farthest point lying in every disc.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["bound_at", "region"]

#: Relative tolerance of "inside a disc": a candidate slightly outside still counts (it can only
#: raise the bound, never hide a point of F).
TOL = 1e-9
#: At most this many points get the exact smallest-enclosing-circle enumeration (pairs, triples).
MEC_MAX = 16
#: Farthest points of F added to the enclosed set before falling back to plain polishing.
INSERTIONS = 8


@njit(cache=True, inline="always")
def _inside(x, y, w, R, m, k):
    for q in range(k):
        if m[q]:
            lim = R[q] * (1.0 + TOL) + TOL
            dx = x - w[q, 0]
            dy = y - w[q, 1]
            if dx * dx + dy * dy > lim * lim:
                return False
    return True


@njit(cache=True)
def _vertices(w, R, m, k, out):
    """Feasible pairwise circle intersections of one node into ``out`` (V, 2); returns their count."""
    cnt = 0
    for i in range(k):
        if not m[i]:
            continue
        for j in range(i + 1, k):
            if not m[j]:
                continue
            dx = w[j, 0] - w[i, 0]
            dy = w[j, 1] - w[i, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d <= 1e-12 or d > (R[i] + R[j]) * (1 + TOL) + TOL or d < abs(R[i] - R[j]) * (1 - TOL) - TOL:
                continue
            a = (R[i] * R[i] - R[j] * R[j] + d * d) / (2 * d)
            hh = math.sqrt(max(R[i] * R[i] - a * a, 0.0))
            ux = dx / d
            uy = dy / d
            bx = w[i, 0] + a * ux
            by = w[i, 1] + a * uy
            for sg in (1.0, -1.0):
                x = bx - sg * hh * uy
                y = by + sg * hh * ux
                if _inside(x, y, w, R, m, k):
                    out[cnt, 0] = x
                    out[cnt, 1] = y
                    cnt += 1
    return cnt


@njit(cache=True)
def _farthest(cx, cy, w, R, m, k, verts, nv):
    """Exact max_{q in F} |q - c| for one node and the maximizer; -1 when no candidate is feasible."""
    best = -1.0
    qx = cx
    qy = cy
    for v in range(nv):
        d = math.hypot(verts[v, 0] - cx, verts[v, 1] - cy)
        if d > best:
            best = d
            qx = verts[v, 0]
            qy = verts[v, 1]
    for i in range(k):
        if not m[i]:
            continue
        vx = w[i, 0] - cx
        vy = w[i, 1] - cy
        nn = math.hypot(vx, vy)
        if nn > 1e-12:
            ux = vx / nn
            uy = vy / nn
        else:
            ux = 1.0
            uy = 0.0
        x = w[i, 0] + R[i] * ux
        y = w[i, 1] + R[i] * uy
        if _inside(x, y, w, R, m, k):
            d = math.hypot(x - cx, y - cy)
            if d > best:
                best = d
                qx = x
                qy = y
    return best, qx, qy


@njit(cache=True, inline="always")
def _encloses(px, py, nv, cx, cy, r):
    # loose on purpose: the tolerance only steers the choice of the centre, never the bound
    for v in range(nv):
        if math.hypot(px[v] - cx, py[v] - cy) > r * (1 + 1e-7) + 1e-9:
            return False
    return True


@njit(cache=True)
def _vertex_mec(verts, nv):
    """Centre of the smallest circle enclosing verts[:nv] (a few points): the smallest enclosing
    one among the diametral circles of pairs and the circumcircles of triples (a point if nv = 1).

    Computed relative to the first point: field coordinates are ~1e3 m while the region is ~1 m, and
    circumcentres from absolute coordinates lose the 1e-10 m the enclosure test needs.
    """
    ox, oy = verts[0, 0], verts[0, 1]
    if nv == 1:
        return ox, oy
    px = verts[:nv, 0] - ox
    py = verts[:nv, 1] - oy
    bx, by, br = 0.0, 0.0, math.inf
    for i in range(nv):
        for j in range(i + 1, nv):
            cx = 0.5 * (px[i] + px[j])
            cy = 0.5 * (py[i] + py[j])
            r = 0.5 * math.hypot(px[i] - px[j], py[i] - py[j])
            if r < br and _encloses(px, py, nv, cx, cy, r):
                bx, by, br = cx, cy, r
            for q in range(j + 1, nv):
                ax, ay = px[i], py[i]
                qx, qy = px[j], py[j]
                sx, sy = px[q], py[q]
                dd = 2 * (ax * (qy - sy) + qx * (sy - ay) + sx * (ay - qy))
                if abs(dd) <= 1e-18:
                    continue
                a2 = ax * ax + ay * ay
                q2 = qx * qx + qy * qy
                s2 = sx * sx + sy * sy
                cx = (a2 * (qy - sy) + q2 * (sy - ay) + s2 * (ay - qy)) / dd
                cy = (a2 * (sx - qx) + q2 * (ax - sx) + s2 * (qx - ax)) / dd
                r = math.hypot(ax - cx, ay - cy)
                if r < br and _encloses(px, py, nv, cx, cy, r):
                    bx, by, br = cx, cy, r
    if not math.isfinite(br):
        return ox, oy
    return ox + bx, oy + by


@njit(cache=True)
def region(w, R, m, polish, stop_above):
    """Centre of F minimizing the certified bound, and the exact bound there, for every node.

    Parameters
    ----------
    w : (n, k, 2); R : (n, k); m : (n, k) bool.
    polish : Badoiu-Clarkson steps toward the exact farthest point after the start (the best
        centre seen is kept).
    stop_above : skip the search (start at the centre of the vertices' bounding box) where half the
        largest side of that box already exceeds it: the smallest enclosing circle is then larger,
        so the node is rejected at any centre; the bound returned is exact at the centre returned.

    Returns
    -------
    centre : (n, 2), NaN where F is empty; bound : (n,), inf where F is empty.
    """
    n, k = R.shape
    centre = np.full((n, 2), np.nan)
    bound = np.full(n, np.inf)
    verts = np.empty((max(k * (k - 1), 1), 2))
    pts = np.empty((MEC_MAX, 2))
    for t in range(n):
        wt, Rt, mt = w[t], R[t], m[t]
        nv = _vertices(wt, Rt, mt, k, verts)
        # F is one whole disc when a disc lies inside all the others: its centre is exact
        whole = -1
        for i in range(k):
            if not mt[i]:
                continue
            ins = True
            for q in range(k):
                if mt[q] and math.hypot(wt[i, 0] - wt[q, 0], wt[i, 1] - wt[q, 1]) + Rt[i] > Rt[q] * (1 + TOL) + TOL:
                    ins = False
                    break
            if ins and (whole < 0 or Rt[i] < Rt[whole]):
                whole = i
        if whole >= 0:
            centre[t, 0] = wt[whole, 0]
            centre[t, 1] = wt[whole, 1]
            bound[t] = Rt[whole]
            continue
        if nv == 0:
            continue                       # empty region
        lox, hix, loy, hiy = verts[0, 0], verts[0, 0], verts[0, 1], verts[0, 1]
        for v in range(1, nv):
            lox = min(lox, verts[v, 0])
            hix = max(hix, verts[v, 0])
            loy = min(loy, verts[v, 1])
            hiy = max(hiy, verts[v, 1])
        hopeless = 0.5 * max(hix - lox, hiy - loy) > stop_above
        if nv + INSERTIONS <= MEC_MAX and not hopeless:
            # smallest circle enclosing the vertices, then insert F's farthest point from its centre
            # until it is enclosed: the circle then encloses F (a cutting-plane search of F's MEC)
            pts[:nv] = verts[:nv]
            npts = nv
            cx, cy = _vertex_mec(pts, npts)
            b, qx, qy = _farthest(cx, cy, wt, Rt, mt, k, verts, nv)
            for _ in range(INSERTIONS):
                r_enc = 0.0
                for v in range(npts):
                    r_enc = max(r_enc, math.hypot(pts[v, 0] - cx, pts[v, 1] - cy))
                if b <= r_enc * (1 + 1e-9) + 1e-12:
                    break
                pts[npts, 0] = qx
                pts[npts, 1] = qy
                npts += 1
                cx, cy = _vertex_mec(pts, npts)
                b, qx, qy = _farthest(cx, cy, wt, Rt, mt, k, verts, nv)
        else:
            cx, cy = 0.5 * (lox + hix), 0.5 * (loy + hiy)
        b, qx, qy = _farthest(cx, cy, wt, Rt, mt, k, verts, nv)
        bx, by, bb = cx, cy, b
        if not hopeless:
            for it in range(polish):
                cx += (qx - cx) / (it + 8.0)
                cy += (qy - cy) / (it + 8.0)
                b, qx, qy = _farthest(cx, cy, wt, Rt, mt, k, verts, nv)
                if b < bb:
                    bx, by, bb = cx, cy, b
        centre[t, 0] = bx
        centre[t, 1] = by
        bound[t] = bb if bb >= 0 else math.inf
    return centre, bound


@njit(cache=True)
def bound_at(c, w, R, m):
    """Exact max_{q in F} |q - c| for every node (inf where F is empty)."""
    n, k = R.shape
    out = np.full(n, np.inf)
    verts = np.empty((max(k * (k - 1), 1), 2))
    for t in range(n):
        if not (math.isfinite(c[t, 0]) and math.isfinite(c[t, 1])):
            continue
        nv = _vertices(w[t], R[t], m[t], k, verts)
        b, _, _ = _farthest(c[t, 0], c[t, 1], w[t], R[t], m[t], k, verts, nv)
        if b >= 0:
            out[t] = b
    return out


@njit(cache=True)
def in_triangle(p, w, m, tol):
    """Whether p lies in a non-degenerate triangle of three masked waypoints, for every node.

    By Caratheodory's theorem in the plane a point of the convex hull of a set lies in a triangle of
    three of its points; so p is in such a triangle iff the points are not all collinear and the
    directions from p to them leave no angular gap above pi (p in the hull; on its boundary the gap
    is exactly pi). A point equal to a waypoint is a vertex: inside iff two other waypoints are not
    collinear with it. O(k log k) per node instead of the k^3 triangles.
    """
    n, k = m.shape
    out = np.zeros(n, np.bool_)
    ang = np.empty(k)
    for t in range(n):
        px, py = p[t, 0], p[t, 1]
        if not (math.isfinite(px) and math.isfinite(py)):
            continue
        # not all collinear: some triple of masked waypoints spans an area
        first = -1
        second = -1
        spread = False
        for i in range(k):
            if not m[t, i]:
                continue
            if first < 0:
                first = i
            elif second < 0:
                if math.hypot(w[t, i, 0] - w[t, first, 0], w[t, i, 1] - w[t, first, 1]) > 1e-12:
                    second = i
            else:
                ax, ay = w[t, second, 0] - w[t, first, 0], w[t, second, 1] - w[t, first, 1]
                bx, by = w[t, i, 0] - w[t, first, 0], w[t, i, 1] - w[t, first, 1]
                if abs(ax * by - ay * bx) > 1e-9:
                    spread = True
                    break
        if not spread:
            continue
        cnt = 0
        at_vertex = False
        for i in range(k):
            if m[t, i]:
                dx, dy = w[t, i, 0] - px, w[t, i, 1] - py
                if math.hypot(dx, dy) <= 1e-12:
                    at_vertex = True
                    continue
                ang[cnt] = math.atan2(dy, dx)
                cnt += 1
        if cnt < 2:
            continue
        a = np.sort(ang[:cnt])
        gap = 2 * math.pi - (a[cnt - 1] - a[0])
        for i in range(1, cnt):
            gap = max(gap, a[i] - a[i - 1])
        if at_vertex:
            # a vertex: inside iff some other waypoint is off the line through p and the first one
            for i in range(1, cnt):
                d = a[i] - a[0]
                if d > tol and abs(d - math.pi) > tol:
                    out[t] = True
                    break
        else:
            out[t] = gap <= math.pi + tol
    return out
