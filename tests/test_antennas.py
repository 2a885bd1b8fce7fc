"""Directional antennas: Tab. 7.1, Eq. (7.1) and the vectorized sector test (Sec. 7.2)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.exceptions import ParameterError
from skyloc.model.antennas import (
    ORIENTATIONS,
    TYPES,
    Sector,
    half_beamwidth,
    in_sector,
    orientation_angles,
    orientation_types,
    sector_index,
)


def test_table_7_1():
    rows = [(o.index, o.psi, o.type, o.polarity) for o in ORIENTATIONS]
    assert rows == [
        (0, 0.0, "hor", "+"), (1, math.pi / 3, "up", "+"), (2, 2 * math.pi / 3, "dw", "-"),
        (3, math.pi, "hor", "-"), (4, 4 * math.pi / 3, "up", "-"), (5, 5 * math.pi / 3, "dw", "+"),
    ]
    assert [o.name for o in ORIENTATIONS] == ["hor+", "up+", "dw-", "hor-", "up-", "dw+"]
    assert orientation_types().tolist() == [0, 1, 2, 0, 1, 2]
    assert TYPES == ("hor", "up", "dw")
    # A type is one line through the drone: its two orientations are opposite (modulo pi they agree).
    psi = orientation_angles()
    t = orientation_types()
    for k in range(3):
        a, b = psi[t == k]
        assert math.isclose(b - a, math.pi)
        assert math.isclose(a % math.pi, k * math.pi / 3)


def test_half_beamwidth_eq_7_1():
    assert math.isclose(half_beamwidth(2, 16.75), math.atan(1 / 16.75))
    # The hor sector at distance d_min spans exactly I_w along the scan (Fig. 7.6a).
    th = half_beamwidth(10, 33.25)
    assert math.isclose(2 * 33.25 * math.tan(th), 10)
    with pytest.raises(ParameterError, match="'i_w' parameter of half_beamwidth must be > 0"):
        half_beamwidth(-2, 10)


def _brute(center, p, psi, theta, radius):
    dx, dy = p[0] - center[0], p[1] - center[1]
    dist = math.hypot(dx, dy)
    if dist == 0 or dist > radius:
        return False
    ang = math.atan2(dy, dx)
    dev = min(abs(ang - psi - 2 * math.pi * k) for k in (-2, -1, 0, 1, 2))
    return dev <= theta


def test_in_sector_matches_scalar_bruteforce():
    rng = np.random.default_rng(3)
    c = rng.uniform(-50, 50, (400, 2))
    p = rng.uniform(-100, 100, (400, 2))
    for o in ORIENTATIONS:
        got = in_sector(c, p, o.psi, 0.3, 80.0)
        want = [_brute(ci, pi, o.psi, 0.3, 80.0) for ci, pi in zip(c, p)]
        assert got.tolist() == want
    s = Sector(radius=80.0, theta=0.3, psi=math.pi)
    assert s.contains(c, p).tolist() == [_brute(ci, pi, math.pi, 0.3, 80.0) for ci, pi in zip(c, p)]


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.2, 3.2), st.floats(0.01, 0.5), st.floats(1, 100))
def test_sector_index_agrees_with_in_sector(ang, theta, dist):
    p = np.array([dist * math.cos(ang), dist * math.sin(ang)])
    d = int(sector_index(np.zeros(2), p, theta))
    inside = [bool(in_sector(np.zeros(2), p, o.psi, theta)) for o in ORIENTATIONS]
    assert sum(inside) <= 1  # theta < pi/6: disjoint sectors
    assert d == (inside.index(True) if any(inside) else -1)


def test_sector_index_needs_disjoint_sectors():
    with pytest.raises(ValueError):
        sector_index(np.zeros(2), np.ones(2), math.pi / 6)


def test_point_at_centre_is_in_no_sector():
    assert not in_sector(np.zeros(2), np.zeros(2), 0.0, 0.2)
    assert sector_index(np.zeros(2), np.zeros(2), 0.2) == -1
