"""Verification missions (Sec. 5.4.1) and independent checkers of the ch. 5 path requirements.

* :func:`verify_priors`: a prior position P' is accepted only if the securely measured position is
  within eps_P (plus a noise slack) of it; otherwise an attack is detected.
* :func:`check_verification_path`: for every prior position, searches *all* triples of plan
  waypoints for a verifiable triangle meeting the requirements of Secs. 5.4.2, 5.6 and 5.7
  (tolerance circle inside, ground distances <= d_max, and for PreciseVerifierBee >= d_min and
  beta_min). It shares no code with the optimizer in :mod:`skyloc.planning.bees` (different
  formulas: barycentric containment, arccos angles), so the tests can trust it.
* :func:`check_localizer_coverage`: every sample point of Q lies in a triangle of three plan
  waypoints all within L_max = sqrt(r^2 - h^2) of it (Sec. 5.5).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["check_localizer_coverage", "check_verification_path", "verify_priors"]


def verify_priors(estimates: ArrayLike, accepted: ArrayLike, priors: ArrayLike, eps_p: float,
                  slack: float = 0.0) -> np.ndarray:
    """Accept prior P'_i iff its secure position was accepted and |P_hat_i - P'_i| <= eps_P + slack (Sec. 5.4.1).

    ``slack`` absorbs the localization error of an honest node (the thesis uses 0: then an honest
    node at exactly eps_P from its prior is rejected about half of the time).
    """
    est = np.asarray(estimates, float)
    gap = np.hypot(*(est - np.asarray(priors, float)).T)
    return np.asarray(accepted, bool) & np.isfinite(gap) & (gap <= eps_p + slack)


def _disc_samples(p, r_tol, rings=(0.5, 1.0), per_ring=32):
    """Point p and points on rings of its tolerance circle: where the node may really be."""
    pts = [np.asarray(p, float)]
    for f in rings:
        ang = np.arange(per_ring) * (2 * np.pi / per_ring)
        pts += list(np.asarray(p, float) + f * r_tol * np.stack([np.cos(ang), np.sin(ang)], 1))
    return np.array(pts)


def _precise_ok(q, tri, d_min, beta_min, tol):
    """Whether d >= d_min and beta_min >= beta_min at points q (S, 2), for triangles tri (T, 3, 2): (S, T).

    The angles are computed with arccos. Each (point, triangle) is computed on its own, so a block of
    points gives the same answers as one point at a time.
    """
    rel = tri[None, :, :, :] - q[:, None, None, :]              # (S, T, 3, 2)
    dv = np.linalg.norm(rel, axis=-1)
    ok = np.ones(dv.shape[:2], bool)
    if d_min > 0:
        ok &= np.all(dv >= d_min - tol, axis=-1)
    if beta_min > 0:
        uvec = rel / np.maximum(dv[..., None], 1e-300)
        angs = []
        for i, j in ((0, 1), (1, 2), (0, 2)):
            cosv = np.clip(np.sum(uvec[..., i, :] * uvec[..., j, :], axis=-1), -1.0, 1.0)
            al = np.arccos(cosv)
            angs.append(np.minimum(al, np.pi - al))
        ok &= np.min(np.stack(angs), axis=0) >= beta_min - 1e-7
    return ok


def _triples_ok(p, tri, r_tol, d_max, d_min, beta_min, tol, stage: str = "all"):
    """Checker for one node p (2,) and triangles tri (T, 3, 2); returns (T,) bool.

    The precise constraints (d_min, beta_min) are checked at p and at sample points of its
    tolerance circle, where the node may really be (Sec. 5.7). ``stage`` stops early for the
    diagnosis of a failure: ``"circle"`` (tolerance circle inside, vertices within d_max),
    ``"d_min"`` (and d_min everywhere on the circle), ``"all"``.
    """
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    # barycentric coordinates of p
    m = np.stack([b - a, c - a], axis=2)                 # (T, 2, 2) columns b-a, c-a
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    nondeg = np.abs(det) > 1e-9
    rhs = p[None, :] - a
    safe = np.where(nondeg, det, 1.0)
    l1 = (rhs[:, 0] * m[:, 1, 1] - rhs[:, 1] * m[:, 0, 1]) / safe
    l2 = (m[:, 0, 0] * rhs[:, 1] - m[:, 1, 0] * rhs[:, 0]) / safe
    l0 = 1 - l1 - l2
    inside = nondeg & (l0 >= 0) & (l1 >= 0) & (l2 >= 0)
    # distance of p to each edge line = 2 * area(p, edge) / |edge| = barycentric * height
    area2 = np.abs(det)
    dist_edges = []
    for lam, (u, v) in ((l0, (b, c)), (l1, (c, a)), (l2, (a, b))):
        dist_edges.append(lam * area2 / np.maximum(np.linalg.norm(v - u, axis=1), 1e-300))
    circle_in = inside & (np.min(np.stack(dist_edges), axis=0) >= r_tol - tol)
    dv = np.linalg.norm(tri - p[None, None, :], axis=2)   # (T, 3)
    ok = circle_in & np.all(dv <= d_max + tol, axis=1)
    if stage == "circle":
        return ok
    if stage == "d_min":
        beta_min = 0.0
    if (d_min > 0 or beta_min > 0) and ok.any():
        idx = np.flatnonzero(ok)
        qs = _disc_samples(p, r_tol)
        lo = 0
        while lo < len(qs) and idx.size:    # blocks of sample points, about 2^16 (point, triangle) pairs each
            hi = lo + max(1, min(len(qs), (1 << 16) // idx.size))
            idx = idx[_precise_ok(qs[lo:hi], tri[idx], d_min, beta_min, tol).all(axis=0)]
            lo = hi
        ok[:] = False
        ok[idx] = True
    return ok


def _failure_reason(q, w, r_tol, d_max, d_min, beta_min, tol) -> str:
    """The first requirement no triple of waypoints meets for node q (Secs. 5.4.2, 5.6, 5.7)."""
    near = np.flatnonzero(np.linalg.norm(w - q, axis=1) <= d_max + tol)
    if len(near) < 3:
        return f"fewer than 3 waypoints within d_max = {d_max:.2f} m (Eq. 5.1)"
    tri = w[np.array(list(itertools.combinations(near, 3)))]
    if not _triples_ok(q, tri, r_tol, d_max, d_min, beta_min, tol, stage="circle").any():
        return f"no verifiable triangle within d_max holds the tolerance circle r_tol = {r_tol:g} m (Sec. 5.6)"
    if d_min > 0 and not _triples_ok(q, tri, r_tol, d_max, d_min, beta_min, tol, stage="d_min").any():
        return f"no such triangle keeps d >= d_min = {d_min:.2f} m over the tolerance circle (Sec. 5.7)"
    return (f"no such triangle keeps beta >= beta_min = {math.degrees(beta_min):g} deg over the tolerance "
            "circle (Sec. 5.7)")


_TRIPLES: dict[int, np.ndarray] = {}


def _triples(k: int) -> np.ndarray:
    """Every triple (i < j < l) of range(k), in itertools.combinations order, as a (C, 3) array (cached)."""
    t = _TRIPLES.get(k)
    if t is None:
        t = _TRIPLES[k] = np.array(list(itertools.combinations(range(k), 3)), dtype=np.int64).reshape(-1, 3)
    return t


def _candidates(w: np.ndarray, p: np.ndarray, radius: float) -> list[np.ndarray]:
    """For each point of p, the ascending indices of the waypoints possibly within ``radius``.

    A k-d tree (scipy) with a widened radius, so the caller's exact test decides: near-linear in
    the number of priors where testing every waypoint against every prior was quadratic. Without
    waypoints, or a non-finite radius, every waypoint is a candidate.
    """
    if len(w) == 0 or not math.isfinite(radius) or radius < 0:
        return [np.arange(len(w))] * len(p)
    from scipy.spatial import cKDTree

    lists = cKDTree(w).query_ball_point(p, radius * (1 + 1e-9) + 1e-9)
    return [np.array(sorted(x), dtype=np.int64) for x in lists]


def check_verification_path(waypoints: ArrayLike, priors: ArrayLike, r: float, h: float, r_tol: float,
                            d_min: float = 0.0, beta_min: float = 0.0, tol: float = 1e-6) -> dict:
    """Check that every prior position has a verifiable triangle meeting its requirements.

    Parameters
    ----------
    waypoints : (m, 2) ranging waypoints of the plan (home excluded unless it ranges too).
    priors : (n, 2) prior positions P'_i.
    r, h : range and altitude; d_max = sqrt(r^2 - h^2) - r_tol (Eq. 5.1).
    r_tol : tolerance radius (eps_P).
    d_min, beta_min : PreciseVerifierBee constraints (0 to skip); beta_min in radians.
    tol : numerical tolerance on distances (m).

    Returns
    -------
    dict: ``ok`` (bool, all nodes), ``node_ok`` (n,) bool, ``failures`` (indices), ``reasons``
    (for each failure, the first requirement no triple meets), ``d_max``.
    """
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(priors, float).reshape(-1, 2)
    d_max = math.sqrt(r * r - h * h) - r_tol
    node_ok = np.zeros(len(p), bool)
    for i, (q, cand) in enumerate(zip(p, _candidates(w, p, d_max + tol))):
        near = cand[np.linalg.norm(w[cand] - q, axis=1) <= d_max + tol]
        if len(near) < 3:
            continue
        combos = near[_triples(len(near))]
        for lo in range(0, len(combos), 20000):
            ok = _triples_ok(q, w[combos[lo:lo + 20000]], r_tol, d_max, d_min, beta_min, tol)
            if ok.any():
                node_ok[i] = True
                break
    failures = np.flatnonzero(~node_ok).tolist()
    reasons = [_failure_reason(p[i], w, r_tol, d_max, d_min, beta_min, tol) for i in failures]
    return {"ok": bool(node_ok.all()), "node_ok": node_ok, "failures": failures, "reasons": reasons,
            "d_max": d_max}


def check_localizer_coverage(waypoints: ArrayLike, qx: float, qy: float, r: float, h: float, samples: int = 41,
                             tol: float = 1e-7) -> dict:
    """Check that every sample point of Q lies in a triangle of waypoints within L_max of it (Sec. 5.5).

    The samples are a ``samples`` x ``samples`` grid of Q = [0, qx] x [0, qy], borders included.
    """
    w = np.asarray(waypoints, float).reshape(-1, 2)
    l_max = math.sqrt(r * r - h * h)
    xs, ys = np.linspace(0, qx, samples), np.linspace(0, qy, samples)
    pts = np.array([(x, y) for x in xs for y in ys])
    covered = np.zeros(len(pts), bool)
    for i, q in enumerate(pts):
        near = np.flatnonzero(np.linalg.norm(w - q, axis=1) <= l_max + tol)
        if len(near) < 3:
            continue
        tri = w[np.array(list(itertools.combinations(near, 3)))]
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]

        def cr(u, v, q=q):
            return (v[:, 0] - u[:, 0]) * (q[1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (q[0] - u[:, 0])

        area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        s = np.sign(area)
        scale = np.maximum(np.abs(area), 1e-300)
        ins = ((np.abs(area) > 1e-9) & (s * cr(a, b) / scale >= -tol) & (s * cr(b, c) / scale >= -tol)
               & (s * cr(c, a) / scale >= -tol))
        covered[i] = bool(ins.any())
    return {"ok": bool(covered.all()), "covered_fraction": float(covered.mean()),
            "uncovered": pts[~covered].tolist(), "l_max": l_max}
