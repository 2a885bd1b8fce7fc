"""Distance bounding: measured distances can be enlarged, never reduced below true - eps_s."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.secure.bounding import (
    SPEED_OF_LIGHT,
    bounded_slant,
    delay_to_distance,
    ground_from_slant,
    ground_upper_bound,
    relay_enlargement,
)


def test_delay_to_distance():
    assert delay_to_distance(1e-9) == SPEED_OF_LIGHT * 1e-9 / 2
    assert abs(delay_to_distance(100e-9) - 14.99) < 0.01


@settings(max_examples=200, deadline=None)
@given(st.floats(1, 500), st.floats(-0.1, 0.1), st.floats(-1e3, 1e3))
def test_no_reduction_attack(s_true, e_s, delta):
    s = bounded_slant(s_true, e_s, delta)
    assert s >= s_true - 0.1 - 1e-12


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 300), st.floats(0, 60), st.floats(-0.1, 0.1), st.floats(0, 100))
def test_ground_upper_bound_is_secure(g, h, e_s, delta):
    s_true = float(np.hypot(g, h))
    s = bounded_slant(s_true, e_s, delta)
    assert ground_upper_bound(s, h, 0.1) >= g - 1e-9


def test_ground_from_slant_below_altitude_is_zero():
    assert ground_from_slant(10.0, 30.0) == 0.0
    assert ground_from_slant(50.0, 30.0) == 40.0


def test_relay_never_shortens():
    rng = np.random.default_rng(0)
    w = np.concatenate([rng.random((500, 2)) * 300, np.full((500, 1), 30.0)], 1)
    p = np.concatenate([rng.random((500, 2)) * 300, np.zeros((500, 1))], 1)
    a = np.concatenate([rng.random((500, 2)) * 300, np.zeros((500, 1))], 1)
    enl = relay_enlargement(w, p, a, rng.random(500) * 1e-7)
    assert (enl >= 0).all()
    # an attacker on the direct line adds only its delay
    mid = (w + p) / 2
    assert np.allclose(relay_enlargement(w, p, mid, 0.0), 0.0, atol=1e-9)
