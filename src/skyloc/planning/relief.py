"""Plans over relief: the relative heights a plan's waypoints see and the designs that absorb them (issue 26).

**Why relief changes the guarantee (ch. 3).** The drone at W (AMSL altitude z_W) ranges a node P
whose antenna is at g(P) + a (ground height g from the DEM, antenna height a in [a_lo, a_hi]).
Everything in Eqs. (3.1)-(3.7) is stated for the *relative height* h = z_W - g(P) - a: the drone
converts s' to the ground distance sqrt(s'^2 - h^2) (Sec. 3.2) with the h it believes,

    h^ = z_W - DEM(P^) - a_nom,        a_nom = (a_lo + a_hi) / 2,

and the error of that belief acts exactly like the altitude error gamma_h of Eq. (3.5):

    |h^ - h| <= gamma_h + dem_accuracy + (a_hi - a_lo)/2 + s_max * eps_L =: gamma_v

(drone altitude error; the DEM's error; the antenna spread; the DEM's slope s_max times the
horizontal error of the estimate P^ at which the DEM is read, at most eps_L once localized --
the iteration of :func:`skyloc.field.terrain_localize.localize_on_dem`). Theorem 1 (Eq. 3.6) is
increasing in h, E_d = gamma_d + (h/d) gamma_v + eps_s sqrt(1 + h^2/d^2), and so is the worst-case
d_max = sqrt(r^2 - (h + gamma_v)^2) - gamma_d (Eq. 4.1). Hence the design of Eq. (4.4) (OMNI,
Theorem 4) or Eq. (7.2) (DIR, Theorem 8) made with

    h_design = the WORST |relative height| over every waypoint's reach (the ground within the
               design's d_max + gamma_d, where Theorems 3 and 6 put the measurements used),
    gamma_h  = gamma_v,

keeps eps_L for every node of the field (Eq. 3.9 with the E_d of every measurement the protocol
uses at most E_d(d_min, h_design)). A node that relief brings into range *beyond* d_max (DIR may
use it) is in slant range, so its h/d <= sqrt(r^2 - d^2)/d <= (h_design + gamma_v)/d_max, within
h_design/d_min whenever d_min (h_design + gamma_v) <= h_design d_max (checked by
:func:`check_terrain_plan`). The OMNI/DIR core is called unchanged with those two numbers
(:func:`plan_on_terrain`); its tessellation is horizontal geometry and does not see heights.

Two flights:

* ``"amsl"`` -- one constant AMSL altitude z = max ground under the route + h (the clearance h
  holds everywhere on the route); h_design = z - min ground over the reaches - a_lo;
* ``"follow"`` -- terrain following: each waypoint (and each vertex of the densified route) at
  DEM + h, lifted where a straight leg would dip below the clearance (:func:`follow_profile`);
  h_design = max over waypoints of (z_i - min ground in its reach - a_lo), and of
  (max ground in its reach + a_hi - z_i) for a node above the drone. The climb and descent rates
  are respected by slowing down where the route is steeper than they allow (flight time).

Both iterate: the plan's extent depends on the design (d_max), the relief over it on the plan; the
design h only grows, and the loop stops when the plan's own worst relative height is within it.
Relief no design absorbs is refused with the numbers (:class:`~skyloc.exceptions.InfeasibleError`).

:func:`check_terrain_plan` re-checks the guarantee independently on sample nodes over the DEM
(as :mod:`~skyloc.planning.coverage` does on the flat area): every waypoint within d_max of a
sample node P has its relative height within h_design and the node in slant range of the actual
drone, and the route keeps its clearance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from ..exceptions import InfeasibleError, ParameterError
from ..field.polyline import arc_positions, densify
from ..scenario import Drone, Scenario
from .contract import CheckResult
from .plan import Plan

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..field.terrain import Ground

__all__ = ["NodeAntenna", "Relief", "TerrainPlan", "reach_extremes", "relief_of", "vertical_uncertainty",
           "plan_on_terrain", "check_terrain_plan", "densify", "terrain_flight_time", "MODES", "arc_positions",
           "follow_profile", "path_length_3d", "MODE_CHOICES", "plan_on_terrain_auto", "terrain_plan_from_saved"]

MODES = ("amsl", "follow")
#: ``--terrain-mode`` choices: a flight, or ``auto`` (the feasible one with the shorter flight time)
MODE_CHOICES = (*MODES, "auto")


@dataclass(frozen=True)
class NodeAntenna:
    """Height range (m) of the nodes' antennas above the local ground; the drone assumes the middle."""

    lo: float = 0.0
    hi: float = 0.0

    def __post_init__(self) -> None:
        if not (0.0 <= self.lo <= self.hi and math.isfinite(self.hi)):
            raise ParameterError(
                f"The node antenna height range must be 0 <= lo <= hi, got [{self.lo:g}, {self.hi:g}].")

    @property
    def nominal(self) -> float:
        """The height the drone assumes: the middle of the range."""
        return 0.5 * (self.lo + self.hi)


