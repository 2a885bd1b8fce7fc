"""Least-squares trilateration from k >= 3 ground ranges, Eq. (3.8), batched over many nodes.

The estimate of P minimizes sum_i delta_i^2 with |w_i - P| + delta_i = d_i (Eq. 3.8, Sec. 3.2.2).
Every solver here does the same three things per node:

1. **Classify.** Fewer than three usable ranges: TOO_FEW. Collinear anchors: the mirror image of P
   fits the ranges equally well (the alias of Fig. 3.8a), so the status is COLLINEAR and the
   position NaN -- unless the caller gives a side hint ``x0`` (DIR knows on which side of its scan
   a node lies), in which case the minimum on the hint's side is sought.
2. **Start** from the linear guess: differences of the squared range equations
   2 (w_i - w_bar) . P = |w_i|^2 - d_i^2 - mean(|w|^2 - d^2), solved by least squares (exact when
   the ranges are exact), or from the hint.
3. **Refine** by damped Newton / Levenberg-Marquardt steps on the sum of squares F = 1/2 sum r_i^2,
   r_i = |P - w_i| - d_i, with the gain-ratio damping rule of Nielsen (1999) (Madsen, Nielsen &
   Tingleff, *Methods for non-linear least squares problems*, 2004, Alg. 3.16) and the geodesic
   acceleration of Transtrum & Sethna (2012, arXiv:1201.5885). The curvature matrix is the exact
   Hessian J^T J + sum_i r_i grad^2 |P - w_i| when it is positive definite, else the Gauss-Newton
   J^T J. Why (docs/decisions/perf.md): on nodes almost collinear with their anchors (beta_min -> 0,
   Fig. 3.8b) J^T J is nearly singular and the residual term Gauss-Newton drops is as large as its
   weak eigenvalue, so Gauss-Newton overshoots and zigzags across the valley; and when the anchors
   are clustered far from the node the valley is an arc, which straight steps follow only slowly
   -- the acceleration bends them along it.

Implementations (same contract, same statuses):

* :func:`trilaterate_csr` -- ragged input in CSR form (anchors and ranges of all nodes
  concatenated, ``offsets`` delimiting each node), one fused numba kernel per node, parallel over
  nodes. The kernel copies a node's usable ranges once into a scratch array (centred once), then
  evaluates each iterate in two loops: every range's terms (vectorized), then their sums in range
  order. numba is imported (and the kernel loaded from its on-disk cache, or compiled once) on the
  first call only, so importing this module stays cheap.
* :func:`trilaterate_rows` -- the same for nodes given as row indices into columns (a range log's
  bucket): the kernel reads through the indices, nothing is gathered.
* :func:`trilaterate_csr_reference` -- the previous kernel (one pass over a node's rows per
  evaluation, :func:`solve_node_reference`): the bit-for-bit oracle of the two above.
* :func:`trilaterate` -- the padded ``(n, k, 2)`` API with a ``mask``; a thin wrapper that views
  the padded arrays as CSR (masked ranges become NaN, which the kernel skips) and calls the kernel.
* :func:`trilaterate_numpy` -- the same algorithm vectorized in numpy over the node axis: the
  readable version of the kernel (slower, more memory).
* :func:`trilaterate_reference` -- ``scipy.optimize.least_squares`` one node at a time, from the
  same start: the oracle of the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from .kernels import LazyKernels, parallel_lock, serial_kernels

__all__ = ["TrilaterationResult", "trilaterate", "trilaterate_csr", "trilaterate_rows", "trilaterate_numpy",
           "trilaterate_reference", "trilaterate_csr_reference", "anchors_collinear",
           "OK", "COLLINEAR", "NOT_CONVERGED", "TOO_FEW", "STATUS_NAMES"]

OK, COLLINEAR, NOT_CONVERGED, TOO_FEW = 0, 1, 2, 3
STATUS_NAMES = {OK: "ok", COLLINEAR: "collinear anchors", NOT_CONVERGED: "not converged",
                TOO_FEW: "fewer than 3 ranges"}

#: Anchors whose spread across their principal direction is below this fraction of the spread
#: along it are treated as collinear (sqrt of the eigenvalue ratio of their scatter matrix).
COLLINEAR_TOL = 1e-6

#: Initial damping mu_0 = TAU * max(diag H): Madsen-Nielsen-Tingleff's tau for a good start (the
#: linear guess); a far start (a side hint) is handled by the gain-ratio rule raising mu.
LM_TAU = 1e-6

#: Transtrum-Sethna's bound on the geodesic acceleration: used only while 2 |a| <= alpha |v|.
GEODESIC_ALPHA = 0.75

#: Below this many nodes the serial kernel is used (a parallel launch costs more than it saves).
PARALLEL_MIN_NODES = 2048

#: Defaults of every solver here (and of the fused mission kernel that calls this one's node solver):
#: iterations per node before NOT_CONVERGED, and the relative step tolerance (see trilaterate_csr).
MAX_ITER = 500
TOL = 1e-10


@dataclass(frozen=True)
class TrilaterationResult:
    """Per-node trilateration outcome.

    position : (n, 2), NaN where ``status != OK``.
    residual : (n,) root-mean-square of the range residuals delta_i at the solution (at the last
        iterate for NOT_CONVERGED; NaN for COLLINEAR and TOO_FEW).
    status : (n,) int8 codes (``OK``, ``COLLINEAR``, ``NOT_CONVERGED``, ``TOO_FEW``).
    iterations : (n,) damped Newton / Levenberg-Marquardt iterations used (tried steps).
    """

    position: np.ndarray
    residual: np.ndarray
    status: np.ndarray
    iterations: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the nodes with ``status == OK`` (a finite position)."""
        return self.status == OK


