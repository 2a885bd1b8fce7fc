"""The classic mobile-anchor trajectories of Sec. 2.2.1 (Fig. 2.4) as registered planners, and RF.

Static paths over Q = [0, Q_x] x [0, Q_y], flown at altitude h, with a ranging waypoint (beacon)
every ``beacon_interval`` metres of arc along the survey part of the path (the flight back to the
start is not surveyed but counts in the length, as in OMNI and DIR):

* ``scan`` -- SCAN [35]: vertical lines over the full height Q_y, evenly spread across Q_x at
  spacing Q_x / K <= the resolution (K = ceil(Q_x / resolution)), joined by horizontal
  segments on the border (Fig. 2.4a);
* ``double-scan`` -- DOUBLESCAN [35]: SCAN along y, then SCAN along x (Fig. 2.4b);
* ``hilbert`` -- a level-n HILBERT curve [35]: 4^n cells, n = ceil(log2(max(Q_x, Q_y) / resolution)),
  the cell centres joined in Hilbert order by 4^n - 1 segments of one cell side (Fig. 2.4c);
* ``s-curves`` -- S-CURVES [36]: SCAN whose lines are chains of semicircles bulging alternately
  left and right of the line (radius at most a quarter of the spacing) (Fig. 2.4d);
* ``lmat`` -- LMAT [38]: rows of equilateral triangles of side s flown as zigzags, so that the
  turning points form a triangular lattice (Fig. 2.4f);
* ``random-waypoint`` -- the random waypoint mobility model [27]: ``legs`` straight legs between
  uniform random points of Q, seeded;
* ``rf`` -- the range-free chord method of Ssu et al. [29] on a drone (Sec. 7.5): a random-waypoint
  envelope path whose prefix the drone flies until every node has localized itself
  (:mod:`skyloc.mission.rf`); its length is only known after the mission.

None of these plans promises a precision: their :class:`~skyloc.planning.plan.Guarantee` is empty
(docs/decisions/baselines.md says why not even LMAT's triangles give one under the ch. 3 model).
The range-based ones are simulated by the generic least-squares mission
(:func:`skyloc.mission.least_squares.simulate_least_squares`), RF by its chord protocol.

The resolution defaults derive from the ground reach rho = sqrt(r^2 - h^2) (Eq. 4.1's d_max):
spacing rho / 2 (every point then has two scan lines within 3/4 rho), Hilbert cells of side at most
rho / 2, LMAT triangles of side rho (circumradius rho / sqrt 3: each node hears the three vertices
of its triangle), and enough random legs for about six expected passes within reach of a point.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._compat import moved
from ..exceptions import ParameterError
from .contract import Param
from .plan import Guarantee, Plan, polyline_length

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = [
    "sample_polyline", "PolylineArc", "points_at_arclength", "beacon_count", "scan_vertices", "double_scan_vertices",
    "hilbert_order", "hilbert_cells", "hilbert_vertices", "s_curve_vertices", "lmat_vertices",
    "random_waypoint_vertices",
    "plan_scan", "plan_double_scan", "plan_hilbert", "plan_s_curves", "plan_lmat",
    "plan_random_waypoint", "plan_rf", "baseline_summary", "MEAN_LEG_FACTOR",
]

#: Mean distance of two independent uniform points of the unit square (Ghosh 1951); used as the
#: mean leg length sqrt(Q_x Q_y) * 0.5214 of a random-waypoint path (exact for squares).
MEAN_LEG_FACTOR = 0.5214054331647207

#: Refuse plans with more ranging waypoints than this (memory: 16 bytes each, plus the mission).
MAX_WAYPOINTS = 20_000_000

#: Vertices per semicircle of an S-curve (the arc is flown as this regular polygon).
ARC_SEGMENTS = 32


# ---------------------------------------------------------------------------------------------
# Geometry of the trajectories (survey part, without the flight back to the start)
# ---------------------------------------------------------------------------------------------

def _dedupe(v: ArrayLike) -> np.ndarray:
    """Drop consecutive repeated vertices (zero-length segments)."""
    v = np.asarray(v, float).reshape(-1, 2)
    if len(v) < 2:
        return v
    keep = np.concatenate([[True], np.hypot(*np.diff(v, axis=0).T) > 0])
    return v[keep]


class PolylineArc:
    """A polyline parametrized by arc length: :meth:`at` maps distances flown to points."""

    def __init__(self, vertices: ArrayLike) -> None:
        self.vertices = _dedupe(vertices)
        self.segments = np.diff(self.vertices, axis=0)
        self.cum = np.concatenate([[0.0], np.cumsum(np.hypot(self.segments[:, 0], self.segments[:, 1]))])
        self.length = float(self.cum[-1])

    def at(self, s: ArrayLike) -> np.ndarray:
        """Points at arc lengths ``s`` (m, from the first vertex; clipped to the ends), shape (..., 2)."""
        s = np.asarray(s, float)
        v, seg, cum = self.vertices, self.segments, self.cum
        if len(seg) == 0:
            return np.broadcast_to(v[0], (*s.shape, 2)).copy()
        j = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        t = np.clip((s - cum[j]) / (cum[j + 1] - cum[j]), 0.0, 1.0)
        return v[j] + t[..., None] * seg[j]


def points_at_arclength(vertices: ArrayLike, s: ArrayLike) -> np.ndarray:
    """Points of a polyline at arc lengths ``s`` (m, from its first vertex; clipped to the ends)."""
    return PolylineArc(vertices).at(s)


def beacon_count(vertices: ArrayLike, interval: float) -> int:
    """Number of points every ``interval`` m of arc along a polyline, its first vertex included."""
    return int(math.floor(polyline_length(_dedupe(vertices)) / interval + 1e-9)) + 1


def sample_polyline(vertices: ArrayLike, interval: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``interval`` metres of arc along a polyline, starting at its first vertex.

    Returns ``(points (m, 2), arclength (m,))`` with arclength k * interval, k = 0..floor(L / interval).
    """
    s = np.arange(beacon_count(vertices, interval)) * float(interval)
    return points_at_arclength(vertices, s), s


