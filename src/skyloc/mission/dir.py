"""The DIR mission: drone and sensor protocols of Algorithms 2 and 3 (Sec. 7.3.2), simulated.

At every waypoint, in flight order, the drone sends a beacon on each of its six orientations
(Tab. 7.1). A node that is inside a sector (ground direction within theta of psi, Fig. 7.2) and
within slant range r hears that beacon; if the slot R[d] of its register for that orientation
is empty it acks, the drone computes the ground distance from the round-trip slant range and
sends it only if it is >= d_min (Algorithm 2); the node stores it in R[d] (Algorithm 3). The
node trilaterates **once**, as soon as its register holds measurements of the three
orientation *types* hor, up and dw (Theorem 7's beta_min >= pi/3 - 2 theta needs three types,
see docs/decisions/ch7.md), using for each type its earliest stored measurement, and then stops
listening.

The protocol reads its ranges (and which sector heard each pair) from a
:class:`~skyloc.mission.source.RangeSource` and never sees the truth, so it runs unchanged on a
replayed range log. Two implementations see the very same ranges:

* :func:`localize_dir` — vectorized over (waypoint, node) pairs, scan by scan in flight order,
  only for nodes still listening;
* :func:`localize_dir_reference` — a literal transcription of Algorithms 2-3 looping over
  waypoints, orientations and nodes (for small cases and the tests).

:func:`simulate_dir` and :func:`simulate_dir_reference` run them on a
:class:`~skyloc.mission.source.SimulatedSource` (keyed noise, so order and batching do not matter).
"""

from __future__ import annotations

import hashlib

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..model.antennas import (
    N_ORIENTATIONS,
    ORIENTATIONS,
    TYPE_INDEX,
    orientation_angles,
    orientation_types,
)
from ..model.kernels import LazyKernels
from ..model.trilateration import (
    COLLINEAR,
    NOT_CONVERGED,
    OK,
    anchors_collinear,
    trilaterate,
    trilaterate_reference,
)
from ..planning.dir import waypoint_path_distance
from ..planning.frames import canonical, transform_of
from ..planning.plan import Plan
from ..reasons import Reason
from ..scenario import Scenario
from .flight import ScanLayout
from .result import Localization, MissionResult
from .source import RangeSource, SimulatedSource, localize_in_parts

__all__ = ["DIR_EXTRA_KEYS", "localize_dir", "localize_dir_reference", "simulate_dir", "simulate_dir_reference"]

#: The candidate pairs are a superset of those in range by this margin (m); ``measure`` decides.
_PAD = 1e-9

#: Per-node entries of ``MissionResult.extra`` (besides a few scalars).
DIR_EXTRA_KEYS = ("orientations_used", "beacons_heard", "acks", "localized_at_waypoint",
                  "path_distance", "register_filled")

_BIG = np.iinfo(np.int64).max
#: Nodes per step of :func:`_finish` (temporaries stay in cache).
_BLOCK = 1 << 15
_TYPES_OF_SLOT = orientation_types()  # (6,) 0 hor, 1 up, 2 dw


def _check(plan: Plan) -> tuple[float, float]:
    if plan.algorithm != "dir":
        raise ParameterError(f"The DIR protocol needs a DIR plan (skyloc plan dir); got a {plan.algorithm!r} plan.")
    return float(plan.guarantee["d_min"]), float(plan.guarantee["theta"])


