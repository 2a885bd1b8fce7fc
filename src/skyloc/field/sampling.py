"""Points of a polygon for an independent coverage checker: grid, random and boundary samples.

A checker that confirms "every point of the field is covered" can only test finitely many points;
it should test them where failures hide. :func:`sample_polygon` returns three kinds, holes
excluded:

* a regular grid (spacing from the requested count) clipped to the polygon's interior;
* uniform random points in the interior (rejection sampling in the bounding box, seeded);
* the boundary itself: every vertex of every ring and points evenly spaced along each ring
  (outer ring and holes' edges belong to the closed polygon; coverage failures concentrate there,
  where the fewest waypoints are in range).

The sampler knows nothing about plans, so it cannot share a mistake with a planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from .._validate import check_int
from ..seeding import SeedLike, as_generator

__all__ = ["PolygonSample", "sample_polygon", "GRID", "RANDOM", "BOUNDARY"]

GRID, RANDOM, BOUNDARY = 0, 1, 2


@dataclass(frozen=True)
class PolygonSample:
    """Sample points (n, 2) of a polygon and their kind (``GRID``, ``RANDOM``, ``BOUNDARY``)."""

    points: np.ndarray
    kind: np.ndarray

    def __len__(self) -> int:
        return int(len(self.points))

    def counts(self) -> dict[str, int]:
        """Number of samples of each kind (grid, random, ...)."""
        return {
            "grid": int(np.sum(self.kind == GRID)),
            "random": int(np.sum(self.kind == RANDOM)),
            "boundary": int(np.sum(self.kind == BOUNDARY)),
            "total": len(self),
        }


def sample_polygon(
    poly: Polygon,
    n_grid: int = 4000,
    n_random: int = 1000,
    n_boundary: int = 1000,
    seed: SeedLike = 0,
) -> PolygonSample:
    """Grid, random and boundary points of the closed polygon ``poly`` (holes excluded).

    Parameters
    ----------
    poly : shapely.Polygon
        Local metres, holes allowed.
    n_grid : int
        About this many grid points inside (spacing sqrt(area / n_grid)).
    n_random : int
        Exactly this many uniform random interior points.
    n_boundary : int
        About this many points evenly spaced along all rings together, plus every vertex.
    seed : int or numpy.random.Generator
        For the random points.

    Returns
    -------
    PolygonSample
    """
    n_grid = check_int("n_grid", n_grid, "sample_polygon", 0)
    n_random = check_int("n_random", n_random, "sample_polygon", 0)
    n_boundary = check_int("n_boundary", n_boundary, "sample_polygon", 0)
    rng = as_generator(seed)
    x0, y0, x1, y1 = poly.bounds
    parts, kinds = [], []
    if n_grid:
        s = math.sqrt(poly.area / n_grid)
        gx = np.arange(x0 + s / 2, x1, s)
        gy = np.arange(y0 + s / 2, y1, s)
        X, Y = (a.ravel() for a in np.meshgrid(gx, gy))
        inside = shapely.contains_xy(poly, X, Y)
        parts.append(np.column_stack([X[inside], Y[inside]]))
        kinds.append(np.full(int(inside.sum()), GRID))
    if n_random:
        got, need = [], n_random
        frac = max(poly.area / ((x1 - x0) * (y1 - y0)), 1e-3)
        while need > 0:
            m = int(need / frac * 1.2) + 16
            p = rng.random((m, 2)) * [x1 - x0, y1 - y0] + [x0, y0]
            p = p[shapely.contains_xy(poly, p[:, 0], p[:, 1])][:need]
            got.append(p)
            need -= len(p)
        parts.append(np.vstack(got))
        kinds.append(np.full(n_random, RANDOM))
    if n_boundary:
        rings = [poly.exterior, *poly.interiors]
        total = sum(r.length for r in rings)
        for r in rings:
            k = max(int(round(n_boundary * r.length / total)), 1)
            d = np.arange(k) * (r.length / k)
            along = shapely.get_coordinates(shapely.line_interpolate_point(r, d))
            verts = np.asarray(r.coords)[:-1]
            parts.append(np.vstack([verts, along]))
            kinds.append(np.full(len(verts) + len(along), BOUNDARY))
    pts = np.vstack(parts) if parts else np.empty((0, 2))
    return PolygonSample(pts, np.concatenate(kinds) if kinds else np.empty(0, int))