def vertical_uncertainty(gamma_h: float, dem_accuracy: float, antenna: NodeAntenna, slope: float,
                         precision: float) -> float:
    """gamma_v = gamma_h + dem_accuracy + (a_hi - a_lo)/2 + s_max eps_L: the bound on |h^ - h| (module doc).

    It enters Theorem 1 (Eq. 3.6) in place of gamma_h: the altitude term (h/d) gamma_h of Eq. (3.5)
    is the effect of any error in the height the drone subtracts, whatever its cause.
    """
    return float(gamma_h + dem_accuracy + 0.5 * (antenna.hi - antenna.lo) + slope * precision)


def _grid(ground, lo: np.ndarray, hi: np.ndarray, step: float):
    nx = int(math.ceil((hi[0] - lo[0]) / step)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / step)) + 1
    xs, ys = lo[0] + step * np.arange(nx), lo[1] + step * np.arange(ny)
    X, Y = np.meshgrid(xs, ys)
    g = ground.height(np.stack([X, Y], axis=-1))
    return xs, ys, g


def _step(ground, step: float | None) -> float:
    if step is not None:
        return float(step)
    return float(min(max(ground.pixel_m / 2.0, 1.0), 5.0))


def reach_extremes(ground: Ground, xy: ArrayLike, radius: float, step: float | None = None
                   ) -> tuple[np.ndarray, np.ndarray, float]:
    """Smallest and largest ground height within ``radius`` of each point ``xy`` (n, 2), and s_max.

    On a grid of spacing ``step`` (default half the DEM's pixel, in [1, 5] m) over the points'
    box +- radius: a disc-shaped minimum/maximum filter of radius ``radius + step`` (every point of
    the disc is within step/sqrt(2) of a grid node inside the enlarged disc), read at the nearest
    grid node, then widened by s_max step / sqrt(2) (s_max the largest slope of the grid) for the
    ground between grid nodes. Flat ground: the constant, slope 0.
    """
    p = np.asarray(xy, float).reshape(-1, 2)
    if ground.flat:
        g = ground.height(p)
        return g, g, 0.0
    step = _step(ground, step)
    lo, hi = p.min(axis=0) - radius - 2 * step, p.max(axis=0) + radius + 2 * step
    xs, ys, g = _grid(ground, lo, hi, step)
    gy, gx = np.gradient(g, step)
    slope = float(np.hypot(gx, gy).max())
    gmin = _disc_filter(g, (radius + step) / step, ndimage.minimum_filter1d, np.minimum)
    gmax = _disc_filter(g, (radius + step) / step, ndimage.maximum_filter1d, np.maximum)
    ix = np.clip(np.rint((p[:, 0] - xs[0]) / step).astype(int), 0, len(xs) - 1)
    iy = np.clip(np.rint((p[:, 1] - ys[0]) / step).astype(int), 0, len(ys) - 1)
    pad = slope * step / math.sqrt(2.0)
    return gmin[iy, ix] - pad, gmax[iy, ix] + pad, slope


def _disc_filter(g: np.ndarray, k: float, filt1d, combine) -> np.ndarray:
    """Min (or max) of ``g`` over the disc of radius ``k`` cells around each cell, edges clamped.

    The disc is the union of its rows: row offset dy holds the cells |dx| <= sqrt(k^2 - dy^2), a 1-D
    filter (scipy's, linear in the row length) shifted by dy. Equal to ``ndimage.minimum_filter``
    with the disc footprint (tested), at the cost of 2k + 1 one-dimensional passes instead of k^2 per cell.
    """
    kk = int(math.floor(k))
    ny = g.shape[0]
    out = None
    for dy in range(-kk, kk + 1):
        w = int(math.floor(math.sqrt(max(k * k - dy * dy, 0.0))))
        row = filt1d(g, size=2 * w + 1, axis=1, mode="nearest")
        src = np.clip(np.arange(ny) + dy, 0, ny - 1)
        part = row[src]
        out = part if out is None else combine(out, part)
    if out is None:   # never: the window has at least its centre row
        raise ValueError("an empty filter window")
    return out


