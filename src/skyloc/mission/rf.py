"""RF: the range-free chord method of Ssu et al. [29] with a drone as the mobile anchor (Sec. 7.5).

The drone flies a path (a random-waypoint path over Q in the thesis, :func:`plan_rf`) and
broadcasts a beacon carrying its position every b_i metres (b_i in {1, 2} m). A node hears a
beacon when the drone is within slant range r, i.e. when the drone's ground projection lies in the
node's *hearing circle* of radius rho = sqrt(r^2 - h^2) (with a nominal drone; with rolling or
altitude errors the actual position decides, :func:`skyloc.model.ranging.measure_keyed`).

* A maximal run of consecutive heard beacons k_a..k_b is a **chord**: its end beacons lie (up to
  one beacon interval) on the hearing circle, so the node lies on the chord's perpendicular
  bisector (Sec. 2.2.1 on [29]) -- whatever the path does between them, since any two points of
  a circle have the centre on their bisector. The node notices the end of the run at the next
  beacon, k_b + 1, which it does not hear.
* A run that starts with the very first beacon of the flight (the drone took off inside the
  circle) or is still open when the drone stops is not a chord.
* A chord is kept when its length |w_ka w_kb| is at least ``min_chord`` (Sec. 7.5 prints
  "minimum chord length r = 150 m"; see docs/decisions/baselines.md).
* At each new kept chord the node looks for an earlier kept chord whose direction differs by at
  least ``min_angle`` (15 degrees, Sec. 7.5); if several, the one with the largest angle (ties:
  the earliest). It then localizes at the intersection of the two bisectors and stops listening.
* The drone knows n (as in Fig. 7.16) and stops at the beacon where the last node localizes; if
  the plan ends first (the step limit) it gives up and reports how many nodes it localized.

Two implementations produce the same result, beacon for beacon:

* :func:`simulate_rf` -- vectorized over (beacon, node) pairs, blocks of beacons in flight order,
  only for nodes still listening;
* :func:`simulate_rf_reference` -- a literal state machine per node, beacon after beacon.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from ..exceptions import InfeasibleError, ParameterError
from ..model.ranging import measure_keyed
from ..planning.plan import Plan
from ..reasons import Reason
from ..scenario import Scenario
from .flight import pairs_in_range
from .flight import reach as flight_reach
from .result import Localization, MissionResult

__all__ = ["RF_EXTRA_KEYS", "simulate_rf", "simulate_rf_reference", "run_rf", "BeaconTrack",
           "bisector_intersection", "line_angle", "rf_settings", "flown_plan", "rf_campaign_summary",
           "rf_give_up"]

#: Entries of ``MissionResult.extra`` written by both implementations.
RF_EXTRA_KEYS = ("chords", "chords_kept", "beacons_heard", "localized_at_beacon", "chord_angle",
                 "path_length_m", "flown_length_m", "beacons_sent", "gave_up", "localized_count")

_NONE = -1


def rf_settings(plan: Plan, scenario: Scenario, min_chord: float | None, min_angle: float | None
                ) -> tuple[float, float]:
    """(min_chord, min_angle): the arguments, else the plan's (an ``rf`` plan), else r and 15 degrees."""
    p = plan.params
    chord = float(min_chord if min_chord is not None else p.get("min_chord", scenario.radio.r))
    angle = float(min_angle if min_angle is not None else p.get("min_angle", math.radians(15.0)))
    rho = math.sqrt(max(scenario.radio.r ** 2 - scenario.drone.h ** 2, 0.0))
    if not (0 <= chord < 2 * rho):
        raise ParameterError(f"--min-chord {chord:g} m must be >= 0 and below the diameter {2 * rho:.2f} m of "
                             "the hearing circle (2 sqrt(r^2 - h^2)); lower it.")
    if not (0 < angle <= math.pi / 2):
        raise ParameterError(f"--min-angle {math.degrees(angle):g} deg must be in (0, 90] deg.")
    return chord, angle


