"""``plan auto``: the mission with the shortest flight time that keeps the guarantee (docs/decisions/gps.md, sec. 4).

Given the area, the required precision eps_L, the radio (r, eps_s), the drone's position errors
(gamma_d, gamma_h), an altitude window and the antennas available, :func:`plan_auto` searches
algorithm x I_w (continuous) x altitude for the mission that flies in the least time:

1. **search, on the registry's cheap designs** (``entry.make_design``: d_min, feasibility and the
   path's lengths without building it). The flight time of a design is predicted in closed form from
   its scans (:func:`predict_flight`, the flight model of :mod:`skyloc.field.flight_time` applied
   leg by leg; tested equal to ``flight_estimate`` of the built plan). The objective is that time,
   plus a constant penalty when one battery does not fly it (a mission that needs several sorties
   loses to one that does not). It is a step function of I_w (scan counts and the rounded scan
   length of Sec. 4.3.1 jump), so a gradient method would stall on its plateaus: the search starts
   from a coarse grid (geometric in I_w, even in h, plus the thesis's tabulated configurations) and
   refines the best grid points of each algorithm with bounded Nelder-Mead (``scipy.optimize``),
   which only compares values.
2. **finalists** (the best of each algorithm and the next best): their plans are built, checked by
   the planner's independent checker, estimated by the flight model, split over batteries/drones
   when one charge does not do (:mod:`skyloc.planning.sorties`), and ranked by mission time (one
   drone: the sorties' sum; several: the makespan).
3. **verification**: in that order, the first finalist whose guarantee survives ``verify`` Monte
   Carlo missions (random deployments, the drone's position errors switched on, every sortie flown)
   -- every node localized, every error within eps_L -- is the winner. A refuted finalist is never
   returned; if all are refuted, :class:`~skyloc.exceptions.CheckFailedError`.

Every other configuration evaluated is a runner-up with why it lost: ``infeasible`` (the failing
constraint), ``battery`` (needs more sorties than the winner), ``longer`` (by how much),
``refuted`` (by the checker or the Monte Carlo check).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from ..exceptions import CheckFailedError, InfeasibleError, ParameterError
from ..scenario import Area, Drone, Radio, Scenario

__all__ = ["Candidate", "AutoRequest", "AutoResult", "plan_auto", "predict_flight", "ANTENNAS", "THESIS_IW"]

#: Algorithms usable with each antenna option.
ANTENNAS = {"omni": ("omni",), "dir": ("dir",), "both": ("omni", "dir")}
#: I_w of Tables 4.1 and 7.2 (m): evaluated as reference configurations, reported beside the winner.
THESIS_IW = (2.0, 5.0, 10.0)
#: Altitudes of Tables 4.1 and 7.2 (m).
THESIS_H = (15.0, 30.0)
#: Added to the objective of a mission one battery does not fly (s).
_BATTERY_PENALTY = 1e7
_INFEASIBLE = 1e12


@dataclass
class Candidate:
    """One configuration (algorithm, altitude h, inter-waypoint distance I_w) and what became of it.

    ``flight_time_s`` and ``path_length_m`` are predicted from the design (one sortie) until the plan
    is built (``built``), then the flight model's. ``mission_time_s`` is the time of the whole mission
    (sorties summed, or the makespan with several drones) once it is known; ``status`` is one of
    ``winner``, ``longer``, ``battery``, ``infeasible``, ``refuted``, with ``why`` in words.
    """

    algorithm: str
    h: float
    i_w: float
    feasible: bool
    d_min: float | None = None
    path_length_m: float | None = None
    flight_time_s: float | None = None
    fits: bool | None = None
    constraint: str | None = None
    reason: str | None = None
    suggestions: dict = field(default_factory=dict)
    origin: str = "search"
    built: bool = False
    sorties: int | None = None
    mission_time_s: float | None = None
    status: str = ""
    why: str = ""
    verification: dict | None = None

    @property
    def key(self) -> tuple:
        """(algorithm, h, I_w) rounded: the memo key of a configuration."""
        return (self.algorithm, round(self.h, 6), round(self.i_w, 6))

    def objective(self) -> float:
        """What the search minimizes: the flight time, plus a penalty when one battery does not fly it."""
        if not self.feasible or self.flight_time_s is None:
            return _INFEASIBLE
        return self.flight_time_s + (0.0 if self.fits else _BATTERY_PENALTY)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the candidate (one row of the runners-up)."""
        return {"algorithm": self.algorithm, "altitude": self.h, "iw": self.i_w, "feasible": self.feasible,
                "d_min": self.d_min, "path_length_m": self.path_length_m, "flight_time_s": self.flight_time_s,
                "one_battery": self.fits, "sorties": self.sorties, "mission_time_s": self.mission_time_s,
                "status": self.status, "why": self.why, "constraint": self.constraint, "origin": self.origin,
                "built": self.built}


