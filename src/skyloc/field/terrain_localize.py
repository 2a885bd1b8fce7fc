"""Localization over relief: each node's ground height from the DEM at its estimate, iterated (issue 26).

The drone's slant ranges s_i from waypoints (w_i, z_i AMSL) become ground distances with the
relative height h_i = z_i - DEM(P^) - a_nom (Sec. 3.2 with the node's height), and the estimate
P^ is the least squares of Eq. (3.8) on them (:func:`~skyloc.model.trilateration.trilaterate`).
P^ depends on the heights and the heights on P^, so :func:`localize_on_dem` iterates from the
flat estimate (the node at the DEM height under the nearest waypoint) until the estimate moves
less than ``tol``. The iteration is a contraction wherever the DEM's slope s times the
sensitivity of the ground distance to the height, h/d, is below 1 (one step changes the height
by s |dP| and the distances by (h/d) s |dP|), which the designs' d_min >> h s keeps.

What the DEM's accuracy costs is the altitude term of Theorem 1 (Eq. 3.5): the height subtracted
is wrong by at most gamma_v (:func:`skyloc.planning.relief.vertical_uncertainty`), which the design
already carries; localization adds nothing to the bound beyond it.
"""

from __future__ import annotations

import numpy as np

from ..model.trilateration import trilaterate

__all__ = ["localize_on_dem"]


def localize_on_dem(anchors, z, slants, ground, antenna_nominal: float = 0.0, x0=None, max_iter: int = 20,
                    tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray, int]:
    """Estimates of nodes from their slant ranges over relief (module doc).

    Parameters
    ----------
    anchors : (n, k, 2) ground positions of the waypoints used per node (local metres).
    z : (n, k) AMSL altitudes of those waypoints.
    slants : (n, k) measured slant ranges (m).
    ground : a ``Ground`` (:class:`~skyloc.field.terrain.DEM`), in the same local metres.
    antenna_nominal : the antenna height above the ground the drone assumes (m).
    x0 : (n, 2) optional side hints for :func:`~skyloc.model.trilateration.trilaterate`.

    Returns
    -------
    positions (n, 2), the node heights (n,) AMSL of the antenna used at the end, iterations used.
    """
    A = np.asarray(anchors, float)
    Z = np.asarray(z, float)
    S = np.asarray(slants, float)
    # start: each node at the ground under its nearest (first) waypoint
    g = ground.height(A[:, 0, :])
    pos = None
    for it in range(1, max_iter + 1):
        h = Z - (g + antenna_nominal)[:, None]
        d = np.sqrt(np.maximum(S * S - h * h, 0.0))
        res = trilaterate(A, d, x0=x0)
        new = res.position
        moved = np.inf if pos is None else np.nanmax(np.hypot(*(new - pos).T), initial=0.0)
        pos = new
        ok = np.isfinite(pos).all(axis=1)
        g = np.where(ok, ground.height(np.where(ok[:, None], pos, A[:, 0, :])), g)
        if moved <= tol:
            return pos, g + antenna_nominal, it
    return pos, g + antenna_nominal, max_iter