class BeaconTrack:
    """The beacons of a plan in flight order: positions and distance flown to each.

    An ``rf`` plan (waypoints = the random waypoints) has a beacon every ``beacon_interval`` m of
    arc along its survey path, generated on demand (a long envelope costs no memory); for any other
    plan the beacons are its ranging waypoints.
    """

    def __init__(self, plan: Plan) -> None:
        p = plan.params
        self._interval = None
        if p.get("waypoints_are") == "vertices":
            from ..planning.baselines import PolylineArc, beacon_count

            self._path = PolylineArc(np.asarray(plan.polyline, float)[:-1])
            self._interval = float(p["beacon_interval"])
            self.count = beacon_count(self._path.vertices, self._interval)
        else:
            self._w = np.asarray(plan.waypoints, float)
            self.count = len(self._w)
            self._arc = (np.arange(self.count) * float(p["beacon_interval"]) if "beacon_interval" in p
                         else _path_distance(plan))

    def at(self, idx: ArrayLike) -> np.ndarray:
        """Positions (..., 2) of beacons ``idx``."""
        if self._interval is None:
            return self._w[np.asarray(idx, np.int64)]
        return self._path.at(np.asarray(idx, np.int64) * self._interval)

    def arclength(self, idx: ArrayLike) -> np.ndarray:
        """Distance flown from the start to beacons ``idx`` (m)."""
        if self._interval is None:
            return self._arc[np.asarray(idx, np.int64)]
        return np.asarray(idx, np.int64) * self._interval


def _path_distance(plan: Plan) -> np.ndarray:
    from ..planning.dir import waypoint_path_distance

    return waypoint_path_distance(plan)