@dataclass
class AutoResult:
    """The winner of :func:`plan_auto` with its plan, checks and sorties, and the runners-up."""

    winner: Candidate
    plan: Any
    entry: Any
    check: Any
    estimate: Any
    sorties: Any
    verification: dict
    runners_up: list[Candidate]
    search: dict = field(default_factory=dict)
    terrain: Any = None  # the TerrainPlan of a --dem winner (skyloc.workflows.terrain), None on flat ground

    @property
    def verified(self) -> bool:
        """Whether the Monte Carlo missions verified the winner."""
        return bool(self.verification.get("verified"))

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``skyloc plan auto --json``."""
        w = self.winner
        return {
            "algorithm": w.algorithm, "altitude": w.h, "iw": w.i_w, "d_min": self.plan.guarantee.d_min,
            "path_length_m": float(self.plan.length), "flight_time_s": float(self.estimate.flight_time_s),
            "mission_time_s": w.mission_time_s, "guarantee": self.plan.guarantee.to_dict(),
            "verified": self.verified, "verification": self.verification, "check": self.check.to_dict(),
            "battery_ok": bool(self.estimate.battery_ok), "sorties": self.sorties.to_dict(),
            "runners_up": [c.to_dict() for c in self.runners_up], "search": self.search,
            "terrain": self.terrain.to_dict() if self.terrain is not None else _flat_statement(),
        }


# ---------------------------------------------------------------------------------------------
# the flight time of a design, without the plan
# ---------------------------------------------------------------------------------------------

def _scan_skeleton(algorithm: str, details: Mapping[str, Any]) -> tuple[np.ndarray, float, float, int, float] | None:
    """The scans of a scan design: (scans_x, y bottom, y top, waypoints per scan, spacing).

    The registry entry's ``flight_skeleton`` (OMNI, DIR); None for a planner without one.
    """
    from .registry import get_planner

    skeleton = get_planner(algorithm).flight_skeleton
    return None if skeleton is None else skeleton(details)


def _design_hover_s(algorithm: str, drone: Drone) -> float:
    """Hover (s) per waypoint of the plans of ``algorithm``: its registry entry's ``hover_rule`` (no plan yet)."""
    from ..field.route import hover_params, hover_s
    from .registry import get_planner

    rule = get_planner(algorithm).hover_rule
    return hover_s(rule() if rule is not None else hover_params(), drone)


def _flat_statement() -> str:
    from ..field.terrain import FLAT_STATEMENT

    return FLAT_STATEMENT


def predict_flight(algorithm: str, details: Mapping[str, Any], h: float, drone: Drone, hover: float | None = None
                   ) -> tuple[float, float] | None:
    """Flight time (s) and path length (m) of the OMNI/DIR plan of a design, without building the plan.

    The flight model of :func:`~skyloc.field.flight_time.flight_estimate` (take-off, climb, the path
    flown stop-and-go by :func:`~skyloc.field.flight_time.path_time`, hover, descent, landing) on the
    route of the static path of Secs. 4.3.1 / 7.3.1 rebuilt from the design's numbers alone: the
    scans' ends (and, where the drone hovers, their evenly spaced waypoints) in flight order, then
    the flight back to the start. Returns None for other algorithms (then build the plan).
    """
    from ..field.flight_time import path_time

    sk = _scan_skeleton(algorithm, details)
    if sk is None:
        return None
    xs, y0, y1, per_scan, _ = sk
    hover = _design_hover_s(algorithm, drone) if hover is None else float(hover)
    n = len(xs)
    up = (np.arange(n) % 2 == 0)[:, None]
    if hover > 0:  # every waypoint is a stop: y0 .. y1 evenly, flown up on even scans, down on odd ones
        ys = np.linspace(y0, y1, per_scan)[None, :]
        ys = np.where(up, ys, ys[:, ::-1])
        hold_scan = np.full(per_scan, hover)
    else:  # flown through: the scans' ends
        ys = np.where(up, [[y0, y1]], [[y1, y0]])
        hold_scan = np.zeros(2)
    k = ys.shape[1]
    pts = np.column_stack([np.repeat(xs, k), ys.ravel()])
    pts = np.vstack([pts, [[xs[0], y0]]])  # back to the start (Secs. 4.3.1, 7.3.1)
    hold = np.concatenate([np.tile(hold_scan, n), [0.0]])
    t_path, _ = path_time(pts, hold, float(drone.cruise_speed), float(drone.accel))
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    total = (drone.takeoff_s + h / drone.climb_rate + t_path + float(hold.sum()) + h / drone.descent_rate
             + drone.landing_s)
    return float(total), length


# ---------------------------------------------------------------------------------------------
# the search
# ---------------------------------------------------------------------------------------------

