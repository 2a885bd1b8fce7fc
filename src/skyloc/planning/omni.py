"""OMNI: the precision-guaranteed static path for a drone with an omnidirectional antenna (ch. 4).

Three layers, each a plain function over plain data:

* **inverse design** -- :func:`omni_d_min` inverts Theorem 4 (Eq. 4.4 with Eq. 4.3) for the
  smallest ground distance d_min that guarantees a required precision eps_L;
  :func:`omni_design` adds d_max (Eq. 4.1), the feasibility check of Eq. (4.2) and every
  length of the static path of Sec. 4.3.1 (F_x, F_y, H, L, the scans);
* **the static path** -- :func:`plan_omni` returns a :class:`~skyloc.planning.plan.Plan`
  (waypoints in flight order with scan index and waypoint number, the polyline including the
  flight back to the start);
* **tessellation and ranging waypoints** (Secs. 4.3.2-4.3.3) -- :func:`omni_ranging_waypoints`
  maps points (a node's rough estimate P^) to the diamond of the stripe lattice holding them and
  to its three ranging waypoints w_1, w_2, w_3 of Eqs. (4.5)/(4.6); :func:`omni_diamond` gives
  the diamond itself. :func:`omni_ranging_waypoints_reference` is the literal one-point oracle.

Coordinates: Q = [0, Q_x] x [0, Q_y]. Scan S^k is the vertical line x = x_k = -F_x - H + k H
(k = 0..v); its waypoint number j sits at y = -F_y + j I_w (j = 0..L/I_w), so "even waypoints"
and the lattice of Sec. 4.3.2 are counted from the bottom of the scan (docs/decisions/ch4.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_nonnegative, check_positive
from ..exceptions import InfeasibleError, InputFileError, ParameterError
from ..guards import check_waypoints
from ..model.limits import check_floor
from ..model.limits import d_max as _model_d_max
from ..scenario import Area, Drone, Radio, Scenario
from .plan import Guarantee, Plan
from .roots import brentq  # scipy's brentq without scipy.optimize's start-up (issue 27)

__all__ = [
    "OmniDesign",
    "omni_beta_min",
    "omni_precision",
    "omni_d_min",
    "omni_d_max",
    "omni_design",
    "plan_omni",
    "design_from_plan",
    "omni_ranging_waypoints",
    "omni_ranging_waypoints_reference",
    "omni_diamond",
    "waypoint_index",
    "RangingWaypoints",
]

SQRT3 = math.sqrt(3.0)


# ----------------------------------------------------------------------------------------------
# Inverse design: Eqs. (4.1)-(4.4)
# ----------------------------------------------------------------------------------------------


@overload
def omni_beta_min(d_min: float, i_w: float) -> np.float64: ...
@overload
def omni_beta_min(d_min: ArrayLike, i_w: ArrayLike) -> np.ndarray: ...
def omni_beta_min(d_min: ArrayLike, i_w: ArrayLike) -> np.float64 | np.ndarray:
    """Smallest angle beta_min guaranteed in a stripe, Eq. (4.3) (radians).

    tan(beta_min / 2) = (d_min / 2) / (sqrt(3) d_min / 2 + 2 I_w).
    """
    d = np.asarray(d_min, float)
    return 2.0 * np.arctan((d / 2.0) / (SQRT3 * d / 2.0 + 2.0 * np.asarray(i_w, float)))


@overload
def omni_precision(d_min: float, h: float, i_w: float, eps_s: float = ..., gamma_d: float = ...,
                   gamma_h: float = ...) -> float: ...
@overload
def omni_precision(d_min: ArrayLike, h: float, i_w: ArrayLike, eps_s: float = ..., gamma_d: float = ...,
                   gamma_h: float = ...) -> np.ndarray: ...
def omni_precision(d_min: ArrayLike, h: float, i_w: ArrayLike, eps_s: float = 0.10, gamma_d: float = 0.0,
                   gamma_h: float = 0.0) -> float | np.ndarray:
    """Localization precision eps_L guaranteed by OMNI, Theorem 4, Eq. (4.4).

    eps_L = eps_s * sqrt((1 + h^2/d_min^2)(1 + tan^2(beta_min/2))) / tan(beta_min/2) with
    beta_min from Eq. (4.3). That is Eq. (3.9), E_d(d_min) / sin(beta_min/2), with the
    instrumental ground error of Eq. (3.1); with ``gamma_d``/``gamma_h`` > 0 the ground error is
    the combined one of Eq. (3.7) instead (an extension; the thesis assumes gamma = 0 in ch. 4).
    """
    d = np.asarray(d_min, float)
    t = np.tan(omni_beta_min(d, i_w) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        e_inst = eps_s * np.sqrt((1.0 + h**2 / d**2) * (1.0 + t**2)) / t
        extra = (gamma_d + (h / d) * gamma_h) * np.sqrt(1.0 + t**2) / t
    out = e_inst + extra
    return float(out) if np.ndim(out) == 0 else out


def omni_d_max(r: float, h: float, gamma_d: float = 0.0, gamma_h: float = 0.0) -> float:
    """Largest measurable ground distance d_max = sqrt(r^2 - h^2), Eq. (4.1) (:func:`skyloc.model.limits.d_max`).

    With drone position errors (an extension; ch. 4 assumes gamma = 0) the worst case is used,
    sqrt(r^2 - (h + gamma_h)^2) - gamma_d, so a nominal waypoint within d_max of a node is in
    range of it whatever the actual drone position.
    """
    return _model_d_max(r, h, gamma_d, gamma_h)


def omni_d_min(
    precision: float,
    h: float,
    i_w: float,
    eps_s: float = 0.10,
    gamma_d: float = 0.0,
    gamma_h: float = 0.0,
) -> float:
    """The d_min that guarantees ``precision``: the root of Eq. (4.4) (with Eq. 4.3) in d_min.

    Eq. (4.4) is strictly decreasing in d_min (both sqrt(1 + h^2/d^2) and 1/sin(beta_min/2)
    decrease, since beta_min of Eq. (4.3) increases with d_min), from +inf at d_min -> 0 to
    2 (eps_s + gamma_d) as d_min -> inf (beta_min -> pi/3). So a root exists iff
    ``precision > 2 (eps_s + gamma_d)``; it is found with Brent's method.

    Parameters
    ----------
    precision : float
        Required localization precision eps_L (m).
    h : float
        Flight altitude (m).
    i_w : float
        Inter-waypoint distance I_w (m), which sets beta_min through Eq. (4.3).
    eps_s : float, optional
        Instrumental slant precision eps_s (m).
    gamma_d, gamma_h : float, optional
        Drone horizontal and vertical position errors (m), Eq. (3.7).

    Returns
    -------
    float
        The smallest ground distance d_min (m) at which Eq. (4.4) is within ``precision``.

    Raises
    ------
    ParameterError
        non-positive precision or I_w, negative h or eps_s.
    InfeasibleError
        precision <= 2 (eps_s + gamma_d): no ground distance achieves it.

    Examples
    --------
    >>> round(omni_d_min(0.3, h=15, i_w=2.0), 2)   # Table 4.1
    19.29
    """
    where = "omni_d_min"
    precision = check_positive("precision", precision, where)
    h = check_nonnegative("h", h, where)
    i_w = check_positive("i_w", i_w, where)
    eps_s = check_nonnegative("eps_s", eps_s, where)
    gamma_d = check_nonnegative("gamma_d", gamma_d, where)
    gamma_h = check_nonnegative("gamma_h", gamma_h, where)
    check_floor(precision, eps_s, gamma_d, "Eq. (4.4)")  # Theorem 1's floor (skyloc.model.limits)

    def f(d: float) -> float:
        return omni_precision(d, h, i_w, eps_s, gamma_d, gamma_h) - precision

    lo, hi = 1e-9, 1.0
    while f(hi) > 0:
        hi *= 2.0
        if hi > 1e12:  # pragma: no cover - unreachable given the check above
            raise InfeasibleError(f"No d_min achieves precision {precision:g} m.")
    return float(brentq(f, lo, hi, xtol=1e-12, rtol=1e-14, maxiter=500))


def _largest_iw(
    precision: float, h: float, eps_s: float, d_max: float, gamma_d: float, gamma_h: float
) -> float | None:
    """Largest I_w with d_min(I_w) < d_max/2 - I_w (Eq. 4.2), or None if none."""

    def g(iw: float) -> float:
        return omni_d_min(precision, h, iw, eps_s, gamma_d, gamma_h) + iw - d_max / 2.0

    lo, hi = 1e-6, d_max / 2.0
    if g(lo) >= 0:
        return None
    return float(brentq(g, lo, hi, xtol=1e-9))


def _largest_h(
    precision: float, r: float, i_w: float, eps_s: float, gamma_d: float, gamma_h: float
) -> float | None:
    """Largest altitude h with d_min(h) < sqrt(r^2 - h^2)/2 - I_w (Eq. 4.2), or None if none."""

    def g(h: float) -> float:
        d_max = math.sqrt(max(r * r - (h + gamma_h) ** 2, 0.0)) - gamma_d
        return omni_d_min(precision, h, i_w, eps_s, gamma_d, gamma_h) - (d_max / 2.0 - i_w)

    top = (r - gamma_h) * (1 - 1e-12)
    if top <= 0 or g(0.0) >= 0:
        return None
    return float(brentq(g, 0.0, top, xtol=1e-9))


@dataclass(frozen=True)
class OmniDesign:
    """Every length of OMNI's static path for one request (Secs. 4.2-4.3.1), SI units.

    Attributes
    ----------
    precision : required eps_L (m).
    h, r, eps_s, i_w : altitude, range, slant precision, inter-waypoint distance.
    qx, qy : the area Q.
    d_min : Eq. (4.4) inverted.  d_max : Eq. (4.1).
    beta_min : Eq. (4.3) (rad).
    inter_scan : H = (d_max - d_min - 2 I_w)/2.
    f_x : F_x = d_min/2.  f_y : F_y = (d_max - I_w) sqrt(3)/2.
    scan_length : L = 2 I_w ceil((Q_y + 2 F_y) / (2 I_w)).
    scans_x : x-coordinates of the scans S^0..S^v.
    right_margin : floor((d_max - 2 I_w)/2), the largest gap between S^v and the right border.
    start : S = (-F_x - H, -F_y).
    """

    precision: float
    h: float
    r: float
    eps_s: float
    i_w: float
    qx: float
    qy: float
    d_min: float
    d_max: float
    beta_min: float
    inter_scan: float
    f_x: float
    f_y: float
    scan_length: float
    scans_x: tuple[float, ...]
    right_margin: float
    gamma_d: float = 0.0
    gamma_h: float = 0.0

    @property
    def n_scans(self) -> int:
        """Number of vertical scans v + 1 (S^0..S^v)."""
        return len(self.scans_x)

    @property
    def waypoints_per_scan(self) -> int:
        """L / I_w + 1 waypoints, numbered 0 .. L/I_w bottom-up."""
        return int(round(self.scan_length / self.i_w)) + 1

    @property
    def y0(self) -> float:
        """The y-coordinate of waypoint number 0 of every scan (= -F_y)."""
        return -self.f_y

    @property
    def start(self) -> tuple[float, float]:
        """The starting point S = (-F_x - H, -F_y) of Sec. 4.3.1; the plan's polyline ends there."""
        return (-self.f_x - self.inter_scan, -self.f_y)

    @property
    def guarantee(self) -> Guarantee:
        """What the path promises: eps_L for every point of Q (Theorem 4, Eq. 4.4)."""
        return Guarantee(precision=self.precision, d_min=self.d_min, d_max=self.d_max, beta_min=self.beta_min,
                         covers="area", basis="Theorem 4, Eq. (4.4)")

    @property
    def path_length(self) -> float:
        """Vertical scans + horizontal segments + flight back to S (Sec. 4.3.1)."""
        v = self.n_scans - 1
        end_y = self.scan_length if v % 2 == 0 else 0.0
        back = math.hypot(self.scans_x[-1] - self.scans_x[0], end_y)
        return self.n_scans * self.scan_length + v * self.inter_scan + back

    def to_dict(self) -> dict[str, Any]:
        """The design as plain JSON values: ``plan.params["design"]`` and the ``details`` of a registry Design.

        Every field, plus the derived ``beta_min_deg``, ``scans``, ``waypoints_per_scan``,
        ``waypoints``, ``start`` and ``path_length_m``.
        """
        return {
            "precision": self.precision,
            "h": self.h,
            "r": self.r,
            "eps_s": self.eps_s,
            "i_w": self.i_w,
            "qx": self.qx,
            "qy": self.qy,
            "d_min": self.d_min,
            "d_max": self.d_max,
            "beta_min": self.beta_min,
            "beta_min_deg": math.degrees(self.beta_min),
            "inter_scan": self.inter_scan,
            "f_x": self.f_x,
            "f_y": self.f_y,
            "scan_length": self.scan_length,
            "scans": self.n_scans,
            "scans_x": list(self.scans_x),
            "right_margin": self.right_margin,
            "waypoints_per_scan": self.waypoints_per_scan,
            "waypoints": self.n_scans * self.waypoints_per_scan,
            "start": list(self.start),
            "path_length_m": self.path_length,
            "gamma_d": self.gamma_d,
            "gamma_h": self.gamma_h,
        }


