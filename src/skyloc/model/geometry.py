"""Trilateration geometry: the angles beta_1..beta_3 at a point and collinearity tests (Fig. 2.9, Sec. 3.2.2)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["beta_angles", "beta_min", "waypoints_collinear", "collinear_with_point"]


def beta_angles(points: ArrayLike, waypoints: ArrayLike) -> np.ndarray:
    """The three angles beta_1 <= beta_2 <= beta_3 at P formed by the lines P w_i (Fig. 2.9).

    The three lines through P divide the turn angle into six angles, equal in opposite pairs, so
    three distinct values remain with beta_1 + beta_2 + beta_3 = pi.

    Parameters
    ----------
    points : (n, 2) array (or (2,))
    waypoints : (n, 3, 2) array (or (3, 2)) of ground waypoints w_1, w_2, w_3.

    Returns
    -------
    (n, 3) array of angles in radians, ascending per row. A waypoint coinciding with P gives NaN.
    """
    p = np.asarray(points, float)
    w = np.asarray(waypoints, float)
    single = p.ndim == 1
    p = np.atleast_2d(p)
    if w.ndim == 2:
        w = w[None]
    v = w - p[:, None, :]
    # Direction of each line modulo pi (a line, not a ray).
    theta = np.mod(np.arctan2(v[..., 1], v[..., 0]), np.pi)
    theta = np.where(np.hypot(v[..., 0], v[..., 1]) > 0, theta, np.nan)
    t = np.sort(theta, axis=1)
    b = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 1], np.pi - (t[:, 2] - t[:, 0])], axis=1)
    b = np.sort(b, axis=1)
    return b[0] if single else b


def beta_min(points: ArrayLike, waypoints: ArrayLike) -> np.ndarray:
    """beta_min = min_i beta_i at P (Sec. 2.5); 0 when P is collinear with two waypoints."""
    b = beta_angles(points, waypoints)
    return b[..., 0]


def waypoints_collinear(waypoints: ArrayLike, tol: float = 1e-9) -> np.ndarray:
    """True where w_1, w_2, w_3 lie on one straight line (Fig. 3.8a: the mirror alias).

    Uses the triangle's height relative to its longest side: twice the area divided by the
    squared longest side is below ``tol``. Scale free.
    """
    w = np.asarray(waypoints, float)
    if w.ndim == 2:
        w = w[None]
    a = w[:, 1] - w[:, 0]
    b = w[:, 2] - w[:, 0]
    cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    sides = np.stack([np.sum(a * a, 1), np.sum(b * b, 1), np.sum((w[:, 2] - w[:, 1]) ** 2, 1)], 1)
    longest = sides.max(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(longest > 0, cross / longest, 0.0)
    return rel <= tol


def collinear_with_point(points: ArrayLike, waypoints: ArrayLike, tol_angle: float = 1e-6) -> np.ndarray:
    """True where P is (nearly) collinear with two of the waypoints: beta_min <= tol_angle (Fig. 3.8b)."""
    return beta_min(points, waypoints) <= tol_angle