def line_angle(u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    """Angle in [0, pi/2] between lines of unit directions ``u1``, ``u2`` (..., 2): arccos |u1 . u2|."""
    c = np.abs(u1[..., 0] * u2[..., 0] + u1[..., 1] * u2[..., 1])
    return np.arccos(np.minimum(c, 1.0))


def bisector_intersection(a1: ArrayLike, b1: ArrayLike, a2: ArrayLike, b2: ArrayLike) -> np.ndarray:
    """Intersection of the perpendicular bisectors of chords a1b1 and a2b2 (..., 2 each).

    Bisector i is {x : (b_i - a_i) . x = (b_i - a_i) . (a_i + b_i) / 2}; the 2x2 system is solved
    by Cramer's rule (the chords are never parallel here: their angle is >= min_angle > 0).
    """
    a1, b1, a2, b2 = (np.asarray(v, float) for v in (a1, b1, a2, b2))
    u1, u2 = b1 - a1, b2 - a2
    c1 = 0.5 * ((b1 * b1).sum(-1) - (a1 * a1).sum(-1))  # u1 . (a1 + b1) / 2
    c2 = 0.5 * ((b2 * b2).sum(-1) - (a2 * a2).sum(-1))
    det = u1[..., 0] * u2[..., 1] - u1[..., 1] * u2[..., 0]
    x = (c1 * u2[..., 1] - c2 * u1[..., 1]) / det
    y = (u1[..., 0] * c2 - u2[..., 0] * c1) / det
    return np.stack([x, y], -1)


def _exact_hearing(scenario: Scenario) -> bool:
    return scenario.drone.gamma_d == 0 and scenario.drone.gamma_h == 0


def _hears(w, q, wi, ni, scenario: Scenario, key: int) -> np.ndarray:
    """Which pairs (beacon at ``w``, node at ``q``; indices ``wi``, ``ni``) hear: actual slant distance <= r.

    Without position errors this is the formula of :func:`measure_keyed` with zero offsets
    (bit for bit: x - 0.0 == x), evaluated without drawing the four keyed uniforms per pair.
    """
    w, q = np.asarray(w, float), np.asarray(q, float)
    if _exact_hearing(scenario):
        h = scenario.drone.h
        return np.sqrt((q[:, 0] - w[:, 0]) ** 2 + (q[:, 1] - w[:, 1]) ** 2 + h ** 2) <= scenario.radio.r
    return measure_keyed(w, q, wi, ni, scenario.drone, scenario.radio, key).in_range


def _check(plan: Plan, nodes) -> tuple[np.ndarray, BeaconTrack]:
    p = np.asarray(nodes, float).reshape(-1, 2)
    track = BeaconTrack(plan)
    if track.count < 2:
        raise ParameterError(f"RF needs a plan with beacons; the {plan.algorithm!r} plan has {track.count}.")
    return p, track


def _finish(plan: Plan, p, track: BeaconTrack, scenario, chords, loc_at, est, angle, heard, pair_chords, stop_at,
            on_give_up: str, reference: bool) -> MissionResult:
    """Assemble the :class:`MissionResult` shared by both implementations."""
    n = len(p)
    localized = loc_at >= 0
    all_done = bool(localized.all())
    last = track.count - 1
    stop = int(stop_at) if all_done and n else last
    flown = float(track.arclength(stop)) if n else 0.0
    if all_done and n:
        ret = float(np.hypot(*(track.at(stop) - plan.polyline[0])))
    else:
        ret = float(plan.length - track.arclength(last))  # the rest of the polyline: the flight back home
    reason = np.full(n, int(Reason.LOCALIZED), np.int64)
    kept = chords["kept"]
    reason[~localized & (heard == 0)] = int(Reason.OUT_OF_RANGE)
    reason[~localized & (heard > 0)] = int(Reason.TOO_FEW)
    estimates = np.where(localized[:, None], est, np.nan)
    extra = {
        "chords": chords["count"], "chords_kept": kept, "beacons_heard": heard,
        "localized_at_beacon": loc_at, "chord_angle": angle, "chord_pairs": pair_chords,
        "path_length_m": flown + ret, "flown_length_m": flown, "return_length_m": ret,
        "beacons_sent": stop + 1 if n else 0, "gave_up": not all_done, "localized_count": int(localized.sum()),
        "localized_at_m": np.where(localized, track.arclength(np.maximum(loc_at, 0)), np.nan),
        "reference": reference,
    }
    if not all_done and on_give_up == "raise":
        raise InfeasibleError(
            f"RF gave up at the end of its path ({flown / 1000:.1f} km, {track.count} beacons): localized "
            f"{int(localized.sum())} of {n} nodes; raise --max-legs or lower --min-chord.",
            constraint="step limit", suggestions={})
    loc = Localization(estimates=estimates, reason=reason, waypoints_used=np.full((n, 3), -1, np.int64),
                       trilaterations=localized.astype(np.int64), measurements=0, extra=extra)
    return MissionResult.of(loc, p)


def simulate_rf(plan: Plan, nodes: ArrayLike, scenario: Scenario, seed: int, min_chord: float | None = None,
                min_angle: float | None = None, chunk_beacons: int = 4096, on_give_up: str = "report"
                ) -> MissionResult:
    """Simulate an RF mission (module docstring), vectorized over nodes.

    Parameters
    ----------
    plan : the path and its beacons in flight order (an ``rf`` plan, or any plan: its waypoints are
        the beacons).
    nodes : (n, 2) true node positions.
    scenario : r and h (the hearing circle), gamma_d and gamma_h (the actual drone position).
    seed : key of the drone position noise (used only when gamma_d or gamma_h > 0).
    min_chord : shortest kept chord (m); default the plan's, else r (Sec. 7.5).
    min_angle : smallest angle between the two chords (rad); default the plan's, else 15 degrees.
    chunk_beacons : beacons per vectorized block (bounds memory).
    on_give_up : ``"report"`` (a result with ``extra["gave_up"]``) or ``"raise"`` (InfeasibleError
        naming how many nodes were localized) when the path ends before every node is localized.

    Returns
    -------
    MissionResult
        ``measurements`` is 0 (no ranging); ``trilaterations`` counts the bisector intersections
        (1 per localized node); ``extra`` holds per node the chords seen and kept, beacons heard,
        the beacon of localization and the angle of the chord pair, and for the mission the
        flown and total path length (back to the start included), beacons sent, gave_up.
    """
    chord_min, angle_min = rf_settings(plan, scenario, min_chord, min_angle)
    if on_give_up not in ("report", "raise"):
        raise ParameterError(f"on_give_up must be 'report' or 'raise'. Got {on_give_up!r}.")
    p, track = _check(plan, nodes)
    n, m = len(p), track.count
    key = int(seed)
    reach_ = flight_reach(scenario) + 1e-9  # a superset; _hears decides
    st = _Listening(n)
    stop_at = _NONE
    for b0 in range(0, m, chunk_beacons):
        b1 = min(b0 + chunk_beacons, m)
        active = np.flatnonzero(st.loc_at < 0)
        if active.size == 0:
            break
        wi, ni = _heard_in_block(track, p, active, b0, b1, reach_, scenario, key)
        c_node, c_a, c_b = st.close_runs(wi, ni, b0, b1, m)
        st.take_chords(track, c_node, c_a, c_b, chord_min, angle_min)
        # beacons heard while listening (up to the localization beacon)
        lim = np.where(st.loc_at[ni] >= 0, st.loc_at[ni], np.iinfo(np.int64).max)
        np.add.at(st.heard, ni[wi <= lim], 1)
        if (st.loc_at >= 0).all():
            stop_at = int(st.loc_at.max())
            break
    if n and (st.loc_at >= 0).all():
        stop_at = int(st.loc_at.max())
    chords = {"count": st.n_chords, "kept": st.n_kept}
    return _finish(plan, p, track, scenario, chords, st.loc_at, st.est, st.angle, st.heard, st.pair_chords, stop_at,
                   on_give_up, reference=False)


def _heard_in_block(track, p, active, b0: int, b1: int, reach_: float, scenario: Scenario, key: int):
    """The (beacon, node) pairs of beacons b0..b1-1 heard by the ``active`` nodes.

    Node-major, in flight order within a node.
    """
    wb = track.at(np.arange(b0, b1))
    wi_l, ni_l = [], []
    for wj, nj in pairs_in_range(wb, p[active], reach_, chunk_waypoints=512, tree=cKDTree(p[active])):
        ni = active[nj]
        wi = wj + b0
        ok = _hears(wb[wj], p[ni], wi, ni, scenario, key)
        wi_l.append(wi[ok])
        ni_l.append(ni[ok])
    wi = np.concatenate(wi_l) if wi_l else np.zeros(0, np.int64)
    ni = np.concatenate(ni_l) if ni_l else np.zeros(0, np.int64)
    order = np.lexsort((wi, ni))
    return wi[order], ni[order]


class _Listening:
    """The vectorized state of every node between blocks of beacons (:func:`simulate_rf`)."""

    def __init__(self, n: int):
        self.open_start = np.full(n, _NONE, np.int64)  # run still open at the end of the previous block
        self.loc_at = np.full(n, _NONE, np.int64)       # beacon of localization
        self.est = np.full((n, 2), np.nan)
        self.angle = np.full(n, np.nan)
        self.pair_chords = np.full((n, 4), _NONE, np.int64)  # (start, end) beacons of the two chords used
        self.heard = np.zeros(n, np.int64)
        self.n_chords = np.zeros(n, np.int64)
        self.n_kept = np.zeros(n, np.int64)
        # kept chords of nodes not yet localized: node, close event, start beacon, end beacon
        self.kept = {k: np.zeros(0, np.int64) for k in ("node", "event", "a", "b")}

    def close_runs(self, wi, ni, b0: int, b1: int, m: int):
        """The runs of heard beacons (wi, ni: node-major) that closed in block b0..b1-1.

        They are joined to the runs left open by the previous block; the runs still open at b1 - 1
        stay open (unless the flight ends there). Returns the closed runs' (node, start beacon, end
        beacon).
        """
        open_start = self.open_start
        # maximal runs of consecutive beacons per node
        new_run = np.ones(len(wi), bool)
        new_run[1:] = (ni[1:] != ni[:-1]) | (wi[1:] != wi[:-1] + 1)
        starts = np.flatnonzero(new_run)
        ends = np.concatenate([starts[1:], [len(wi)]])[: len(starts)] - 1
        r_node, r_a, r_b = ni[starts], wi[starts], wi[ends]
        # runs continuing an open run of the previous block
        cont = (r_a == b0) & (open_start[r_node] != _NONE)
        r_a = np.where(cont, open_start[r_node], r_a)
        # open runs of the previous block not continued here closed at b0 - 1 (event: beacon b0)
        was_open = np.flatnonzero(open_start != _NONE)
        closed_prev = np.setdiff1d(was_open, r_node[cont], assume_unique=True)
        c_node = np.concatenate([closed_prev, r_node])
        c_a = np.concatenate([open_start[closed_prev], r_a])
        c_b = np.concatenate([np.full(len(closed_prev), b0 - 1), r_b])
        open_start[:] = _NONE
        still_open = np.concatenate([np.zeros(len(closed_prev), bool), r_b == b1 - 1])
        if b1 < m:
            open_start[c_node[still_open]] = c_a[still_open]
        closed = ~still_open
        return c_node[closed], c_a[closed], c_b[closed]

    def take_chords(self, track, c_node, c_a, c_b, chord_min: float, angle_min: float) -> None:
        """Count the closed runs that are chords, keep the long ones, and localize the nodes they complete.

        A node is localized when a new kept chord meets an earlier one at >= ``angle_min``
        (:func:`_first_pairs`).
        """
        c_event = c_b + 1
        # a node stops listening once localized: events after its localization do not count
        # (cannot happen here: localized nodes were not active), so every closed run is a candidate
        is_chord = c_a > 0  # a run from the first beacon started inside the circle
        np.add.at(self.n_chords, c_node[is_chord], 1)
        length = np.hypot(*(track.at(c_b) - track.at(c_a)).T)
        kept = is_chord & (length >= chord_min) & (length > 0)
        k_node, k_event, k_a, k_b = c_node[kept], c_event[kept], c_a[kept], c_b[kept]
        np.add.at(self.n_kept, k_node, 1)
        # pair each new kept chord with earlier kept chords of the same node (stored or new)
        old = self.kept
        a_node = np.concatenate([old["node"], k_node])
        a_event = np.concatenate([old["event"], k_event])
        a_a = np.concatenate([old["a"], k_a])
        a_b = np.concatenate([old["b"], k_b])
        a_new = np.concatenate([np.zeros(len(old["node"]), bool), np.ones(len(k_node), bool)])
        o = np.lexsort((a_a, a_event, a_node))
        a_node, a_event, a_a, a_b, a_new = a_node[o], a_event[o], a_a[o], a_b[o], a_new[o]
        pa, pb = track.at(a_a), track.at(a_b)
        done_nodes, done_i, done_j, done_ang = _first_pairs(pa, pb, a_node, a_new, angle_min)
        loc_at = self.loc_at
        if done_nodes.size:
            loc_at[done_nodes] = a_event[done_i]
            self.angle[done_nodes] = done_ang
            self.est[done_nodes] = bisector_intersection(pa[done_j], pb[done_j], pa[done_i], pb[done_i])
            self.pair_chords[done_nodes] = np.column_stack([a_a[done_j], a_b[done_j], a_a[done_i], a_b[done_i]])
            # chords and runs after the localization are not the node's business any more
            after = (a_event > loc_at[a_node]) & (loc_at[a_node] >= 0)
            np.subtract.at(self.n_kept, a_node[after & a_new], 1)
            lc = loc_at[c_node]
            late_chord = is_chord & (lc >= 0) & (c_event > lc)
            np.subtract.at(self.n_chords, c_node[late_chord], 1)
            self.open_start[done_nodes] = _NONE
        keep = loc_at[a_node] < 0
        self.kept = {"node": a_node[keep], "event": a_event[keep], "a": a_a[keep], "b": a_b[keep]}


def _first_pairs(pa, pb, node, new, angle_min):
    """Per node, its first new chord i with an earlier chord j at angle >= angle_min, and the best such j.

    i is the first in event order; among its chords j, the one with the largest angle (ties: the
    earliest). Chords (end points ``pa``, ``pb``) sorted by (node, event, start); ``new`` marks the chords
    closed in this block. Returns (nodes, i, j, angle) index arrays.
    """
    t = len(node)
    if t == 0:
        e = np.zeros(0, np.int64)
        return e, e, e, np.zeros(0)
    first_of_group = np.ones(t, bool)
    first_of_group[1:] = node[1:] != node[:-1]
    gstart = np.maximum.accumulate(np.where(first_of_group, np.arange(t), 0))
    cnt = np.where(new, np.arange(t) - gstart, 0)  # only new chords look back
    total = int(cnt.sum())
    if total == 0:
        e = np.zeros(0, np.int64)
        return e, e, e, np.zeros(0)
    ii = np.repeat(np.arange(t), cnt)
    off = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    jj = gstart[ii] + off
    u = pb - pa
    u = u / np.hypot(u[:, 0], u[:, 1])[:, None]
    ang = line_angle(u[ii], u[jj])
    ok = ang >= angle_min
    ii, jj, ang = ii[ok], jj[ok], ang[ok]
    if ii.size == 0:
        e = np.zeros(0, np.int64)
        return e, e, e, np.zeros(0)
    # first i per node (i order = event order within the node), then best j for that i
    o = np.lexsort((jj, -ang, ii))
    ii, jj, ang = ii[o], jj[o], ang[o]
    first_i = np.ones(len(ii), bool)
    first_i[1:] = ii[1:] != ii[:-1]
    ii, jj, ang = ii[first_i], jj[first_i], ang[first_i]
    nd = node[ii]
    first_n = np.ones(len(ii), bool)
    first_n[1:] = nd[1:] != nd[:-1]
    return nd[first_n], ii[first_n], jj[first_n], ang[first_n]


def simulate_rf_reference(plan: Plan, nodes: ArrayLike, scenario: Scenario, seed: int, min_chord: float | None = None,
                          min_angle: float | None = None, on_give_up: str = "report") -> MissionResult:
    """Literal RF: every node runs a state machine (listening / in a chord), beacon after beacon.

    For each beacon k in flight order and each node j still listening: j hears k if the drone's
    actual slant distance is <= r (:func:`measure_keyed`'s ``in_range``). Hearing opens or extends
    a run; not hearing closes an open run k_a..k-1, which is a chord unless k_a is the first
    beacon; a chord at least ``min_chord`` long is paired with the earlier kept chord of largest
    angle >= ``min_angle`` (ties: the earliest), and j localizes at the bisectors' intersection.
    The drone stops after the beacon at which the last node localized.
    """
    chord_min, angle_min = rf_settings(plan, scenario, min_chord, min_angle)
    p, track = _check(plan, nodes)
    n, m = len(p), track.count
    W = track.at(np.arange(m))  # small cases only
    key = int(seed)
    reach_ = flight_reach(scenario) + 1e-9
    run_start: list[int | None] = [None] * n
    kept: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    loc_at = np.full(n, _NONE, np.int64)
    est = np.full((n, 2), np.nan)
    angle = np.full(n, np.nan)
    pair_chords = np.full((n, 4), _NONE, np.int64)
    heard = np.zeros(n, np.int64)
    n_chords = np.zeros(n, np.int64)
    n_kept = np.zeros(n, np.int64)
    stop_at = _NONE
    for k in range(m):
        near = np.hypot(p[:, 0] - W[k, 0], p[:, 1] - W[k, 1]) <= reach_
        for j in range(n):
            if loc_at[j] >= 0:
                continue
            hears = bool(near[j]) and bool(measure_keyed(W[k], p[j], k, j, scenario.drone, scenario.radio,
                                                         key).in_range)
            if hears:
                heard[j] += 1
                if run_start[j] is None:
                    run_start[j] = k
                continue
            start = run_start[j]
            if start is None:
                continue
            a, b = start, k - 1  # the run ended at the previous beacon
            run_start[j] = None
            if a == 0:
                continue  # the drone took off inside the circle: not a chord
            n_chords[j] += 1
            length = float(np.hypot(*(W[b] - W[a])))
            if not (length >= chord_min and length > 0):
                continue
            n_kept[j] += 1
            u_new = (W[b] - W[a]) / length
            best = None
            for (a2, b2) in kept[j]:
                u_old = (W[b2] - W[a2]) / np.hypot(*(W[b2] - W[a2]))
                ang = float(line_angle(u_new, u_old))
                if ang >= angle_min and (best is None or ang > best[0]):
                    best = (ang, a2, b2)
            kept[j].append((a, b))
            if best is not None:
                ang, a2, b2 = best
                loc_at[j] = k
                angle[j] = ang
                est[j] = bisector_intersection(W[a2], W[b2], W[a], W[b])
                pair_chords[j] = (a2, b2, a, b)
        if n and (loc_at >= 0).all():
            stop_at = k
            break
    chords = {"count": n_chords, "kept": n_kept}
    return _finish(plan, p, track, scenario, chords, loc_at, est, angle, heard, pair_chords, stop_at, on_give_up,
                   reference=True)


def run_rf(scenario: Scenario, nodes: ArrayLike, seed: int, beacon_interval: float = 1.0, max_legs: int = 10000,
           min_chord: float | None = None, min_angle: float = math.radians(15.0), path_seed: int | None = None,
           on_give_up: str = "report") -> tuple[Plan, MissionResult]:
    """Plan an RF envelope (:func:`~skyloc.planning.baselines.plan_rf`) and fly it (:func:`simulate_rf`).

    Parameters
    ----------
    scenario : Scenario
        r and h (the hearing circle), gamma_d and gamma_h.
    nodes : (n, 2) array
        True node positions.
    seed : int
        Key of the mission's noise, and of the random path unless ``path_seed`` is given.
    beacon_interval, max_legs, min_chord, min_angle
        As in :func:`~skyloc.planning.baselines.plan_rf`: a beacon every ``beacon_interval`` m, a
        path of ``max_legs`` random legs, the shortest kept chord (m, default r) and the smallest
        angle between the two chords (rad).
    path_seed : int, optional
        Seed of the random-waypoint path (default ``seed``).
    on_give_up : {"report", "raise"}
        What to do when the path ends before every node is localized (:func:`simulate_rf`).

    Returns
    -------
    (Plan, MissionResult)
        The envelope planned and the mission flown on it.
    """
    from ..planning.baselines import plan_rf

    plan = plan_rf(scenario, beacon_interval, max_legs, min_chord, min_angle,
                   seed=int(seed if path_seed is None else path_seed) % (2 ** 63))
    return plan, simulate_rf(plan, nodes, scenario, seed, on_give_up=on_give_up)


def flown_plan(plan: Plan, result: MissionResult) -> Plan:
    """The path an RF mission actually flew, as a plan.

    The plan's polyline up to the stop, then straight back to the start (the whole plan when the
    mission gave up). Its length is ``extra["path_length_m"]``.
    """
    from ..planning.baselines import points_at_arclength
    from ..planning.plan import polyline_length

    if result.extra.get("gave_up", True):
        return plan
    s = float(result.extra["flown_length_m"])
    poly = np.asarray(plan.polyline, float)
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poly, axis=0).T))])
    head = poly[cum < s]
    stop = points_at_arclength(poly, [s])
    path = np.concatenate([head, stop, poly[:1]])
    wps = np.concatenate([head, stop]) if plan.params.get("waypoints_are") == "vertices" else \
        np.asarray(plan.waypoints, float)[: int(result.extra["beacons_sent"])]
    m = len(wps)
    params = {**dict(plan.params), "flown_length": s, "survey_length": polyline_length(path[:-1])}
    return Plan(plan.algorithm, wps, np.full(m, -1), np.full(m, -1), path, plan.altitude, plan.guarantee, params)


