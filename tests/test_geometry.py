import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.model.geometry import beta_angles, beta_min, collinear_with_point, waypoints_collinear


def test_equilateral_surrounding_gives_60_degrees():
    P = np.zeros(2)
    angles = (np.pi / 2, np.pi / 2 + 2 * np.pi / 3, np.pi / 2 + 4 * np.pi / 3)
    W = np.array([[np.cos(a), np.sin(a)] for a in angles]) * 30
    assert np.allclose(beta_angles(P, W), np.pi / 3)


def test_known_configuration():
    # Lines at 0, 45 and 90 degrees through P: angles 45, 45, 90.
    b = beta_angles(np.zeros(2), np.array([[10, 0], [5, 5], [0, -3.0]]))
    assert np.allclose(np.rad2deg(b), [45, 45, 90])


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-100, 100), min_size=8, max_size=8))
def test_angles_sum_to_pi(v):
    P = np.array(v[:2])
    W = np.array(v[2:]).reshape(3, 2)
    if np.min(np.hypot(*(W - P).T)) < 1e-3:
        return
    b = beta_angles(P, W)
    assert b.sum() == pytest.approx(np.pi)
    assert np.all(np.diff(b) >= 0)


def test_collinearity():
    W = np.array([[[0, 0], [1, 1], [2, 2.0]], [[0, 0], [1, 0], [0, 1.0]]])
    assert list(waypoints_collinear(W)) == [True, False]
    # P on the line through two waypoints.
    assert collinear_with_point(np.array([[5.0, 0.0]]), np.array([[[0, 0], [10, 0], [3, 7.0]]]))[0]
    assert beta_min(np.array([[5.0, 1.0]]), np.array([[[0, 0], [10, 0], [3, 7.0]]]))[0] > 0