def _choose_slots(slot_wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per node, the slot of each type (hor, up, dw) with the earliest fill; and the completion waypoint.

    slot_wp : (n, 6) waypoint index of each register fill, _BIG when empty.
    Returns chosen (n, 3) slot indices and T (n,) = max over types of the earliest fill (_BIG if a type is missing).
    """
    n = slot_wp.shape[0]
    chosen = np.empty((n, 3), np.int64)
    first = np.empty((n, 3), np.int64)
    for k in range(3):
        slots = np.flatnonzero(_TYPES_OF_SLOT == k)  # two slots per type
        sub = slot_wp[:, slots]
        j = np.argmin(sub, axis=1)  # ties impossible: one sector per waypoint
        chosen[:, k] = slots[j]
        first[:, k] = sub[np.arange(n), j]
    return chosen, first.max(axis=1)


def _sided_init(anchors: np.ndarray, ranges: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Initial guess from the beacons' orientations: mean of w_i + d_i (cos psi_i, sin psi_i)."""
    u = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    return (anchors + ranges[..., None] * u).mean(axis=1)


def _trilaterate_dir(anchors, ranges, psi, reference: bool):
    """Trilaterate (Eq. 3.8); collinear anchors (three waypoints of one scan) are solved on the beams' side.

    Three waypoints on one vertical scan leave a mirror alias across the scan (Fig. 3.8a), but a
    DIR node knows the orientation psi of each beacon, hence on which side of the scan it lies:
    :func:`_sided_init` is the side hint ``x0`` of :func:`~skyloc.model.trilateration.trilaterate`.
    Returns (position (k, 2), status (k,), collinear (k,) bool).
    """
    solve = trilaterate_reference if reference else trilaterate
    res = solve(anchors, ranges, x0=_sided_init(anchors, ranges, psi))
    return res.position, res.status, anchors_collinear(anchors)


def _finish(plan: Plan, n: int, slot_wp, slot_dist, done_at, heard, acks, measurements: int, reference: bool,
            n_chunks: int | None = None) -> Localization:
    """The trilateration of every node whose register holds the three types, and the outcome of the others."""
    estimates = np.full((n, 2), np.nan)
    reason = np.full(n, Reason.LOCALIZED, np.int64)
    used = np.full((n, 3), -1, np.int64)
    orient = np.full((n, 3), -1, np.int64)
    trilats = np.zeros(n, np.int64)
    same_scan = np.zeros(n, bool)
    done = done_at >= 0
    for b in range(0, n, _BLOCK):   # blocks: the temporaries stay in cache
        blk = slice(b, min(b + _BLOCK, n))
        _finish_block(plan.waypoints, b + np.flatnonzero(done[blk]), slot_wp, slot_dist, reference, estimates,
                      reason, used, orient, trilats, same_scan)
    idx = np.flatnonzero(done)
    # Never-localized nodes: no beacon heard at all, or too few orientation types.
    nd = ~done
    reason[nd] = np.where(heard[nd] > 0, Reason.TOO_FEW, Reason.OUT_OF_RANGE)
    wdist = _path_distance(plan)
    path_distance = np.full(n, np.nan)
    path_distance[idx] = wdist[done_at[idx]]
    filled = slot_wp < _BIG
    extra = {
        "orientations_used": orient,
        "beacons_heard": heard,
        "acks": acks,
        "localized_at_waypoint": np.where(done, done_at, -1),
        "path_distance": path_distance,
        "register_filled": filled,
        "measurements_per_node": filled.sum(axis=1),
        "collinear_waypoints": same_scan,
        "acks_without_distance": int(acks.sum() - measurements),
        "d_min": float(plan.guarantee["d_min"]),
        "theta": float(plan.guarantee["theta"]),
    }
    if n_chunks is not None:
        extra["chunks_flown"] = n_chunks
    return Localization(estimates=estimates, reason=reason, waypoints_used=used, trilaterations=trilats,
                        measurements=int(measurements), extra=extra)


def _finish_block(W, idx, slot_wp, slot_dist, reference: bool, estimates, reason, used, orient, trilats,
                  same_scan) -> None:
    """Trilaterate the nodes ``idx`` (all with three types) from their chosen register slots."""
    if not idx.size:
        return
    chosen, _ = _choose_slots(slot_wp[idx])
    rows = idx[:, None]
    wsel = slot_wp[rows, chosen]
    anchors = W[wsel]
    ranges = slot_dist[rows, chosen]
    psi = orientation_angles()[chosen]
    pos, status, col = _trilaterate_dir(anchors, ranges, psi, reference)
    ok = status == OK
    estimates[idx[ok]] = pos[ok]
    reason[idx[status == COLLINEAR]] = Reason.DEGENERATE
    reason[idx[status == NOT_CONVERGED]] = Reason.NOT_CONVERGED
    same_scan[idx] = col
    used[idx] = wsel
    orient[idx] = chosen
    trilats[idx] = 1


_PATH_DISTANCE: dict = {}


def _path_distance(plan: Plan) -> np.ndarray:
    """:func:`~skyloc.planning.dir.waypoint_path_distance`, remembered for the last few plans.

    A mission run in parts asks it once per part, and it is a Python loop over the waypoints.
    """
    h = hashlib.blake2b(digest_size=16)
    for a in (plan.waypoints, plan.polyline):
        a = np.ascontiguousarray(a, float)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    key = h.digest()
    if key not in _PATH_DISTANCE:
        if len(_PATH_DISTANCE) >= 4:
            _PATH_DISTANCE.pop(next(iter(_PATH_DISTANCE)))
        wdist = waypoint_path_distance(plan)
        wdist.setflags(write=False)  # shared between the parts
        _PATH_DISTANCE[key] = wdist
    return _PATH_DISTANCE[key]


def simulate_dir(plan: Plan, nodes: ArrayLike, scenario: Scenario, seed: int, chunk_pairs: int = 1_000_000,
                 source: SimulatedSource | None = None, threads: int | None = None) -> MissionResult:
    """Simulate a DIR mission (Algorithms 2-3): :func:`localize_dir` on simulated ranges.

    The nodes are localized in spatial order and, for large deployments, in strips on several
    threads (:func:`~skyloc.mission.source.localize_in_parts`); the results do not depend on it.

    Parameters
    ----------
    plan : a DIR :class:`~skyloc.planning.plan.Plan` (``plan_dir``); its guarantee gives d_min and theta.
    nodes : (n, 2) true node positions.
    scenario : radio (r, eps_s, error law) and drone (h, gamma_d, gamma_h) of the mission.
    seed : integer key of the measurement noise (pair (w, P) always gets the same noise).
    chunk_pairs : about how many (waypoint, node) pairs are processed per vectorized step (bounds memory).
    source : a prepared :class:`SimulatedSource` (e.g. one recording the ranges for a log), used as
        it is (one part, its own node order).
    threads : threads for the strips (default :func:`~skyloc.mission.source.default_threads`).

    Returns
    -------
    MissionResult
        ``trilaterations`` is 1 for every node that reached three types (0 otherwise);
        ``extra`` holds per node the orientations (register slots) and waypoints used, the number
        of beacons heard and acked until localization, the waypoint and path distance at
        localization, and the final register occupancy.

    Examples
    --------
    Eq. (7.2)'s guarantee: every node localized once, within eps_L of the truth:

    >>> from skyloc import Area, Drone, Radio, Scenario, deploy_uniform, plan_dir, simulate_dir
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> res = simulate_dir(plan_dir(sc, 0.6, 5), deploy_uniform(sc.area, 20, seed=1), sc, seed=7)
    >>> bool(res.localized.all()), bool(res.worst_error <= 0.6), int(res.trilaterations.sum())
    (True, True, 20)
    """
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    if source is not None:
        return MissionResult.of(localize_dir(plan, source, chunk_pairs), nodes)
    loc = localize_in_parts(lambda src: localize_dir(plan, src, chunk_pairs),
                            SimulatedSource(plan, nodes, scenario, seed), DIR_NODE_EXTRAS,
                            DIR_SUM_EXTRAS, threads=threads)
    return MissionResult.of(loc, nodes)


#: The per-node entries of a DIR Localization's ``extra``, and the counts that add up over node sets.
DIR_NODE_EXTRAS = DIR_EXTRA_KEYS + ("measurements_per_node", "collinear_waypoints")
DIR_SUM_EXTRAS = ("acks_without_distance", "chunks_flown")


def localize_dir(plan: Plan, source: RangeSource, chunk_pairs: int = 1_000_000) -> Localization:
    """The DIR protocol (Algorithms 2-3) on the ranges of ``source``, vectorized over (waypoint, node) pairs.

    At each waypoint the drone beams the six orientations of Table 7.1; a node in a sector whose
    register slot is empty acks, and keeps the ground distance when it is >= d_min. Once its
    register holds the three types (hor, up, dw) the node trilaterates once, Eq. (3.8) with the
    side hint of the beams, within Eq. (7.2)'s precision, and stops listening. The geometry
    (orientations, scan layout) is that of the plan's canonical frame
    (:func:`skyloc.planning.frames.canonical`); the estimates are returned in the plan's frame.

    Parameters
    ----------
    plan : Plan
        A DIR plan (:func:`~skyloc.planning.dir.plan_dir`); its guarantee gives d_min and theta.
    source : RangeSource
        Where the ranges come from (simulated or replayed), see :mod:`skyloc.mission.source`.
    chunk_pairs : int, default 1_000_000
        About how many (waypoint, node) pairs are processed per vectorized step (bounds memory).

    Returns
    -------
    Localization
        ``extra`` holds per node the orientations (register slots) and waypoints used, the beacons
        heard and acked until localization, the waypoint and path distance at localization, and
        the final register occupancy.

    Examples
    --------
    The same ranges give the same estimates as :func:`simulate_dir`:

    >>> from skyloc import (Area, Drone, Radio, Scenario, SimulatedSource, deploy_uniform,
    ...                     localize_dir, plan_dir, simulate_dir)
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> plan = plan_dir(sc, 0.6, 5)
    >>> nodes = deploy_uniform(sc.area, 20, seed=1)
    >>> loc = localize_dir(plan, SimulatedSource(plan, nodes, sc, key=7))
    >>> bool(np.array_equal(loc.estimates, simulate_dir(plan, nodes, sc, seed=7).estimates))
    True
    """
    d_min, theta = _check(plan)
    area_plan, plan = plan, canonical(plan)
    n = source.n_nodes
    slot_wp = np.full((n, N_ORIENTATIONS), _BIG, np.int64)
    slot_dist = np.full((n, N_ORIENTATIONS), np.nan)
    done_at = np.full(n, -1, np.int64)
    heard = np.zeros(n, np.int64)
    acks = np.zeros(n, np.int64)
    measurements = 0
    # Pairs scan by scan, only for nodes still listening (answer_until is updated after every
    # block); within a block each node's pairs come in flight order, which is all the register
    # logic needs (the earliest fill of a slot wins).
    answer_until = np.full(n, _BIG, np.int64)
    chunks = 0
    _KERNELS.ensure()
    for wi, ni in source.pairs(answer_until, ScanLayout.of(plan), chunk_pairs, pad=_PAD):
        chunks += 1
        # Sector of each pair (nominal waypoint: DIR assumes gamma_d = gamma_h = 0, Sec. 7.2).
        d = source.sectors(wi, ni, theta)
        keep = d >= 0
        wi, ni, d = wi[keep], ni[keep], d[keep]
        if wi.size == 0:
            continue
        meas = source.measure(wi, ni)
        measurements += int(_register_block(wi, ni, d, meas.in_range, meas.below, meas.ground, float(d_min),
                                            _TYPES_OF_SLOT, slot_wp, slot_dist, done_at, answer_until, heard, acks))
    return _to_area(_finish(plan, n, slot_wp, slot_dist, done_at, heard, acks, measurements, False, n_chunks=chunks),
                    area_plan)


_KERNELS = LazyKernels(globals())


@_KERNELS.register(nogil=True)
def _register_block(wi, ni, slot, in_range, below, ground, d_min, type_of_slot, slot_wp, slot_dist, done_at,
                    answer_until, heard, acks):
    """Algorithms 2-3 over one block of pairs (in a sector), node run by node run.

    Returns the distances delivered and kept.

    Per node (its pairs are contiguous and in flight order): a beacon in range on orientation d
    is heard; if R[d] was empty at the start of the block it is acked, and the first one whose
    ground distance is >= d_min (and s' >= h) fills R[d]. Once R holds the three types the node
    completes at T = the latest of the types' earliest fills (Theorem 7), stops listening, and the
    fills after T are dropped; beacons and acks count up to T. (The literal statement is
    :func:`localize_dir_reference`; the tests compare the two.)
    """
    delivered = 0
    fill_w = np.empty(6, np.int64)
    fill_d = np.empty(6)
    empty0 = np.empty(6, np.bool_)
    m = wi.shape[0]
    a = 0
    while a < m:
        j = ni[a]
        b = a
        while b < m and ni[b] == j:
            b += 1
        for s in range(6):
            empty0[s] = slot_wp[j, s] == _BIG
            fill_w[s] = _BIG
        touched = False
        for t in range(a, b):
            s = slot[t]
            if in_range[t] and empty0[s] and fill_w[s] == _BIG and not below[t] and ground[t] >= d_min:
                fill_w[s] = wi[t]
                fill_d[s] = ground[t]
                touched = True
        for s in range(6):
            if fill_w[s] != _BIG:
                slot_wp[j, s] = fill_w[s]
                slot_dist[j, s] = fill_d[s]
        if touched:
            T: np.int64 | int = np.int64(-1)  # numba types it int64; ``first`` may be the Python int _BIG
            for k in range(3):
                first = _BIG
                for s in range(6):
                    if type_of_slot[s] == k and slot_wp[j, s] < first:
                        first = slot_wp[j, s]
                if first > T:
                    T = first
            if T < _BIG:
                done_at[j] = T
                answer_until[j] = T
                for s in range(6):
                    if T < slot_wp[j, s] < _BIG:
                        slot_wp[j, s] = _BIG
                        slot_dist[j, s] = np.nan
        until = done_at[j] if done_at[j] >= 0 else _BIG
        for t in range(a, b):
            if in_range[t] and wi[t] <= until:
                heard[j] += 1
                s = slot[t]
                if empty0[s] and wi[t] <= fill_w[s]:
                    acks[j] += 1
        for s in range(6):
            if fill_w[s] != _BIG and fill_w[s] <= until:
                delivered += 1
        a = b
    return delivered


def _to_area(loc: Localization, plan: Plan) -> Localization:
    loc.estimates = transform_of(plan).to_area(loc.estimates)
    return loc


def simulate_dir_reference(plan: Plan, nodes: ArrayLike, scenario: Scenario, seed: int) -> MissionResult:
    """The literal DIR mission (:func:`localize_dir_reference`) on simulated ranges, for small cases."""
    nodes = np.asarray(nodes, float).reshape(-1, 2)
    return MissionResult.of(localize_dir_reference(plan, SimulatedSource(plan, nodes, scenario, seed)), nodes)


def localize_dir_reference(plan: Plan, source: RangeSource) -> Localization:
    """Literal transcription of Algorithms 2 (drone) and 3 (sensor), one beacon at a time.

    For every waypoint w in flight order, for every orientation d = 0..5, for every node P still
    listening (``ranged`` below three types) that is inside the sector (w, psi_d) and in slant
    range r: P has heard the beacon; if R[d] is empty P acks, the drone measures the slant range
    and computes the ground distance, and sends it only if it is >= d_min; P stores it. When
    P's register holds the three types it trilaterates once and stops listening. The candidate
    nodes of a waypoint are the source's :meth:`~skyloc.mission.source.RangeSource.near`, a
    superset of the nodes in slant range.
    """
    d_min, theta = _check(plan)
    area_plan, plan = plan, canonical(plan)
    n = source.n_nodes
    W = plan.waypoints
    R = [[None] * N_ORIENTATIONS for _ in range(n)]  # the register: (waypoint, distance) per slot
    types_seen: list[set[int]] = [set() for _ in range(n)]
    done_at = np.full(n, -1, np.int64)
    heard = np.zeros(n, np.int64)
    acks = np.zeros(n, np.int64)
    measurements = 0
    remaining = n
    for w_idx in range(len(W)):  # Algorithm 2: for all w in W
        if remaining == 0:
            break
        cand = source.near(w_idx)
        slots = source.sectors(w_idx, cand, theta) if cand.size else np.zeros(0, np.int64)
        for o in ORIENTATIONS:  # SENDBEACON on every orientation d = 0..5
            for j, slot in zip(cand, slots):
                if done_at[j] >= 0:  # Algorithm 3's loop has ended: the node no longer listens
                    continue
                if slot != o.index:  # not inside the sector (w, psi_d)
                    continue
                mj = source.measure(w_idx, j)
                if not bool(mj.in_range):
                    continue
                heard[j] += 1  # b = waitBeacon(); d = b.orientation
                if R[j][o.index] is not None:  # R[d] != 0: ignore the beacon
                    continue
                acks[j] += 1  # sendAck; the drone computes grdist
                grdist = float(mj.ground)
                if bool(mj.below) or not grdist >= d_min:  # Algorithm 2: send only if grdist >= d_min
                    continue
                R[j][o.index] = (w_idx, grdist)  # R[d] <- dist
                measurements += 1
                types_seen[j].add(TYPE_INDEX[o.type])
                if len(types_seen[j]) == 3:  # three types: trilateration, once
                    done_at[j] = w_idx
                    remaining -= 1
    slot_wp = np.full((n, N_ORIENTATIONS), _BIG, np.int64)
    slot_dist = np.full((n, N_ORIENTATIONS), np.nan)
    for j in range(n):
        for d, entry in enumerate(R[j]):
            if entry is not None:
                slot_wp[j, d], slot_dist[j, d] = entry
    return _to_area(_finish(plan, n, slot_wp, slot_dist, done_at, heard, acks, measurements, True), area_plan)