def rf_campaign_summary(plan: Plan, results: list) -> dict:
    """RF's keys of ``simulate rf --json`` and of ``compare``, over the missions ``results``.

    The missions that gave up at the step limit (``gave_up``) and how many nodes each of them
    localized (``localized_when_gave_up``), the mean beacons sent and flown length, chords seen and
    kept per node.
    """
    ex = [r.extra for r in results]
    if not ex:
        return {"gave_up": 0, "localized_when_gave_up": []}
    return {
        "gave_up": int(sum(bool(e["gave_up"]) for e in ex)),
        "localized_when_gave_up": [int(e["localized_count"]) for e in ex if e["gave_up"]],
        "beacons_sent": float(np.mean([e["beacons_sent"] for e in ex])),
        "flown_length_m": float(np.mean([e["flown_length_m"] for e in ex])),
        "chords_kept_per_node": float(np.mean(np.concatenate([e["chords_kept"] for e in ex]))),
        "chords_per_node": float(np.mean(np.concatenate([e["chords"] for e in ex]))),
    }


def rf_give_up(plan: Plan, results: list) -> str | None:
    """The one-line reason a campaign of RF missions failed; None if every mission localized every node.

    The path of ``max_legs`` random legs ended first; the line says how many nodes were localized.
    """
    gave = [r for r in results if r.extra.get("gave_up")]
    if not gave:
        return None
    n = len(gave[0].estimates)
    counts = ", ".join(str(int(r.extra["localized_count"])) for r in gave[:5]) + (", ..." if len(gave) > 5 else "")
    legs = plan.params.get("legs")
    return (f"RF gave up in {len(gave)} of {len(results)} missions: the path of {legs} random legs (--max-legs) "
            f"ended before every node was localized (localized {counts} of {n} nodes); raise --max-legs or "
            "lower --min-chord.")
