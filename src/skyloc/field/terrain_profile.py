"""The altitude profile of a terrain mission with the fewest vertices, and its clearance (issue 26).

A terrain plan's route (:class:`~skyloc.planning.relief.TerrainPlan`) has one vertex every few
metres (the DEM's pixel), which makes a mission of thousands of items: more than a flight controller
stores (``field.mavlink.ITEM_LIMITS``). Autopilots fly straight legs between items with the altitude
linear along them, so a vertex where the route goes straight on can be dropped whenever the leg
that replaces it still keeps

* the **clearance**: drone >= DEM + clearance everywhere along the straight 3-D leg, with the DEM
  sampled at ``step`` (default a quarter of its pixel, at most 1 m) and a margin for the ground
  between samples (a quarter of the local second difference of the samples, plus :data:`MARGIN_M`);
* the **design's band** at every ranging waypoint w on the leg: ``band_lo[w] <= z <= band_hi[w]``,
  the altitudes at which the relative height to every node in the waypoint's reach stays within the
  design's h (``planning/relief.py``: h_design >= z - g_min - a_lo and >= g_max + a_hi - z), i.e.
  what the plan's independent check accepts;
* a **floor** (optional): never below the given profile (constant-AMSL flights stay level).

:func:`simplify_profile` is a greedy upper-envelope walk (a "feasible slope window", as in
piecewise-linear time-series compression): from a kept vertex at altitude z_a it extends the leg
one vertex at a time while some slope satisfies every constraint met so far (each one is a lower or
upper bound on the slope), stops at the last vertex for which the window was non-empty (or at a
vertex that must stay: a corner of the horizontal path, a hover stop, the ends) and puts that
vertex at the *lowest* feasible altitude: the leg then rests on the clearance surface (the upper
envelope of DEM + clearance), as low as the constraints allow. The horizontal path is unchanged:
only vertices where the route goes straight on are removed. Because every vertex is as low as it can
be, the walk may reach home high after a slope; ``land_at`` rejoins a last leg down to the planned
altitude where that travels less vertically (``_land``).

:func:`leg_clearance` is the independent measure the exporter applies to the file it read back,
and :func:`leg_clearance_reference` the slow, obviously-correct one (each leg at many points, one
DEM call per point) the tests compare it with.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import CheckFailedError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .terrain import Ground

__all__ = ["simplify_profile", "fixed_vertices", "leg_clearance", "leg_clearance_reference", "sample_step",
           "MARGIN_M"]

#: Height (m) always kept above DEM + clearance at the sampled points, on top of the local bound for
#: the ground between samples (``_between_samples``).
MARGIN_M = 0.005


def sample_step(ground: Ground, step: float | None = None) -> float:
    """Spacing (m) of the DEM samples along a leg: ``step``, else a quarter of the pixel, at most 1 m."""
    if step is not None:
        return float(step)
    return float(min(ground.pixel_m / 4.0, 1.0))


def fixed_vertices(xy: ArrayLike, hold: ArrayLike | None = None, tol: float = 1e-9) -> np.ndarray:
    """Vertices that must stay: the ends, the hover stops (``hold > 0``) and every turn of the path."""
    p = np.asarray(xy, float)
    keep = np.zeros(len(p), bool)
    keep[[0, -1]] = True
    if hold is not None:
        keep |= np.asarray(hold, float) > 0
    if len(p) > 2:
        u, v = p[1:-1] - p[:-2], p[2:] - p[1:-1]
        nu, nv = np.hypot(*u.T), np.hypot(*v.T)
        cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / np.maximum(nu * nv, 1e-300)
        dot = (u * v).sum(axis=1)
        keep[1:-1] |= (cross > tol) | (dot <= 0)
    return keep


def _arc(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def _between_samples(g: np.ndarray) -> np.ndarray:
    """Margin (m) at each sample for the ground between it and its neighbours.

    A leg through two samples misses a ridge between them by at most a quarter of the slope change
    times the spacing (a kink of the bilinear surface at a pixel edge): |second difference| / 4,
    the largest of the neighbouring ones, plus :data:`MARGIN_M`.
    """
    if g.size < 3:
        return np.full(g.shape, MARGIN_M)
    d2 = np.abs(np.diff(g, 2))
    d2 = np.concatenate([[d2[0]], d2, [d2[-1]]])
    local = np.maximum(d2, np.maximum(np.r_[d2[1:], d2[-1]], np.r_[d2[0], d2[:-1]]))
    return MARGIN_M + 0.25 * local


def simplify_profile(xy: ArrayLike, z: ArrayLike, ground: Ground, clearance: float, keep: ArrayLike | None = None,
                     band_s: ArrayLike | None = None, band_lo: ArrayLike | None = None,
                     band_hi: ArrayLike | None = None, floor: np.ndarray | None = None, step: float | None = None,
                     land_at: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The fewest vertices (greedily) of the route ``xy`` (k, 2) and their AMSL altitudes (module doc).

    Parameters
    ----------
    xy : (k, 2) route vertices, local metres; z : (k,) their altitudes (m AMSL); only ``z[0]`` (the
        take-off vertex, lifted to the clearance and margin if below) is used: every other altitude is chosen here.
    ground : ``height(xy)`` in m AMSL (a :class:`~skyloc.field.terrain.DEM` or ``FlatGround``).
    clearance : metres above the ground everywhere along the legs.
    keep : (k,) bool, vertices that must stay (default :func:`fixed_vertices`).
    band_s, band_lo, band_hi : arc positions (m along ``xy``) of the ranging waypoints and the lowest /
        highest altitude each may be flown at (the design's band).
    floor : (k,) optional lowest altitude at each vertex (linear between them).
    step : DEM sampling along the legs (:func:`sample_step`).
    land_at : the altitude wanted at the last vertex (home); the walk, which keeps every vertex as low
        as it can, may arrive higher after a slope: then its tail is rejoined to a last leg coming down
        to ``land_at`` where one straight leg can (``_land``; less descent on landing).

    Returns
    -------
    (index, altitude)
        Indices of the kept vertices (increasing, first and last included) and their altitudes.

    Raises
    ------
    CheckFailedError
        no leg from a kept vertex satisfies the constraints (the band at a waypoint lies below the
        clearance there: a plan its own check would refuse).
    """
    xy = np.asarray(xy, float)
    k = len(xy)
    keep = fixed_vertices(xy) if keep is None else np.asarray(keep, bool)
    s = _arc(xy)
    st = sample_step(ground, step)
    # lower bound on the altitude at fine samples of every segment (the segment's end included)
    n_sub = np.maximum(1, np.ceil(np.diff(s) / st).astype(int))
    seg = np.repeat(np.arange(k - 1), n_sub)
    t = (np.arange(seg.size) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub) + 1) / np.repeat(n_sub, n_sub)
    fine_xy = xy[seg] + t[:, None] * (xy[seg + 1] - xy[seg])
    fine_s = s[seg] + t * (s[seg + 1] - s[seg])
    g = ground.height(np.vstack([xy[:1], fine_xy]))  # vertex 0, then the samples
    need = g + clearance + _between_samples(g)
    need0, need = float(need[0]), need[1:]
    if floor is not None:
        need = np.maximum(need, np.interp(fine_s, s, np.asarray(floor, float)))
    start = np.concatenate([[0], np.cumsum(n_sub)])  # fine samples of segment j: start[j]:start[j+1]
    bs = np.asarray([] if band_s is None else band_s, float)
    blo = np.asarray([] if band_lo is None else band_lo, float)
    bhi = np.asarray([] if band_hi is None else band_hi, float)
    order = np.argsort(bs, kind="stable")
    bs, blo, bhi = bs[order], blo[order], bhi[order]
    # band points of segment j: those with s in (s_j, s_j+1]; a point at s = 0 constrains vertex 0
    bseg = np.clip(np.searchsorted(s, bs, side="left") - 1, 0, k - 2) if k > 1 else np.zeros(0, int)
    bstart = np.searchsorted(bseg, np.arange(k))
    # the take-off vertex keeps its altitude, lifted to the margin if below (else every leg from it would climb)
    z0 = max(float(np.asarray(z, float)[0]), need0 if floor is None else max(need0, float(floor[0])))
    at0 = bs <= 1e-9
    if at0.any() and not ((blo[at0] <= z0 + 1e-6).all() and (bhi[at0] >= z0 - 1e-6).all()):
        raise CheckFailedError(f"Terrain profile: the take-off vertex's altitude {z0:.2f} m is outside the design's "
                               "band; nothing written.")
    idx, alt = [0], [z0]
    a, za = 0, z0
    while a < k - 1:
        lo, hi = -math.inf, math.inf
        best, best_lo = -1, 0.0
        for b in range(a + 1, k):
            j = b - 1
            ds = fine_s[start[j]:start[j + 1]] - s[a]
            lo = max(lo, float(((need[start[j]:start[j + 1]] - za) / ds).max()))
            sl = slice(bstart[j], bstart[j + 1])
            if sl.stop > sl.start:
                d = bs[sl] - s[a]
                pos = d > 1e-9
                if pos.any():
                    lo = max(lo, float(((blo[sl][pos] - za) / d[pos]).max()))
                    hi = min(hi, float(((bhi[sl][pos] - za) / d[pos]).min()))
            if lo > hi + 1e-12:
                break
            best, best_lo = b, lo
            if keep[b]:
                break
        if best < 0:
            raise CheckFailedError(
                f"Terrain profile: no leg from x = {xy[a, 0]:.1f}, y = {xy[a, 1]:.1f} m keeps the clearance and the "
                "design's altitude band (the band lies under the clearance there); nothing written.")
        za = za + best_lo * (s[best] - s[a])
        a = best
        idx.append(a)
        alt.append(za)
    if land_at is not None and alt[-1] > land_at + 0.05:
        idx, alt = _land(idx, alt, max(float(land_at), float(need[-1])), s, keep, fine_s, need, bs, blo, bhi)
    return np.asarray(idx, int), np.asarray(alt, float)


