"""DIR planning: d_min from the required precision and the static path (Secs. 7.3.1, 7.4, Eq. (7.2)).

The DIR drone carries six directional antennas (:mod:`skyloc.model.antennas`). Given the
altitude h, the inter-waypoint distance I_w and the required localization precision eps_L, the
design picks

* d_min by inverting Eq. (7.2) (Theorem 8), the precision guaranteed when every node is
  trilaterated from three waypoints of different orientation types at ground distance >= d_min;
* the half beamwidth theta = arctan((I_w / 2) / d_min), Eq. (7.1);
* vertical scans from x = -F_x to x = Q_x + F_x, F_x = d_min / 2, spaced by the inter-scan
  distance H that spreads Q_x + 2 F_x evenly over the fewest stripes no wider than
  (d_max - d_min - 2 I_w) / 2 (Sec. 7.3.1);
* waypoints every I_w on the vertical scans only, horizontal links on the border of Q, and the
  flight back from the end E to the start F = (-F_x, 0), which counts in the length.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_nonnegative, check_positive
from ..exceptions import InfeasibleError, ParameterError
from ..guards import check_waypoints
from ..model.antennas import N_ORIENTATIONS, half_beamwidth
from ..model.errors import ground_error_combined
from ..model.limits import check_floor, floor_message, floor_suggestions, precision_floor  # noqa: F401 (re-exported)
from ..model.limits import d_max as _model_d_max
from ..scenario import Area, Drone, Radio, Scenario
from .plan import Guarantee, Plan
from .roots import brentq  # scipy's brentq without scipy.optimize's start-up (issue 27)

__all__ = [
    "DirDesign",
    "dir_beam",
    "dir_beam_margin",
    "dir_d_max",
    "floor_message",
    "floor_suggestions",
    "precision_floor",
    "dir_coverage",
    "dir_coverage_pairs",
    "dir_d_min",
    "dir_design",
    "dir_path_length",
    "dir_precision",
    "max_feasible_altitude",
    "max_feasible_i_w",
    "plan_dir",
    "waypoint_path_distance",
]

SQRT3 = math.sqrt(3.0)



@overload
def dir_beam_margin(d_min: float, gamma_d: float = ...) -> float: ...
@overload
def dir_beam_margin(d_min: ArrayLike, gamma_d: float = ...) -> np.ndarray: ...
def dir_beam_margin(d_min: ArrayLike, gamma_d: float = 0.0) -> float | np.ndarray:
    """Bearing error delta = arcsin(gamma_d / d_min) of a beacon sent from a displaced drone (rad).

    The beam leaves the *actual* drone W~, at most gamma_d from the nominal waypoint w on the
    ground (Sec. 3.2.1); the node trilaterates with w. For a node P at ground distance d >= d_min
    from w the directions P - w and P - W~ differ by at most arcsin(gamma_d / d) (law of sines in
    the triangle P, w, W~), hence by at most delta. An extension: Sec. 7.2 assumes gamma_d = 0
    (delta = 0); the derivation is in docs/decisions/gps.md.
    """
    d = np.asarray(d_min, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.arcsin(np.clip(float(gamma_d) / d, 0.0, 1.0))
    return float(out) if np.ndim(out) == 0 else out


def dir_beam(i_w: float, d_min: float, gamma_d: float = 0.0) -> tuple[float, float]:
    """Half beamwidth of the antennas and the angle guaranteed at every node (Eq. 7.1, Theorem 7).

    theta_c = arctan((I_w / 2) / d_min) is the half beamwidth of Theorem 6 (Eq. 7.1), measured at
    the nominal waypoint. With a rolling error gamma_d (extension, docs/decisions/gps.md) the
    antennas get theta = theta_c + delta (delta of :func:`dir_beam_margin`), so that the beam of
    the displaced drone still covers the sector of half-width theta_c around the nominal
    waypoint (Theorem 6 keeps holding); seen from the nominal waypoint a node that heard the beam
    lies within theta + delta of its orientation, so Theorem 7 gives
    beta_min >= pi/3 - 2 (theta + delta) = pi/3 - 2 theta_c - 4 delta.
    With gamma_d = 0: theta = theta_c and beta_min = pi/3 - 2 theta_c (the thesis).

    Returns
    -------
    (theta, beta_min) in radians.
    """
    theta_c = half_beamwidth(i_w, d_min)
    if gamma_d == 0:
        return theta_c, math.pi / 3 - 2 * theta_c
    delta = dir_beam_margin(d_min, gamma_d)
    return theta_c + delta, math.pi / 3 - 2 * (theta_c + 2 * delta)


@overload
def dir_precision(d_min: float, h: float, i_w: float, eps_s: float = ..., gamma_d: float = ...,
                  gamma_h: float = ...) -> float: ...
@overload
def dir_precision(d_min: ArrayLike, h: float, i_w: ArrayLike, eps_s: float = ..., gamma_d: float = ...,
                  gamma_h: float = ...) -> np.ndarray: ...
def dir_precision(d_min: ArrayLike, h: float, i_w: ArrayLike, eps_s: float = 0.10, gamma_d: float = 0.0,
                  gamma_h: float = 0.0) -> float | np.ndarray:
    """Localization precision eps_L guaranteed by DIR, Eq. (7.2) (Theorem 8).

    eps_L = eps_s * sqrt(1 + h^2/d_min^2) * 2 sqrt(1 + t^2) / (1 - sqrt(3) t),  t = (I_w/2)/d_min,

    i.e. E_d(eps_s) at d_min (Eq. 3.1) over sin(pi/6 - theta) (Eq. 3.9 with Theorem 7's
    beta_min = pi/3 - 2 theta). With drone position errors (an extension; Sec. 7.2 assumes
    gamma_d = gamma_h = 0; docs/decisions/gps.md) the ground error is E_d of Eq. (3.7),
    gamma_d + (h/d_min) gamma_h + eps_s sqrt(1 + h^2/d_min^2), and the angle is Theorem 7's
    bound with the beam margin of :func:`dir_beam`: beta_min / 2 = pi/6 - theta_c - 2 delta,
    delta = arcsin(gamma_d / d_min):

        eps_L = E_d(d_min) / sin(pi/6 - arctan(t) - 2 arcsin(gamma_d / d_min)).

    With gamma_d = gamma_h = 0 this is Eq. (7.2) exactly (same floating-point expression).
    Broadcasts; raises :class:`InfeasibleError` when the angle bound vanishes
    (1 - sqrt(3) t <= 0, i.e. theta >= pi/6, or theta_c + 2 delta >= pi/6 under rolling errors).
    """
    d = np.asarray(d_min, float)
    t = (np.asarray(i_w, float) / 2.0) / d
    if gamma_d == 0 and gamma_h == 0:
        den = 1.0 - SQRT3 * t
        if np.any(den <= 0):
            raise InfeasibleError(
                "Eq. (7.2) needs 1 - sqrt(3) I_w/(2 d_min) > 0 (beamwidth below 60 degrees): "
                "use d_min > sqrt(3) I_w / 2 or a smaller I_w.", constraint="Eq. (7.2)")
        out = eps_s * np.sqrt(1.0 + (np.asarray(h, float) / d) ** 2) * 2.0 * np.sqrt(1.0 + t * t) / den
        return float(out) if np.ndim(out) == 0 else out
    half = math.pi / 6 - np.arctan(t) - 2.0 * dir_beam_margin(d, gamma_d)
    if np.any(~(half > 0)):
        raise InfeasibleError(
            f"Theorem 7's angle bound vanishes: arctan(I_w/(2 d_min)) + 2 arcsin(gamma_d/d_min) >= 30 degrees "
            f"(gamma_d = {gamma_d:g} m); use a larger d_min or a smaller I_w.", constraint="Theorem 7")
    e_d = ground_error_combined(d, np.asarray(h, float), eps_s, gamma_d, gamma_h)  # Eq. (3.7) at d_min
    out = e_d / np.sin(half)
    return float(out) if np.ndim(out) == 0 else out


def _dir_d_lower(i_w: float, gamma_d: float) -> float:
    """Smallest d_min at which the angle bound is positive: arctan(I_w/(2d)) + 2 arcsin(gamma_d/d) = pi/6.

    With gamma_d = 0 it is sqrt(3) I_w / 2 (Eq. 7.2's pole); the left side decreases strictly in d.
    """
    lo = SQRT3 * i_w / 2.0
    if gamma_d == 0:
        return lo

    def g(d: float) -> float:
        return math.atan(i_w / (2.0 * d)) + 2.0 * math.asin(min(gamma_d / d, 1.0)) - math.pi / 6

    a = max(lo, gamma_d)
    b = 2.0 * a + 1.0
    while g(b) >= 0:
        b *= 2.0
    return float(brentq(g, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=500))


def dir_d_min(precision: float, h: float, i_w: float, eps_s: float = 0.10, gamma_d: float = 0.0,
              gamma_h: float = 0.0) -> float:
    """The smallest d_min for which Eq. (7.2) gives a precision <= ``precision`` (Tab. 7.2).

    Eq. (7.2) decreases strictly in d_min on (sqrt(3) I_w / 2, inf), from +inf to 2 eps_s, so
    the root is unique; it is found by bracketing (brentq, |error| < 1e-12 m). With position
    errors (:func:`dir_precision`) the domain is (:func:`_dir_d_lower`, inf) and the limit
    2 (eps_s + gamma_d) (:func:`precision_floor`); E_d, theta_c and delta all decrease in d_min, so the
    root is unique too.

    Parameters
    ----------
    precision : float
        Required localization precision eps_L (m).
    h : float
        Flight altitude (m).
    i_w : float
        Inter-waypoint distance I_w (m).
    eps_s : float, optional
        Instrumental slant precision eps_s (m).
    gamma_d, gamma_h : float, optional
        Drone horizontal and vertical position errors (m), Eq. (3.7).

    Returns
    -------
    float
        The smallest ground distance d_min (m) at which Eq. (7.2) is within ``precision``.

    Raises
    ------
    InfeasibleError
        precision <= 2 (eps_s + gamma_d): no ground distance achieves it (Theorem 1).

    Examples
    --------
    >>> round(dir_d_min(0.3, h=15, i_w=2.0), 2)   # Table 7.2
    16.75
    """
    where = "dir_d_min"
    precision = check_positive("precision", precision, where)
    h = check_nonnegative("h", h, where)
    i_w = check_positive("i_w", i_w, where)
    eps_s = check_positive("eps_s", eps_s, where)
    gamma_d = check_nonnegative("gamma_d", gamma_d, where)
    gamma_h = check_nonnegative("gamma_h", gamma_h, where)
    check_floor(precision, eps_s, gamma_d, "Eq. (7.2)")  # Theorem 1's floor (skyloc.model.limits)
    lo = _dir_d_lower(i_w, gamma_d)

    def f(d: float) -> float:
        return dir_precision(d, h, i_w, eps_s, gamma_d, gamma_h) - precision

    a = lo * (1.0 + 1e-12) + 1e-12
    b = max(2.0 * lo, 1.0)
    while f(b) > 0:
        b *= 2.0
    return float(brentq(f, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=500))


def dir_d_max(r: float, h: float, gamma_d: float = 0.0, gamma_h: float = 0.0) -> float:
    """Largest ground distance of a planned measurement, Eq. (4.1), worst case under position errors.

    sqrt(r^2 - h^2) with gamma = 0 (Sec. 7.2); otherwise sqrt(r^2 - (h + gamma_h)^2) - gamma_d, the
    reach of the farthest actual drone position, so a nominal waypoint within d_max of a node is in
    range whatever the drone's error (same as :func:`skyloc.planning.omni.omni_d_max`).
    """
    return _model_d_max(r, h, gamma_d, gamma_h)  # skyloc.model.limits: one d_max for OMNI, DIR and the scenario


@dataclass(frozen=True)
class DirDesign:
    """Every number of a DIR design (Secs. 7.3-7.4); lengths in m, angles in rad."""

    precision: float
    i_w: float
    h: float
    r: float
    eps_s: float
    d_min: float
    d_max: float
    theta: float
    beta_min: float
    f_x: float
    stripe_max: float
    n_stripes: int
    inter_scan: float
    scan_x: tuple[float, ...]
    wp_spacing: float
    qx: float
    qy: float
    #: Q_y is below the sufficient height of the border cases (see :func:`dir_design`): the plan
    #: checks coverage numerically and refuses only if some point cannot get all three types.
    short_area: bool = False

    @property
    def n_scans(self) -> int:
        """Number of vertical scans (Sec. 7.3.1)."""
        return len(self.scan_x)

    @property
    def theta_deg(self) -> float:
        """The half beamwidth theta of the antennas, in degrees (:func:`dir_beam`; Eq. 7.1 when gamma_d = 0)."""
        return math.degrees(self.theta)

    @property
    def guarantee(self) -> Guarantee:
        """What the path promises: eps_L for every point of Q (Theorem 8, Eq. 7.2), one trilateration per node."""
        return Guarantee(precision=self.precision, d_min=self.d_min, d_max=self.d_max, beta_min=self.beta_min,
                         covers="area", basis="Theorem 8, Eq. (7.2)",
                         extra={"theta": self.theta, "trilaterations_per_node": 1})

    @property
    def path_length(self) -> float:
        """Length of the static path of Sec. 7.3.1, without building it.

        The scans, the links along the border of Q, and the flight back from the end E to the start
        F = (-F_x, 0).
        """
        end_y = self.qy if (self.n_scans - 1) % 2 == 0 else 0.0
        back = math.hypot(self.scan_x[-1] - self.scan_x[0], end_y)
        return self.n_scans * self.qy + (self.n_scans - 1) * self.inter_scan + back

    def to_dict(self) -> dict:
        """The design as plain JSON values (the ``details`` of the registry's DIR Design).

        Every field, plus the derived ``n_scans``, ``theta_deg`` and ``path_length_m``.
        """
        d = asdict(self)
        d["scan_x"] = list(self.scan_x)
        d["n_scans"] = self.n_scans
        d["theta_deg"] = self.theta_deg
        d["path_length_m"] = self.path_length
        return d


def _stripe_max(d_max: float, d_min: float, i_w: float) -> float:
    """Largest stripe (inter-scan) width (d_max - d_min - 2 I_w) / 2, Sec. 7.3.1."""
    return (d_max - d_min - 2.0 * i_w) / 2.0


def _feasible(precision, h, r, i_w, eps_s, gamma_d=0.0, gamma_h=0.0) -> bool:
    """A DIR design exists: d_min (Eq. 7.2, with Eq. 3.7) and a positive stripe width (Sec. 7.3.1)."""
    if h + gamma_h >= r:
        return False
    try:
        dm = dir_d_min(precision, h, i_w, eps_s, gamma_d, gamma_h)
        d_max = dir_d_max(r, h, gamma_d, gamma_h)
    except InfeasibleError:
        return False
    return _stripe_max(d_max, dm, i_w) > 0


def max_feasible_i_w(precision: float, h: float, r: float, eps_s: float = 0.10, gamma_d: float = 0.0,
                     gamma_h: float = 0.0) -> float | None:
    """Largest I_w with a positive stripe width (d_max - d_min - 2 I_w)/2 > 0 (None if none works).

    Feasibility is monotone in I_w (d_min grows with I_w, and so does 2 I_w), so bisection finds it.
    """
    lo, hi = 1e-6, 2.0 * r
    if not _feasible(precision, h, r, lo, eps_s, gamma_d, gamma_h):
        return None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _feasible(precision, h, r, mid, eps_s, gamma_d, gamma_h) else (lo, mid)
    return lo


def max_feasible_altitude(precision: float, r: float, i_w: float, eps_s: float = 0.10, gamma_d: float = 0.0,
                          gamma_h: float = 0.0) -> float | None:
    """Highest altitude h at which the DIR design is feasible (d_min grows and d_max shrinks with h)."""
    lo, hi = 0.0, r
    if not _feasible(precision, lo, r, i_w, eps_s, gamma_d, gamma_h):
        return None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _feasible(precision, mid, r, i_w, eps_s, gamma_d, gamma_h) else (lo, mid)
    return lo


def _way_out(precision, h, r, i_w, eps_s, gamma_d=0.0, gamma_h=0.0) -> tuple[str, dict[str, float]]:
    """The hint of an infeasible stripe, and the same as data: the largest I_w and altitude that work."""
    bits, suggestions = [], {}
    iw_ok = max_feasible_i_w(precision, h, r, eps_s, gamma_d, gamma_h)
    if iw_ok is not None:
        suggestions["i_w"] = math.floor(iw_ok * 100) / 100
        bits.append(f"--iw below {suggestions['i_w']:g} m")
    h_ok = max_feasible_altitude(precision, r, i_w, eps_s, gamma_d, gamma_h)
    if h_ok is not None:
        suggestions["h"] = math.floor(h_ok * 100) / 100
        bits.append(f"--altitude below {suggestions['h']:g} m")
    bits.append("a coarser --precision or a longer --range")
    return "use " + ", or ".join(bits), suggestions


def dir_design(scenario: Scenario, precision: float, i_w: float) -> DirDesign:
    """The DIR design for ``scenario`` at precision eps_L with inter-waypoint distance I_w (Secs. 7.3-7.4).

    Raises
    ------
    InfeasibleError
        eps_L <= 2 (eps_s + gamma_d) (Eq. 7.2's floor, Theorem 1); no stripe, i.e. (d_max - d_min - 2 I_w)/2 <= 0
        (Sec. 7.3.1), with the largest I_w and the highest altitude that would work. (An area too
        short for the up/dw beams near both horizontal borders is detected by :func:`plan_dir`.)

    Notes
    -----
    Sec. 7.2 assumes gamma_d = gamma_h = 0. With the drone's position errors of ``scenario``
    (an extension, docs/decisions/gps.md) d_min comes from Eq. (7.2) with E_d of Eq. (3.7) and the
    beam margin (:func:`dir_precision`), d_max is the worst-case reach (:func:`dir_d_max`) and the
    half beamwidth theta is widened by arcsin(gamma_d / d_min) (:func:`dir_beam`); with
    gamma = 0 every number is the thesis's.
    """
    where = "dir_design"
    precision = check_positive("precision", precision, where)
    i_w = check_positive("i_w", i_w, where)
    h, r, eps_s = scenario.drone.h, scenario.radio.r, scenario.radio.eps_s
    if eps_s <= 0:
        raise ParameterError(f"The 'eps_s' parameter of {where} must be > 0. Got {eps_s!r} instead.")
    gd, gh = scenario.drone.gamma_d, scenario.drone.gamma_h
    d_min = dir_d_min(precision, h, i_w, eps_s, gd, gh)
    d_max = dir_d_max(r, h, gd, gh)
    stripe = _stripe_max(d_max, d_min, i_w)
    if stripe <= 0:
        hint, suggestions = _way_out(precision, h, r, i_w, eps_s, gd, gh)
        raise InfeasibleError(
            f"No DIR stripe: (d_max - d_min - 2 I_w)/2 = ({d_max:.2f} - {d_min:.2f} - {2 * i_w:g})/2 <= 0 m "
            f"for eps_L = {precision:g} m, I_w = {i_w:g} m, h = {h:g} m, r = {r:g} m (Sec. 7.3.1); "
            + hint + ".", constraint="Sec. 7.3.1 stripe width", suggestions=suggestions)
    qx, qy = scenario.area.qx, scenario.area.qy
    f_x = d_min / 2.0
    width = qx + 2.0 * f_x
    n_stripes = max(1, math.ceil(width / stripe - 1e-12))
    inter_scan = width / n_stripes
    scan_x = tuple(float(-f_x + k * inter_scan) for k in range(n_stripes + 1))
    # Theorem 6 for the up/dw types near the two horizontal borders (Cases 1-2, Fig. 7.7): a node
    # measured by scans at horizontal distances x (left) and x' (right) needs up+ from below
    # (y_P >= sqrt(3) x) or up- from above (y_P <= Q_y - sqrt(3) x'), and the same for dw; both
    # fail somewhere unless Q_y >= sqrt(3) max(x + x'). x, x' lie in [d_min/2, d_min/2 + H) and
    # x + x' is a multiple of H, so max(x + x') is the largest multiple of H below d_min + 2H.
    # This is sufficient, not necessary (farther scans within d_max may still serve a node), so a
    # shorter area is only flagged here and checked numerically by plan_dir.
    m = math.ceil((d_min + 2 * inter_scan) / inter_scan - 1e-12) - 1
    short_area = qy < SQRT3 * m * inter_scan
    n_int = max(1, math.ceil(qy / i_w - 1e-9))
    theta, beta = dir_beam(i_w, d_min, gd)
    return DirDesign(precision=precision, i_w=i_w, h=h, r=r, eps_s=eps_s, d_min=d_min, d_max=d_max,
                     theta=theta, beta_min=beta, f_x=f_x, stripe_max=stripe,
                     n_stripes=n_stripes, inter_scan=inter_scan, scan_x=scan_x, wp_spacing=qy / n_int,
                     qx=qx, qy=qy, short_area=short_area)


def _check_short_area(plan: Plan, des: DirDesign, max_points: int = 3_000) -> None:
    """Theorem 6 checked numerically on a grid of Q when Q_y is below the sufficient height.

    Raises InfeasibleError if some grid point cannot be measured by the three orientation types.
    """
    from ..model.antennas import orientation_types

    nx = max(2, int(math.sqrt(max_points * des.qx / des.qy)))
    ny = max(2, max_points // nx)
    gx, gy = np.meshgrid(np.linspace(0.0, des.qx, nx), np.linspace(0.0, des.qy, ny))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    cov = dir_coverage(plan, pts)
    types = orientation_types()
    ok = np.stack([cov[:, types == k].any(1) for k in range(3)], 1).all(1)
    if not ok.all():
        bad = pts[~ok][0]
        raise InfeasibleError(
            f"Area too short for DIR: {100 * (~ok).mean():.1f} % of Q (e.g. ({bad[0]:.1f}, {bad[1]:.1f})) cannot be "
            f"measured by the hor, up and dw beams (Theorem 6) with Q_y = {des.qy:g} m and H = {des.inter_scan:.2f} m; "
            "rotate the area (Q_y is the scan direction), or use a shorter range r or a larger I_w.",
            constraint="Theorem 6")


def hover_rule() -> dict[str, int]:
    """DIR's hover at each waypoint, as its plans carry it: the six antenna orientations (Sec. 7.2, Tab. 7.1)."""
    from ..field.route import hover_params

    return hover_params(antenna_switches=N_ORIENTATIONS)


def plan_dir(scenario: Scenario, precision: float, i_w: float) -> Plan:
    """The DIR static path of Sec. 7.3.1 as a :class:`~skyloc.planning.plan.Plan`.

    Scan k (k = 0..K) is the vertical segment x = -F_x + k H, 0 <= y <= Q_y, flown upward for
    even k and downward for odd k; consecutive scans are linked along the border of Q; the path
    starts at F = (-F_x, 0), ends at E = (Q_x + F_x, y_E) and flies straight back to F. The
    waypoints are on the scans only, ``wp_spacing`` <= I_w apart (= I_w when I_w divides Q_y), both
    ends of every scan included; ``number`` counts them bottom-up from 0.

    Parameters
    ----------
    scenario : Scenario
        Area, radio range, eps_s and altitude (and the drone's position errors, Eq. 3.7).
    precision : float
        Required localization precision eps_L (m), guaranteed by Theorem 8 (Eq. 7.2).
    i_w : float
        Largest distance I_w (m) between consecutive waypoints of a scan.

    Returns
    -------
    Plan
        Waypoints in flight order with their scan and number, the polyline flown, and the
        guarantee (d_min, d_max, beta_min, theta, the precision).

    Raises
    ------
    InfeasibleError
        The precision cannot be met (Eq. 7.2) or the range is too short for the layout.

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario
    >>> plan = plan_dir(Scenario(Area(500, 500), Radio(r=150), Drone(h=15)), 0.3, 2.0)
    >>> round(plan.length), len(plan.waypoints), round(plan.guarantee.d_min, 2)
    (6033, 2510, 16.75)
    """
    des = dir_design(scenario, precision, i_w)
    n_int = round(des.qy / des.wp_spacing)
    check_waypoints(des.n_scans * (n_int + 1), "The DIR plan")
    ys = np.linspace(0.0, des.qy, n_int + 1)
    wps, scans, numbers = [], [], []
    poly = []
    for k, x in enumerate(des.scan_x):
        order = np.arange(n_int + 1) if k % 2 == 0 else np.arange(n_int, -1, -1)
        wps.append(np.column_stack([np.full(order.size, x), ys[order]]))
        scans.append(np.full(order.size, k))
        numbers.append(order)
        y0, y1 = (0.0, des.qy) if k % 2 == 0 else (des.qy, 0.0)
        poly += [(x, y0), (x, y1)]
    poly.append(poly[0])  # back home E -> F (Sec. 7.3.1)
    params = {"area": [des.qx, des.qy], "r": des.r, "eps_s": des.eps_s, "h": des.h, "i_w": des.i_w,
              "precision": des.precision, "inter_scan": des.inter_scan, "n_scans": des.n_scans,
              "n_stripes": des.n_stripes, "stripe_max": des.stripe_max, "f_x": des.f_x,
              "wp_spacing": des.wp_spacing, "theta": des.theta, "theta_deg": des.theta_deg,
              "gamma_d": scenario.drone.gamma_d, "gamma_h": scenario.drone.gamma_h,
              "error": scenario.radio.error,
              **hover_rule(),  # the six orientations hovered (Sec. 7.2)
              # sorties: cut between scans, each sortie checked on its band; the antennas need the x-axis heading
              "scan_rule": "bands", "scan_overlap": 2, "yaw": "x-axis"}
    plan = Plan(algorithm="dir", waypoints=np.concatenate(wps), scan=np.concatenate(scans),
                number=np.concatenate(numbers), polyline=np.array(poly, float), altitude=des.h,
                guarantee=des.guarantee, params=params)
    if des.short_area:
        _check_short_area(plan, des)
    return plan


def dir_path_length(qx: float, qy: float, r: float, h: float, precision: float, i_w: float,
                    eps_s: float = 0.10) -> float:
    """Length (m) of the DIR static path, flight back included (Sec. 7.3.1, Fig. 7.15)."""
    sc = Scenario(Area(qx, qy), Radio(r=r, eps_s=eps_s), Drone(h=h))
    return plan_dir(sc, precision, i_w).length


def waypoint_path_distance(plan: Plan) -> np.ndarray:
    """Distance flown along ``plan.polyline`` from the start to each waypoint (m), in flight order.

    Each waypoint is located on the first polyline segment, at or after the previous waypoint's,
    that contains it (tolerance 1e-6 m).
    """
    poly = np.asarray(plan.polyline, float)
    wps = np.asarray(plan.waypoints, float)
    seg = np.diff(poly, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    out = np.full(len(wps), np.nan)
    s = 0
    for i, w in enumerate(wps):
        while s < len(seg):
            a = poly[s]
            L = seg_len[s]
            if L == 0:
                if np.hypot(*(w - a)) <= 1e-6:
                    out[i] = cum[s]
                    break
                s += 1
                continue
            u = seg[s] / L
            t = float(np.dot(w - a, u))
            perp = abs(float(u[0] * (w - a)[1] - u[1] * (w - a)[0]))
            if perp <= 1e-6 and -1e-6 <= t <= L + 1e-6:
                out[i] = cum[s] + min(max(t, 0.0), L)
                break
            s += 1
    return out


def dir_coverage_pairs(plan: Plan, points: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (point, waypoint, slot) meeting the constraints of Definition 2, noise free.

    The point lies in the sector of that waypoint and orientation, and d_min <= |w P| <= d_max.
    This is what Theorem 6 is about; returns index arrays ``(point_idx, wp_idx, slot)``.
    """
    from scipy.spatial import cKDTree

    from ..model.antennas import sector_index
    from .frames import canonical, transform_of

    pts = transform_of(plan).to_canonical(np.asarray(points, float).reshape(-1, 2))
    W = canonical(plan).waypoints
    d_min, d_max, theta = (float(plan.guarantee[k]) for k in ("d_min", "d_max", "theta"))
    hits = cKDTree(W).query_ball_point(pts, r=d_max)
    counts = np.fromiter((len(h) for h in hits), np.int64, len(hits))
    if counts.sum() == 0:
        e = np.zeros(0, np.int64)
        return e, e, e
    pi = np.repeat(np.arange(len(pts)), counts)
    wi = np.concatenate([np.asarray(h, np.int64) for h in hits if h])
    dist = np.hypot(*(pts[pi] - W[wi]).T)
    slot = sector_index(W[wi], pts[pi], theta)
    keep = (slot >= 0) & (dist >= d_min) & (dist <= d_max)
    return pi[keep], wi[keep], slot[keep]


def dir_coverage(plan: Plan, points: ArrayLike) -> np.ndarray:
    """(n, 6) bool: which orientations (register slots, Tab. 7.1) can measure each point (Theorem 6)."""
    pts = np.asarray(points, float).reshape(-1, 2)
    pi, _, slot = dir_coverage_pairs(plan, pts)
    out = np.zeros((len(pts), 6), bool)
    out[pi, slot] = True
    return out