def omni_design(scenario: Scenario, precision: float, i_w: float) -> OmniDesign:
    """Design OMNI's static path for ``scenario`` and a required ``precision`` (Secs. 4.2-4.3.1).

    Raises
    ------
    ParameterError
        bad parameter values.
    InfeasibleError
        precision below what any d_min gives, or Eq. (4.2) d_min < d_max/2 - I_w violated; the
        message gives the largest I_w (and the largest altitude) that would work.
    """
    where = "omni_design"
    precision = check_positive("precision", precision, where)
    i_w = check_positive("i_w", i_w, where)
    h, r, eps_s = scenario.drone.h, scenario.radio.r, scenario.radio.eps_s
    gd, gh = scenario.drone.gamma_d, scenario.drone.gamma_h
    d_max = omni_d_max(r, h, gd, gh)
    d_min = omni_d_min(precision, h, i_w, eps_s, gd, gh)
    if not d_min < d_max / 2.0 - i_w:
        hints, suggestions = [], {}
        iw_max = _largest_iw(precision, h, eps_s, d_max, gd, gh)
        if iw_max is not None:
            suggestions["i_w"] = math.floor(iw_max * 100) / 100
            hints.append(f"use --iw <= {suggestions['i_w']:.2f}")
        h_max = _largest_h(precision, r, i_w, eps_s, gd, gh)
        if h_max is not None:
            suggestions["h"] = math.floor(h_max * 100) / 100
            hints.append(f"fly at --altitude <= {suggestions['h']:.2f}")
        if not hints:
            hints.append("ask for a coarser precision or use a longer range")
        raise InfeasibleError(
            f"Eq. (4.2) d_min < d_max/2 - I_w fails: d_min = {d_min:.2f} m for precision {precision:g} m, "
            f"but d_max/2 - I_w = {d_max / 2 - i_w:.2f} m (d_max = {d_max:.2f} m, I_w = {i_w:g} m): "
            + " or ".join(hints)
            + ".",
            constraint="Eq. (4.2)", suggestions=suggestions)
    qx, qy = scenario.area.qx, scenario.area.qy
    H = (d_max - d_min - 2.0 * i_w) / 2.0
    f_x = d_min / 2.0
    f_y = (d_max - i_w) * SQRT3 / 2.0
    L = 2.0 * i_w * math.ceil((qy + 2.0 * f_y) / (2.0 * i_w) - 1e-9)
    right_margin = float(math.floor((d_max - 2.0 * i_w) / 2.0))
    x0 = -f_x - H
    # S^0, S^1 outside Q (left), then scans every H until one lies within right_margin of Q_x.
    v = max(1, math.ceil((qx - right_margin - x0) / H - 1e-9))
    scans_x = tuple(float(x0 + k * H) for k in range(v + 1))
    return OmniDesign(
        precision=precision,
        h=h,
        r=r,
        eps_s=eps_s,
        i_w=i_w,
        qx=qx,
        qy=qy,
        d_min=d_min,
        d_max=d_max,
        beta_min=float(omni_beta_min(d_min, i_w)),
        inter_scan=H,
        f_x=f_x,
        f_y=f_y,
        scan_length=L,
        scans_x=scans_x,
        right_margin=right_margin,
        gamma_d=gd,
        gamma_h=gh,
    )