def _land(idx, alt, z_end, s, keep, fine_s, need, bs, blo, bhi):
    """Come down to ``z_end`` at the last vertex when the forward walk arrives higher (``land_at``).

    Every vertex c the last leg reaches when walked backwards from (end, ``z_end``) on its lowest
    feasible line (not past a vertex that must stay) is a candidate; the latest kept vertex of the
    forward walk that one straight leg joins to c gives a tail [.., a, c, end] (at most one vertex
    more, each leg checked against the same samples and band), and the candidate with the least
    vertical travel (sum of |dz| after the last vertex that must stay, down to ``z_end`` on landing)
    replaces the tail if it travels less than the forward walk. Unchanged otherwise.
    """
    e = len(s) - 1
    at_e = np.abs(bs - s[e]) <= 1e-9
    if at_e.any() and not ((blo[at_e] <= z_end).all() and (bhi[at_e] >= z_end).all()):
        return idx, alt

    def slopes(lo_s, hi_s, z_from, s_from):  # slope window of a line through (s_from, z_from) over (lo_s, hi_s)
        f = (fine_s > lo_s + 1e-9) & (fine_s < hi_s - 1e-9) if s_from > lo_s else (fine_s > lo_s + 1e-9) & (
            fine_s <= hi_s + 1e-9)
        b = (bs > lo_s + 1e-9) & (bs < hi_s - 1e-9) if s_from > lo_s else (bs > lo_s + 1e-9) & (bs <= hi_s + 1e-9)
        d = fine_s[f] - s_from
        lo, hi = -math.inf, math.inf
        if f.any():  # need <= z_from + k d: a lower (d > 0) or upper (d < 0) bound on k
            r = (need[f] - z_from) / d
            lo = max(lo, float(r[d > 0].max())) if (d > 0).any() else lo
            hi = min(hi, float(r[d < 0].min())) if (d < 0).any() else hi
        if b.any():
            db = bs[b] - s_from
            rl, rh = (blo[b] - z_from) / db, (bhi[b] - z_from) / db
            lo = max(lo, float(np.where(db > 0, rl, rh).max()))
            hi = min(hi, float(np.where(db > 0, rh, rl).min()))
        return lo, hi

    # backwards from the end: slope k of z = z_end + k (s - s_e), s < s_e; the lowest line has the largest k
    cands = []
    for v in range(e - 1, idx[0], -1):
        lo, hi = slopes(s[v] - 1e-6, s[e], z_end, s[e])  # samples in [s_v, s_e): d < 0, upper bounds on k
        if hi < lo - 1e-12 or hi == math.inf:
            break
        cands.append((v, z_end + hi * (s[v] - s[e])))
        if keep[v]:
            break

    def climb(z):
        return float(np.abs(np.diff(z)).sum())

    n = len(idx)
    first_free = max([j for j in range(n - 1) if keep[idx[j]]], default=0)  # the tail may start there or later
    # (vertical travel, the tail (j, c, z_c) giving it; None: the forward walk's); its landing descends the excess too
    best: tuple[float, tuple[int, int, float] | None] = (climb(np.asarray(alt[first_free:])) + alt[-1] - z_end, None)
    for c, z_c in cands:
        for j in range(n - 2, first_free - 1, -1):
            a = idx[j]
            if a >= c:
                continue
            lo, hi = slopes(s[a], s[c], alt[j], s[a])
            k_ac = (z_c - alt[j]) / (s[c] - s[a])
            if lo - 1e-12 <= k_ac <= hi + 1e-12:
                cost = climb(np.r_[alt[first_free:j + 1], z_c, z_end])
                if cost < best[0] - 1e-9:
                    best = (cost, (j, c, z_c))
                break  # the latest joinable vertex for this c
    if best[1] is None:
        return idx, alt
    j, c, z_c = best[1]
    return idx[:j + 1] + [c, e], alt[:j + 1] + [z_c, z_end]


