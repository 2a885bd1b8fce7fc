"""Gain models, pair connection probability and optimal power of ch. 6 (Eqs. 6.2-6.14, Table 6.1)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.model import gain as G

VALUES = Path("/work/shared/spec/thesis-values.json")


def _thesis_table():
    if not VALUES.is_file():
        pytest.skip("thesis-values.json not available")
    return json.loads(VALUES.read_text())["tab6.1_directional"]


@pytest.mark.parametrize("n, printed", [(2, 5.09), (4, 9.05), (6, 13.038)])
def test_g0_matches_printed_values(n, printed):
    decimals = len(str(printed).split(".")[1])
    assert round(G.fading_g0(n), decimals) == printed


@pytest.mark.parametrize("n", [2, 4, 6, 10, 20, 40])
def test_g0_log_gamma_equals_binomial_formula(n):
    k = n // 2
    h = (k + 1) / 4 ** (k + 1) * math.comb(2 * (k + 1), k + 1)  # Eq. (6.3) literally
    assert G.fading_g0(n) == pytest.approx((n + 1) ** 2 / (math.pi * h ** 2), rel=1e-12)


def test_g0_about_2n_plus_1():
    for n in (16, 256, 8192):
        assert G.fading_g0(n) == pytest.approx(2 * n + 1, rel=2e-3)


def test_fading_gain_shape():
    psi = np.linspace(-math.pi, math.pi, 2001)
    g = G.fading_gain(psi, 16)
    assert np.all(g[np.abs(psi) >= math.pi / 2] == 0)
    np.testing.assert_allclose(g, g[::-1], atol=1e-12)  # symmetric
    half = psi[(psi >= 0) & (psi < math.pi / 2)]
    assert np.all(np.diff(G.fading_gain(half, 16)) < 0)  # decreasing away from 0
    assert G.fading_gain(0.0, 16) == pytest.approx(G.fading_g0(16))


def test_ideal_gain():
    th = math.radians(20)
    assert G.ideal_g0(th) == pytest.approx(2 / (1 - math.cos(th)))
    assert G.ideal_gain(th, th) == pytest.approx(G.ideal_g0(th))
    assert G.ideal_gain(th + 1e-6, th) == 0.0
    assert G.ideal_g0(math.pi / 2) == pytest.approx(2.0)


@pytest.mark.parametrize("n", [2, 16, 1024])
def test_half_power_angle(n):
    th = G.theta_of_n(n)
    assert G.fading_gain(th, n) == pytest.approx(G.fading_g0(n) / 2)
    assert G.half_power_beamwidth(n) == pytest.approx(2 * th)


@pytest.mark.parametrize("n", [2, 16, 256, 8192])
def test_gamma_closed_form_equals_numerical_integration(n):
    f = G.FadingGain(n)
    assert f.gamma_numeric() == pytest.approx(f.gamma, rel=1e-8)


def test_gamma_ideal():
    gi = G.IdealGain(0.3)
    assert gi.gamma == pytest.approx(0.09 / math.pi ** 2)
    # Numerical Eq. (6.11) from the gain function and the link rule, not from the closed form.
    assert gi.gamma_numeric() == pytest.approx(gi.gamma, rel=1e-3)
    assert G.IdealGain(0.05).gamma_numeric() == pytest.approx(0.0025 / math.pi ** 2, rel=1e-3)


def test_gamma_asymptotic():
    for n in (1024, 8192):
        assert G.fading_gamma(n) == pytest.approx(1 / (2 * math.pi * n), rel=2e-3)


def test_pair_probability_limits_and_eq_6_10():
    f = G.FadingGain(16)
    assert f.pair_probability_normalized(1e-300) == pytest.approx(0.25, abs=1e-3)
    assert f.pair_probability_normalized(1.0) == 0.0
    r = np.linspace(0.01, 1.0, 5)
    p = f.pair_probability(r, alpha=0.5, r_o=0.1)
    assert np.all(np.diff(p) < 0)
    gi = G.IdealGain(0.2)
    rmax = gi.max_range(0.5, 0.1)
    assert gi.pair_probability(rmax * 0.999, 0.5, 0.1) == pytest.approx(0.04 / math.pi ** 2)
    assert gi.pair_probability(rmax * 1.001, 0.5, 0.1) == 0.0


def test_pair_probability_monte_carlo():
    """g(s) of Eq. (6.9) against random orientations at a fixed normalized distance."""
    rng = np.random.default_rng(0)
    n, s = 16, 0.3
    f = G.FadingGain(n)
    b1, b2 = rng.uniform(-math.pi, math.pi, (2, 400_000))
    ok = (np.abs(b1) < math.pi / 2) & (np.abs(b2) < math.pi / 2)
    prod = np.where(ok, np.abs(np.cos(b1) * np.cos(b2)) ** n, 0.0)
    est = np.mean(s ** 2 <= prod)
    p = f.pair_probability_normalized(s)
    assert abs(est - p) < 4 * math.sqrt(p * (1 - p) / b1.size)


def test_ranges_and_optimal_power():
    m, c = 10_000, 0.0
    r_o = G.omni_radius(m, c)
    assert math.pi * r_o ** 2 * m == pytest.approx(math.log(m) + c)  # Eq. (6.5), unit-area disc
    for gain in (G.FadingGain(64), G.IdealGain.matching(64)):
        # Sec. 6.4.1: r_G(alpha*) = r_o / sqrt(gamma)
        assert gain.max_range(gain.alpha_opt, r_o) == pytest.approx(r_o / math.sqrt(gain.gamma))
    assert G.max_range(4.0, 3.0, 0.5) == pytest.approx(3.0)  # Eq. (6.8)
    th = 0.25
    assert G.alpha_opt_ideal(th) == pytest.approx(1 / (th ** 2 / math.pi ** 2 * G.ideal_g0(th) ** 2))


def test_rule_of_thumb_ratio():
    """alpha_f*(n) / alpha_i*(theta(n)) -> 4 / (pi ln 2) ~ 1.837: 'about 2' (Sec. 6.4.1)."""
    for n in G.TABLE_6_1_N:
        r = G.alpha_opt_fading(n) / G.alpha_opt_ideal(G.theta_of_n(n))
        assert 1.83 < r < 4 / (math.pi * math.log(2)) + 1e-9


def test_table_6_1_against_thesis_and_the_misprint():
    """Every cell within one unit of its printed last digit (or 0.2 %), except gamma_f at n = 256."""
    from skyloc.experiments.ch6 import _COLS, _TABLE_6_1_DECIMALS, TABLE_6_1

    ours = {r["n"]: r for r in G.table_6_1()}
    bad = []
    for n, printed in TABLE_6_1.items():
        for col, v, dec in zip(_COLS, printed, _TABLE_6_1_DECIMALS[n]):
            o = ours[n][col]
            if abs(o - v) > max(10.0 ** -dec, 2e-3 * abs(v)):
                bad.append((n, col, v, o))
    assert [(n, col) for n, col, *_ in bad] == [(256, "gamma_fading")]
    _, _, printed, right = bad[0]
    assert printed / right == pytest.approx(10.0, rel=1e-3)  # a slipped decimal point
    assert right == pytest.approx(6.2049e-4, rel=1e-4)
    # the neighbours halve with each doubling of n, as the misprinted cell does not
    assert ours[128]["gamma_fading"] / right == pytest.approx(2.0, rel=1e-2)


def test_table_constant_is_the_printed_table():
    """The experiment's copy of Table 6.1 equals the spec's thesis-values.json."""
    from skyloc.experiments.ch6 import TABLE_6_1

    t = _thesis_table()
    assert {row[0]: tuple(row[1:]) for row in t["rows"]} == TABLE_6_1


@pytest.mark.parametrize("bad", [0, 3, -2, 2.5])
def test_bad_n(bad):
    with pytest.raises(ParameterError):
        G.FadingGain(bad)


@pytest.mark.parametrize("bad", [0.0, -0.1, 2.0, float("nan")])
def test_bad_theta(bad):
    with pytest.raises(ParameterError):
        G.IdealGain(bad)


def test_bad_omni_radius():
    with pytest.raises(ParameterError):
        G.omni_radius(100, c=-10)