# --------------------------------------------------------------------------------------------
# the fused kernel (numba, compiled lazily)
# --------------------------------------------------------------------------------------------
# The functions below are plain Python until KERNELS.ensure() jits them (in order) and rebinds their
# module names to the compiled dispatchers: numba is imported on the first solve, not on import.
# They read anchors as a[i, 0] - cx (coordinates centred on the node's anchor mean: no
# cancellation with large coordinates such as UTM) and keep every per-node quantity in scalars.

#: This module's numba kernels (:func:`skyloc.model.kernels.ensure_compiled` jits them).
KERNELS = LazyKernels(globals())
#: The previous kernels, the tests' oracles of the ones above (compiled only when a test asks).
REFERENCE_KERNELS = LazyKernels(globals())
_prange = range          # rebound to numba.prange when compiled


#: Rows of a node's scratch array (see :func:`_load_node`): its usable anchors (centred) and ranges,
#: then the 13 per-range terms of the sums of :func:`_eval_node`.
_COORDS, _TERMS = 3, 13


@KERNELS.register()
def _load_node(xs, ys, d, rows, skip, lo, hi, buf):
    """Copy the usable ranges of the entries ``lo:hi`` into ``buf[0:3, :k]``; return k and the anchor sums.

    Entry t is row ``rows[t]`` of ``xs``, ``ys``, ``d`` (row t itself when ``rows`` is empty: the
    plain CSR case), so a caller holding a bucket's columns gathers nothing. A range is usable when
    finite and its row not marked in ``skip`` (when given, i.e. non-empty); the sums run in row
    order, as :func:`solve_node_reference`'s first pass.
    """
    has_rows = rows.shape[0] > 0
    has_skip = skip.shape[0] > 0
    k = 0
    cx = cy = 0.0
    for t in range(lo, hi):
        i = rows[t] if has_rows else t
        di = d[i]
        if math.isfinite(di) and not (has_skip and skip[i]):
            ax = xs[i]
            ay = ys[i]
            buf[0, k] = ax
            buf[1, k] = ay
            buf[2, k] = di
            k += 1
            cx += ax
            cy += ay
    return k, cx, cy


@KERNELS.register()
def _eval_node(buf, k, x, y):
    """Everything the step needs at the centred point (x, y), over the node's k loaded ranges.

    With r_i = rho_i - d_i, rho_i = |P - w_i|, u_i = (P - w_i) / rho_i and u_i^perp its normal:
    c = sum r_i^2; g = J^T r = sum r_i u_i; J^T J = sum u_i u_i^T; the residual curvature
    E = sum_i (r_i / rho_i) u_i^perp u_i^perp^T (grad^2 rho_i = u^perp u^perp^T / rho_i, so the exact
    Hessian of F is J^T J + E); and the third moments t_pq = sum_i u_x^p u_y^q / rho_i (p + q = 3),
    from which J^T r''_v = sum_i u_i (u_i^perp . v)^2 / rho_i (the residuals' second derivative
    along a step v, for the geodesic acceleration) follows for any v without another pass.

    Two loops, the arithmetic of :func:`_eval_node_reference` term by term: the first computes every
    range's 13 terms into ``buf[3:16]`` (no sum, no branch: LLVM vectorizes its square roots and
    divisions), the second adds them up in range order. A range at the node's point (rho = 0, not
    differentiable: no gradient from it, as numpy) contributes only to c; its other terms are stored
    as -0.0 (+0.0 for the subtracted e12), which leaves a sum bitwise unchanged.
    """
    for j in range(k):
        dx = x - buf[0, j]
        dy = y - buf[1, j]
        rho = math.sqrt(dx * dx + dy * dy)
        r = rho - buf[2, j]
        inv = 1.0 / rho
        ux = dx * inv
        uy = dy * inv
        s = r * inv
        wx = ux * inv
        wy = uy * inv
        p = rho > 0.0
        buf[3, j] = r * r
        buf[4, j] = r * ux if p else -0.0
        buf[5, j] = r * uy if p else -0.0
        buf[6, j] = ux * ux if p else -0.0
        buf[7, j] = ux * uy if p else -0.0
        buf[8, j] = uy * uy if p else -0.0
        buf[9, j] = s * uy * uy if p else -0.0
        buf[10, j] = s * ux * uy if p else 0.0
        buf[11, j] = s * ux * ux if p else -0.0
        buf[12, j] = wx * ux * ux if p else -0.0
        buf[13, j] = wx * ux * uy if p else -0.0
        buf[14, j] = wx * uy * uy if p else -0.0
        buf[15, j] = wy * uy * uy if p else -0.0
    c = g1 = g2 = a11 = a12 = a22 = e11 = e12 = e22 = t30 = t21 = t12 = t03 = 0.0
    for j in range(k):
        c += buf[3, j]
        g1 += buf[4, j]
        g2 += buf[5, j]
        a11 += buf[6, j]
        a12 += buf[7, j]
        a22 += buf[8, j]
        e11 += buf[9, j]
        e12 -= buf[10, j]
        e22 += buf[11, j]
        t30 += buf[12, j]
        t21 += buf[13, j]
        t12 += buf[14, j]
        t03 += buf[15, j]
    return c, g1, g2, a11, a12, a22, e11, e12, e22, t30, t21, t12, t03


