"""Ground error of a flying anchor and the localization precision it allows (ch. 3).

Notation (Sec. 3.2): a drone nominally at W = (0, 0, h) ranges a ground node P = (d, 0, 0).
The measured slant distance s' is affected by the instrumental error e_s (|e_s| <= eps_s), by
rolling (the actual drone is displaced horizontally by up to gamma_d) and by the altitude error
(up to gamma_h). The ground distance computed by the drone is sqrt(s'^2 - h^2); the ground error
E_d is its difference from the true d.

Two families of functions live here:

* the thesis's **approximations** (tangent-line linearization), Eqs. (3.1)-(3.7);
* the **exact worst case** from the geometry, maximizing over the rolling direction psi, the
  sign of e_s and the sign of the altitude error, so the approximations can be checked.

All functions broadcast over numpy arrays. The four of the root API (Eqs. 3.1, 3.6, 3.9 and the
exact worst case) are typed by overloads: floats give a numpy float64 (a float), anything else
an array.
"""

from __future__ import annotations

from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ground_error_instrumental",
    "ground_error_rolling_exact",
    "ground_error_rolling_intermediate",
    "ground_error_rolling_strict",
    "ground_error_rolling_weak",
    "ground_error_rolling_tight",
    "ground_error_altitude",
    "ground_error_combined",
    "ground_error_signed",
    "ground_error_worst",
    "ground_error_worst_bruteforce",
    "localization_precision",
]


@overload
def ground_error_instrumental(d: float, h: float, eps_s: float) -> np.float64: ...
@overload
def ground_error_instrumental(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike) -> NDArray[np.float64]: ...
def ground_error_instrumental(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike
                              ) -> np.float64 | NDArray[np.float64]:
    """Instrumental ground error E_d(eps_s) = eps_s * sqrt(1 + h^2/d^2), Eq. (3.1).

    The slant error e_s, brought back to the ground by the tangent at the measured circle, grows
    by 1 / cos(alpha) (alpha the angle of incidence, Sec. 3.2.1). It diverges as d -> 0 when
    h > 0 (the drone right above the node); at h = 0 it is eps_s.

    Parameters
    ----------
    d : float or array_like
        Ground distance d between the drone's projection W' and the node P (m), >= 0.
    h : float or array_like
        Altitude h (m), >= 0.
    eps_s : float or array_like
        Instrumental slant precision eps_s (m).

    Returns
    -------
    ndarray
        E_d(eps_s) (m), broadcast over the inputs; ``inf`` where d = 0 and h > 0.

    See Also
    --------
    ground_error_combined : The same with the rolling and altitude precisions (Eq. 3.6).

    Examples
    --------
    >>> float(ground_error_instrumental(20.0, 15.0, 0.10))      # sqrt(1 + 15^2/20^2) = 1.25
    0.125
    >>> ground_error_instrumental([5.0, 20.0, 60.0], 15.0, 0.10).round(4)
    array([0.3162, 0.125 , 0.1031])
    """
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(d > 0, (np.asarray(h, float) / d) ** 2, np.where(np.asarray(h) > 0, np.inf, 0.0))
    return np.asarray(eps_s, float) * np.sqrt(1.0 + ratio)


def ground_error_rolling_exact(d: ArrayLike, h: float, eps_s: float, gamma_d: float, psi: float
                               ) -> NDArray[np.float64] | np.float64:
    """Linearized rolling + instrumental ground error for rolling direction psi (Sec. 3.2.1).

    E_d(gamma_d, eps_s) = |g^2 - 2 d g cos psi| sqrt(h^2+d^2) / ((s' + s) d) + E_d(eps_s), with
    s = sqrt(h^2+d^2), s' = sqrt(h^2 + d^2 - 2 d g cos psi + g^2): the last line of the
    derivation before Eq. (3.2). psi = pi means the drone rolls away from P.
    """
    d = np.asarray(d, float)
    s = np.hypot(h, d)
    sp = np.sqrt(h ** 2 + d ** 2 - 2 * d * gamma_d * np.cos(psi) + gamma_d ** 2)
    return (np.abs(gamma_d ** 2 - 2 * d * gamma_d * np.cos(psi)) * s / ((sp + s) * d)
            + ground_error_instrumental(d, h, eps_s))