class _Evaluator:
    """Cheap designs of configurations, memoized (the search revisits points)."""

    def __init__(self, area, field_, precision, r, eps_s, gamma_d, gamma_h, drone, length_limit, time_limit,
                 budget_s: float = math.inf):
        self.area, self.field = area, field_
        self.deadline = time.perf_counter() + budget_s
        self.precision, self.r, self.eps_s = precision, r, eps_s
        self.gamma_d, self.gamma_h = gamma_d, gamma_h
        self.drone = drone
        self.length_limit, self.time_limit = length_limit, time_limit
        self.memo: dict[tuple, Candidate] = {}
        self.evaluations = 0

    def expired(self) -> bool:
        """The search's time budget is spent (configurations already evaluated stay usable)."""
        return time.perf_counter() > self.deadline

    def scenario(self, h: float) -> Scenario:
        return Scenario(self.area, Radio(self.r, self.eps_s),
                        replace(self.drone, h=float(h), gamma_d=self.gamma_d, gamma_h=self.gamma_h))

    def params(self, entry, i_w: float) -> dict:
        p = {"precision": self.precision, "i_w": float(i_w)}
        if self.field is not None and any(q.name == "field" for q in entry.params):
            p["field"] = self.field
        return p

    def __call__(self, algorithm: str, h: float, i_w: float, origin: str = "search") -> Candidate:
        from .registry import get_planner

        key = (algorithm, round(float(h), 6), round(float(i_w), 6))
        if key in self.memo:
            c = self.memo[key]
            if origin != "search" and c.origin == "search":
                c.origin = origin
            return c
        if origin in ("search", "grid") and self.expired():  # out of budget: not evaluated, not recorded
            return Candidate(algorithm, float(h), float(i_w), False, reason="not evaluated (search budget)",
                             origin="budget")
        self.evaluations += 1
        entry = get_planner(algorithm)
        try:
            sc = self.scenario(h)
            if "field" in self.params(entry, i_w):  # a field's scans are clipped to it: build the plan
                return self._built(entry, sc, key, algorithm, h, i_w, origin)
            d = entry.make_design(sc, **self.params(entry, i_w))
        except (InfeasibleError, ParameterError) as exc:
            c = Candidate(algorithm, float(h), float(i_w), False, constraint=getattr(exc, "constraint", None),
                          reason=str(exc), suggestions=dict(getattr(exc, "suggestions", {}) or {}), origin=origin)
            self.memo[key] = c
            return c
        if not d.feasible:
            c = Candidate(algorithm, float(h), float(i_w), False, constraint=d.constraint, reason=d.reason,
                          suggestions=dict(d.suggestions), origin=origin)
        else:
            pred = predict_flight(algorithm, d.details, float(h), sc.drone)
            if pred is None:  # an algorithm without a closed form: build its plan
                from ..field.flight_time import flight_estimate

                plan = entry.make_plan(sc, **self.params(entry, i_w))
                est = flight_estimate(plan, sc.drone)
                pred = (est.flight_time_s, plan.length)
            t, length = pred
            c = Candidate(algorithm, float(h), float(i_w), True, d_min=d.guarantee.d_min, path_length_m=length,
                          flight_time_s=t, fits=bool(length <= self.length_limit and t <= self.time_limit),
                          origin=origin)
        self.memo[key] = c
        return c

    def _built(self, entry, sc, key, algorithm, h, i_w, origin) -> Candidate:
        """A field configuration: its plan (clipped to the field) and the flight model on it."""
        from ..field.flight_time import flight_estimate

        plan = entry.make_plan(sc, **self.params(entry, i_w))  # InfeasibleError: handled by the caller
        est = flight_estimate(plan, sc.drone)
        c = Candidate(algorithm, float(h), float(i_w), True, d_min=plan.guarantee.d_min,
                      path_length_m=float(plan.length), flight_time_s=est.flight_time_s,
                      fits=bool(plan.length <= self.length_limit and est.flight_time_s <= self.time_limit),
                      origin=origin)
        self.memo[key] = c
        return c


def _grid(lo: float, hi: float, n: int, geometric: bool) -> np.ndarray:
    if hi <= lo * (1 + 1e-12):
        return np.array([lo])
    return np.geomspace(lo, hi, n) if geometric else np.linspace(lo, hi, n)


def _search(ev: _Evaluator, algorithms, h_lo, h_hi, iw_lo, iw_hi, grid_iw=24, grid_h=5, starts=3,
            maxfev=60) -> None:
    """Search the window: the thesis's configurations, a coarse then a finer grid, then Nelder-Mead.

    Bounded Nelder-Mead starts from the best grid points of each algorithm; all in that order until
    the evaluator's time budget is spent (anytime: a slow design, e.g. DIR's numerical Theorem-6
    check of a short area, shortens the search, it never stops the command).
    """
    for alg in algorithms:  # the reference designs first: the answer is never worse than them
        for h in THESIS_H:
            for iw in THESIS_IW:
                if h_lo <= h <= h_hi and iw_lo <= iw <= iw_hi:
                    ev(alg, h, iw, "thesis table")
    for n_iw, n_h in ((8, 3), (grid_iw, grid_h)):
        for alg in algorithms:
            for h in _grid(h_lo, h_hi, n_h, False):
                for iw in _grid(iw_lo, iw_hi, n_iw, True):
                    # feasibility only shrinks as I_w grows (d_min grows with I_w: Eqs. 4.2, 4.4, 7.2 and
                    # the stripe of Sec. 7.3.1), so a row stops at its first infeasible I_w
                    c = ev(alg, float(h), float(iw), "grid")
                    if ev.expired() or not c.feasible:
                        break
    for alg in algorithms:
        if ev.expired():
            return
        _refine(ev, alg, h_lo, h_hi, iw_lo, iw_hi, starts, maxfev)


