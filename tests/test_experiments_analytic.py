"""Analytic figures (4.4, 4.5, 7.10, 7.11): their checks hold, and the closed forms survive an
optimizing adversary that searches the diamond / the sectors' polygon for a smaller angle."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from skyloc.experiments import run_experiment
from skyloc.experiments.analytic import SQRT3, beta_at_a, dir_sector_setup, omni_diamond_waypoints
from skyloc.model.antennas import in_sector
from skyloc.model.geometry import beta_min


@pytest.mark.parametrize("exp_id", ["fig4.4", "fig4.5", "fig7.10", "fig7.11"])
def test_checks_hold(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, quick=True)
    checks = [c for c in res.report.comparisons if c.holds is not None]
    assert checks and all(c.holds for c in checks), [c for c in checks if not c.holds]
    assert (res.outdir / f"{exp_id}.png").is_file()


def _diamond_point(x_v, i_w, uv):
    u, v = np.clip(uv, 0.0, 1.0)
    a = np.array([x_v - 2 * i_w / SQRT3, 0.0])
    d = np.array([x_v - i_w / SQRT3, -i_w])
    b = np.array([x_v - i_w / SQRT3, i_w])
    return a + u * (d - a) + v * (b - a)


@pytest.mark.parametrize("x_v, i_w, H", [(70.0, 2.0, 63.0), (25.0, 5.0, 40.0), (40.0, 10.0, 30.0)])
def test_no_point_of_the_diamond_beats_a_v(x_v, i_w, H):
    w = omni_diamond_waypoints(x_v, i_w, H)
    closed = float(beta_at_a(x_v, i_w))
    assert abs(float(beta_min(_diamond_point(x_v, i_w, (0, 0)), w)) - closed) < 1e-12
    rng = np.random.default_rng(1)
    for start in rng.uniform(0, 1, (12, 2)):
        r = minimize(lambda uv: float(beta_min(_diamond_point(x_v, i_w, uv), w)), start, method="Nelder-Mead",
                     options={"xatol": 1e-10, "fatol": 1e-14})
        assert r.fun >= closed - 1e-12


@pytest.mark.parametrize("theta_deg", [3.0, 10.0, 20.0, 27.0])
def test_no_point_of_the_sectors_polygon_beats_theorem_7(theta_deg):
    th = math.radians(theta_deg)
    w, psi, d_max = dir_sector_setup(th)
    bound = math.pi / 3 - 2 * th

    def inside(p):
        return all(bool(in_sector(w[i], p, psi[i], th, d_max)) for i in range(3))

    def objective(p):  # beta_min inside, a large penalty outside (the adversary stays in the polygon)
        return float(beta_min(p, w)) if inside(p) else 10.0

    rng = np.random.default_rng(2)
    starts = [p for p in rng.uniform([0, -d_max / 2], [d_max, d_max / 2], (4000, 2)) if inside(p)][:15]
    assert starts
    for s in starts:
        r = minimize(objective, s, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-13, "maxiter": 4000})
        assert r.fun >= bound - 1e-9
