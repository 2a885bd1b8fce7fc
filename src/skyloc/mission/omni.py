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
from .flight import reach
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

    for wi, ni in _scan_pairs(design, nodes, reach(scenario), done_at, chunk_pairs):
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
    todo = np.flatnonzero(final_idx[:, 0] >= 0)
    if todo.size:
        fi = final_idx[todo]
        mm = measure_keyed(wps[fi], nodes[todo][:, None, :], fi, todo[:, None], drone, radio, key)
        kept = mm.in_range & ~mm.below & (mm.ground >= d_min)
        all_in = mm.in_range.all(1)
        all_kept = kept.all(1)
        reason[todo[~all_in]] = REASON_OUT_OF_RANGE
        reason[todo[all_in & ~all_kept]] = REASON_TOO_FEW
        ready = todo[all_kept]
        final_xy[todo] = wps[fi]
        if ready.size:
            n_tri[ready] += 1
            tr = _trilaterate(wps[final_idx[ready]], mm.ground[all_kept])
            estimates[ready[tr.ok]] = tr.position[tr.ok]
            reason[ready[tr.ok]] = REASON_LOCALIZED
            reason[ready[~tr.ok]] = _status_reason(tr.status[~tr.ok])
    pending = reason < 0
    reason[pending & ~heard] = REASON_OUT_OF_RANGE
    reason[pending & heard] = REASON_TOO_FEW
    return _result(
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


def _scan_pairs(
    design: OmniDesign, nodes: np.ndarray, reach_: float, done_at: np.ndarray, chunk_pairs: int
):
    """Yield ``(wp_idx, node_idx)`` of the pairs at ground distance <= ``reach_``, scan after scan.

    Within a yielded block the pairs are grouped by node and in flight order for each node;
    blocks come in flight order of their scan. Nodes whose ``done_at`` (read when the scan is
    reached, so updates made by the caller in between count) lies before the scan are skipped.
    Same pairs as :func:`~skyloc.mission.flight.pairs_in_range` (up to a 1e-9 m margin: a superset
    the caller filters with ``in_range``), found arithmetically instead of with a k-d tree.
    """
    if len(nodes) == 0:
        return
    m = design.waypoints_per_scan
    iw, y0 = design.i_w, design.y0
    order = np.argsort(nodes[:, 0], kind="stable")
    px = nodes[order, 0]
    rr = reach_ + 1e-9
    per_node = int(2 * rr / iw) + 2
    block = max(1, chunk_pairs // per_node)
    for k, xk in enumerate(design.scans_x):
        lo, hi = np.searchsorted(px, xk - rr, "left"), np.searchsorted(px, xk + rr, "right")
        cand = order[lo:hi]
        cand = np.sort(cand[done_at[cand] >= k * m])
        for b in range(0, len(cand), block):
            ni = cand[b : b + block]
            c = np.sqrt(np.maximum(rr * rr - (nodes[ni, 0] - xk) ** 2, 0.0))
            y = nodes[ni, 1] - y0
            j_lo = np.maximum(np.ceil((y - c) / iw), 0).astype(np.int64)
            j_hi = np.minimum(np.floor((y + c) / iw), m - 1).astype(np.int64)
            cnt = np.maximum(j_hi - j_lo + 1, 0)
            total = int(cnt.sum())
            if total == 0:
                continue
            off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            node_idx = np.repeat(ni, cnt)
            if k % 2 == 0:  # bottom-up: numbers increase along the flight
                wp_idx = k * m + np.repeat(j_lo, cnt) + off
            else:  # top-down: number j is flown as index k*m + (m-1-j)
                wp_idx = k * m + (m - 1 - np.repeat(j_hi, cnt)) + off
            yield wp_idx, node_idx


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
    plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int, p_hat_err: float = 0.0
) -> MissionResult:
    """The literal OMNI mission: waypoint by waypoint, node by node (for small cases and tests).

    Same protocol and same keyed measurements as :func:`simulate_omni`; the tessellation by the
    brute-force oracle :func:`~skyloc.planning.omni.omni_ranging_waypoints_reference` and the
    trilaterations by :func:`~skyloc.model.trilateration.trilaterate_reference`.
    """
    design = design_from_plan(plan)
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    n = len(nodes)
    key = int(seed)
    wps = np.asarray(plan.waypoints, float)
    scan_of = [int(s) for s in plan.scan]
    drone, radio = scenario.drone, scenario.radio
    reach_ = reach(scenario)
    kept: list[dict[int, float]] = [{} for _ in range(n)]
    in_range_at: list[set[int]] = [set() for _ in range(n)]
    picks: list[list[int]] = [[] for _ in range(n)]
    target: list[int | None] = [None] * n
    final: list[list[int] | None] = [None] * n
    finished = [False] * n
    reason = np.full(n, -1, np.int64)
    p_hat = np.full((n, 2), np.nan)
    case = np.zeros(n, np.int64)
    estimates = np.full((n, 2), np.nan)
    final_idx = np.full((n, 3), -1, np.int64)
    final_xy = np.full((n, 3, 2), np.nan)
    n_tri = np.zeros(n, np.int64)
    measurements = 0
    for j in range(len(wps)):
        wx, wy = wps[j]
        for i in range(n):
            if finished[i]:
                continue
            if math.hypot(nodes[i, 0] - wx, nodes[i, 1] - wy) <= reach_:
                mm = measure_keyed(wps[j], nodes[i], j, i, drone, radio, key)
                if bool(mm.in_range):
                    measurements += 1
                    in_range_at[i].add(j)
                    if not bool(mm.below) and float(mm.ground) >= design.d_min:
                        kept[i][j] = float(mm.ground)
                        p = picks[i]
                        if len(p) < 2 or (
                            len(p) == 2
                            and (scan_of[p[0]] != scan_of[p[1]] or scan_of[j] != scan_of[p[0]])
                        ):
                            p.append(j)
                            if len(p) == 3:
                                n_tri[i] += 1
                                _rough_reference(
                                    i,
                                    j,
                                    p,
                                    kept[i],
                                    wps,
                                    design,
                                    key,
                                    p_hat_err,
                                    p_hat,
                                    case,
                                    reason,
                                    final,
                                    final_idx,
                                    final_xy,
                                    target,
                                    finished,
                                )
            if final[i] is not None and target[i] == j:
                finished[i] = True
                f = final[i]
                if not all(x in in_range_at[i] for x in f):
                    reason[i] = REASON_OUT_OF_RANGE
                elif not all(x in kept[i] for x in f):
                    reason[i] = REASON_TOO_FEW
                else:
                    n_tri[i] += 1
                    tr = trilaterate_reference(
                        wps[f][None],
                        np.array([[kept[i][x] for x in f]]),
                        x0=np.full((1, 2), np.nan),
                    )
                    if tr.ok[0]:
                        estimates[i] = tr.position[0]
                        reason[i] = REASON_LOCALIZED
                    else:
                        reason[i] = _status_reason(tr.status)[0]
    for i in range(n):
        if reason[i] < 0:
            reason[i] = REASON_TOO_FEW if in_range_at[i] else REASON_OUT_OF_RANGE
    pk = np.array([p + [-1] * (3 - len(p)) for p in picks], np.int64).reshape(n, 3)
    return _result(
        nodes,
        estimates,
        reason,
        final_idx,
        final_xy,
        pk,
        p_hat,
        case,
        n_tri,
        measurements,
        design,
        scenario,
    )


def _rough_reference(
    i,
    j,
    p,
    kept_i,
    wps,
    design,
    key,
    p_hat_err,
    p_hat,
    case,
    reason,
    final,
    final_idx,
    final_xy,
    target,
    finished,
) -> None:
    """Rough estimate P^ of node i from its three picks and the choice of its ranging waypoints."""
    tr = trilaterate_reference(
        wps[p][None], np.array([[kept_i[x] for x in p]]), x0=np.full((1, 2), np.nan)
    )
    if not tr.ok[0]:
        reason[i] = _status_reason(tr.status)[0]
        finished[i] = True
        return
    ph = tr.position[0]
    if p_hat_err > 0:
        ph = ph + _p_hat_noise(key, [i], p_hat_err)[0]
    p_hat[i] = ph
    scans, numbers = omni_ranging_waypoints_reference(ph, design)
    x = min(max(float(ph[0]), 0.0), design.qx)
    case[i] = 45 if scans[0] != _sigma(x, design) else 46
    m = design.waypoints_per_scan
    if min(scans) < 0 or max(scans) >= design.n_scans or min(numbers) < 0 or max(numbers) > m - 1:
        reason[i] = REASON_NOT_FLOWN
        finished[i] = True
        return
    f = [int(waypoint_index(design, s, q)) for s, q in zip(scans, numbers)]
    final[i] = f
    final_idx[i] = f
    final_xy[i] = wps[f]
    target[i] = max(max(f), j)


def _sigma(x: float, design: OmniDesign) -> int:
    """sigma(P) = floor((x + F_x)/H) + 1 clamped to 1..v+1 (Sec. 4.3.3)."""
    return min(max(math.floor((x + design.f_x) / design.inter_scan) + 1, 1), design.n_scans)