def _refine(ev: _Evaluator, alg, h_lo, h_hi, iw_lo, iw_hi, starts, maxfev) -> None:
    """Bounded Nelder-Mead (log I_w, h normalized to [0, 1]) from the best distinct grid points."""
    pool = sorted((c for c in ev.memo.values() if c.algorithm == alg and c.feasible), key=Candidate.objective)
    span_h = max(h_hi - h_lo, 1e-9)
    liw_lo, liw_hi = math.log(iw_lo), math.log(max(iw_hi, iw_lo * (1 + 1e-9)))
    span_iw = max(liw_hi - liw_lo, 1e-9)

    def to_x(c: Candidate) -> np.ndarray:
        return np.array([(math.log(c.i_w) - liw_lo) / span_iw, (c.h - h_lo) / span_h])

    def f(x) -> float:
        u, w = np.clip(x, 0.0, 1.0)
        return ev(alg, h_lo + w * span_h, math.exp(liw_lo + u * span_iw)).objective()

    seen: set[tuple] = set()
    for c in pool:
        if len(seen) >= starts or ev.expired():
            break
        cell = (round(c.i_w, 1), round(c.h, 0))
        if cell in seen:
            continue
        seen.add(cell)
        x0 = to_x(c)
        simplex = np.array([x0, x0 + [0.04, 0.0], x0 + [0.0, 0.15]])
        simplex = np.where(simplex > 1.0, 2 * x0[None] - simplex, simplex)
        minimize(f, x0, method="Nelder-Mead", bounds=[(0.0, 1.0), (0.0, 1.0)],
                 options={"maxfev": maxfev, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-3})


def _round_config(ev: _Evaluator, c: Candidate, h_lo: float, h_hi: float, iw_lo: float, iw_hi: float) -> Candidate:
    """The configuration as a user would type it: I_w to the cm, h to the dm.

    The best feasible of the four roundings within the bounds (the flight time is a step function,
    so rounding can cost).
    """
    opts = []
    for iw in {math.floor(c.i_w * 100 + 1e-9) / 100, math.ceil(c.i_w * 100 - 1e-9) / 100}:
        for h in {math.floor(c.h * 10 + 1e-9) / 10, math.ceil(c.h * 10 - 1e-9) / 10}:
            if iw_lo - 1e-12 <= iw <= iw_hi + 1e-12 and h_lo - 1e-12 <= h <= h_hi + 1e-12:
                opts.append(ev(c.algorithm, h, iw, "rounded"))
    opts = [o for o in opts if o.feasible]
    return min(opts, key=Candidate.objective) if opts else c


# ---------------------------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------------------------

def _as_area(area) -> Area:
    if isinstance(area, Area):
        return area
    if isinstance(area, str):
        return Area.parse(area)
    qx, qy = area
    return Area(float(qx), float(qy))


def _field_area(field_) -> Area:
    """The bounding rectangle of a field (a :class:`skyloc.field.Field` or a shapely polygon, local metres)."""
    minx, miny, maxx, maxy = getattr(field_, "polygon", field_).bounds
    return Area(float(maxx - minx), float(maxy - miny))


@dataclass(frozen=True)
class AutoRequest:
    """What ``plan auto`` searches for: the scenario, the window, the mission and its verification.

    Attributes
    ----------
    area : ``"QXxQY"``, (Q_x, Q_y) or :class:`~skyloc.scenario.Area` (ignored when ``field`` is given).
    precision : the required eps_L (m).
    r, eps_s : communication range and instrumental slant precision (m).
    gamma_d, gamma_h : the drone's rolling and altitude precision (m, Sec. 3.2), in the guarantee.
    altitude : (h_min, h_max), the altitude window (m).
    antennas : ``"omni"``, ``"dir"`` or ``"both"``: the algorithms that may fly.
    drone : the flight model (its ``h``, ``gamma_d`` and ``gamma_h`` are replaced by the search).
    iw_min, iw_max : the inter-waypoint distances allowed (m); iw_max None: up to d_max / 2. The
        lower bound is needed: OMNI's flight-time model charges nothing per waypoint, but a drone
        flying at ``cruise_speed`` needs time to range every node at every waypoint.
    verify, verify_nodes : Monte Carlo missions (and nodes per mission) the winner must pass (>= 1).
    seed : master seed of those missions.
    field : optional field (:class:`skyloc.field.Field`, e.g. from ``load_field``): the planners lay
        their scans over it (scan direction and clipping, :mod:`skyloc.planning.fields`); each
        configuration's plan is then built during the search (the clipping depends on it), on a
        smaller grid.
    drones : drones flying at once; with more than one the winner minimizes the makespan.
    battery_m : distance per charge (m); None: the drone's flight model (endurance, reserve, range).
    finalists : how many configurations are built and ranked after the search (besides the best of each
        algorithm).
    home : where the sorties take off and land: ``"start"`` (the path's first point, as in the thesis),
        ``"center"`` (the middle of the area), an (x, y) in metres, or ``"auto"``: the start, unless the
        mission needs several sorties and they are shorter (or only possible) from the centre.
    search_seconds : time budget of the search on the cheap designs (the thesis's configurations are
        always evaluated); the finalists' plans, checks and verification come after it.
    terrain : a :class:`~skyloc.workflows.terrain.TerrainRequest` (``--dem``): the best configurations of
        the search are designed over the DEM, constant AMSL and terrain following, ranked by their flight
        time over the relief and verified by missions over it (:func:`~skyloc.workflows.terrain.plan_auto_on_terrain`);
        the altitude window is then the clearance above the ground. Not with ``field`` or several drones.

    Examples
    --------
    >>> AutoRequest(precision=0.6, altitude=(15.0, 20.0)).antennas
    'both'
    """

    area: Any = "500x500"
    precision: float = 0.3
    r: float = 150.0
    eps_s: float = 0.10
    gamma_d: float = 0.0
    gamma_h: float = 0.0
    altitude: tuple[float, float] = (15.0, 30.0)
    antennas: str = "both"
    drone: Drone = Drone()
    iw_min: float = 1.0
    iw_max: float | None = None
    verify: int = 5
    verify_nodes: int = 100
    seed: int = 0
    field: Any = None
    drones: int = 1
    battery_m: float | None = None
    finalists: int = 3
    home: Any = "auto"
    search_seconds: float = 5.0
    terrain: Any = None


