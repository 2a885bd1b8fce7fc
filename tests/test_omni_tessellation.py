"""Tessellation and ranging waypoints (Secs. 4.3.2-4.3.3): Theorem 3 checked directly."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.model.geometry import beta_min, waypoints_collinear
from skyloc.planning.omni import (
    omni_design,
    omni_diamond,
    omni_ranging_waypoints,
    omni_ranging_waypoints_reference,
    plan_omni,
    waypoint_index,
)
from skyloc.scenario import Area, Drone, Radio, Scenario

CONFIGS = [(h, iw, eps) for h in (15, 30) for iw in (2, 5, 10) for eps in (0.3, 0.6, 0.9)]


def _design(h, iw, eps, area=(500, 500)):
    return omni_design(Scenario(Area(*area), Radio(150, 0.1), Drone(h)), eps, iw)


@pytest.mark.parametrize("h,iw,eps", CONFIGS)
def test_theorem_3_for_random_points(h, iw, eps):
    """For random P in Q the chosen waypoints satisfy d_min, d_max, non-collinearity, beta_min >= Eq. (4.3)."""
    d = _design(h, iw, eps)
    rng = np.random.default_rng(hash((h, iw, eps)) % 2**32)
    P = rng.random((20000, 2)) * [d.qx, d.qy]
    # the borders and the stripe boundaries are the hard cases: add them
    xs = np.asarray(d.scans_x)
    edges = np.concatenate([xs + d.d_min / 2, xs + d.inter_scan + d.d_min / 2, xs, [0.0, d.qx]])
    edges = edges[(edges >= 0) & (edges <= d.qx)]
    P2 = np.column_stack([np.repeat(edges, 50), np.tile(np.linspace(0, d.qy, 50), len(edges))])
    P = np.concatenate([P, P2, [[0, 0], [d.qx, d.qy], [0, d.qy], [d.qx, 0]]])
    rw = omni_ranging_waypoints(P, d)
    assert rw.valid.all()  # the three waypoints are on the path
    dist = np.hypot(*(rw.xy - P[:, None, :]).transpose(2, 0, 1))
    assert dist.min() >= d.d_min - 1e-9
    assert dist.max() <= d.d_max + 1e-9
    assert not waypoints_collinear(rw.xy).any()
    assert beta_min(P, rw.xy).min() >= d.beta_min - 1e-9
    # the waypoints are the plan's: same coordinates at the index we would look up
    plan = plan_omni(Scenario(Area(d.qx, d.qy), Radio(150, 0.1), Drone(h)), eps, iw)
    idx = waypoint_index(d, rw.scan, rw.number)
    np.testing.assert_allclose(plan.waypoints[idx], rw.xy, atol=1e-9)


def test_point_lies_in_its_diamond_and_vertex_in_stripe():
    d = _design(15, 5, 0.6)
    P = np.random.default_rng(0).random((5000, 2)) * [d.qx, d.qy]
    rw = omni_ranging_waypoints(P, d)
    dia = omni_diamond(rw.vertex, d.i_w)
    # convex, clockwise C, D, A, B: every cross product <= 0
    for a, b in [(0, 1), (1, 2), (2, 3), (3, 0)]:
        e = dia[:, b] - dia[:, a]
        q = P - dia[:, a]
        assert (e[:, 0] * q[:, 1] - e[:, 1] * q[:, 0] <= 1e-9).all()
    # V is where up(V_S, sqrt3) and dw(V_N, -sqrt3) meet: d(V_S, V) = d(V_N, V) = 2 (x_V - x_S)
    dx = rw.vertex[:, 0] - rw.xy[:, 0, 0]
    np.testing.assert_allclose(np.hypot(*(rw.vertex - rw.xy[:, 0]).T), 2 * dx, rtol=1e-9)
    np.testing.assert_allclose(np.hypot(*(rw.vertex - rw.xy[:, 2]).T), 2 * dx, rtol=1e-9)
    # w_2 is V projected on the previous scan (V'')
    np.testing.assert_allclose(rw.xy[:, 1, 1], rw.vertex[:, 1])
    assert (rw.xy[:, 1, 0] < rw.xy[:, 0, 0]).all()
    # the point is in the stripe M_R of the anchor scan: d_min/2 <= x_P - x_S <= (d_max - 2 I_w)/2
    dxp = P[:, 0] - rw.xy[:, 0, 0]
    assert dxp.min() >= d.d_min / 2 - 1e-9 and dxp.max() <= (d.d_max - 2 * d.i_w) / 2 + 1e-9
    # even waypoints for w_1 and w_3
    assert (rw.number[:, [0, 2]] % 2 == 0).all()
    assert set(np.unique(rw.case)) <= {45, 46}


@pytest.mark.parametrize("h,iw,eps", [(15, 2, 0.3), (30, 10, 0.6), (15, 5, 0.9)])
def test_vectorized_equals_bruteforce_oracle(h, iw, eps):
    d = _design(h, iw, eps, area=(400, 300))
    P = np.random.default_rng(1).random((400, 2)) * [d.qx, d.qy]
    rw = omni_ranging_waypoints(P, d)
    for i, p in enumerate(P):
        scans, numbers = omni_ranging_waypoints_reference(p, d)
        assert list(rw.scan[i]) == scans and list(rw.number[i]) == numbers


@settings(max_examples=150, deadline=None)
@given(x=st.floats(0, 500), y=st.floats(0, 500))
def test_theorem_3_property(x, y):
    d = _design(15, 10, 0.3)
    P = np.array([[x, y]])
    rw = omni_ranging_waypoints(P, d)
    dist = np.hypot(*(rw.xy[0] - P[0]).T)
    assert rw.valid[0]
    assert d.d_min - 1e-9 <= dist.min() and dist.max() <= d.d_max + 1e-9
    assert beta_min(P, rw.xy)[0] >= d.beta_min - 1e-9


def test_outside_points_are_clamped_to_q():
    d = _design(15, 2, 0.3)
    rw = omni_ranging_waypoints(np.array([[-30.0, -10.0], [600.0, 700.0]]), d)
    ref = omni_ranging_waypoints(np.array([[0.0, 0.0], [500.0, 500.0]]), d)
    np.testing.assert_array_equal(rw.number, ref.number)
    assert rw.valid.all()


def test_eq_4_3_is_attained_at_the_worst_vertex():
    """beta_min of Eq. (4.3) is the infimum: the worst point is an A_V vertex next to x_S + d_min/2."""
    d = _design(15, 5, 0.3)
    P = np.random.default_rng(2).random((200000, 2)) * [d.qx, d.qy]
    rw = omni_ranging_waypoints(P, d)
    b = beta_min(P, rw.xy)
    assert b.min() >= d.beta_min - 1e-9
    assert b.min() <= d.beta_min + math.radians(2.0)  # tight (within 2 degrees on random points)
