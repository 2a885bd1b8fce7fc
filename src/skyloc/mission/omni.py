"""The OMNI localization mission (Sec. 4.3.3): its protocol over a range source, and its simulation.

The drone flies an OMNI :class:`~skyloc.planning.plan.Plan`. At every waypoint it ranges each
node within slant range r that is not yet localized (the node answers the beacon); the drone
keeps only ground distances >= d_min. Per node:

1. the rough estimate P^ is the trilateration of the first three kept measurements that come
   from (at least) two different vertical scans: the first two kept ones, then the first later
   one that makes the triple span two scans;
2. optionally P^ is perturbed (Fig. 7.14's injected error, a simulation device);
3. P^ (clamped to Q) selects the diamond of the tessellation and its three ranging waypoints
   (Eqs. 4.5/4.6, :func:`~skyloc.planning.omni.omni_ranging_waypoints`);
4. once the drone has flown all three, the final estimate is the least-squares trilateration
   (Eq. 3.8) of the three measurements kept there; the node is then localized and stops answering.

Recovery (``recover=True``, the default; ``recover=False`` is the thesis's protocol as printed):
a node is never given up while the drone holds enough of its distances. The drone "locally saves
all the ground distance measurements for the nodes not yet localized" (Sec. 4.3.3), so when a
node's protocol fails (a degenerate or mirrored rough estimate whose diamond is not on the path,
out of range or too close, docs/decisions/ch4.md), the node gets a new estimate P~ from the least
squares of *all* its kept distances (>= d_min) and the ranging waypoints of P~'s diamond; and when
a final estimate P_f falls in another diamond than the one that was used (a neighbouring-diamond
choice from an inaccurate P^, outside Theorem 3's premise), the node is re-localized from the
ranging waypoints of P_f's diamond (keeping P_f should that fail). At most
:data:`RECOVERY_ROUNDS` such re-choices per node; the node keeps answering until their waypoints
are flown. A failed node is re-estimated at the end of the scan flown after the one it failed on
(:func:`next_scan_end`), not at once: the distances stored when it fails are often only its rough
triple, nearly collinear, whose least squares is P^ again, mirrored across the triple's line
(found on GPS-designed plans: 44 of 10^6 nodes lost that way, docs/decisions/perf.md); the next
scan adds distances off that line.

:func:`localize_omni` is the protocol, vectorized over nodes, in stages over one small state
object (:class:`_OmniState`): the rough pass streams (waypoint, node) pairs scan by scan from a
:class:`~skyloc.mission.source.RangeSource` (only for nodes that still answer), then the final
pass, then the optional alias retry. It never sees the truth, so it runs unchanged on a replayed
range log. :func:`localize_omni_reference` is the literal loop, waypoint by waypoint and node by
node, with the brute-force tessellation oracle and scipy trilateration. :func:`simulate_omni`
and :func:`simulate_omni_reference` run them on a :class:`~skyloc.mission.source.SimulatedSource`
and add the truth-side diagnostics; the tests check both give the same estimates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.errors import ground_error_instrumental, ground_error_worst
from ..model.geometry import beta_min as _beta_min
from ..model.kernels import LazyKernels
from ..model.ranging import keyed_uniforms
from ..model.trilateration import (
    COLLINEAR,
    OK,
    TOO_FEW,
    trilaterate,
    trilaterate_csr,
    trilaterate_reference,
)
from ..planning.frames import canonical, transform_of
from ..planning.omni import (
    OmniDesign,
    design_from_plan,
    omni_ranging_waypoints,
    omni_ranging_waypoints_reference,
)
from ..planning.plan import Plan
from ..reasons import Reason
from ..scenario import Scenario
from .flight import ScanLayout
from .result import Localization, MissionResult
from .source import RangeSource, SimulatedSource, localize_in_parts

__all__ = [
    "localize_omni",
    "localize_omni_reference",
    "simulate_omni",
    "simulate_omni_reference",
    "REASON_LOCALIZED",
    "REASON_TOO_FEW",
    "REASON_DEGENERATE",
    "REASON_NOT_FLOWN",
    "REASON_OUT_OF_RANGE",
    "REASON_OTHER",
]

# Names kept for callers of the former per-module codes (same values as skyloc.reasons.Reason).
REASON_LOCALIZED = Reason.LOCALIZED
REASON_TOO_FEW = Reason.TOO_FEW
REASON_DEGENERATE = Reason.DEGENERATE
REASON_NOT_FLOWN = Reason.NOT_FLOWN
REASON_OUT_OF_RANGE = Reason.OUT_OF_RANGE
REASON_OTHER = Reason.NOT_CONVERGED

#: Re-choices of a node's ranging waypoints by the recovery (each costs at most one trilateration).
RECOVERY_ROUNDS = 2
#: Reasons after which the recovery re-estimates a node from its stored distances.
_RECOVERABLE = (Reason.TOO_FEW, Reason.NOT_FLOWN, Reason.OUT_OF_RANGE, Reason.DEGENERATE, Reason.NOT_CONVERGED)

#: Pseudo waypoint index of the keyed stream that draws the injected P^ error (never a real index).
_PHAT_STREAM = (1 << 62) - 1
#: Nodes per step of the whole-deployment passes (final pass, recovery check, truth diagnostics).
_BLOCK = 1 << 15
_NEVER = np.iinfo(np.int64).max


def _trilaterate(anchors, ranges):
    """Batched Eq. (3.8) least squares (no side hint: collinear anchors are reported)."""
    a = np.asarray(anchors, float)
    return trilaterate(a, ranges, x0=np.full((a.shape[0], 2), np.nan))


def _status_reason(status: np.ndarray) -> np.ndarray:
    return np.where(status == COLLINEAR, Reason.DEGENERATE, Reason.NOT_CONVERGED)


def p_hat_noise(key: int, nodes_idx, p_hat_err: float) -> np.ndarray:
    """The injected rough-estimate error of each node, uniform in [-p, p]^2, keyed by node (Fig. 7.14)."""
    u = keyed_uniforms(key, _PHAT_STREAM, np.asarray(nodes_idx, np.int64), n_streams=2)
    return p_hat_err * (2.0 * u.T - 1.0)


class _Lattice:
    """Flight index of each (scan, number) of the design's lattice that the plan flies, -1 otherwise.

    A full plan flies every waypoint of the lattice (index = scan * m + number on up scans); a plan
    clipped to a field (:func:`skyloc.planning.frames.clip_scans`) flies part of it.
    """

    def __init__(self, plan: Plan, design: OmniDesign):
        self.table = np.full((design.n_scans, design.waypoints_per_scan), -1, np.int64)
        self.table[plan.scan, plan.number] = np.arange(plan.n_waypoints)

    def index(self, scan, number) -> np.ndarray:
        """Flight indices (-1 where the waypoint is not on the path); any shapes, out of range allowed."""
        scan, number = np.broadcast_arrays(np.asarray(scan, np.int64), np.asarray(number, np.int64))
        ok = (scan >= 0) & (scan < self.table.shape[0]) & (number >= 0) & (number < self.table.shape[1])
        out = np.full(scan.shape, -1, np.int64)
        out[ok] = self.table[scan[ok], number[ok]]
        return out


def _setup(plan: Plan) -> tuple[Plan, OmniDesign, ScanLayout, _Lattice]:
    """The plan in its canonical frame, its design, scan layout and lattice."""
    cplan = canonical(plan)
    design = design_from_plan(cplan)
    return cplan, design, ScanLayout.of(cplan, design.y0, design.i_w), _Lattice(cplan, design)


# ----------------------------------------------------------------------------------------------
# The vectorized protocol
# ----------------------------------------------------------------------------------------------


@dataclass
class _OmniState:
    """Per-node state of the protocol (one array per quantity, indexed by node)."""

    n: int
    k: np.ndarray = field(init=False)            # kept measurements picked for P^ (0..3)
    picks: np.ndarray = field(init=False)        # their waypoint indices (n, 3)
    pick_d: np.ndarray = field(init=False)       # their ground distances (n, 3)
    done_at: np.ndarray = field(init=False)      # last waypoint the node answers
    heard: np.ndarray = field(init=False)        # in range of some waypoint
    reason: np.ndarray = field(init=False)       # -1 while pending
    p_hat: np.ndarray = field(init=False)        # rough estimates (n, 2)
    final_idx: np.ndarray = field(init=False)    # the three ranging waypoints (n, 3)
    case: np.ndarray = field(init=False)         # 45 / 46: Eq. (4.5) or (4.6)
    n_tri: np.ndarray = field(init=False)
    estimates: np.ndarray = field(init=False)
    retried: np.ndarray = field(init=False)
    rechoices: np.ndarray = field(init=False)     # recovery re-choices so far
    fallback: np.ndarray = field(init=False)     # a final estimate kept while its diamond is re-checked
    fallback_idx: np.ndarray = field(init=False)  # ... and the waypoints it came from
    checked: np.ndarray = field(init=False)      # final estimate found in the diamond that was used
    given_up: np.ndarray = field(init=False)     # the recovery found no estimate from the stored distances
    measurements: int = 0

    def __post_init__(self) -> None:
        n = self.n
        self.k = np.zeros(n, np.int64)
        self.picks = np.full((n, 3), -1, np.int64)
        self.pick_d = np.full((n, 3), np.nan)
        self.done_at = np.full(n, _NEVER, np.int64)
        self.heard = np.zeros(n, bool)
        self.reason = np.full(n, -1, np.int64)
        self.p_hat = np.full((n, 2), np.nan)
        self.final_idx = np.full((n, 3), -1, np.int64)
        self.case = np.zeros(n, np.int64)
        self.n_tri = np.zeros(n, np.int64)
        self.estimates = np.full((n, 2), np.nan)
        self.retried = np.zeros(n, bool)
        self.rechoices = np.zeros(n, np.int64)
        self.fallback = np.full((n, 2), np.nan)
        self.fallback_idx = np.full((n, 3), -1, np.int64)
        self.checked = np.zeros(n, bool)
        self.given_up = np.zeros(n, bool)


@dataclass(frozen=True)
class _Mission:
    """What every stage reads: the plan's geometry, the source and the protocol options."""

    design: OmniDesign
    layout: ScanLayout
    lattice: _Lattice
    wps: np.ndarray
    scan_of: np.ndarray
    source: RangeSource
    perturb: Callable[[np.ndarray], np.ndarray] | None
    final_d_min: float
    chunk_pairs: int
    #: d_min less the worst ground error at d_min (Eqs. 3.1-3.7 exact): a distance measured at or
    #: above it is consistent with a true distance >= d_min, so the recovery's triples accept it
    recover_d_min: float = 0.0
    #: per waypoint, where a node failing there is re-estimated (:func:`next_scan_end`)
    next_end: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def next_scan_end(scan_of: np.ndarray) -> np.ndarray:
    """Per waypoint j (flight order), the last waypoint of the scan flown after j's.

    The literal statement is :meth:`_Reference.next_end`.

    Parameters
    ----------
    scan_of : ndarray, shape (n_wp,)
        The scan of each waypoint; a scan is a run of equal values.

    Returns
    -------
    ndarray of int64, shape (n_wp,)
        For each waypoint, the last waypoint of the next scan; the last waypoint of the flight when
        its own scan is the last one.
    """
    scan_of = np.asarray(scan_of)
    if not scan_of.size:
        return np.zeros(0, np.int64)
    change = np.diff(scan_of) != 0
    run_end = np.append(np.flatnonzero(change), scan_of.size - 1)  # last waypoint of each run
    run = np.concatenate([[0], np.cumsum(change)])                  # run of each waypoint
    return run_end[np.minimum(run + 1, run_end.size - 1)].astype(np.int64)