def ground_error_rolling_intermediate(d: ArrayLike, h: float, eps_s: float, gamma_d: float
                                      ) -> NDArray[np.float64] | np.float64:
    """(gamma_d^2 + 2 d gamma_d) / (2 d) + E_d(eps_s): the bound before Eq. (3.2), for s' > s.

    The thesis prints the numerator as |gamma_d^2 - 2 d gamma_d|; rolling away from P
    (cos psi = -1) makes it gamma_d^2 + 2 d gamma_d, so the bound is gamma_d + gamma_d^2/(2d)
    + E_d(eps_s), which tends to Eq. (3.2) when gamma_d << d (docs/decisions/ch3.md).
    """
    d = np.asarray(d, float)
    return (gamma_d ** 2 + 2 * d * gamma_d) / (2 * d) + ground_error_instrumental(d, h, eps_s)


def ground_error_rolling_strict(d: ArrayLike, h: float, eps_s: float, gamma_d: float
                                ) -> NDArray[np.float64] | np.float64:
    """Strict rolling bound E_d(gamma_d, eps_s) <= |gamma_d| + E_d(eps_s), Eq. (3.2) (gamma_d << d)."""
    return np.abs(gamma_d) + ground_error_instrumental(d, h, eps_s)


def ground_error_rolling_weak(d: ArrayLike, h: float, eps_s: float, gamma_d: float
                              ) -> NDArray[np.float64] | np.float64:
    """Weak rolling bound E_d(gamma_d, eps_s) < 2 |gamma_d| + E_d(eps_s), Eq. (3.3) (drone rolls toward P)."""
    return 2 * np.abs(gamma_d) + ground_error_instrumental(d, h, eps_s)


def ground_error_rolling_tight(d: ArrayLike, h: float, eps_s: float, gamma_d: float, psi: float = 0.0
                               ) -> NDArray[np.float64] | np.float64:
    """Eq. (3.4): |gamma_d| s / s' + E_d(eps_s), which tends to |gamma_d| + E_d(eps_s) as gamma_d/d -> 0."""
    d = np.asarray(d, float)
    s = np.hypot(h, d)
    sp = np.sqrt(h ** 2 + d ** 2 - 2 * d * gamma_d * np.cos(psi) + gamma_d ** 2)
    return np.abs(gamma_d) * s / sp + ground_error_instrumental(d, h, eps_s)


def ground_error_altitude(d: ArrayLike, h: float, eps_s: float, gamma_h: float
                          ) -> NDArray[np.float64] | np.float64:
    """Altitude + instrumental ground error E_d(gamma_h, eps_s) ~ |gamma_h| h/d + E_d(eps_s), Eq. (3.5)."""
    d = np.asarray(d, float)
    with np.errstate(divide="ignore"):
        return np.abs(gamma_h) * h / d + ground_error_instrumental(d, h, eps_s)


@overload
def ground_error_combined(d: float, h: float, eps_s: float, gamma_d: float = ...,
                          gamma_h: float = ...) -> np.float64: ...
@overload
def ground_error_combined(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike, gamma_d: ArrayLike = ...,
                          gamma_h: ArrayLike = ...) -> NDArray[np.float64]: ...
