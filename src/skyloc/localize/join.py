"""From a flight log and a ranging file to the range log ``skyloc localize`` reads (``skyloc join``).

Per range at ranging-clock time t_r, the drone's logged position at flight-clock time
t_f = t_r + offset(t_r), linearly interpolated between the two flight-log samples around it, and
the bounds of that row's position error (docs/decisions/join.md, Sec. 3):

    gamma_d = K eph + |v_h| U_tau + a_h dt^2 / 8,     gamma_h = K epv + |v_z| U_tau + a_z dt^2 / 8

(K = :data:`SIGMA_FACTOR` times the autopilot's 1-sigma accuracy, the larger of the two samples;
U_tau the clock-offset uncertainty times the speed of that segment; the last term the largest
deviation of a path with acceleration a from the chord over a sample interval dt).

**Clock alignment** (:func:`estimate_clock_offset`): the nodes do not move, so the right offset is
the one at which every node's ranges fit one fixed position best. Cost J(tau) = sum over nodes of
the Huber loss of the residuals |W(t_r + tau) - P_n| - s after the best P_n (Gauss-Newton per node,
vectorised over nodes). A coarse grid over every offset that overlaps the two clocks (algebraic
linear trilateration, cheap: every 2 s on ~4000 rows, then every 0.5 s around its 5 best minima),
then a fine grid (geometric cost, 0.05 s) around its 3 best minima; offsets that leave more rows
outside the flight than the best overlap are not candidates (a lawnmower fits a shifted copy of
itself with shifted nodes), a second minimum within 2x the best cost is refused as ambiguous; the
vertex of a
parabola through the three lowest points is the estimate. Uncertainty: the larger of the
curvature standard error (sigma^2 / J'') and a bootstrap over nodes (the per-node costs on the
fine grid resampled 200 times), times 3. Drift: the same on each half of the ranging span; kept
when the two halves differ by more than their combined uncertainty.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputFileError, ParameterError

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame
    from ..flightlog.ranges import RangeSet
    from ..flightlog.track import FlightTrack

__all__ = ["SIGMA_FACTOR", "ClockOffset", "JoinResult", "estimate_clock_offset", "join_ranges",
           "write_joined_log", "FRAME_PREFIX"]

#: Bound = K x the autopilot's 1-sigma accuracy. For a circular Gaussian horizontal error with
#: eph = its RMS radius, P(|e| > 3 eph) = exp(-9) = 1.2e-4; vertically P(|e| > 3 epv) = 0.27 %.
SIGMA_FACTOR = 3.0
#: A flight-log gap longer than this (s) gives no interpolated position (the path is unknown there).
MAX_GAP_S = 1.0
#: The first line of a joined log: the local frame of its x, y (JSON of LocalFrame.to_dict).
FRAME_PREFIX = "# skyloc-frame "
#: Huber threshold (m) of the clock-alignment cost: NLOS ranges weigh linearly, not quadratically.
HUBER_M = 2.0


@dataclass
class ClockOffset:
    """flight clock - ranging clock, at the ranging time ``t_ref`` (+ ``drift`` s/s away from it)."""

    offset_s: float
    uncertainty_s: float
    method: str                   # "auto" or "given"
    drift: float = 0.0
    t_ref: float = 0.0
    sigma_s: float | None = None  # auto: the standard error before the factor 3
    residual_m: float | None = None
    rows_used: int = 0
    nodes_used: int = 0
    halves: list = field(default_factory=list)

    def at(self, t_r: np.ndarray) -> np.ndarray:
        """The offset at ranging times ``t_r``."""
        return self.offset_s + self.drift * (np.asarray(t_r, float) - self.t_ref)

    def to_dict(self) -> dict:
        """The JSON keys ``clock_offset_s``, ``clock_offset_uncertainty_s``, ... (issue 25)."""
        return {"clock_offset_s": self.offset_s, "clock_offset_uncertainty_s": self.uncertainty_s,
                "clock_offset_method": self.method, "clock_drift_s_per_s": self.drift,
                "clock_offset_t_ref_s": self.t_ref, "clock_offset_sigma_s": self.sigma_s,
                "clock_fit_residual_m": self.residual_m, "clock_fit_rows": self.rows_used,
                "clock_fit_nodes": self.nodes_used, "clock_offset_halves": self.halves}


# -- the clock-alignment cost ------------------------------------------------------------------
def _subsample(ranges, per_node: int, total: int, rng) -> np.ndarray:
    """Row indices: up to ``per_node`` rows of each node spread over its time, at most ``total``."""
    order = np.argsort(ranges.node, kind="stable")
    counts = np.bincount(ranges.node, minlength=len(ranges.node_names))
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    per = max(6, min(per_node, total // max(1, int((counts >= 6).sum()))))
    out = []
    for k in np.flatnonzero(counts >= 6):
        idx = order[starts[k]:starts[k] + counts[k]]
        if len(idx) > per:
            idx = idx[np.linspace(0, len(idx) - 1, per).astype(np.int64)]
        out.append(idx)
    return np.sort(np.concatenate(out)) if out else np.zeros(0, np.int64)


def _positions(track, tf):
    return (np.interp(tf, track.t, track.x), np.interp(tf, track.t, track.y),
            np.maximum(np.interp(tf, track.t, track.z), 0.0))


def _algebraic_cost(node, n_nodes, wx, wy, z, s, ok):
    """Sum over nodes of the residual of the linear trilateration s^2 - z^2 = |w - P|^2 (coarse)."""
    w = ok.astype(float)
    b = (s * s - z * z - wx * wx - wy * wy) * w
    ax, ay = -2 * wx * w, -2 * wy * w

    def S(v):
        return np.bincount(node, v, n_nodes)

    A = np.empty((n_nodes, 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2] = S(ax * ax), S(ax * ay), S(ax * w)
    A[:, 1, 1], A[:, 1, 2], A[:, 2, 2] = S(ay * ay), S(ay * w), S(w)
    A[:, 1, 0], A[:, 2, 0], A[:, 2, 1] = A[:, 0, 1], A[:, 0, 2], A[:, 1, 2]
    rhs = np.stack([S(ax * b), S(ay * b), S(b)], axis=1)
    A += np.eye(3) * 1e-9 * (np.trace(A, axis1=1, axis2=2)[:, None, None] + 1.0)
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    res = S(b * b) - np.einsum("ij,ij->i", sol, rhs)
    cnt = S(w)
    return np.where(cnt >= 4, np.maximum(res, 0.0), 0.0), sol[:, :2]


def _geometric_cost(node, n_nodes, wx, wy, z, s, ok, p0, iters: int = 4):
    """Per-node Huber cost after a Gauss-Newton fit of each node's fixed ground position (fine)."""
    px, py = p0[:, 0].copy(), p0[:, 1].copy()
    w0 = ok.astype(float)
    for _ in range(iters):
        dx, dy = px[node] - wx, py[node] - wy
        d = np.sqrt(dx * dx + dy * dy + z * z) + 1e-9
        r = d - s
        w = w0 * np.minimum(1.0, HUBER_M / np.maximum(np.abs(r), 1e-12))
        jx, jy = dx / d, dy / d
        a11 = np.bincount(node, w * jx * jx, n_nodes) + 1e-9
        a12 = np.bincount(node, w * jx * jy, n_nodes)
        a22 = np.bincount(node, w * jy * jy, n_nodes) + 1e-9
        b1, b2 = np.bincount(node, w * jx * r, n_nodes), np.bincount(node, w * jy * r, n_nodes)
        det = a11 * a22 - a12 * a12
        det = np.where(np.abs(det) < 1e-12, 1e-12, det)
        px -= (a22 * b1 - a12 * b2) / det
        py -= (a11 * b2 - a12 * b1) / det
    d = np.sqrt((px[node] - wx) ** 2 + (py[node] - wy) ** 2 + z * z)
    r = np.abs(d - s)
    hub = np.where(r <= HUBER_M, 0.5 * r * r, HUBER_M * (r - 0.5 * HUBER_M)) * w0
    return np.bincount(node, hub, n_nodes), r, np.column_stack([px, py])