def localize_omni(plan: Plan, source: RangeSource, perturb: Callable[[np.ndarray], np.ndarray] | None = None,
                  alias_retry: bool = False,
                  final_below_d_min: bool = False, chunk_pairs: int = 1_000_000, recover: bool = True) -> Localization:
    """The OMNI protocol (Sec. 4.3.3) on the ranges of ``source``; vectorized over nodes.

    Parameters
    ----------
    plan : an OMNI plan (:func:`~skyloc.planning.omni.plan_omni`).
    source : where the ranges come from (simulated or replayed), see :mod:`skyloc.mission.source`.
    perturb : optional ``f(node_idx) -> (m, 2)`` offsets added to the rough estimates (Fig. 7.14).
    alias_retry : if the ranging waypoints of P^ cannot localize the node (out of range, distance
        below d_min, not on the path), try once those of the mirror image of P^ across the line
        of its three rough anchors (the alias of Fig. 3.8a; docs/decisions/ch4.md).
    final_below_d_min : the final trilateration uses whatever ground distances the drone measured
        at the three ranging waypoints, even below d_min (the thesis's drone "locally saves all the
        ground distance measurements for the nodes not yet localized", Sec. 4.3.3).
    chunk_pairs : about how many (waypoint, node) pairs are measured per step (bounds memory).
    recover : re-localize failed and wrong-diamond nodes from their stored distances (module
        docstring); False runs the thesis's protocol exactly (the reproduction of Figs. 4.6-4.7, 7.14).

    Returns
    -------
    Localization with ``extra``: ``p_hat`` (n, 2), ``rough_waypoints`` (n, 3), ``case`` (n,) 45/46
    (Eq. 4.5 or 4.6, 0 if none), ``alias_retry`` (n,) whether the retry ran, ``recovered`` (n,) the
    recovery's re-choices.

    Examples
    --------
    The protocol reads only the source's ranges: on a simulated source it gives what
    :func:`simulate_omni` gives, and the final estimates are Eq. (3.8)'s least squares within
    the plan's precision:

    >>> from skyloc import (Area, Drone, Radio, Scenario, SimulatedSource, deploy_uniform,
    ...                     localize_omni, plan_omni)
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> plan = plan_omni(sc, 0.6, 5)
    >>> nodes = deploy_uniform(sc.area, 20, seed=1)
    >>> loc = localize_omni(plan, SimulatedSource(plan, nodes, sc, key=7))
    >>> bool(loc.localized.all()), bool(np.hypot(*(loc.estimates - nodes).T).max() <= 0.6)
    (True, True)
    """
    cplan, design, layout, lattice = _setup(plan)
    m = _Mission(design, layout, lattice, cplan.waypoints, cplan.scan, source, perturb,
                 0.0 if final_below_d_min else design.d_min, chunk_pairs, _recover_d_min(design, final_below_d_min),
                 next_scan_end(cplan.scan))
    st = _OmniState(source.n_nodes)
    _rough_pass(st, m)
    _final_pass(st, m, np.flatnonzero(st.final_idx[:, 0] >= 0))
    if alias_retry:
        _alias_pass(st, m)
    if recover:
        for _ in range(RECOVERY_ROUNDS):
            if not _recovery_round(st, m):
                break
    pending = st.reason < 0
    st.reason[pending & ~st.heard] = Reason.OUT_OF_RANGE
    st.reason[pending & st.heard] = Reason.TOO_FEW
    return _localization(st, transform_of(plan))


