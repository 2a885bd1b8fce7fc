"""OMNI inverse design: Table 4.1, Eqs. (4.1)-(4.4), feasibility Eq. (4.2)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.model.errors import ground_error_instrumental, localization_precision
from skyloc.planning.omni import omni_beta_min, omni_d_max, omni_d_min, omni_design, omni_precision
from skyloc.scenario import Area, Drone, Radio, Scenario

#: Table 4.1 as printed: (h, I_w) -> d_min for eps_L = 0.3, 0.6, 0.9 (r = 150 m, eps_s = 0.10 m).
TABLE_4_1 = {
    (15, 2): [19.29, 8.22, 5.83], (15, 5): [27.96, 11.39, 8.16], (15, 10): [43.42, 15.90, 11.22],
    (30, 2): [32.82, 13.86, 9.63], (30, 5): [41.44, 17.61, 12.55], (30, 10): [55.93, 22.78, 16.32],
}
EPS_L = [0.3, 0.6, 0.9]


def _values_path():
    for base in [*Path(__file__).resolve().parents, Path("/work")]:
        p = base / "shared" / "spec" / "thesis-values.json"
        if p.is_file():
            return p
    return None


def _table41():
    for (h, iw), row in TABLE_4_1.items():
        for eps, dmin in zip(EPS_L, row):
            yield h, iw, eps, dmin


def test_embedded_table_matches_thesis_values_json():
    p = _values_path()
    if p is None:
        pytest.skip("thesis-values.json not available")
    t = json.loads(p.read_text())["tab4.1_dmin_omni"]
    assert t["eps_L"] == EPS_L
    assert {(r["h"], r["iw"]): r["d_min"] for r in t["rows"]} == TABLE_4_1


def test_table_4_1_exact_to_two_decimals():
    cells = list(_table41())
    assert len(cells) == 18
    for h, iw, eps, printed in cells:
        ours = omni_d_min(eps, h, iw, eps_s=0.10)
        assert f"{ours:.2f}" == f"{printed:.2f}", (h, iw, eps, ours, printed)


def test_precision_is_eq_3_9_with_eq_4_3():
    d = np.linspace(3, 120, 50)
    for h, iw in [(15, 2), (30, 10), (0, 5)]:
        ours = omni_precision(d, h, iw, 0.1)
        ref = localization_precision(ground_error_instrumental(d, h, 0.1), omni_beta_min(d, iw))
        np.testing.assert_allclose(ours, ref, rtol=1e-12)


def test_precision_strictly_decreasing_in_d_min_and_inverse_roundtrip():
    d = np.geomspace(0.5, 5000, 2000)
    for h, iw in [(15, 2), (30, 10), (5, 0.5)]:
        e = omni_precision(d, h, iw, 0.1)
        assert np.all(np.diff(e) < 0)
        assert e[-1] > 0.2  # limit 2 eps_s from above
        for eps in (0.25, 0.3, 0.6, 2.0):
            dm = omni_d_min(eps, h, iw, 0.1)
            assert omni_precision(dm, h, iw, 0.1) == pytest.approx(eps, rel=1e-10)


def test_beta_min_limits():
    assert omni_beta_min(1e9, 2) == pytest.approx(math.pi / 3)
    assert omni_beta_min(19.29, 2) < math.pi / 3


def test_d_max_eq_4_1():
    assert omni_d_max(150, 15) == pytest.approx(math.sqrt(150**2 - 15**2))
    with pytest.raises(InfeasibleError):
        omni_d_max(10, 15)


def test_precision_below_floor_is_infeasible():
    with pytest.raises(InfeasibleError, match=r"2\*\(eps_s"):
        omni_d_min(0.2, 15, 2, 0.1)
    with pytest.raises(InfeasibleError):
        omni_d_min(0.05, 15, 2, 0.1)


@pytest.mark.parametrize("bad", [0, -2, float("nan")])
def test_bad_iw_is_parameter_error(bad):
    with pytest.raises(ParameterError, match="'i_w' parameter"):
        omni_d_min(0.3, 15, bad)
    sc = Scenario(Area(500, 500))
    with pytest.raises(ParameterError, match="'i_w' parameter"):
        omni_design(sc, 0.3, bad)


def test_eq_4_2_infeasible_names_constraint_and_largest_iw_that_works():
    sc = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15))
    with pytest.raises(InfeasibleError) as exc:
        omni_design(sc, 0.3, 30)
    msg = str(exc.value)
    assert "Eq. (4.2)" in msg and "\n" not in msg
    iw = float(msg.split("--iw <= ")[1].split()[0].rstrip("."))
    d = omni_design(sc, 0.3, iw)  # the suggested value works ...
    assert d.d_min < d.d_max / 2 - d.i_w
    with pytest.raises(InfeasibleError):
        omni_design(sc, 0.3, iw + 0.02)  # ... and a little more does not


def test_eq_4_2_infeasible_suggests_altitude():
    sc = Scenario(Area(500, 500), Radio(100, 0.1), Drone(60))
    with pytest.raises(InfeasibleError) as exc:
        omni_design(sc, 0.3, 2)
    msg = str(exc.value)
    assert "--altitude <= " in msg
    h = float(msg.split("--altitude <= ")[1].split()[0].rstrip("."))
    omni_design(Scenario(Area(500, 500), Radio(100, 0.1), Drone(h)), 0.3, 2)


def test_design_fields_sec_4_3_1():
    sc = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15))
    d = omni_design(sc, 0.3, 2)
    assert d.d_min == pytest.approx(19.29, abs=5e-3)
    assert d.inter_scan == pytest.approx((d.d_max - d.d_min - 4) / 2)
    assert d.f_x == pytest.approx(d.d_min / 2)
    assert d.f_y == pytest.approx((d.d_max - 2) * math.sqrt(3) / 2)
    assert d.scan_length == 2 * 2 * math.ceil((500 + 2 * d.f_y) / 4)
    assert d.inter_scan >= d.d_min / 2  # the assumption behind Eq. (4.2)
    assert d.beta_min == pytest.approx(float(omni_beta_min(d.d_min, 2)))


def test_design_with_position_errors():
    """Extension: gamma_d, gamma_h enter through Eq. (3.7) and a worst-case d_max (docs/decisions/ch4.md)."""
    sc0 = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15))
    sc = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15, gamma_d=0.3, gamma_h=0.2))
    d0, d = omni_design(sc0, 1.0, 2), omni_design(sc, 1.0, 2)
    assert d.d_max == pytest.approx(math.sqrt(150**2 - 15.2**2) - 0.3)
    assert d.d_min > d0.d_min
    assert omni_precision(d.d_min, 15, 2, 0.1, 0.3, 0.2) == pytest.approx(1.0)
    with pytest.raises(InfeasibleError, match="0.8"):
        omni_design(sc, 0.8, 2)  # below 2 (eps_s + gamma_d)
