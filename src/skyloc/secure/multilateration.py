"""Verifiable multilateration with a drone (Secs. 5.3-5.4), batched over many nodes.

A node is ranged by distance bounding from the waypoints within range. Its position is computed
by least-squares trilateration (Eq. 3.8) from all those ranges and **accepted** only if

1. it lies inside at least one *verifiable triangle*: a non-degenerate triangle formed by three of
   the waypoints that ranged it (Sec. 5.3);
2. the ranges are consistent with it: |d_i - |W_i - P_hat|| <= E_d(d_i) + error_bound for every
   range, E_d the instrumental ground error of Eq. (3.1);
3. (``certify=True``, our addition, docs/decisions/ch5.md) the *certified displacement bound* is
   at most ``error_bound``.

Rule 1 alone is the thesis's rule and is provably secure with exact distances. With an
instrumental error, an adversary can exploit the tolerance: a node just outside an edge of a
triangle can make its estimate fall just inside, far more than the error bound from the truth
(about sqrt(2 L eps) for an edge of length L). Rule 3 closes that gap: distance bounding gives,
for every range, |W_i - P| <= U_i = sqrt((s'_i + eps_s)^2 - h^2) for the *true* P
(:func:`skyloc.secure.bounding.ground_upper_bound`). Writing P = P_hat + D and
u_i = (P_hat - W_i)/|P_hat - W_i|, expanding |W_i - P|^2 gives the exact implication

    u_i . D <= c_i = (U_i^2 - |W_i - P_hat|^2) / (2 |W_i - P_hat|),

so the true P lies in the polygon {D : u_i . D <= c_i for all i}; its farthest vertex from 0 is a
bound on |P - P_hat| that no adversary can break (unbounded polygon: infinite bound). Accepting
only when that bound is <= error_bound makes "accepted but displaced by more than the error bound"
impossible, which the attack tests check empirically.

:func:`verifiable_multilateration_reference` does the same one node at a time in plain Python.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..model.errors import ground_error_instrumental
from ..model.trilateration import trilaterate
from .bounding import ground_from_slant, ground_upper_bound

__all__ = [
    "ACCEPTED",
    "REASON_NAMES",
    "REJ_INCONSISTENT",
    "REJ_OUTSIDE",
    "REJ_TRILATERATION",
    "REJ_UNCERTIFIED",
    "SecureResult",
    "certified_bound",
    "inside_verifiable_triangle",
    "verifiable_multilateration",
    "verifiable_multilateration_reference",
]

ACCEPTED, REJ_TRILATERATION, REJ_OUTSIDE, REJ_INCONSISTENT, REJ_UNCERTIFIED = 0, 1, 2, 3, 4
REASON_NAMES = {ACCEPTED: "accepted", REJ_TRILATERATION: "no trilateration (fewer than 3 ranges or collinear)",
                REJ_OUTSIDE: "outside every verifiable triangle", REJ_INCONSISTENT: "ranges inconsistent",
                REJ_UNCERTIFIED: "certified displacement bound above the error bound"}

_CHUNK = 2048


@dataclass(frozen=True)
class SecureResult:
    """Outcome of verifiable multilateration per node.

    position : (n, 2) trilaterated estimate (NaN when trilateration failed).
    accepted : (n,) bool.
    reason : (n,) int8 (``ACCEPTED`` or the first failed rule).
    bound : (n,) certified bound on |P - P_hat| (inf when not bounded).
    in_triangle, consistent : (n,) bool, rules 1 and 2.
    """

    position: np.ndarray
    accepted: np.ndarray
    reason: np.ndarray
    bound: np.ndarray
    in_triangle: np.ndarray
    consistent: np.ndarray


def inside_verifiable_triangle(est, waypoints, mask, tol: float = 1e-9) -> np.ndarray:
    """True where ``est`` (n, 2) lies in a non-degenerate triangle of three masked waypoints (n, k, 2)."""
    n, k = mask.shape
    out = np.zeros(n, bool)
    if k < 3:
        return out
    combos = np.array(list(itertools.combinations(range(k), 3)))
    for lo in range(0, n, max(1, _CHUNK * 64 // max(len(combos), 1))):
        sl = slice(lo, min(n, lo + max(1, _CHUNK * 64 // max(len(combos), 1))))
        w = waypoints[sl][:, combos]                       # (c, T, 3, 2)
        ok = mask[sl][:, combos].all(-1)                   # (c, T)
        p = est[sl][:, None, :]
        a, b, c = w[..., 0, :], w[..., 1, :], w[..., 2, :]

        def cross(u, v, q):
            return (v[..., 0] - u[..., 0]) * (q[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (q[..., 0] - u[..., 0])

        area = cross(a, b, c)
        scale = np.maximum(np.abs(area), 1e-300)
        s1, s2, s3 = cross(a, b, p) / scale * np.sign(area), cross(b, c, p) / scale * np.sign(area), cross(c, a, p) / scale * np.sign(area)
        ins = (s1 >= -tol) & (s2 >= -tol) & (s3 >= -tol) & (np.abs(area) > 1e-9)
        out[sl] = np.any(ok & ins & np.isfinite(p[..., 0]), axis=1)
    return out


def certified_bound(est, waypoints, upper, mask) -> np.ndarray:
    """Bound on |P - est| implied by |W_i - P| <= upper_i for all masked i (module docstring).

    Parameters
    ----------
    est : (n, 2); waypoints : (n, k, 2); upper : (n, k) secure upper bounds U_i; mask : (n, k).

    Returns
    -------
    (n,) farthest vertex of the polygon {D : u_i . D <= c_i}; inf if it is unbounded or empty.
    """
    n, k = mask.shape
    out = np.full(n, np.inf)
    if k < 2:
        return out
    vec = est[:, None, :] - waypoints                      # (n, k, 2)
    dist = np.hypot(vec[..., 0], vec[..., 1])
    m = mask & (dist > 1e-9) & np.isfinite(dist)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = vec / dist[..., None]
        c = (upper ** 2 - dist ** 2) / (2 * dist)
    u = np.where(m[..., None], u, 0.0)
    c = np.where(m, c, np.inf)
    # bounded iff the normals leave no angular gap >= pi
    ang = np.where(m, np.arctan2(u[..., 1], u[..., 0]), np.inf)
    ang = np.sort(ang, axis=1)
    cnt = m.sum(1)
    with np.errstate(invalid="ignore"):
        gaps = np.diff(ang, axis=1)
    idx = np.arange(k - 1)[None, :]
    gaps = np.where(idx < (cnt - 1)[:, None], gaps, 0.0)
    first = ang[:, 0]
    last = np.take_along_axis(ang, np.maximum(cnt - 1, 0)[:, None], 1)[:, 0]
    with np.errstate(invalid="ignore"):
        wrap = 2 * np.pi - (last - first)
    maxgap = np.maximum(gaps.max(1), np.where(cnt > 0, wrap, np.inf))
    bounded = (cnt >= 3) & (maxgap < np.pi - 1e-9)
    pairs = np.array(list(itertools.combinations(range(k), 2)))
    for lo in range(0, n, _CHUNK):
        sl = slice(lo, min(n, lo + _CHUNK))
        uu, cc = u[sl], c[sl]
        ui, uj = uu[:, pairs[:, 0]], uu[:, pairs[:, 1]]          # (c, P, 2)
        ci, cj = cc[:, pairs[:, 0]], cc[:, pairs[:, 1]]
        det = ui[..., 0] * uj[..., 1] - ui[..., 1] * uj[..., 0]
        good = np.abs(det) > 1e-12
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            x = (ci * uj[..., 1] - cj * ui[..., 1]) / det
            y = (ui[..., 0] * cj - uj[..., 0] * ci) / det
            good &= np.isfinite(x) & np.isfinite(y)
            x = np.where(good, x, 0.0)
            y = np.where(good, y, 0.0)
            lhs = uu[:, None, :, 0] * x[..., None] + uu[:, None, :, 1] * y[..., None]   # (c, P, k)
            slack = cc[:, None, :] + 1e-9 * (1 + np.abs(cc[:, None, :]))
            feas = good & np.all(lhs <= slack, axis=-1)
        r = np.where(feas, np.hypot(x, y), -np.inf).max(1)
        out[sl] = np.where(bounded[sl] & np.isfinite(r) & (r >= 0), r, np.inf)
    return out


def verifiable_multilateration(waypoints, slant, mask, h: float, eps_s: float, error_bound: float,
                               certify: bool = True) -> SecureResult:
    """Secure position of each node from its distance-bounded slant ranges (Sec. 5.3).

    Parameters
    ----------
    waypoints : (n, k, 2) ground waypoints that ranged each node (padded; see ``mask``).
    slant : (n, k) measured slant distances s' (possibly enlarged by an adversary).
    mask : (n, k) bool, which entries are real measurements.
    h, eps_s : altitude and instrumental slant precision.
    error_bound : acceptable displacement (m): the consistency tolerance beyond E_d and, with
        ``certify``, the largest certified bound accepted.
    certify : apply rule 3 (see module docstring). ``False`` gives the thesis's rules only.
    """
    w = np.asarray(waypoints, float)
    s = np.asarray(slant, float)
    mask = np.asarray(mask, bool) & np.isfinite(s)
    n = len(s)
    ground = ground_from_slant(np.where(mask, s, 0.0), h)
    usable = mask & (ground > 0)
    tri = trilaterate(w, np.where(usable, ground, np.nan), mask=usable)
    est = tri.position
    ok = tri.ok & np.all(np.isfinite(est), axis=1)
    reason = np.full(n, ACCEPTED, np.int8)
    reason[~ok] = REJ_TRILATERATION
    est_safe = np.where(ok[:, None], est, 0.0)
    in_tri = np.zeros(n, bool)
    in_tri[ok] = inside_verifiable_triangle(est_safe[ok], w[ok], usable[ok])
    reason[(reason == ACCEPTED) & ~in_tri] = REJ_OUTSIDE
    fit = np.hypot(est_safe[:, None, 0] - w[..., 0], est_safe[:, None, 1] - w[..., 1])
    tol = ground_error_instrumental(np.where(usable, ground, 1.0), h, eps_s) + error_bound
    consistent = ok & np.all(~usable | (np.abs(ground - fit) <= tol), axis=1)
    reason[(reason == ACCEPTED) & ~consistent] = REJ_INCONSISTENT
    bound = np.full(n, np.inf)
    upper = ground_upper_bound(s, h, eps_s)
    bound[ok] = certified_bound(est_safe[ok], w[ok], np.where(mask, upper, 0.0)[ok], mask[ok])
    if certify:
        reason[(reason == ACCEPTED) & ~(bound <= error_bound)] = REJ_UNCERTIFIED
    accepted = reason == ACCEPTED
    return SecureResult(position=est, accepted=accepted, reason=reason, bound=bound,
                        in_triangle=in_tri, consistent=consistent)


def verifiable_multilateration_reference(waypoints, slant, mask, h: float, eps_s: float,
                                         error_bound: float, certify: bool = True) -> SecureResult:
    """One node at a time, plain Python loops over triangles and polygon vertices (the oracle).

    Uses the batched trilateration's estimate (the same least-squares problem), so that only the
    acceptance rules are compared.
    """
    w = np.asarray(waypoints, float)
    s = np.asarray(slant, float)
    mask = np.asarray(mask, bool) & np.isfinite(s)
    n, k = mask.shape
    ground = ground_from_slant(np.where(mask, s, 0.0), h)
    usable = mask & (ground > 0)
    tri = trilaterate(w, np.where(usable, ground, np.nan), mask=usable)
    reason = np.zeros(n, np.int8)
    bound = np.full(n, np.inf)
    in_tri = np.zeros(n, bool)
    cons = np.zeros(n, bool)
    for i in range(n):
        p = tri.position[i]
        if not (tri.ok[i] and np.all(np.isfinite(p))):
            reason[i] = REJ_TRILATERATION
            continue
        idx = [j for j in range(k) if usable[i, j]]
        for a, b, c in itertools.combinations(idx, 3):
            A, B, C = w[i, a], w[i, b], w[i, c]
            area = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0])
            if abs(area) <= 1e-9:
                continue
            sg = math.copysign(1.0, area)
            e = [sg * ((V[0] - U[0]) * (p[1] - U[1]) - (V[1] - U[1]) * (p[0] - U[0])) / abs(area)
                 for U, V in ((A, B), (B, C), (C, A))]
            if min(e) >= -1e-9:
                in_tri[i] = True
                break
        cons[i] = all(abs(ground[i, j] - math.dist(p, w[i, j]))
                      <= float(ground_error_instrumental(ground[i, j], h, eps_s)) + error_bound for j in idx)
        # polygon: vertices of pairs of constraints satisfying all of them
        cs = []
        for j in range(k):
            if not mask[i, j]:
                continue
            dvec = p - w[i, j]
            dd = math.hypot(*dvec)
            if dd <= 1e-9:
                continue
            up = math.sqrt(max((s[i, j] + eps_s) ** 2 - h * h, 0.0))
            cs.append((dvec / dd, (up * up - dd * dd) / (2 * dd)))
        angles = sorted(math.atan2(u[1], u[0]) for u, _ in cs)
        gaps = [b - a for a, b in itertools.pairwise(angles)] + ([2 * math.pi - (angles[-1] - angles[0])] if angles else [])
        best = -math.inf
        if len(cs) >= 3 and max(gaps) < math.pi - 1e-9:
            for (u1, c1), (u2, c2) in itertools.combinations(cs, 2):
                det = u1[0] * u2[1] - u1[1] * u2[0]
                if abs(det) <= 1e-12:
                    continue
                x = (c1 * u2[1] - c2 * u1[1]) / det
                y = (u1[0] * c2 - u2[0] * c1) / det
                if all(u[0] * x + u[1] * y <= c + 1e-9 * (1 + abs(c)) for u, c in cs):
                    best = max(best, math.hypot(x, y))
        bound[i] = best if best >= 0 else math.inf
        if not in_tri[i]:
            reason[i] = REJ_OUTSIDE
        elif not cons[i]:
            reason[i] = REJ_INCONSISTENT
        elif certify and not bound[i] <= error_bound:
            reason[i] = REJ_UNCERTIFIED
    return SecureResult(position=tri.position, accepted=reason == ACCEPTED, reason=reason, bound=bound,
                        in_triangle=in_tri, consistent=cons)