def _rough_pass(st: _OmniState, m: _Mission) -> None:
    """Stream the flight: pick each node's first three kept measurements, then its rough estimate.

    A block's pairs are measured (the source yields only pairs up to each node's ``done_at``),
    the picks are made by :func:`_pick_block` in the pairs' order (grouped by node, flight order
    within a node), the nodes whose triple is complete get P^ and their ranging waypoints (hence
    their final ``done_at``), and then the block's exchanges up to ``done_at`` are counted.
    """
    _KERNELS.ensure()
    newly_buf = np.empty(0, np.int64)
    for wi, ni in m.source.pairs(st.done_at, m.layout, m.chunk_pairs):
        meas = m.source.measure(wi, ni)
        if newly_buf.size < wi.size:
            newly_buf = np.empty(wi.size, np.int64)
        n_new = _pick_block(wi, ni, meas.in_range, meas.below, meas.ground, float(m.design.d_min), m.scan_of,
                            st.done_at, st.k, st.picks, st.pick_d, st.heard, newly_buf)
        if n_new:
            _rough_estimates(st, m, newly_buf[:n_new].copy())
        st.measurements += int(_count_answered(wi, ni, meas.in_range, st.done_at))


_KERNELS = LazyKernels(globals())


@_KERNELS.register(nogil=True)
def _pick_block(wi, ni, in_range, below, ground, d_min, scan_of, done_at, k, picks, pick_d, heard, newly):
    """Pick step 1 of the protocol over one block of pairs, in their order; return how many nodes completed.

    Per node (pairs grouped by node, flight order within a node), among its kept measurements
    (in range, s' >= h, ground distance >= d_min): the first two, then the first later one that
    makes the triple span two vertical scans. A pair after the node's ``done_at`` is not heard.
    The completed nodes are written to ``newly`` in the order they complete. (The literal
    statement is :meth:`_Reference.range_pair`; the tests compare the two protocols.)
    """
    n_new = 0
    for t in range(wi.shape[0]):
        i = ni[t]
        w = wi[t]
        if w > done_at[i] or not in_range[t]:
            continue
        heard[i] = True
        kk = k[i]
        if kk >= 3 or below[t] or not ground[t] >= d_min:
            continue
        if kk < 2:
            picks[i, kk] = w
            pick_d[i, kk] = ground[t]
            k[i] = kk + 1
        elif scan_of[picks[i, 0]] != scan_of[picks[i, 1]] or scan_of[w] != scan_of[picks[i, 0]]:
            picks[i, 2] = w
            pick_d[i, 2] = ground[t]
            k[i] = 3
            newly[n_new] = i
            n_new += 1
    return n_new