def _lines(extent: float, resolution: float) -> np.ndarray:
    """K = ceil(extent / resolution) line positions (k + 1/2) extent / K (spacing <= resolution)."""
    k = max(1, math.ceil(extent / resolution - 1e-12))
    return (np.arange(k) + 0.5) * (extent / k)


def scan_vertices(qx: float, qy: float, spacing: float) -> np.ndarray:
    """SCAN [35] (Fig. 2.4a): vertical lines over [0, Q_y] at x_k = (k + 1/2) Q_x / K.

    The lines are flown alternately up and down and joined along the border; starts at (x_0, 0).

    Survey length K Q_y + (K - 1) Q_x / K.
    """
    xs = _lines(qx, spacing)
    out = []
    for k, x in enumerate(xs):
        ys = (0.0, qy) if k % 2 == 0 else (qy, 0.0)
        out += [(x, ys[0]), (x, ys[1])]
    return np.array(out)


def double_scan_vertices(qx: float, qy: float, spacing: float) -> np.ndarray:
    """DOUBLESCAN [35] (Fig. 2.4b): SCAN along y, then SCAN along x.

    The second sweep starts at the corner of Q nearest to where the first one ended (the
    top-right or bottom-right one), lines at y_k = (k + 1/2) Q_y / K' over [0, Q_x], the first
    one flown from x = Q_x to 0.
    """
    v = scan_vertices(qx, qy, spacing)
    ys = _lines(qy, spacing)
    if v[-1, 1] > 0:  # the vertical sweep ended on the top border: sweep the rows top-down
        ys = ys[::-1]
    out = []
    for k, y in enumerate(ys):
        xs = (qx, 0.0) if k % 2 == 0 else (0.0, qx)
        out += [(xs[0], y), (xs[1], y)]
    return np.concatenate([v, np.array(out)])


def hilbert_order(qx: float, qy: float, resolution: float) -> int:
    """Smallest level n >= 1 whose cells have sides at most ``resolution``: ceil(log2(max(Q) / res))."""
    return max(1, math.ceil(math.log2(max(qx, qy) / resolution) - 1e-12))


