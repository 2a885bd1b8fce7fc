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

import numpy as np

from ..model.trilateration import trilaterate

__all__ = ["localize_on_dem", "ground_range", "ground_range_reference"]

#: Points on the circle whose raster bounding box covers a disc (a circumscribed 16-gon).
_N_CIRCLE = 16
#: Nodes per block of window look-ups (bounds the (nodes, rows, cols) array).
_BLOCK_CELLS = 4_000_000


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


def _windows(dem, centres, radii):
    """Pixel-centre index windows [r0, r1] x [c0, c1] covering each disc (raster bounding box)."""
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
    return (np.floor(fr.min(1)).astype(np.int64), np.ceil(fr.max(1)).astype(np.int64),
            np.floor(fc.min(1)).astype(np.int64), np.ceil(fc.max(1)).astype(np.int64))


def _refuse(dem, centres, bad, why: str):
    from pathlib import Path

    from ..exceptions import InputFileError

    q = np.asarray(centres, float).reshape(-1, 2)[np.flatnonzero(bad)[0]]
    return InputFileError(
        f"The DEM {Path(dem.source).name} has {why} where {int(np.count_nonzero(bad))} node(s) may stand (first "
        f"around x = {q[0]:.1f} m, y = {q[1]:.1f} m of the local frame): use a DEM that covers the field with no "
        "holes, or fill them (gdal_fillnodata).")


def ground_range(dem, centres, radii) -> tuple[np.ndarray, np.ndarray]:
    """Least and largest ground height (m AMSL) of the DEM over each disc (centre (n, 2), radius (n,), local m).

    The DEM is bilinear between pixel centres (:func:`~skyloc.field.terrain.bilinear`): on each cell
    of the centre grid it is a convex combination of the cell's four values, so over any region its
    range lies within the least and largest value of the centres of the cells the region touches.
    The region taken is the raster bounding box of the disc (a circumscribed 16-gon mapped to the
    raster's CRS), so the returned range holds the DEM over the whole disc (exact up to one pixel of
    slack). Flat ground: its height twice. A disc over nodata or beyond the raster is refused
    (:class:`~skyloc.exceptions.InputFileError`, the count and the first node). Numpy over blocks of
    nodes; :func:`ground_range_reference` is the one-disc loop it is tested against.
    """
    c = np.asarray(centres, float).reshape(-1, 2)
    if getattr(dem, "flat", False) or not hasattr(dem, "transform"):
        g = dem.height(c)
        return g, g.copy()
    r0, r1, c0, c1 = _windows(dem, c, radii)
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
            rows = r0[j, None, None] + np.arange(h)[None, :, None]
            cols = c0[j, None, None] + np.arange(w)[None, None, :]
            win = dem.data[rows, cols].reshape(len(j), -1)
            lo[j], hi[j] = win.min(1), win.max(1)
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    if bad.any():
        raise _refuse(dem, c, bad, "nodata")
    return lo, hi


def ground_range_reference(dem, centre, radius: float) -> tuple[float, float]:
    """One disc, literally: the pixel-centre window of its raster bounding box, min and max (the oracle)."""
    r0, r1, c0, c1 = (int(v[0]) for v in _windows(dem, np.asarray(centre, float)[None], [radius]))
    vals = [float(dem.data[i, k]) for i in range(r0, r1 + 1) for k in range(c0, c1 + 1)]
    return min(vals), max(vals)