@_KERNELS.register(nogil=True)
def _count_answered(wi, ni, in_range, done_at):
    """Exchanges of a block: pairs in range at or before their node's last answering waypoint."""
    c = 0
    for t in range(wi.shape[0]):
        if in_range[t] and wi[t] <= done_at[ni[t]]:
            c += 1
    return c


def _rough_estimates(st: _OmniState, m: _Mission, newly: np.ndarray) -> None:
    """Trilaterate P^ of the ``newly`` complete nodes and choose their diamonds (Eqs. 4.5/4.6)."""
    st.n_tri[newly] += 1
    tr = _trilaterate(m.wps[st.picks[newly]], st.pick_d[newly])
    st.done_at[newly] = st.picks[newly, 2]
    bad = ~tr.ok
    st.reason[newly[bad]] = _status_reason(tr.status[bad])
    good = newly[tr.ok]
    if not good.size:
        return
    ph = tr.position[tr.ok]
    if m.perturb is not None:
        ph = ph + m.perturb(good)
    st.p_hat[good] = ph
    _choose(st, m, good, ph)


def _choose(st: _OmniState, m: _Mission, idx: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Select the ranging waypoints of ``points`` for nodes ``idx``; return the nodes that got valid ones."""
    rw = omni_ranging_waypoints(points, m.design)
    st.case[idx] = rw.case
    fidx = m.lattice.index(rw.scan, rw.number)
    flown = rw.valid & (fidx >= 0).all(1)
    st.reason[idx[~flown]] = Reason.NOT_FLOWN
    ok = idx[flown]
    fidx = fidx[flown]
    st.final_idx[ok] = fidx
    st.done_at[ok] = np.maximum(st.done_at[ok], fidx.max(1, initial=-1))
    return ok


def _recover_d_min(design: OmniDesign, final_below_d_min: bool) -> float:
    """Smallest measured distance the recovery's final triples accept (see :class:`_Mission`)."""
    if final_below_d_min:
        return 0.0
    worst = float(ground_error_worst(design.d_min, design.h, design.eps_s, design.gamma_d, design.gamma_h))
    return max(design.d_min - worst, 0.0)


def _final_pass(st: _OmniState, m: _Mission, idx: np.ndarray, floor: float | None = None) -> None:
    """Final trilateration of nodes ``idx`` from their three ranging waypoints.

    Their measurements are asked again of the source: a simulated source is keyed and a replayed
    one looks them up, so this is exactly what the drone measured and kept in flight. Distances
    below ``floor`` (default the final d_min; 0: every measured ground distance) are not used.
    """
    floor = m.final_d_min if floor is None else floor
    for b in range(0, idx.size, _BLOCK):   # blocks: temporaries stay in cache
        _final_block(st, m, idx[b:b + _BLOCK], floor)


def _final_block(st: _OmniState, m: _Mission, idx: np.ndarray, floor: float) -> None:
    fidx = st.final_idx[idx]
    mm = m.source.measure(fidx, idx[:, None])
    kept = (mm.in_range & ~mm.below & (mm.ground >= floor)).all(1)
    reason = np.full(len(idx), Reason.TOO_FEW, np.int64)
    reason[~mm.in_range.all(1)] = Reason.OUT_OF_RANGE
    est = np.full((len(idx), 2), np.nan)
    if kept.any():
        tr = _trilaterate(m.wps[fidx[kept]], mm.ground[kept])
        e = np.full((int(kept.sum()), 2), np.nan)
        e[tr.ok] = tr.position[tr.ok]
        est[kept] = e
        reason[kept] = np.where(tr.ok, Reason.LOCALIZED, _status_reason(tr.status))
    st.reason[idx] = reason
    st.estimates[idx] = est
    st.n_tri[idx] += kept


def _alias_pass(st: _OmniState, m: _Mission) -> None:
    """Retry the failed nodes once with the diamond of the mirror of P^ (Fig. 3.8a's alias)."""
    cand = np.flatnonzero(np.isfinite(st.p_hat).all(1)
                          & np.isin(st.reason, [Reason.TOO_FEW, Reason.NOT_FLOWN, Reason.OUT_OF_RANGE]))
    if not cand.size:
        return
    st.retried[cand] = True
    old = st.done_at.copy()
    ok = _choose(st, m, cand, _alias(st.p_hat[cand], m.wps[st.picks[cand]]))
    if not ok.size:
        return
    st.measurements += _answers_between(st, m, ok, old[ok])
    _final_pass(st, m, ok)


def _answers_between(st: _OmniState, m: _Mission, idx: np.ndarray, after: np.ndarray) -> int:
    """Exchanges of nodes ``idx`` at waypoints in (after, done_at] (they answer longer on a retry)."""
    until = np.full(st.n, -1, np.int64)
    until[idx] = st.done_at[idx]
    lo = np.full(st.n, _NEVER, np.int64)
    lo[idx] = after
    count = 0
    for wi, ni in m.source.pairs(until, m.layout, m.chunk_pairs):
        sel = (wi > lo[ni]) & (wi <= until[ni])
        if sel.any():
            count += int(np.count_nonzero(m.source.measure(wi[sel], ni[sel]).in_range))
    return count


def _recovery_round(st: _OmniState, m: _Mission) -> bool:
    """One re-choice for every node that needs one (module docstring); False when none did."""
    can = st.rechoices < RECOVERY_ROUNDS
    # (b) a final estimate outside the diamond that was used: re-localize from P_f's diamond (a
    # node whose estimate and waypoints were already found consistent is not checked again: the
    # check is a function of those two only)
    loc = np.flatnonzero(can & (st.reason == Reason.LOCALIZED) & ~st.checked)
    wrong_parts = [np.empty(0, np.int64)]
    for b in range(0, loc.size, _BLOCK):
        lb = loc[b:b + _BLOCK]
        rw = omni_ranging_waypoints(st.estimates[lb], m.design)
        f = m.lattice.index(rw.scan, rw.number)
        wrong_parts.append(lb[rw.valid & (f >= 0).all(1) & (f != st.final_idx[lb]).any(1)])
    wrong = np.concatenate(wrong_parts)
    st.checked[loc] = True
    st.fallback[wrong] = st.estimates[wrong]
    st.fallback_idx[wrong] = st.final_idx[wrong]
    # (a) a failed (or, at the end of the flight, still pending) node keeps answering to the end of
    # the next scan, then is re-estimated from its stored distances (module docstring)
    failed = np.flatnonzero(can & st.heard & ~st.given_up & ((st.reason < 0) | np.isin(st.reason, _RECOVERABLE)))
    before = st.done_at[failed]
    st.done_at[failed] = m.next_end[np.minimum(before, m.next_end.size - 1)]
    st.measurements += _answers_between(st, m, failed, before)
    est, ok = _stored_estimates(st, m, failed)
    st.given_up[failed[~ok]] = True
    failed, est = failed[ok], est[ok]
    todo = np.concatenate([wrong, failed])
    if not todo.size:
        return False
    points = np.concatenate([st.fallback[wrong], est])
    st.rechoices[todo] += 1
    st.checked[todo] = False
    old = st.done_at.copy()
    st.reason[todo] = -1
    st.final_idx[todo] = -1
    flown = _choose(st, m, todo, points)
    st.measurements += _answers_between(st, m, flown, old[flown])
    # the diamond comes from an accurate estimate: Theorem 3 gives true distances >= d_min, so a
    # measurement a ground error below d_min is noise, not a wrong diamond
    _final_pass(st, m, flown, floor=m.recover_d_min)
    kept = todo[np.isfinite(st.fallback[todo]).all(1) & (st.reason[todo] != Reason.LOCALIZED)]
    st.estimates[kept] = st.fallback[kept]  # the re-check failed: P_f stands
    st.final_idx[kept] = st.fallback_idx[kept]
    st.reason[kept] = Reason.LOCALIZED
    return True


def _stored_estimates(st: _OmniState, m: _Mission, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares (Eq. 3.8) of every distance >= d_min the drone stored for nodes ``idx``.

    The stored distances are those of all waypoints up to each node's ``done_at``.
    Returns (estimates (k, 2), ok (k,)).
    """
    if not idx.size:
        return np.zeros((0, 2)), np.zeros(0, bool)
    until = np.full(st.n, -1, np.int64)
    until[idx] = st.done_at[idx]
    local = np.full(st.n, -1, np.int64)
    local[idx] = np.arange(idx.size)
    ws, ns, ds = [], [], []
    for wi, ni in m.source.pairs(until, m.layout, m.chunk_pairs):
        sel = wi <= until[ni]
        wi, ni = wi[sel], ni[sel]
        if not wi.size:
            continue
        meas = m.source.measure(wi, ni)
        keep = meas.in_range & ~meas.below & (meas.ground >= m.design.d_min)
        ws.append(wi[keep])
        ns.append(local[ni[keep]])
        ds.append(meas.ground[keep])
    if not ws:
        return np.full((idx.size, 2), np.nan), np.zeros(idx.size, bool)
    w, nd, d = np.concatenate(ws), np.concatenate(ns), np.concatenate(ds)
    order = np.lexsort((w, nd))  # per node in flight order, as the literal reference stores them
    offsets = np.concatenate([[0], np.cumsum(np.bincount(nd, minlength=idx.size))])
    tr = trilaterate_csr(m.wps[w[order]], d[order], offsets)
    ok = tr.status == OK
    st.n_tri[idx[ok | (tr.status != TOO_FEW)]] += 1
    return tr.position, ok


def _localization(st: _OmniState, transform) -> Localization:
    localized = st.reason == Reason.LOCALIZED
    return Localization(
        estimates=transform.to_area(st.estimates),
        reason=st.reason.astype(np.int64),
        waypoints_used=np.where(localized[:, None], st.final_idx, -1),
        trilaterations=st.n_tri.astype(np.int64),
        measurements=int(st.measurements),
        extra={"p_hat": transform.to_area(st.p_hat), "rough_waypoints": st.picks, "case": st.case,
               "alias_retry": st.retried,
               "final_waypoints": st.final_idx, "recovered": st.rechoices},
    )


# ----------------------------------------------------------------------------------------------
# Simulation: the protocol on simulated ranges, plus what only the truth can tell
# ----------------------------------------------------------------------------------------------


def simulate_omni(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int, p_hat_err: float = 0.0,
                  alias_retry: bool = False, final_below_d_min: bool = False, chunk_pairs: int = 1_000_000,
                  source: SimulatedSource | None = None, recover: bool = True,
                  threads: int | None = None) -> MissionResult:
    """Simulate one OMNI mission over ``nodes`` (n, 2): :func:`localize_omni` on simulated ranges.

    The nodes are localized in spatial order and, for large deployments, in strips on several
    threads (:func:`~skyloc.mission.source.localize_in_parts`); the results do not depend on it.

    Parameters
    ----------
    plan, alias_retry, final_below_d_min, chunk_pairs, recover : as :func:`localize_omni`.
    nodes : (n, 2) true positions.
    scenario : the world the drone flies in (radio and drone errors used for the measurements).
    seed : integer key of the measurement noise (pair (waypoint i, node j) always gets the same noise).
    p_hat_err : extra error injected in each rough estimate, uniform in [-p_hat_err, p_hat_err] per
        coordinate (Fig. 7.14).
    source : a prepared :class:`SimulatedSource` (e.g. one recording the ranges for a log), used as
        it is (one part, its own node order).
    threads : threads for the strips (default :func:`~skyloc.mission.source.default_threads`).

    Returns
    -------
    MissionResult with ``extra``: the protocol's (``p_hat``, ``rough_waypoints``, ``case``,
    ``alias_retry``) and the truth-side ``rough_error`` (n,), ``same_diamond`` (n,) whether P^ and P
    select the same ranging waypoints, ``beta_min`` (n,) and ``bound`` (n,) of the final geometry at
    the true position (Eq. 3.9 at the smallest of the three ground distances).

    Examples
    --------
    Theorem 3's guarantee: every node within eps_L of the truth (eps_L(M) <= 0.6 m here):

    >>> from skyloc import Area, Drone, Radio, Scenario, deploy_uniform, plan_omni, simulate_omni
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> res = simulate_omni(plan_omni(sc, 0.6, 5), deploy_uniform(sc.area, 20, seed=1), sc, seed=7)
    >>> bool(res.localized.all()), bool(res.worst_error <= 0.6)
    (True, True)
    """
    nodes = np.asarray(nodes, float).reshape(-1, 2)

    def run(src: SimulatedSource) -> Localization:
        return localize_omni(plan, src, _perturbation(seed, src, p_hat_err), alias_retry, final_below_d_min,
                             chunk_pairs, recover)

    if source is not None:
        loc = run(source)
        return MissionResult.of(loc, nodes, **_truth(loc, nodes, plan, scenario))

    def run_with_truth(src: SimulatedSource) -> Localization:
        # the truth-side diagnostics are per node: computed in each part, on its thread
        loc = run(src)
        loc.extra.update(_truth(loc, nodes[src.node_keys], plan, scenario))
        return loc

    loc = localize_in_parts(run_with_truth, SimulatedSource(plan, nodes, scenario, seed),
                            OMNI_NODE_EXTRAS + _TRUTH_EXTRAS, threads=threads)
    truth = {k: loc.extra.pop(k) for k in _TRUTH_EXTRAS}
    return MissionResult.of(loc, nodes, **truth)


#: The per-node entries of an OMNI Localization's ``extra``.
OMNI_NODE_EXTRAS = ("p_hat", "rough_waypoints", "case", "alias_retry", "final_waypoints", "recovered")
#: The truth-side entries a simulated OMNI mission adds (:func:`_truth`).
_TRUTH_EXTRAS = ("rough_error", "same_diamond", "beta_min", "bound")


def _perturbation(seed: int, source, p_hat_err: float):
    """Fig. 7.14's injected P^ error, keyed by each node's index in the deployment."""
    if not p_hat_err > 0:
        return None
    keys = getattr(source, "node_keys", None)
    if keys is None:
        return lambda idx: p_hat_noise(int(seed), idx, p_hat_err)
    return lambda idx: p_hat_noise(int(seed), keys[idx], p_hat_err)


def _truth(loc: Localization, nodes, plan: Plan, scenario: Scenario) -> dict:
    """The truth-side diagnostics of :func:`simulate_omni` (``_TRUTH_EXTRAS``, per node of ``loc``)."""
    _, design, _, lattice = _setup(plan)
    p_hat, final_idx = loc.extra["p_hat"], loc.extra["final_waypoints"]
    n = len(nodes)
    same = np.zeros(n, bool)
    beta = np.full(n, np.nan)
    bound = np.full(n, np.nan)
    to_canonical = transform_of(plan).to_canonical
    for s in range(0, n, _BLOCK):   # blocks: temporaries stay in cache
        blk = np.arange(s, min(s + _BLOCK, n))
        ok = blk[np.isfinite(p_hat[blk]).all(1)]
        if ok.size:
            true_rw = omni_ranging_waypoints(to_canonical(nodes[ok]), design)
            fi = lattice.index(true_rw.scan, true_rw.number)
            same[ok] = (fi == final_idx[ok]).all(1) & true_rw.valid
        has = blk[(final_idx[blk] >= 0).all(1)]  # the chosen ranging triple, localized or not (Fig. 7.14's bound)
        if has.size:
            xy = plan.waypoints[final_idx[has]]
            b = _beta_min(nodes[has], xy)
            dmin = np.hypot(*(xy - nodes[has][:, None, :]).transpose(2, 0, 1)).min(1)
            beta[has] = b
            with np.errstate(divide="ignore", invalid="ignore"):
                bound[has] = ground_error_instrumental(dmin, scenario.drone.h, scenario.radio.eps_s) / np.sin(b / 2)
    return {"rough_error": np.hypot(*(p_hat - nodes).T), "same_diamond": same, "beta_min": beta, "bound": bound}


def simulate_omni_reference(plan: Plan, nodes: np.ndarray, scenario: Scenario, seed: int, p_hat_err: float = 0.0,
                            alias_retry: bool = False, final_below_d_min: bool = False,
                            recover: bool = True) -> MissionResult:
    """The literal OMNI mission (:func:`localize_omni_reference`) on simulated ranges, for small cases."""
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    src = SimulatedSource(plan, nodes, scenario, seed)
    loc = localize_omni_reference(plan, src, _perturbation(seed, src, p_hat_err), alias_retry, final_below_d_min,
                                  recover)
    return MissionResult.of(loc, nodes, **_truth(loc, nodes, plan, scenario))


# ----------------------------------------------------------------------------------------------
# The literal reference: waypoint by waypoint, node by node
# ----------------------------------------------------------------------------------------------


def localize_omni_reference(plan: Plan, source: RangeSource,
                            perturb: Callable[[np.ndarray], np.ndarray] | None = None, alias_retry: bool = False,
                            final_below_d_min: bool = False, recover: bool = True) -> Localization:
    """The literal OMNI protocol, one waypoint and one node at a time (for small cases and tests).

    Same protocol and same ranges as :func:`localize_omni`; the tessellation by the brute-force
    oracle :func:`~skyloc.planning.omni.omni_ranging_waypoints_reference` and the trilaterations by
    :func:`~skyloc.model.trilateration.trilaterate_reference`.
    """
    cplan, design, _, lattice = _setup(plan)
    n = source.n_nodes
    sim = _Reference(design, lattice, cplan, source, perturb, alias_retry, final_below_d_min, recover)
    for j in range(plan.n_waypoints):
        for i in source.near(j):
            if sim.finished[i]:
                continue
            sim.range_pair(j, i)
            sim.advance(j, i)
        for i in range(n):  # nodes whose last ranging waypoint is here but that this waypoint cannot hear
            sim.advance(j, i)
    last = plan.n_waypoints - 1
    for i in range(n):  # the end of the flight: still pending nodes, with whatever was stored
        if not sim.finished[i] and sim.final[i] is None and sim.recover_at[i] is None and sim.in_range_at[i]:
            sim.fail(last, i, -1)
        sim.advance(last, i)
    for i in range(n):
        if sim.reason[i] < 0:
            sim.reason[i] = Reason.TOO_FEW if sim.in_range_at[i] else Reason.OUT_OF_RANGE
    pk = np.array([p + [-1] * (3 - len(p)) for p in sim.picks], np.int64).reshape(n, 3)
    localized = sim.reason == Reason.LOCALIZED
    t = transform_of(plan)
    return Localization(
        estimates=t.to_area(sim.estimates), reason=sim.reason,
        waypoints_used=np.where(localized[:, None], sim.final_idx, -1),
        trilaterations=sim.n_tri, measurements=sim.measurements,
        extra={"p_hat": t.to_area(sim.p_hat), "rough_waypoints": pk, "case": sim.case,
               "alias_retry": np.array(sim.retried, bool), "final_waypoints": sim.final_idx,
               "recovered": sim.rechoices})


class _Reference:
    """Per-node state of the literal protocol (plain Python lists, one node at a time)."""

    def __init__(self, design, lattice, plan, source, perturb, alias_retry, final_below_d_min, recover):
        n = source.n_nodes
        self.final_below_d_min = final_below_d_min
        self.recover = recover
        self.recover_d_min = _recover_d_min(design, final_below_d_min)
        self.rechoices = np.zeros(n, np.int64)
        self.fallback: list = [None] * n
        self.recover_at: list = [None] * n  # waypoint at which a failed node is re-estimated
        self.why = [-1] * n  # ... and why it failed
        self.design, self.source, self.perturb, self.alias_retry = design, source, perturb, alias_retry
        self.lattice = lattice
        self.wps = plan.waypoints
        self.scan_of = [int(s) for s in plan.scan]
        self.kept: list[dict[int, float]] = [{} for _ in range(n)]  # waypoint -> kept ground distance (>= d_min)
        self.measured: list[dict[int, float]] = [{} for _ in range(n)]  # waypoint -> any ground distance measured
        self.in_range_at: list[set[int]] = [set() for _ in range(n)]  # waypoints that heard the node
        self.picks: list[list[int]] = [[] for _ in range(n)]  # the rough-estimate measurements
        self.target: list[int | None] = [None] * n  # waypoint at which the node is finished
        self.final: list[list[int] | None] = [None] * n  # its three ranging waypoints
        self.finished = [False] * n
        self.retried = [False] * n
        self.reason = np.full(n, -1, np.int64)
        self.p_hat = np.full((n, 2), np.nan)
        self.case = np.zeros(n, np.int64)
        self.estimates = np.full((n, 2), np.nan)
        self.final_idx = np.full((n, 3), -1, np.int64)
        self.n_tri = np.zeros(n, np.int64)
        self.measurements = 0

    def range_pair(self, j: int, i: int) -> None:
        """Beacon at waypoint j, node i answers if in range; keep the distance if >= d_min."""
        mm = self.source.measure(j, i)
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
            self.fail(j, i, _status_reason(tr.status)[0])
            return
        ph = tr.position[0]
        if self.perturb is not None:
            ph = ph + self.perturb(np.array([i]))[0]
        self.p_hat[i] = ph
        self.choose(j, i, ph)

    def choose(self, j: int, i: int, point) -> None:
        """Select the ranging waypoints of ``point``; the node is finished once all are flown."""
        d = self.design
        scans, numbers = omni_ranging_waypoints_reference(point, d)
        x = min(max(float(point[0]), 0.0), d.qx)
        self.case[i] = 45 if scans[0] != _sigma(x, d) else 46
        f = [int(self.lattice.index(s, q)) for s, q in zip(scans, numbers)]
        if min(f) < 0:  # beyond the lattice, or a lattice waypoint the (clipped) path does not fly
            self.fail(j, i, Reason.NOT_FLOWN)
            return
        self.final[i] = f
        self.final_idx[i] = f
        self.target[i] = max(max(f), j)

    def fail(self, j: int, i: int, why: int, alias: bool = True) -> None:
        """Node i's protocol failed at waypoint j: try the alias, then the recovery, or give up.

        The alias of P^ is tried once (an option; not after a failed final trilateration), then the
        recovery (a kept P_f stands, or a new estimate from every stored distance).
        """
        if alias and self.alias_retry and not self.retried[i] and np.isfinite(self.p_hat[i]).all():
            self.retried[i] = True
            alias = _alias(self.p_hat[i][None], self.wps[self.picks[i]][None])[0]
            self.final[i] = None
            self.choose(j, i, alias)
            return
        if self.fallback[i] is not None:  # re-checking a final estimate failed: it stands
            self.estimates[i], self.final_idx[i] = self.fallback[i]
            self.reason[i] = Reason.LOCALIZED
            self.finished[i] = True
            return
        if self.recover and self.rechoices[i] < RECOVERY_ROUNDS:
            self.final[i] = None  # it keeps answering to the end of the next scan
            self.recover_at[i] = self.next_end(j)
            self.why[i] = why
            return
        self.reason[i] = why
        self.finished[i] = True

    def next_end(self, j: int) -> int:
        """The last waypoint of the scan flown after waypoint j's (the flight's last if none)."""
        sc, last, k = self.scan_of, len(self.scan_of) - 1, j
        while k < last and sc[k + 1] == sc[j]:
            k += 1
        if k == last:
            return last
        k += 1
        while k < last and sc[k + 1] == sc[k]:
            k += 1
        return k

    def advance(self, j: int, i: int) -> None:
        """At waypoint j, after its ranging: node i's due re-estimate and final trilaterations."""
        while not self.finished[i]:
            if self.recover_at[i] == j:
                self.recover_at[i] = None
                self.recovery(j, i)
            elif self.final[i] is not None and self.target[i] == j:
                self.finish(j, i)
            else:
                return

    def recovery(self, j: int, i: int) -> None:
        """Re-estimate failed node i from every distance stored up to waypoint j, then choose again."""
        est = self.stored_estimate(i)
        if est is None:
            self.reason[i] = self.why[i]
            self.finished[i] = True
            return
        self.rechoices[i] += 1
        self.final_idx[i] = -1
        self.choose(j, i, est)

    def stored_estimate(self, i: int):
        """Least squares of every distance >= d_min stored for node i (in flight order), or None."""
        kept = self.kept[i]
        if len(kept) < 3:
            return None
        order = sorted(kept)
        self.n_tri[i] += 1
        tr = trilaterate_reference(self.wps[order][None], np.array([[kept[x] for x in order]]))
        return tr.position[0] if tr.ok[0] else None

    def finish(self, j: int, i: int) -> None:
        """All three ranging waypoints flown: final trilateration from the kept distances."""
        f = self.final[i]
        assert f is not None  # finish runs at the node's target, set with its final waypoints by choose
        if not all(x in self.in_range_at[i] for x in f):
            self.fail(j, i, Reason.OUT_OF_RANGE)
            return
        if self.final_below_d_min:
            store = self.measured[i]
        elif self.rechoices[i] > 0:  # a recovery triple: distances down to d_min - E_d are accepted
            store = {x: g for x, g in self.measured[i].items() if g >= self.recover_d_min}
        else:
            store = self.kept[i]
        if not all(x in store for x in f):
            self.fail(j, i, Reason.TOO_FEW)
            return
        self.n_tri[i] += 1
        tr = trilaterate_reference(
            self.wps[f][None], np.array([[store[x] for x in f]]), x0=np.full((1, 2), np.nan)
        )
        if not tr.ok[0]:
            self.fail(j, i, _status_reason(tr.status)[0], alias=False)
            return
        est = tr.position[0]
        if self.recover and self.rechoices[i] < RECOVERY_ROUNDS:
            scans, numbers = omni_ranging_waypoints_reference(est, self.design)
            g = [int(self.lattice.index(s_, q)) for s_, q in zip(scans, numbers)]
            if min(g) >= 0:
                if g != list(f):  # P_f lies in another diamond: re-localize from its waypoints
                    self.rechoices[i] += 1
                    self.fallback[i] = (est, list(f))
                    self.final[i] = None
                    self.choose(j, i, est)
                    return
        self.finished[i] = True
        self.estimates[i] = est
        self.reason[i] = Reason.LOCALIZED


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