def plan_auto(request: AutoRequest | Any = "500x500", precision: float | None = None, *,
              progress: Callable[[str], None] | None = None, **options: Any) -> AutoResult:
    """The mission with the shortest flight time that keeps the guarantee (module docstring).

    Parameters
    ----------
    request : AutoRequest, or the area
        The search (:class:`AutoRequest`); or its ``area``, with ``precision`` and the other fields of
        :class:`AutoRequest` as keywords (``plan_auto("500x500", 0.3, altitude=(15, 30))``).
    precision : float, optional
        The required eps_L (m) when ``request`` is the area.
    progress : callable, optional
        Receives one-line progress messages.
    **options
        Fields of :class:`AutoRequest`.

    Returns
    -------
    AutoResult

    Raises
    ------
    ParameterError
        bad values (window, antennas, counts).
    InfeasibleError
        no configuration of the window can keep the guarantee (the reason with its numbers, e.g.
        eps_L <= 2 (eps_s + gamma_d), Theorem 1).
    CheckFailedError
        every finalist was refuted by its independent check or the Monte Carlo missions.
    """
    if precision is not None:
        options["precision"] = precision
    if not isinstance(request, AutoRequest):
        request = AutoRequest(area=request, **options)
    elif options:
        request = replace(request, **options)
    return _plan_auto(request, progress)


def _plan_auto(req: AutoRequest, progress: Callable[[str], None] | None) -> AutoResult:
    area, precision, r, eps_s, gamma_d, gamma_h = req.area, req.precision, req.r, req.eps_s, req.gamma_d, req.gamma_h
    altitude, antennas, drone, iw_min, iw_max = req.altitude, req.antennas, req.drone, req.iw_min, req.iw_max
    verify, verify_nodes, seed, field, drones = req.verify, req.verify_nodes, req.seed, req.field, req.drones
    battery_m, finalists, home, search_seconds = req.battery_m, req.finalists, req.home, req.search_seconds
    t_start = time.perf_counter()
    say = progress or (lambda msg: None)
    h_lo, h_hi, q, length_limit, time_limit = _checked_inputs(
        area, field, precision, r, eps_s, gamma_d, altitude, antennas, drone, iw_min, verify, verify_nodes,
        battery_m, search_seconds)
    homes = _homes(home, q, field)   # a bad --home is refused before the search, not after it
    ground = _terrain_ground(req, q) if req.terrain is not None else None  # a bad DEM: refused before the search
    ev = _Evaluator(q, field, float(precision), float(r), float(eps_s), float(gamma_d), float(gamma_h), drone,
                    length_limit, time_limit, float(search_seconds))
    d_max = math.sqrt(max(r * r - h_lo * h_lo, 0.0))
    iw_hi = float(iw_max) if iw_max is not None else d_max / 2.0
    if iw_hi < iw_min:
        raise ParameterError(f"--iw-max {iw_hi:g} m is below --iw-min {iw_min:g} m.")
    algorithms = ANTENNAS[antennas]
    say(f"searching {', '.join(a.upper() for a in algorithms)} x I_w in [{iw_min:g}, {iw_hi:.3g}] m x "
        f"h in [{h_lo:g}, {h_hi:g}] m")
    if field is None:
        _search(ev, algorithms, h_lo, h_hi, iw_min, iw_hi)
    else:  # every evaluation builds a plan: a coarser search
        _search(ev, algorithms, h_lo, h_hi, iw_min, iw_hi, grid_iw=10, grid_h=3, starts=2, maxfev=20)
    t_search = time.perf_counter() - t_start
    feasible = [c for c in ev.memo.values() if c.feasible]
    if not feasible:
        raise _no_configuration(ev, precision, eps_s, gamma_d, algorithms, h_lo, h_hi, iw_min, iw_hi)
    final = _finalists(ev, feasible, algorithms, finalists, (h_lo, h_hi, iw_min, iw_hi))
    if ground is not None:
        return _on_terrain(req, ev, final, algorithms, ground, say, t_start, t_search)
    say(f"{ev.evaluations} designs in {t_search:.1f} s; building {len(final)} finalists")
    built = _built_finalists(ev, final, battery_m, drones, seed, homes)
    winner = _first_verified(built, battery_m, drones, seed, verify, verify_nodes, say)
    if winner is None:
        raise CheckFailedError(
            "Every finalist of plan auto was refuted by its independent check or by the Monte Carlo missions ("
            + "; ".join(f"{c.algorithm} h={c.h:g} I_w={c.i_w:g}: {c.why}" for c in final.values() if c.why)
            + "); nothing is returned. Ask for a coarser --precision or report this as a bug.")
    c, entry, sc, plan, chk, est, sp, ver = winner
    c.status, c.why = "winner", "shortest mission that keeps the guarantee"
    runners = _runners_up(ev, c, final, drones)
    search = {"evaluations": ev.evaluations, "search_seconds": t_search, "budget_s": float(search_seconds),
              "budget_spent": bool(t_search >= search_seconds),
              "seconds": time.perf_counter() - t_start, "algorithms": list(algorithms),
              "altitude_window": [h_lo, h_hi], "iw_bounds": [iw_min, iw_hi],
              "method": "grid + bounded Nelder-Mead on the registry's designs; finalists built, split, verified"}
    return AutoResult(c, plan, entry, chk, est, sp, ver, runners, search)