def ground_error_combined(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike, gamma_d: ArrayLike = 0.0,
                          gamma_h: ArrayLike = 0.0) -> np.float64 | NDArray[np.float64]:
    """Combined ground error, Theorem 1, Eq. (3.6); evaluated at d = d_min it is Eq. (3.7).

    E_d(gamma_d, gamma_h, eps_s) ~ |gamma_d| + (h/d)|gamma_h| + |eps_s| sqrt(1 + h^2/d^2):
    the rolling bound of Eq. (3.2), the altitude term of Eq. (3.5) and the instrumental error of
    Eq. (3.1). An approximation (linearized, gamma_d and gamma_h << d); the exact worst case is
    :func:`ground_error_worst`.

    Parameters
    ----------
    d : float or array_like
        Ground distance d (m), > 0 (d = d_min gives the ground precision of Eq. 3.7).
    h : float or array_like
        Altitude h (m), >= 0.
    eps_s : float or array_like
        Instrumental slant precision eps_s (m).
    gamma_d, gamma_h : float or array_like, default 0
        Rolling and altitude precision (m).

    Returns
    -------
    ndarray
        E_d (m), broadcast over the inputs (``inf`` at d = 0 with h > 0).

    Examples
    --------
    >>> float(ground_error_combined(20.0, 15.0, 0.10))          # instrumental only: Eq. (3.1)
    0.125
    >>> float(ground_error_combined(20.0, 15.0, 0.10, gamma_d=1.0, gamma_h=1.0))   # 1 + 0.75 + 0.125
    1.875
    """
    d = np.asarray(d, float)
    with np.errstate(divide="ignore"):
        return (np.abs(gamma_d) + np.abs(gamma_h) * h / d
                + ground_error_instrumental(d, h, np.abs(eps_s)))


def ground_error_signed(d: ArrayLike, h: float, e_s: ArrayLike = 0.0, offset_x: ArrayLike = 0.0,
                        offset_y: ArrayLike = 0.0, offset_h: ArrayLike = 0.0) -> NDArray[np.float64] | np.float64:
    """Exact signed ground error for one realization of the errors (no linearization).

    The actual drone is at W~ = (offset_x, offset_y, h + offset_h) while it believes it is at
    W = (0, 0, h); the node is at P = (d, 0, 0). It measures s' = |W~ P| + e_s and computes the
    ground distance sqrt(s'^2 - h^2) (Secs. 3.2.1, 3.3.1). Returns that minus d. Where s' < h no
    ground distance exists; the ground distance is taken as 0 there (error = -d), matching the
    flag raised by :func:`skyloc.model.ranging.measure`.
    """
    d = np.asarray(d, float)
    s_meas = (np.sqrt((d - np.asarray(offset_x)) ** 2 + np.asarray(offset_y) ** 2 + (h + np.asarray(offset_h)) ** 2)
              + np.asarray(e_s))
    return np.sqrt(np.maximum(s_meas ** 2 - h ** 2, 0.0)) - d


@overload
def ground_error_worst(d: float, h: float, eps_s: float, gamma_d: float = ...,
                       gamma_h: float = ...) -> np.float64: ...
@overload
def ground_error_worst(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike, gamma_d: ArrayLike = ...,
                       gamma_h: ArrayLike = ...) -> NDArray[np.float64]: ...
