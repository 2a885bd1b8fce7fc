"""The DIR static path of Sec. 7.3.1 and its length (Fig. 7.15)."""

import math

import numpy as np
import pytest

from skyloc.planning.dir import dir_design, dir_path_length, plan_dir, waypoint_path_distance
from skyloc.planning.plan import Plan, polyline_length
from skyloc.scenario import Area, Drone, Radio, Scenario

SC = Scenario(Area(500, 500), Radio(150, 0.10), Drone(15))


@pytest.mark.parametrize("iw, km", [(2, 6.0), (10, 7.7)])
def test_thesis_path_lengths(iw, km):
    # Sec. 7.5: 6.0 km (I_w = 2, d_min = 16.75) and 7.7 km (I_w = 10, d_min = 33.25) at eps_L = 0.3.
    plan = plan_dir(SC, 0.3, iw)
    ours = plan.length / 1000
    # I_w = 2: 6.03 km; I_w = 10: 7.76 km (13 scans, odd: E is at the top, the way back is diagonal).
    # Both agree with the printed values truncated to 0.1 km; see docs/decisions/ch7.md.
    assert math.floor(ours * 10) / 10 == km
    assert abs(ours - km) / km < 0.01


def test_path_structure():
    des = dir_design(SC, 0.3, 10)
    plan = plan_dir(SC, 0.3, 10)
    fx = des.d_min / 2
    xs = np.unique(np.round(plan.waypoints[:, 0], 9))
    assert math.isclose(xs[0], -fx) and math.isclose(xs[-1], 500 + fx)
    h = np.diff(xs)
    assert np.allclose(h, des.inter_scan)
    # Fewest stripes no wider than (d_max - d_min - 2 I_w) / 2.
    width = 500 + 2 * fx
    assert des.inter_scan <= des.stripe_max + 1e-12
    assert width / (des.n_stripes - 1) > des.stripe_max
    # Start F = (-F_x, 0), back to F at the end.
    assert np.allclose(plan.polyline[0], [-fx, 0]) and np.allclose(plan.polyline[-1], [-fx, 0])
    assert np.allclose(plan.waypoints[0], [-fx, 0])
    # Waypoints only on the vertical scans, every I_w, both ends included.
    for k in range(des.n_scans):
        w = plan.waypoints[plan.scan == k]
        assert np.allclose(w[:, 0], des.scan_x[k])
        ys = np.sort(w[:, 1])
        assert np.allclose(np.diff(ys), 10) and ys[0] == 0 and math.isclose(ys[-1], 500)
        assert np.array_equal(np.sort(plan.number[plan.scan == k]), np.arange(len(w)))
        # Scans alternate up and down; number counts bottom-up.
        assert np.allclose(w[:, 1], plan.number[plan.scan == k] * 10)
        assert (w[1, 1] > w[0, 1]) == (k % 2 == 0)
    # Horizontal links run on the border of Q (y = 0 or y = Q_y).
    seg = np.diff(plan.polyline[:-1], axis=0)
    horiz = seg[:, 1] == 0
    assert np.all(np.isin(plan.polyline[:-1][1:][horiz][:, 1], [0.0, 500.0]))
    # Length = scans + links + way back.
    n = des.n_scans
    end_y = 500.0 if n % 2 == 1 else 0.0
    want = n * 500 + (500 + 2 * fx) + math.hypot(500 + 2 * fx, end_y)
    assert math.isclose(plan.length, want)
    assert plan.guarantee["d_min"] == des.d_min and plan.algorithm == "dir"


def test_uneven_waypoint_spacing():
    sc = Scenario(Area(300, 301), Radio(150, 0.1), Drone(15))
    plan = plan_dir(sc, 0.3, 7)
    ys = np.sort(plan.waypoints[plan.scan == 0][:, 1])
    assert ys[-1] == 301 and np.all(np.diff(ys) <= 7 + 1e-12)
    assert np.allclose(np.diff(ys), 301 / math.ceil(301 / 7))


def test_waypoint_path_distance():
    plan = plan_dir(SC, 0.3, 10)
    d = waypoint_path_distance(plan)
    assert d[0] == 0 and np.all(np.diff(d) > 0) and np.all(np.isfinite(d))
    # Cumulative distance = length of the polyline through the waypoints in order (links included).
    assert math.isclose(d[-1], plan.length - polyline_length(plan.polyline[-2:]))


def test_plan_roundtrip(tmp_path):
    plan = plan_dir(SC, 0.6, 5)
    back = Plan.load(plan.save(tmp_path / "p.json"))
    assert np.array_equal(back.waypoints, plan.waypoints) and back.guarantee == plan.guarantee
    assert math.isclose(back.length, dir_path_length(500, 500, 150, 15, 0.6, 5))
