"""DIR design: Eq. (7.2), its inverse (Tab. 7.2) and the feasibility errors (Secs. 7.3-7.4)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.model.errors import ground_error_instrumental, localization_precision
from skyloc.planning.dir import (
    dir_d_min,
    dir_design,
    dir_precision,
    max_feasible_altitude,
    max_feasible_i_w,
    plan_dir,
)
from skyloc.scenario import Area, Drone, Radio, Scenario

# Tab. 7.2 as printed (r = 150 m, eps_s = 0.10 m); checked against thesis-values.json when present.
TAB_7_2 = {"eps_L": [0.3, 0.6, 0.9], "rows": [
    {"h": 15, "iw": 2, "d_min": [16.75, 7.35, 5.33]}, {"h": 15, "iw": 5, "d_min": [22.43, 10.62, 8.31]},
    {"h": 15, "iw": 10, "d_min": [33.25, 16.41, 13.43]}, {"h": 30, "iw": 2, "d_min": [30.06, 12.61, 8.72]},
    {"h": 30, "iw": 5, "d_min": [35.28, 15.77, 11.64]}, {"h": 30, "iw": 10, "d_min": [44.86, 21.25, 16.62]}]}
VALUES_PATH = Path("/work/shared/spec/thesis-values.json")


def _table():
    if VALUES_PATH.is_file():
        tab = json.loads(VALUES_PATH.read_text())["tab7.2_dmin_dir"]
        assert tab["eps_L"] == TAB_7_2["eps_L"] and tab["rows"] == TAB_7_2["rows"]
    return TAB_7_2


def test_table_7_2_exact_to_two_decimals():
    tab = _table()
    for row in tab["rows"]:
        for eps_l, printed in zip(tab["eps_L"], row["d_min"]):
            ours = dir_d_min(eps_l, row["h"], row["iw"], eps_s=0.10)
            assert f"{ours:.2f}" == f"{printed:.2f}", (row, eps_l, ours)


def test_inverse_is_exact():
    for h in (0, 15, 30, 60):
        for iw in (1, 2, 5, 10):
            for e in (0.25, 0.3, 0.6, 0.9, 2.0):
                d = dir_d_min(e, h, iw)
                assert math.isclose(dir_precision(d, h, iw), e, rel_tol=1e-11)
                assert d > math.sqrt(3) * iw / 2


def test_eq_7_2_is_theorem_8():
    # eps_L = E_d(eps_s) at d_min (Eq. 3.1) / sin(beta_min / 2), beta_min = pi/3 - 2 theta (Theorem 7).
    for d, h, iw in [(16.75, 15, 2), (33.25, 15, 10), (21.25, 30, 10)]:
        theta = math.atan(iw / 2 / d)
        want = localization_precision(ground_error_instrumental(d, h, 0.1), math.pi / 3 - 2 * theta)
        assert math.isclose(dir_precision(d, h, iw, 0.1), float(want), rel_tol=1e-12)


def test_precision_decreases_with_d_min():
    d = np.linspace(2, 500, 400)
    e = dir_precision(d, 15, 2)
    assert np.all(np.diff(e) < 0) and e[-1] > 0.2


def test_infeasible_precision_floor():
    with pytest.raises(InfeasibleError, match=r"2 eps_s = 0.2 m"):
        dir_d_min(0.2, 15, 2)


def test_angle_bound_requirement():
    with pytest.raises(InfeasibleError, match=r"1 - sqrt\(3\) I_w/\(2 d_min\) > 0"):
        dir_precision(1.0, 15, 2)  # sqrt(3) * 2 / 2 = 1.73 > 1


def test_parameter_errors():
    with pytest.raises(ParameterError, match="The 'i_w' parameter of dir_d_min must be > 0. Got -2 instead."):
        dir_d_min(0.3, 15, -2)
    sc = Scenario(Area(500, 500))
    with pytest.raises(ParameterError, match="'precision' parameter of dir_design"):
        dir_design(sc, 0, 2)


def test_no_stripe_names_constraint_and_way_out():
    sc = Scenario(Area(500, 500), Radio(r=150), Drone(h=15))
    with pytest.raises(InfeasibleError) as exc:
        dir_design(sc, 0.3, 40)
    msg = str(exc.value)
    assert "(d_max - d_min - 2 I_w)/2" in msg and "--iw below" in msg
    iw = max_feasible_i_w(0.3, 15, 150)
    assert exc.value.constraint == "Sec. 7.3.1 stripe width"
    assert exc.value.suggestions["i_w"] == pytest.approx(iw, abs=0.011)
    dir_design(sc, 0.3, iw * 0.999)  # the suggested way out works
    with pytest.raises(InfeasibleError):
        dir_design(sc, 0.3, iw * 1.001)
    # Too high an altitude: the message proposes a lower one, which works.
    sc_hi = Scenario(Area(500, 500), Radio(r=150), Drone(h=120))
    with pytest.raises(InfeasibleError, match="--altitude below"):
        dir_design(sc_hi, 0.3, 10)
    h_ok = max_feasible_altitude(0.3, 150, 10)
    dir_design(Scenario(Area(500, 500), Radio(r=150), Drone(h=h_ok * 0.999)), 0.3, 10)


def test_area_too_short():
    # 500 x 50: most of Q cannot see the up/dw beams of its neighbouring scans.
    with pytest.raises(InfeasibleError, match="Area too short"):
        plan_dir(Scenario(Area(500, 50)), 0.3, 2)


def test_short_but_coverable_area_is_accepted():
    # Below the sufficient height of the border cases, yet every point gets the three types
    # (farther scans serve the border nodes): the plan is built and its missions localize all.
    from skyloc.mission.dir import simulate_dir
    from skyloc.scenario import deploy_uniform

    sc = Scenario(Area(300, 100), Radio(150, 0.1), Drone(15))
    assert dir_design(sc, 0.6, 10).short_area
    plan = plan_dir(sc, 0.6, 10)
    res = simulate_dir(plan, deploy_uniform(sc.area, 400, seed=1), sc, seed=2)
    assert res.localized.all() and res.worst_error <= 0.6


def test_design_numbers():
    des = dir_design(Scenario(Area(500, 500), Radio(150, 0.1), Drone(15)), 0.3, 2)
    assert f"{des.d_min:.2f}" == "16.75"
    assert math.isclose(des.d_max, math.sqrt(150 ** 2 - 15 ** 2))
    assert math.isclose(des.theta, math.atan(1 / des.d_min))
    assert math.isclose(des.beta_min, math.pi / 3 - 2 * des.theta)
    assert des.inter_scan <= des.stripe_max
    d = des.to_dict()
    assert d["n_scans"] == des.n_stripes + 1 and math.isclose(d["theta_deg"], math.degrees(des.theta))