def ground_error_worst(d: ArrayLike, h: ArrayLike, eps_s: ArrayLike, gamma_d: ArrayLike = 0.0,
                       gamma_h: ArrayLike = 0.0) -> np.float64 | NDArray[np.float64]:
    """Exact worst-case |ground error| over all admissible errors (closed form, no linearization).

    The computed ground distance sqrt(s'^2 - h^2) is increasing in s', so the extremes occur at
    the extremes of s'. The actual drone lies in the cylinder of radius gamma_d and half-height
    gamma_h around W (Fig. 3.2), and the distance to P is convex in the drone position, so
    s'_max = sqrt((d + gamma_d)^2 + (h + gamma_h)^2) + eps_s (rolling away, psi = pi, uplift,
    e_s = +eps_s) and s'_min = sqrt(max(d - gamma_d, 0)^2 + max(h - gamma_h, 0)^2) - eps_s.
    Checked against a brute-force maximization in :func:`ground_error_worst_bruteforce`; it is
    the exact counterpart of the approximations of Eqs. (3.1)-(3.7) (Sec. 3.2.1).

    Parameters
    ----------
    d : float or array_like
        True ground distance d (m), >= 0.
    h : float or array_like
        Altitude h (m), >= 0.
    eps_s : float or array_like
        Instrumental slant precision eps_s (m).
    gamma_d, gamma_h : float or array_like, default 0
        Rolling and altitude precision (m).

    Returns
    -------
    ndarray
        The maximum of |sqrt(s'^2 - h^2) - d| (m) over the admissible errors, broadcast over the
        inputs.

    Examples
    --------
    >>> round(float(ground_error_worst(20.0, 15.0, 0.10)), 4)   # Eq. (3.1) gives 0.125
    0.1251
    >>> round(float(ground_error_worst(20.0, 15.0, 0.10, 1.0, 1.0)), 4)   # Eq. (3.6) gives 1.875
    1.9088
    """
    d, h, eps_s = np.asarray(d, float), np.asarray(h, float), np.asarray(eps_s, float)
    gamma_d, gamma_h = np.asarray(gamma_d, float), np.asarray(gamma_h, float)
    s_hi = np.hypot(d + gamma_d, h + gamma_h) + eps_s
    s_lo = np.hypot(np.maximum(d - gamma_d, 0.0), np.maximum(h - gamma_h, 0.0)) - eps_s
    s_lo = np.maximum(s_lo, 0.0)
    g_hi = np.sqrt(np.maximum(s_hi ** 2 - h ** 2, 0.0)) - d
    g_lo = np.sqrt(np.maximum(s_lo ** 2 - h ** 2, 0.0)) - d
    return np.maximum(np.abs(g_hi), np.abs(g_lo))


def ground_error_worst_bruteforce(d: float, h: float, eps_s: float, gamma_d: float = 0.0, gamma_h: float = 0.0,
                                  n_psi: int = 721, n_rad: int = 11) -> float:
    """Reference for :func:`ground_error_worst`: maximize over a grid of psi, radius, and the signs.

    Scalar ``d`` only; slow and obviously correct.
    """
    psi = np.linspace(0.0, 2 * np.pi, n_psi)
    rad = np.linspace(0.0, gamma_d, n_rad)
    best = 0.0
    for e_s in (-eps_s, eps_s):
        for e_h in (-gamma_h, 0.0, gamma_h):
            for rr in rad:
                g = ground_error_signed(d, h, e_s, rr * np.cos(psi), rr * np.sin(psi), e_h)
                best = max(best, float(np.max(np.abs(g))))
    return best


@overload
def localization_precision(e_d: float, beta_min: float) -> np.float64: ...
@overload
def localization_precision(e_d: ArrayLike, beta_min: ArrayLike) -> NDArray[np.float64]: ...
def localization_precision(e_d: ArrayLike, beta_min: ArrayLike) -> np.float64 | NDArray[np.float64]:
    """Localization precision E_L = E_d / sin(beta_min / 2), Theorem 2, Eq. (3.9).

    The least-squares estimate lies in the star of the linearized measurement circles; its
    farthest vertex, at E_d / sin(beta_min / 2) from P, bounds the error (Lemma 1, Sec. 3.2.2).

    Parameters
    ----------
    e_d : float or array_like
        Ground precision E_d (m), e.g. :func:`ground_error_combined` at d_min (Eq. 3.7).
    beta_min : float or array_like
        The smallest of the three angles beta_1..beta_3 at P (Fig. 2.9), in radians, in (0, pi/3].

    Returns
    -------
    ndarray
        E_L (m), broadcast over the inputs.

    Examples
    --------
    >>> round(float(localization_precision(0.125, np.pi / 3)), 12)   # the best angle: E_L = 2 E_d
    0.25

    OMNI's d_min of Table 4.1 for eps_L = 0.3 m (h = 15 m, I_w = 2 m), with beta_min of Eq. (4.3):

    >>> d_min, i_w = 19.29, 2.0
    >>> beta = 2 * np.arctan(d_min / 2 / (np.sqrt(3) * d_min / 2 + 2 * i_w))
    >>> round(float(localization_precision(ground_error_instrumental(d_min, 15.0, 0.10), beta)), 3)
    0.3
    """
    return np.asarray(e_d, float) / np.sin(np.asarray(beta_min, float) / 2.0)