def _vertex(x, y):
    """Vertex of the parabola through the minimum of ``y`` and its neighbours (and its curvature)."""
    i = int(np.clip(np.argmin(y), 1, len(y) - 2))
    x0, x1, x2 = x[i - 1:i + 2]
    y0, y1, y2 = y[i - 1:i + 2]
    h = x1 - x0
    if not np.isfinite([y0, y1, y2]).all():
        return float(x[np.argmin(y)]), 0.0
    curv = (y0 - 2 * y1 + y2) / (h * h)
    if curv <= 0:
        return float(x[np.argmin(y)]), 0.0
    return float(x1 - h * (y2 - y0) / (2 * (y0 - 2 * y1 + y2))), float(curv)


def _fine(track, ranges, idx, lo, hi, step, p0):
    """Geometric cost per node on a grid of offsets in [lo, hi]; (grid, per-node costs, valid rows)."""
    grid = np.arange(lo, hi + step / 2, step)
    node, s, tr = ranges.node[idx], ranges.range[idx], ranges.time[idx]
    n_nodes = len(ranges.node_names)
    costs = np.empty((len(grid), n_nodes))
    inside = np.empty(len(grid))
    p = p0
    for g, tau in enumerate(grid):
        tf = tr + tau
        ok = (tf >= track.t[0]) & (tf <= track.t[-1])
        wx, wy, z = _positions(track, tf)
        costs[g], _, p = _geometric_cost(node, n_nodes, wx, wy, z, s, ok, p)
        inside[g] = ok.mean()
    return grid, costs, inside


