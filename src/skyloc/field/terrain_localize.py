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

:func:`localize_on_dem` is the plain estimator (no certified bound); ``skyloc localize --dem``
(:mod:`skyloc.localize.terrain`) runs the certified localizer with each node's ground from
:func:`ground_range`: the least and largest height of the DEM over the disc the node is certified
to lie in, exact for the bilinear surface.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..model.trilateration import trilaterate

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .terrain import DEM, Ground

__all__ = ["localize_on_dem", "ground_range", "ground_range_reference"]

#: Points on the circle whose raster bounding box covers a disc (a circumscribed 16-gon).
_N_CIRCLE = 16
#: Nodes per block of window look-ups (bounds the (nodes, rows, cols) array).
_BLOCK_CELLS = 4_000_000


def localize_on_dem(anchors: ArrayLike, z: ArrayLike, slants: ArrayLike, ground: Ground,
                    antenna_nominal: float = 0.0, x0: ArrayLike | None = None, max_iter: int = 20,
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
    assert pos is not None, f"max_iter must be at least 1, got {max_iter}"
    return pos, g + antenna_nominal, max_iter


def _boxes(dem, centres, radii):
    """Each disc's bounding box in pixel-centre index coordinates: (v_lo, v_hi, u_lo, u_hi) (rows, columns)."""
    from .terrain import _affine

    c = np.asarray(centres, float).reshape(-1, 2)
    rad = np.asarray(radii, float).reshape(-1)
    # a circumscribed 16-gon (vertices at R / cos(pi/16)) holds the disc, and its image under the (locally
    # affine) map to the raster's CRS holds the disc's image; the map's curvature (second derivatives of the
    # order of 1 / earth radius, ~2e-7 / m: 4 mm at 150 m) is covered by widening R by 1e-4 R + 1 cm
    R = rad / math.cos(math.pi / _N_CIRCLE) * (1 + 1e-4) + 1e-2
    a = 2 * math.pi * np.arange(_N_CIRCLE) / _N_CIRCLE
    pts = c[:, None, :] + R[:, None, None] * np.stack([np.cos(a), np.sin(a)], -1)[None]
    X, Y = dem.raster_xy(pts.reshape(-1, 2))
    col, row = _affine(~dem.transform, np.asarray(X).reshape(len(c), -1), np.asarray(Y).reshape(len(c), -1))
    fc, fr = col - 0.5, row - 0.5  # pixel-centre coordinates (as bilinear)
    return fr.min(1), fr.max(1), fc.min(1), fc.max(1)


def _bilinear_index(data, v, u):
    """The bilinear DEM at pixel-centre index coordinates (row v, column u), as :func:`.terrain.bilinear`."""
    n_r, n_c = data.shape
    r = np.clip(np.floor(v), 0, n_r - 2).astype(np.int64)
    c = np.clip(np.floor(u), 0, n_c - 2).astype(np.int64)
    tv, tu = v - r, u - c
    return (data[r, c] * (1 - tu) * (1 - tv) + data[r, c + 1] * tu * (1 - tv) + data[r + 1, c] * (1 - tu) * tv
            + data[r + 1, c + 1] * tu * tv)


def _refuse(dem, centres, bad, why: str):
    from pathlib import Path

    from ..exceptions import InputFileError

    q = np.asarray(centres, float).reshape(-1, 2)[np.flatnonzero(bad)[0]]
    return InputFileError(
        f"The DEM {Path(dem.source).name} has {why} where {int(np.count_nonzero(bad))} node(s) may stand (first "
        f"around x = {q[0]:.1f} m, y = {q[1]:.1f} m of the local frame): use a DEM that covers the field with no "
        "holes, or fill them (gdal_fillnodata).")


def ground_range(dem: DEM, centres: ArrayLike, radii: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Least and largest ground height (m AMSL) of the DEM over each disc (centre (n, 2), radius (n,), local m).

    The DEM is bilinear between pixel centres (:func:`~skyloc.field.terrain.bilinear`). Over a rectangle
    of the pixel-centre index plane, on each cell it meets, it is bilinear over a sub-rectangle, so its
    extremes there lie at that sub-rectangle's corners: the range over the rectangle is the range of its
    values at the grid nodes inside it, where the grid lines cross its edges, and at its corners -- the
    points (clip(i, v_lo, v_hi), clip(k, u_lo, u_hi)) for the integers i, k around it. The rectangle taken
    is the raster bounding box of the disc (a circumscribed 16-gon mapped to the raster's CRS), so the
    returned range holds the DEM over the whole disc, exactly for the box. Flat ground: its height twice.
    A disc over nodata or beyond the raster is refused (:class:`~skyloc.exceptions.InputFileError`, the
    count and the first node). Numpy over blocks of nodes; :func:`ground_range_reference` is the one-disc
    loop it is tested against.
    """
    c = np.asarray(centres, float).reshape(-1, 2)
    if getattr(dem, "flat", False) or not hasattr(dem, "transform"):
        g = dem.height(c)
        return g, g.copy()
    v_lo, v_hi, u_lo, u_hi = _boxes(dem, c, radii)
    r0, r1 = np.floor(v_lo).astype(np.int64), np.ceil(v_hi).astype(np.int64)
    c0, c1 = np.floor(u_lo).astype(np.int64), np.ceil(u_hi).astype(np.int64)
    n_r, n_c = dem.data.shape
    out = (r0 < 0) | (c0 < 0) | (r1 > n_r - 1) | (c1 > n_c - 1)
    if out.any():
        raise _refuse(dem, c, out, "no data (the raster ends)")
    lo = np.empty(len(c))
    hi = np.empty(len(c))
    hh, ww = r1 - r0 + 1, c1 - c0 + 1
    shapes, inv = np.unique(np.column_stack([hh, ww]), axis=0, return_inverse=True)
    for k, (h, w) in enumerate(shapes):
        idx = np.flatnonzero(inv.reshape(-1) == k)
        step = max(1, _BLOCK_CELLS // int(h * w))
        for s0 in range(0, idx.size, step):
            j = idx[s0:s0 + step]
            # the candidates: each integer row / column of the window clipped into the box
            V = np.clip(r0[j, None] + np.arange(h)[None, :], v_lo[j, None], v_hi[j, None])
            U = np.clip(c0[j, None] + np.arange(w)[None, :], u_lo[j, None], u_hi[j, None])
            vals = _bilinear_index(dem.data, np.broadcast_to(V[:, :, None], (len(j), h, w)),
                                   np.broadcast_to(U[:, None, :], (len(j), h, w))).reshape(len(j), -1)
            lo[j], hi[j] = vals.min(1), vals.max(1)
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    if bad.any():
        raise _refuse(dem, c, bad, "nodata")
    return lo, hi


def ground_range_reference(dem: DEM, centre: ArrayLike, radius: float) -> tuple[float, float]:
    """One disc, literally, one point at a time (the oracle of :func:`ground_range`).

    Its raster box, and the bilinear DEM at every grid node inside it, every crossing of its edges with
    the grid lines and its corners.
    """
    v_lo, v_hi, u_lo, u_hi = (float(b[0]) for b in _boxes(dem, np.asarray(centre, float)[None], [radius]))
    vs = [v_lo, v_hi] + [float(i) for i in range(math.ceil(v_lo), math.floor(v_hi) + 1)]
    us = [u_lo, u_hi] + [float(k) for k in range(math.ceil(u_lo), math.floor(u_hi) + 1)]
    n_r, n_c = dem.data.shape
    vals = []
    for v in vs:
        for u in us:
            r, c = min(max(int(math.floor(v)), 0), n_r - 2), min(max(int(math.floor(u)), 0), n_c - 2)
            a, b = u - c, v - r
            q = dem.data[r:r + 2, c:c + 2]
            vals.append(float(q[0, 0] * (1 - a) * (1 - b) + q[0, 1] * a * (1 - b) + q[1, 0] * (1 - a) * b
                              + q[1, 1] * a * b))
    return min(vals), max(vals)
