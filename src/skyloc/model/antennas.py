"""Directional antennas of the DIR drone: sector beams and the six orientations (Sec. 7.2, Tab. 7.1).

A drone antenna transmits its beacon in a circular sector centred at the antenna, of radius r,
beamwidth 2 theta and orientation psi (Fig. 7.2). The DIR drone has six of them, psi = d pi / 3
for d = 0..5 (Fig. 7.3), each one a pair (type, polarity) and a slot R[d] of the node's
register (Tab. 7.1). On the ground we test the sector on the ground projection: a node P is in
the sector of waypoint w with orientation psi when the direction of P - w is within theta of psi
and P is within the radius (the slant range r, i.e. the ground distance d_max = sqrt(r^2 - h^2),
Eq. (4.1), when the drone flies at altitude h).

Lines of the three types, modulo pi: hor at 0, up at pi/3, dw at 2 pi/3. Two measurements of
different types therefore come from lines at least pi/3 - 2 theta apart at P, which is what
Theorem 7 needs (``beta_min >= pi/3 - 2 theta``).

(The gain models of ch. 6, Eqs. (6.2)-(6.4), live in :mod:`skyloc.model.gain`.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_positive, check_range

__all__ = [
    "N_ORIENTATIONS",
    "ORIENTATIONS",
    "TYPES",
    "TYPE_INDEX",
    "Orientation",
    "Sector",
    "half_beamwidth",
    "in_sector",
    "orientation_angles",
    "orientation_types",
    "sector_index",
]


@dataclass(frozen=True)
class Orientation:
    """One row of Tab. 7.1: register slot ``index`` (= d), angle psi = d pi / 3, type and polarity."""

    index: int
    psi: float
    type: str
    polarity: str

    @property
    def name(self) -> str:
        """``"hor+"``, ``"up-"``, ... (the notation of Sec. 7.3.2)."""
        return f"{self.type}{self.polarity}"


#: Tab. 7.1, in register order R[0..5].
ORIENTATIONS: tuple[Orientation, ...] = (
    Orientation(0, 0.0, "hor", "+"),
    Orientation(1, math.pi / 3, "up", "+"),
    Orientation(2, 2 * math.pi / 3, "dw", "-"),
    Orientation(3, math.pi, "hor", "-"),
    Orientation(4, 4 * math.pi / 3, "up", "-"),
    Orientation(5, 5 * math.pi / 3, "dw", "+"),
)
N_ORIENTATIONS = len(ORIENTATIONS)
#: The three orientation types, in the order of their line direction modulo pi (0, pi/3, 2 pi/3).
TYPES: tuple[str, ...] = ("hor", "up", "dw")
TYPE_INDEX = {t: i for i, t in enumerate(TYPES)}


def orientation_angles() -> np.ndarray:
    """The angles psi of the six orientations, indexed by register slot (Tab. 7.1)."""
    return np.array([o.psi for o in ORIENTATIONS])


def orientation_types() -> np.ndarray:
    """Type index (0 hor, 1 up, 2 dw) of each register slot: ``d mod 3`` (Tab. 7.1)."""
    return np.array([TYPE_INDEX[o.type] for o in ORIENTATIONS], dtype=np.int64)


def half_beamwidth(i_w: float, d_min: float) -> float:
    """Half beamwidth theta = arctan((I_w / 2) / d_min), Eq. (7.1) (Theorem 6).

    With it a hor sector covers, at distance d_min from its scan, a segment of length I_w: the
    sectors of consecutive waypoints (I_w apart) leave no gap.
    """
    i_w = check_positive("i_w", i_w, "half_beamwidth")
    d_min = check_positive("d_min", d_min, "half_beamwidth")
    return math.atan2(i_w / 2.0, d_min)


@dataclass(frozen=True)
class Sector:
    """A circular sector of ground radius ``radius``, half beamwidth ``theta`` and orientation ``psi`` (Fig. 7.2)."""

    radius: float
    theta: float
    psi: float

    def __post_init__(self) -> None:
        check_positive("radius", self.radius, "Sector")
        check_range("theta", self.theta, "Sector", 0.0, math.pi, lo_open=True)

    def contains(self, center: ArrayLike, points: ArrayLike) -> np.ndarray:
        """True where ``points`` (n, 2) lie in the sector centred at ``center`` (2,) or (n, 2)."""
        return in_sector(center, points, self.psi, self.theta, self.radius)


def _wrap(a):
    """Angle difference wrapped to [-pi, pi)."""
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def in_sector(centers: ArrayLike, points: ArrayLike, psi: ArrayLike, theta: float,
              radius: float = np.inf) -> np.ndarray:
    """Vectorized sector test: |angle(P - w) - psi| <= theta and |P - w| <= radius (Fig. 7.2).

    Broadcasts ``centers`` (..., 2), ``points`` (..., 2) and ``psi`` (...). A point at the centre
    is in no sector (its direction is undefined).
    """
    c = np.asarray(centers, float)
    p = np.asarray(points, float)
    dx = p[..., 0] - c[..., 0]
    dy = p[..., 1] - c[..., 1]
    return in_sector_polar(np.arctan2(dy, dx), np.hypot(dx, dy), psi, theta, radius)


def in_sector_polar(bearing, dist, psi, theta: float, radius: float = np.inf) -> np.ndarray:
    """:func:`in_sector` given each point's bearing ``arctan2(dy, dx)`` and distance from its centre.

    For testing many orientations on the same pairs with one ``arctan2`` (the DIR checker).
    """
    dev = np.abs(_wrap(np.asarray(bearing, float) - np.asarray(psi, float)))
    d = np.asarray(dist, float)
    return (dev <= theta) & (d <= radius) & (d > 0)


def sector_index(centers: ArrayLike, points: ArrayLike, theta: float) -> np.ndarray:
    """Register slot d (0..5) of the sector holding each point, -1 if it falls between sectors.

    Requires theta < pi/6 (the six sectors are then disjoint), as Eq. (7.2) does. Radius is not
    tested here. Broadcasts ``centers`` and ``points`` (..., 2).
    """
    if not theta < math.pi / 6:
        raise ValueError("sector_index needs theta < pi/6 (disjoint sectors)")
    c = np.asarray(centers, float)
    p = np.asarray(points, float)
    dx = p[..., 0] - c[..., 0]
    dy = p[..., 1] - c[..., 1]
    ang = np.arctan2(dy, dx)
    step = math.pi / 3
    d = np.mod(np.rint(ang / step).astype(np.int64), N_ORIENTATIONS)
    dev = np.abs(_wrap(ang - d * step))
    ok = (dev <= theta) & ((dx != 0) | (dy != 0))
    return np.where(ok, d, -1)
