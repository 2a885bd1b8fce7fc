"""The limits of the error model every planner meets: d_max (Eq. 4.1) and Theorem 1's precision floor.

One place for both numbers and their messages, shared by OMNI (ch. 4), DIR (ch. 7) and ``plan auto``.

* :func:`d_max` -- the largest ground distance at which a node is surely in range, Eq. (4.1),
  sqrt(r^2 - h^2); with drone position errors (an extension) the worst case
  sqrt(r^2 - (h + gamma_h)^2) - gamma_d, so that a nominal waypoint within d_max of a node is in
  range of it whatever the actual drone position.
* :func:`precision_floor` -- 2 (eps_s + gamma_d): as d_min -> infinity, E_d of Eq. (3.7) tends to
  eps_s + gamma_d (Theorem 1: "E_d cannot be smaller than the rolling precision gamma_d") and the
  angle bound to pi/3, so Eq. (3.9) (OMNI's Eq. 4.4 and DIR's Eq. 7.2 alike) tends to
  (eps_s + gamma_d) / sin(pi/6); every finite d_min gives more. :func:`check_floor` refuses a
  precision at or within a relative 1e-12 of the floor (docs/decisions/design.md, sec. 6): there
  the d_min that would meet it is beyond any field (it grows like 1 / (precision - floor)) and the
  root search of the planners would not end reliably in floating point.
"""

from __future__ import annotations

import math

from ..exceptions import InfeasibleError

__all__ = ["d_max", "precision_floor", "below_floor", "floor_message", "floor_suggestions", "check_floor",
           "FLOOR_RTOL"]

#: A precision within this relative distance of the floor counts as at the floor (module docstring).
FLOOR_RTOL = 1e-12


def d_max(r: float, h: float, gamma_d: float = 0.0, gamma_h: float = 0.0) -> float:
    """Largest ground distance of a node surely in range, Eq. (4.1): sqrt(r^2 - (h + gamma_h)^2) - gamma_d.

    Parameters
    ----------
    r : float
        Communication (slant) range (m).
    h : float
        Flight altitude (m).
    gamma_d, gamma_h : float, default 0
        The drone's rolling and altitude precision (m); 0 gives the thesis's sqrt(r^2 - h^2).

    Returns
    -------
    float
        d_max (m), > 0.

    Raises
    ------
    InfeasibleError
        h + gamma_h >= r (no ground point in range), or gamma_d eats the whole reach.

    Examples
    --------
    >>> round(d_max(150.0, 15.0), 4)    # Table 4.1's scenario
    149.2481
    >>> d_max(150.0, 15.0) == (150.0 ** 2 - 15.0 ** 2) ** 0.5
    True
    """
    hh = h + gamma_h
    if hh >= r:
        extra = f" (+ gamma_h = {gamma_h:g} m)" if gamma_h else ""
        raise InfeasibleError(f"Altitude h = {h:g} m{extra} is not below the range r = {r:g} m: fly lower than r.",
                              constraint="Eq. (4.1)")
    out = math.sqrt(r * r - hh * hh) - gamma_d
    if out <= 0:
        raise InfeasibleError(f"gamma_d = {gamma_d:g} m exceeds the ground reach {out + gamma_d:.2f} m: fly lower.",
                              constraint="Eq. (4.1)")
    return out


def precision_floor(eps_s: float, gamma_d: float = 0.0) -> float:
    """The precision no design can reach: 2 (eps_s + gamma_d) (Theorem 1 with Eq. 3.9; module docstring).

    Parameters
    ----------
    eps_s : float
        Instrumental slant precision (m).
    gamma_d : float, default 0
        Rolling (GPS) precision of the drone (m).

    Returns
    -------
    float

    Examples
    --------
    >>> precision_floor(0.1, 0.5)
    1.2
    """
    return 2.0 * (float(eps_s) + float(gamma_d))


def below_floor(precision: float, eps_s: float, gamma_d: float = 0.0) -> bool:
    """Whether ``precision`` is at (within :data:`FLOOR_RTOL`) or below :func:`precision_floor`.

    Examples
    --------
    >>> below_floor(0.2, 0.1), below_floor(0.2 * (1 + 1e-13), 0.1), below_floor(0.21, 0.1)
    (True, True, False)
    """
    return precision <= precision_floor(eps_s, gamma_d) * (1.0 + FLOOR_RTOL)


def floor_message(precision: float, eps_s: float, gamma_d: float, equation: str) -> str:
    """The one-line reason (with the numbers and a way out) of a precision at or below 2 (eps_s + gamma_d).

    Examples
    --------
    >>> floor_message(0.2, 0.1, 0.0, "Eq. (4.4)")[:60]
    'No d_min can guarantee eps_L = 0.2 m: Eq. (4.4) never goes b'
    """
    floor = precision_floor(eps_s, gamma_d)
    if gamma_d > 0:
        need = precision / 2.0 - eps_s
        gps = f", or a GPS with --gamma-d below {need:.3g} m (e.g. RTK)" if need > 0 else ""
        return (f"No d_min can guarantee eps_L = {precision:g} m: every ground distance carries up to "
                f"gamma_d + eps_s = {gamma_d:g} + {eps_s:g} m of error however far the node (Theorem 1, "
                f"Eq. 3.7) and the best angle (beta_min = 60 degrees, Eq. 3.9) doubles it, so {equation} "
                f"never goes below 2*(eps_s + gamma_d) = {floor:g} m at any altitude or I_w; ask for "
                f"--precision above {floor:g} m{gps}.")
    return (f"No d_min can guarantee eps_L = {precision:g} m: {equation} never goes below "
            f"2*(eps_s + gamma_d) = 2 eps_s = {floor:g} m (however large d_min); ask for a coarser "
            "precision or use a radio with a smaller eps_s.")


def floor_suggestions(precision: float, eps_s: float, gamma_d: float) -> dict[str, float]:
    """Parameter values that would meet the floor: a precision (cm up) and, if any, a gamma_d (mm down).

    Examples
    --------
    >>> floor_suggestions(1.0, 0.1, 0.5)
    {'precision': 1.21, 'gamma_d': 0.399}
    """
    out = {"precision": math.ceil(precision_floor(eps_s, gamma_d) * (1 + 1e-9) * 100) / 100}
    need = precision / 2.0 - eps_s
    if gamma_d > 0 and need > 0:
        out["gamma_d"] = math.floor(need * 0.999 * 1000) / 1000
    return out


def check_floor(precision: float, eps_s: float, gamma_d: float, equation: str, constraint: str | None = None) -> None:
    """Raise the :class:`InfeasibleError` of a precision :func:`below_floor` (constraint ``equation``).

    Parameters
    ----------
    precision, eps_s, gamma_d : float
        The request (m).
    equation : str
        The planner's precision equation, e.g. ``"Eq. (4.4)"`` (OMNI) or ``"Eq. (7.2)"`` (DIR).
    constraint : str, optional
        The error's ``constraint`` (default: ``equation``).

    Raises
    ------
    InfeasibleError
        With :func:`floor_message` and :func:`floor_suggestions`.

    Examples
    --------
    >>> check_floor(0.3, 0.1, 0.0, "Eq. (7.2)")   # above 2 eps_s: nothing to say
    """
    if below_floor(precision, eps_s, gamma_d):
        raise InfeasibleError(floor_message(precision, eps_s, gamma_d, equation), constraint=constraint or equation,
                              suggestions=floor_suggestions(precision, eps_s, gamma_d))