def _terrain_ground(req: AutoRequest, q: Area):
    """The DEM of ``plan auto --dem`` over the area (refusing what a terrain plan cannot do yet)."""
    from .terrain import NO_SPLIT

    if req.field is not None:
        raise ParameterError("plan auto --dem plans the rectangle --area (the terrain designs are not clipped to an "
                             "--area-file yet): give --area QXxQY with --origin at its corner, or drop --dem.")
    if req.drones > 1:
        raise ParameterError(f"plan auto --dem flies one drone: {NO_SPLIT}; drop --drones.")
    if req.home not in ("auto", "start", None):
        raise ParameterError(f"plan auto --dem takes off at the plan's start: {NO_SPLIT}; drop --home.")
    return req.terrain.ground(q.qx, q.qy, req.r)


def _on_terrain(req: AutoRequest, ev, final, algorithms, ground, say, t_start: float, t_search: float) -> AutoResult:
    """The terrain designs of the search's best configurations.

    See :func:`skyloc.workflows.terrain.plan_auto_on_terrain`.
    """
    from .terrain import plan_auto_on_terrain

    c, tp, entry, chk, est, sp, ver, others = plan_auto_on_terrain(req, ev, final, algorithms, ground, say)
    c.status, c.why = "winner", f"{c.origin}: the shortest flight over the relief that keeps the guarantee"
    order = {"longer": 0, "battery": 1, "refuted": 2, "infeasible": 3}
    others = sorted(others, key=lambda o: (order.get(o.status, 9), o.objective(), o.algorithm, o.h, o.i_w))
    search = {"evaluations": ev.evaluations, "search_seconds": t_search, "budget_s": float(req.search_seconds),
              "budget_spent": bool(t_search >= req.search_seconds), "seconds": time.perf_counter() - t_start,
              "algorithms": list(algorithms), "altitude_window": list(map(float, req.altitude)),
              "terrain_designs": len(others) + 1,
              "method": "grid + bounded Nelder-Mead on the registry's flat designs; the best designed over the DEM "
                        "(amsl / follow), ranked by flight time over the relief, verified by missions over it"}
    return AutoResult(c, tp.plan, entry, chk, est, sp, ver, others, search, terrain=tp)


def _checked_inputs(area, field, precision, r, eps_s, gamma_d, altitude, antennas, drone, iw_min, verify,
                    verify_nodes, battery_m, search_seconds) -> tuple[float, float, Area, float, float]:
    """plan_auto's inputs checked, one clear error each.

    Returns (h_lo, h_hi capped below r, the area, the battery's length and time limits).
    """
    from ..model.limits import check_floor
    from ..planning.sorties import _limits

    h_lo, h_hi = (float(v) for v in altitude)
    if not (math.isfinite(h_lo) and math.isfinite(h_hi) and 0 <= h_lo <= h_hi):
        raise ParameterError(f"--altitude-min/--altitude-max must satisfy 0 <= min <= max. Got {h_lo:g}, {h_hi:g}.")
    if h_lo >= r:
        raise ParameterError(f"--altitude-min {h_lo:g} m is not below the range r = {r:g} m: fly lower.")
    h_hi = min(h_hi, r * (1 - 1e-9))
    if antennas not in ANTENNAS:
        raise ParameterError(f"--antennas must be one of omni, dir, both. Got {antennas!r}.")
    if not (math.isfinite(precision) and precision > 0):
        raise ParameterError(f"--precision must be > 0 m. Got {precision!r}.")
    if verify < 1 or verify_nodes < 1:
        raise ParameterError("--verify and --verify-nodes must be >= 1: plan auto never returns an unverified plan.")
    if not (math.isfinite(iw_min) and iw_min > 0):
        raise ParameterError(f"--iw-min must be > 0 m. Got {iw_min!r}.")
    q = _field_area(field) if field is not None else _as_area(area)
    # Theorem 1: no configuration at all, say so at once
    check_floor(precision, eps_s, gamma_d, "Eq. (3.9) (OMNI's Eq. 4.4, DIR's Eq. 7.2)", constraint="Theorem 1")
    length_limit, time_limit = _limits(drone, battery_m)
    if not (search_seconds > 0):
        raise ParameterError(f"--search-seconds must be > 0 s. Got {search_seconds!r}.")
    return h_lo, h_hi, q, length_limit, time_limit


def _finalists(ev: _Evaluator, feasible: list[Candidate], algorithms, finalists: int, bounds) -> dict[tuple, Candidate]:
    """The best feasible design of each algorithm and the next best overall.

    ``finalists`` in all besides the per-algorithm bests, rounded to typable values, distinct once rounded.
    """
    ranked = sorted(feasible, key=Candidate.objective)
    final: dict[tuple, Candidate] = {}
    for alg in algorithms:  # the best of each algorithm ...
        best = next((c for c in ranked if c.algorithm == alg), None)
        if best is not None:
            rc = _round_config(ev, best, *bounds)
            final.setdefault(rc.key, rc)
    for c in ranked:  # ... and the next best overall
        if len(final) >= len(algorithms) + max(0, finalists - 1):
            break
        rc = _round_config(ev, c, *bounds)
        final.setdefault(rc.key, rc)
    return final