@KERNELS.register()
def _solve_loaded(buf, k, cx, cy, hx, hy, max_iter, tol):
    """Eq. (3.8) of one node from its loaded ranges (:func:`_load_node`): classify, start, refine.

    The algorithm of the module docstring, the arithmetic of :func:`solve_node_reference`; the
    anchors are centred in place once (the value ``a[i, 0] - cx`` the reference computes per pass).
    Returns (x, y, residual_rms, status, iterations); x, y are NaN unless status is OK.
    """
    nan = math.nan
    if k < 3:
        return nan, nan, nan, TOO_FEW, 0
    cx /= k
    cy /= k
    # -- scatter matrix (collinearity) and the linear guess's normal equations, centred
    sxx = syy = sxy = sq = qx = qy = sax = say = 0.0
    scale = 1.0
    for j in range(k):
        di = buf[2, j]
        ux = buf[0, j] - cx
        uy = buf[1, j] - cy
        buf[0, j] = ux
        buf[1, j] = uy
        sxx += ux * ux
        syy += uy * uy
        sxy += ux * uy
        q = ux * ux + uy * uy - di * di
        sq += q
        qx += ux * q
        qy += uy * q
        sax += ux
        say += uy
        scale = max(scale, abs(ux), abs(uy), abs(di))
    tr = sxx + syy
    disc = math.sqrt(max((sxx - syy) ** 2 + 4.0 * sxy * sxy, 0.0))
    lmax = 0.5 * (tr + disc)
    lmin = 0.5 * (tr - disc)
    ratio = math.sqrt(max(lmin, 0.0) / lmax) if lmax > 0.0 else nan
    if not ratio > COLLINEAR_TOL:
        if not (math.isfinite(hx) and math.isfinite(hy)):
            return nan, nan, nan, COLLINEAR, 0
        x = hx - cx
        y = hy - cy
    else:
        # 2 (w_i - w_bar) . x = q_i - q_bar  =>  S x = (sum u_i q_i - q_bar sum u_i) / 2
        qbar = sq / k
        b1 = 0.5 * (qx - qbar * sax)
        b2 = 0.5 * (qy - qbar * say)
        det = sxx * syy - sxy * sxy
        x = (syy * b1 - sxy * b2) / det
        y = (sxx * b2 - sxy * b1) / det
    # -- damped Newton / Levenberg-Marquardt, Nielsen's damping, geodesic acceleration
    c, g1, g2, a11, a12, a22, e11, e12, e22, t30, t21, t12, t03 = _eval_node(buf, k, x, y)
    if not math.isfinite(c):
        return nan, nan, nan, NOT_CONVERGED, 0
    mu = -1.0
    nu = 2.0
    it = 0
    status = NOT_CONVERGED
    last2 = math.inf                                # squared length of the last accepted step
    tol2 = (tol * scale) ** 2
    while it < max_iter:
        it += 1
        # exact Hessian when positive definite, else Gauss-Newton's J^T J
        h11 = a11 + e11
        h12 = a12 + e12
        h22 = a22 + e22
        if not (h11 > 0.0 and h11 * h22 - h12 * h12 > 0.0):
            h11, h12, h22 = a11, a12, a22
        if mu < 0.0:
            mu = max(LM_TAU * max(h11, h22), 1e-300)
        b11 = h11 + mu
        b22 = h22 + mu
        idet = 1.0 / (b11 * b22 - h12 * h12)        # one division for both solves below
        vx = -(b22 * g1 - h12 * g2) * idet          # the damped Newton step ("velocity")
        vy = -(b11 * g2 - h12 * g1) * idet
        vv2 = vx * vx + vy * vy                     # squared lengths: no sqrt on the chain
        if not (vv2 > tol2):                        # small (or NaN) step: done
            status = OK if math.isfinite(vx + vy) else NOT_CONVERGED
            break
        if last2 < math.inf and vv2 < 0.25 * last2 and vv2 * vv2 <= tol2 * last2:
            # contracting steps: what remains after this one is about |v|^2 / |v_prev| (exact
            # for linear convergence, an overestimate for quadratic), below tol: take it, stop
            x += vx
            y += vy
            status = OK
            break
        # geodesic acceleration (Transtrum & Sethna 2012): bend the step along a curved valley
        q1 = vy * vy * t30 - 2.0 * vx * vy * t21 + vx * vx * t12      # J^T r''_v
        q2 = vy * vy * t21 - 2.0 * vx * vy * t12 + vx * vx * t03
        ax = -(b22 * q1 - h12 * q2) * idet
        ay = -(b11 * q2 - h12 * q1) * idet
        sx, sy = vx, vy
        if 4.0 * (ax * ax + ay * ay) <= GEODESIC_ALPHA * GEODESIC_ALPHA * vv2:
            sx += 0.5 * ax
            sy += 0.5 * ay
        cn, n1, n2, m11, m12, m22, f11, f12, f22, u30, u21, u12, u03 = \
            _eval_node(buf, k, x + sx, y + sy)
        # gain ratio: actual reduction of F = c/2 over the model's, L(0) - L(v) = v.(mu v - g)/2
        pred = 0.5 * (mu * vv2 - (vx * g1 + vy * g2))
        gain = 0.5 * (c - cn) / pred if pred > 0.0 else -1.0
        if gain > 0.0 and math.isfinite(cn):
            x, y, c = x + sx, y + sy, cn
            g1, g2, a11, a12, a22, e11, e12, e22 = n1, n2, m11, m12, m22, f11, f12, f22
            t30, t21, t12, t03 = u30, u21, u12, u03
            t = 2.0 * gain - 1.0
            mu *= max(1.0 / 3.0, 1.0 - t * t * t)
            nu = 2.0
            last2 = sx * sx + sy * sy
        else:
            mu *= nu
            nu *= 2.0
            last2 = math.inf
    if status != OK:
        return nan, nan, math.sqrt(c / k), status, it
    return x + cx, y + cy, math.sqrt(c / k), status, it


@KERNELS.register()
def _solve_rows(xs, ys, d, rows, skip, lo, hi, hx, hy, max_iter, tol, buf):
    """One node over the entries ``lo:hi`` (through ``rows``, see :func:`_load_node`), scratch ``buf``."""
    k, cx, cy = _load_node(xs, ys, d, rows, skip, lo, hi, buf)
    return _solve_loaded(buf, k, cx, cy, hx, hy, max_iter, tol)


@KERNELS.register()
def solve_node(a, d, lo, hi, hx, hy, max_iter, tol):
    """One node, Eq. (3.8): classify, linear guess (or hint), damped Newton / LM.

    The node owns ``a[lo:hi]``, ``d[lo:hi]``. Returns (x, y, residual_rms, status, iterations);
    x, y are NaN unless status is OK. Bit for bit :func:`solve_node_reference`.
    """
    buf = np.empty((_COORDS + _TERMS, max(hi - lo, 0)))
    return _solve_rows(a[:, 0], a[:, 1], d, np.empty(0, np.int64), np.empty(0, np.bool_), lo, hi, hx, hy,
                       max_iter, tol, buf)