# ----------------------------------------------------------------------------------------------
# The static path, Sec. 4.3.1
# ----------------------------------------------------------------------------------------------


def waypoint_index(design: OmniDesign, scan: ArrayLike, number: ArrayLike) -> np.ndarray:
    """Index in the plan's flight order of waypoint ``number`` of scan ``scan`` (arrays ok).

    Even scans are flown bottom-up, odd scans top-down (Sec. 4.3.1).
    """
    scan = np.asarray(scan)
    number = np.asarray(number)
    m = design.waypoints_per_scan
    return scan * m + np.where(scan % 2 == 0, number, m - 1 - number)


def hover_rule() -> dict[str, int]:
    """OMNI's hover at each waypoint, as its plans carry it: none, beacons are sent on the fly (Sec. 4.3)."""
    from ..field.route import hover_params

    return hover_params()


def plan_omni(scenario: Scenario, precision: float, i_w: float) -> Plan:
    """OMNI's static path D (Sec. 4.3.1) as a :class:`Plan`.

    The drone starts at S = (-F_x - H, -F_y), flies scan S^0 bottom-up, moves right by H, flies
    S^1 top-down, and so on; after S^v it flies straight back to S (counted in the length).
    Waypoints every I_w on the scans, numbered bottom-up from 0, listed in flight order.

    Parameters
    ----------
    scenario : Scenario
        Area, radio range, eps_s and altitude (and the drone's position errors, Eq. 3.7).
    precision : float
        Required localization precision eps_L (m), guaranteed by Eq. (4.4).
    i_w : float
        Inter-waypoint distance I_w (m).

    Returns
    -------
    Plan
        Waypoints in flight order with their scan and number, the polyline flown, and the
        guarantee (d_min, d_max, beta_min, the precision).

    Raises
    ------
    InfeasibleError
        The precision cannot be met (Eq. 4.4) or the area does not admit the layout.

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario
    >>> plan = plan_omni(Scenario(Area(500, 500), Radio(r=150), Drone(h=15)), 0.3, 2.0)
    >>> round(plan.length), len(plan.waypoints), round(plan.guarantee.d_min, 2)
    (8216, 3411, 19.29)
    """
    d = omni_design(scenario, precision, i_w)
    check_waypoints(d.n_scans * d.waypoints_per_scan, "The OMNI plan")
    m = d.waypoints_per_scan
    ys = d.y0 + np.arange(m) * d.i_w
    wps, scans, numbers, poly = [], [], [], []
    top = d.y0 + d.scan_length
    for k, x in enumerate(d.scans_x):
        num = np.arange(m) if k % 2 == 0 else np.arange(m)[::-1]
        wps.append(np.column_stack([np.full(m, x), ys[num]]))
        scans.append(np.full(m, k))
        numbers.append(num)
        poly += [(x, d.y0), (x, top)] if k % 2 == 0 else [(x, top), (x, d.y0)]
    poly.append(d.start)
    params = {
        "area": [d.qx, d.qy],
        "r": d.r,
        "h": d.h,
        "eps_s": d.eps_s,
        "i_w": d.i_w,
        "precision": d.precision,
        "gamma_d": d.gamma_d,
        "gamma_h": d.gamma_h,
        "design": d.to_dict(),
        **hover_rule(),  # beacons on the fly (Sec. 4.3): no hover
        # sorties: cut between scans, a point's triple of Eqs. (4.5)/(4.6) in one sortie; the heading is free
        "scan_rule": "lattice", "scan_overlap": 1, "yaw": "free",
    }
    return Plan(
        algorithm="omni",
        waypoints=np.concatenate(wps),
        scan=np.concatenate(scans),
        number=np.concatenate(numbers),
        polyline=np.asarray(poly, float),
        altitude=d.h,
        guarantee=d.guarantee,
        params=params,
    )