def _built_finalists(ev: _Evaluator, final: dict, battery_m, drones: int, seed: int, homes) -> list[tuple]:
    """Each finalist's plan, flight estimate and best split over batteries, sorted by mission time.

    A finalist that cannot be built or split is marked so (and left out).
    """
    from ..field.flight_time import flight_estimate
    from ..planning.sorties import _drone_for
    from .registry import get_planner

    built = []
    for c in sorted(final.values(), key=Candidate.objective):
        entry = get_planner(c.algorithm)
        sc = ev.scenario(c.h)
        try:
            plan = entry.make_plan(sc, **ev.params(entry, c.i_w))
        except InfeasibleError as exc:
            c.feasible, c.constraint, c.reason = False, exc.constraint, str(exc)
            continue
        est = flight_estimate(plan, _drone_for(sc.drone, battery_m))
        c.built, c.flight_time_s, c.path_length_m = True, est.flight_time_s, float(plan.length)
        c.fits = bool(est.path_length_m <= ev.length_limit and est.flight_time_s <= ev.time_limit)
        sp, err = _best_split(plan, sc.drone, battery_m, drones, seed, homes)
        if sp is None:
            c.status, c.why = "battery", f"cannot be split over batteries: {err}"
            continue
        _take_split(c, sp, drones)
        built.append((c, entry, sc, plan, est, sp))
    built.sort(key=lambda b: (b[0].mission_time_s, b[0].flight_time_s))
    return built


def _take_split(c: Candidate, sp, drones: int) -> None:
    """Record a finalist's split: its sorties and mission time (the makespan with several drones)."""
    c.sorties = len(sp)
    c.mission_time_s = sp.makespan_s if drones > 1 else sp.total_time_s


def _first_verified(built: list[tuple], battery_m, drones: int, seed: int, verify: int, verify_nodes: int, say):
    """The independent checks and the Monte Carlo missions, best finalist first, until one survives.

    Returns (candidate, entry, scenario, plan, check, estimate, split, verification) or None.
    """
    for c, entry, sc, plan, est, sp in built:
        chk = entry.check(plan)
        if not chk.ok:
            c.status, c.why = "refuted", f"fails its independent check: {chk.constraint}"
            continue
        try:
            sp = _checked_split(plan, sc.drone, battery_m, drones, seed, sp)
        except (InfeasibleError, CheckFailedError) as exc:
            c.status, c.why = "refuted", f"its split fails its check: {exc}"
            continue
        _take_split(c, sp, drones)
        say(f"verifying {c.algorithm.upper()} h = {c.h:g} m, I_w = {c.i_w:g} m ({len(sp)} sortie(s)): "
            f"{verify} missions of {verify_nodes} nodes")
        ver = _verify(entry, plan, sc, sp, verify, verify_nodes, seed)
        c.verification = ver
        if ver["verified"]:
            return c, entry, sc, plan, chk, est, sp, ver
        c.status, c.why = "refuted", f"refuted by Monte Carlo: {ver['summary']}"
    return None


def _homes(home, area: Area, field_=None) -> list:
    """The take-off points to try (None: the plan's start)."""
    if field_ is not None:
        minx, miny, maxx, maxy = getattr(field_, "polygon", field_).bounds
        centre = ((minx + maxx) / 2.0, (miny + maxy) / 2.0)
    else:
        centre = (area.qx / 2.0, area.qy / 2.0)
    if home == "auto":
        return [None, centre]
    if home == "start" or home is None:
        return [None]
    if home in ("center", "centre"):
        return [centre]
    try:
        x, y = (float(v) for v in home)
    except (TypeError, ValueError):
        raise ParameterError(f"--home must be auto, start, center or X,Y in metres. Got {home!r}.") from None
    return [(x, y)]


def _best_split(plan, drone, battery_m, drones, seed, homes):
    """The split with the least mission time over the take-off points ``homes``: (sorties, last error).

    Unchecked (the cuts alone, to rank the finalists): the finalist that is verified is split again
    with its check (:func:`_checked_split`).
    """
    from .sorties import split_sorties as split_plan

    best, err = None, None
    for xy in homes:
        try:
            sp = split_plan(plan, drone, battery_m=battery_m, drones=drones, seed=seed, home=xy, check=False)
        except (InfeasibleError, CheckFailedError) as exc:
            err = exc
            continue
        t = sp.makespan_s if drones > 1 else sp.total_time_s
        if best is None or t < best[0] - 1e-9:
            best = (t, sp)
        if len(sp) == 1 and xy is None:
            break  # one sortie from the path's start: the thesis's mission, nothing to gain elsewhere
    return (None, err) if best is None else (best[1], None)


def _deployment(plan, scenario, n: int, seed: int, mission: int) -> np.ndarray:
    """Nodes of verification mission ``mission``.

    The campaign's deployment of the area (Sec. 4.4 rule), or uniform points of the field polygon
    for a plan over a field.
    """
    from ..mission.campaign import campaign_deployment

    fld = plan.params.get("field")
    if fld is None:
        return campaign_deployment(scenario, n, seed, mission)
    from ..field.areas import polygon_from_dict
    from ..field.sampling import sample_polygon
    from ..seeding import task_generator

    return sample_polygon(polygon_from_dict(fld), n_grid=0, n_random=n, n_boundary=0,
                          seed=task_generator(seed, mission, 0)).points


