"""Analysis checks of Sec. 7.4: Theorem 6 (coverage by the three types) and Theorem 7 (beta_min bound),
on random points and on the four border cases of Figs. 7.7/7.8."""

import math

import numpy as np
import pytest

from skyloc.model.antennas import orientation_types
from skyloc.model.geometry import beta_min
from skyloc.planning.dir import dir_coverage, dir_coverage_pairs, plan_dir
from skyloc.scenario import Area, Drone, Radio, Scenario

CONFIGS = [  # (h, I_w, eps_L) on 500 x 500, r = 150
    (15, 2, 0.3), (15, 10, 0.3), (15, 5, 0.9), (30, 10, 0.9), (60, 2, 0.6),
]
TYPES = orientation_types()


def _plan(h, iw, e, area=(500, 500), r=150):
    return plan_dir(Scenario(Area(*area), Radio(r, 0.1), Drone(h)), e, iw)


def _points(rng, qx, qy, n=4000):
    inner = rng.random((n, 2)) * [qx, qy]
    m = n // 8
    eps = 1e-9
    borders = np.concatenate([
        np.column_stack([rng.random(m) * qx, np.full(m, 0.0)]),
        np.column_stack([rng.random(m) * qx, np.full(m, qy)]),
        np.column_stack([np.full(m, 0.0), rng.random(m) * qy]),
        np.column_stack([np.full(m, qx - eps), rng.random(m) * qy]),
        [[0, 0], [qx, 0], [0, qy], [qx, qy]],
    ])
    return np.concatenate([inner, borders])


@pytest.mark.parametrize("h, iw, e", CONFIGS)
def test_theorem_6_every_point_has_the_three_types(h, iw, e):
    plan = _plan(h, iw, e)
    pts = _points(np.random.default_rng(h * 100 + iw), 500, 500)
    cov = dir_coverage(plan, pts)
    types = np.stack([cov[:, TYPES == k].any(axis=1) for k in range(3)], axis=1)
    assert types.all(), pts[~types.all(axis=1)][:5]


def test_theorem_6_small_area_with_short_range():
    plan = _plan(15, 2, 0.3, area=(200, 130), r=60)
    pts = _points(np.random.default_rng(0), 200, 130)
    cov = dir_coverage(plan, pts)
    assert np.stack([cov[:, TYPES == k].any(axis=1) for k in range(3)], axis=1).all()


def _sets(plan, pts):
    return {tuple(int(i) for i in np.flatnonzero(c)) for c in dir_coverage(plan, pts)}


@pytest.mark.parametrize("h, iw, e", CONFIGS)
def test_border_cases_fig_7_7(h, iw, e):
    """Orientations (slots of Tab. 7.1: 0 hor+, 1 up+, 2 dw-, 3 hor-, 4 up-, 5 dw+) in the cores of the four cases."""
    plan = _plan(h, iw, e)
    dm, dM = plan.guarantee["d_min"], plan.guarantee["d_max"]
    rng = np.random.default_rng(7)
    n = 1500
    # CASE 1, bottom-left corner (x < d_min/2, y < sqrt(3) d_min/2): only dw+, hor-, up-.
    c1 = rng.random((n, 2)) * [dm / 4, math.sqrt(3) * dm / 4]
    assert _sets(plan, c1) == {(3, 4, 5)}
    # ... and its mirror images (the other areas labelled 1): three types, never four.
    for pts in (np.column_stack([500 - c1[:, 0], c1[:, 1]]), np.column_stack([c1[:, 0], 500 - c1[:, 1]]),
                500 - c1):
        for s in _sets(plan, pts):
            assert len(s) == 3 and sorted(TYPES[list(s)]) == [0, 1, 2]
    # CASE 2, bottom border: dw+, hor+/- and up-; no beam pointing up (up+, dw-).
    c2 = np.column_stack([dm + rng.random(n) * (500 - 2 * dm), rng.random(n) * math.sqrt(3) * dm / 4])
    assert _sets(plan, c2) == {(0, 3, 4, 5)}
    # CASE 3, left border: dw+/-, hor- and up+/-; no hor+ (d_min from the first scan).
    c3 = np.column_stack([rng.random(n) * dm / 4, dM + rng.random(n) * (500 - 2 * dM)])
    assert _sets(plan, c3) == {(1, 2, 3, 4, 5)}
    # CASE 4, the middle: all six.
    c4 = np.column_stack([dm / 2 + rng.random(n) * (500 - dm), dM + rng.random(n) * (500 - 2 * dM)])
    assert _sets(plan, c4) == {(0, 1, 2, 3, 4, 5)}
    # Whole case regions (not only their cores): always the three types.
    for pts in (rng.random((n, 2)) * [dm / 2, math.sqrt(3) * dm / 2],
                np.column_stack([dm / 2 + rng.random(n) * (500 - dm), rng.random(n) * math.sqrt(3) * dm / 2]),
                np.column_stack([rng.random(n) * dm / 2, rng.random(n) * 500])):
        cov = dir_coverage(plan, pts)
        assert np.stack([cov[:, TYPES == k].any(axis=1) for k in range(3)], axis=1).all()