@dataclass(frozen=True)
class Relief:
    """Relative heights over each waypoint's reach: h_lo (n,), h_hi (n,) (m; negative = node above drone)."""

    h_lo: np.ndarray
    h_hi: np.ndarray
    slope: float
    radius: float

    @property
    def worst(self) -> float:
        """The largest |relative height|: the h of the design (module doc)."""
        return float(max(self.h_hi.max(), -self.h_lo.min()))

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the range of relative heights, the worst, the DEM's largest slope, the reach."""
        return {"relative_height_min_m": float(self.h_lo.min()), "relative_height_max_m": float(self.h_hi.max()),
                "worst_relative_height_m": self.worst, "max_slope": self.slope, "reach_m": self.radius}


def relief_of(xy: ArrayLike, z: ArrayLike, ground: Ground, radius: float, antenna: NodeAntenna = NodeAntenna(),
              step: float | None = None) -> Relief:
    """Relative heights z_i - g - a over the disc of ``radius`` around each waypoint (``z`` AMSL)."""
    gmin, gmax, slope = reach_extremes(ground, xy, radius, step)
    z = np.asarray(z, float)
    return Relief(z - gmax - antenna.hi, z - gmin - antenna.lo, slope, float(radius))


@dataclass(frozen=True, eq=False)
class TerrainPlan:
    """A core plan (OMNI/DIR, unchanged) flown over relief: AMSL altitudes and the design's heights.

    ``plan.altitude`` is the design's h (the worst relative height); ``z`` (n,) the AMSL altitude
    of each waypoint; ``route_xy``/``route_z`` the densified route flown (start to start).
    """

    plan: Plan
    mode: str
    clearance: float
    z: np.ndarray
    route_xy: np.ndarray
    route_z: np.ndarray
    relief: Relief
    gamma_v: float
    dem_accuracy: float
    antenna: NodeAntenna
    terrain: str
    home_ground: float
    extra: dict = field(default_factory=dict)

    @property
    def h_design(self) -> float:
        """The h the core was designed with: the worst relative height (module doc)."""
        return self.plan.altitude

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``terrain`` is the ground's statement, :data:`~skyloc.field.terrain.FLAT_STATEMENT` if flat)."""
        return {"mode": self.mode, "clearance_m": self.clearance, "h_design_m": self.h_design,
                "gamma_v_m": self.gamma_v, "dem_accuracy_m": self.dem_accuracy,
                "antenna_height_m": [self.antenna.lo, self.antenna.hi], "terrain": self.terrain,
                "altitude_amsl_min_m": float(self.route_z.min()), "altitude_amsl_max_m": float(self.route_z.max()),
                **self.relief.to_dict(), "precision": self.plan.guarantee.precision,
                "d_min": self.plan.guarantee.d_min, "d_max": self.plan.guarantee.d_max,
                "path_length_m": self.plan.length, "path_length_3d_m": path_length_3d(self)}


def path_length_3d(tp: TerrainPlan) -> float:
    """Length of the flown route counting the climbs and descents (m)."""
    d = np.diff(np.column_stack([tp.route_xy, tp.route_z]), axis=0)
    return float(np.sqrt((d ** 2).sum(axis=1)).sum())


def _core(algorithm: str, scenario: Scenario, precision: float, i_w: float) -> Plan:
    from .dir import plan_dir
    from .omni import plan_omni

    if algorithm == "omni":
        return plan_omni(scenario, precision, i_w)
    if algorithm == "dir":
        return plan_dir(scenario, precision, i_w)
    raise ParameterError(f"Terrain designs exist for omni and dir, not {algorithm!r}.")


def follow_profile(route_xy: ArrayLike, ground: Ground, clearance: float, samples: int = 8) -> np.ndarray:
    """AMSL altitudes of the route's vertices for terrain following: ground + clearance, lifted.

    Lifted so that the straight legs (altitude linear between vertices, as autopilots fly) keep
    the clearance at ``samples`` points per leg: each leg's shortfall lifts both its ends.
    """
    xy = np.asarray(route_xy, float)
    z = ground.height(xy) + clearance
    t = np.linspace(0.0, 1.0, samples + 1)[1:-1, None, None]
    mid = xy[:-1] + t * (xy[1:] - xy[:-1])
    need = ground.height(mid) + clearance - (z[:-1] + t[..., 0] * (z[1:] - z[:-1]))
    lift = np.maximum(need.max(axis=0), 0.0)
    up = np.zeros_like(z)
    np.maximum.at(up, np.arange(len(lift)), lift)
    np.maximum.at(up, np.arange(1, len(lift) + 1), lift)
    return z + up


