"""OMNI's static path, Sec. 4.3.1, and the path lengths the thesis reports in Sec. 7.5."""

import math

import numpy as np
import pytest

from skyloc.planning.omni import design_from_plan, omni_design, plan_omni, waypoint_index
from skyloc.planning.plan import Plan
from skyloc.scenario import Area, Drone, Radio, Scenario

SC = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15))


@pytest.mark.parametrize("iw,thesis_km,d_min", [(2, 8.2, 19.29), (10, 11.3, 43.42)])
def test_path_length_matches_sec_7_5(iw, thesis_km, d_min):
    plan = plan_omni(SC, 0.3, iw)
    assert plan.guarantee["d_min"] == pytest.approx(d_min, abs=5e-3)
    assert round(plan.length / 1000, 1) == thesis_km
    assert plan.length == pytest.approx(design_from_plan(plan).path_length)


@pytest.mark.parametrize("area,h,prec,iw", [((500, 500), 15, 0.3, 2), ((500, 300), 30, 0.6, 5),
                                            ((220, 130), 15, 0.9, 10), ((1000, 400), 30, 0.3, 2)])
def test_path_structure(area, h, prec, iw):
    sc = Scenario(Area(*area), Radio(150, 0.1), Drone(h))
    d = omni_design(sc, prec, iw)
    plan = plan_omni(sc, prec, iw)
    m = d.waypoints_per_scan
    # L = 2 I_w ceil((Q_y + 2 F_y) / (2 I_w)), a multiple of 2 I_w: scans start and end at an even waypoint.
    assert d.scan_length == pytest.approx(2 * iw * math.ceil((area[1] + 2 * d.f_y) / (2 * iw)))
    assert (m - 1) % 2 == 0
    assert d.scan_length >= area[1] + 2 * d.f_y - 1e-9
    # Start S = (-F_x - H, -F_y); scans every H; two scans left of Q; last one near the right border.
    assert plan.polyline[0] == pytest.approx(np.array([-d.f_x - d.inter_scan, -d.f_y]))
    assert plan.polyline[-1] == pytest.approx(plan.polyline[0])
    xs = np.asarray(d.scans_x)
    np.testing.assert_allclose(np.diff(xs), d.inter_scan)
    assert xs[1] == pytest.approx(-d.f_x) and (xs[:2] < 0).all() and xs[2] > 0
    assert area[0] - xs[-1] <= d.right_margin + 1e-9
    assert area[0] - xs[-2] > d.right_margin  # v is the first such scan
    # Waypoints: flight order, I_w apart on each scan, numbered bottom-up from 0.
    assert plan.n_waypoints == d.n_scans * m
    for k in range(d.n_scans):
        sel = plan.scan == k
        w, num = plan.waypoints[sel], plan.number[sel]
        np.testing.assert_allclose(w[:, 0], xs[k])
        np.testing.assert_allclose(w[:, 1], -d.f_y + num * iw)
        expected = np.arange(m) if k % 2 == 0 else np.arange(m)[::-1]  # bottom-up, then top-down
        np.testing.assert_array_equal(num, expected)
    np.testing.assert_array_equal(np.diff(plan.scan) >= 0, True)
    idx = waypoint_index(d, plan.scan, plan.number)
    np.testing.assert_array_equal(idx, np.arange(plan.n_waypoints))
    # The waypoints lie on the polyline, in order, and the polyline is scans + H segments + flight back.
    v = d.n_scans - 1
    back = math.hypot(xs[-1] - xs[0], d.scan_length if v % 2 == 0 else 0.0)
    assert plan.length == pytest.approx(d.n_scans * d.scan_length + v * d.inter_scan + back)


def test_plan_json_roundtrip(tmp_path):
    plan = plan_omni(SC, 0.6, 5)
    path = plan.save(tmp_path / "p.json")
    back = Plan.load(path)
    np.testing.assert_allclose(back.waypoints, plan.waypoints)
    assert back.length == pytest.approx(plan.length)
    assert design_from_plan(back) == design_from_plan(plan)