def _checked_split(plan, drone, battery_m, drones, seed, sp):
    """``sp`` again with the independent check of the split (the shared scans grow if it fails)."""
    from .sorties import split_sorties as split_plan

    if len(sp) == 1:
        return sp
    return split_plan(plan, drone, battery_m=battery_m, drones=drones, seed=seed, home=sp.home, check=True)


def _verify(entry, plan, scenario, sp, missions: int, nodes: int, seed: int, source=None) -> dict:
    """Monte Carlo missions with the drone's errors on: every node localized and within eps_L.

    Mission i flies the deployment and noise key of a campaign's mission i (:mod:`skyloc.mission.campaign`);
    a mission split over sorties flies every sortie (:func:`~skyloc.planning.sorties.simulate_sorties`).
    ``source(nodes, key)``: the range source of a one-sortie mission (``--dem``: over the DEM).
    """
    from ..mission.campaign import campaign_noise_key
    from .sorties import simulate_sorties

    eps = plan.guarantee.precision
    worst, lost = [], 0
    single = len(sp) == 1 and sp[0].plan is plan
    sim = entry.validate({}, sim=True)
    sim = {p.name: sim[p.name] for p in entry.sim_params}
    for i in range(missions):
        pts, key = _deployment(plan, scenario, nodes, seed, i), campaign_noise_key(seed, i)
        if single:
            r = entry.simulate(plan, pts, scenario, key, **sim, **({} if source is None else
                                                                  {"source": source(pts, key)}))
            worst.append(r.worst_error)
            lost += int((~r.localized).sum())
        else:
            m = simulate_sorties(sp, pts, scenario, key)
            worst.append(m.worst_any)
            lost += int((~m.merged.localized).sum())
    worst_all = float(np.nanmax(worst)) if worst and np.isfinite(worst).any() else float("nan")
    ok = lost == 0 and all(math.isfinite(w) and w <= eps for w in worst)
    return {"verified": bool(ok), "missions": missions, "nodes_per_mission": nodes, "seed": seed,
            "mission_worst_errors": worst, "worst_error": worst_all, "promised": eps, "nodes_not_localized": lost,
            "sorties": len(sp),
            "summary": f"worst error {worst_all:.4f} m vs eps_L = {eps:g} m, {lost} node(s) not localized"}


def _runners_up(ev: _Evaluator, winner: Candidate, final: dict, drones: int) -> list[Candidate]:
    """The runners-up, each with why it lost.

    The finalists, the best of each algorithm, the thesis's configurations and a few infeasible extremes.
    """
    out: dict[tuple, Candidate] = {}
    for c in final.values():
        if c.key != winner.key:
            out[c.key] = c
    for c in ev.memo.values():
        if c.origin == "thesis table" and c.key != winner.key:
            out.setdefault(c.key, c)
    infeasible = [c for c in ev.memo.values() if not c.feasible]
    for alg in {c.algorithm for c in infeasible}:  # the largest infeasible I_w per algorithm, as an example
        worst = max((c for c in infeasible if c.algorithm == alg), key=lambda c: (c.i_w, c.h))
        out.setdefault(worst.key, worst)
    w_time = winner.mission_time_s
    for c in out.values():
        if c.status:
            continue
        if not c.feasible:
            c.status, c.why = "infeasible", f"{c.constraint}: {c.reason}" if c.constraint else str(c.reason)
        elif winner.sorties == 1 and not c.fits:
            assert c.flight_time_s is not None and c.path_length_m is not None  # set on every feasible one
            over = []
            if c.flight_time_s > ev.time_limit:
                over.append(f"{c.flight_time_s:.0f} s > {ev.time_limit:.0f} s usable")
            if c.path_length_m > ev.length_limit:
                over.append(f"{c.path_length_m / 1000:.2f} km > {ev.length_limit / 1000:g} km")
            c.status, c.why = "battery", "one charge: " + ", ".join(over)
        else:
            t = c.mission_time_s if c.mission_time_s is not None else c.flight_time_s
            assert t is not None  # a feasible candidate has its flight time (predicted or flown)
            c.status = "longer"
            c.why = (f"{t - w_time:+.0f} s ({100 * (t / w_time - 1):+.1f} %)" if w_time
                     else f"{t:.0f} s")
    order = {"longer": 0, "battery": 1, "refuted": 2, "infeasible": 3}
    return sorted(out.values(), key=lambda c: (order.get(c.status, 9), c.objective(), c.algorithm, c.h, c.i_w))


def _no_configuration(ev: _Evaluator, precision, eps_s, gamma_d, algorithms, h_lo, h_hi, iw_lo, iw_hi
                      ) -> InfeasibleError:
    """Why no configuration of the window works, as one line with the numbers."""
    bits: list[str] = []
    sugg: dict[str, float] = {}
    for alg in algorithms:
        mine = [c for c in ev.memo.values() if c.algorithm == alg]
        best = min(mine, key=lambda c: (c.h, c.i_w))  # lowest and densest: the most favourable corner
        bits.append(f"{alg.upper()} at h = {best.h:g} m, I_w = {best.i_w:g} m: {best.reason}")
        for k, v in best.suggestions.items():
            sugg.setdefault(k, v)
    return InfeasibleError(
        f"No configuration with h in [{h_lo:g}, {h_hi:g}] m and I_w in [{iw_lo:g}, {iw_hi:.3g}] m keeps eps_L = "
        f"{precision:g} m: " + "; ".join(bits), constraint="window", suggestions=sugg)