def _flight(plan: Plan, ground, mode: str, clearance: float, step: float):
    route = densify(plan.polyline, step)
    if mode == "amsl":
        # the highest ground under the route, on a 4x finer sampling than the route's vertices
        top = float(max(ground.height(densify(plan.polyline, step / 4)).max(), ground.height(plan.waypoints).max()))
        return np.full(plan.n_waypoints, top + clearance), route, np.full(len(route), top + clearance)
    rz = follow_profile(route, ground, clearance)
    s_route = arc_positions(route, route)
    return np.interp(arc_positions(plan.polyline, plan.waypoints), s_route, rz), route, rz


def plan_on_terrain(algorithm: str, scenario: Scenario, precision: float, i_w: float, ground: Ground,
                    mode: str = "follow", antenna: NodeAntenna = NodeAntenna(), step: float | None = None,
                    max_rounds: int = 8) -> TerrainPlan:
    """OMNI or DIR over ``ground`` keeping ``precision`` for every node (module doc).

    Parameters
    ----------
    algorithm : ``"omni"`` or ``"dir"``.
    scenario : the flat scenario; ``drone.h`` is the clearance above the ground under the route.
    precision, i_w : as :func:`~skyloc.planning.omni.plan_omni`.
    ground : a :class:`~skyloc.field.terrain.DEM` or :class:`~skyloc.field.terrain.FlatGround`, in the
        plan's local metres.
    mode : ``"amsl"`` (constant altitude) or ``"follow"`` (terrain following).
    antenna : the nodes' antenna height range above the ground.

    Raises
    ------
    InfeasibleError
        the relief is too large for any design at this precision: the message gives the range of
        relative heights, the largest worst relative height the design accepts and what would work.
    """
    if mode not in MODES:
        raise ParameterError(f"--terrain-mode must be one of {', '.join(MODES)}, got {mode!r}.")
    clearance = float(scenario.drone.h)
    st = _step(ground, step)
    d = scenario.drone
    radius = float(scenario.radio.r) + float(d.gamma_d)
    h_design = clearance
    _, _, slope = reach_extremes(ground, np.array([[0.0, 0.0], [scenario.area.qx, scenario.area.qy]]), radius, st)
    gamma_v = vertical_uncertainty(d.gamma_h, ground.accuracy, antenna, slope, precision)
    for rounds in range(max_rounds):
        try:
            # the user's scenario was valid on flat ground: a relative height beyond the range is the relief's fault
            try:
                sc = replace(scenario, drone=replace(d, h=h_design, gamma_h=gamma_v))
            except ParameterError as pe:
                raise InfeasibleError(str(pe)) from pe
            plan = _core(algorithm, sc, precision, i_w)
        except InfeasibleError as e:
            raise _refusal(e, algorithm, scenario, precision, i_w, ground, mode, antenna, h_design, gamma_v,
                           measured=rounds > 0) from e
        z, route, rz = _flight(plan, ground, mode, clearance, st)
        radius = plan.guarantee.require("d_max") + float(d.gamma_d)
        rel = relief_of(plan.waypoints, z, ground, radius, antenna, st)
        if rel.worst <= h_design * (1 + 1e-12):
            return TerrainPlan(plan, mode, clearance, z, route, rz, rel, gamma_v, float(ground.accuracy), antenna,
                               ground.statement, float(ground.height(plan.polyline[:1])[0]))
        h_design = rel.worst
    raise InfeasibleError(  # pragma: no cover - the iteration converges in 2-3 rounds on every test relief
        f"The terrain design did not settle in {max_rounds} rounds (worst relative height {h_design:.1f} m).")