def estimate_clock_offset(track: FlightTrack, ranges: RangeSet, step: float = 0.5, fine_step: float = 0.05,
                          max_rows: int = 20_000, seed: int = 0, drift: bool = True) -> ClockOffset:
    """The offset flight clock - ranging clock that makes the ranges most consistent with fixed nodes.

    Parameters
    ----------
    track : :class:`~skyloc.flightlog.track.FlightTrack`.
    ranges : :class:`~skyloc.flightlog.ranges.RangeSet`.
    step, fine_step : coarse and fine grid steps (s).
    max_rows : rows used (spread over nodes and time).
    drift : also estimate a linear drift from the two halves of the ranging span.

    Raises
    ------
    InputFileError
        the two files never overlap, the drone did not move enough to tell offsets apart, or no
        offset makes the ranges consistent with fixed nodes.
    """
    rng = np.random.default_rng(seed)
    idx = _subsample(ranges, 400, max_rows, rng)
    if len(idx) < 12:
        raise InputFileError("clock alignment needs at least 6 ranges to each of 2 nodes; give --clock-offset "
                             "SECONDS instead.")
    n_nodes = len(ranges.node_names)
    node, s, tr = ranges.node[idx], ranges.range[idx], ranges.time[idx]
    lo, hi = track.t[0] - tr.max(), track.t[-1] - tr.min()
    if hi - lo > 2e6:
        raise InputFileError("the ranging and flight clocks span more than 23 days together: give "
                             "--clock-offset SECONDS (e.g. from the UTC times of both devices).")
    # two levels: every overlap at ``4 step`` on a fifth of the rows, then ``step`` around its 5 best
    few = slice(None, None, max(1, len(idx) // 4000))
    wide = np.arange(lo, hi + 4 * step, 4 * step)
    c1, f1 = _scan(track, tr[few], node[few], s[few], n_nodes, wide)
    c1[f1 < f1.max() - 0.05] = np.inf
    near = [np.arange(m - 8 * step, m + 8 * step + step / 2, step) for m in _local_minima(wide, c1, 5, 10.0)]
    coarse = np.unique(np.concatenate(near)) if near else wide
    cost, frac = _scan(track, tr, node, s, n_nodes, coarse)
    if not np.isfinite(cost).any():
        raise InputFileError("the ranging file and the flight log never overlap by half the ranges at any clock "
                             "offset: are they of the same flight? Give --clock-offset SECONDS if you know it.")
    # offsets that leave ranges outside the flight fit fewer rows, and a periodic path (a lawnmower)
    # fits a shifted copy of itself with shifted nodes: only offsets of (nearly) the best overlap count
    cost[frac < frac.max() - 0.02] = np.inf
    res, rival = None, None
    for tau0 in _local_minima(coarse, cost, 3, 10.0):  # refine the 3 best, keep the lowest
        tf = tr + tau0
        ok = (tf >= track.t[0]) & (tf <= track.t[-1])
        wx, wy, z = _positions(track, tf)
        _, p0 = _algebraic_cost(node, n_nodes, wx, wy, z, s, ok)
        cand = _refine(track, ranges, idx, tau0, 2 * step, fine_step, p0, rng)
        if res is None or cand["cost"] < res["cost"]:
            res, rival = cand, res
        elif rival is None or cand["cost"] < rival["cost"]:
            rival = cand
    if res is None:   # never: the cost is finite somewhere (checked above), so it has a lowest minimum
        raise InputFileError("no clock offset makes the ranges consistent with the flight; give "
                             "--clock-offset SECONDS.")
    scale = res["residual_m"]
    expected = SIGMA_FACTOR * float(np.nanmedian(track.eph)) if np.isfinite(track.eph).any() else 3.0
    if scale > expected + 1.0 or res["unc"] > 10.0:  # a flat cost: a large uncertainty
        raise InputFileError(
            f"no clock offset makes the ranges consistent with fixed nodes (best {res['tau']:+.2f} s leaves a "
            f"residual of {scale:.2f} m, uncertainty {res['unc']:.2f} s): the files may be of different flights, or "
            "the drone barely moved; give --clock-offset SECONDS.")
    if rival is not None and rival["cost"] < 2.0 * res["cost"]:
        raise InputFileError(
            f"the clock offset is ambiguous: {res['tau']:+.2f} s and {rival['tau']:+.2f} s fit the ranges almost "
            f"equally (residual {res['residual_m']:.2f} and {rival['residual_m']:.2f} m; a repetitive path); give "
            "--clock-offset SECONDS.")
    out = ClockOffset(offset_s=res["tau"], uncertainty_s=res["unc"], method="auto", t_ref=float(np.median(tr)),
                      sigma_s=res["sigma"], residual_m=scale, rows_used=int(len(idx)),
                      nodes_used=int(len(np.unique(node))))
    span = tr.max() - tr.min()
    if drift and span >= 120.0:
        mid = np.median(tr)
        halves = []
        for part in (tr < mid, tr >= mid):
            sub = idx[part]
            if len(np.unique(ranges.node[sub])) < 2:
                break
            try:
                h = _refine(track, ranges, sub, out.offset_s, 1.0, fine_step / 2, res["p"], rng)
            except FloatingPointError:  # pragma: no cover
                break
            halves.append((float(np.median(ranges.time[sub])), h["tau"], h["unc"]))
        if len(halves) == 2:
            (t1, a, ua), (t2, b, ub) = halves
            out.halves = [{"t_ref_s": t, "offset_s": o, "uncertainty_s": u} for t, o, u in halves]
            if abs(b - a) > math.hypot(ua, ub) and t2 > t1:
                out.drift = (b - a) / (t2 - t1)
                out.t_ref = 0.5 * (t1 + t2)
                out.offset_s = 0.5 * (a + b)
                # linear through the halves' centres: at the ends (half a span beyond them) the
                # error of the line can reach twice the larger of the two
                out.uncertainty_s = 2.0 * max(ua, ub)
    return out


def _scan(track, tr, node, s, n_nodes, grid):
    """Coarse cost (algebraic, per row) and the fraction of rows inside the flight, per offset of ``grid``."""
    cost = np.full(len(grid), np.inf)
    frac = np.zeros(len(grid))
    for g, tau in enumerate(grid):
        tf = tr + tau
        ok = (tf >= track.t[0]) & (tf <= track.t[-1])
        frac[g] = ok.mean()
        if frac[g] < 0.5:
            continue
        wx, wy, z = _positions(track, tf)
        c, _ = _algebraic_cost(node, n_nodes, wx, wy, z, s, ok)
        cost[g] = c.sum() / max(ok.sum(), 1)
    return cost, frac


def _local_minima(x, y, k: int, sep: float) -> list:
    """Up to ``k`` lowest local minima of ``y`` (finite), at least ``sep`` apart in ``x``."""
    fin = np.isfinite(y)
    n = len(y)
    idx = [i for i in np.flatnonzero(fin) if (i == 0 or not y[i - 1] < y[i]) and (i == n - 1 or not y[i + 1] < y[i])]
    out: list = []
    for i in sorted(idx, key=lambda i: y[i]):
        if all(abs(x[i] - x[j]) >= sep for j in out):
            out.append(i)
        if len(out) == k:
            break
    return [float(x[i]) for i in out]


def _refine(track, ranges, idx, center, half, step, p0, rng) -> dict:
    """Fine geometric search in center +- half: estimate, 3-sigma uncertainty, residual scale."""
    grid, costs, inside = _fine(track, ranges, idx, center - half, center + half, step, p0)
    valid = inside >= 0.5
    total = np.where(valid, costs.sum(axis=1), np.inf)
    tau, curv = _vertex(grid, total)
    # the residuals at the estimate
    tf = ranges.time[idx] + tau
    ok = (tf >= track.t[0]) & (tf <= track.t[-1])
    wx, wy, z = _positions(track, tf)
    n_nodes = len(ranges.node_names)
    c_best, r, p = _geometric_cost(ranges.node[idx], n_nodes, wx, wy, z, ranges.range[idx], ok, p0)
    m, n = int(ok.sum()), int(len(np.unique(ranges.node[idx][ok])))
    dof = max(m - 2 * n - 1, 1)
    sigma2 = 2.0 * float(c_best.sum()) / dof
    sig_curv = math.sqrt(sigma2 / curv) if curv > 0 else float("inf")
    # bootstrap over nodes: resample the rows of the per-node cost matrix
    used = np.flatnonzero(costs[valid].sum(axis=0) > 0)
    boots = []
    if len(used) >= 2 and np.isfinite(total).sum() >= 3:
        cv = np.where(valid[:, None], costs, np.inf)
        for _ in range(200):
            pick = rng.choice(used, len(used), replace=True)
            boots.append(_vertex(grid, cv[:, pick].sum(axis=1))[0])
    sig_boot = float(np.std(boots)) if boots else float("inf")
    sigma = max(sig_curv, sig_boot, 0.005)
    resid = r[ok]
    scale = float(1.4826 * np.median(resid)) if len(resid) else float("inf")
    return {"tau": tau, "sigma": sigma, "unc": SIGMA_FACTOR * sigma, "residual_m": scale, "p": p,
            "cost": float(c_best.sum()), "cost_grid": total[np.isfinite(total)]}


# -- the join ----------------------------------------------------------------------------------
@dataclass
class JoinResult:
    """The joined rows (arrays for the range log) and what was left out, with counts."""

    columns: dict
    frame: LocalFrame | None
    clock: ClockOffset
    counts: dict
    bad_rows: list


def _segment_terms(track, tf):
    """Per row: bracketing sample indices, horizontal / vertical speed and interpolation error bound."""
    t = track.t
    j = np.clip(np.searchsorted(t, tf, side="right"), 1, len(t) - 1)
    i = j - 1
    dt = t[j] - t[i]
    vx, vy, vz = (track.x[j] - track.x[i]) / dt, (track.y[j] - track.y[i]) / dt, (track.z[j] - track.z[i]) / dt
    # accelerations at the vertices (second differences), the larger of the segment's two ends
    seg_t = np.diff(t)
    sv = np.column_stack([np.diff(track.x), np.diff(track.y), np.diff(track.z)]) / seg_t[:, None]
    acc = np.zeros((len(t), 3))
    if len(t) > 2:
        acc[1:-1] = np.abs(np.diff(sv, axis=0)) / (0.5 * (seg_t[1:] + seg_t[:-1]))[:, None]
    ah = np.maximum(np.hypot(acc[i, 0], acc[i, 1]), np.hypot(acc[j, 0], acc[j, 1]))
    av = np.maximum(acc[i, 2], acc[j, 2])
    return i, j, dt, np.hypot(vx, vy), np.abs(vz), ah * dt * dt / 8, av * dt * dt / 8


def join_ranges(track: FlightTrack, ranges: RangeSet, clock: ClockOffset, sigma_factor: float = SIGMA_FACTOR,
                nlos_db: float | None = 10.0, nodes: set | None = None, heading_tolerance_deg: float = 5.0,
                accuracy: tuple[float, float] | None = None) -> JoinResult:
    """The range-log rows of ``ranges`` on ``track`` at the clock offset ``clock`` (module docstring).

    Parameters
    ----------
    sigma_factor : K of the bounds (gamma = K x 1-sigma accuracy + clock and interpolation terms).
    nlos_db : rows with rx_power - fp_power above this (dB) are left out as likely NLOS (None: kept).
    nodes : the known node ids; a row of another node is a bad row ("unknown node").
    heading_tolerance_deg : an ``antenna`` row gets the register of Tab. 7.1 whose direction is
        within this of the antenna's direction (from the heading), else no orientation.
    accuracy : (horizontal, vertical) 1-sigma metres for a log without accuracy (else refused).

    Raises
    ------
    InputFileError
        a flight log without accuracy and no ``accuracy``.
    """
    if sigma_factor <= 0 or not math.isfinite(sigma_factor):
        raise ParameterError(f"--sigma-factor {sigma_factor!r} must be a positive number.")
    eph, epv = track.eph.copy(), track.epv.copy()
    if accuracy is not None:
        eph = np.where(np.isfinite(eph), eph, accuracy[0])
        epv = np.where(np.isfinite(epv), epv, accuracy[1])
    if not (np.isfinite(eph).all() and np.isfinite(epv).all()):
        raise InputFileError(f"the flight log ({track.source}) gives no position accuracy for "
                             f"{int((~np.isfinite(eph) | ~np.isfinite(epv)).sum())} samples: pass --accuracy H,V "
                             "(1-sigma metres, horizontal and vertical) to use for them.")
    n = len(ranges)
    tf = ranges.time + clock.at(ranges.time)
    bad: list[tuple[int, str]] = []  # (log line, why), as JoinResult.bad_rows
    keep = np.ones(n, bool)

    def drop(mask, why):
        nonlocal keep
        idx = np.flatnonzero(mask & keep)
        bad.extend((int(ranges.line[k]), why(k)) for k in idx[:100_000])
        keep &= ~mask
        return len(idx)

    counts = {"ranges_read": n}
    if nodes is not None:
        known = np.array([name in nodes for name in ranges.node_names], bool)
        counts["unknown_node"] = drop(~known[ranges.node],
                                      lambda k: f"unknown node {ranges.node_names[ranges.node[k]]!r}")
    counts["outside_flight"] = drop((tf < track.t[0]) | (tf > track.t[-1]),
                                    lambda k: f"at flight time {tf[k]:.3f} s, outside the flight log "
                                              f"({track.t[0]:.3f}-{track.t[-1]:.3f} s)")
    i, j, dt, vh, vz, ih, iv = _segment_terms(track, np.clip(tf, track.t[0], track.t[-1]))
    counts["flight_gap"] = drop(dt > MAX_GAP_S, lambda k: f"in a {dt[k]:.1f} s gap of the flight log")
    nlos = np.zeros(n, bool)
    diff = ranges.rx_power - ranges.fp_power
    if nlos_db is not None:
        nlos = np.isfinite(diff) & (diff > nlos_db)
    counts["nlos_left_out"] = int((nlos & keep).sum())
    keep &= ~nlos
    x, y, z = _positions(track, tf)
    counts["z_clamped_to_ground"] = int(((np.interp(tf, track.t, track.z) < 0) & keep).sum())
    short = ranges.range < z
    counts["range_below_altitude"] = int((short & keep).sum())  # no ground distance (Sec. 3.2)
    keep &= ~short
    gd = sigma_factor * np.maximum(eph[i], eph[j]) + vh * clock.uncertainty_s + ih
    gh = sigma_factor * np.maximum(epv[i], epv[j]) + vz * clock.uncertainty_s + iv
    cols = {"time": tf, "node": ranges.node, "x": x, "y": y, "z": z, "range": ranges.range,
            "gamma_d": gd, "gamma_h": gh}
    if (ranges.antenna >= 0).any():
        cols["orientation"] = _orientation(track, tf, ranges.antenna, heading_tolerance_deg, counts)
    q = np.where(np.isfinite(diff), diff, ranges.rx_power)
    if np.isfinite(q).any():
        cols["quality"] = q
    cols = {k: v[keep] for k, v in cols.items()}
    counts["rows_written"] = int(keep.sum())
    return JoinResult(columns=cols, frame=track.frame, clock=clock, counts=counts, bad_rows=sorted(bad))


def _orientation(track, tf, antenna, tol_deg, counts):
    """Register index of Tab. 7.1 (psi_d = d pi/3 from local x) of each antenna row, -1 where none fits."""
    out = np.full(len(tf), -1, np.int64)
    has = antenna >= 0
    if not len(track.yaw):
        counts["antenna_without_heading"] = int(has.sum())
        return out
    yaw = np.interp(tf, track.yaw_t, np.unwrap(track.yaw))
    # compass heading (clockwise from north) -> angle from local x (east, counter-clockwise)
    ang = np.degrees(np.pi / 2 - yaw) + 60.0 * antenna
    d = np.round(ang / 60.0)
    off = np.abs(ang - 60.0 * d)
    ok = has & (off <= tol_deg)
    out[ok] = np.mod(d[ok], 6).astype(np.int64)
    counts["antenna_off_register"] = int((has & ~ok).sum())
    return out


def write_joined_log(path: str | os.PathLike, res: JoinResult, node_names: list) -> str | os.PathLike:
    """Write the joined range log: the frame line, then the columns (atomically, pyarrow's writer)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    from .._io import atomic_output

    c = res.columns
    names = np.asarray(node_names, dtype=object)
    for v in set(names.tolist()):
        if "," in v or "\n" in v or '"' in v:
            raise InputFileError(f"node id {v!r} has a comma, quote or newline; rename it in the ranging file.")
    data = {}
    for k, v in c.items():
        if k == "node":
            data[k] = pa.DictionaryArray.from_arrays(pa.array(v, pa.int32()), pa.array(names.tolist(), pa.string()))
        elif k == "orientation":
            data[k] = pa.array(np.where(v >= 0, v, 0), pa.int64(), mask=v < 0)
        else:
            data[k] = pa.array(np.round(v, 6) + 0.0)
    tab = pa.table(data)
    tab = tab.set_column(tab.schema.get_field_index("node"), "node", tab.column("node").cast(pa.string()))
    with atomic_output(path, "wb", encoding=None) as fh:
        if res.frame is not None:
            fh.write((FRAME_PREFIX + json.dumps(res.frame.to_dict(), sort_keys=True) + "\n").encode())
        fh.write((",".join(tab.column_names) + "\n").encode())  # pyarrow would quote the names
        pacsv.write_csv(tab, fh, pacsv.WriteOptions(include_header=False, quoting_style="none"))
    return path
