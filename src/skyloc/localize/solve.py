"""Per-node localization of a range log with a certified error bound (Eq. 3.8, Sec. 3.2.2, ch. 5).

For every node of the log (docs/decisions/localize.md has the why of each step):

1. ground distances d_i = sqrt(s'^2 - z^2) and the exact annulus [L_i, U_i] of each range
   (:func:`~skyloc.localize.certify.annulus_bounds`, the exact form of Eq. 3.6);
2. the least-squares position of Eq. (3.8) over all its ranges (a DIR log's orientations give
   the side of collinear waypoints, as in the DIR protocol);
3. a certifying set S of at most 12 well spread ranges; the consensus over S finds the fewest
   ranges whose lower bound must go (NLOS outliers) -- a non-unique answer, no point inside
   every upper bound, or fewer than 3 consistent ranges make the node INCONSISTENT (no position);
4. ranges outside S that the certified bound proves too long are outliers too; one proved too
   short (which no NLOS explains) makes the node INCONSISTENT;
5. the least-squares position again without the outliers, and its **certified bound**: the
   farthest point from it of the region of S tolerating one more undetected outlier;
6. the waypoint triple of S with the smallest Eq. (3.9) value (E_d of Eq. 3.6 at the triple's
   ground distances, beta_min at the estimate), reported beside the bound;
7. with ``secure``: the verifiable-multilateration verdict of ch. 5 on S.

:func:`localize_records` does this batched over the nodes of an array of records;
:func:`localize_log` streams a CSV log (bounded memory: rows are kept per bucket of nodes, in
memory when the log fits or in files, :mod:`~skyloc.localize._buckets`; buckets are solved one at a
time per worker process); :func:`localize_reference` is the
slow exact oracle (one node at a time, the consensus and bound over *all* its ranges, scipy least
squares).
"""

from __future__ import annotations

import bisect
import ctypes
import functools
import gc
import itertools
import math
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
from numba import njit