def design_from_plan(plan: Plan) -> OmniDesign:
    """Rebuild the :class:`OmniDesign` of an OMNI plan (e.g. one loaded from JSON).

    ``plan`` is in its canonical frame (:func:`skyloc.planning.frames.canonical`); ``params["area"]``
    is the rectangle its scans were laid over (a field's bounding rectangle for a field plan).
    """
    if plan.algorithm != "omni":
        raise ParameterError(
            f"Plan is a {plan.algorithm!r} plan, not an OMNI plan: plan it with `skyloc plan omni`."
        )
    p = plan.params
    try:
        sc = Scenario(
            Area(*p["area"]),
            Radio(r=p["r"], eps_s=p["eps_s"]),
            Drone(h=p["h"], gamma_d=p.get("gamma_d", 0.0), gamma_h=p.get("gamma_h", 0.0)),
        )
        design = omni_design(sc, p["precision"], p["i_w"])
    except KeyError as exc:
        raise ParameterError(
            f"OMNI plan lacks parameter {exc}; re-plan it with `skyloc plan omni`."
        ) from None
    # The protocol addresses waypoints by (scan, number) of the rebuilt lattice: an edited or stale
    # plan file whose waypoints are elsewhere would silently range from the wrong places.
    scan, number = plan.scan, plan.number
    ok: bool | np.bool_ = (
        plan.n_waypoints > 0
        and (scan >= 0).all() and (scan < design.n_scans).all()
        and (number >= 0).all() and (number < design.waypoints_per_scan).all()
    )
    if ok:
        lattice = np.column_stack([np.asarray(design.scans_x)[scan], design.y0 + number * design.i_w])
        keys = np.sort(scan * design.waypoints_per_scan + number)  # distinct (np.unique loads numpy.ma)
        ok = np.allclose(plan.waypoints, lattice, atol=1e-6) and bool((keys[1:] != keys[:-1]).all())
    if not ok:
        raise InputFileError(
            "OMNI plan's waypoints do not match its parameters (edited or stale file); "
            "re-plan it with `skyloc plan omni`."
        )
    return design


