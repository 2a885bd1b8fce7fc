"""Gain functions of directional antennas and the optimal power for mesh connectivity (ch. 6).

Two families of azimuthal gain functions ``G: [-pi, pi] -> R+`` (zero behind the antenna,
symmetric, decreasing away from the orientation):

* the *fading* model ``G_f^n(psi) = G_f^n(0) cos^n(psi)`` on ``|psi| < pi/2`` (Eq. (6.2)) with
  the normalization ``G_f^n(0)`` of Eq. (6.3);
* the *ideal* sector ``G_i^theta(psi) = 2 / (1 - cos theta)`` on ``|psi| <= theta`` (Eq. (6.4)).

An omnidirectional unit gain (:class:`OmniGain`) is the reference of Gupta and Kumar.

Distances are expressed through ``r_o`` (Eq. (6.5)) and powers through ``alpha`` (transmission
power ``alpha * P_T^o``, Eq. (6.6)). A pair at distance ``r`` whose antennas see each other under the
angles ``beta_1`` (transmitter) and ``beta_2`` (receiver) communicates iff (Friis, Eq. (6.7))::

    r^2 <= alpha * r_o^2 * G(beta_1) * G(beta_2),

which is symmetric: both directions of a link see the same gains (reciprocity).

Closed forms derived here (used beside the literal numerical integrals of the thesis):

* averaging Eq. (6.11) over ``x`` first gives ``gamma_G = (E[G(beta)] / G(0))^2`` with ``beta``
  uniform on ``[-pi, pi]``; for the fading family ``E[G]/G(0) = C(n, n/2) / 2^(n+1)``, so
  ``gamma_f(n) = (C(n, n/2) / 2^(n+1))^2 ~ 1 / (2 pi n)``; for the ideal sector ``theta^2 / pi^2``;
* hence ``alpha_f*(n) = 1 / (gamma_f G(0)^2) = 1 / E[G]^2`` (Eq. (6.13)).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy import integrate
from scipy.special import gammaln

from .._validate import check_int, check_positive, check_range
from ..exceptions import ParameterError

__all__ = [
    "TABLE_6_1_N",
    "FadingGain",
    "IdealGain",
    "OmniGain",
    "alpha_opt_fading",
    "alpha_opt_ideal",
    "fading_g0",
    "fading_gain",
    "fading_gamma",
    "half_power_beamwidth",
    "ideal_g0",
    "ideal_gain",
    "max_range",
    "omni_radius",
    "table_6_1",
    "theta_of_n",
]

#: The rows of Table 6.1.
TABLE_6_1_N = (16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192)


def _check_n(n: int, where: str) -> int:
    n = check_int("n", n, where, minimum=2)
    if n % 2:
        raise ParameterError(f"The 'n' parameter of {where} must be an even integer >= 2 "
                             f"(Eq. (6.2)). Got {n!r} instead.")
    return n


def _check_theta(theta: float, where: str) -> float:
    return check_range("theta", theta, where, 0.0, math.pi / 2, lo_open=True)


def _log_central_binomial_over_pow2(n: int) -> float:
    """``log(C(n, n/2) / 2^n)`` without overflow."""
    return float(gammaln(n + 1) - 2 * gammaln(n / 2 + 1) - n * math.log(2.0))


def fading_g0(n: int) -> float:
    """Peak gain ``G_f^n(0) = (n+1)^2 / (pi H(n/2)^2)``, ``H(k) = (k+1)/4^(k+1) C(2(k+1), k+1)``.

    Eq. (6.3); evaluated with log-gamma so it holds for any even ``n``
    (5.09, 9.05, 13.038 for n = 2, 4, 6; about ``2n + 1`` for large ``n``).
    """
    n = _check_n(n, "fading_g0")
    k1 = n / 2 + 1  # k + 1
    log_h = math.log(k1) - k1 * math.log(4.0) + float(gammaln(2 * k1 + 1) - 2 * gammaln(k1 + 1))
    return (n + 1) ** 2 / (math.pi * math.exp(2 * log_h))


def fading_gain(psi: ArrayLike, n: int) -> np.ndarray | float:
    """``G_f^n(psi) = G_f^n(0) cos^n(psi)`` for ``|psi| < pi/2``, 0 otherwise (Eq. (6.2)).

    ``psi`` (radians) is wrapped to ``[-pi, pi]`` first.
    """
    g0 = fading_g0(n)
    p = _wrap(np.asarray(psi, dtype=float))
    c = np.cos(p)
    out = np.where(np.abs(p) < math.pi / 2, g0 * np.clip(c, 0.0, None) ** n, 0.0)
    return out if out.ndim else float(out)


def ideal_g0(theta: float) -> float:
    """Gain of the ideal sector of half-width ``theta``: ``2 / (1 - cos theta)`` (Eq. (6.4))."""
    theta = _check_theta(theta, "ideal_g0")
    return 2.0 / (1.0 - math.cos(theta))


def ideal_gain(psi: ArrayLike, theta: float) -> np.ndarray | float:
    """``G_i^theta(psi) = 2/(1 - cos theta)`` for ``|psi| <= theta``, 0 otherwise (Eq. (6.4))."""
    g0 = ideal_g0(theta)
    p = _wrap(np.asarray(psi, dtype=float))
    out = np.where(np.abs(p) <= theta, g0, 0.0)
    return out if out.ndim else float(out)


def theta_of_n(n: int) -> float:
    """Half of the half-power beamwidth: ``theta(n) = arccos(2^(-1/n))`` (Sec. 6.4.1, radians)."""
    n = _check_n(n, "theta_of_n")
    return math.acos(2.0 ** (-1.0 / n))


def half_power_beamwidth(n: int) -> float:
    """Half-power beamwidth ``2 chi = 2 arccos(2^(-1/n))`` of the fading gain (Sec. 6.4.1, radians)."""
    return 2.0 * theta_of_n(n)


def omni_radius(m: int, c: float = 0.0) -> float:
    """Gupta–Kumar radius ``r_o(m) = sqrt((log m + c) / (m pi))`` in the unit-AREA disc (Eq. (6.5)).

    The disc has area 1 (radius ``1/sqrt(pi)``), so ``pi r_o^2 = (log m + c)/m`` is the share of
    the disc a node reaches.
    """
    m = check_int("m", m, "omni_radius", minimum=2)
    v = math.log(m) + float(c)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"The 'c' parameter of omni_radius must be > -log(m) = {-math.log(m):.4g} "
                             f"(Eq. (6.5)). Got {c!r} instead.")
    return math.sqrt(v / (m * math.pi))


def max_range(alpha: float, g0: float, r_o: float) -> float:
    """Maximum communication distance ``r_G(alpha) = sqrt(alpha) G(0) r_o`` (Eq. (6.8))."""
    alpha = check_positive("alpha", alpha, "max_range")
    return math.sqrt(alpha) * float(g0) * float(r_o)


def fading_gamma(n: int) -> float:
    """Closed form of Eq. (6.11) for the fading model: ``(C(n, n/2) / 2^(n+1))^2``.

    Derivation: with ``z = x / (sqrt(alpha) r_o)`` uniform in area on ``[0, G(0)]``,
    ``P(z^2 <= G(b1) G(b2)) = G(b1) G(b2) / G(0)^2``, so ``gamma = (E[G] / G(0))^2`` and
    ``E[cos^n] = (1/2pi) int_{-pi/2}^{pi/2} cos^n = C(n, n/2) / 2^(n+1)``.
    """
    n = _check_n(n, "fading_gamma")
    return math.exp(2 * (_log_central_binomial_over_pow2(n) - math.log(2.0)))


def alpha_opt_fading(n: int) -> float:
    """Optimal power ``alpha_f*(n) = 1 / (gamma_f G_f^n(0)^2)`` (Eq. (6.13))."""
    return 1.0 / (fading_gamma(n) * fading_g0(n) ** 2)


def alpha_opt_ideal(theta: float) -> float:
    """Optimal power ``alpha_i*(theta) = (pi (1 - cos theta) / (2 theta))^2`` (Eq. (6.14))."""
    theta = _check_theta(theta, "alpha_opt_ideal")
    return (math.pi * (1.0 - math.cos(theta)) / (2.0 * theta)) ** 2


def _wrap(a):
    # leave angles already in [-pi, pi] untouched (bit for bit), wrap the others
    return np.where(np.abs(a) <= np.pi, a, (a + np.pi) % (2 * np.pi) - np.pi)


@dataclass(frozen=True)
class FadingGain:
    """The fading gain ``G_f^n`` (Eqs. (6.2), (6.3)); ``n`` even >= 2."""

    n: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "n", _check_n(self.n, "FadingGain"))

    kind = "fading"

    @property
    def g0(self) -> float:
        """Peak gain ``G_f^n(0)`` (Eq. (6.3))."""
        return fading_g0(self.n)

    def __call__(self, psi: ArrayLike) -> np.ndarray | float:
        """Gain at relative angle ``psi`` (Eq. (6.2))."""
        return fading_gain(psi, self.n)

    def inverse(self, x: ArrayLike) -> np.ndarray | float:
        """``G^{-1}(x) >= 0`` (the thesis's convention); NaN where ``x > G(0)``, pi/2 where ``x <= 0``."""
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(x > 0, (np.maximum(x, 0) / self.g0) ** (1.0 / self.n), 0.0)
            out = np.where(c <= 1.0, np.arccos(np.minimum(c, 1.0)), np.nan)
        return out if out.ndim else float(out)

    @property
    def theta(self) -> float:
        """Matching ideal half-width ``theta(n)`` (half the half-power beamwidth)."""
        return theta_of_n(self.n)

    @property
    def gamma(self) -> float:
        """Pair connection probability ``gamma_G`` in closed form (see :func:`fading_gamma`)."""
        return fading_gamma(self.n)

    @property
    def alpha_opt(self) -> float:
        """Optimal power level ``alpha_f*(n)`` (Eq. (6.13))."""
        return alpha_opt_fading(self.n)

    def pair_probability_normalized(self, s: float) -> float:
        """``g_G`` of Eq. (6.9) at normalized distance ``s = r / r_G(alpha)`` in ``[0, 1]``.

        ``g = 1/(2 pi^2) int_{-b}^{b} G^{-1}(r^2 / (alpha r_o^2 G(b1))) db1`` with
        ``b = G^{-1}(r^2/(alpha r_o^2 G(0)))``; for the fading gain
        ``G^{-1}(r^2/(alpha r_o^2 G(b1))) = arccos(s^(2/n) / cos b1)``.
        """
        s = float(s)
        if s <= 0.0:
            return 0.25  # both antennas face each other's half-plane
        if s >= 1.0:
            return 0.0
        q = s ** (2.0 / self.n)  # cos of the largest |b1|
        b = math.acos(q)

        def inner(b1: float) -> float:
            return math.acos(min(1.0, q / math.cos(b1)))

        val, _ = integrate.quad(inner, -b, b, limit=200, epsabs=0.0, epsrel=1e-11)
        return val / (2 * math.pi ** 2)

    def pair_probability(self, r: ArrayLike, alpha: float, r_o: float) -> np.ndarray | float:
        """Connection probability ``g_G(r)`` of two nodes at distance ``r`` (Eq. (6.9), quadrature)."""
        rmax = max_range(alpha, self.g0, r_o)
        f = np.vectorize(lambda x: self.pair_probability_normalized(x / rmax), otypes=[float])
        out = f(np.asarray(r, dtype=float))
        return out if out.ndim else float(out)

    def gamma_numeric(self) -> float:
        """``gamma_G`` by literal numerical integration of Eq. (6.11) over Eq. (6.9).

        With ``s = x / r_G(alpha)``: ``gamma = int_0^1 g(s) 2 s ds`` (independent of ``alpha``).
        """
        return _gamma_numeric_fading(self.n)

    def max_range(self, alpha: float, r_o: float) -> float:
        """``r_G(alpha)`` (Eq. (6.8))."""
        return max_range(alpha, self.g0, r_o)


@lru_cache(maxsize=64)
def _gamma_numeric_fading(n: int) -> float:
    gain = FadingGain(n)
    # g(s) falls like log(1/s)/(pi n) away from 0; split the range geometrically to help quad.
    edges = [0.0] + [10.0 ** (-k) for k in range(8, 0, -1)] + [1.0]
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        v, _ = integrate.quad(lambda s: gain.pair_probability_normalized(s) * 2 * s, a, b,
                              limit=200, epsabs=0.0, epsrel=1e-9)
        total += v
    return total


@dataclass(frozen=True)
class IdealGain:
    """The ideal sector gain ``G_i^theta`` of half-width ``theta`` in ``(0, pi/2]`` (Eq. (6.4))."""

    theta: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "theta", _check_theta(self.theta, "IdealGain"))

    kind = "ideal"

    @classmethod
    def matching(cls, n: int) -> IdealGain:
        """The ideal sector of half-width ``theta(n)`` associated with the fading gain ``n``."""
        return cls(theta_of_n(n))

    @property
    def g0(self) -> float:
        """Uniform in-beam gain ``2 / (1 - cos theta)`` (Eq. (6.4))."""
        return ideal_g0(self.theta)

    def __call__(self, psi: ArrayLike) -> np.ndarray | float:
        """Gain at relative angle ``psi`` (Eq. (6.4))."""
        return ideal_gain(psi, self.theta)

    @property
    def gamma(self) -> float:
        """``gamma_{G_i} = theta^2 / pi^2`` (Eq. (6.11) with Eq. (6.10))."""
        return self.theta ** 2 / math.pi ** 2

    @property
    def alpha_opt(self) -> float:
        """Optimal power level ``alpha_i*(theta)`` (Eq. (6.14))."""
        return alpha_opt_ideal(self.theta)

    def pair_probability(self, r: ArrayLike, alpha: float, r_o: float) -> np.ndarray | float:
        """``g(r) = theta^2/pi^2`` for ``0 < r <= r_i(alpha)``, else 0 (Eq. (6.10))."""
        rmax = max_range(alpha, self.g0, r_o)
        r = np.asarray(r, dtype=float)
        out = np.where((r > 0) & (r <= rmax), self.gamma, 0.0)
        return out if out.ndim else float(out)

    def gamma_numeric(self, n_psi: int = 100_000, n_s: int = 400) -> float:
        """Eq. (6.11) evaluated from the gain function itself (checks the closed form theta^2/pi^2).

        A pair at normalized distance s = r / r_i(alpha) links when G(psi_1) G(psi_2) >= (s G(0))^2
        (Eq. (6.7)); with independent uniform orientations its probability is the share of
        (psi_1, psi_2) pairs doing so, computed on a midpoint grid of psi by sorting, and
        integrated over s with the weight 2 s of Eq. (6.11).
        """
        psi = (np.arange(n_psi) + 0.5) / n_psi * 2 * math.pi - math.pi
        g = np.sort(np.asarray(self(psi), float) / self.g0)
        pos = g[g > 0]
        s = (np.arange(n_s) + 0.5) / n_s
        prob = np.empty(n_s)
        for k, sk in enumerate(s):
            # P(g1 g2 >= sk^2) = mean over g1 > 0 of P(g2 >= sk^2 / g1)
            need = sk * sk / pos
            prob[k] = np.sum(n_psi - np.searchsorted(g, need * (1 - 1e-12), side="left")) / n_psi ** 2
        return float(np.sum(prob * 2 * s) / n_s)

    def max_range(self, alpha: float, r_o: float) -> float:
        """``r_i(alpha)`` (Eq. (6.8))."""
        return max_range(alpha, self.g0, r_o)


