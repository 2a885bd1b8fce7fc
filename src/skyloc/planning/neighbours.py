"""Fixed-radius neighbours in the plane with numpy alone: the independent checkers' search.

``skyloc plan omni|dir`` re-checks every plan (planning/coverage.py) and would import scipy.spatial
for one k-d tree query: 0.4-0.6 s, more than the whole command otherwise (issue 27). A uniform grid
does the same search in numpy: centres sorted by cell (side r / 7.5), and for each query point the
17 cell columns around it, each a contiguous run of the sorted keys, are the candidates (1.6 times the
pairs; they reach half a cell beyond r, so no rounding of a cell index loses a pair); the exact
distance test keeps those within r. :func:`pairs_within_reference` (all pairs) is the oracle the
tests compare it with, and with ``scipy.spatial.cKDTree.query_ball_point``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["pairs_within", "pairs_within_reference"]

_K = 8                      # cell side r / (_K - 1/2): a query point's candidates are (2 _K + 1)^2 cells
_MAX_CELLS = 2.0 ** 30      # per axis, so that the cell keys fit in int64


def pairs_within(points: ArrayLike, centers: ArrayLike, r: float, block: int = 512, r_min: float = -1.0,
                 offsets: bool = False) -> tuple[np.ndarray, ...]:
    """Every pair (point i, centre j) with ``r_min <= hypot(points[i] - centers[j]) <= r``.

    Parameters
    ----------
    points, centers : array_like, shape (n, 2) and (m, 2)
        Query points and the points searched.
    r : float
        Radius (same unit), >= 0.
    block : int, optional
        Query points handled at once (bounds the memory of the candidates).
    r_min : float, optional
        Keep only the pairs at least this far apart (default: all).
    offsets : bool, optional
        Also return ``dx, dy = points[pi] - centers[ci]`` (as computed for ``d``).

    Returns
    -------
    (pi, ci, d) or (pi, ci, d, dx, dy) : ndarray
        Point and centre indices and their distances, sorted by point index (centres of one point
        in no particular order).

    Examples
    --------
    >>> pi, ci, d = pairs_within([[0.0, 0.0], [5.0, 5.0]], [[0.0, 1.0], [3.0, 0.0], [5.0, 4.0]], 1.0)
    >>> pi.tolist(), ci.tolist(), d.tolist()
    ([0, 1], [0, 2], [1.0, 1.0])
    """
    p = np.asarray(points, float).reshape(-1, 2)
    c = np.asarray(centers, float).reshape(-1, 2)
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), *([np.zeros(0)] * (3 if offsets else 1)))
    if len(p) == 0 or len(c) == 0 or not r >= 0:
        return empty
    lo = c.min(axis=0)
    extent = float((c.max(axis=0) - lo).max())
    side = max(float(r) / (_K - 0.5), extent / _MAX_CELLS, 1e-300)
    cell = np.floor((c - lo) / side).astype(np.int64)
    ny = int(cell[:, 1].max()) + 1
    nx = int(cell[:, 0].max()) + 1
    keys = cell[:, 0] * ny + cell[:, 1]
    order = np.argsort(keys, kind="stable")
    skeys = keys[order]
    out = [_block(p[s:s + block], s, c, order, skeys, lo, side, nx, ny, float(r), float(r_min), offsets)
           for s in range(0, len(p), block)]
    return tuple(np.concatenate(parts) for parts in zip(*out))


def _block(p, start, c, order, skeys, lo, side, nx, ny, r, r_min, offsets):
    """Pairs of one block of query points (indices offset by ``start``)."""
    px, py = (np.ascontiguousarray(p[:, k]) for k in (0, 1))
    cx, cy = (np.ascontiguousarray(c[:, k]) for k in (0, 1))
    q = np.floor((p - lo) / side)                       # float: a far point must not overflow int64
    qx = np.clip(q[:, 0], -_K - 1, nx + _K).astype(np.int64)
    qy = np.clip(q[:, 1], -_K - 1, ny + _K).astype(np.int64)
    ix = qx[:, None] + np.arange(-_K, _K + 1)[None, :]   # (n, 2K+1) cell columns
    y0 = np.clip(qy - _K, 0, ny - 1)[:, None]
    y1 = np.clip(qy + _K, 0, ny - 1)[:, None]
    live = (ix >= 0) & (ix < nx) & (qy + _K >= 0)[:, None] & (qy - _K < ny)[:, None]
    first = np.searchsorted(skeys, ix * ny + y0, "left")
    last = np.searchsorted(skeys, ix * ny + y1, "right")
    counts = np.where(live, last - first, 0).ravel()
    total = int(counts.sum())
    if total == 0:
        return (np.zeros(0, np.int64), np.zeros(0, np.int64), *([np.zeros(0)] * (3 if offsets else 1)))
    row = np.repeat(np.repeat(np.arange(len(p)), ix.shape[1]), counts)
    ends = np.cumsum(counts)
    pos = np.arange(total) - np.repeat(ends - counts, counts) + np.repeat(first.ravel(), counts)
    ci = np.take(order, pos)
    dx = px[row] - cx[ci]                               # 1-d gathers: several times faster than rows
    dy = py[row] - cy[ci]
    near = np.flatnonzero(dx * dx + dy * dy <= (r * r) * (1 + 1e-9))     # a superset, cheap; hypot decides
    d = np.hypot(dx[near], dy[near])
    ok = (d <= r) & (d >= r_min) if r_min > 0 else d <= r
    keep, d = near[ok], d[ok]
    out = (row[keep] + start, ci[keep], d)
    return (*out, dx[keep], dy[keep]) if offsets else out


def pairs_within_reference(points: ArrayLike, centers: ArrayLike, r: float
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs by brute force (the oracle of :func:`pairs_within`), sorted by point then centre."""
    p = np.asarray(points, float).reshape(-1, 2)
    c = np.asarray(centers, float).reshape(-1, 2)
    d = np.hypot(p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1])
    pi, ci = np.nonzero(d <= r)
    return pi, ci, d[pi, ci]