# ----------------------------------------------------------------------------------------------
# Tessellation and ranging waypoints, Secs. 4.3.2-4.3.3
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RangingWaypoints:
    """The ranging waypoints of points, Eqs. (4.5)/(4.6).

    scan : (n, 3) scan indices of w_1, w_2, w_3 (w_1, w_3 on the anchor scan, w_2 one scan left).
    number : (n, 3) waypoint numbers (bottom-up from 0) of w_1, w_2, w_3.
    xy : (n, 3, 2) their ground positions.
    vertex : (n, 2) the lattice vertex V whose diamond Delta(V) holds the point.
    case : (n,) 45 where Eq. (4.5) applies (anchor S^{sigma-1}), 46 for Eq. (4.6) (anchor S^sigma).
    sigma : (n,) sigma(P) = floor((x + F_x)/H) + 1, the scan on the left of P.
    valid : (n,) all three waypoints exist on the path (scan 0..v, number 0..L/I_w).
    """

    scan: np.ndarray
    number: np.ndarray
    xy: np.ndarray
    vertex: np.ndarray
    case: np.ndarray
    sigma: np.ndarray
    valid: np.ndarray


def omni_ranging_waypoints(points: ArrayLike, design: OmniDesign) -> RangingWaypoints:
    """The three ranging waypoints of each point (Sec. 4.3.3, Eqs. 4.5 and 4.6), vectorized.

    sigma = floor((x + F_x)/H) + 1 is the scan on the left of P. If x - x_sigma < d_min/2 (Eq. 4.5)
    the anchor scan is a = sigma - 1, else (Eq. 4.6) a = sigma. With dx = x - x_a and y' = y - y_0
    (measured from waypoint 0 of the scan) the diamond of the lattice of stripe M_R^a holding P
    is delimited by the lines of slope +sqrt(3) through the even waypoint V_S and of slope
    -sqrt(3) through V_N, where (our derivation from Theorem 3; the printed formula is garbled)

        y_1 = 2 I_w floor((y' - sqrt(3) dx) / (2 I_w)),   y_3 = 2 I_w ceil((y' + sqrt(3) dx) / (2 I_w)),
        y_2 = (y_1 + y_3) / 2,

    w_1 = (x_a, y_1) = V_S, w_3 = (x_a, y_3) = V_N, w_2 = (x_{a-1}, y_2) = V'' (the projection of
    the vertex V on the previous scan). Points are first clamped to Q (sensors lie in Q).
    """
    d = design
    p = np.asarray(points, float).reshape(-1, 2)
    x = np.clip(p[:, 0], 0.0, d.qx)
    y = np.clip(p[:, 1], 0.0, d.qy)
    xs = np.asarray(d.scans_x)
    v = len(xs) - 1
    H, iw2 = d.inter_scan, 2.0 * d.i_w
    sigma = np.floor((x + d.f_x) / H).astype(np.int64) + 1
    sigma = np.clip(sigma, 1, v + 1)
    x_sigma = xs[0] + sigma * H  # also defined for sigma = v + 1 (a scan that is not flown)
    case45 = ((x - x_sigma) < d.d_min / 2.0) | (sigma == v + 1)
    case45 &= sigma >= 2
    anchor = np.where(case45, sigma - 1, sigma)
    dx = x - xs[anchor]
    yl = y - d.y0
    t1 = np.floor((yl - SQRT3 * dx) / iw2)
    t3 = np.ceil((yl + SQRT3 * dx) / iw2)
    n1 = (2 * t1).astype(np.int64)
    n3 = (2 * t3).astype(np.int64)
    n2 = (n1 + n3) // 2
    scan = np.stack([anchor, anchor - 1, anchor], 1)
    number = np.stack([n1, n2, n3], 1)
    xa = xs[anchor]
    xy = np.stack(
        [
            np.stack([xa, n1 * d.i_w + d.y0], 1),
            np.stack([xs[anchor - 1], n2 * d.i_w + d.y0], 1),
            np.stack([xa, n3 * d.i_w + d.y0], 1),
        ],
        1,
    )
    vertex = np.stack([xa + (n3 - n1) * d.i_w / (2.0 * SQRT3), n2 * d.i_w + d.y0], 1)
    m = d.waypoints_per_scan
    valid = (
        (scan.min(1) >= 0) & (scan.max(1) <= v) & (number.min(1) >= 0) & (number.max(1) <= m - 1)
    )
    return RangingWaypoints(
        scan=scan,
        number=number,
        xy=xy,
        vertex=vertex,
        case=np.where(case45, 45, 46),
        sigma=sigma,
        valid=valid,
    )