@KERNELS.register()
def _solve_nodes(j0, j1, xs, ys, d, rows, skip, offsets, hint, max_iter, tol, pos, resid, status, iters):
    """Nodes j0:j1, with one scratch array for all of them (sized to the largest)."""
    has_hint = hint.shape[0] > 0
    most = 0
    for j in range(j0, j1):
        most = max(most, offsets[j + 1] - offsets[j])
    buf = np.empty((_COORDS + _TERMS, most))
    for j in range(j0, j1):
        hx = hint[j, 0] if has_hint else math.nan
        hy = hint[j, 1] if has_hint else math.nan
        x, y, r, s, it = _solve_rows(xs, ys, d, rows, skip, offsets[j], offsets[j + 1], hx, hy, max_iter, tol, buf)
        pos[j, 0] = x
        pos[j, 1] = y
        resid[j] = r
        status[j] = s
        iters[j] = it


@KERNELS.register(nogil=True)   # GIL-free: the strips of a mission run it on several threads
def _solve_serial(xs, ys, d, rows, skip, offsets, hint, max_iter, tol, pos, resid, status, iters):
    _solve_nodes(0, offsets.shape[0] - 1, xs, ys, d, rows, skip, offsets, hint, max_iter, tol, pos, resid, status,
                 iters)


#: Nodes per task of the parallel kernel (each task allocates its scratch array once).
_NODE_GROUP = 256