@pytest.mark.parametrize("h, iw, e", CONFIGS)
def test_theorem_7_beta_min_bound(h, iw, e):
    """Any three measurable waypoints of different types give beta_min >= pi/3 - 2 theta."""
    plan = _plan(h, iw, e)
    theta = plan.guarantee["theta"]
    bound = math.pi / 3 - 2 * theta
    assert math.isclose(plan.guarantee["beta_min"], bound)
    rng = np.random.default_rng(11)
    dm = plan.guarantee["d_min"]
    corner = rng.random((300, 2)) * [dm / 2, math.sqrt(3) * dm / 2]  # Case 1 regions (Fig. 7.7)
    pts = np.concatenate([_points(rng, 500, 500, n=1500), corner, 500 - corner,
                          np.column_stack([corner[:, 0], 500 - corner[:, 1]])])
    pi, wi, slot = dir_coverage_pairs(plan, pts)
    W = plan.waypoints
    worst = np.inf
    for _trial in range(6):
        choice = np.full((len(pts), 3), -1)
        # A random covering waypoint per type (random order, last write wins).
        order = rng.permutation(len(pi))
        choice[pi[order], TYPES[slot[order]]] = wi[order]
        assert (choice >= 0).all()
        b = beta_min(pts, W[choice])
        worst = min(worst, float(b.min()))
        assert np.all(b >= bound - 1e-9)
    # The bound is nearly attained somewhere (it is the worst case, Fig. 7.11), never beaten by much.
    assert worst < bound + 0.35


def test_theorem_7_fig_7_11_example():
    """Fig. 7.11: theta = 10 degrees, the heat map stays above 60 - 20 = 40 degrees."""
    theta = math.radians(10)
    iw = 2.0
    d_min = (iw / 2) / math.tan(theta)
    # up+ at w1, hor+ at w2, dw+ at w3 on one scan (Fig. 7.9): sample the intersection polygon.
    x0, y0 = 2 * d_min, 100.0  # the three beam axes meet at P0 = (x0, y0), where beta_min = pi/3
    w = np.array([[0.0, y0 - math.sqrt(3) * x0], [0.0, y0], [0.0, y0 + math.sqrt(3) * x0]])
    rng = np.random.default_rng(1)
    pts = rng.uniform([x0 - 15, y0 - 15], [x0 + 15, y0 + 15], (100000, 2))
    from skyloc.model.antennas import in_sector

    inside = (in_sector(w[0], pts, math.pi / 3, theta) & in_sector(w[1], pts, 0.0, theta)
              & in_sector(w[2], pts, 5 * math.pi / 3, theta))
    assert inside.sum() > 50
    b = beta_min(pts[inside], np.broadcast_to(w, (int(inside.sum()), 3, 2)))
    assert b.min() >= math.radians(40) - 1e-12
    assert b.max() > math.radians(59)  # near P0 the best angle pi/3