def _refusal(e: InfeasibleError, algorithm, scenario, precision, i_w, ground, mode, antenna, h_design, gamma_v,
             measured: bool = True):
    """The core's refusal restated for relief: the relative heights, what the design accepts, what would work."""
    hints = []
    h_ok = (getattr(e, "suggestions", None) or {}).get("h")
    if h_ok is not None:
        hints.append(f"the design accepts a worst relative height of at most {h_ok:.1f} m")
    if mode == "amsl":
        hints.append("fly --terrain-mode follow")
    hints.append("split the field, ask for a coarser precision or use a more accurate DEM"
                 if gamma_v > scenario.drone.gamma_h else "split the field or ask for a coarser precision")
    return InfeasibleError(
        f"The relief cannot be absorbed by {algorithm.upper()} at precision {precision:g} m ({mode}): the worst "
        + (f"relative height over the waypoints' reach is {h_design:.1f} m (clearance {scenario.drone.h:g} m) "
           if measured else f"relative height is at least the clearance {h_design:.1f} m, and the design fails "
                            "there already (before the relief) ")
        + f"with a vertical uncertainty gamma_v = {gamma_v:.2f} m (DEM accuracy {ground.accuracy:g} m); "
        f"the flat design says: {e} Ways out: " + "; ".join(hints) + ".",
        constraint="relief", suggestions={**(getattr(e, "suggestions", None) or {}), "h_worst": h_design})


def check_terrain_plan(tp: TerrainPlan, ground: Ground, samples: int = 600, seed: int = 0) -> CheckResult:
    """Independent check of a terrain plan on sample nodes over the ground (module doc).

    For sample nodes P of the area at g(P) + a (a at both ends of the antenna range) and every
    waypoint w of the plan within d_max of P: (i) |z_w - g(P) - a| <= h_design, so Theorem 1's
    E_d at that measurement is within the design's E_d(d_min, h_design) (Eq. 3.6 increases in h);
    (ii) the actual drone (gamma_d, and gamma_v above) reaches P: sqrt((d + gamma_d)^2 +
    (|h| + gamma_v)^2) <= r (Eq. 4.1); (iii) the route's clearance above the ground >= the requested
    one. Plus the core's own checker on the plan (the horizontal geometry, Theorems 3-4 / 6-8).
    """
    from .coverage import area_samples, check_dir_plan, check_omni_plan

    plan = tp.plan
    core = (check_omni_plan if plan.algorithm == "omni" else check_dir_plan)(plan, samples=samples, seed=seed)
    qx, qy = (float(v) for v in plan.params["area"])
    P = area_samples(qx, qy, samples, seed)
    gP = ground.height(P)
    r = float(plan.params["r"])
    gd = float(plan.params.get("gamma_d", 0.0) or 0.0)
    d_max = plan.guarantee.require("d_max")
    tree = cKDTree(plan.waypoints)
    bad_h, bad_r = [], []
    worst = 0.0
    for j, idx in enumerate(tree.query_ball_point(P, d_max * (1 + 1e-9))):
        if not idx:
            continue
        idx = np.asarray(idx)
        dd = np.hypot(*(plan.waypoints[idx] - P[j]).T)
        for a in (tp.antenna.lo, tp.antenna.hi):
            h = np.abs(tp.z[idx] - gP[j] - a)
            worst = max(worst, float(h.max()))
            if (h > tp.h_design * (1 + 1e-9) + 1e-9).any():
                bad_h.append(j)
            if (np.hypot(dd + gd, h + tp.gamma_v) > r * (1 + 1e-9)).any():
                bad_r.append(j)
    clear = float((tp.route_z - ground.height(tp.route_xy)).min())
    ok = core.ok and not bad_h and not bad_r and clear >= tp.clearance - 1e-6
    failures = list(core.failures)
    if bad_h:
        failures.append(f"{len(set(bad_h))} sample nodes see a relative height above h_design = {tp.h_design:.2f} m")
    if bad_r:
        failures.append(f"{len(set(bad_r))} sample nodes out of slant range r at d <= d_max")
    d_min = plan.guarantee.require("d_min")
    beyond_ok = d_min * (tp.h_design + tp.gamma_v) <= tp.h_design * d_max * (1 + 1e-9)
    if not beyond_ok:
        failures.append(f"a node in range beyond d_max may see h/d > h_design/d_min (d_min {d_min:.2f} m, "
                        f"d_max {d_max:.2f} m)")
    ok = ok and beyond_ok
    if clear < tp.clearance - 1e-6:
        failures.append(f"route clearance {clear:.2f} m < {tp.clearance:g} m")
    details = {"core": core.ok, "worst_relative_height_m": worst, "min_clearance_m": clear, "samples": len(P)}
    return CheckResult(ok, core.samples + len(P), tuple(failures),
                       core.constraint if not core.ok else ("relief" if not ok else core.constraint),
                       {**dict(core.details), "terrain": details})


