"""The DEM iteration of localization (issue 26): converges to the node on a slope and a hill."""

from __future__ import annotations

import numpy as np

from skyloc.field.terrain_localize import localize_on_dem


class Slope:
    accuracy, flat, pixel_m = 0.0, False, 1.0

    def height(self, xy):
        p = np.asarray(xy, float)
        return 100 + 0.15 * p[..., 0] + 12 * np.exp(-((p[..., 0] - 30) ** 2 + p[..., 1] ** 2) / 800)


def test_iteration_recovers_the_node_exactly_without_noise():
    g = Slope()
    rng = np.random.default_rng(0)
    nodes = rng.uniform(-20, 60, (50, 2))
    ang = np.deg2rad([0, 120, 240])
    anchors = nodes[:, None, :] + 35 * np.stack([np.cos(ang), np.sin(ang)], -1)[None] + rng.normal(0, 3, (50, 3, 2))
    z = g.height(anchors) + 20.0
    hz = g.height(nodes) + 0.5
    slants = np.sqrt(((anchors - nodes[:, None]) ** 2).sum(-1) + (z - hz[:, None]) ** 2)
    pos, heights, it = localize_on_dem(anchors, z, slants, g, antenna_nominal=0.5)
    assert np.abs(pos - nodes).max() < 1e-5 and np.abs(heights - hz).max() < 1e-5 and it < 20
    # the flat assumption (height under the first waypoint) would be metres off
    h0 = z - (g.height(anchors[:, 0]) + 0.5)[:, None]
    from skyloc.model.trilateration import trilaterate

    flat = trilaterate(anchors, np.sqrt(np.maximum(slants ** 2 - h0 ** 2, 0))).position
    assert np.nanmax(np.hypot(*(flat - nodes).T)) > 0.5