def leg_clearance(xy: ArrayLike, z: ArrayLike, ground: Ground, step: float | None = None) -> float:
    """Smallest height (m) of the straight 3-D legs through ``xy``/``z`` above the ground.

    Each leg sampled every ``step`` (:func:`sample_step`) metres at least, its ends included, in one
    vectorised DEM call (the measure the exporter applies to the file it read back).
    """
    xy, z = np.asarray(xy, float), np.asarray(z, float)
    st = sample_step(ground, step)
    if len(xy) < 2:
        return float((z - ground.height(xy)).min())
    length = np.hypot(*np.diff(xy, axis=0).T)
    n = int(max(1, math.ceil(float(length.max()) / st)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    px = xy[:-1, 0] + t * (xy[1:, 0] - xy[:-1, 0])
    py = xy[:-1, 1] + t * (xy[1:, 1] - xy[:-1, 1])
    pz = z[:-1] + t * (z[1:] - z[:-1])
    return float((pz - ground.height(np.stack([px, py], axis=-1))).min())


def leg_clearance_reference(xy: np.ndarray, z: np.ndarray, ground: Ground, step: float) -> float:
    """:func:`leg_clearance`, slowly: every leg walked point by point every ``step`` m, one DEM call each."""
    worst = math.inf
    for i in range(len(xy) - 1):
        (x0, y0), (x1, y1) = xy[i], xy[i + 1]
        n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / step))
        for m in range(n + 1):
            f = m / n
            g = float(ground.height(np.array([[x0 + f * (x1 - x0), y0 + f * (y1 - y0)]]))[0])
            worst = min(worst, z[i] + f * (z[i + 1] - z[i]) - g)
    return worst