def terrain_flight_time(tp: TerrainPlan, drone: Drone = Drone()) -> dict[str, float]:
    """Flight time (s) of a terrain plan: the flat estimate with the vertical motion of the route.

    The flat model (:func:`~skyloc.field.flight_time.flight_estimate`) climbs h and descends h; here
    the drone climbs from the home ground to the route's first altitude and descends from its last,
    and a leg steeper than the vertical rates allow at cruise speed takes |dz| / rate instead of
    its horizontal time (the autopilot slows down: the rates are respected).
    """
    from ..field.flight_time import flight_estimate

    est = flight_estimate(tp.plan, drone)
    base = est.flight_time_s - est.breakdown["climb_s"] - est.breakdown["descent_s"]
    dz = np.diff(tp.route_z)
    ds = np.hypot(*np.diff(tp.route_xy, axis=0).T)
    rate = np.where(dz > 0, drone.climb_rate, drone.descent_rate)
    extra = float(np.maximum(np.abs(dz) / rate - ds / drone.cruise_speed, 0.0).sum())
    climb = (tp.route_z[0] - tp.home_ground) / drone.climb_rate
    descent = (tp.route_z[-1] - tp.home_ground) / drone.descent_rate
    return {"flight_time_s": base + climb + descent + extra, "vertical_slowdown_s": extra,
            "climb_s": climb, "descent_s": descent}


def plan_on_terrain_auto(algorithm: str, scenario: Scenario, precision: float, i_w: float, ground: Ground,
                         antenna: NodeAntenna = NodeAntenna(), mode: str = "auto", **kw) -> TerrainPlan:
    """``mode="auto"``: both flights, the feasible one with the shorter flight time (ties: ``follow``).

    Terrain following always has the lower design altitude (its worst relative height is the relief
    within one reach, not over the whole route) but climbs and descends; constant AMSL flies level.
    Refused only when neither absorbs the relief, with both refusals' numbers.
    """
    if mode != "auto":
        return plan_on_terrain(algorithm, scenario, precision, i_w, ground, mode, antenna, **kw)
    found: list = []
    errors: list = []
    for m in ("follow", "amsl"):
        try:
            tp = plan_on_terrain(algorithm, scenario, precision, i_w, ground, m, antenna, **kw)
        except InfeasibleError as e:
            errors.append(e)
            continue
        found.append((terrain_flight_time(tp, scenario.drone)["flight_time_s"], len(found), tp))
    if not found:
        raise InfeasibleError(" / ".join(str(e) for e in errors), constraint="relief",
                              suggestions=dict(getattr(errors[0], "suggestions", None) or {}))
    return min(found, key=lambda t: (t[0], t[1]))[2]


def terrain_plan_from_saved(plan: Plan, terrain: dict, ground: Ground, step: float | None = None) -> TerrainPlan:
    """Rebuild a saved terrain plan (``plan --dem --out``: the core plan and its ``terrain`` dict) on ``ground``.

    The altitudes are recomputed from the DEM exactly as :func:`plan_on_terrain` did, and the
    relief re-measured: a DEM under which the plan's design altitude (its worst relative height) no
    longer holds is refused (:class:`~skyloc.exceptions.InfeasibleError`), so a file is never exported
    over a DEM it was not designed for.
    """
    from ..exceptions import InputFileError

    try:
        mode, clearance = str(terrain["mode"]), float(terrain["clearance_m"])
        antenna = NodeAntenna(*map(float, terrain["antenna_height_m"]))
        gamma_v = float(terrain["gamma_v_m"])
    except (KeyError, TypeError, ValueError) as e:
        raise InputFileError(f"The plan's 'terrain' entry is incomplete ({e}): plan again with --dem --out.") from e
    st = _step(ground, step)
    z, route, rz = _flight(plan, ground, mode, clearance, st)
    radius = plan.guarantee.require("d_max") + float(plan.params.get("gamma_d", 0.0) or 0.0)
    rel = relief_of(plan.waypoints, z, ground, radius, antenna, st)
    if rel.worst > plan.altitude * (1 + 1e-9):
        raise InfeasibleError(
            f"Over this DEM the plan's worst relative height is {rel.worst:.2f} m, above the {plan.altitude:.2f} m it "
            "was designed for: export with the DEM the plan was made with, or plan again with this one.",
            constraint="relief")
    return TerrainPlan(plan, mode, clearance, z, route, rz, rel, gamma_v, float(ground.accuracy), antenna,
                       ground.statement, float(ground.height(plan.polyline[:1])[0]))
