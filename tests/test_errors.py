"""Ch. 3 error model: formulas against hand values, approximations against the exact geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.model import errors as E


def test_instrumental_eq_3_1_values():
    # h = 0: a terrestrial anchor, error independent of d.
    assert np.allclose(E.ground_error_instrumental([1, 10, 100], 0.0, 0.1), 0.1)
    # h = d: sqrt(2) eps_s.
    assert E.ground_error_instrumental(15.0, 15.0, 0.1) == pytest.approx(0.1 * np.sqrt(2))
    assert np.isinf(E.ground_error_instrumental(0.0, 5.0, 0.1))


def test_combined_eq_3_6_is_sum_of_components():
    d, h = 20.0, 15.0
    got = E.ground_error_combined(d, h, 0.1, 1.0, 0.5)
    assert got == pytest.approx(1.0 + 0.5 * h / d + 0.1 * np.sqrt(1 + (h / d) ** 2))
    # Components reduce to Eqs (3.1), (3.2), (3.5).
    assert E.ground_error_combined(d, h, 0.1) == pytest.approx(E.ground_error_instrumental(d, h, 0.1))
    assert E.ground_error_combined(d, h, 0.1, gamma_d=1) == pytest.approx(E.ground_error_rolling_strict(d, h, 0.1, 1))
    assert E.ground_error_combined(d, h, 0.1, gamma_h=1) == pytest.approx(E.ground_error_altitude(d, h, 0.1, 1))


def test_rolling_bounds_ordering():
    d = np.linspace(5, 60, 50)
    strict = E.ground_error_rolling_strict(d, 5.0, 0.1, 1.0)
    weak = E.ground_error_rolling_weak(d, 5.0, 0.1, 1.0)
    inter = E.ground_error_rolling_intermediate(d, 5.0, 0.1, 1.0)
    assert np.all(strict <= inter) and np.all(inter - strict <= 1.0 / (2 * d) + 1e-12)
    assert np.all(strict < weak)
    # Linearized error rolling away (psi = pi) is below the intermediate bound (s' > s branch).
    away = E.ground_error_rolling_exact(d, 5.0, 0.1, 1.0, np.pi)
    assert np.all(away <= inter + 1e-12)
    # Rolling toward P (psi = 0) stays below the weak bound (3.3).
    toward = E.ground_error_rolling_exact(d, 5.0, 0.1, 1.0, 0.0)
    assert np.all(toward < weak)


@pytest.mark.parametrize("d,h,eps,gd,gh", [(3, 15, 0.1, 0.6, 0.1), (20, 5, 0.1, 1, 1), (40, 30, 0.1, 1.2, 0.2),
                                           (0.5, 5, 0.1, 1, 0.5), (10, 0, 0.07, 0, 0)])
def test_worst_case_closed_form_equals_bruteforce(d, h, eps, gd, gh):
    assert E.ground_error_worst(d, h, eps, gd, gh) == pytest.approx(
        E.ground_error_worst_bruteforce(d, h, eps, gd, gh), rel=1e-6, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(d=st.floats(0.0, 80), h=st.floats(0, 40), eps=st.floats(0, 0.3), gd=st.floats(0, 2), gh=st.floats(0, 1),
       u=st.tuples(*[st.floats(0, 1)] * 4))
def test_no_realization_exceeds_worst_case(d, h, eps, gd, gh, u):
    rho, phi = gd * np.sqrt(u[0]), 2 * np.pi * u[1]
    g = E.ground_error_signed(d, h, eps * (2 * u[3] - 1), rho * np.cos(phi), rho * np.sin(phi), gh * (2 * u[2] - 1))
    # Floating point: the ground distance sqrt(s^2 - h^2) cancels; an absolute error of a few ulps of
    # s^2 ~ h^2 becomes up to sqrt(4 eps_mach) * h in it (found by hypothesis: d = 1e-6, h = 38.7, no
    # error at all gave |g| = 1.7e-7 against a worst case of 6.6e-8).
    rounding = np.sqrt(4 * np.finfo(float).eps) * (h + d + 1.0)
    assert abs(g) <= E.ground_error_worst(d, h, eps, gd, gh) + rounding


def test_no_realization_exceeds_worst_case_found_by_hypothesis():
    """The case above that a fresh hypothesis run found: zero errors, 1 um from the drone's foot."""
    test_no_realization_exceeds_worst_case.hypothesis.inner_test(1e-06, 38.708266826660356, 0.0, 0.0, 0.0,
                                                                  (0.0, 0.0, 0.0, 0.0))


def test_approximation_close_to_exact_far_away():
    # Eq (3.6) is a first-order approximation: far from the drone it matches the exact worst case.
    d = np.array([60.0, 100.0, 140.0])
    approx = E.ground_error_combined(d, 15, 0.1, 0.6, 0.1)
    exact = E.ground_error_worst(d, 15, 0.1, 0.6, 0.1)
    assert np.allclose(approx, exact, rtol=0.02)


def test_localization_precision_eq_3_9():
    assert E.localization_precision(0.1, np.pi / 3) == pytest.approx(0.2)
    assert E.localization_precision(0.1, np.deg2rad(10)) > 1.0
