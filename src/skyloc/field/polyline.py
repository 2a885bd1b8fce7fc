"""Polylines flown by the drone: densified vertices and arc positions along them (issue 26)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["densify", "arc_positions"]


def densify(points: ArrayLike, step: float) -> np.ndarray:
    """The polyline with vertices added so that no segment is longer than ``step`` (originals kept)."""
    p = np.asarray(points, float)
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, int(math.ceil(math.hypot(*(b - a)) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def arc_positions(polyline: ArrayLike, points: Sequence[ArrayLike] | np.ndarray) -> np.ndarray:
    """Distance along ``polyline`` of each of ``points`` (in flight order, each on the polyline).

    Matched forward: a point is placed on the first segment, at or after the previous point's, that
    holds it (a point where the route crosses itself belongs to the pass flown then).
    """
    line = np.asarray(polyline, float)
    seg = np.diff(line, axis=0)
    length = np.hypot(*seg.T)
    cum = np.concatenate([[0.0], np.cumsum(length)])
    out = np.empty(len(points))
    k = 0
    for i, q in enumerate(np.asarray(points, float)):
        while k < len(seg):
            t = float(np.dot(q - line[k], seg[k]) / max(length[k] ** 2, 1e-300))
            t = min(max(t, 0.0), 1.0)
            if math.hypot(*(line[k] + t * seg[k] - q)) <= 1e-6 * max(1.0, length[k]):
                out[i] = cum[k] + t * length[k]
                break
            k += 1
        else:
            raise ValueError("arc_positions: a point is not on the polyline (in order)")
    return out