@KERNELS.register(parallel=True)
def _solve_parallel(xs, ys, d, rows, skip, offsets, hint, max_iter, tol, pos, resid, status, iters):
    n = offsets.shape[0] - 1
    for g in _prange((n + _NODE_GROUP - 1) // _NODE_GROUP):
        _solve_nodes(g * _NODE_GROUP, min(n, (g + 1) * _NODE_GROUP), xs, ys, d, rows, skip, offsets, hint, max_iter,
                     tol, pos, resid, status, iters)


def trilaterate_csr(anchors: ArrayLike, ranges: ArrayLike, offsets: ArrayLike, x0: ArrayLike | None = None,
                    max_iter: int = MAX_ITER, tol: float = TOL) -> TrilaterationResult:
    """Least-squares trilateration, Eq. (3.8), of n nodes with a ragged number of ranges (CSR).

    Node j owns the entries ``offsets[j]:offsets[j + 1]`` of ``anchors`` and ``ranges``; no
    padding. One fused kernel per node (see the module docstring), parallel over nodes.

    Parameters
    ----------
    anchors : (m, 2) float
        Ground waypoints of every range, node after node.
    ranges : (m,) float
        Ground distances d_i; a non-finite range is unusable and skipped.
    offsets : (n + 1,) int
        Non-decreasing, ``offsets[0] == 0`` and ``offsets[-1] == m``.
    x0 : (n, 2) float, optional
        Side hint for collinear anchors (see :func:`trilaterate`); NaN rows give no hint.
    max_iter : int
        Iterations per node before NOT_CONVERGED. Ordinary nodes need fewer than 40 (10^6 random
        nodes: at most 34); 500 leaves room for the near-degenerate geometries an optimizing
        search finds (anchors within 10^-4 rad as seen from the node: up to ~220 iterations where
        scipy still converges). Only the nodes that need them pay for them.
    tol : float
        Converged when the next step is below ``tol`` times the node's scale (max of 1 m, the
        anchors' offsets from their mean and the ranges), or when the steps contract
        (|v| < |v_prev| / 2) and the error left after taking v, about |v|^2 / |v_prev|, is below it.

    Returns
    -------
    TrilaterationResult

    Raises
    ------
    ParameterError
        On inconsistent shapes or offsets.
    """
    a, d, off, hint = _csr_arrays(anchors, ranges, offsets, x0)
    return _solve(a[:, 0], a[:, 1], d, np.empty(0, np.int64), np.empty(0, np.bool_), off, hint, max_iter, tol)


def trilaterate_rows(xs: ArrayLike, ys: ArrayLike, ranges: ArrayLike, rows: ArrayLike, offsets: ArrayLike,
                     x0: ArrayLike | None = None, max_iter: int = MAX_ITER, tol: float = TOL,
                     skip: ArrayLike | None = None) -> TrilaterationResult:
    """:func:`trilaterate_csr` of the rows ``rows`` of columns, without gathering them.

    Node j owns the rows ``rows[offsets[j]:offsets[j + 1]]`` of ``xs``, ``ys`` (its ground
    waypoints) and ``ranges``: the result is bit for bit that of ``trilaterate_csr(column_stack([xs[rows],
    ys[rows]]), ranges[rows], offsets, x0)``, with no gathered copy (the kernel reads through ``rows``).
    Rows marked in ``skip`` are left out as an unusable (non-finite) range would be.

    Parameters
    ----------
    xs, ys, ranges : (m,) float
        Columns of the waypoints and ground distances (a non-finite range is skipped).
    rows : (r,) int
        Row indices into the columns, node after node (each in ``0 <= rows < m``).
    offsets : (n + 1,) int
        Non-decreasing, ``offsets[0] == 0`` and ``offsets[-1] == r``.
    x0 : (n, 2) float, optional
        Side hint for collinear anchors (see :func:`trilaterate`).
    max_iter : int
        Iterations per node before NOT_CONVERGED (see :func:`trilaterate_csr`).
    tol : float
        Relative step tolerance (see :func:`trilaterate_csr`).
    skip : (m,) bool, optional
        Rows to leave out (e.g. a range log's outliers), without building new offsets.

    Returns
    -------
    TrilaterationResult

    Raises
    ------
    ParameterError
        On inconsistent shapes, offsets or row indices.
    """
    x = np.ascontiguousarray(xs, dtype=np.float64)
    y = np.ascontiguousarray(ys, dtype=np.float64)
    d = np.ascontiguousarray(ranges, dtype=np.float64)
    r = np.ascontiguousarray(rows, dtype=np.int64)
    if x.ndim != 1 or y.shape != x.shape or d.shape != x.shape or r.ndim != 1:
        raise ParameterError(f"trilaterate_rows needs columns (m,) and rows (r,); got {x.shape}, {y.shape}, "
                             f"{d.shape} and {r.shape}.")
    if r.size and (r.min() < 0 or r.max() >= x.size):
        raise ParameterError("trilaterate_rows's rows must index the columns (0 <= rows < len(ranges)).")
    sk = np.empty(0, np.bool_) if skip is None else np.ascontiguousarray(skip, dtype=np.bool_)
    if skip is not None and sk.shape != x.shape:
        raise ParameterError(f"trilaterate_rows's skip must be one flag per row of the columns; got {sk.shape}.")
    off, hint = _offsets_and_hint(offsets, x0, r.size, "trilaterate_rows")
    # (an empty ``rows`` reads as "the identity" in the kernel: harmless, every node then has no entry)
    return _solve(x, y, d, r, sk, off, hint, max_iter, tol)


def _offsets_and_hint(offsets, x0, m, who):
    off = np.ascontiguousarray(offsets, dtype=np.int64)
    if off.ndim != 1 or off.size < 1 or off[0] != 0 or off[-1] != m or np.any(np.diff(off) < 0):
        raise ParameterError(f"{who}'s offsets must start at 0, never decrease and end at len(ranges).")
    n = off.size - 1
    hint = np.empty((0, 2)) if x0 is None else np.ascontiguousarray(x0, dtype=np.float64).reshape(n, 2)
    return off, hint


def _csr_arrays(anchors, ranges, offsets, x0):
    """The checked, contiguous float64 / int64 arrays of :func:`trilaterate_csr`'s arguments."""
    a = np.ascontiguousarray(anchors, dtype=np.float64)
    d = np.ascontiguousarray(ranges, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or d.shape != (a.shape[0],):
        raise ParameterError(f"trilaterate_csr needs anchors (m, 2) and ranges (m,); got {a.shape} and {d.shape}.")
    off, hint = _offsets_and_hint(offsets, x0, a.shape[0], "trilaterate_csr")
    return a, d, off, hint


def _solve(xs, ys, d, rows, skip, off, hint, max_iter, tol):
    """Run the kernel on node entries (rows of ``xs``, ``ys``, ``d`` through ``rows``, or themselves; ``skip``)."""
    n = off.size - 1
    pos = np.empty((n, 2))
    resid = np.empty(n)
    status = np.empty(n, np.int8)
    iters = np.empty(n, np.int32)
    if n:
        KERNELS.ensure()
        args = (xs, ys, d, rows, skip, off, hint, int(max_iter), float(tol), pos, resid, status, iters)
        # a strip of a mission on its own thread (serial_kernels_here) runs the serial kernel:
        # the parallel one would queue the strips behind parallel_lock()
        if n >= PARALLEL_MIN_NODES and not serial_kernels():
            with parallel_lock():
                _solve_parallel(*args)
        else:
            _solve_serial(*args)
    return TrilaterationResult(position=pos, residual=resid, status=status, iterations=iters)


def trilaterate(anchors: ArrayLike, ranges: ArrayLike, mask: ArrayLike | None = None, x0: ArrayLike | None = None,
                max_iter: int = MAX_ITER,
                tol: float = TOL) -> TrilaterationResult:
    """Batched least-squares trilateration, Eq. (3.8), on padded arrays (the fused kernel).

    For every node, the point P = (x, y) minimizing sum_i delta_i^2 subject to
    |w_i - P| + delta_i = d_i (Eq. 3.8, Sec. 3.2.2), from k >= 3 ground ranges d_i to the ground
    waypoints w_i: linear guess, then damped Newton / Levenberg-Marquardt (module docstring).

    Parameters
    ----------
    anchors : (n, k, 2) float
        Ground waypoints (a single node may be given as (k, 2)).
    ranges : (n, k) float
        Ground distances d_i (m).
    mask : (n, k) bool, optional
        Which ranges to use (default: the finite ones).
    x0 : (n, 2) float, optional
        Side hint for collinear anchors. Without it collinear anchors are reported COLLINEAR (the
        mirror alias of Fig. 3.8a). When the protocol knows on which side of the anchors' line the
        node lies (DIR: the orientation of each beam), the minimum on ``x0``'s side is the answer:
        those nodes start from ``x0`` and are solved normally.
    max_iter : int, default 500
        Iterations per node before NOT_CONVERGED (see :func:`trilaterate_csr`).
    tol : float, default 1e-10
        Relative step tolerance of the convergence test (see :func:`trilaterate_csr`).

    Returns
    -------
    TrilaterationResult
        ``position`` (n, 2) (NaN unless ``status == OK``), ``residual`` (RMS of the delta_i),
        ``status`` (``OK``, ``COLLINEAR``, ``NOT_CONVERGED``, ``TOO_FEW``) and ``iterations``.

    Raises
    ------
    ValueError
        ``anchors``, ``ranges``, ``mask`` or ``x0`` of inconsistent shapes.

    See Also
    --------
    trilaterate_reference : The same problem solved by ``scipy.optimize.least_squares``.

    Examples
    --------
    Exact ranges from three waypoints give the node back; a node on the line of collinear
    anchors' mirror alias is reported COLLINEAR unless a side hint is given:

    >>> w = np.array([[0.0, 0.0], [40.0, 0.0], [0.0, 30.0]])
    >>> d = np.hypot(*(w - [12.0, 9.0]).T)
    >>> res = trilaterate(w, d)
    >>> res.position.round(6), res.status
    (array([[12.,  9.]]), array([0], dtype=int8))
    >>> line = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    >>> d = np.hypot(*(line - [5.0, 5.0]).T)
    >>> int(trilaterate(line, d).status[0]) == COLLINEAR
    True
    >>> trilaterate(line, d, x0=[[4.0, 3.0]]).position.round(6)
    array([[5., 5.]])
    """
    a = np.asarray(anchors, float)
    d = np.asarray(ranges, float)
    if a.ndim == 2:
        a, d = a[None], d[None]
        if mask is not None:
            mask = np.asarray(mask)[None]
    n, k = d.shape
    if mask is not None:
        d = np.where(np.asarray(mask, bool).reshape(n, k), d, np.nan)   # the kernel skips NaN
    offsets = np.arange(0, n * k + 1, max(k, 1), dtype=np.int64) if k else np.zeros(n + 1, np.int64)
    return trilaterate_csr(a.reshape(n * k, 2), d.reshape(n * k), offsets, x0=x0,
                           max_iter=max_iter, tol=tol)


# --------------------------------------------------------------------------------------------
# numpy: the same algorithm, vectorized over nodes (readable reference of the kernel)
# --------------------------------------------------------------------------------------------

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
    with np.errstate(invalid="ignore"):     # a non-finite anchor makes the node COLLINEAR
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


def anchors_collinear(anchors: ArrayLike, mask: ArrayLike | None = None) -> np.ndarray:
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
    (NaN for nodes that will not be solved). Shared by the numpy solver and the scipy reference.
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


def _model(x, a, d, w):
    """Per node, as :func:`_eval_node`: (c, g, J^T J, E, t) stacked, shape (13, n)."""
    diff = x[:, None, :] - a
    rho = np.hypot(diff[..., 0], diff[..., 1])
    r = (rho - d) * w
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(rho > 0, 1.0 / rho, 0.0) * w
    ux, uy = diff[..., 0] * inv, diff[..., 1] * inv
    s = r * inv
    wx, wy = ux * inv, uy * inv
    return np.array([np.sum(v, 1) for v in (
        r * r, r * ux, r * uy, ux * ux, ux * uy, uy * uy, s * uy * uy, -s * ux * uy, s * ux * ux,
        wx * ux * ux, wx * ux * uy, wx * uy * uy, wy * uy * uy)])


def trilaterate_numpy(anchors: ArrayLike, ranges: ArrayLike, mask: ArrayLike | None = None,
                      x0: ArrayLike | None = None, max_iter: int = MAX_ITER, tol: float = TOL) -> TrilaterationResult:
    """The kernel's algorithm (module docstring) in numpy over all active nodes at once.

    Same parameters and results as :func:`trilaterate` (within rounding: this version solves in
    absolute coordinates); kept as the readable statement of the algorithm and for the tests.
    """
    a, d, w = _prepare(anchors, ranges, mask)
    n = a.shape[0]
    status, x = _classify_and_start(a, d, w, x0)
    k = np.maximum(w.sum(1), 1)
    with np.errstate(invalid="ignore"):
        mean = (a * w[..., None]).sum(1) / k[:, None]
        off = np.where(w[..., None] > 0, np.abs(a - mean[:, None, :]), 0.0).max(axis=(1, 2), initial=0.0)
    scale = np.maximum.reduce([np.ones(n), off, np.abs(d * w).max(axis=1, initial=0.0)])
    iters = np.zeros(n, np.int32)
    st = _model(x, a, d, w)
    todo = (status == OK) & np.isfinite(st[0])
    status[(status == OK) & ~todo] = NOT_CONVERGED
    mu = np.full(n, -1.0)
    nu = np.full(n, 2.0)
    last = np.full(n, np.inf)
    for _ in range(max_iter):
        idx = np.flatnonzero(todo)
        if idx.size == 0:
            break
        c, g1, g2, a11, a12, a22, e11, e12, e22, t30, t21, t12, t03 = st[:, idx]
        # exact Hessian where positive definite, else J^T J
        h11, h12, h22 = a11 + e11, a12 + e12, a22 + e22
        pd = (h11 > 0) & (h11 * h22 - h12 * h12 > 0)
        h11, h12, h22 = np.where(pd, h11, a11), np.where(pd, h12, a12), np.where(pd, h22, a22)
        m = mu[idx]
        m = np.where(m < 0, np.maximum(LM_TAU * np.maximum(h11, h22), 1e-300), m)
        vx, vy = _solve2(h11 + m, h12, h22 + m, -g1, -g2)
        vv = np.hypot(vx, vy)
        iters[idx] += 1
        small = ~(vv > tol * scale[idx])
        status[idx[small & ~np.isfinite(vx + vy)]] = NOT_CONVERGED
        todo[idx[small]] = False
        lp = last[idx]
        final = ~small & np.isfinite(lp) & (vv < 0.5 * lp) & (vv * vv <= tol * scale[idx] * lp)
        x[idx[final]] += np.stack([vx, vy], 1)[final]     # contracting: take the step and stop
        todo[idx[final]] = False
        small |= final
        # geodesic acceleration, kept while 2 |a| <= alpha |v|
        q1 = vy * vy * t30 - 2 * vx * vy * t21 + vx * vx * t12
        q2 = vy * vy * t21 - 2 * vx * vy * t12 + vx * vx * t03
        ax, ay = _solve2(h11 + m, h12, h22 + m, -q1, -q2)
        use = 2 * np.hypot(ax, ay) <= GEODESIC_ALPHA * vv
        step = np.stack([vx + np.where(use, 0.5 * ax, 0.0), vy + np.where(use, 0.5 * ay, 0.0)], 1)
        xn = x[idx] + step
        new = _model(xn, a[idx], d[idx], w[idx])
        pred = 0.5 * (m * vv * vv - (vx * g1 + vy * g2))
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = np.where(pred > 0, 0.5 * (c - new[0]) / pred, -1.0)
        acc = (gain > 0) & np.isfinite(new[0]) & ~small
        x[idx[acc]] = xn[acc]
        st[:, idx[acc]] = new[:, acc]
        t = 2.0 * gain - 1.0
        mu[idx] = np.where(acc, m * np.maximum(1.0 / 3.0, 1.0 - t * t * t), m * nu[idx])
        nu[idx] = np.where(acc, 2.0, nu[idx] * 2.0)
        last[idx] = np.where(acc, np.hypot(step[:, 0], step[:, 1]), np.inf)
    status[todo] = NOT_CONVERGED
    resid = np.sqrt(st[0] / k)
    resid[(status == COLLINEAR) | (status == TOO_FEW)] = np.nan
    x[status != OK] = np.nan
    return TrilaterationResult(position=x, residual=resid, status=status, iterations=iters)


def trilaterate_reference(anchors: ArrayLike, ranges: ArrayLike, mask: ArrayLike | None = None,
                          x0: ArrayLike | None = None) -> TrilaterationResult:
    """One node at a time with ``scipy.optimize.least_squares`` (the oracle for :func:`trilaterate`).

    Starts from the same linear guess (or the side hint ``x0`` for collinear anchors), so both
    converge to the same local minimum of Eq. (3.8). A node on which MINPACK's Levenberg-Marquardt
    stops without meeting a convergence test (``success`` false) is NOT_CONVERGED.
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
        # the residual closure is called only inside this iteration, so its loop variables are current
        sol = least_squares(lambda p: np.hypot(*(p - ai).T) - di,  # noqa: B023
                            starts[i], method="lm", xtol=1e-14, ftol=1e-14)
        resid[i] = np.sqrt(np.mean(sol.fun ** 2))
        iters[i] = sol.nfev
        if sol.success:
            pos[i] = sol.x
        else:
            status[i] = NOT_CONVERGED
    return TrilaterationResult(position=pos, residual=resid, status=status, iterations=iters)


# --------------------------------------------------------------------------------------------
# the previous fused kernel: one pass over a node's rows per evaluation (the oracle of the above)
# --------------------------------------------------------------------------------------------

@REFERENCE_KERNELS.register()
def _eval_node_reference(a, d, lo, hi, cx, cy, x, y):
    """The oracle of :func:`_eval_node`: the same sums, in one pass over the rows ``lo:hi``.

    With r_i = rho_i - d_i, rho_i = |P - w_i|, u_i = (P - w_i) / rho_i and u_i^perp its normal:
    c = sum r_i^2; g = J^T r = sum r_i u_i; J^T J = sum u_i u_i^T; the residual curvature
    E = sum_i (r_i / rho_i) u_i^perp u_i^perp^T (grad^2 rho_i = u^perp u^perp^T / rho_i, so the exact
    Hessian of F is J^T J + E); and the third moments t_pq = sum_i u_x^p u_y^q / rho_i (p + q = 3),
    from which J^T r''_v = sum_i u_i (u_i^perp . v)^2 / rho_i (the residuals' second derivative
    along a step v, for the geodesic acceleration) follows for any v without another pass.
    """
    c = g1 = g2 = a11 = a12 = a22 = e11 = e12 = e22 = t30 = t21 = t12 = t03 = 0.0
    for i in range(lo, hi):
        di = d[i]
        if not math.isfinite(di):
            continue
        dx = x - (a[i, 0] - cx)
        dy = y - (a[i, 1] - cy)
        rho = math.sqrt(dx * dx + dy * dy)
        r = rho - di
        c += r * r
        if rho > 0.0:   # at an anchor rho is not differentiable: no gradient from it (as numpy)
            inv = 1.0 / rho
            ux = dx * inv
            uy = dy * inv
            g1 += r * ux
            g2 += r * uy
            a11 += ux * ux
            a12 += ux * uy
            a22 += uy * uy
            s = r * inv
            e11 += s * uy * uy
            e12 -= s * ux * uy
            e22 += s * ux * ux
            wx = ux * inv
            wy = uy * inv
            t30 += wx * ux * ux
            t21 += wx * ux * uy
            t12 += wx * uy * uy
            t03 += wy * uy * uy
    return c, g1, g2, a11, a12, a22, e11, e12, e22, t30, t21, t12, t03


@REFERENCE_KERNELS.register()
def solve_node_reference(a, d, lo, hi, hx, hy, max_iter, tol):
    """The oracle of :func:`solve_node` (one pass over the rows per evaluation), kept for the tests.

    Returns (x, y, residual_rms, status, iterations); x, y are NaN unless status is OK.
    """
    nan = math.nan
    # -- usable ranges and the anchors' mean
    k = 0
    cx = cy = 0.0
    for i in range(lo, hi):
        if math.isfinite(d[i]):
            k += 1
            cx += a[i, 0]
            cy += a[i, 1]
    if k < 3:
        return nan, nan, nan, TOO_FEW, 0
    cx /= k
    cy /= k
    # -- scatter matrix (collinearity) and the linear guess's normal equations, centred
    sxx = syy = sxy = sq = qx = qy = sax = say = 0.0
    scale = 1.0
    for i in range(lo, hi):
        di = d[i]
        if not math.isfinite(di):
            continue
        ux = a[i, 0] - cx
        uy = a[i, 1] - cy
        sxx += ux * ux
        syy += uy * uy
        sxy += ux * uy
        q = ux * ux + uy * uy - di * di
        sq += q
        qx += ux * q
        qy += uy * q
        sax += ux
        say += uy
        scale = max(scale, abs(ux), abs(uy), abs(di))
    tr = sxx + syy
    disc = math.sqrt(max((sxx - syy) ** 2 + 4.0 * sxy * sxy, 0.0))
    lmax = 0.5 * (tr + disc)
    lmin = 0.5 * (tr - disc)
    ratio = math.sqrt(max(lmin, 0.0) / lmax) if lmax > 0.0 else nan
    if not ratio > COLLINEAR_TOL:
        if not (math.isfinite(hx) and math.isfinite(hy)):
            return nan, nan, nan, COLLINEAR, 0
        x = hx - cx
        y = hy - cy
    else:
        # 2 (w_i - w_bar) . x = q_i - q_bar  =>  S x = (sum u_i q_i - q_bar sum u_i) / 2
        qbar = sq / k
        b1 = 0.5 * (qx - qbar * sax)
        b2 = 0.5 * (qy - qbar * say)
        det = sxx * syy - sxy * sxy
        x = (syy * b1 - sxy * b2) / det
        y = (sxx * b2 - sxy * b1) / det
    # -- damped Newton / Levenberg-Marquardt, Nielsen's damping, geodesic acceleration
    c, g1, g2, a11, a12, a22, e11, e12, e22, t30, t21, t12, t03 = _eval_node_reference(a, d, lo, hi, cx, cy, x, y)
    if not math.isfinite(c):
        return nan, nan, nan, NOT_CONVERGED, 0
    mu = -1.0
    nu = 2.0
    it = 0
    status = NOT_CONVERGED
    last2 = math.inf                                # squared length of the last accepted step
    tol2 = (tol * scale) ** 2
    while it < max_iter:
        it += 1
        # exact Hessian when positive definite, else Gauss-Newton's J^T J
        h11 = a11 + e11
        h12 = a12 + e12
        h22 = a22 + e22
        if not (h11 > 0.0 and h11 * h22 - h12 * h12 > 0.0):
            h11, h12, h22 = a11, a12, a22
        if mu < 0.0:
            mu = max(LM_TAU * max(h11, h22), 1e-300)
        b11 = h11 + mu
        b22 = h22 + mu
        idet = 1.0 / (b11 * b22 - h12 * h12)        # one division for both solves below
        vx = -(b22 * g1 - h12 * g2) * idet          # the damped Newton step ("velocity")
        vy = -(b11 * g2 - h12 * g1) * idet
        vv2 = vx * vx + vy * vy                     # squared lengths: no sqrt on the chain
        if not (vv2 > tol2):                        # small (or NaN) step: done
            status = OK if math.isfinite(vx + vy) else NOT_CONVERGED
            break
        if last2 < math.inf and vv2 < 0.25 * last2 and vv2 * vv2 <= tol2 * last2:
            # contracting steps: what remains after this one is about |v|^2 / |v_prev| (exact
            # for linear convergence, an overestimate for quadratic), below tol: take it, stop
            x += vx
            y += vy
            status = OK
            break
        # geodesic acceleration (Transtrum & Sethna 2012): bend the step along a curved valley
        q1 = vy * vy * t30 - 2.0 * vx * vy * t21 + vx * vx * t12      # J^T r''_v
        q2 = vy * vy * t21 - 2.0 * vx * vy * t12 + vx * vx * t03
        ax = -(b22 * q1 - h12 * q2) * idet
        ay = -(b11 * q2 - h12 * q1) * idet
        sx, sy = vx, vy
        if 4.0 * (ax * ax + ay * ay) <= GEODESIC_ALPHA * GEODESIC_ALPHA * vv2:
            sx += 0.5 * ax
            sy += 0.5 * ay
        cn, n1, n2, m11, m12, m22, f11, f12, f22, u30, u21, u12, u03 = \
            _eval_node_reference(a, d, lo, hi, cx, cy, x + sx, y + sy)
        # gain ratio: actual reduction of F = c/2 over the model's, L(0) - L(v) = v.(mu v - g)/2
        pred = 0.5 * (mu * vv2 - (vx * g1 + vy * g2))
        gain = 0.5 * (c - cn) / pred if pred > 0.0 else -1.0
        if gain > 0.0 and math.isfinite(cn):
            x, y, c = x + sx, y + sy, cn
            g1, g2, a11, a12, a22, e11, e12, e22 = n1, n2, m11, m12, m22, f11, f12, f22
            t30, t21, t12, t03 = u30, u21, u12, u03
            t = 2.0 * gain - 1.0
            mu *= max(1.0 / 3.0, 1.0 - t * t * t)
            nu = 2.0
            last2 = sx * sx + sy * sy
        else:
            mu *= nu
            nu *= 2.0
            last2 = math.inf
    if status != OK:
        return nan, nan, math.sqrt(c / k), status, it
    return x + cx, y + cy, math.sqrt(c / k), status, it


@REFERENCE_KERNELS.register()
def _solve_serial_reference(a, d, offsets, hint, max_iter, tol, pos, resid, status, iters):
    has_hint = hint.shape[0] > 0
    for j in range(offsets.shape[0] - 1):
        hx = hint[j, 0] if has_hint else math.nan
        hy = hint[j, 1] if has_hint else math.nan
        x, y, r, s, it = solve_node_reference(a, d, offsets[j], offsets[j + 1], hx, hy, max_iter, tol)
        pos[j, 0] = x
        pos[j, 1] = y
        resid[j] = r
        status[j] = s
        iters[j] = it


def trilaterate_csr_reference(anchors: ArrayLike, ranges: ArrayLike, offsets: ArrayLike,
                              x0: ArrayLike | None = None, max_iter: int = MAX_ITER,
                              tol: float = TOL) -> TrilaterationResult:
    """:func:`trilaterate_csr` with the previous kernel (:func:`solve_node_reference`), serial: its oracle."""
    a, d, off, hint = _csr_arrays(anchors, ranges, offsets, x0)
    n = off.size - 1
    pos, resid, status, iters = np.empty((n, 2)), np.empty(n), np.empty(n, np.int8), np.empty(n, np.int32)
    if n:
        REFERENCE_KERNELS.ensure()
        _solve_serial_reference(a, d, off, hint, int(max_iter), float(tol), pos, resid, status, iters)
    return TrilaterationResult(position=pos, residual=resid, status=status, iterations=iters)
