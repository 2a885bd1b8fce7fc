"""The OMNI localization mission (Sec. 4.3.3) simulated with the measurement model of Sec. 4.4.

The drone flies an OMNI :class:`~skyloc.planning.plan.Plan`. At every waypoint it ranges each
node within slant range r that is not yet localized (the node answers the beacon); the drone
keeps only ground distances >= d_min. Per node:

1. the rough estimate P^ is the trilateration of the first three kept measurements that come
   from (at least) two different vertical scans: the first two kept ones, then the first later
   one that makes the triple span two scans;
2. optionally an extra error uniform in [-p, p] per coordinate is added to P^ (Fig. 7.14);
3. P^ (clamped to Q) selects the diamond of the tessellation and its three ranging waypoints
   (Eqs. 4.5/4.6, :func:`~skyloc.planning.omni.omni_ranging_waypoints`);
4. once the drone has flown all three, the final estimate is the least-squares trilateration
   (Eq. 3.8) of the three measurements kept there; the node is then localized and stops answering.

Nodes that cannot be localized get a reason code of
:data:`~skyloc.mission.result.NOT_LOCALIZED_REASONS`.

:func:`simulate_omni` is vectorized over nodes: it streams (waypoint, node) pairs scan by scan
(on a vertical scan the waypoints within reach of a node are a contiguous run of waypoint
numbers, so pairs are generated arithmetically, grouped by node, and only for nodes that still
answer) and updates per-node state with array operations. The measurement of each pair is keyed
(:func:`~skyloc.model.ranging.measure_keyed`), so it can be recomputed anywhere.
:func:`simulate_omni_reference` is the literal loop, waypoint by waypoint and node by node, with
the brute-force tessellation oracle and scipy trilateration;
the tests check both give the same estimates.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.errors import ground_error_instrumental
from ..model.geometry import beta_min as _beta_min
from ..model.ranging import keyed_uniforms, measure_keyed
from ..model.trilateration import COLLINEAR, trilaterate, trilaterate_reference
from ..planning.omni import (
    OmniDesign,
    design_from_plan,
    omni_ranging_waypoints,
    omni_ranging_waypoints_reference,
    waypoint_index,
)
from ..planning.plan import Plan
from ..scenario import Scenario
from .flight import ScanLayout, reach, scan_pairs
from .result import MissionResult

__all__ = [
    "simulate_omni",
    "simulate_omni_reference",
    "REASON_LOCALIZED",
    "REASON_TOO_FEW",
    "REASON_DEGENERATE",
    "REASON_NOT_FLOWN",
    "REASON_OUT_OF_RANGE",
    "REASON_OTHER",
]

(
    REASON_LOCALIZED,
    REASON_TOO_FEW,
    REASON_DEGENERATE,
    REASON_NOT_FLOWN,
    REASON_OUT_OF_RANGE,
    REASON_OTHER,
) = range(6)

#: Pseudo waypoint index of the keyed stream that draws the injected P^ error (never a real index).
_PHAT_STREAM = (1 << 62) - 1
_NEVER = np.iinfo(np.int64).max


def _trilaterate(anchors, ranges):
    """Batched Eq. (3.8) least squares (no side hint: collinear anchors are reported)."""
    a = np.asarray(anchors, float)
    return trilaterate(a, ranges, x0=np.full((a.shape[0], 2), np.nan))


def _status_reason(status: np.ndarray) -> np.ndarray:
    return np.where(status == COLLINEAR, REASON_DEGENERATE, REASON_OTHER)


def _p_hat_noise(key: int, nodes_idx, p_hat_err: float) -> np.ndarray:
    """The injected rough-estimate error of each node, uniform in [-p, p]^2 (keyed by node)."""
    u = keyed_uniforms(key, _PHAT_STREAM, np.asarray(nodes_idx, np.int64), n_streams=2)
    return p_hat_err * (2.0 * u.T - 1.0)


def _diagnostics(nodes, estimates, final_xy, design: OmniDesign, scenario: Scenario):
    """beta_min and the Eq. (3.9) bound of the actual final geometry of each node (NaN if none)."""
    n = len(nodes)
    beta = np.full(n, np.nan)
    bound = np.full(n, np.nan)
    has = np.isfinite(final_xy).all(axis=(1, 2))
    if has.any():
        b = _beta_min(nodes[has], final_xy[has])
        dmin = np.hypot(*(final_xy[has] - nodes[has][:, None, :]).transpose(2, 0, 1)).min(1)
        beta[has] = b
        with np.errstate(divide="ignore", invalid="ignore"):
            bound[has] = ground_error_instrumental(
                dmin, scenario.drone.h, scenario.radio.eps_s
            ) / np.sin(b / 2)
    return beta, bound


def simulate_omni(
    plan: Plan,
    nodes: np.ndarray,
    scenario: Scenario,
    seed: int,
    p_hat_err: float = 0.0,
    alias_retry: bool = False,
    final_below_d_min: bool = False,
    chunk_pairs: int = 1_000_000,
) -> MissionResult:
    """Simulate one OMNI mission over ``nodes`` (n, 2); vectorized over nodes.

    Parameters
    ----------
    plan : an OMNI plan (:func:`~skyloc.planning.omni.plan_omni`).
    nodes : (n, 2) true positions.
    scenario : the world the drone flies in (radio and drone errors used for the measurements).
    seed : integer key of the measurement noise (pair (waypoint i, node j) always gets the same noise).
    p_hat_err : extra error injected in each rough estimate, uniform in [-p_hat_err, p_hat_err] per coordinate.
    alias_retry : if the ranging waypoints of P^ cannot localize the node (out of range, distance
        below d_min, not on the path), try once those of the mirror image of P^ across the line
        of its three rough anchors (the alias of Fig. 3.8a; docs/decisions/ch4.md). Off by
        default: the thesis has no such retry.
    final_below_d_min : the final trilateration uses whatever ground distances the drone measured
        at the three ranging waypoints, even below d_min (it "locally saves all the ground distance
        measurements for the nodes not yet localized", Sec. 4.3.3). With a correct diamond this
        changes nothing (Theorem 3 guarantees d >= d_min there); with a wrong one (a perturbed P^,
        Fig. 7.14) it trilaterates with bad geometry instead of giving up. Off by default.
    chunk_pairs : about how many (waypoint, node) pairs are measured per step (bounds memory).

    Returns
    -------
    MissionResult with ``extra``: ``p_hat`` (n, 2), ``rough_error`` (n,), ``rough_waypoints`` (n, 3),
    ``case`` (n,) 45/46 (Eq. 4.5 or 4.6, 0 if none), ``same_diamond`` (n,) whether P^ and P select
    the same ranging waypoints, ``beta_min`` (n,) and ``bound`` (n,) of the final geometry
    (Eq. 3.9 at the smallest of the three ground distances).
    """
    design = design_from_plan(plan)
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    n = len(nodes)
    key = int(seed)
    wps = np.asarray(plan.waypoints, float)
    scan_of = np.asarray(plan.scan, np.int64)
    drone, radio = scenario.drone, scenario.radio
    d_min = design.d_min

    k = np.zeros(n, np.int64)  # kept measurements picked for P^ (0..3)
    picks = np.full((n, 3), -1, np.int64)  # their waypoint indices
    pick_d = np.full((n, 3), np.nan)  # their ground distances
    done_at = np.full(n, _NEVER, np.int64)  # last waypoint the node answers
    heard = np.zeros(n, bool)  # in range of some waypoint
    reason = np.full(n, -1, np.int64)  # -1: still pending
    p_hat = np.full((n, 2), np.nan)
    final_idx = np.full((n, 3), -1, np.int64)
    case = np.zeros(n, np.int64)
    n_tri = np.zeros(n, np.int64)
    measurements = 0
    ar = np.arange

    for wi, ni in scan_pairs(_layout(design), nodes, reach(scenario), done_at, chunk_pairs):
        live = wi <= done_at[ni]
        wi, ni = wi[live], ni[live]
        if wi.size == 0:
            continue
        m = measure_keyed(wps[wi], nodes[ni], wi, ni, drone, radio, key)
        inr = m.in_range
        heard[ni[inr]] = True
        need = inr & ~m.below & (m.ground >= d_min) & (k[ni] < 3)
        w, i, g = wi[need], ni[need], m.ground[need]
        newly = np.empty(0, np.int64)
        if w.size:
            first = np.r_[True, i[1:] != i[:-1]]
            rank = ar(len(i)) - np.maximum.accumulate(np.where(first, ar(len(i)), 0))
            slot = k[i] + rank
            s01 = slot < 2
            picks[i[s01], slot[s01]] = w[s01]
            pick_d[i[s01], slot[s01]] = g[s01]
            k += np.bincount(i[s01], minlength=n)
            rest = np.flatnonzero(~s01)
            if rest.size:
                ir, wr = i[rest], w[rest]
                sc1, sc2 = scan_of[picks[ir, 0]], scan_of[picks[ir, 1]]
                ok3 = (sc1 != sc2) | (scan_of[wr] != sc1)
                cand = rest[ok3]
                if cand.size:
                    _, firsts = np.unique(i[cand], return_index=True)
                    sel = cand[firsts]
                    newly = i[sel]
                    picks[newly, 2] = w[sel]
                    pick_d[newly, 2] = g[sel]
                    k[newly] = 3
        if newly.size:
            n_tri[newly] += 1
            tr = _trilaterate(wps[picks[newly]], pick_d[newly])
            done_at[newly] = picks[newly, 2]
            bad = ~tr.ok
            reason[newly[bad]] = _status_reason(tr.status[bad])
            good = newly[tr.ok]
            ph = tr.position[tr.ok]
            if p_hat_err > 0 and good.size:
                ph = ph + _p_hat_noise(key, good, p_hat_err)
            p_hat[good] = ph
            if good.size:
                rw = omni_ranging_waypoints(ph, design)
                case[good] = rw.case
                reason[good[~rw.valid]] = REASON_NOT_FLOWN
                gv = good[rw.valid]
                fidx = waypoint_index(design, rw.scan[rw.valid], rw.number[rw.valid])
                final_idx[gv] = fidx
                done_at[gv] = np.maximum(done_at[gv], fidx.max(1))
        measurements += int(np.count_nonzero(inr & (wi <= done_at[ni])))

    # Final trilateration from the three ranging waypoints (their measurements are keyed, so
    # recomputing them here gives exactly what the drone measured and kept in flight).
    estimates = np.full((n, 2), np.nan)
    final_xy = np.full((n, 3, 2), np.nan)
    env = (wps, nodes, drone, radio, key, 0.0 if final_below_d_min else d_min)
    todo = np.flatnonzero(final_idx[:, 0] >= 0)
    if todo.size:
        final_xy[todo] = wps[final_idx[todo]]
        reason[todo], estimates[todo], tried = _final_fast(todo, final_idx[todo], *env)
        n_tri[todo] += tried
    retried = np.zeros(n, bool)
    if alias_retry:
        cand = np.flatnonzero(
            np.isfinite(p_hat).all(1)
            & np.isin(reason, [REASON_TOO_FEW, REASON_NOT_FLOWN, REASON_OUT_OF_RANGE])
        )
        if cand.size:
            retried[cand] = True
            rw = omni_ranging_waypoints(_alias(p_hat[cand], wps[picks[cand]]), design)
            case[cand] = rw.case
            reason[cand[~rw.valid]] = REASON_NOT_FLOWN
            ok = cand[rw.valid]
            f2 = waypoint_index(design, rw.scan[rw.valid], rw.number[rw.valid])
            if ok.size:
                old = done_at[ok].copy()
                done_at[ok] = np.maximum(old, f2.max(1))
                measurements += _answers_between(
                    design, scenario, nodes, wps, key, ok, old, done_at[ok], chunk_pairs
                )
                final_idx[ok] = f2
                final_xy[ok] = wps[f2]
                reason[ok], estimates[ok], tried = _final_fast(ok, f2, *env)
                n_tri[ok] += tried
    pending = reason < 0
    reason[pending & ~heard] = REASON_OUT_OF_RANGE
    reason[pending & heard] = REASON_TOO_FEW
    res = _result(
        nodes,
        estimates,
        reason,
        final_idx,
        final_xy,
        picks,
        p_hat,
        case,
        n_tri,
        measurements,
        design,
        scenario,
    )
    res.extra["alias_retry"] = retried
    return res


def _layout(design: OmniDesign) -> ScanLayout:
    """The vertical-scan layout of an OMNI design (waypoint numbers counted from y = -F_y)."""
    return ScanLayout(np.asarray(design.scans_x, float), design.y0, design.i_w, design.waypoints_per_scan)


def _final_fast(idx, fidx, wps, nodes, drone, radio, key, d_min):
    """Final trilateration of nodes ``idx`` from their ranging waypoints ``fidx`` (m, 3).

    Distances below ``d_min`` are not used (pass 0 to use every measured ground distance).

    Returns (reason (m,), estimates (m, 2), tried (m,) 0/1 whether a trilateration ran).
    """
    mm = measure_keyed(wps[fidx], nodes[idx][:, None, :], fidx, idx[:, None], drone, radio, key)
    kept = (mm.in_range & ~mm.below & (mm.ground >= d_min)).all(1)
    all_in = mm.in_range.all(1)
    reason = np.full(len(idx), REASON_TOO_FEW, np.int64)
    reason[~all_in] = REASON_OUT_OF_RANGE
    est = np.full((len(idx), 2), np.nan)
    if kept.any():
        tr = _trilaterate(wps[fidx[kept]], mm.ground[kept])
        e = np.full((int(kept.sum()), 2), np.nan)
        e[tr.ok] = tr.position[tr.ok]
        est[kept] = e
        reason[kept] = np.where(tr.ok, REASON_LOCALIZED, _status_reason(tr.status))
    return reason, est, kept.astype(np.int64)


def _answers_between(design, scenario, nodes, wps, key, idx, after, until, chunk_pairs) -> int:
    """Exchanges of nodes ``idx`` at waypoints in (after, until] (they answer longer on a retry)."""
    sub = nodes[idx]
    count = 0
    for wi, li in scan_pairs(_layout(design), sub, reach(scenario), until, chunk_pairs):
        sel = (wi > after[li]) & (wi <= until[li])
        wi, li = wi[sel], li[sel]
        if wi.size:
            m = measure_keyed(wps[wi], sub[li], wi, idx[li], scenario.drone, scenario.radio, key)
            count += int(np.count_nonzero(m.in_range))
    return count


def _result(
    nodes,
    estimates,
    reason,
    final_idx,
    final_xy,
    picks,
    p_hat,
    case,
    n_tri,
    measurements,
    design,
    scenario,
) -> MissionResult:
    localized = reason == REASON_LOCALIZED
    rough_error = np.hypot(*(p_hat - nodes).T)
    ok = np.isfinite(p_hat).all(1)
    same = np.zeros(len(nodes), bool)
    if ok.any():
        true_rw = omni_ranging_waypoints(nodes[ok], design)
        fi = waypoint_index(design, true_rw.scan, true_rw.number)
        same[ok] = (fi == final_idx[ok]).all(1) & true_rw.valid
    beta, bound = _diagnostics(nodes, estimates, final_xy, design, scenario)
    return MissionResult(
        nodes=nodes,
        estimates=estimates,
        localized=localized,
        reason=reason.astype(np.int64),
        waypoints_used=np.where(localized[:, None], final_idx, -1),
        trilaterations=np.asarray(n_tri, np.int64),
        measurements=int(measurements),
        extra={
            "p_hat": p_hat,
            "rough_error": rough_error,
            "rough_waypoints": picks,
            "case": case,
            "same_diamond": same,
            "beta_min": beta,
            "bound": bound,
        },
    )


def simulate_omni_reference(
    plan: Plan,
    nodes: np.ndarray,
    scenario: Scenario,
    seed: int,
    p_hat_err: float = 0.0,
    alias_retry: bool = False,
    final_below_d_min: bool = False,
) -> MissionResult:
    """The literal OMNI mission: waypoint by waypoint, node by node (for small cases and tests).

    Same protocol and same keyed measurements as :func:`simulate_omni`; the tessellation by the
    brute-force oracle :func:`~skyloc.planning.omni.omni_ranging_waypoints_reference` and the
    trilaterations by :func:`~skyloc.model.trilateration.trilaterate_reference`.
    """
    design = design_from_plan(plan)
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    n = len(nodes)
    sim = _Reference(design, plan, nodes, scenario, int(seed), p_hat_err, alias_retry, final_below_d_min)
    for j in range(len(sim.wps)):
        wx, wy = sim.wps[j]
        for i in range(n):
            if sim.finished[i]:
                continue
            if math.hypot(nodes[i, 0] - wx, nodes[i, 1] - wy) <= sim.reach:
                sim.range_pair(j, i)
            while not sim.finished[i] and sim.final[i] is not None and sim.target[i] == j:
                sim.finish(j, i)
    for i in range(n):
        if sim.reason[i] < 0:
            sim.reason[i] = REASON_TOO_FEW if sim.in_range_at[i] else REASON_OUT_OF_RANGE
    pk = np.array([p + [-1] * (3 - len(p)) for p in sim.picks], np.int64).reshape(n, 3)
    res = _result(
        nodes,
        sim.estimates,
        sim.reason,
        sim.final_idx,
        sim.final_xy,
        pk,
        sim.p_hat,
        sim.case,
        sim.n_tri,
        sim.measurements,
        design,
        scenario,
    )
    res.extra["alias_retry"] = np.array(sim.retried, bool)
    return res


class _Reference:
    """Per-node state of the literal simulator (plain Python lists, one node at a time)."""

    def __init__(self, design, plan, nodes, scenario, key, p_hat_err, alias_retry, final_below_d_min):
        n = len(nodes)
        self.final_below_d_min = final_below_d_min
        self.design, self.nodes, self.key = design, nodes, key
        self.p_hat_err, self.alias_retry = p_hat_err, alias_retry
        self.wps = np.asarray(plan.waypoints, float)
        self.scan_of = [int(s) for s in plan.scan]
        self.drone, self.radio = scenario.drone, scenario.radio
        self.reach = reach(scenario)
        self.kept = [{} for _ in range(n)]  # waypoint -> kept ground distance (>= d_min)
        self.measured = [{} for _ in range(n)]  # waypoint -> any ground distance measured
        self.in_range_at = [set() for _ in range(n)]  # waypoints that heard the node
        self.picks = [[] for _ in range(n)]  # the rough-estimate measurements
        self.target = [None] * n  # waypoint at which the node is finished
        self.final = [None] * n  # its three ranging waypoints
        self.finished = [False] * n
        self.retried = [False] * n
        self.reason = np.full(n, -1, np.int64)
        self.p_hat = np.full((n, 2), np.nan)
        self.case = np.zeros(n, np.int64)
        self.estimates = np.full((n, 2), np.nan)
        self.final_idx = np.full((n, 3), -1, np.int64)
        self.final_xy = np.full((n, 3, 2), np.nan)
        self.n_tri = np.zeros(n, np.int64)
        self.measurements = 0

    def range_pair(self, j: int, i: int) -> None:
        """Beacon at waypoint j, node i answers if in range; keep the distance if >= d_min."""
        mm = measure_keyed(self.wps[j], self.nodes[i], j, i, self.drone, self.radio, self.key)
        if not bool(mm.in_range):
            return
        self.measurements += 1
        self.in_range_at[i].add(j)
        if not bool(mm.below):
            self.measured[i][j] = float(mm.ground)
        if bool(mm.below) or float(mm.ground) < self.design.d_min:
            return
        self.kept[i][j] = float(mm.ground)
        p, sc = self.picks[i], self.scan_of
        if len(p) < 2 or (len(p) == 2 and (sc[p[0]] != sc[p[1]] or sc[j] != sc[p[0]])):
            p.append(j)
            if len(p) == 3:
                self.rough(j, i)

    def rough(self, j: int, i: int) -> None:
        """Rough estimate P^ from the three picks, then its ranging waypoints (Eqs. 4.5/4.6)."""
        p = self.picks[i]
        self.n_tri[i] += 1
        tr = trilaterate_reference(
            self.wps[p][None], np.array([[self.kept[i][x] for x in p]]), x0=np.full((1, 2), np.nan)
        )
        if not tr.ok[0]:
            self.reason[i] = _status_reason(tr.status)[0]
            self.finished[i] = True
            return
        ph = tr.position[0]
        if self.p_hat_err > 0:
            ph = ph + _p_hat_noise(self.key, [i], self.p_hat_err)[0]
        self.p_hat[i] = ph
        self.choose(j, i, ph)

    def choose(self, j: int, i: int, point) -> None:
        """Select the ranging waypoints of ``point``; the node is finished once all are flown."""
        d = self.design
        scans, numbers = omni_ranging_waypoints_reference(point, d)
        x = min(max(float(point[0]), 0.0), d.qx)
        self.case[i] = 45 if scans[0] != _sigma(x, d) else 46
        m = d.waypoints_per_scan
        if min(scans) < 0 or max(scans) >= d.n_scans or min(numbers) < 0 or max(numbers) > m - 1:
            self.fail(j, i, REASON_NOT_FLOWN)
            return
        f = [int(waypoint_index(d, s, q)) for s, q in zip(scans, numbers)]
        self.final[i] = f
        self.final_idx[i] = f
        self.final_xy[i] = self.wps[f]
        self.target[i] = max(max(f), j)

    def fail(self, j: int, i: int, why: int) -> None:
        """The chosen waypoints cannot localize node i: try the alias of P^ once, or give up."""
        if self.alias_retry and not self.retried[i]:
            self.retried[i] = True
            alias = _alias(self.p_hat[i][None], self.wps[self.picks[i]][None])[0]
            self.final[i] = None
            self.choose(j, i, alias)
            return
        self.reason[i] = why
        self.finished[i] = True

    def finish(self, j: int, i: int) -> None:
        """All three ranging waypoints flown: final trilateration from the kept distances."""
        f = self.final[i]
        if not all(x in self.in_range_at[i] for x in f):
            self.fail(j, i, REASON_OUT_OF_RANGE)
            return
        store = self.measured[i] if self.final_below_d_min else self.kept[i]
        if not all(x in store for x in f):
            self.fail(j, i, REASON_TOO_FEW)
            return
        self.finished[i] = True
        self.n_tri[i] += 1
        tr = trilaterate_reference(
            self.wps[f][None], np.array([[store[x] for x in f]]), x0=np.full((1, 2), np.nan)
        )
        if tr.ok[0]:
            self.estimates[i] = tr.position[0]
            self.reason[i] = REASON_LOCALIZED
        else:
            self.reason[i] = _status_reason(tr.status)[0]


def _alias(p_hat: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """Mirror image of P^ across the principal line of its three rough anchors (Fig. 3.8a alias).

    The first kept measurements of a node are often nearly collinear (two waypoints I_w apart at
    the far end of the reach and one on the next scan): the least-squares P^ may then be the
    mirror of P across their line. ``p_hat`` (m, 2), ``anchors`` (m, 3, 2).
    """
    c = anchors.mean(axis=1)
    x = anchors - c[:, None, :]
    sxx = np.sum(x[..., 0] ** 2, 1)
    syy = np.sum(x[..., 1] ** 2, 1)
    sxy = np.sum(x[..., 0] * x[..., 1], 1)
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    u = np.stack([np.cos(theta), np.sin(theta)], 1)
    v = p_hat - c
    proj = np.sum(v * u, 1)
    return c + 2.0 * proj[:, None] * u - v


def _sigma(x: float, design: OmniDesign) -> int:
    """sigma(P) = floor((x + F_x)/H) + 1 clamped to 1..v+1 (Sec. 4.3.3)."""
    return min(max(math.floor((x + design.f_x) / design.inter_scan) + 1, 1), design.n_scans)
