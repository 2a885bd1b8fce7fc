"""Flying a plan: which (waypoint, node) pairs can range each other, in flight order.

The shared mechanism of every mission simulator (OMNI, DIR, bees): at each waypoint the drone
can exchange messages with the nodes within slant range r. We enumerate candidate pairs with a
k-d tree over the nodes (``scipy.spatial.cKDTree``) in chunks of waypoints, so memory stays
bounded by the chunk, and yield them in flight order (waypoint, then node index). Callers
filter the candidates with the simulated ``in_range`` of :mod:`skyloc.model.ranging`.
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np
from scipy.spatial import cKDTree

from ..scenario import Scenario

__all__ = ["reach", "pairs_in_range", "pairs_in_range_reference"]


def reach(scenario: Scenario) -> float:
    """Largest ground distance at which a node may still be in slant range of the actual drone.

    sqrt(r^2 - (h - gamma_h)^2) + gamma_d: a safe superset of Eq. (4.1)'s d_max under position errors.
    """
    h_low = max(scenario.drone.h - scenario.drone.gamma_h, 0.0)
    return math.sqrt(max(scenario.radio.r ** 2 - h_low ** 2, 0.0)) + scenario.drone.gamma_d


def pairs_in_range(waypoints, nodes, reach: float, chunk_waypoints: int = 256,
                   tree: cKDTree | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield ``(wp_idx, node_idx)`` arrays of pairs with ground distance <= ``reach``.

    Pairs come in flight order: sorted by waypoint index, then node index, chunk after chunk.
    """
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    if len(w) == 0 or len(p) == 0:
        return
    tree = tree if tree is not None else cKDTree(p)
    for start in range(0, len(w), chunk_waypoints):
        block = w[start:start + chunk_waypoints]
        hits = tree.query_ball_point(block, r=reach, return_sorted=True)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            continue
        wp_idx = np.repeat(np.arange(start, start + len(block)), counts)
        node_idx = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        yield wp_idx, node_idx


def pairs_in_range_reference(waypoints, nodes, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs by brute force (oracle for :func:`pairs_in_range`)."""
    w = np.asarray(waypoints, float).reshape(-1, 2)
    p = np.asarray(nodes, float).reshape(-1, 2)
    d = np.hypot(w[:, None, 0] - p[None, :, 0], w[:, None, 1] - p[None, :, 1])
    wi, ni = np.nonzero(d <= reach)
    return wi, ni
