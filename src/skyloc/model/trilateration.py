"""Least-squares trilateration from k >= 3 ground ranges, Eq. (3.8), batched over many nodes.

The estimate of P minimizes sum_i delta_i^2 with |w_i - P| + delta_i = d_i (Eq. 3.8). The batched
solver takes a linear initial guess (differences of the squared range equations, weighted least
squares) and refines it with Levenberg-Marquardt iterations, all in numpy over the node axis.
Degenerate geometry is reported per node and never returned as a point: if the anchors are
collinear the mirror image of P fits the ranges equally well (the "alias" of Fig. 3.8a), so the
status is COLLINEAR and the position NaN.

:func:`trilaterate_reference` solves the same problem one node at a time with
``scipy.optimize.least_squares``; the tests compare the two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TrilaterationResult", "trilaterate", "trilaterate_reference", "anchors_collinear",
           "OK", "COLLINEAR", "NOT_CONVERGED", "TOO_FEW", "STATUS_NAMES"]

OK, COLLINEAR, NOT_CONVERGED, TOO_FEW = 0, 1, 2, 3
STATUS_NAMES = {OK: "ok", COLLINEAR: "collinear anchors", NOT_CONVERGED: "not converged",
                TOO_FEW: "fewer than 3 ranges"}

#: Anchors whose spread across their principal direction is below this fraction of the spread
#: along it are treated as collinear (sqrt of the eigenvalue ratio of their scatter matrix).
COLLINEAR_TOL = 1e-6


@dataclass(frozen=True)
class TrilaterationResult:
    """Per-node trilateration outcome.

    position : (n, 2), NaN where ``status != OK``.
    residual : (n,) root-mean-square of the range residuals delta_i at the solution.
    status : (n,) int8 codes (``OK``, ``COLLINEAR``, ``NOT_CONVERGED``, ``TOO_FEW``).
    iterations : (n,) Levenberg-Marquardt iterations used.
    """

    position: np.ndarray
    residual: np.ndarray
    status: np.ndarray
    iterations: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        return self.status == OK


def _prepare(anchors, ranges, mask):
    a = np.asarray(anchors, float)
    d = np.asarray(ranges, float)
    if a.ndim == 2:
        a, d = a[None], d[None]
        if mask is not None:
            mask = np.asarray(mask)[None]
    if mask is None:
        mask = np.isfinite(d)
    else:
        mask = np.asarray(mask, bool) & np.isfinite(d)
    w = mask.astype(float)
    d = np.where(mask, d, 0.0)
    a = np.where(mask[..., None], a, 0.0)
    return a, d, w


def _scatter_collinear(a, w):
    """True where the weighted anchors are (nearly) collinear or fewer than 2 distinct."""
    sw = w.sum(1)
    mean = (a * w[..., None]).sum(1) / np.maximum(sw, 1)[:, None]
    c = (a - mean[:, None, :]) * w[..., None]
    sxx = np.sum(c[..., 0] * c[..., 0], 1)
    syy = np.sum(c[..., 1] * c[..., 1], 1)
    sxy = np.sum(c[..., 0] * c[..., 1], 1)
    tr = sxx + syy
    disc = np.sqrt(np.maximum((sxx - syy) ** 2 + 4 * sxy ** 2, 0.0))
    lmax = 0.5 * (tr + disc)
    lmin = 0.5 * (tr - disc)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.sqrt(np.maximum(lmin, 0.0) / lmax)
    return ~(ratio > COLLINEAR_TOL), mean


def anchors_collinear(anchors, mask=None) -> np.ndarray:
    """True per node where its (masked) anchors are collinear by the test :func:`trilaterate` uses."""
    a, d, w = _prepare(anchors, np.zeros(np.shape(anchors)[:-1]), mask)
    return _scatter_collinear(a, w)[0]


def _solve2(a11, a12, a22, b1, b2):
    det = a11 * a22 - a12 * a12
    with np.errstate(invalid="ignore", divide="ignore"):
        return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det


def _linear_guess(a, d, w, mean):
    """Weighted linear least squares of 2 (w_i - w_bar) . x = |w_i|^2 - d_i^2 - mean(.) (exact if ranges exact)."""
    sw = np.maximum(w.sum(1), 1)
    q = np.sum(a * a, -1) - d * d
    qbar = (q * w).sum(1) / sw
    A = 2.0 * (a - mean[:, None, :])
    b = q - qbar[:, None]
    Aw = A * w[..., None]
    x, y = _solve2(np.sum(Aw[..., 0] * A[..., 0], 1), np.sum(Aw[..., 0] * A[..., 1], 1),
                   np.sum(Aw[..., 1] * A[..., 1], 1), np.sum(Aw[..., 0] * b, 1), np.sum(Aw[..., 1] * b, 1))
    return np.stack([x, y], 1)


def _classify_and_start(a, d, w, x0):
    """Status per node (TOO_FEW, COLLINEAR unless side-hinted, else OK) and its starting point.

    Starting point: the side hint ``x0`` for hinted collinear nodes, the linear guess otherwise
    (NaN for nodes that will not be solved). Shared by the batched solver and its reference.
    """
    n = a.shape[0]
    status = np.zeros(n, np.int8)
    collinear, mean = _scatter_collinear(a, w)
    hinted = np.zeros(n, bool)
    if x0 is not None:
        x0 = np.asarray(x0, float).reshape(n, 2)
        hinted = collinear & np.isfinite(x0).all(1)
    status[collinear & ~hinted] = COLLINEAR
    status[w.sum(1) < 3] = TOO_FEW
    active = status == OK
    x = np.full((n, 2), np.nan)
    lin = active & ~hinted
    x[lin] = _linear_guess(a[lin], d[lin], w[lin], mean[lin])
    if hinted.any():
        x[active & hinted] = x0[active & hinted]
    return status, x


def _cost(x, a, d, w):
    diff = x[:, None, :] - a
    dist = np.hypot(diff[..., 0], diff[..., 1])
    r = (dist - d) * w
    return np.sum(r * r, 1), diff, dist, r


def trilaterate(anchors, ranges, mask=None, x0=None, max_iter: int = 100,
                tol: float = 1e-10) -> TrilaterationResult:
    """Batched least-squares trilateration, Eq. (3.8).

    Parameters
    ----------
    anchors : (n, k, 2) ground waypoints (a single node may be given as (k, 2)).
    ranges : (n, k) ground distances d_i.
    mask : optional (n, k) bool, which ranges to use (default: the finite ones).
    x0 : optional (n, 2) side hint for collinear anchors. Without it collinear anchors are
        reported COLLINEAR (the mirror alias of Fig. 3.8a). When the protocol knows on which side
        of the anchors' line the node lies (DIR: the orientation of each beam), the minimum on
        ``x0``'s side is the answer: those nodes start from ``x0`` and are solved normally.
    max_iter, tol : Levenberg-Marquardt stopping rules (step below ``tol`` times the anchor scale).

    Returns
    -------
    TrilaterationResult
    """
    a, d, w = _prepare(anchors, ranges, mask)
    n = a.shape[0]
    status, x = _classify_and_start(a, d, w, x0)
    active = status == OK
    scale = np.maximum(np.abs(a).max(axis=(1, 2)), 1.0)
    lam = np.full(n, 1e-3)
    iters = np.zeros(n, np.int32)
    cost, diff, dist, r = _cost(x, a, d, w)
    todo = active & np.isfinite(cost)
    for _ in range(max_iter):
        if not todo.any():
            break
        idx = np.flatnonzero(todo)
        xa, aa, da, wa = x[idx], a[idx], d[idx], w[idx]
        c0, df, dist_, rr = _cost(xa, aa, da, wa)
        with np.errstate(invalid="ignore", divide="ignore"):
            J = np.where(dist_[..., None] > 0, df / dist_[..., None], 0.0) * wa[..., None]
        g1 = np.sum(J[..., 0] * rr, 1)
        g2 = np.sum(J[..., 1] * rr, 1)
        h11 = np.sum(J[..., 0] ** 2, 1)
        h12 = np.sum(J[..., 0] * J[..., 1], 1)
        h22 = np.sum(J[..., 1] ** 2, 1)
        la = lam[idx]
        dx, dy = _solve2(h11 * (1 + la), h12, h22 * (1 + la), -g1, -g2)
        step = np.stack([dx, dy], 1)
        xn = xa + step
        cn = _cost(xn, aa, da, wa)[0]
        better = np.isfinite(cn) & (cn <= c0)
        x[idx[better]] = xn[better]
        lam[idx] = np.where(better, lam[idx] * 0.3, lam[idx] * 10.0)
        iters[idx] += 1
        small = np.hypot(dx, dy) <= tol * scale[idx]
        done = (better & small) | (~better & (lam[idx] > 1e12)) | (better & (c0 - cn <= 1e-30))
        todo[idx[done]] = False
    status[todo] = NOT_CONVERGED
    cost = _cost(x, a, d, w)[0]
    resid = np.sqrt(cost / np.maximum(w.sum(1), 1))
    x[status != OK] = np.nan
    return TrilaterationResult(position=x, residual=resid, status=status, iterations=iters)


def trilaterate_reference(anchors, ranges, mask=None, x0=None) -> TrilaterationResult:
    """One node at a time with ``scipy.optimize.least_squares`` (the oracle for :func:`trilaterate`).

    Starts from the same linear guess (or the side hint ``x0`` for collinear anchors), so both
    converge to the same local minimum of Eq. (3.8).
    """
    from scipy.optimize import least_squares

    a, d, w = _prepare(anchors, ranges, mask)
    n = a.shape[0]
    status, starts = _classify_and_start(a, d, w, x0)
    pos = np.full((n, 2), np.nan)
    resid = np.full(n, np.nan)
    iters = np.zeros(n, np.int32)
    for i in range(n):
        if status[i] != OK:
            continue
        sel = w[i] > 0
        ai, di = a[i][sel], d[i][sel]
        sol = least_squares(lambda p: np.hypot(*(p - ai).T) - di, starts[i], method="lm", xtol=1e-14, ftol=1e-14)
        pos[i] = sol.x
        resid[i] = np.sqrt(np.mean(sol.fun ** 2))
        iters[i] = sol.nfev
    return TrilaterationResult(position=pos, residual=resid, status=status, iterations=iters)