@dataclass(frozen=True)
class OmniGain:
    """Unit gain in every direction: the Gupta–Kumar random geometric graph (``gamma = 1``)."""

    kind = "omni"

    @property
    def g0(self) -> float:
        """G(0) = 1."""
        return 1.0

    def __call__(self, psi: ArrayLike) -> np.ndarray | float:
        """G(psi) = 1 for every angle psi (float or array)."""
        out = np.ones_like(np.asarray(psi, dtype=float))
        return out if out.ndim else float(out)

    @property
    def gamma(self) -> float:
        """gamma_G = 1: every node within the radius is linked."""
        return 1.0

    @property
    def alpha_opt(self) -> float:
        """``alpha = 1``: the omnidirectional power ``P_T^o`` of Eq. (6.6)."""
        return 1.0

    def max_range(self, alpha: float, r_o: float) -> float:
        """r_G(alpha) = sqrt(alpha) r_o, Eq. (6.8) with G(0) = 1."""
        return max_range(alpha, 1.0, r_o)


def table_6_1(ns: Iterable[int] = TABLE_6_1_N, numeric: bool = False) -> list[dict]:
    """Rows of Table 6.1: ``n, theta_deg, g0_fading, gamma_ideal, alpha_ideal, gamma_fading, alpha_fading``.

    ``gamma_fading`` is the closed form; with ``numeric=True`` each row also carries
    ``gamma_fading_numeric`` (Eq. (6.11) by quadrature) and ``alpha_fading_numeric``.
    """
    rows = []
    for n in ns:
        f = FadingGain(int(n))
        i = IdealGain.matching(f.n)
        row = {"n": f.n, "theta_deg": math.degrees(i.theta), "g0_fading": f.g0,
               "gamma_ideal": i.gamma, "alpha_ideal": i.alpha_opt,
               "gamma_fading": f.gamma, "alpha_fading": f.alpha_opt}
        if numeric:
            g = f.gamma_numeric()
            row["gamma_fading_numeric"] = g
            row["alpha_fading_numeric"] = 1.0 / (g * f.g0 ** 2)
        rows.append(row)
    return rows