def omni_diamond(vertex: ArrayLike, i_w: float) -> np.ndarray:
    """Vertices C_V, D_V, A_V, B_V (clockwise from V) of the diamond Delta(V), Sec. 4.3.2: (n, 4, 2).

    C_V = V, D_V = V + (-I_w/sqrt3, -I_w), A_V = V + (-2 I_w/sqrt3, 0), B_V = V + (-I_w/sqrt3, I_w).
    """
    v = np.asarray(vertex, float).reshape(-1, 2)
    off = np.array([[0.0, 0.0], [-i_w / SQRT3, -i_w], [-2 * i_w / SQRT3, 0.0], [-i_w / SQRT3, i_w]])
    return v[:, None, :] + off[None]


def omni_ranging_waypoints_reference(point: Sequence[float] | np.ndarray,
                                     design: OmniDesign) -> tuple[list[int], list[int]]:
    """Literal one-point oracle of :func:`omni_ranging_waypoints`: brute force over the lattice.

    Picks the anchor scan by the rule of Eqs. (4.5)/(4.6), then tries every pair of even
    waypoints (V_S, V_N) of that scan whose lines up(V_S, sqrt3) and dw(V_N, -sqrt3) meet at a
    vertex V, and returns the one whose diamond Delta(V) contains P (point-in-polygon test).
    Returns ``([scan_1, scan_2, scan_3], [number_1, number_2, number_3])``.
    """
    d = design
    x = min(max(float(point[0]), 0.0), d.qx)
    y = min(max(float(point[1]), 0.0), d.qy)
    v = d.n_scans - 1
    H = d.inter_scan
    sigma = min(max(math.floor((x + d.f_x) / H) + 1, 1), v + 1)
    x_sigma = d.scans_x[0] + sigma * H
    case45 = ((x - x_sigma) < d.d_min / 2.0 or sigma == v + 1) and sigma >= 2
    a = sigma - 1 if case45 else sigma
    xa = d.scans_x[a]
    dx = x - xa
    # Candidate even waypoints: within 4 I_w of where the +-sqrt3 lines through P meet the scan
    # (may lie beyond the path, so out-of-path choices show up as such).
    lo_s = math.floor((y - SQRT3 * dx - d.y0) / d.i_w) - 4
    lo_n = math.floor((y + SQRT3 * dx - d.y0) / d.i_w) - 4
    for ns in range(lo_s + lo_s % 2, lo_s + 10, 2):
        ys = d.y0 + ns * d.i_w
        for nn in range(lo_n + lo_n % 2, lo_n + 10, 2):
            if nn <= ns:
                continue
            yn = d.y0 + nn * d.i_w
            xv = xa + (yn - ys) / (2 * SQRT3)
            if not (xv - 2 * d.i_w / SQRT3 - 1e-9 <= x <= xv + 1e-9):
                continue
            yv = (ys + yn) / 2
            dia = omni_diamond([[xv, yv]], d.i_w)[0]
            if _in_convex(dia, (x, y)):
                return [a, a - 1, a], [ns, (ns + nn) // 2, nn]
    raise AssertionError("no diamond holds the point")  # pragma: no cover


def _in_convex(poly: np.ndarray, pt, tol: float = 1e-9) -> bool:
    """Point in a convex polygon given clockwise (closed, with tolerance)."""
    px, py = pt
    for i in range(len(poly)):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % len(poly)]
        cross = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)
        if cross > tol * max(1.0, math.hypot(x2 - x1, y2 - y1)):
            return False
    return True
