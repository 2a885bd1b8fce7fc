"""Missions split over batteries and drones: sorties that start and end at home (docs/decisions/gps.md, sec. 5).

When one charge does not fly a plan, :func:`split_plan` cuts it into sorties, each a
:class:`~skyloc.planning.plan.Plan` from home back to home, flown one after the other by one
drone or at once by ``drones`` drones:

* **scan plans** (OMNI, DIR) are cut *between scans*, consecutive sorties sharing ``overlap``
  scans, so that every node's ranging waypoints lie in one sortie. OMNI's ranging waypoints of a
  node are on two consecutive scans (Theorem 3, Eqs. 4.5/4.6): one shared scan suffices. A DIR node
  needs its three orientation types from the waypoints of one sortie (Algorithm 3 trilaterates once,
  from one register): the border cases of Fig. 7.7 take up/dw from scans on both sides, so DIR
  needs two shared scans; the overlap starts at the theoretical value and grows until the
  independent check (:func:`check_sorties`) passes on the area's sample points. The cuts are chosen
  by dynamic programming over the scans: the least total flight time for one drone, the least
  makespan for several.
* **waypoint plans** (the bees of ch. 5 and anything without scans) are a capacitated vehicle-routing
  problem with a distance (or flight-time) limit per vehicle, solved with OR-Tools routing (already a
  dependency, the library :mod:`skyloc.planning.tsp` uses): each waypoint is flown by exactly one
  sortie, and a node's measurements are pooled over the sorties (nodes are static; Sec. 5.4.1).
  Above :data:`ROUTING_MAX_WAYPOINTS` waypoints the plan's own flight order (its TSP tour) is cut
  into consecutive sorties instead, optimally by dynamic programming (route first, cluster second).

The battery: a sortie fits one charge only if it fits **both** limits, always (docs/decisions/field.md,
sec. 6): its route (home to home) at most ``battery_m`` metres (the distance one charge flies, the
thesis's 13 km per charge, Sec. 5.8; without ``battery_m`` the drone's ``range_m``) **and** its flight
time at most the usable endurance (``endurance_s`` less ``battery_reserve``; hovering draws about the
power of cruising on a multicopter, the flight model's premise, so a DIR sortie that hovers spends its
charge on time, not on metres). ``battery_ok`` of every sortie is the flight model's verdict
(:func:`~skyloc.field.flight_time.flight_estimate`) for the drone with ``range_m = battery_m``: the
same two limits, so the split, its check and the printed verdict cannot disagree.

A split is only as good as its check: :func:`check_sorties` (independent of the cutting code) and,
by simulation, :func:`simulate_sorties`, which flies every sortie over the same deployment (each with
its own measurement noise: they are different flights) and merges the localizations (the first
sortie that localized a node gives its estimate; every estimate of every sortie is kept for the check).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any, TypedDict

import numpy as np

from .._compat import moved, plan_params
from ..exceptions import CheckFailedError, InfeasibleError, ParameterError
from ..scenario import Drone
from .contract import CheckResult
from .plan import Plan, thaw

__all__ = ["Sortie", "Sorties", "split_plan", "check_sorties", "scan_rule", "cut_between_scans"]

#: ``params["scan_rule"]`` of plans cut between scans (the per-point check: OMNI's lattice triples,
#: DIR's bands); any other rule (``"waypoints"``) is routed as waypoints.
SCAN_RULES = ("lattice", "bands")
#: The most shared scans a cut may grow to (it starts from ``params["scan_overlap"]``, module docstring).
MAX_OVERLAP = 6


def scan_rule(plan: Plan) -> tuple[str, int]:
    """``(params["scan_rule"], params["scan_overlap"])`` of ``plan``.

    A plan file without them gets them by name (:func:`skyloc._compat.plan_params`).
    """
    p = plan_params(plan)
    return str(p["scan_rule"]), int(p["scan_overlap"])


def cut_between_scans(plan: Plan) -> bool:
    """Whether ``plan`` is split between whole scans (a scan rule, and every waypoint on a scan)."""
    return scan_rule(plan)[0] in SCAN_RULES and bool((np.asarray(plan.scan) >= 0).all())


class _SplitMeta(TypedDict):
    """The fields every split passes to :class:`Sorties` unchanged (the request's limits)."""

    drones: int
    battery_m: float | None
    time_limit_s: float
    length_limit_m: float | None
    home: tuple[float, float]


@dataclass(frozen=True)
class Sortie:
    """One flight from home back to home.

    Attributes
    ----------
    plan : the sortie as a plan (its waypoints in flight order, its polyline home -> ... -> home).
    drone : which drone flies it (0 .. drones - 1).
    order : its place in that drone's sequence of flights (0 first).
    waypoints : indices of its waypoints in the parent plan.
    scans : (first, last) scan of the parent plan, None for waypoint plans.
    estimate : :class:`~skyloc.field.flight_time.FlightEstimate` of the sortie (the drone's model).
    """

    plan: Plan
    drone: int
    order: int
    waypoints: np.ndarray
    scans: tuple[int, int] | None
    estimate: Any

    @property
    def length_m(self) -> float:
        """Length (m) of the sortie's route, home to home."""
        return float(self.plan.length)

    @property
    def flight_time_s(self) -> float:
        """Flight time (s) of the sortie (its flight estimate)."""
        return float(self.estimate.flight_time_s)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the sortie (one entry of ``sorties`` in ``--json``)."""
        return {"drone": self.drone, "order": self.order, "length_m": self.length_m,
                "flight_time_s": self.flight_time_s, "n_waypoints": self.plan.n_waypoints,
                "scans": None if self.scans is None else list(self.scans),
                "first_waypoint": int(self.waypoints[0]) if len(self.waypoints) else None,
                "battery_ok": bool(self.estimate.battery_ok), "limiting": self.estimate.limiting,
                "time_margin_s": float(self.estimate.margin_s),
                "length_margin_m": None if self.estimate.range_margin_m is None
                else float(self.estimate.range_margin_m)}


@dataclass(frozen=True)
class Sorties:
    """A plan split into sorties (a sequence of :class:`Sortie`), with the summary people ask for.

    Attributes
    ----------
    parent : the plan that was split.
    sorties : the sorties, in the order they are listed (drone by drone, then in flight order).
    drones : drones flying at once.
    battery_m : the distance per charge (None: the drone's flight model).
    time_limit_s : the flight-time limit per sortie (the usable endurance, reserve included).
    length_limit_m : the length limit per sortie (``battery_m``, else the drone's range; None: unlimited).
    method : how the plan was cut.
    overlap : scans shared by consecutive sorties (scan plans; 0 otherwise).
    check : the independent check of the split (:func:`check_sorties`), None if not run.
    """

    parent: Plan
    sorties: tuple[Sortie, ...]
    drones: int
    battery_m: float | None
    time_limit_s: float | None
    method: str
    overlap: int = 0
    check: CheckResult | None = None
    home: tuple[float, float] | None = None
    details: dict = field(default_factory=dict)
    length_limit_m: float | None = None

    def __len__(self) -> int:
        return len(self.sorties)

    def __iter__(self) -> Iterator[Sortie]:
        return iter(self.sorties)

    def __getitem__(self, i: int) -> Sortie:
        return self.sorties[i]

    @property
    def plans(self) -> list[Plan]:
        """The sorties' plans (what :func:`skyloc.field.export.export_plans` writes, one file each)."""
        return [s.plan for s in self.sorties]

    @property
    def total_length_m(self) -> float:
        """Length (m) of all the sorties' routes."""
        return float(sum(s.length_m for s in self.sorties))

    @property
    def total_time_s(self) -> float:
        """Flight time summed over sorties (one drone flying them all, battery swaps not counted)."""
        return float(sum(s.flight_time_s for s in self.sorties))

    @property
    def drone_times_s(self) -> list[float]:
        """Flight time of each drone (its sorties one after the other)."""
        out = [0.0] * self.drones
        for s in self.sorties:
            out[s.drone] += s.flight_time_s
        return out

    @property
    def battery_ok(self) -> bool:
        """Every sortie fits both limits of one charge (its flight model's verdict)."""
        return all(bool(s.estimate.battery_ok) for s in self.sorties)

    @property
    def makespan_s(self) -> float:
        """Time until the last drone lands, drones flying at once (battery swaps not counted)."""
        return float(max(self.drone_times_s))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the split (the summary, then each sortie)."""
        return {"n_sorties": len(self), "drones": self.drones, "method": self.method, "overlap_scans": self.overlap,
                "home": None if self.home is None else list(self.home),
                "battery_m": self.battery_m, "time_limit_s": self.time_limit_s,
                "length_limit_m": self.length_limit_m, "battery_ok": self.battery_ok,
                "total_length_m": self.total_length_m, "total_flight_time_s": self.total_time_s,
                "makespan_s": self.makespan_s, "drone_times_s": self.drone_times_s,
                "parent_length_m": float(self.parent.length),
                "sorties": [s.to_dict() for s in self.sorties],
                "check": None if self.check is None else self.check.to_dict(), **self.details}


# ---------------------------------------------------------------------------------------------
# limits
# ---------------------------------------------------------------------------------------------

def _limits(drone: Drone, battery_m: float | None) -> tuple[float, float]:
    """(length limit m, time limit s) of one sortie.

    The distance (``battery_m``, else the drone's range) and the usable endurance, reserve included:
    both apply, ``battery_m`` never replaces the endurance.
    """
    if battery_m is not None:
        b = float(battery_m)
        if not (math.isfinite(b) and b > 0):
            raise ParameterError(f"--battery-m must be > 0 m. Got {battery_m!r}.")
    model = _drone_for(drone, battery_m)
    length = math.inf if model.range_m is None else float(model.range_m)
    return length, float(model.endurance_s) * (1.0 - float(model.battery_reserve))


def _fits(est, length_limit: float, time_limit: float) -> bool:
    return est.path_length_m <= length_limit * (1 + 1e-9) and est.flight_time_s <= time_limit * (1 + 1e-9)


def _fixed_s(drone: Drone, h: float) -> float:
    """Take-off, climb, descent and landing of one sortie (the flight model's fixed terms)."""
    return float(drone.takeoff_s + h / drone.climb_rate + h / drone.descent_rate + drone.landing_s)


# ---------------------------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------------------------

def split_plan(plan: Plan, drone: Drone = Drone(), battery_m: float | None = None, drones: int = 1,
               hover_per_waypoint: float | None = None, max_waypoints: int | None = None, check: bool = True,
               samples: int = 2000, seed: int = 0, time_limit: float = 5.0,
               home: tuple[float, float] | np.ndarray | None = None,
               pooled_check: Callable[[Plan], CheckResult] | None = None) -> Sorties:
    """Split ``plan`` into sorties that each fit one battery (module docstring).

    Parameters
    ----------
    plan : the plan to fly.
    drone : flight model (speeds, hover, endurance, reserve, range).
    battery_m : distance per charge (m), replacing the drone's ``range_m``; the usable endurance applies as well.
    drones : drones flying at once (>= 1); with more than one the cuts minimize the makespan.
    hover_per_waypoint : hover (s) at each ranging waypoint (default by algorithm, as the flight model).
    max_waypoints : at most this many waypoints per sortie (a flight controller's mission size), or None.
    check : run :func:`check_sorties` (scan plans: every sample point's ranging waypoints in one sortie).
    samples, seed : sample points of that check.
    time_limit : seconds of OR-Tools search for waypoint plans.
    home : (x, y) where every sortie takes off and lands (m); None: the plan's start (its first vertex).
        On a large field a home near its middle shortens the ferries of the far sorties.
    pooled_check : the planner's own checker ``(plan) -> CheckResult`` run on the pooled waypoints of a
        waypoint plan (:func:`check_sorties`); :func:`skyloc.workflows.sorties.split_sorties` passes the
        registered planner's.

    Returns
    -------
    Sorties
        One sortie (the plan itself) when it fits and ``drones == 1``.

    Raises
    ------
    InfeasibleError
        a single scan (or a single waypoint's round trip) exceeds the battery: no split can fly it.
    CheckFailedError
        the split fails its independent check even with the largest overlap.
    """
    from ..field.flight_time import flight_estimate
    from ..field.route import plan_hover_s

    drones = int(drones)
    if drones < 1:
        raise ParameterError(f"--drones must be an integer >= 1. Got {drones}.")
    if max_waypoints is not None and int(max_waypoints) < 1:
        raise ParameterError(f"max_waypoints must be >= 1. Got {max_waypoints}.")
    length_limit, time_limit_s = _limits(drone, battery_m)
    hover = plan_hover_s(plan, drone) if hover_per_waypoint is None else float(hover_per_waypoint)
    start = np.asarray(plan.polyline[0], float)
    h_xy = start if home is None else np.asarray(home, float).reshape(2)
    if not np.isfinite(h_xy).all():
        raise ParameterError(f"--home must be finite. Got {home!r}.")
    meta = _SplitMeta(drones=drones, battery_m=None if battery_m is None else float(battery_m),
                      time_limit_s=time_limit_s, length_limit_m=length_limit if math.isfinite(length_limit) else None,
                      home=(float(h_xy[0]), float(h_xy[1])))
    fits_items = max_waypoints is None or plan.n_waypoints <= int(max_waypoints)
    if drones == 1 and fits_items:
        one = plan if np.hypot(*(h_xy - start)) <= 1e-9 else _sortie_plan(
            plan, np.arange(plan.n_waypoints), np.vstack([h_xy[None], plan.polyline, h_xy[None]]), 0, 1,
            _scan_range(plan))
        whole = flight_estimate(one, _drone_for(drone, battery_m), hover)
        if _fits(whole, length_limit, time_limit_s):
            only = Sortie(one, 0, 0, np.arange(plan.n_waypoints), _scan_range(plan), whole)
            return Sorties(plan, (only,), method="one sortie", **meta)
    if cut_between_scans(plan):
        return _split_scans(plan, drone, battery_m, drones, hover, length_limit, time_limit_s, max_waypoints,
                            check, samples, seed, meta, h_xy)
    out = _split_waypoints(plan, drone, battery_m, drones, hover, length_limit, time_limit_s, max_waypoints,
                           False, time_limit, meta, h_xy)
    return replace(out, check=check_sorties(out, pooled_check=pooled_check)) if check else out


def _drone_for(drone: Drone, battery_m: float | None) -> Drone:
    """The drone whose flight estimate judges a sortie.

    With ``battery_m``, its range is ``battery_m``; its endurance and reserve stay (module docstring).
    """
    if battery_m is None:
        return drone
    return replace(drone, range_m=float(battery_m))


def _scan_range(plan: Plan) -> tuple[int, int] | None:
    s = np.asarray(plan.scan)
    return (int(s.min()), int(s.max())) if s.size and (s >= 0).all() else None


# ---------------------------------------------------------------------------------------------
# scan plans
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Scans:
    """Per scan of a plan: its waypoint indices, ends, flight time and length (flight order)."""

    home: np.ndarray
    ids: np.ndarray           # the parent's scan number of each row (a field plan may skip some)
    index: list[np.ndarray]   # parent waypoint indices of each scan, in flight order
    first: np.ndarray         # (n, 2) first waypoint of each scan
    last: np.ndarray          # (n, 2) last waypoint
    scan_t: np.ndarray        # flying scan k (its legs, stop-and-go where the drone hovers), s
    scan_len: np.ndarray
    hover_t: np.ndarray       # hovering at its waypoints, s
    link_t: np.ndarray        # (n-1,) last of scan k -> first of scan k+1
    link_len: np.ndarray
    in_t: np.ndarray          # home -> first of scan k
    in_len: np.ndarray
    out_t: np.ndarray         # last of scan k -> home
    out_len: np.ndarray
    fixed_s: float

    @property
    def n(self) -> int:
        return len(self.index)


def _scan_table(plan: Plan, drone: Drone, hover: float, home: np.ndarray) -> _Scans:
    """Per-scan times with the flight model's kinematics (:func:`~skyloc.field.flight_time.path_time`)."""
    from ..field.flight_time import path_time

    scan = np.asarray(plan.scan)
    if np.any(np.diff(scan) < 0):
        raise ParameterError(f"The {plan.algorithm} plan's scans are not in flight order; cannot cut it between scans.")
    ks = np.unique(scan)
    index = [np.flatnonzero(scan == k) for k in ks]
    W = np.asarray(plan.waypoints, float)
    v, a = float(drone.cruise_speed), float(drone.accel)

    def leg(p, q):
        return path_time(np.array([p, q]), np.zeros(2), v, a)[0], float(np.hypot(*(q - p)))

    first = np.array([W[i[0]] for i in index])
    last = np.array([W[i[-1]] for i in index])
    scan_t, scan_len, hover_t = [], [], []
    for i in index:
        pts = W[i]
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else 0.0
        if len(pts) < 2:
            t = 0.0
        elif hover > 0:  # the drone stops at every waypoint of the scan
            t = path_time(pts, np.full(len(pts), hover), v, a)[0]
        else:  # flown through: one leg from end to end (the scans are straight)
            t = path_time(pts[[0, -1]], np.zeros(2), v, a)[0]
        scan_t.append(t)
        scan_len.append(length)
        hover_t.append(hover * len(pts))
    links = [leg(last[k], first[k + 1]) for k in range(len(index) - 1)]
    ins = [leg(home, first[k]) for k in range(len(index))]
    outs = [leg(last[k], home) for k in range(len(index))]

    def col(rows, j):
        return np.array([r[j] for r in rows], float)

    return _Scans(home, ks, index, first, last, np.array(scan_t), np.array(scan_len), np.array(hover_t),
                  col(links, 0), col(links, 1), col(ins, 0), col(ins, 1), col(outs, 0), col(outs, 1),
                  _fixed_s(drone, plan.altitude))


class _Cost:
    """Time and length of the sortie flying scans s..e (prefix sums, O(1) per query).

    An upper bound of the flight model's time (a junction counted as a stop where the route might
    fly straight on): the sorties chosen with it are then re-estimated exactly.
    """

    def __init__(self, t: _Scans):
        self.t = t
        self.ct = np.concatenate([[0.0], np.cumsum(t.scan_t + t.hover_t)])
        self.cl = np.concatenate([[0.0], np.cumsum(t.scan_len)])
        self.lt = np.concatenate([[0.0], np.cumsum(t.link_t)])
        self.ll = np.concatenate([[0.0], np.cumsum(t.link_len)])
        self.nw = np.concatenate([[0], np.cumsum([len(i) for i in t.index])])

    def time(self, s: int, e: int) -> float:
        t = self.t
        return float(t.fixed_s + t.in_t[s] + self.ct[e + 1] - self.ct[s] + self.lt[e] - self.lt[s] + t.out_t[e])

    def length(self, s: int, e: int) -> float:
        t = self.t
        return float(t.in_len[s] + self.cl[e + 1] - self.cl[s] + self.ll[e] - self.ll[s] + t.out_len[e])

    def waypoints(self, s: int, e: int) -> int:
        return int(self.nw[e + 1] - self.nw[s])


def _cuts_min_total(cost: _Cost, n: int, o: int, ok) -> list[tuple[int, int]] | None:
    """Sorties (s, e) covering scans 0..n-1, consecutive ones sharing ``o`` scans, least total time.

    Dynamic programming over the last scan of each sortie; a sortie other than the last covers at
    least o + 1 scans so that the next one starts further right.
    """
    best = np.full(n, math.inf)
    prev = np.full(n, -2, np.int64)
    for e in range(n):
        if ok(0, e) and (e == n - 1 or e >= o):
            best[e], prev[e] = cost.time(0, e), -1
        for ep in range(e):
            s = ep - o + 1
            if s < 1 or not math.isfinite(best[ep]) or e - s + 1 < (1 if e == n - 1 else o + 1):
                continue
            if not ok(s, e):
                continue
            c = best[ep] + cost.time(s, e)
            if c < best[e] - 1e-9:
                best[e], prev[e] = c, ep
    if not math.isfinite(best[n - 1]):
        return None
    return _walk(prev, n - 1, o)


def _walk(prev, e: int, o: int) -> list[tuple[int, int]]:
    out = []
    while e >= 0:
        ep = int(prev[e])
        out.append((0 if ep == -1 else ep - o + 1, e))
        e = ep
    return out[::-1]


def _cuts_min_max(cost: _Cost, n: int, o: int, ok, m: int) -> tuple[float, list[tuple[int, int]]] | None:
    """Exactly ``m`` sorties minimizing the longest one (dynamic programming, O(m n^2))."""
    INF = math.inf
    g = np.full((m + 1, n), INF)
    prev = np.full((m + 1, n), -2, np.int64)
    for e in range(n):
        if ok(0, e) and (e == n - 1 or e >= o):
            g[1, e], prev[1, e] = cost.time(0, e), -1
    for j in range(2, m + 1):
        for e in range(n):
            for ep in range(e):
                s = ep - o + 1
                if s < 1 or not math.isfinite(g[j - 1, ep]) or e - s + 1 < (1 if e == n - 1 else o + 1):
                    continue
                if not ok(s, e):
                    continue
                c = max(g[j - 1, ep], cost.time(s, e))
                if c < g[j, e] - 1e-9:
                    g[j, e], prev[j, e] = c, ep
    if not math.isfinite(g[m, n - 1]):
        return None
    out, e, j = [], n - 1, m
    while j >= 1:
        ep = int(prev[j, e])
        out.append((0 if ep == -1 else ep - o + 1, e))
        e, j = ep, j - 1
    return float(g[m, n - 1]), out[::-1]


def _assign(times: list[float], drones: int) -> tuple[list[int], list[int]]:
    """Longest-processing-time-first assignment of sorties to drones: (drone of each, order within it)."""
    load = [0.0] * drones
    drone_of = [0] * len(times)
    for i in sorted(range(len(times)), key=lambda i: -times[i]):
        d = min(range(drones), key=lambda k: load[k])
        drone_of[i] = d
        load[d] += times[i]
    order = [0] * len(times)
    seen = [0] * drones
    for i in range(len(times)):  # each drone flies its sorties left to right
        order[i] = seen[drone_of[i]]
        seen[drone_of[i]] += 1
    return drone_of, order


def _split_scans(plan, drone, battery_m, drones, hover, length_limit, time_limit_s, max_waypoints, check,
                 samples, seed, meta: _SplitMeta, home) -> Sorties:
    table = _scan_table(plan, drone, hover, home)
    cost = _Cost(table)
    n = table.n
    cap = math.inf if max_waypoints is None else int(max_waypoints)

    def ok(s, e):
        return (cost.length(s, e) <= length_limit and cost.time(s, e) <= time_limit_s
                and cost.waypoints(s, e) <= cap)

    worst_single = max(range(n), key=lambda k: cost.time(k, k) if math.isfinite(time_limit_s) else cost.length(k, k))
    if not ok(worst_single, worst_single):
        raise InfeasibleError(
            f"Scan {worst_single} alone (home -> scan -> home: {cost.length(worst_single, worst_single):.0f} m, "
            f"{cost.time(worst_single, worst_single):.0f} s) does not fit one battery "
            f"({_limit_text(length_limit, time_limit_s)}): no split between scans can fly this "
            f"{plan.algorithm} plan; use a larger battery or a smaller field.", constraint="battery")
    last_err = None
    for o in range(scan_rule(plan)[1], min(MAX_OVERLAP, n - 1) + 1):
        cuts = _choose_cuts(cost, n, o, ok, drones)
        if cuts is None:  # more shared scans only make the sorties longer
            raise InfeasibleError(
                f"No split of the {plan.algorithm} plan into sorties sharing {o} scan(s) fits one battery "
                f"({_limit_text(length_limit, time_limit_s)}) per sortie (the far sorties' ferries from home "
                f"count): use a larger battery or a home nearer the middle (--home {_middle(plan)}).",
                constraint="battery")
        result = _scan_sorties(plan, table, cuts, drone, battery_m, hover, drones, o, meta)
        if not check:
            return result
        chk = check_sorties(result, samples=samples, seed=seed)
        result = replace(result, check=chk)
        if chk.ok:
            return result
        last_err = CheckFailedError(
            f"The split of the {plan.algorithm} plan fails its check with {o} shared scan(s): {chk.constraint}.")
    raise last_err if last_err is not None else CheckFailedError(
        f"The {plan.algorithm} plan has too few scans to be split with shared scans.")


def _middle(plan: Plan) -> str:
    """The middle of the plan's waypoints, as ``--home`` reads it."""
    w = np.asarray(plan.waypoints, float)
    mid = 0.5 * (w.min(axis=0) + w.max(axis=0))
    return f"{mid[0]:.0f},{mid[1]:.0f}"


def _limit_text(length_limit: float, time_limit_s: float) -> str:
    bits = []
    if math.isfinite(length_limit):
        bits.append(f"{length_limit:.0f} m")
    if math.isfinite(time_limit_s):
        bits.append(f"{time_limit_s:.0f} s of flight")
    return " and ".join(bits) or "unlimited"


def _choose_cuts(cost: _Cost, n: int, o: int, ok, drones: int) -> list[tuple[int, int]] | None:
    """One drone: least total time. Several: least makespan over the sortie counts worth trying."""
    fewest = _cuts_min_total(cost, n, o, ok)
    if fewest is None:
        return None
    if drones == 1:
        return fewest
    best = None
    m_lo = max(len(fewest), min(drones, max(1, (n + o) // (o + 1))))
    for m in range(m_lo, m_lo + drones + 1):
        r = _cuts_min_max(cost, n, o, ok, m)
        if r is None:
            continue
        times = [cost.time(s, e) for s, e in r[1]]
        drone_of, _ = _assign(times, drones)
        span = max(sum(t for t, d in zip(times, drone_of) if d == k) for k in range(drones))
        key = (round(span, 6), sum(times))
        if best is None or key < best[0]:
            best = (key, r[1])
    return best[1] if best is not None else fewest


def _scan_sorties(plan, table: _Scans, cuts, drone, battery_m, hover, drones, overlap,
                  meta: _SplitMeta) -> Sorties:
    from ..field.flight_time import flight_estimate

    model = _drone_for(drone, battery_m)
    built = []
    for i, (s, e) in enumerate(cuts):
        idx = np.concatenate(table.index[s:e + 1])
        poly = [table.home]
        for k in range(s, e + 1):
            poly += [table.first[k], table.last[k]]
        poly.append(table.home)
        ids = (int(table.ids[s]), int(table.ids[e]))
        sp = _sortie_plan(plan, idx, np.array(poly), i, len(cuts), ids)
        built.append((sp, idx, ids, flight_estimate(sp, model, hover)))
    drone_of, order = _assign([b[3].flight_time_s for b in built], drones)
    sorties = tuple(Sortie(sp, drone_of[i], order[i], idx, se, est) for i, (sp, idx, se, est) in enumerate(built))
    return Sorties(plan, sorties, method=f"cut between scans, {overlap} shared", overlap=overlap, **meta)


def _sortie_plan(parent: Plan, idx: np.ndarray, polyline: np.ndarray, i: int, m: int, scans) -> Plan:
    """Sortie ``i`` of ``m``: the parent's waypoints ``idx`` on ``polyline`` (home -> ... -> home)."""
    from ..field.route import dedupe_vertices

    params = thaw(parent.params)
    params.pop("triangles", None)  # indices into the parent's waypoints; the pooled check uses the parent
    params["sortie"] = {"index": i, "of": m, "scans": None if scans is None else list(scans),
                        "parent_algorithm": parent.algorithm, "parent_length_m": float(parent.length),
                        "parent_waypoints": int(parent.n_waypoints),
                        "waypoint_range": [int(idx.min()), int(idx.max()) + 1] if len(idx) else None}
    return Plan(parent.algorithm, parent.waypoints[idx], parent.scan[idx], parent.number[idx],
                dedupe_vertices(np.asarray(polyline, float)), parent.altitude, parent.guarantee, params)


# ---------------------------------------------------------------------------------------------
# waypoint plans: CVRP with OR-Tools, or the optimal cut of the flight order above ROUTING_MAX_WAYPOINTS
# ---------------------------------------------------------------------------------------------

#: Waypoint plans with more waypoints than this are cut along their own flight order (:func:`_tour_cuts`)
#: instead of routed by OR-Tools, whose (n + 1)^2 matrices and search grow quadratically (300 waypoints:
#: 16 s and 1.6 % shorter than the cut; 1000: 28 s and 18 % longer; 10^4: two 0.8 GB matrices). perf.md sec. 10.
ROUTING_MAX_WAYPOINTS = 500

#: Rows of the leg matrix computed at a time (bounds the temporaries to a few tens of MB).
_LEG_BLOCK_ROWS = 512


def _leg_matrix(pts: np.ndarray, v: float, a: float) -> tuple[np.ndarray, np.ndarray]:
    """Distances and leg times between all waypoints, (m, m) each, in row blocks.

    A leg is one stop-and-go flight of the flight model (stop-and-go where the drone hovers, else
    an upper bound too): :func:`~skyloc.field.flight_time._leg_times`, the formula
    :func:`~skyloc.field.flight_time.path_time` applies to a two-point path, vectorised (the former
    ``np.vectorize(path_time)`` gave the same values one Python call per pair:
    :func:`_leg_matrix_reference`, ``tests/test_sorties.py``).
    """
    from ..field.flight_time import _leg_times

    m = len(pts)
    dist = np.empty((m, m))
    legs = np.empty((m, m))
    for lo in range(0, m, _LEG_BLOCK_ROWS):
        hi = min(m, lo + _LEG_BLOCK_ROWS)
        d = np.hypot(pts[lo:hi, None, 0] - pts[None, :, 0], pts[lo:hi, None, 1] - pts[None, :, 1])
        dist[lo:hi] = d
        legs[lo:hi] = _leg_times(d, v, a)
    return dist, legs


def _leg_matrix_reference(pts: np.ndarray, v: float, a: float) -> tuple[np.ndarray, np.ndarray]:
    """Slow reference of :func:`_leg_matrix`: path_time of every two-point leg, one call per pair."""
    from ..field.flight_time import path_time

    dist = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    legs = np.vectorize(lambda L: path_time(np.array([[0.0, 0.0], [L, 0.0]]), np.zeros(2), v, a)[0])(dist)
    return dist, legs


def _split_waypoints(plan, drone, battery_m, drones, hover, length_limit, time_limit_s, max_waypoints, check,
                     time_limit, meta: _SplitMeta, home) -> Sorties:
    """Capacitated vehicle routing with a distance (or time) limit per vehicle.

    OR-Tools routing up to :data:`ROUTING_MAX_WAYPOINTS` waypoints, above it the optimal cut of the
    plan's own flight order (:func:`_tour_cuts`).
    """
    from ..field.flight_time import _leg_times, flight_estimate

    W = np.asarray(plan.waypoints, float)
    n = len(W)
    v, a = float(drone.cruise_speed), float(drone.accel)
    fixed = _fixed_s(drone, plan.altitude)
    d_home = np.hypot(home[0] - W[:, 0], home[1] - W[:, 1])      # = the leg matrix's row 0, bit for bit
    round_trip = d_home * 2
    far = int(np.argmax(round_trip)) if n else 0
    if n and (round_trip[far] > length_limit or fixed + 2 * float(_leg_times(d_home[far], v, a)) + hover
              > time_limit_s):
        raise InfeasibleError(
            f"Waypoint {far} alone (home -> waypoint -> home: {round_trip[far]:.0f} m) does not fit one battery "
            f"({_limit_text(length_limit, time_limit_s)}): use a larger battery.", constraint="battery")
    if n > ROUTING_MAX_WAYPOINTS:
        cap = n if max_waypoints is None else int(max_waypoints)
        cuts = _tour_cuts(W, home, v, a, hover, fixed, length_limit, time_limit_s, cap)
        if len(cuts) < min(drones, n):
            cuts = _cuts_for_drones(W, home, v, a, hover, fixed, length_limit, time_limit_s, cap, drones, cuts)
        routes = [list(range(i + 1, j + 2)) for i, j in cuts]
        method = "cut along the flight order (tour partition), measurements pooled"
    else:
        routes = _route_waypoints(plan, W, home, drone, hover, fixed, length_limit, time_limit_s, max_waypoints,
                                  drones, time_limit)
        method = "vehicle routing (OR-Tools), measurements pooled"
    model = _drone_for(drone, battery_m)
    built = []
    for i, r in enumerate(routes):
        idx = np.asarray(r, np.int64) - 1
        poly = np.vstack([home[None], W[idx], home[None]])
        sp = _sortie_plan(plan, idx, poly, i, len(routes), None)
        built.append((sp, idx, flight_estimate(sp, model, hover)))
    drone_of, order = _assign([b[2].flight_time_s for b in built], drones)
    sorties = tuple(Sortie(sp, drone_of[i], order[i], idx, None, est) for i, (sp, idx, est) in enumerate(built))
    out = Sorties(plan, sorties, method=method, **meta)
    return replace(out, check=check_sorties(out)) if check else out


def _route_waypoints(plan, W, home, drone, hover, fixed, length_limit, time_limit_s, max_waypoints, drones,
                     time_limit) -> list[list[int]]:
    """OR-Tools routes (1-based waypoint indices) with the fewest vehicles it finds, from a lower bound up."""
    from ..field.flight_time import flight_estimate

    n = len(W)
    dist, legs = _leg_matrix(np.vstack([home[None], W]), float(drone.cruise_speed), float(drone.accel))
    total_len = float(plan.length)
    m_lo = max(drones, math.ceil(total_len / length_limit) if math.isfinite(length_limit) else 1)
    if math.isfinite(time_limit_s):
        whole_t = float(flight_estimate(plan, drone, hover).flight_time_s)
        m_lo = max(m_lo, math.ceil(whole_t / time_limit_s))
    if max_waypoints is not None:
        m_lo = max(m_lo, math.ceil(n / int(max_waypoints)))
    for m in range(m_lo, m_lo + 12):
        routes = _cvrp(dist, legs, hover, fixed, m, length_limit, time_limit_s, max_waypoints, drones > 1, time_limit)
        if routes is not None:
            return routes
    raise InfeasibleError(f"OR-Tools found no split of the {plan.algorithm} plan into up to {m_lo + 11} sorties "
                          f"within {_limit_text(length_limit, time_limit_s)} each.", constraint="battery")


def _piece_costs(W, home, v, a, hover):
    """Prefix sums for the sortie home -> W[i] -> ... -> W[j] -> home (stop-and-go legs, as :func:`_cvrp`).

    Returns (d_home, t_home, P, LH): the ferry length and leg time of each waypoint, the prefix
    length along the flight order and the prefix of leg time plus hover (``LH[j] - LH[i]`` = the legs
    i -> j plus the hover of waypoints i+1..j). A leg of the flight model is a stop-and-go flight
    whose time is concave in its length, so a piece's time is an upper bound of the flight model's
    estimate of the sortie (which may fly straight on through collinear waypoints).
    """
    from ..field.flight_time import _leg_times

    d_home = np.hypot(home[0] - W[:, 0], home[1] - W[:, 1])
    seg = np.hypot(*np.diff(W, axis=0).T)
    P = np.concatenate([[0.0], np.cumsum(seg)])
    LH = np.concatenate([[0.0], np.cumsum(_leg_times(seg, v, a) + hover)])
    return d_home, _leg_times(d_home, v, a), P, LH


def _tour_cuts(W, home, v, a, hover, fixed, length_limit, time_limit_s, cap) -> list[tuple[int, int]]:
    """The flight order cut into consecutive pieces (i, j) (waypoints i..j, 0-based).

    Each piece is one sortie within the length, time and waypoint limits, with the least total flight time.

    Route first, cluster second: the optimal partition of a giant tour (Beasley 1983, "Route
    first-cluster second methods for vehicle routing", Omega 11(4)) by dynamic programming over
    the last waypoint of each piece; a piece i..j must fit, so the window of i is bounded by the
    limits on the part without ferries (monotone in i, found by bisection): O(n k) for pieces of at
    most k waypoints. Reference: :func:`_tour_cuts_reference` (all pieces, O(n^2)).
    """
    d_home, t_home, P, LH = _piece_costs(W, home, v, a, hover)
    n = len(W)
    best = np.full(n + 1, math.inf)        # best[j]: least time of waypoints 0..j-1
    best[0] = 0.0
    prev = np.full(n + 1, -1, np.int64)
    lo_len = np.searchsorted(P, P - length_limit, "left") if math.isfinite(length_limit) else np.zeros(n, np.int64)
    lo_t = (np.searchsorted(LH, LH - (time_limit_s - fixed - hover), "left") if math.isfinite(time_limit_s)
            else np.zeros(n, np.int64))
    for j in range(n):
        lo = max(int(lo_len[j]), int(lo_t[j]), j - cap + 1, 0)
        i = np.arange(lo, j + 1)
        length = d_home[i] + (P[j] - P[i]) + d_home[j]
        time = fixed + hover + t_home[i] + (LH[j] - LH[i]) + t_home[j]
        c = np.where((length <= length_limit) & (time <= time_limit_s), best[i] + time, math.inf)
        k = int(np.argmin(c))
        if math.isfinite(c[k]):
            best[j + 1], prev[j + 1] = c[k], lo + k
    if not math.isfinite(best[n]):   # every waypoint alone fits (checked by the caller): not reached
        raise InfeasibleError("No cut of the flight order fits one battery per sortie.", constraint="battery")
    out, j = [], n
    while j > 0:
        out.append((int(prev[j]), j - 1))
        j = int(prev[j])
    return out[::-1]


def _cuts_for_drones(W, home, v, a, hover, fixed, length_limit, time_limit_s, cap, drones, cuts):
    """At least ``drones`` pieces when the least-time cut has fewer (drones fly at once).

    The cut with a per-sortie time limit lowered by bisection to the largest that still gives
    ``drones`` pieces.
    """
    hi = max(_piece_time(W, home, v, a, hover, fixed, i, j) for i, j in cuts)
    lo = fixed
    best = None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        try:
            c = _tour_cuts(W, home, v, a, hover, fixed, length_limit, min(mid, time_limit_s), cap)
        except InfeasibleError:   # below a single waypoint's round trip
            lo = mid
            continue
        if len(c) >= drones:
            best, lo = c, mid
        else:
            hi = mid
    return best if best is not None else cuts


def _piece_time(W, home, v, a, hover, fixed, i, j) -> float:
    """The flight time :func:`_tour_cuts` gives the piece i..j."""
    from ..field.flight_time import _leg_times

    seg = np.hypot(*np.diff(np.vstack([home[None], W[i:j + 1], home[None]]), axis=0).T)
    return fixed + hover * (j - i + 1) + float(_leg_times(seg, v, a).sum())


def _tour_cuts_reference(W, home, v, a, hover, fixed, length_limit, time_limit_s, cap) -> list[tuple[int, int]]:
    """Slow reference of :func:`_tour_cuts`: every piece measured on its own polyline, O(n^2) pieces."""
    from ..field.flight_time import _leg_times

    n = len(W)
    best = [0.0] + [math.inf] * n
    prev = [-1] * (n + 1)
    for j in range(n):
        for i in range(j + 1):
            pts = np.vstack([home[None], W[i:j + 1], home[None]])
            seg = np.hypot(*np.diff(pts, axis=0).T)
            time = fixed + hover * (j - i + 1) + float(_leg_times(seg, v, a).sum())
            if j - i + 1 <= cap and seg.sum() <= length_limit and time <= time_limit_s and best[i] + time < best[j + 1]:
                best[j + 1], prev[j + 1] = best[i] + time, i
    out, j = [], n
    while j > 0:
        out.append((prev[j], j - 1))
        j = prev[j]
    return out[::-1]


def _cvrp(dist, legs, hover, fixed, m, length_limit, time_limit_s, max_waypoints, balance, time_limit):
    """Routes (lists of node indices, 1-based; 0 is home) of an m-vehicle CVRP, or None if none found."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    n = len(dist)
    cm = np.rint(dist * 100).astype(np.int64)  # integer arc costs: centimetres
    ms = np.rint((legs + np.where(np.arange(n) > 0, hover, 0.0)[:, None]) * 1000).astype(np.int64)  # leg + service
    manager = pywrapcp.RoutingIndexManager(n, m, 0)
    routing = pywrapcp.RoutingModel(manager)
    dcb = routing.RegisterTransitMatrix(cm.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(dcb)
    if math.isfinite(length_limit):
        routing.AddDimension(dcb, 0, int(length_limit * 100), True, "distance")
    if math.isfinite(time_limit_s) or balance:
        tcb = routing.RegisterTransitMatrix(ms.tolist())
        cap = int((time_limit_s - fixed) * 1000) if math.isfinite(time_limit_s) else int(1e15)
        routing.AddDimension(tcb, 0, max(cap, 0), True, "time")
        if balance:  # drones fly at once: minimize the longest sortie too
            routing.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(100)
    if max_waypoints is not None:
        ccb = routing.RegisterUnaryTransitVector([0] + [1] * (n - 1))
        routing.AddDimensionWithVehicleCapacity(ccb, 0, [int(max_waypoints)] * m, True, "items")
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(max(1, int(1000 * time_limit)))
    params.solution_limit = 20 * n  # reproducible on a fast machine; the time limit caps slow ones
    sol = routing.SolveWithParameters(params)
    if sol is None:
        return None
    routes = []
    for k in range(m):
        idx, r = routing.Start(k), []
        while not routing.IsEnd(idx):
            node = manager.IndexToNode(idx)
            if node:
                r.append(node)
            idx = sol.Value(routing.NextVar(idx))
        if r:
            routes.append(r)
    return routes


# ---------------------------------------------------------------------------------------------
# the independent check
# ---------------------------------------------------------------------------------------------

def check_sorties(sorties: Sorties, samples: int = 2000, seed: int = 0,
                  pooled_check: Callable[[Plan], CheckResult] | None = None) -> CheckResult:
    """Check a split against the parent plan's guarantee, independently of the cutting code.

    * every sortie fits its battery -- its own flight estimate's verdict *and* both limits of the split
      (length, usable endurance) -- and starts and ends at home;
    * the sorties fly every waypoint of the parent (waypoint plans: each exactly once);
    * OMNI: at every sample point of Q the protocol's three ranging waypoints (its diamond,
      Eqs. 4.5/4.6) all lie in one sortie;
    * DIR: each sortie is responsible for a vertical band of Q (boundaries in the middle of the shared
      scans) and passes the DIR checker (Theorems 6-8, :func:`~skyloc.planning.coverage.check_dir_plan`)
      on the sample points of its band, from its own waypoints only;
    * waypoint plans: the parent's own checker on the pooled waypoints (measurements are pooled),
      ``pooled_check(parent) -> CheckResult`` (the registry entry's ``check``; skipped when None).
    """
    parent = sorties.parent
    bad: dict[str, list] = {}
    home = np.asarray(parent.polyline[0] if sorties.home is None else sorties.home, float)
    for i, s in enumerate(sorties):
        if not (s.estimate.battery_ok and _fits(s.estimate, *_lim(sorties))):
            bad.setdefault("a sortie exceeds the battery", []).append((i,))
        p = np.asarray(s.plan.polyline, float)
        if np.hypot(*(p[0] - home)) > 1e-6 or np.hypot(*(p[-1] - home)) > 1e-6:
            bad.setdefault("a sortie does not start and end at home", []).append((i,))
    flown = np.zeros(parent.n_waypoints, np.int64)
    for s in sorties:
        np.add.at(flown, s.waypoints, 1)
    if (flown == 0).any():
        bad.setdefault("waypoints no sortie flies", []).extend((int(j),) for j in np.flatnonzero(flown == 0)[:20])
    n_points = 0
    details: dict[str, Any] = {"sorties": len(sorties)}
    rule = scan_rule(parent)[0]
    if rule in SCAN_RULES and len(sorties) > 1:
        from .coverage import _frame

        # the points of the parent's check (its field polygon or rectangle), in its canonical frame
        _, pts = _frame(parent, None, samples, seed)
        n_points = len(pts)
        count, examples = (_omni_uncovered if rule == "lattice" else _dir_uncovered)(sorties, pts)
        if count:
            bad["no single sortie measures the point within the guarantee"] = examples
        details["points_uncovered"] = count
    elif rule not in SCAN_RULES:
        if (flown > 1).any():
            bad.setdefault("waypoints flown twice", []).extend((int(j),) for j in np.flatnonzero(flown > 1)[:20])
        if pooled_check is not None:
            pooled = pooled_check(parent)
            n_points = pooled.samples
            if not pooled.ok:
                bad["the pooled waypoints fail the planner's check"] = list(pooled.failures[:20])
    failures = tuple(f + (k,) for k, v in bad.items() for f in v)
    return CheckResult(not bad, n_points, failures,
                       constraint="; ".join(f"{k}: {len(v)}" for k, v in bad.items()) or "all satisfied",
                       details=details)


def _lim(sorties: Sorties) -> tuple[float, float]:
    length = sorties.battery_m if sorties.length_limit_m is None else sorties.length_limit_m
    return (math.inf if length is None else length,
            math.inf if sorties.time_limit_s is None else sorties.time_limit_s)


def _omni_uncovered(sorties: Sorties, pts: np.ndarray) -> tuple[int, list]:
    """Points (canonical frame) whose OMNI ranging waypoints (Eqs. 4.5/4.6) are not all in one sortie.

    Returns (count, examples in the area's frame).
    """
    from .frames import canonical, transform_of
    from .omni import design_from_plan, omni_ranging_waypoints

    cp = canonical(sorties.parent)
    design = design_from_plan(cp)
    rw = omni_ranging_waypoints(pts, design)
    # flight index of each (scan, number) of the lattice in the parent (a field plan keeps only some)
    where = {(int(k), int(j)): i for i, (k, j) in enumerate(zip(cp.scan, cp.number))}
    idx = np.array([[where.get((int(k), int(j)), -1) for k, j in zip(ks, js)]
                    for ks, js in zip(rw.scan, rw.number)], np.int64).reshape(-1, 3)
    valid = rw.valid & (idx >= 0).all(axis=1)  # triples off the path are the parent checker's business
    covered = np.zeros(len(pts), bool)
    for s in sorties:
        mask = np.zeros(sorties.parent.n_waypoints, bool)
        mask[s.waypoints] = True
        covered |= mask[np.maximum(idx, 0)].all(axis=1)
    miss = ~covered & valid
    return int(miss.sum()), [(float(x), float(y)) for x, y in transform_of(sorties.parent).to_area(pts[miss][:20])]


def _span(s: Sortie) -> tuple[int, int]:
    """(first, last) scan of a sortie of a split between scans (where they are always set)."""
    assert s.scans is not None, "a sortie cut between scans has its scans"
    return s.scans


def _dir_uncovered(sorties: Sorties, pts: np.ndarray) -> tuple[int, list]:
    """Points of each sortie's band that its own waypoints do not measure within the guarantee.

    The bands split Q at the middle of the scans consecutive sorties share; each sortie must pass the
    DIR checker on the points of its band. Returns (count, examples).
    """
    from .coverage import check_dir_plan
    from .frames import canonical, transform_of

    cp = canonical(sorties.parent)
    x_of = {int(k): float(x) for k, x in zip(cp.scan, cp.waypoints[:, 0])}  # canonical x of each scan
    ordered = sorted(sorties, key=_span)
    cuts = [0.5 * (x_of[_span(b)[0]] + x_of[_span(a)[1]]) for a, b in zip(ordered[:-1], ordered[1:])]
    to_area = transform_of(sorties.parent).to_area
    edges = [-math.inf, *cuts, math.inf]
    count = 0
    examples: list = []  # the checker's failures, (x, y) first
    for j, s in enumerate(ordered):
        band = (pts[:, 0] >= edges[j]) & (pts[:, 0] < edges[j + 1])
        if not band.any():
            continue
        res = check_dir_plan(s.plan, points=to_area(pts[band]))
        if not res.ok:
            count += sum(res.details["failures_by_constraint"].values())
            examples += [f[:2] for f in res.failures][: 20 - len(examples)]
    return count, examples


# the simulation of sorties (it flies missions) is the application layer's: skyloc.workflows.sorties
__getattr__ = moved("skyloc.workflows.sorties", ["simulate_sorties", "SortieMission", "sortie_noise_key"])