from .._validate import check_int, check_nonnegative, check_positive
from ..exceptions import CheckFailedError, ParameterError
from ..model.errors import ground_error_combined
from ..model.geometry import beta_min as _beta_min
from ..model.kernels import serial_kernels_here
from ..model.trilateration import COLLINEAR, NOT_CONVERGED, OK, trilaterate, trilaterate_reference
from ..reasons import Reason
from ._buckets import Buckets as _Buckets
from ._buckets import in_memory_rows
from ._buckets import load_bucket as _load_bucket
from .certify import (
    RegionMemo,
    _line_angle,
    _triple_beta_min,
    annulus_bounds,
    best_triple_kernel,
    region_check,
    region_reference,
)
from .outliers import N_BINS, provably_long, select_certifying_rows
from .rangelog import (
    RECORD_DTYPE,
    BadRow,
    RecordPool,
    bad_rows_error,
    find_duplicates,
    take_records,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..field.geodesy import LocalFrame
    from ..model.trilateration import TrilaterationResult
    from ..secure.threat import ThreatModel

__all__ = ["LocalizeOptions", "LocalizeResult", "check_bounds", "implied_d_min", "localize_log",
           "localize_records", "localize_reference", "node_heights", "solve_least_squares"]

#: Relative tolerance of the region's constraints (0.15 mm at 150 m: the log's rounding).
TAU = 1e-6
#: Ranges of the first estimate (picks the certifying sets only).
START_RANGES = 32


class _NodeNames(Protocol):
    """Node names indexed by node id: the log's list, or one bucket's strided view of it (``_Strided``)."""

    def __getitem__(self, i: int, /) -> str: ...


@dataclass(frozen=True)
class LocalizeOptions:
    """Error model and rules of :func:`localize_log` (CLI options in brackets).

    The defaults are the field model of :data:`skyloc.secure.threat.FIELD`, safe for a user who
    knows nothing more (docs/decisions/localize.md, Sec. 7): eps_s = 0.1 m, a drone within 1 m
    (GPS) and 1 m (barometer) of its logged position, node antennas anywhere from the ground to 2 m.

    eps_s, gamma_d, gamma_h : instrumental, rolling, altitude precision (m), Sec. 3.2
        [--eps-s, --gamma-d, --gamma-h]; eps_s > 0. A log's ``gamma_d`` / ``gamma_h`` columns,
        where a row has them, replace gamma_d / gamma_h for that row.
    node_height_max : a_max (m), a node's antenna is anywhere in [0, a_max] above the ground
        [--node-height-max]; it widens every range's annulus (:func:`~skyloc.localize.certify.annulus_bounds`)
        and is the secure verdict's z_max.
    precision : required eps_L (m) or None [--precision]: flags nodes whose bound exceeds it and
        triples with a ground distance below the d_min it implies (Eq. 3.9 at beta_min = 60 deg).
    secure : add the ch. 5 verdict [--secure]; ``error_bound`` is its tolerated displacement (None:
        :func:`skyloc.secure.threat.default_error_bound` of the model, 5 m in the field); the
        threat model is the user's eps_s, gamma_d, gamma_h with ``node_height_max`` (z_max) and
        ``distance_reduction`` (delta_r) (:class:`skyloc.secure.threat.ThreatModel`; defaults: the
        field preset's, a field user is safe with). An accepted node's reported position is the
        centre the verdict certifies.
    ground : per-node ground heights over relief (:class:`skyloc.localize.terrain.NodeGround`, ``localize
        --dem``) or None (flat ground at the take-off, the log's z datum): each node's antenna is then
        anywhere from the lowest ground the node may stand on to node_height_max above the highest
        (:func:`node_heights`); the same node-height term of the bound, widened by the relief.
    tolerate : undetected outliers among the certifying ranges the bound survives (default 1).
    per_bin, off_line : certifying ranges per direction bin (12 bins) and added off the principal
        line of those: |S| <= 12 per_bin + off_line (:func:`~skyloc.localize.outliers.select_certifying`).
    """

    eps_s: float = 0.10
    gamma_d: float = 1.0
    gamma_h: float = 1.0
    precision: float | None = None
    secure: bool = False
    error_bound: float | None = None
    node_height_max: float = 2.0
    distance_reduction: float = 0.30
    tolerate: int = 1
    per_bin: int = 1
    off_line: int = 4
    passes: int = 2
    ground: Any = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        where = "skyloc localize"
        if not (math.isfinite(self.eps_s) and self.eps_s > 0):
            raise ParameterError(f"--eps-s must be > 0 (m): a range is never exact, and eps_s = 0 bounds every "
                                 f"node to a point no noisy log reaches. Got {self.eps_s!r}; the thesis's "
                                 "radios give 0.1.")
        check_nonnegative("gamma_d", self.gamma_d, where)
        check_nonnegative("gamma_h", self.gamma_h, where)
        if self.error_bound is not None:
            check_positive("error_bound", self.error_bound, where)
        check_int("tolerate", self.tolerate, where, 0)
        check_int("per_bin", self.per_bin, where, 1)
        check_int("passes", self.passes, where, 1)
        check_int("off_line", self.off_line, where, 0)
        if N_BINS * self.per_bin + self.off_line > 62:
            raise ParameterError("skyloc localize: 12 per_bin + off_line must be <= 62 (bits of a mask).")
        if self.precision is not None:
            check_positive("precision", self.precision, where)
            floor = 2.0 * (self.eps_s + self.gamma_d)
            if not self.precision > floor:
                raise ParameterError(
                    f"--precision {self.precision:g} m is not above 2 (eps_s + gamma_d) = {floor:g} m, "
                    "the best Eq. (3.9) allows at any distance (beta_min = 60 deg): ask for a coarser precision, "
                    "or give your drone's --gamma-d (default 1 m, the field model).")
        check_nonnegative("node_height_max", self.node_height_max, where)
        check_nonnegative("distance_reduction", self.distance_reduction, where)

    def threat_model(self, gamma_d: float | None = None, gamma_h: float | None = None,
                     node_height_max: float | None = None) -> ThreatModel:
        """The threat model of the --secure verdict (module docstring of skyloc.secure.threat).

        ``gamma_d``, ``gamma_h`` replace the options' (the largest per-row value of a group of nodes),
        ``node_height_max`` the antenna's (over relief: the antenna above the local ground plus the
        relief the DEM allows under the node, :func:`node_heights`).
        Named ``"field"`` when it equals :data:`~skyloc.secure.threat.FIELD`.
        """
        from ..secure.threat import FIELD

        a = self.node_height_max if node_height_max is None else float(node_height_max)
        return FIELD.replace(eps_s=self.eps_s, node_height_max=a,
                             gamma_d=self.gamma_d if gamma_d is None else float(gamma_d),
                             gamma_h=self.gamma_h if gamma_h is None else float(gamma_h),
                             distance_reduction=self.distance_reduction,
                             terrain=None if self.ground is None else self.ground.statement)

    @property
    def secure_error_bound(self) -> float:
        """The --secure error bound: the option, else the threat model's default (5 m in the field)."""
        from ..secure.threat import default_error_bound

        return default_error_bound(self.threat_model()) if self.error_bound is None else float(self.error_bound)

    def assumptions(self) -> dict:
        """The error model every certified bound rests on (the ``assumptions`` block of ``--json``)."""
        a = self.node_height_max
        field = (self.eps_s, self.gamma_d, self.gamma_h, a) == (0.10, 1.0, 1.0, 2.0)
        out: dict[str, Any] = {
            "error_model": "field" if field else "custom",
            "parameters": {"eps_s": self.eps_s, "gamma_d": self.gamma_d, "gamma_h": self.gamma_h,
                           "node_height_max": a, "tolerate": self.tolerate},
            "per_row_precision": "a row's gamma_d / gamma_h columns, where present, replace --gamma-d / --gamma-h "
                                 "for that row",
            "world": [
                f"every direct range errs by at most eps_s = {self.eps_s:g} m (Sec. 3.2)",
                f"the drone is within gamma_d = {self.gamma_d:g} m horizontally and gamma_h = {self.gamma_h:g} m "
                "vertically of its logged position (Fig. 3.2)",
                f"a node's antenna is anywhere from the ground to node_height_max = {a:g} m above it",
                "terrain: " + (self.ground.statement if self.ground is not None else
                               _flat_statement() + " (the log's z is the drone's height above it)"),
                "a non-line-of-sight range is only longer than the direct one (the first UWB path is the shortest)",
                f"at most {self.tolerate} undetected non-line-of-sight range(s) among a node's certifying ranges",
                "the node does not move during the flight",
            ],
            "guarantee": "each localized node's true ground position is within bound_m of the printed x, y "
                         "whenever the world stays within these parameters",
        }
        if self.secure:
            out["secure"] = self.threat_model().assumptions()
            out["secure"]["error_bound_m"] = self.secure_error_bound
        return out


def _flat_statement() -> str:
    from ..field.terrain import FLAT_STATEMENT

    return FLAT_STATEMENT


def node_heights(rec: np.ndarray, opts: LocalizeOptions, node_names: _NodeNames | None = None
                 ) -> tuple[np.ndarray, float | np.ndarray]:
    """Per row: the logged z above the lowest ground its node may stand on, and the antenna's highest point.

    Flat ground (``opts.ground`` None): ``rec["z"]`` and ``opts.node_height_max``, unchanged. Over
    relief: the node's ground lies in [lo, lo + span] (relative to the log's z datum, the take-off),
    so its antenna is anywhere in [lo, lo + span + a_max]; the vertical difference of Sec. 3.2 is the
    flat one with z - lo and the node height a_max + span (:func:`~skyloc.localize.certify.vertical_range`).
    """
    if opts.ground is None:
        return rec["z"], opts.node_height_max
    lo, span = opts.ground.rows(rec["node"], node_names)
    return rec["z"] - lo, opts.node_height_max + span


def implied_d_min(precision: float, h: ArrayLike, eps_s: float, gamma_d: float = 0.0, gamma_h: float = 0.0
                  ) -> np.ndarray:
    """Smallest ground distance d with E_d(d) / sin(30 deg) <= precision (Eqs. 3.6, 3.9), per altitude h.

    E_d of Eq. (3.6) decreases in d, so bisection on [1e-9, 1e7] m finds it; +inf where no d does.
    """
    h = np.asarray(h, float)
    target = precision * math.sin(math.pi / 6)
    lo = np.full(h.shape, 1e-9)
    hi = np.full(h.shape, 1e7)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = ground_error_combined(hi, h, eps_s, gamma_d, gamma_h) <= target
        for _ in range(80):
            mid = np.sqrt(lo * hi)
            good = ground_error_combined(mid, h, eps_s, gamma_d, gamma_h) <= target
            hi = np.where(good, mid, hi)
            lo = np.where(good, lo, mid)
    return np.where(reach, hi, np.inf)


# ---------------------------------------------------------------------------------------------
# least squares over ragged groups

def solve_least_squares(wx: np.ndarray, wy: np.ndarray, ground: np.ndarray, offsets: ArrayLike, x0: np.ndarray,
                        max_batch: int = 2_000_000, rows: np.ndarray | None = None, skip: np.ndarray | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (3.8) for each node over its ranges ``offsets[j]:offsets[j+1]`` (CSR).

    With ``rows``, node j's ranges are the rows ``rows[offsets[j]:offsets[j+1]]`` of the columns
    ``wx``, ``wy``, ``ground`` (same results as passing ``wx[rows]``, ... without ``rows``, with no
    gathered copy: the fused kernel reads through them); rows marked in ``skip`` (one flag per row of
    the columns) are left out, as a non-finite range.

    With ``skyloc.model.trilateration.trilaterate_rows`` (the fused kernel) when it is installed;
    otherwise nodes are sorted by their number of ranges and solved in batches padded to the batch's
    largest count with :func:`~skyloc.model.trilateration.trilaterate` (at most ``max_batch``
    padded entries each), so padding wastes little and memory stays bounded.

    Returns (position (n, 2), status (n,), residual RMS (n,)).
    """
    offsets = np.asarray(offsets, np.int64)
    fused: Callable[..., TrilaterationResult] | None
    try:  # the fused CSR kernel of skyloc.model.trilateration, where installed (no padding at all)
        from ..model.trilateration import trilaterate_rows as fused
    except ImportError:
        fused = None
    if rows is None:
        rows = np.arange(len(ground), dtype=np.int64)
    if fused is not None:
        res = fused(wx, wy, ground, rows, offsets, x0=x0, skip=skip)
        return res.position, res.status, res.residual
    if skip is not None:
        ground = np.where(skip, np.nan, ground)
    wx, wy, ground = wx[rows], wy[rows], ground[rows]
    k = np.diff(offsets)
    n = len(k)
    pos = np.full((n, 2), np.nan)
    status = np.full(n, OK, np.int8)
    resid = np.full(n, np.nan)
    order = np.argsort(k, kind="stable")
    i = 0
    while i < n:
        kmax = max(int(k[order[min(n - 1, i + max(1, max_batch // max(int(k[order[i]]), 1)) - 1)]]), 1)
        count = max(1, max_batch // kmax)
        idx = order[i:i + count]
        kmax = max(int(k[idx].max()), 1)
        cols = np.arange(kmax)
        mask = cols[None, :] < k[idx][:, None]
        rows = np.where(mask, offsets[idx][:, None] + cols[None, :], 0)
        anchors = np.stack([wx[rows], wy[rows]], axis=-1)
        res = trilaterate(anchors, np.where(mask, ground[rows], np.nan), mask=mask, x0=x0[idx])
        pos[idx], status[idx], resid[idx] = res.position, res.status, res.residual
        i += count
    return pos, status, resid


def _sided_hint(node_of, n, wx, wy, ground, orientation):
    """Mean of w_i + d_i (cos psi_i, sin psi_i) over a node's oriented ranges (NaN if none)."""
    o = orientation >= 0
    if not o.any():  # an OMNI log: no oriented range, no hint (and no trigonometry over every row)
        return np.full((n, 2), np.nan)
    psi = orientation.astype(float) * (math.pi / 3)
    px = np.where(o, wx + ground * np.cos(psi), 0.0)
    py = np.where(o, wy + ground * np.sin(psi), 0.0)
    cnt = np.bincount(node_of, weights=o.astype(float), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        hint = np.column_stack([np.bincount(node_of, px, n), np.bincount(node_of, py, n)]) / cnt[:, None]
    hint[cnt == 0] = np.nan
    return hint


# ---------------------------------------------------------------------------------------------
# the certifying triple (Eq. 3.9)

_TRIPLES_CACHE: dict[int, np.ndarray] = {}


def best_triples(ref, sel, keep, wx, wy, z, opts: LocalizeOptions, gd=None, gh=None):
    """Per node the triple of kept certifying ranges with the smallest Eq. (3.9) value at ``ref``.

    Returns (rows (n, 3) range indices or -1, beta_min (n,), d_min (n,), eq39 (n,), E_d max (n,)).
    One numba loop per node (:func:`_best_triple_fused`): the distances and E_d (Eq. 3.6) of its
    kept certifying ranges, then the search of
    :func:`~skyloc.localize.certify.best_triple_kernel` skipping the triples that cannot win.
    :func:`best_triples_numpy` (numpy E_d and that kernel) is compared with it bit for bit;
    :func:`best_triples_reference` (every triple in numpy) is the oracle of both.
    """
    m = len(wx)
    g_d = np.full(1, float(opts.gamma_d)) if gd is None else np.ascontiguousarray(np.broadcast_to(gd, (m,)), float)
    g_h = np.full(1, float(opts.gamma_h)) if gh is None else np.ascontiguousarray(np.broadcast_to(gh, (m,)), float)
    cols, beta, val, dmin, edmax = _best_triple_fused(
        np.ascontiguousarray(ref, float), np.ascontiguousarray(sel), np.ascontiguousarray(keep), wx, wy,
        np.ascontiguousarray(z, float), g_d, g_h, float(opts.eps_s))
    has = cols[:, 0] >= 0
    r = np.where(has[:, None], np.take_along_axis(np.where(sel >= 0, sel, 0), np.maximum(cols, 0), 1), -1)
    return r, np.where(has, beta, np.nan), np.where(has, dmin, np.nan), val, np.where(has, edmax, np.nan)


def best_triples_numpy(ref, sel, keep, wx, wy, z, opts: LocalizeOptions, gd=None, gh=None):
    """:func:`best_triples` in numpy and :func:`~skyloc.localize.certify.best_triple_kernel` (its reference).

    E_d by :func:`~skyloc.model.errors.ground_error_combined` at the kept certifying ranges; the
    fused loop of :func:`best_triples` equals it bit for bit (tests).
    """
    n = len(sel)
    safe = np.where(sel >= 0, sel, 0)
    rows = sel[keep]
    owner = np.broadcast_to(np.arange(n)[:, None], sel.shape)[keep]
    dist_all = np.full(len(wx), np.nan)
    ed = np.full(len(wx), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.hypot(wx[rows] - ref[owner, 0], wy[rows] - ref[owner, 1])
        dist_all[rows] = dist
        e = ground_error_combined(dist, z[rows], opts.eps_s, _at(gd, opts.gamma_d, rows, z.shape),
                                  _at(gh, opts.gamma_h, rows, z.shape))
    ed[rows] = np.where(np.isfinite(e), e, np.inf)
    cols, beta, val = best_triple_kernel(np.ascontiguousarray(ref, float), np.ascontiguousarray(sel),
                                         np.ascontiguousarray(keep), wx, wy, ed)
    has = cols[:, 0] >= 0
    r = np.where(has[:, None], np.take_along_axis(safe, np.maximum(cols, 0), 1), -1)
    rr = np.maximum(r, 0)
    dmin = np.where(has, dist_all[rr].min(1), np.nan)
    edmax = np.where(has, ed[rr].max(1), np.nan)
    return r, np.where(has, beta, np.nan), dmin, val, edmax


def _at(g, default: float, rows: np.ndarray, shape: tuple) -> float | np.ndarray:
    """A per-row precision (or None: the option ``default``) at ``rows``."""
    return default if g is None else np.broadcast_to(np.asarray(g, float), shape)[rows]


@njit(cache=True, inline="always")
def _ground_error(d, h, eps_s, gamma_d, gamma_h):
    """Eq. (3.6) as :func:`~skyloc.model.errors.ground_error_combined` computes it (same operations, same order)."""
    if d > 0:
        r = h / d
        ratio = r * r
    else:
        ratio = math.inf if h > 0 else 0.0
    return abs(gamma_d) + abs(gamma_h) * h / d + abs(eps_s) * math.sqrt(1.0 + ratio)


@njit(cache=True, error_model="numpy")
def _best_triple_fused(ref, sel, keep, wx, wy, z, gdc, ghc, eps_s):
    """Per node: its kept ranges' distances and E_d, then the best triple, skipping triples that cannot win.

    The search is :func:`~skyloc.localize.certify.best_triple_kernel`'s (its oracle): a triple's
    beta_min is at most 60 deg (its three angles sum to 180) and at most the angle between any two
    of its lines, and sin(x) <= x, so its Eq. (3.9) value E_d / sin(beta_min / 2) is at least
    2 E_d and at least 2 E_d / beta_min: a pair (or triple) whose lower bound already reaches the
    best value so far can only tie or lose, and the oracle keeps the first strict minimum. Same
    visiting order, same arithmetic where evaluated, so the same result; the margins (1e-9
    relative, 1e-12 rad) cover the rounding of the computed angles and sine. ``gdc``, ``ghc``: one
    value per range or a single one. Returns (columns (n, 3) or -1, beta_min, value, d_min, E_d max).
    """
    n, s = sel.shape
    sd = 1 if gdc.shape[0] == wx.shape[0] else 0
    sh = 1 if ghc.shape[0] == wx.shape[0] else 0
    cols = np.full((n, 3), -1, np.int64)
    beta = np.full(n, np.nan)
    val = np.full(n, np.inf)
    dmin = np.full(n, np.nan)
    edmax = np.full(n, np.nan)
    th = np.empty(s)
    ed = np.empty(s)
    dist = np.empty(s)
    shrink = 1.0 - 1e-9
    for j in range(n):
        px, py = ref[j, 0], ref[j, 1]
        for a in range(s):
            if keep[j, a]:
                r = sel[j, a]
                th[a] = _line_angle(wx[r] - px, wy[r] - py)
                d = math.hypot(wx[r] - px, wy[r] - py)  # np.hypot is libm's hypot, as math.hypot here
                e = _ground_error(d, z[r], eps_s, gdc[r * sd], ghc[r * sh])
                dist[a] = d
                ed[a] = e if abs(e) < math.inf else math.inf  # np.isfinite, else +inf
        for a in range(s):
            if not keep[j, a] or th[a] != th[a]:
                continue
            ea = ed[a]
            if 2.0 * ea * shrink >= val[j]:
                continue
            for b in range(a + 1, s):
                if not keep[j, b] or th[b] != th[b]:
                    continue
                eab = max(ea, ed[b])
                gap = abs(th[a] - th[b])
                gap = min(gap, math.pi - gap)  # beta_min of a triple with a and b is at most this
                if 2.0 * eab * shrink >= val[j] * (gap + 1e-12):
                    continue
                for c in range(b + 1, s):
                    if not keep[j, c] or th[c] != th[c]:
                        continue
                    e = max(ed[a], ed[b], ed[c])
                    if 2.0 * e * shrink >= val[j]:
                        continue
                    bmin = _triple_beta_min(th[a], th[b], th[c])
                    if bmin <= 1e-9:
                        continue
                    if 2.0 * e * shrink >= val[j] * bmin:
                        continue
                    v = e / math.sin(bmin / 2.0)
                    if v < val[j]:
                        val[j] = v
                        beta[j] = bmin
                        cols[j, 0], cols[j, 1], cols[j, 2] = a, b, c
        if cols[j, 0] >= 0:
            a, b, c = cols[j, 0], cols[j, 1], cols[j, 2]
            dmin[j] = _np_min(_np_min(dist[a], dist[b]), dist[c])
            edmax[j] = max(ed[a], ed[b], ed[c])
    return cols, beta, val, dmin, edmax


def best_triples_reference(ref, sel, keep, wx, wy, z, opts: LocalizeOptions, chunk: int = 2000, gd=None, gh=None):
    """Per node the triple of kept certifying ranges with the smallest Eq. (3.9) value at ``ref``.

    Numpy over every triple, with :func:`skyloc.model.geometry.beta_min`: the oracle.

    Returns (rows (n, 3) range indices or -1, beta_min (n,), d_min (n,), eq39 (n,), E_d max (n,)).
    """
    n, s = sel.shape
    combos = _TRIPLES_CACHE.setdefault(s, np.array(list(itertools.combinations(range(s), 3)), np.int64).reshape(-1, 3))
    rows = np.full((n, 3), -1, np.int64)
    beta = np.full(n, np.nan)
    dmin = np.full(n, np.nan)
    eq39 = np.full(n, np.inf)
    edmax = np.full(n, np.nan)
    for lo in range(0, n, chunk):
        sl = slice(lo, min(n, lo + chunk))
        sub, kp, p = sel[sl], keep[sl], ref[sl]
        m = len(sub)
        c = sub[:, combos]                                  # (m, T, 3)
        valid = kp[:, combos].all(-1) & (c >= 0).all(-1)
        ci = np.where(c >= 0, c, 0)
        w = np.stack([wx[ci], wy[ci]], -1)                  # (m, T, 3, 2)
        pp = np.broadcast_to(p[:, None, :], (m, len(combos), 2)).reshape(-1, 2)
        with np.errstate(invalid="ignore"):
            b = _beta_min(pp, w.reshape(-1, 3, 2)).reshape(m, -1)
        dist = np.hypot(w[..., 0] - p[:, None, None, 0], w[..., 1] - p[:, None, None, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            ed = ground_error_combined(dist, z[ci], opts.eps_s,
                                       opts.gamma_d if gd is None else np.broadcast_to(gd, z.shape)[ci],
                                       opts.gamma_h if gh is None else np.broadcast_to(gh, z.shape)[ci]).max(-1)
            val = np.where(valid & (b > 1e-9) & np.isfinite(ed), ed / np.sin(b / 2), np.inf)
        j = np.argmin(val, axis=1)
        r = np.arange(m)
        has = np.isfinite(val[r, j])
        rows[sl] = np.where(has[:, None], c[r, j], -1)
        beta[sl] = np.where(has, b[r, j], np.nan)
        dmin[sl] = np.where(has, dist[r, j].min(-1), np.nan)
        eq39[sl] = val[r, j]
        edmax[sl] = np.where(has, ed[r, j], np.nan)
    return rows, beta, dmin, eq39, edmax


# ---------------------------------------------------------------------------------------------
# one batch of complete nodes

def _by_node_then_line(rec: np.ndarray) -> np.ndarray:
    """The order of ``rec`` by node, then line: ``np.lexsort((line, node))``.

    Rows spilled in file order already ascend by line; then a stable sort by node alone gives
    the same order, at a fraction of the cost.
    """
    line = rec["line"]
    if len(line) > 1 and np.all(line[1:] > line[:-1]):
        return np.argsort(rec["node"], kind="stable")
    return np.lexsort((line, rec["node"]))


def _node_runs(rec: np.ndarray, check: bool = True) -> np.ndarray | None:
    """The first row of each run of equal node ids: ``np.flatnonzero(np.r_[True, node[1:] != node[:-1]])``.

    With ``check``, None unless ``rec`` is already in the order of :func:`_by_node_then_line` (node
    ids non-decreasing, lines increasing: a log written node by node). One pass over the records
    that stops at the first row out of order (:func:`_runs_kernel`).
    """
    buf = np.empty(len(rec), np.int64)  # numpy's (lazily mapped pages): only the runs' pages are touched
    cnt = _runs_kernel(rec["node"], rec["line"], check, buf)
    return buf[:cnt].copy() if cnt >= 0 else None


@njit(cache=True)
def _runs_kernel(node, line, check, start):
    """Fill ``start`` with the first row of each run of equal ids; their count, or -1 (``check``) out of order."""
    m = node.shape[0]
    cnt = 0
    if m:
        start[0] = 0
        cnt = 1
    for i in range(1, m):
        a, b = node[i - 1], node[i]
        if b != a:
            if check and b < a:
                return -1
            start[cnt] = i
            cnt += 1
        if check and line[i] <= line[i - 1]:
            return -1
    return cnt


def _bits(mask: np.ndarray, s: int) -> np.ndarray:
    """(n, s) bool of the bits of each int64 mask."""
    return ((mask[:, None] >> np.arange(s)[None, :]) & 1).astype(bool)


def localize_records(rec: np.ndarray, opts: LocalizeOptions, node_names: _NodeNames | None = None) -> list[dict]:
    """Localize every node of ``rec`` (:data:`~skyloc.localize.rangelog.RECORD_DTYPE`, all rows of each node).

    Returns one dict per node, in node-id order: ``node`` (name), ``x``, ``y``, ``bound_m``
    (None without position), ``ranges`` (rows), ``ranges_used``, ``outliers`` (count),
    ``outlier_lines``, ``reason`` (label), ``flags``, ``residual_rms_m``, ``triple`` (log lines,
    waypoints, ``beta_min_deg``, ``d_min_m``, ``eq39_m``), ``d_min_implied_m`` (with
    ``precision``), ``secure`` (with ``opts.secure``: ``accepted``, ``verdict``, ``bound_m``,
    ``error_bound_m``) and, for localized nodes, ``position`` (``"secure_centre"``: x, y is the
    certified centre of an accepted verdict, the least squares under ``least_squares``; else
    ``"least_squares"``).
    """
    out = _localize_out(rec, opts, node_names)
    return node_dicts(out) if out is not None else []


def _localize_out(rec: np.ndarray, opts: LocalizeOptions, node_names: _NodeNames | None = None) -> _Out | None:
    """:func:`localize_records`' per-node results as arrays (None: no node in ``rec``)."""
    start = _node_runs(rec)
    if start is None:
        rec = take_records(rec, _by_node_then_line(rec))
        start = _node_runs(rec, check=False)
    ids = rec["node"][start]
    n = len(ids)
    if n == 0:
        return None
    offsets = np.r_[start, len(rec)].astype(np.int64)
    k = np.diff(offsets)
    node_of = np.repeat(np.arange(n), k)
    if opts.ground is not None:  # over relief: z above each node's lowest ground (node_heights)
        rec = rec.copy()
        rec["z"], a_max = node_heights(rec, opts, node_names)
    else:
        a_max = opts.node_height_max
    wx, wy, z, o, gd, gh, ground, low, up, possible = row_columns(rec, opts, a_max)
    reason = np.full(n, int(Reason.LOCALIZED), np.int64)
    why: dict[int, str] = {}
    reason[k < 3] = Reason.TOO_FEW
    hint = _sided_hint(node_of, n, wx, wy, ground, o)
    pos0 = np.full((n, 2), np.nan)
    act = np.flatnonzero(k >= 3)
    if act.size:
        # a first estimate from at most START_RANGES ranges spread over each node's flight: it only
        # picks the certifying sets; the position reported is the least squares over all ranges
        sub_off, sub_rows = _spread_csr(offsets, act, START_RANGES)
        p, st, _ = solve_least_squares(wx, wy, ground, sub_off, hint[act], rows=sub_rows)
        pos0[act] = p
        reason[act[st == COLLINEAR]] = Reason.DEGENERATE
        reason[act[st == NOT_CONVERGED]] = Reason.NOT_CONVERGED
    _impossible_ranges(possible, node_of, n, rec["line"], reason, why)
    is_out = np.zeros(len(rec), bool)
    pos = pos0.copy()
    bound = np.full(n, np.nan)
    s_cols = N_BINS * opts.per_bin + opts.off_line
    sel = np.full((n, s_cols), -1, np.int64)
    omask = np.zeros(n, np.int64)
    env = _Env(offsets, node_of, k, wx, wy, z, ground, low, up, o, hint, gd, opts)
    ok = np.flatnonzero(reason == Reason.LOCALIZED)
    for _ in range(opts.passes):
        if not ok.size:
            break
        before = np.bincount(node_of[is_out], minlength=n)
        _certify_pass(env, ok, pos, reason, why, sel, omask, is_out)
        # another pass (a new certifying set around the new estimate) only where outliers were found
        changed = np.bincount(node_of[is_out], minlength=n) != before
        ok = ok[changed[ok] & (reason[ok] == Reason.LOCALIZED)]
    fin = np.flatnonzero(reason == Reason.LOCALIZED)
    if fin.size:
        # Eq. (3.8) over every range that is not an outlier
        sub_off, sub_rows = _sub_csr(offsets, fin)
        p, st, _ = solve_least_squares(wx, wy, ground, sub_off, hint[fin], rows=sub_rows, skip=is_out)
        fine = (st == OK) & np.isfinite(p).all(1)
        pos[fin[fine]] = p[fine]  # else: the certifying set's estimate stays
        # the constraints of each node's last consensus: only the reference moved (RegionMemo)
        b1, feas = env.regions.bound(wx, wy, low, up, o, sel, fin, pos[fin], omask[fin], gd, opts.tolerate, TAU)
        good = feas & (b1 >= 0)
        bound[fin] = np.where(good, b1, np.nan)
        for j in fin[~good]:
            why[int(j)] = "the consistent ranges no longer agree once re-solved"
        reason[fin[~good]] = Reason.INCONSISTENT
    used = ~is_out
    loc = reason == Reason.LOCALIZED
    pos[~loc] = np.nan
    bound[~loc] = np.nan
    n_used, rms = residual_rms(offsets, pos, wx, wy, ground, used)
    keep_s = (sel >= 0) & ~_bits(omask, s_cols)
    trip, beta, tdmin, eq39, edmax = best_triples(np.where(loc[:, None], pos, 0.0), sel, keep_s & loc[:, None],
                                                   wx, wy, z, opts, gd, gh)
    ls_pos = np.full((n, 2), np.nan)
    secure = None
    if opts.secure:
        secure, centre = _secure(rec, sel, keep_s, loc, opts, gd, gh, a_max)
        # an accepted node is reported at the centre its verdict certifies (not the least-squares
        # point), with the certified bound of the error model measured from there
        acc = np.flatnonzero(np.array([d["accepted"] for d in secure], bool) & np.isfinite(centre).all(1))
        if acc.size:
            ls_pos[acc] = pos[acc]
            pos[acc] = centre[acc]
            b3, _ = env.regions.bound(wx, wy, low, up, o, sel, acc, pos[acc], omask[acc], gd, opts.tolerate, TAU)
            bound[acc] = b3
    out = _Out(ids=ids, names=node_names, k=k, offsets=offsets, line=rec["line"], wx=wx, wy=wy, z=z,
               reason=reason, why=why, is_out=is_out, loc=loc, pos=pos, bound=bound, n_used=n_used, rms=rms,
               sel=sel, keep_s=keep_s, trip=trip, beta=beta, tdmin=tdmin, eq39=eq39, edmax=edmax,
               secure=secure, opts=opts, ls_pos=ls_pos)
    return out


def residual_rms(offsets: np.ndarray, pos: np.ndarray, wx: np.ndarray, wy: np.ndarray, ground: np.ndarray,
                 used: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per node (CSR ``offsets``): the used ranges' count and the RMS of the residuals of Eq. (3.8) at ``pos``.

    The residual of a range is |pos - w_i| - d_i. One numba loop (:func:`_rms_kernel`, sums in row
    order as ``np.bincount`` does); :func:`residual_rms_reference` is its numpy oracle. NaN where
    a node has no used range or no position.
    """
    return _rms_kernel(offsets, np.ascontiguousarray(pos, float), wx, wy, ground, used)


@njit(cache=True, error_model="numpy")
def _rms_kernel(offsets, pos, wx, wy, ground, used):
    n = offsets.shape[0] - 1
    n_used, rms = np.zeros(n), np.empty(n)
    for j in range(n):
        px, py = pos[j, 0], pos[j, 1]
        acc, cnt = 0.0, 0.0
        for i in range(offsets[j], offsets[j + 1]):
            if used[i]:  # np.hypot is libm's hypot, as math.hypot in numba
                r = math.hypot(px - wx[i], py - wy[i]) - ground[i]
                acc += r * r
                cnt += 1.0
        n_used[j] = cnt
        rms[j] = math.sqrt(acc / cnt)
    return n_used, rms


def residual_rms_reference(offsets, pos, wx, wy, ground, used) -> tuple[np.ndarray, np.ndarray]:
    """The numpy form of :func:`residual_rms` (its oracle)."""
    k = np.diff(offsets)
    n = len(k)
    node_of = np.repeat(np.arange(n), k)
    dist_all = np.hypot(pos[node_of, 0] - wx, pos[node_of, 1] - wy)
    r2 = np.where(used, (dist_all - ground) ** 2, 0.0)
    n_used = np.bincount(node_of, weights=used.astype(float), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(np.bincount(node_of, weights=r2, minlength=n) / n_used)
    return n_used, rms


def row_precisions(rec: np.ndarray, opts: LocalizeOptions) -> tuple[np.ndarray, np.ndarray]:
    """Each row's gamma_d, gamma_h: the log's own value where the row has one, else the option.

    A log may carry the bound of each row's logged drone position error (``gamma_d``, ``gamma_h``
    columns, metres, the meaning of --gamma-d / --gamma-h): the logger knows its GPS fix better than
    a global option (an RTK fix, a lost fix). An empty field means "not known": the option.
    """
    cols = rec.dtype.names or ()
    gd = rec["gamma_d"] if "gamma_d" in cols else np.full(len(rec), np.nan)
    gh = rec["gamma_h"] if "gamma_h" in cols else np.full(len(rec), np.nan)
    return (np.ascontiguousarray(np.where(np.isnan(gd), opts.gamma_d, gd)),
            np.ascontiguousarray(np.where(np.isnan(gh), opts.gamma_h, gh)))


def ground_estimate(slant, z, opts: LocalizeOptions, node_height_max=None) -> np.ndarray:
    """The ground distance the least squares of Eq. (3.8) uses: sqrt(s'^2 - (z - a_max / 2)^2).

    The antenna's height is unknown in [0, a_max]; its middle minimizes the worst bias of the
    estimate. Only the estimator uses it: the certified bound holds for any estimate. A slant
    shorter than that vertical difference (an elevated node right below the drone) gives 0.
    ``node_height_max``: a_max per row (:func:`node_heights`), default the option's.
    """
    a = opts.node_height_max if node_height_max is None else node_height_max
    dz = np.asarray(z, float) - 0.5 * np.asarray(a, float)
    s = np.asarray(slant, float)
    return np.sqrt(np.maximum(s * s - dz * dz, 0.0))


class _Rows(NamedTuple):
    """The per-row columns of one batch (:func:`row_columns`), each (m,) contiguous.

    The log's x, y, z (over relief: above the node's lowest ground), the orientation (int64, -1
    none), each row's gamma_d and gamma_h, the ground distance of the estimator and the annulus
    [low, up] with whether the range is possible at all.
    """

    wx: np.ndarray
    wy: np.ndarray
    z: np.ndarray
    o: np.ndarray
    gd: np.ndarray
    gh: np.ndarray
    ground: np.ndarray
    low: np.ndarray
    up: np.ndarray
    possible: np.ndarray


def row_columns(rec: np.ndarray, opts: LocalizeOptions, node_height_max: float | np.ndarray) -> _Rows:
    """The columns of ``rec`` and each row's gamma_d, gamma_h, ground distance and annulus, in one pass.

    :func:`row_precisions`, :func:`ground_estimate` and
    :func:`~skyloc.localize.certify.annulus_bounds` fused in one numba loop over the records
    (:func:`_rows_kernel`: the same floating-point operations in the same order, so the same bits;
    five strided field copies and a dozen temporaries over every row otherwise);
    :func:`row_columns_reference` is its numpy oracle. ``node_height_max``: a_max, a number or one
    value per row (:func:`node_heights`).
    """
    cols = rec.dtype.names or ()
    absent = np.full(1, np.nan)  # read for every row (stride 0): the option, as for an empty field
    a = np.asarray(node_height_max, float)
    m = len(rec)
    # the outputs are numpy's: numpy asks for huge pages for large arrays (numba's own allocations
    # fault in 4 KiB pages, which cost 5x the loop itself here)
    out = _Rows(*(np.empty(m, t) for t in (float,) * 3 + (np.int64,) + (float,) * 5 + (bool,)))
    _rows_kernel(rec["x"], rec["y"], rec["z"], rec["range"], rec["orientation"],
                 rec["gamma_d"] if "gamma_d" in cols else absent, rec["gamma_h"] if "gamma_h" in cols else absent,
                 np.ascontiguousarray(a.reshape(-1)), float(opts.eps_s), float(opts.gamma_d), float(opts.gamma_h), *out)
    return out


def row_columns_reference(rec: np.ndarray, opts: LocalizeOptions, node_height_max: float | np.ndarray) -> _Rows:
    """The numpy form of :func:`row_columns` (its oracle): the functions it fuses, one after another."""
    wx, wy, z, s, o = (np.ascontiguousarray(rec[f]) for f in ("x", "y", "z", "range", "orientation"))
    gd, gh = row_precisions(rec, opts)
    ground = ground_estimate(s, z, opts, node_height_max)
    low, up, possible = annulus_bounds(s, z, opts.eps_s, gd, gh, node_height_max, possible=True)
    return _Rows(wx, wy, z, o.astype(np.int64), gd, gh, ground, low, up, possible)


@njit(cache=True, inline="always")
def _np_max(x, y):
    """``np.maximum`` of two floats: NaN if either is, else the larger (y when equal)."""
    if x != x or x > y:
        return x
    return y


@njit(cache=True, inline="always")
def _np_min(x, y):
    """``np.minimum`` of two floats: NaN if either is, else the smaller (y when equal)."""
    if x != x or x < y:
        return x
    return y


@njit(cache=True)
def _rows_kernel(x, y, z, slant, orient, gdc, ghc, a, eps_s, gamma_d, gamma_h,
                 wx, wy, zc, o, gd, gh, ground, low, up, possible):
    """One loop over the records: the numpy operations of :func:`row_columns_reference`, in its order.

    Ground distance sqrt(s'^2 - (z - a_max / 2)^2) (:func:`ground_estimate`); the annulus of the
    exact form of Eq. (3.6) (:func:`~skyloc.localize.certify.annulus_bounds` with
    :func:`~skyloc.localize.certify.vertical_range`). ``gdc``, ``ghc`` and ``a`` have one value per
    row or a single one (read for every row); a NaN gamma is the option's. Fills ``wx`` ... ``possible``.
    """
    m = x.shape[0]
    sd = 1 if gdc.shape[0] == m else 0
    sh = 1 if ghc.shape[0] == m else 0
    sa = 1 if a.shape[0] == m else 0
    for i in range(m):
        zi, si, ai = z[i], slant[i], a[i * sa]
        g = gdc[i * sd]
        gdi = gamma_d if g != g else g
        g = ghc[i * sh]
        ghi = gamma_h if g != g else g
        wx[i], wy[i], zc[i], o[i], gd[i], gh[i] = x[i], y[i], zi, orient[i], gdi, ghi
        dz = zi - 0.5 * ai
        ground[i] = math.sqrt(_np_max(si * si - dz * dz, 0.0))
        v_lo = _np_max(zi - ghi - ai, 0.0)
        v_hi = _np_max(zi + ghi, ai + ghi - zi)
        t = si + eps_s
        reach = t * t - v_lo * v_lo
        up[i] = gdi + math.sqrt(_np_max(reach, 0.0))
        t = si - eps_s
        q = t * t - v_hi * v_hi
        lo = math.sqrt(_np_max(q, 0.0)) - gdi if si > eps_s and q > 0 else 0.0
        low[i] = _np_max(lo, 0.0)
        possible[i] = reach >= 0


def _impossible_ranges(possible, node_of, n, line, reason, why) -> None:
    """Nodes with a range shorter than the least vertical gap the model allows become INCONSISTENT.

    s' + eps_s < v_lo (:func:`~skyloc.localize.certify.annulus_bounds`): no antenna height, drone
    error or noise within the model explains it, and NLOS only lengthens, so the model is wrong
    for that node; certifying it would certify nothing.
    """
    if possible.all():
        return
    bad = np.flatnonzero(~possible)
    first = {}
    for i in bad[::-1]:
        first[int(node_of[i])] = int(line[i])
    for j, ln in first.items():
        if reason[j] in (Reason.LOCALIZED, Reason.DEGENERATE, Reason.NOT_CONVERGED):
            reason[j] = Reason.INCONSISTENT
            why[j] = (f"the range of line {ln} is shorter than the least drone-antenna height difference the "
                      "model allows (raise --node-height-max, --gamma-h or --eps-s)")


@dataclass(frozen=True)
class _Out:
    """Per-node results of :func:`localize_records` (arrays over the batch's nodes) to turn into dicts."""

    ids: np.ndarray
    names: _NodeNames | None
    k: np.ndarray
    offsets: np.ndarray
    line: np.ndarray
    wx: np.ndarray
    wy: np.ndarray
    z: np.ndarray
    reason: np.ndarray
    why: dict
    is_out: np.ndarray
    loc: np.ndarray
    pos: np.ndarray
    bound: np.ndarray
    n_used: np.ndarray
    rms: np.ndarray
    sel: np.ndarray
    keep_s: np.ndarray
    trip: np.ndarray
    beta: np.ndarray
    tdmin: np.ndarray
    eq39: np.ndarray
    edmax: np.ndarray
    secure: list | None
    opts: LocalizeOptions
    ls_pos: np.ndarray | None = None


def _flag_masks(o: _Out, n_out: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """The flags of every node, in the order they are listed, as (name, mask over the nodes); ``n_out``: outliers."""
    opts = o.opts
    loc = o.loc
    no_trip = o.trip[:, 0] < 0
    flags = [("too_few_ranges", o.reason == Reason.TOO_FEW), ("degenerate_geometry", o.reason == Reason.DEGENERATE),
             ("inconsistent", o.reason == Reason.INCONSISTENT), ("outliers", n_out > 0),
             ("degenerate_geometry", loc & no_trip)]
    if opts.precision is not None:
        with np.errstate(invalid="ignore"):
            below = no_trip | (o.edmax > opts.precision * math.sin(math.pi / 6) * (1 + 1e-12))
            flags += [("below_d_min", loc & below), ("above_precision", loc & (o.bound > opts.precision))]
    if o.secure is not None:
        flags.append(("secure_rejected", np.array([not d["accepted"] for d in o.secure], bool)))
    return flags


class _Columns(NamedTuple):
    """Every per-node result of :func:`localize_records` as arrays, without :class:`_Out`'s per-row ones.

    What :func:`columns_dicts` turns into the result dicts. A pool worker sends these (~0.35 kB a
    node, as numpy buffers: pickling them costs ~nothing) and the caller builds the dicts: building
    them once there costs less CPU than building them in the worker, pickling, sending and unpickling
    them, and the dicts come out cheaper for the caller's garbage collector to scan (issue 27;
    docs/decisions/perf.md). Arrays are over the nodes unless said otherwise; two CSRs give the
    line lists (node j's: ``lines[off[j]:off[j + 1]]``).
    """

    ids: np.ndarray           # node ids (into the node names)
    reason: np.ndarray        # Reason codes
    why: dict                 # node index -> why not localized
    loc: np.ndarray           # localized
    values: np.ndarray        # (n, 4): x, y, bound_m, residual_rms_m (read where localized)
    k: np.ndarray             # ranges
    n_used: np.ndarray        # ranges used (0 where not localized)
    out_off: np.ndarray       # CSR of the outlier lines
    out_lines: np.ndarray
    cert_off: np.ndarray      # CSR of the certifying lines (none where not localized)
    cert_lines: np.ndarray
    has_trip: np.ndarray      # localized, with a triple
    trip_lines: np.ndarray    # (n, 3) (read where has_trip)
    trip_way: np.ndarray      # (n, 3, 2) its waypoints
    trip_values: np.ndarray   # (n, 3): beta_min_deg, d_min_m, eq39_m
    flag_code: np.ndarray     # bit b set: flag flag_names[b]
    flag_names: tuple
    d_min_implied: np.ndarray | None  # with a precision (read where localized)
    secure: list | None       # the verdicts' dicts (opts.secure)
    ls_pos: np.ndarray | None  # (n, 2) the least squares of a node moved to its secure centre, else NaN


#: the columns of no node (a bucket no row went to)
_EMPTY = _Columns._make([np.empty(0, np.int64)] * len(_Columns._fields))._replace(
    why={}, flag_names=(), d_min_implied=None, secure=None, ls_pos=None)

#: the fields of :class:`_Columns` indexed by node (the rest: CSRs, ``why``, ``secure``, ``flag_names``)
_PER_NODE = ("ids", "reason", "loc", "values", "k", "n_used", "has_trip", "trip_lines", "trip_way", "trip_values",
             "flag_code", "d_min_implied", "ls_pos")


def node_columns(o: _Out) -> _Columns:
    """The per-node results of ``o`` as :class:`_Columns` (every array operation of the dicts, no per-node Python)."""
    n = len(o.k)
    opts = o.opts
    out_rows = np.flatnonzero(o.is_out)
    n_out = np.bincount(np.searchsorted(o.offsets, out_rows, "right") - 1, minlength=n)
    keep = o.keep_s & o.loc[:, None]
    tr = o.trip[:, 0] >= 0
    t = np.maximum(o.trip, 0)
    masks = _flag_masks(o, n_out)
    code = np.zeros(n, np.int64)
    for b, (_, m) in enumerate(masks):
        code |= m.astype(np.int64) << b
    dmin_imp = None
    if opts.precision is not None:
        zt = np.full(n, np.nan)
        zt[tr] = o.z[o.trip[tr]].max(1)
        for i in np.flatnonzero(o.loc & ~tr):
            zt[i] = float(np.median(o.z[o.offsets[i]:o.offsets[i + 1]]))
        dmin_imp = np.full(n, np.nan)
        dmin_imp[o.loc] = implied_d_min(opts.precision, zt[o.loc], opts.eps_s, opts.gamma_d, opts.gamma_h)
    return _Columns(
        ids=o.ids, reason=o.reason, why=o.why, loc=o.loc,
        values=np.column_stack([o.pos[:, 0], o.pos[:, 1], o.bound, o.rms]), k=o.k,
        n_used=np.where(o.loc, o.n_used.astype(np.int64), 0),
        out_off=np.r_[0, np.cumsum(n_out)], out_lines=o.line[out_rows],
        cert_off=np.r_[0, np.cumsum(keep.sum(1))], cert_lines=o.line[o.sel[keep]],
        has_trip=o.loc & tr, trip_lines=o.line[t], trip_way=np.stack([o.wx[t], o.wy[t]], -1),
        trip_values=np.column_stack([np.degrees(o.beta), o.tdmin, o.eq39]),  # degrees: x * (180 / pi), as math.degrees
        flag_code=code, flag_names=tuple(name for name, _ in masks), d_min_implied=dmin_imp, secure=o.secure,
        ls_pos=o.ls_pos)


def _take_columns(c: _Columns, idx: ArrayLike) -> _Columns:
    """The columns of the nodes ``idx`` (ascending) alone: ``columns_dicts`` of it = those nodes' dicts."""
    idx = np.asarray(idx, np.int64)
    where = {j: i for i, j in enumerate(idx.tolist())}
    per_node: dict[str, Any] = {f: None if getattr(c, f) is None else getattr(c, f)[idx] for f in _PER_NODE}
    out_off, out_lines = _csr_take(c.out_off, c.out_lines, idx)
    cert_off, cert_lines = _csr_take(c.cert_off, c.cert_lines, idx)
    return c._replace(**per_node, out_off=out_off, out_lines=out_lines, cert_off=cert_off, cert_lines=cert_lines,
                      why={where[j]: text for j, text in c.why.items() if j in where},
                      secure=None if c.secure is None else [c.secure[j] for j in idx.tolist()])


def _csr_take(off: np.ndarray, values: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The CSR (``off``, ``values``) of the rows ``idx`` only."""
    a, b = off[idx], off[idx + 1]
    new = np.r_[0, np.cumsum(b - a)].astype(np.int64)
    return new, values[np.repeat(a - new[:-1], b - a) + np.arange(new[-1])]


def _csr_lists(off: np.ndarray, values: np.ndarray) -> list[list]:
    """Row j of the CSR (``off``, ``values``) as the list ``values[off[j]:off[j + 1]].tolist()``, for every j."""
    v, o = values.tolist(), off.tolist()
    return [v[a:b] for a, b in zip(o, o[1:])]


def _gc_paused(f: Callable) -> Callable:
    """Run ``f`` with Python's cyclic garbage collector paused (then restored as it was).

    Building ~10^5 lists and dicts triggers a young-generation collection every 700 of them, each
    scanning objects that cannot be garbage yet (20 % of :func:`node_dicts`); the dicts hold no
    cycles, so nothing is left for the collector to find later.
    """
    @functools.wraps(f)
    def paused(*args: Any, **kwargs: Any) -> Any:
        was = gc.isenabled()
        gc.disable()
        try:
            return f(*args, **kwargs)
        finally:
            if was:
                gc.enable()
    return paused


#: the label of each Reason code, indexed by the code
_LABELS = np.array([Reason(i).label for i in range(max(Reason) + 1)], dtype=object)


@_gc_paused
def columns_dicts(c: _Columns, names: _NodeNames | None) -> list[dict]:
    """The result dict of every node of ``c`` (see :func:`localize_records`); ``names`` indexed by node id.

    Every value comes out of one ``tolist`` of a column (line lists by slicing one list, flags one
    list per distinct combination); the dicts are made by one display of the keys every node has,
    then one pass per optional key over the nodes that have it, in the order the keys are listed.
    :func:`node_dicts_reference`, the per-node loop it replaces, is its oracle (tests compare them).
    """
    n = len(c.ids)
    if not n:
        return []
    ids = c.ids.tolist()
    node = [names[i] for i in ids] if names is not None else [str(i) for i in ids]
    v = c.values.astype(object)
    v[~c.loc] = None
    x, y, bound, rms = v.T.tolist()
    out = [{"node": a, "x": b, "y": c_, "bound_m": d, "ranges": e, "ranges_used": f, "outliers": g,
            "outlier_lines": h, "reason": i, "residual_rms_m": r}
           for a, b, c_, d, e, f, g, h, i, r in zip(node, x, y, bound, c.k.tolist(), c.n_used.tolist(),
                                                    np.diff(c.out_off).tolist(), _csr_lists(c.out_off, c.out_lines),
                                                    _LABELS[c.reason].tolist(), rms)]
    for j, text in sorted(c.why.items()):
        out[j]["why"] = text
    loc_flags = c.loc.tolist()
    loc = list(itertools.compress(out, loc_flags))
    for d, lines in zip(loc, itertools.compress(_csr_lists(c.cert_off, c.cert_lines), loc_flags)):
        d["certifying_lines"] = lines
    has = c.has_trip
    for d, lines, way, (beta, d_min, eq39) in zip(itertools.compress(out, has.tolist()), c.trip_lines[has].tolist(),
                                                  c.trip_way[has].tolist(), c.trip_values[has].tolist()):
        d["triple"] = {"lines": lines, "waypoints": way, "beta_min_deg": beta, "d_min_m": d_min, "eq39_m": eq39}
    if c.d_min_implied is not None:
        for d, val in zip(loc, c.d_min_implied[c.loc].tolist()):
            d["d_min_implied_m"] = val
    if c.secure is not None:
        for d, verdict in zip(out, c.secure):
            d["secure"] = verdict
        has_ls = (np.isfinite(c.ls_pos).all(1) if c.ls_pos is not None else np.zeros(n, bool))[c.loc]
        for d, moved, (lx, ly) in zip(loc, has_ls.tolist(),
                                      (c.ls_pos[c.loc] if c.ls_pos is not None else np.zeros((len(loc), 2))).tolist()):
            d["position"] = "secure_centre" if moved else "least_squares"
            if moved:
                d["least_squares"] = {"x": lx, "y": ly}
    combos = {code: tuple(name for b, name in enumerate(c.flag_names) if code >> b & 1)
              for code in np.unique(c.flag_code).tolist()}
    for d, flags in zip(out, map(combos.__getitem__, c.flag_code.tolist())):
        d["flags"] = list(flags)
    return out


def node_dicts(o: _Out) -> list[dict]:
    """The result dict of every node (see :func:`localize_records`): :func:`columns_dicts` of :func:`node_columns`."""
    return columns_dicts(node_columns(o), o.names)


def node_dicts_reference(o: _Out) -> list[dict]:
    """The result dict of every node, one node at a time (the oracle of :func:`node_dicts`)."""
    opts = o.opts
    names, ids, k, offsets, line = o.names, o.ids, o.k, o.offsets, o.line
    reason, why, is_out, loc, pos, bound = o.reason, o.why, o.is_out, o.loc, o.pos, o.bound
    n_used, rms, sel, keep_s, trip, wx, wy, z = o.n_used, o.rms, o.sel, o.keep_s, o.trip, o.wx, o.wy, o.z
    beta, tdmin, eq39, edmax, secure = o.beta, o.tdmin, o.eq39, o.edmax, o.secure
    n = len(k)
    out = []
    for j in range(n):
        flags = []
        rj = Reason(int(reason[j]))
        n_out = int(np.count_nonzero(is_out[offsets[j]:offsets[j + 1]]))
        if rj == Reason.TOO_FEW:
            flags.append("too_few_ranges")
        if rj == Reason.DEGENERATE:
            flags.append("degenerate_geometry")
        if rj == Reason.INCONSISTENT:
            flags.append("inconsistent")
        if n_out:
            flags.append("outliers")
        d = {"node": names[int(ids[j])] if names is not None else str(int(ids[j])),
             "x": float(pos[j, 0]) if loc[j] else None, "y": float(pos[j, 1]) if loc[j] else None,
             "bound_m": float(bound[j]) if loc[j] else None,
             "ranges": int(k[j]), "ranges_used": int(n_used[j]) if loc[j] else 0, "outliers": n_out,
             "outlier_lines": line[offsets[j]:offsets[j + 1]][is_out[offsets[j]:offsets[j + 1]]].tolist(),
             "reason": rj.label, "residual_rms_m": float(rms[j]) if loc[j] else None}
        if int(j) in why:
            d["why"] = why[int(j)]
        if loc[j]:
            d["certifying_lines"] = line[sel[j][keep_s[j]]].tolist()
            if trip[j, 0] >= 0:
                t = trip[j]
                d["triple"] = {"lines": line[t].tolist(), "waypoints": np.column_stack([wx[t], wy[t]]).tolist(),
                               "beta_min_deg": math.degrees(beta[j]), "d_min_m": float(tdmin[j]),
                               "eq39_m": float(eq39[j])}
            else:
                flags.append("degenerate_geometry")
            if opts.precision is not None:
                zt = z[trip[j]].max() if trip[j, 0] >= 0 else float(np.median(z[offsets[j]:offsets[j + 1]]))
                dmin_imp = float(implied_d_min(opts.precision, zt, opts.eps_s, opts.gamma_d, opts.gamma_h))
                d["d_min_implied_m"] = dmin_imp
                if trip[j, 0] < 0 or edmax[j] > opts.precision * math.sin(math.pi / 6) * (1 + 1e-12):
                    flags.append("below_d_min")
                if bound[j] > opts.precision:
                    flags.append("above_precision")
        if secure is not None:
            d["secure"] = secure[j]
            if loc[j]:
                if o.ls_pos is not None and bool(np.isfinite(o.ls_pos[j]).all()):  # replaced by the centre
                    d["position"] = "secure_centre"
                    d["least_squares"] = {"x": float(o.ls_pos[j, 0]), "y": float(o.ls_pos[j, 1])}
                else:
                    d["position"] = "least_squares"
            if not secure[j]["accepted"]:
                flags.append("secure_rejected")
        d["flags"] = flags
        out.append(d)
    return out


@dataclass(frozen=True)
class _Env:
    """The arrays of one batch of nodes (CSR by node) shared by the passes."""

    offsets: np.ndarray
    node_of: np.ndarray
    k: np.ndarray
    wx: np.ndarray
    wy: np.ndarray
    z: np.ndarray
    ground: np.ndarray
    low: np.ndarray
    up: np.ndarray
    o: np.ndarray
    hint: np.ndarray
    gd: np.ndarray
    opts: LocalizeOptions
    regions: RegionMemo = field(default_factory=RegionMemo)  # each node's last consensus, measured again cheaply


def _certify_pass(e: _Env, ok, pos, reason, why, sel, omask, is_out) -> None:
    """One pass of certification and outlier rejection over the nodes ``ok`` (in place).

    Certifying set around ``pos``, consensus, estimate from the consistent certifying ranges,
    ranges outside the set proved too long or too short, least squares again over every range not
    an outlier.

    Outliers found in a pass stay outliers (each was proved inconsistent under the model);
    ``sel`` and ``omask`` hold the last pass's certifying set and its outliers.
    """
    opts = e.opts
    s_cols = sel.shape[1]
    # over the live rows of the nodes ok, in place (no gathered copies), as global row indices
    sel[ok] = select_certifying_rows(e.offsets, ok, is_out, e.wx, e.wy, e.low, e.up, e.ground, pos[ok], opts.per_bin,
                                     opts.off_line)
    b0, om, uniq, _ = e.regions.consensus(e.wx, e.wy, e.low, e.up, e.o, sel, ok, pos[ok], e.gd, opts.tolerate, TAU)
    n_sel = (sel[ok] >= 0).sum(1)
    kept = n_sel - _bits(om, s_cols).sum(1)  # popcount of each outlier mask
    bad = (b0 < 0) | ~uniq | (kept < 3)
    for j, b_, u_ in zip(ok[bad], b0[bad], uniq[bad]):
        why[int(j)] = ("no position lies within every range's upper bound: ranges shorter than the error "
                       "model allows (raise --eps-s, --gamma-d or --gamma-h)" if b_ < 0 else
                       "the outliers are ambiguous: several sets of ranges are consistent" if not u_ else
                       "fewer than 3 mutually consistent ranges")
    reason[ok[bad]] = Reason.INCONSISTENT
    omask[ok] = om
    out_bits = _bits(om, s_cols) & (sel[ok] >= 0)
    r_, c_ = np.nonzero(out_bits)
    is_out[sel[ok][r_, c_]] = True
    good = ok[~bad]
    if not good.size:
        return
    # a consistent estimate from the certifying ranges alone, and the bound around it
    keep_s = (sel[good] >= 0) & ~_bits(omask[good], s_cols)
    cnt = keep_s.sum(1)
    off = np.r_[0, np.cumsum(cnt)].astype(np.int64)
    rs = sel[good][keep_s]
    p1, st1, _ = solve_least_squares(e.wx, e.wy, e.ground, off, e.hint[good], rows=rs)
    use1 = (st1 == OK) & np.isfinite(p1).all(1)
    ref = np.where(use1[:, None], p1, pos[good])
    # the region's farthest point from ref is within b0 + |ref - pos| (triangle inequality)
    bnd = np.full(len(e.k), np.inf)
    bnd[good] = b0[~bad] + np.hypot(*(ref - pos[good]).T)
    est = np.full((len(e.k), 2), np.nan)
    est[good] = ref
    in_s = np.zeros(len(e.wx), bool)
    in_s[sel[good][sel[good] >= 0]] = True
    long_, short_node = _provably_long_rows(e.offsets, good, in_s, is_out, est, bnd, e.wx, e.wy, e.low, e.up)
    is_out[long_] = True
    short_nodes = good[short_node]
    short_nodes = short_nodes[reason[short_nodes] == Reason.LOCALIZED]
    for j in short_nodes:
        why[int(j)] = ("a range is shorter than the error model allows given the others "
                       "(raise --eps-s, --gamma-d or --gamma-h)")
    reason[short_nodes] = Reason.INCONSISTENT
    # the next pass (and the final least squares) start from the certifying set's estimate
    pos[good] = est[good]


def _provably_long_rows(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up):
    """The rows outside S proved NLOS, and which nodes have one proved too short (:func:`provably_long`).

    Over the rows of the nodes ``good`` not in their certifying set S nor already outliers, with
    distances to the estimates ``est`` and bounds ``bnd`` (indexed by node): one numba loop
    (:func:`_long_rows_kernel`); :func:`_provably_long_rows_reference` is the numpy oracle.
    Returns (mask over all rows, mask over ``good``).
    """
    return _long_rows_kernel(offsets, np.asarray(good, np.int64), in_s, is_out, np.ascontiguousarray(est),
                             bnd, wx, wy, low, up, 1e-6)


@njit(cache=True)
def _long_rows_kernel(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up, tol):
    """:func:`_provably_long_rows`: ``hypot`` only where the tests are in doubt.

    Most rows are clearly neither: with ``sqrt(dx^2 + dy^2)`` (a few ulps from ``hypot``),
    dist + B >= L - slack + m and dist - B <= U + slack - m for m = 1e-9 (|dist| + |B| + |L - slack|
    + |U + slack|), ~1e6 times the rounding errors, so ``hypot`` would fail both tests too. A
    branch-free first loop marks the others (in doubt, infinite or NaN: few), which take
    ``hypot`` and the tests themselves.
    """
    long_ = np.zeros(wx.shape[0], np.bool_)
    short = np.zeros(good.shape[0], np.bool_)
    most = 0
    for t in range(good.shape[0]):
        most = max(most, offsets[good[t] + 1] - offsets[good[t]])
    doubt = np.empty(most, np.bool_)
    for t in range(good.shape[0]):
        j = good[t]
        ex, ey, b = est[j, 0], est[j, 1], bnd[j]
        lo, hi = offsets[j], offsets[j + 1]
        for i in range(lo, hi):  # no branch, no data-dependent store: it vectorizes
            dx = ex - wx[i]
            dy = ey - wy[i]
            s = abs(dx) + abs(dy)
            dist = math.sqrt(dx * dx + dy * dy)
            slack = tol * (1.0 + up[i])
            lo_s = low[i] - slack
            up_s = up[i] + slack
            m = 1e-9 * (dist + abs(b) + abs(lo_s) + abs(up_s))
            clear = (s < 1e150) & ((s > 1e-150) | (s == 0.0)) & (m < np.inf) & (dist + b >= lo_s + m) & (
                dist - b <= up_s - m)
            doubt[i - lo] = not (in_s[i] | is_out[i] | clear)
        for i in range(lo, hi):
            if doubt[i - lo]:
                dist = math.hypot(ex - wx[i], ey - wy[i])
                slack = tol * (1.0 + up[i])
                if dist + b < low[i] - slack:
                    long_[i] = True
                if dist - b > up[i] + slack:
                    short[t] = True
    return long_, short


def _provably_long_rows_reference(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up):
    """The numpy form of :func:`_provably_long_rows` (its oracle)."""
    rows_g = _sub_csr(offsets, good)[1]
    cand = rows_g[~in_s[rows_g] & ~is_out[rows_g]]
    long_ = np.zeros(len(wx), bool)
    short_node = np.zeros(len(good), bool)
    if cand.size:
        nd = np.repeat(np.arange(len(good)), offsets[good + 1] - offsets[good])[~in_s[rows_g] & ~is_out[rows_g]]
        dist = np.hypot(est[good[nd], 0] - wx[cand], est[good[nd], 1] - wy[cand])
        lg, sh = provably_long(dist, low[cand], up[cand], bnd[good[nd]])
        long_[cand[lg]] = True
        short_node[np.unique(nd[sh])] = True
    return long_, short_node


def _spread_csr(offsets: np.ndarray, nodes: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """Like :func:`_sub_csr`, at most ``most`` rows per node, evenly spread over its rows."""
    k = offsets[nodes + 1] - offsets[nodes]
    m = np.minimum(k, most)
    off = np.r_[0, np.cumsum(m)].astype(np.int64)
    j = np.arange(off[-1]) - np.repeat(off[:-1], m)
    step = np.repeat(k / np.maximum(m, 1), m)
    rows = np.repeat(offsets[nodes], m) + np.floor(j * step).astype(np.int64)
    return off, rows


def _sub_csr(offsets: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets and row indices of the sub-CSR of ``nodes``.

    Consecutive ascending nodes (often every node of the batch) are one run of rows: a range,
    without the per-row repeat of the general case.
    """
    k = offsets[nodes + 1] - offsets[nodes]
    off = np.r_[0, np.cumsum(k)].astype(np.int64)
    if len(nodes) and nodes[-1] - nodes[0] == len(nodes) - 1 and np.all(np.diff(nodes) == 1):
        return off, np.arange(offsets[nodes[0]], offsets[nodes[-1] + 1], dtype=np.int64)
    rows = np.repeat(offsets[nodes] - off[:-1], k) + np.arange(off[-1])
    return off, rows


def _secure(rec, sel, keep, loc, opts: LocalizeOptions, gd, gh, a_max=None) -> tuple[list[dict], np.ndarray]:
    """Verifiable multilateration (Sec. 5.3) of each localized node on its kept certifying ranges.

    ``skyloc.secure.verifiable_multilateration`` takes one altitude h: nodes whose certifying
    ranges were logged at one altitude (within 1 cm) are verified in groups of equal altitude;
    the others are rejected with that reason. The threat model is the options' with the largest
    per-row gamma_d, gamma_h of the group (a subset of a node's discs only enlarges its feasible
    region, so the verdict stays sound) and, over relief, the largest node height ``a_max`` of its
    rows (the antenna above the local ground plus the relief under the node, :func:`node_heights`).
    Returns the verdicts and the centre (n, 2) each certifies
    (NaN where none): the position an accepted node is reported at.
    """
    from ..secure.multilateration import REASON_NAMES, verifiable_multilateration

    n, s = sel.shape
    eb = opts.secure_error_bound
    res = [{"accepted": False, "verdict": "not localized", "bound_m": None, "error_bound_m": eb} for _ in range(n)]
    centre = np.full((n, 2), np.nan)
    idx = np.where(sel >= 0, sel, 0)
    z = rec["z"][idx]
    zmax = np.where(keep, z, -np.inf).max(1)
    zmin = np.where(keep, z, np.inf).min(1)
    cand = np.flatnonzero(loc & (keep.sum(1) >= 3))
    mixed = cand[(zmax[cand] - zmin[cand]) > 0.01]
    for j in mixed:
        res[j] = {"accepted": False, "verdict": "ranges at several altitudes (ch. 5 assumes one altitude h)",
                  "bound_m": None, "error_bound_m": eb}
    cand = cand[(zmax[cand] - zmin[cand]) <= 0.01]
    alt = np.round(zmax[cand], 2)
    for h in np.unique(alt):
        g = cand[alt == h]
        zmx = None if opts.ground is None else np.where(keep[g], np.broadcast_to(a_max, gd.shape)[idx[g]], 0.0).max()
        model = opts.threat_model(np.where(keep[g], gd[idx[g]], 0.0).max(), np.where(keep[g], gh[idx[g]], 0.0).max(),
                                  zmx)
        if not h > model.gamma_h + model.node_height_max:
            for j in g:
                res[j] = {"accepted": False, "verdict": f"altitude {h:g} m not above gamma_h + node height max = "
                          f"{model.gamma_h + model.node_height_max:g} m", "bound_m": None, "error_bound_m": eb}
            continue
        w = np.stack([rec["x"][idx[g]], rec["y"][idx[g]]], -1)
        r = verifiable_multilateration(w, np.where(keep[g], rec["range"][idx[g]], np.nan), keep[g], float(h),
                                       opts.eps_s, eb, model=model)
        for t, j in enumerate(g):
            b = float(r.bound[t])
            res[j] = {"accepted": bool(r.accepted[t]), "verdict": REASON_NAMES[int(r.reason[t])],
                      "bound_m": b if math.isfinite(b) else None, "error_bound_m": eb}
            if r.accepted[t]:
                centre[j] = r.position[t]
    return res, centre


# ---------------------------------------------------------------------------------------------
# the slow exact oracle and the independent check

def localize_reference(rec: np.ndarray, opts: LocalizeOptions, node_names: _NodeNames | None = None
                       ) -> dict[int, dict]:
    """One node at a time, plain Python: consensus and certified bound over *all* the node's ranges.

    Least squares by ``scipy.optimize.least_squares`` (:func:`trilaterate_reference`) over the
    consistent ranges; the region of all of them (no subset) with the same outlier tolerance.
    Returns ``{node id: {"x", "y", "bound_m", "outlier_lines", "reason"}}``. Exponential in
    nothing but quadratic in the ranges per node: for small logs (tests).
    """
    out: dict[int, dict] = {}
    for nid in np.unique(rec["node"]):
        r = rec[rec["node"] == nid]
        r = r[np.argsort(r["line"])]
        k = len(r)
        if k < 3:
            out[int(nid)] = {"reason": Reason.TOO_FEW.label, "x": None, "y": None, "bound_m": None, "outlier_lines": []}
            continue
        w = np.column_stack([r["x"], r["y"]])
        zr, a = node_heights(r, opts, node_names)
        g = ground_estimate(r["range"], zr, opts, a)
        gd, gh = row_precisions(r, opts)
        low, up, possible = annulus_bounds(r["range"], zr, opts.eps_s, gd, gh, a, True)
        if not possible.all():
            out[int(nid)] = {"reason": Reason.INCONSISTENT.label, "x": None, "y": None, "bound_m": None,
                             "outlier_lines": []}
            continue
        o = r["orientation"].astype(int)
        hint = _sided_hint(np.zeros(k, np.int64), 1, w[:, 0], w[:, 1], g, o)
        tr = trilaterate_reference(w[None], g[None], x0=hint)
        if not tr.ok[0]:
            out[int(nid)] = {"reason": (Reason.DEGENERATE if tr.status[0] == COLLINEAR else Reason.NOT_CONVERGED).label,
                             "x": None, "y": None, "bound_m": None, "outlier_lines": []}
            continue
        circles, lines = _reference_constraints(w, low, up, o, gd)
        b0, om, uniq, _ = region_reference(circles, lines, tr.position[0], None, opts.tolerate, TAU)
        kept = k - bin(om).count("1")
        if b0 < 0 or not uniq or kept < 3:
            out[int(nid)] = {"reason": Reason.INCONSISTENT.label, "x": None, "y": None, "bound_m": None,
                             "outlier_lines": []}
            continue
        keep = np.array([not (om >> i) & 1 for i in range(k)])
        tr2 = trilaterate_reference(w[keep][None], g[keep][None], x0=hint)
        p = tr2.position[0] if tr2.ok[0] else tr.position[0]
        b1, _, _, feas = region_reference(circles, lines, p, om, opts.tolerate, TAU)
        out[int(nid)] = {"reason": Reason.LOCALIZED.label if feas else Reason.INCONSISTENT.label,
                         "x": float(p[0]), "y": float(p[1]), "bound_m": float(b1) if feas else None,
                         "outlier_lines": r["line"][~keep].tolist()}
    return out


def _reference_constraints(w, low, up, o, gamma_d):
    """The constraints of one node's ranges for :func:`region_reference` (bit = range index).

    ``gamma_d``: a number or one value per range (the wedge apex may be off by that much).
    """
    gamma_d = np.broadcast_to(np.asarray(gamma_d, float), (len(w),))
    circles, lines = [], []
    for i in range(len(w)):
        circles.append((w[i, 0], w[i, 1], up[i], 1.0, -1))
        if low[i] > 0:
            circles.append((w[i, 0], w[i, 1], low[i], -1.0, i))
        if o[i] >= 0:
            psi = o[i] * math.pi / 3
            a = (math.cos(psi - math.pi / 6), math.sin(psi - math.pi / 6))
            b = (math.cos(psi + math.pi / 6), math.sin(psi + math.pi / 6))
            n1, n2 = (-a[1], a[0]), (b[1], -b[0])
            for nn in (n1, n2):
                lines.append((nn[0], nn[1], nn[0] * w[i, 0] + nn[1] * w[i, 1] - gamma_d[i], i))
    return circles, lines


def check_bounds(rec: np.ndarray, results: list[dict], opts: LocalizeOptions, node_names: _NodeNames,
                 sample: int = 100, seed: int = 0, extra: int = 4, node_sorted: bool = False) -> int:
    """Independent re-check of the certified bounds of up to ``sample`` localized nodes.

    For each sampled node the region of its certifying ranges plus up to ``extra`` more of its
    kept ranges is rebuilt from the log rows (:func:`_reference_constraints`) and its farthest point
    from the reported estimate recomputed by :func:`~skyloc.localize.certify.region_check`
    (:func:`region_reference`'s definition in numpy, no code shared with the kernel). More
    ranges give a smaller region, so the reported bound must be at least that; a bound below it
    by more than 1 mm raises :class:`CheckFailedError`. Returns how many nodes were checked.
    ``node_sorted``: the caller knows ``rec``'s node ids never decrease (the buckets' spill tracks
    it, not the solver): a node's rows are then found by binary search, not a pass over ``rec``
    (:func:`_rows_of_nodes`); the same rows either way.
    """
    loc = [d for d in results if d["x"] is not None]
    if not loc:
        return 0
    rng = np.random.default_rng(seed)
    pick = [loc[i] for i in rng.choice(len(loc), size=min(sample, len(loc)), replace=False)]
    index = getattr(node_names, "index", None)  # a list or _Strided: the id of a name without a dict of all
    if index is not None:
        ids = {d["node"]: index(d["node"]) for d in pick}
    else:  # the ids present, ascending (node ids index node_names)
        ids = {node_names[i]: i for i in np.flatnonzero(np.bincount(rec["node"])).tolist()}
    wanted = np.array([ids[d["node"]] for d in pick], np.int64)
    for d, r in zip(pick, _node_rows(rec, wanted, node_sorted)):
        cert = np.isin(r["line"], d["certifying_lines"])
        others = np.flatnonzero(~cert & ~np.isin(r["line"], d["outlier_lines"]))
        more = rng.choice(others, size=min(extra, len(others)), replace=False) if len(others) else others
        r = r[np.r_[np.flatnonzero(cert), more].astype(np.int64)]
        w = np.column_stack([r["x"], r["y"]])
        gd, gh = row_precisions(r, opts)
        zr, a = node_heights(r, opts, node_names)
        low, up = annulus_bounds(r["range"], zr, opts.eps_s, gd, gh, a)
        circles, lines = _reference_constraints(w, low, up, r["orientation"].astype(int), gd)
        b, _, _, feas = region_check(circles, lines, (d["x"], d["y"]), 0, opts.tolerate, TAU)
        if feas and b > d["bound_m"] + 1e-3:
            raise CheckFailedError(f"node {d['node']}: certified bound {d['bound_m']:.4f} m is below the farthest "
                                   f"consistent point {b:.4f} m; not reporting it.")
    return len(pick)


def _node_rows(rec: np.ndarray, wanted: np.ndarray, node_sorted: bool = False) -> list[np.ndarray]:
    """The rows of each node id of ``wanted``, in ``rec``'s order: ``rec[rec["node"] == w]`` for each ``w``.

    ``node_sorted`` (ids never decrease): each node's rows are one run, found by binary search.
    Else one pass over the ids (:func:`_rows_of_nodes`; ``np.isin`` over a 10^6-row bucket costs
    ~2x more: a strided scan of the 77-byte records is memory-bound, numpy's makes more of them).
    """
    node = rec["node"]
    if node_sorted:
        return [rec[bisect.bisect_left(node, w):bisect.bisect_right(node, w)] for w in wanted.tolist()]
    sub = take_records(rec, _rows_of_nodes(node, wanted))
    return [sub[sub["node"] == w] for w in wanted.tolist()]


def _node_rows_reference(rec: np.ndarray, wanted: np.ndarray) -> list[np.ndarray]:
    """:func:`_node_rows` as ``check_bounds`` selected them before (``np.isin``, then by node)."""
    sub = rec[np.isin(rec["node"], wanted)]
    return [sub[sub["node"] == w] for w in wanted.tolist()]


def _rows_of_nodes(node: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """The rows (ascending) whose node id is one of ``wanted`` (ids >= 0): ``np.flatnonzero(np.isin(node, wanted))``."""
    top = int(wanted.max()) + 1 if len(wanted) else 0
    hit = np.zeros(top, np.bool_)
    hit[wanted] = True
    out = np.empty(len(node), np.int64)  # lazily mapped pages: only the hits' are touched
    return out[:_rows_of_kernel(node, hit, out)].copy()


@njit(cache=True, nogil=True)
def _rows_of_kernel(node, hit, out):  # pragma: no cover - numba
    """Write the rows ``i`` with ``hit[node[i]]`` (ids past ``hit`` miss) into ``out``; their count."""
    top = hit.shape[0]
    k = 0
    for i in range(node.shape[0]):
        v = node[i]
        if 0 <= v < top and hit[v]:
            out[k] = i
            k += 1
    return k


# ---------------------------------------------------------------------------------------------
# streaming a whole log

@dataclass
class LocalizeResult:
    """What :func:`localize_log` returns: per-node results, the bad rows, and counts."""

    nodes: list[dict]
    bad_rows: list[BadRow]
    n_bad: int
    rows: int
    has_orientation: bool
    options: LocalizeOptions
    checked: int = 0
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The ``--json`` document: ``nodes`` (every field of :func:`localize_records`) and ``bad_rows``."""
        loc = [d for d in self.nodes if d["x"] is not None]
        return {"nodes": self.nodes, "bad_rows": [b.to_dict() for b in self.bad_rows],
                "bad_rows_total": self.n_bad, "rows": self.rows,
                "summary": {"nodes": len(self.nodes), "localized": len(loc),
                            "outliers": sum(d["outliers"] for d in self.nodes),
                            "flagged": sum(1 for d in self.nodes if d["flags"]),
                            "worst_bound_m": max((d["bound_m"] for d in loc), default=None),
                            "bounds_rechecked": self.checked,
                            **({"secure_accepted": sum(1 for d in self.nodes if d["secure"]["accepted"])}
                               if self.options.secure else {})},
                "options": {"eps_s": self.options.eps_s, "gamma_d": self.options.gamma_d,
                            "gamma_h": self.options.gamma_h, "node_height_max": self.options.node_height_max,
                            "precision": self.options.precision, "secure": self.options.secure,
                            "tolerate": self.options.tolerate},
                "assumptions": self.options.assumptions(),
                "terrain": self.extra.get("terrain", _flat_statement())}


class _Strided:
    """The names of bucket ``b`` of ``n`` (node ids b, b + n, b + 2n, ...) indexed by node id."""

    def __init__(self, names: list[str], b: int, n: int):
        self.names, self.b, self.n = names, b, n

    def __getitem__(self, i: int) -> str:
        return self.names[(int(i) - self.b) // self.n]

    def index(self, name: str) -> int:
        """The node id of ``name`` (as ``list.index`` of the whole list of names)."""
        return self.b + self.n * self.names.index(name)


def _solve_bucket(task) -> tuple[np.ndarray, np.ndarray, _Columns | None, int]:
    """Deduplicate and localize one bucket (in a worker process or inline).

    ``task`` = (the bucket: its records, its spill file, or None for a pool worker's inherited
    bucket ``b``; bucket index ``b``; buckets; the bucket's node names (ids b, b + n, ...); options;
    solve; skip bad rows; check sample; node ids known non-decreasing, :func:`check_bounds`).
    Returns the duplicates' lines and the lines they repeat, the nodes' results as
    :class:`_Columns` (the caller makes the dicts, :func:`columns_dicts`; None when not solved: bad
    rows stop the run unless skipped, and a bucket with duplicates is not solved then) and how many
    bounds were re-checked.
    """
    part, b, n, names, opts, solve, skip_bad_rows, sample, node_sorted = task
    part = _load_bucket(_INHERITED_PARTS[b] if part is None else part)  # None: the pool's, inherited
    dup, first = find_duplicates(part)
    dup_lines, first_lines = part["line"][dup], first[dup]
    if not solve or (dup.any() and not skip_bad_rows):
        return dup_lines, first_lines, None, 0
    if dup.any():
        part = part[~dup]
    names = _Strided(names, b, n) if n > 1 else names
    out = _localize_out(part, opts, names)
    if out is None:
        return dup_lines, first_lines, _EMPTY, 0
    cols = node_columns(out)
    checked = check_bounds(part, _lazy_dicts(cols, names), opts, names, sample=sample,
                           node_sorted=node_sorted) if sample else 0
    return dup_lines, first_lines, cols, checked


class _LazyDict:
    """One node's result dict as :func:`check_bounds` reads it: ``x`` of every node, the rest of a sampled few.

    The dict itself is made on first use (:func:`columns_dicts` of that node alone), so a worker
    checking 9 nodes of a bucket makes 9 dicts, not ~2,800 (the caller makes them all, once).
    """

    __slots__ = ("cols", "names", "j", "x", "d")

    def __init__(self, cols: _Columns, names: _NodeNames | None, j: int, x: float | None):
        self.cols, self.names, self.j, self.x = cols, names, j, x
        self.d: dict | None = None

    def __getitem__(self, key: str) -> Any:
        if key == "x":
            return self.x
        d = self.d
        if d is None:
            d = self.d = columns_dicts(_take_columns(self.cols, [self.j]), self.names)[0]
        return d[key]


def _lazy_dicts(cols: _Columns, names: _NodeNames | None) -> list:
    """The nodes' result dicts, each made only when a key other than ``x`` is read (:class:`_LazyDict`)."""
    x = cols.values[:, 0].astype(object)
    x[~cols.loc] = None
    return [_LazyDict(cols, names, j, v) for j, v in enumerate(x.tolist())]


#: A pool worker's buckets (:meth:`_Buckets.parts`), inherited at the fork (not pickled): a task of
#: bucket ``b`` without its part solves ``_INHERITED_PARTS[b]``.
_INHERITED_PARTS: list = []


def _worker_init(opts: LocalizeOptions, parts: list | None = None) -> None:
    """A pool worker: serial numba kernels (the pool's processes are the parallelism), then warm up.

    ``parts``: the buckets, in the parent's memory at the fork (``initargs`` of a forked pool are
    inherited, not pickled), so a worker reads its bucket's rows without a copy.

    The parallel least squares (``trilaterate_csr`` above ``PARALLEL_MIN_NODES`` nodes) would start
    one OpenMP thread per core in every worker: on a machine the workers already fill, the threads
    only contend (and spin); the serial kernel gives the same bits (``tests/test_trilateration.py``)
    for ~6 % less CPU per bucket (docs/decisions/localize.md).
    """
    global _INHERITED_PARTS
    _INHERITED_PARTS = parts or []
    serial_kernels_here(True)
    _keep_freed_memory()
    _warm_up(opts)


def _keep_freed_memory() -> None:
    """In a pool worker, glibc's malloc keeps freed arrays in its heap, for the next bucket's to reuse.

    By default a large array is mapped anew and unmapped when freed (or the heap's top given back),
    and the kernel zeroes the pages again at their first write: ~1-2 % of a worker's CPU (perf,
    docs/decisions/perf.md §12e). The worker is ours and short-lived: it keeps what it freed (at
    most its peak) until it exits. Elsewhere (not glibc), the allocator stays as it is.
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 1 << 30)  # M_TRIM_THRESHOLD: keep up to 1 GiB of freed heap
        libc.mallopt(-3, 1 << 25)  # M_MMAP_THRESHOLD: map only arrays above 32 MiB (glibc's maximum)
    except (OSError, AttributeError):
        pass


def _warm_up(opts: LocalizeOptions | None = None) -> None:
    """Load the numba kernels a bucket runs (from numba's cache), in the parent and in each worker.

    In the parent during the read (:func:`_warm_up_here`; the workers inherit them), then in each
    worker (nearly free).

    Every kernel a bucket runs: the duplicate test, the solve and the re-check (with the run's
    options, so ``secure`` loads its region kernel too).
    """
    ang = np.radians(np.arange(0, 360, 60))
    rec = np.zeros(6, RECORD_DTYPE)
    rec["line"] = np.arange(2, 8)
    rec["x"], rec["y"] = 50 + 30 * np.cos(ang), 40 + 30 * np.sin(ang)
    rec["z"], rec["range"], rec["orientation"], rec["quality"] = 15.0, math.hypot(30.0, 15.0), -1, np.nan
    opts = opts or LocalizeOptions()
    try:
        find_duplicates(rec)
        check_bounds(rec, localize_records(rec, opts, ["A"]), opts, ["A"], sample=1)
    except Exception:  # noqa: BLE001 - only a warm-up: a real failure surfaces in the real task
        pass


def _fork_is_safe() -> bool:
    """Whether a forked child can still run numba's parallel kernels (``trilaterate_csr``).

    Once this process has started numba's OpenMP (or workqueue) threads, a forked child that uses
    them is killed ("fork() called from a process already using GNU OpenMP"); only the TBB layer
    survives a fork. So the pool is forked only before any parallel kernel ran here.
    """
    try:
        from numba.np.ufunc import parallel as numba_parallel
    except ImportError:  # pragma: no cover - numba's layout changed: do not risk it
        return False
    if not getattr(numba_parallel, "_is_initialized", True):
        return True
    import numba

    return numba.threading_layer() == "tbb"


def _can_fork(workers: int) -> bool:
    """Whether :func:`_pool` would fork ``workers`` processes here now."""
    import multiprocessing as mp

    return (workers >= 2 and "fork" in mp.get_all_start_methods() and not mp.current_process().daemon
            and _fork_is_safe())


def _warm_up_here(opts: LocalizeOptions) -> threading.Thread:
    """:func:`_warm_up` of the workers' (serial) kernels in this process, in a thread started now.

    Run while the log is read: the workers, forked after the read, inherit the loaded kernels
    (~0.1 s CPU once, instead of once per worker after the fork). Only serial kernels run, so
    :func:`_fork_is_safe` stays true.
    """
    def warm() -> None:
        serial_kernels_here(True)
        _warm_up(opts)

    thread = threading.Thread(target=warm, name="skyloc-warm-up", daemon=True)
    thread.start()
    return thread


def _pool(workers: int, opts: LocalizeOptions | None = None, parts: list | None = None):
    """A pool of ``workers`` processes forked now, with the buckets ``parts`` (:func:`_worker_init`), or None.

    Fork, not spawn: the workers need no import of the caller's main module (a script without a
    ``__main__`` guard works), start in milliseconds and see the parent's memory as it is now:
    :func:`localize_log` forks them after the read, so buckets kept in memory reach them without a
    copy. They use numpy and numba only (no thread of ours runs at the fork; pyarrow's, where a
    block needed it, are never used by a worker). None (the buckets are then solved in this
    process) where fork is unavailable or fails (no memory for the child), in a daemonic process
    (a pool's worker may not have children) and once numba's threads run here (:func:`_fork_is_safe`).
    """
    import multiprocessing as mp

    if not _can_fork(workers):
        return None
    try:
        return mp.get_context("fork").Pool(workers, initializer=_worker_init, initargs=(opts, parts))
    except OSError:  # fork refused (e.g. strict overcommit): solve here
        return None


def localize_log(path: str | os.PathLike | list, opts: LocalizeOptions | None = None, skip_bad_rows: bool = False,
                 chunk_rows: int = 500_000, bucket_rows: int = 1_000_000,
                 progress: Callable[[str], None] | None = None, check_sample: int = 100,
                 frame: LocalFrame | None = None, workers: int | None = None) -> LocalizeResult:
    """Localize every node of a range log (streamed; memory bounded by ``chunk_rows`` and ``bucket_rows``).

    Per node: least-squares trilateration of the ground distances (Eq. 3.8) over every range not
    proved an outlier, and a certified error bound under the error model of Sec. 3.2 (eps_s,
    gamma_d, gamma_h; :mod:`skyloc.localize.certify`); the triple of ranges with the best
    Eq. (3.9) value is reported with its beta_min and d_min.

    Parameters
    ----------
    path : str or PathLike, or a list of them
        The range log (format: :mod:`skyloc.localize.rangelog`); several logs are localized
        together, a node's ranges combined across them (:mod:`skyloc.localize.multilog`).
    opts : LocalizeOptions, optional
        Error model and rules (default: the field model, eps_s = 0.10 m, gamma_d = gamma_h = 1 m,
        antennas up to 2 m).
    skip_bad_rows : bool, default False
        Localize from the good rows and report the bad ones, instead of raising.
    chunk_rows, bucket_rows : int
        Rows read per chunk and rows per node bucket (bounded memory).
    progress : callable, optional
        Called with a one-line progress message (the CLI prints it on stderr).
    check_sample : int, default 100
        Nodes whose certified bound is re-checked independently (:func:`check_bounds`).
    frame : LocalFrame, optional
        The :class:`~skyloc.field.geodesy.LocalFrame` of a WGS84 log; the nodes then also get
        ``lat``/``lon``.
    workers : int, optional
        Processes solving buckets in parallel (default: the machine's cores, at most the number
        of buckets; 1 solves in this process), and threads parsing the log's blocks ahead. A log of
        one bucket is always solved here.

    Returns
    -------
    LocalizeResult
        ``nodes``: one dict per node (``x``, ``y``, ``bound_m``, ``reason``, ``outliers``,
        ``triple``, ...), the bad rows and counts.

    Raises
    ------
    InputFileError
        wrong header, empty or missing file, WGS84 log without ``frame``; bad rows unless
        ``skip_bad_rows`` (the exception carries them: ``exc.bad_rows``, ``exc.n_bad``).
    CheckFailedError
        a certified bound failed its independent re-check (:func:`check_bounds`).

    Examples
    --------
    Six waypoints 30 m around a node at (50, 40), the drone at 15 m, exact ranges:

    >>> import os, tempfile
    >>> from skyloc.localize import write_range_log
    >>> ang = np.radians(np.arange(0, 360, 60))
    >>> wx, wy = 50 + 30 * np.cos(ang), 40 + 30 * np.sin(ang)
    >>> path = os.path.join(tempfile.mkdtemp(), "ranges.csv")
    >>> _ = write_range_log(path, np.arange(6.0), ["A"] * 6, wx, wy, np.full(6, 15.0),
    ...                     np.hypot(30.0, 15.0) * np.ones(6))
    >>> node = localize_log(path).nodes[0]        # the field defaults: a GPS drone, antennas 0-2 m
    >>> node["node"], round(node["x"], 3), round(node["y"], 3), node["reason"], round(node["bound_m"], 3)
    ('A', 50.0, 40.0, 'localized', 2.486)
    >>> exact = LocalizeOptions(gamma_d=0.0, gamma_h=0.0, node_height_max=0.0)   # RTK, ground antennas
    >>> node = localize_log(path, exact).nodes[0]
    >>> round(node["triple"]["eq39_m"], 4), round(node["bound_m"], 3)    # Eq. (3.9); certified
    (0.2236, 0.129)
    """
    from .multilog import frame_of, open_range_logs

    opts = opts or LocalizeOptions()
    paths = [Path(p) for p in path] if isinstance(path, (list, tuple)) else [Path(path)]
    reader = open_range_logs(paths, chunk_rows, frame)  # several logs: one per sortie (multilog)
    path = reader.path
    if frame is None:  # a joined log names its frame: the nodes get lat/lon too
        frame = frame_of(reader.readers[0] if hasattr(reader, "readers") else reader)
    log_bytes = sum(p.stat().st_size for p in paths)
    est_rows = max(1, log_bytes // 40)
    buffers = RecordPool()
    buckets = _Buckets(max(1, math.ceil(est_rows / bucket_rows)), None, buffers, in_memory_rows(log_bytes))
    n_workers = min(buckets.n, os.cpu_count() or 1) if workers is None else min(buckets.n, int(workers))
    for r in getattr(reader, "readers", [reader]):  # pyarrow blocks parsed ahead in threads (RangeLogReader.chunks)
        r.threads = max(1, (os.cpu_count() or 1) if workers is None else int(workers))
        r.buffers = buffers if buckets.n > 1 else None  # one bucket keeps every chunk
    pool = None
    warm = _warm_up_here(opts) if buckets.n > 1 and _can_fork(n_workers) else None
    try:
        for rec in reader.chunks():
            buckets.add(rec)
            if progress:
                progress(f"read {reader.rows:,} rows")
        parts = buckets.parts()
        if warm is not None:
            warm.join()
        pool = _pool(n_workers, opts, parts) if buckets.n > 1 else None  # forked now: they see the parts
        results: list[dict] = []
        ids = [np.empty(0, np.int64)]  # the results' node ids, bucket after bucket
        checked = 0
        per_bucket = max(1, math.ceil(check_sample / buckets.n)) if check_sample else 0
        solve = skip_bad_rows or not reader.n_bad  # else keep scanning for duplicates, solve nothing
        tasks = [(None if pool is not None else part, b, buckets.n,
                  reader.node_names[b::buckets.n] if buckets.n > 1 else reader.node_names,
                  opts, solve, skip_bad_rows, per_bucket, ordered)
                 for b, (part, ordered) in enumerate(zip(parts, buckets.node_sorted()))]
        done = pool.imap(_solve_bucket, tasks) if pool is not None else map(_solve_bucket, tasks)
        for dup_lines, first_lines, cols, n_checked in done:
            if len(dup_lines):
                reader.add_bad(dup_lines, [f"duplicate of line {f}" for f in first_lines])
            if cols is not None and not (reader.n_bad and not skip_bad_rows):
                results += columns_dicts(cols, reader.node_names)  # the dicts made here, once (_Columns)
                ids.append(cols.ids)
                checked += n_checked
                if progress:
                    progress(f"localized {len(results):,} nodes")
        bad = sorted(reader.bad_rows, key=lambda b: b.line)
        if reader.n_bad and not skip_bad_rows:
            exc = bad_rows_error(path, bad, reader.n_bad)
            exc.bad_rows, exc.n_bad = bad, reader.n_bad  # declared on InputFileError (the CLI lists them)
            raise exc
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
        if warm is not None:
            warm.join()
        buckets.close()
    # in the log's node order: node id i is node_names[i] (one id a name), so by id
    results = [results[i] for i in np.argsort(np.concatenate(ids), kind="stable").tolist()]
    if frame is not None:  # positions also on the map
        loc = [d for d in results if d["x"] is not None]
        if loc:
            lat, lon = frame.to_wgs84(np.array([[d["x"], d["y"]] for d in loc]))
            for d, a, b in zip(loc, np.atleast_1d(lat), np.atleast_1d(lon)):
                d["lat"], d["lon"] = float(a), float(b)
    return LocalizeResult(nodes=results, bad_rows=bad, n_bad=reader.n_bad, rows=reader.rows,
                          has_orientation=reader.has_orientation, options=opts, checked=checked)