def hilbert_cells(order: int) -> np.ndarray:
    """Integer cells (i, j) of the level-``order`` Hilbert curve in curve order, shape (4^n, 2).

    The classic iterative index-to-cell conversion (rotate and flip each quadrant), vectorized
    over all indices; hand-written because it is a dozen integer operations and no maintained
    library offers a vectorized version. Starts at (0, 0) and ends at (2^n - 1, 0); consecutive
    cells are grid neighbours (checked in the tests).
    """
    side = 1 << order
    d = np.arange(side * side, dtype=np.int64)
    x = np.zeros_like(d)
    y = np.zeros_like(d)
    t = d.copy()
    s = 1
    while s < side:
        rx = 1 & (t // 2)
        ry = 1 & (t ^ rx)
        # rotate the quadrant when ry == 0
        flip = (ry == 0) & (rx == 1)
        x = np.where(flip, s - 1 - x, x)
        y = np.where(flip, s - 1 - y, y)
        swap = ry == 0
        x, y = np.where(swap, y, x), np.where(swap, x, y)
        x = x + s * rx
        y = y + s * ry
        t = t // 4
        s *= 2
    return np.column_stack([x, y])


def hilbert_vertices(qx: float, qy: float, order: int) -> np.ndarray:
    """Centres of the 4^n cells of side (Q_x / 2^n, Q_y / 2^n), in Hilbert order (Fig. 2.4c)."""
    side = 1 << order
    c = hilbert_cells(order).astype(float)
    return (c + 0.5) * np.array([qx / side, qy / side])


def s_curve_vertices(qx: float, qy: float, spacing: float, arc_segments: int = ARC_SEGMENTS) -> np.ndarray:
    """S-CURVES [36] (Fig. 2.4d): SCAN's lines replaced by chains of m semicircles.

    The semicircles have radius a = Q_y / (2 m) <= s / 4 (s = Q_x / K the line spacing), are
    centred on the line at y = a, 3a, ..., bulge alternately right and left; each arc is a
    regular polygon of ``arc_segments`` sides.

    Each line's chain has arc length m pi a = pi Q_y / 2 (as polygon: 2 m a N sin(pi / 2N)).
    """
    xs = _lines(qx, spacing)
    s = qx / len(xs)
    m = max(1, math.ceil(qy / (2.0 * (s / 4.0)) - 1e-12))
    a = qy / (2.0 * m)
    phi = np.linspace(0.0, math.pi, arc_segments + 1)
    out = []
    for k, x in enumerate(xs):
        pts = []
        for i in range(m):
            cy = (2 * i + 1) * a
            side = 1.0 if i % 2 == 0 else -1.0  # bulge right, then left: an S
            # from (x, cy - a) to (x, cy + a) around (x, cy)
            arc = np.column_stack([x + side * a * np.sin(phi), cy - a * np.cos(phi)])
            pts.append(arc if i == 0 else arc[1:])
        line = np.concatenate(pts)
        if k % 2 == 1:
            line = line[::-1]
        out.append(line)
    return np.concatenate(out)


def lmat_vertices(qx: float, qy: float, side: float) -> np.ndarray:
    """LMAT [38] (Fig. 2.4f): a triangular lattice of side s flown row by row as zigzags.

    Rows of height t = s sqrt(3) / 2, J = ceil(Q_y / t) of them, centred on Q; each row is M
    zigzag segments of length s (M the smallest odd number with M s / 2 >= Q_x, centred on Q),
    alternating between the row's bottom and top lines, so a row ends on the next row's bottom
    line and consecutive rows share their turning points: every turning point is a lattice
    vertex and every zigzag triangle is equilateral. Survey length J M s.
    """
    t = side * math.sqrt(3.0) / 2.0
    rows = max(1, math.ceil(qy / t - 1e-12))
    m = math.ceil(2.0 * qx / side - 1e-12)
    m = max(1, m if m % 2 == 1 else m + 1)
    x0 = (qx - m * side / 2.0) / 2.0
    y0 = (qy - rows * t) / 2.0
    out = [(x0, y0)]
    for j in range(rows):
        for i in range(1, m + 1):
            # going right on even rows, left on odd rows; odd steps go up to the row's top line
            x = x0 + (i if j % 2 == 0 else m - i) * side / 2.0
            y = y0 + (j + i % 2) * t
            out.append((x, y))
        # M odd: the row ends on its top line, which is the next row's bottom line
    return np.array(out)


def random_waypoint_vertices(qx: float, qy: float, legs: int, rng: np.random.Generator,
                             start: ArrayLike | None = None) -> np.ndarray:
    """Random waypoint path [27]: ``start``, then ``legs`` uniform random destinations of Q.

    ``start`` defaults to a uniform point of Q; the legs are flown in straight lines (no pause:
    a drone ranges on the fly).
    """
    first = rng.random((1, 2)) * (qx, qy) if start is None else np.asarray(start, float).reshape(1, 2)
    return np.concatenate([first, rng.random((int(legs), 2)) * (qx, qy)])


# ---------------------------------------------------------------------------------------------
# Plans
# ---------------------------------------------------------------------------------------------

def _rho(scenario) -> float:
    """Ground reach sqrt(r^2 - h^2) of the nominal drone (Eq. 4.1's d_max)."""
    return math.sqrt(scenario.radio.r ** 2 - scenario.drone.h ** 2)


def _area(scenario: Scenario) -> tuple[float, float]:
    return float(scenario.area.qx), float(scenario.area.qy)


def _check_resolution(value: float, limit: float, option: str, what: str) -> float:
    if not (value > 0 and math.isfinite(value)):
        raise ParameterError(f"{option} must be > 0 m. Got {value!r}.")
    if value > limit:
        raise ParameterError(f"{option} {value:g} m is larger than the area ({what} {limit:g} m); "
                             f"use at most {limit:g} m.")
    return float(value)


def _make_plan(name: str, scenario, survey: np.ndarray, beacon_interval: float, params: dict,
               waypoints: str = "beacons") -> Plan:
    """Plan of a survey polyline, closed back to the start.

    ``waypoints="beacons"``: the ranging waypoints every ``beacon_interval`` m of arc;
    ``"vertices"`` (RF): the turning points, the beacons being generated along the path by the
    mission.
    """
    from ..field.route import hover_params  # on use: field/ pulls geodesy and the exporters

    if not (beacon_interval > 0 and math.isfinite(beacon_interval)):
        raise ParameterError(f"--beacon-interval must be > 0 m. Got {beacon_interval!r}.")
    survey = _dedupe(survey)
    length = polyline_length(survey)
    count = beacon_count(survey, beacon_interval)
    if count < 3:
        raise ParameterError(f"--beacon-interval {beacon_interval:g} m leaves {count} waypoint(s) on a "
                             f"{length:.1f} m path; use at most {length / 2:.4g} m.")
    if count > MAX_WAYPOINTS and waypoints == "beacons":
        raise ParameterError(f"--beacon-interval {beacon_interval:g} m makes {count} waypoints on a "
                             f"{length / 1000:.1f} km path; use at least {length / MAX_WAYPOINTS:.3g} m.")
    wps = sample_polyline(survey, beacon_interval)[0] if waypoints == "beacons" else survey
    poly = np.concatenate([survey, survey[:1]])
    m = len(wps)
    qx, qy = _area(scenario)
    full = {"area": [qx, qy], "r": scenario.radio.r, "eps_s": scenario.radio.eps_s, "h": scenario.drone.h,
            "beacon_interval": float(beacon_interval), "survey_length": length, "beacons": count,
            "waypoints_are": waypoints, **hover_params(), **params}  # ranged on the fly: no hover
    return Plan(name, wps, np.full(m, -1), np.full(m, -1), poly, scenario.drone.h, Guarantee(), full)


def plan_scan(scenario: Scenario, spacing: float | None = None, beacon_interval: float = 2.0) -> Plan:
    """SCAN [35] plan (Fig. 2.4a); ``spacing`` defaults to rho / 2. No guarantee."""
    qx, qy = _area(scenario)
    s = _rho(scenario) / 2.0 if spacing is None else _check_resolution(spacing, qx, "--spacing", "Q_x =")
    s = min(s, qx)
    v = scan_vertices(qx, qy, s)
    return _make_plan("scan", scenario, v, beacon_interval,
                      {"spacing": s, "lines": int(len(_lines(qx, s))), "line_spacing": qx / len(_lines(qx, s))})


def plan_double_scan(scenario: Scenario, spacing: float | None = None, beacon_interval: float = 2.0) -> Plan:
    """DOUBLESCAN [35] plan (Fig. 2.4b); ``spacing`` defaults to rho / 2. No guarantee."""
    qx, qy = _area(scenario)
    lim = min(qx, qy)
    s = _rho(scenario) / 2.0 if spacing is None else _check_resolution(spacing, lim, "--spacing", "smaller side")
    s = min(s, lim)
    v = double_scan_vertices(qx, qy, s)
    return _make_plan("double-scan", scenario, v, beacon_interval,
                      {"spacing": s, "lines": int(len(_lines(qx, s))), "rows": int(len(_lines(qy, s)))})


def plan_hilbert(scenario: Scenario, resolution: float | None = None, beacon_interval: float = 2.0) -> Plan:
    """HILBERT [35] plan (Fig. 2.4c); no guarantee.

    The level n is the smallest whose cells have sides <= ``resolution`` (default rho / 2).
    """
    qx, qy = _area(scenario)
    lim = max(qx, qy)
    res = _rho(scenario) / 2.0 if resolution is None else _check_resolution(resolution, lim, "--resolution",
                                                                             "larger side")
    res = min(res, lim)
    n = hilbert_order(qx, qy, res)
    if 4 ** n > MAX_WAYPOINTS:
        raise ParameterError(f"--resolution {res:g} m needs a level-{n} Hilbert curve (4^{n} cells); "
                             "use a coarser resolution.")
    v = hilbert_vertices(qx, qy, n)
    return _make_plan("hilbert", scenario, v, beacon_interval,
                      {"resolution": res, "order": n, "cell": [qx / 2 ** n, qy / 2 ** n]})


def plan_s_curves(scenario: Scenario, spacing: float | None = None, beacon_interval: float = 2.0) -> Plan:
    """S-CURVES [36] plan (Fig. 2.4d); ``spacing`` defaults to rho / 2. No guarantee."""
    qx, qy = _area(scenario)
    s = _rho(scenario) / 2.0 if spacing is None else _check_resolution(spacing, qx, "--spacing", "Q_x =")
    s = min(s, qx)
    v = s_curve_vertices(qx, qy, s)
    k = len(_lines(qx, s))
    m = max(1, math.ceil(qy / (2.0 * (qx / k / 4.0)) - 1e-12))
    return _make_plan("s-curves", scenario, v, beacon_interval,
                      {"spacing": s, "lines": k, "semicircles_per_line": m, "radius": qy / (2.0 * m),
                       "arc_segments": ARC_SEGMENTS})


def plan_lmat(scenario: Scenario, side: float | None = None, beacon_interval: float = 2.0) -> Plan:
    """LMAT [38] plan (Fig. 2.4f); triangle ``side`` defaults to rho. No guarantee."""
    qx, qy = _area(scenario)
    lim = max(qx, qy)
    s = _rho(scenario) if side is None else _check_resolution(side, lim, "--side", "larger side")
    s = min(s, lim)
    v = lmat_vertices(qx, qy, s)
    return _make_plan("lmat", scenario, v, beacon_interval,
                      {"side": s, "rows": max(1, math.ceil(qy / (s * math.sqrt(3) / 2) - 1e-12)),
                       "lattice_vertices": v.tolist() if len(v) <= 2000 else None})


def default_legs(scenario) -> int:
    """Legs for about six expected passes within reach of a point.

    L = 3 Q_x Q_y / rho (a pass sweeps a band of width 2 rho), divided by the mean leg length.
    """
    qx, qy = _area(scenario)
    mean_leg = MEAN_LEG_FACTOR * math.sqrt(qx * qy)
    return max(3, math.ceil(3.0 * qx * qy / (_rho(scenario) * mean_leg)))


def plan_random_waypoint(scenario: Scenario, legs: int | None = None, beacon_interval: float = 2.0,
                         seed: int = 0) -> Plan:
    """Random waypoint plan [27]: ``legs`` legs (default :func:`default_legs`), seeded. No guarantee."""
    from ..seeding import as_generator

    qx, qy = _area(scenario)
    n = default_legs(scenario) if legs is None else int(legs)
    v = random_waypoint_vertices(qx, qy, n, as_generator(seed))
    return _make_plan("random-waypoint", scenario, v, beacon_interval, {"legs": n, "seed": int(seed)})


def plan_rf(scenario: Scenario, beacon_interval: float = 1.0, max_legs: int = 10000, min_chord: float | None = None,
            min_angle: float = math.radians(15.0), seed: int = 0) -> Plan:
    """The envelope of an RF mission (Sec. 7.5): a random-waypoint path of ``max_legs`` legs.

    ``max_legs`` is the step limit; a beacon is sent every ``beacon_interval`` m (b_i in {1, 2} m
    in the thesis); the drone flies its prefix until every node is localized (:func:`skyloc.mission.rf.simulate_rf`).
    The plan's waypoints are the random waypoints (turning points); the beacons along the path are
    generated by the mission, so a long envelope costs no memory.

    ``min_chord`` (m) defaults to the printed "minimum chord length r" (= the range r); it must
    be below the diameter 2 rho of a node's hearing circle. ``min_angle`` (rad) is the smallest
    angle between the two chords (15 degrees). No guarantee (Sec. 7.5: RF promises no precision).
    """
    from ..seeding import as_generator

    rho = _rho(scenario)
    chord = float(scenario.radio.r) if min_chord is None else float(min_chord)
    if not (0 <= chord < 2 * rho):
        raise ParameterError(f"--min-chord {chord:g} m must be >= 0 and below the diameter {2 * rho:.2f} m of "
                             f"the hearing circle (2 sqrt(r^2 - h^2)); lower it.")
    if not (0 < min_angle <= math.pi / 2):
        raise ParameterError(f"--min-angle {math.degrees(min_angle):g} deg must be in (0, 90] deg.")
    qx, qy = _area(scenario)
    v = random_waypoint_vertices(qx, qy, int(max_legs), as_generator(seed))
    return _make_plan("rf", scenario, v, beacon_interval,
                      {"legs": int(max_legs), "seed": int(seed), "min_chord": chord, "min_angle": float(min_angle),
                       "min_chord_rule": "r (as printed)" if min_chord is None else "given"},
                      waypoints="vertices")


def baseline_summary(plan: Plan) -> dict[str, Any]:
    """JSON summary of a baseline plan: its resolution, beacon interval and lengths (no guarantee)."""
    p = plan.params
    out = {"algorithm": plan.algorithm, "path_length_m": plan.length, "n_waypoints": plan.n_waypoints,
           "survey_length_m": p["survey_length"], "return_length_m": plan.length - p["survey_length"],
           "beacon_interval": p["beacon_interval"], "h": plan.altitude, "r": p["r"], "guarantee": None}
    out["beacons"] = p.get("beacons", plan.n_waypoints)
    for k in ("spacing", "lines", "rows", "line_spacing", "resolution", "order", "cell", "side",
              "semicircles_per_line", "radius", "legs", "seed", "min_chord", "min_angle"):
        if k in p:
            out[k] = p[k]
    if "min_angle" in p:
        out["min_angle_deg"] = math.degrees(p["min_angle"])
    if plan.algorithm == "rf":  # RF flies a prefix of this path: its length is known after the mission
        out["path_is_envelope"] = True
    return out


# ---------------------------------------------------------------------------------------------
# Registry entries
# ---------------------------------------------------------------------------------------------

BEACON_INTERVAL = Param("beacon_interval", "--beacon-interval", float, 2.0,
                        "Distance between ranging waypoints along the path (m).", "m", gt=0)
SPACING = Param("spacing", "--spacing", float, None,
                "Distance between consecutive scan lines (m); default sqrt(r^2 - h^2) / 2.", "m", gt=0)
RESOLUTION = Param("resolution", "--resolution", float, None,
                   "Largest Hilbert cell side (m): the order is the smallest reaching it; default sqrt(r^2 - h^2) / 2.",
                   "m", gt=0)
SIDE = Param("side", "--side", float, None, "Side of the LMAT triangles (m); default sqrt(r^2 - h^2).", "m", gt=0)
LEGS = Param("legs", "--legs", int, None,
             "Random legs of the path; default: about six expected passes within reach of each point.", ge=1,
             soft_max=1e6)
RF_BEACON = Param("beacon_interval", "--beacon-interval", float, 1.0,
                  "RF beacon interval b_i (m); the thesis uses 1 and 2.", "m", gt=0)
MAX_LEGS = Param("max_legs", "--max-legs", int, 10000,
                 "Step limit of RF: random legs flown at most before giving up.", ge=2, soft_max=1e6)
MIN_CHORD = Param("min_chord", "--min-chord", float, None,
                  "Shortest chord a node uses (m); default r, as printed in Sec. 7.5.", "m", ge=0)
MIN_ANGLE = Param("min_angle", "--min-angle", float, 15.0, "Smallest angle between the two chords (deg).",
                  "deg", gt=0, le=90, to_si=math.radians)

LS_PARAMS = (Param("d_min", "--d-min", float, None,
                   "Use only ranges from waypoints at ground distance >= d_min (m); default all.", "m", ge=0),)


# the registry entries of these planners are the application layer's: skyloc.workflows.baselines
__getattr__ = moved("skyloc.workflows.baselines", ["BASELINES"])
