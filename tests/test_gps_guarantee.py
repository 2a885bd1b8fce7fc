"""Guarantees under drone position error (docs/decisions/gps.md): the OMNI and DIR inverse designs
with E_d of Eq. (3.7), checked by formula references, an optimizing adversary and Monte Carlo
missions with the drone's position errors switched on."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from skyloc.exceptions import InfeasibleError
from skyloc.mission.campaign import run_campaign
from skyloc.mission.dir import localize_dir, simulate_dir
from skyloc.mission.omni import simulate_omni
from skyloc.mission.result import MissionResult
from skyloc.mission.source import SimulatedSource
from skyloc.model.antennas import half_beamwidth, sector_index
from skyloc.model.errors import ground_error_combined, localization_precision
from skyloc.model.geometry import beta_min
from skyloc.model.ranging import keyed_uniforms
from skyloc.model.trilateration import trilaterate, trilaterate_reference
from skyloc.planning.coverage import area_samples, check_dir_plan
from skyloc.planning.dir import (
    dir_beam,
    dir_d_max,
    dir_d_min,
    dir_design,
    dir_precision,
    max_feasible_altitude,
    max_feasible_i_w,
    plan_dir,
)
from skyloc.planning.frames import transform_of
from skyloc.planning.omni import omni_d_max, omni_d_min, omni_design, omni_precision
from skyloc.planning.plan import Plan
from skyloc.planning.registry import get_planner
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

#: The three (gamma_d, gamma_h) pairs of the issue's report, each with a precision it allows:
#: RTK-like, a good GPS with a barometer, the thesis's 3DR Solo (gamma = 1 m, Sec. 3.2).
PAIRS = [(0.1, 0.1, 0.5), (0.5, 0.2, 1.5), (1.0, 1.0, 3.0)]
AREA = Area(200, 360)  # tall enough for DIR's up/dw beams at the large d_min of gamma = 1 m
# (the plans are made with scan_direction="y", the direction "auto" picks here, without also trying x:
# a 200 m tall DIR area would need the slow numerical Theorem-6 check of short areas)


def _sc(gd=0.0, gh=0.0, h=15.0, area=AREA, r=150.0, eps_s=0.1):
    return Scenario(area, Radio(r, eps_s), Drone(h, gamma_d=gd, gamma_h=gh))


# ---------------------------------------------------------------------------------------------
# the formulas
# ---------------------------------------------------------------------------------------------

def _dir_precision_reference(d, h, iw, eps_s, gd, gh):
    """Eq. (3.9) literally: E_d of Eq. (3.7) at d over sin(beta_min / 2), beta_min = pi/3 - 2 theta_c - 4 delta."""
    e_d = gd + h / d * gh + eps_s * math.sqrt(1 + h * h / (d * d))
    theta_c = math.atan(iw / 2 / d)
    delta = math.asin(gd / d)
    return e_d / math.sin((math.pi / 3 - 2 * theta_c - 4 * delta) / 2)


@pytest.mark.parametrize("gd, gh, eps", PAIRS)
@pytest.mark.parametrize("h, iw", [(15, 2), (30, 5), (22.5, 11.3)])
def test_dir_precision_is_eq_3_9_with_eq_3_7_and_roundtrips(gd, gh, eps, h, iw):
    d = dir_d_min(eps, h, iw, 0.1, gd, gh)
    assert dir_precision(d, h, iw, 0.1, gd, gh) == pytest.approx(eps, rel=1e-12)
    assert _dir_precision_reference(d, h, iw, 0.1, gd, gh) == pytest.approx(eps, rel=1e-12)
    # strictly decreasing on the domain: a slightly smaller d_min does not give the precision
    assert dir_precision(d * 0.999, h, iw, 0.1, gd, gh) > eps
    theta, beta = dir_beam(iw, d, gd)
    assert theta == pytest.approx(half_beamwidth(iw, d) + math.asin(gd / d))
    assert beta == pytest.approx(math.pi / 3 - 2 * (theta + math.asin(gd / d)))
    assert theta < math.pi / 6  # the six sectors stay disjoint


@pytest.mark.parametrize("gd, gh, eps", PAIRS)
def test_omni_precision_is_eq_3_9_with_eq_3_7(gd, gh, eps):
    for h, iw in [(15, 2), (30, 1.5)]:
        d = omni_d_min(eps, h, iw, 0.1, gd, gh)
        b = 2 * math.atan((d / 2) / (math.sqrt(3) * d / 2 + 2 * iw))  # Eq. (4.3)
        ref = float(localization_precision(ground_error_combined(d, h, 0.1, gd, gh), b))
        assert ref == pytest.approx(eps, rel=1e-12)
        assert omni_precision(d, h, iw, 0.1, gd, gh) == pytest.approx(eps, rel=1e-12)


def test_gamma_zero_is_the_thesis_bit_for_bit():
    """gamma = 0 takes the printed Eqs. (4.4), (7.2), (4.1), (7.1): Tables 4.1/7.2 and the paths are unchanged."""
    for h, iw, e in [(15, 2, 0.3), (30, 10, 0.9), (15, 5, 0.6)]:
        assert dir_d_min(e, h, iw, 0.1, 0.0, 0.0) == dir_d_min(e, h, iw, 0.1)
        assert omni_d_min(e, h, iw, 0.1, 0.0, 0.0) == omni_d_min(e, h, iw, 0.1)
    sc = _sc(area=Area(500, 500))
    assert dir_d_max(150, 15) == sc.d_max and omni_d_max(150, 15) == pytest.approx(sc.d_max, rel=1e-15)
    d = dir_design(sc, 0.3, 2)
    assert d.theta == half_beamwidth(2, d.d_min) and d.beta_min == math.pi / 3 - 2 * d.theta
    assert round(d.d_min, 2) == 16.75 and round(omni_design(sc, 0.3, 2).d_min, 2) == 19.29


@pytest.mark.parametrize("gd, gh, eps", PAIRS)
def test_designs_with_errors_are_more_demanding_and_in_reach(gd, gh, eps):
    sc0, sc = _sc(), _sc(gd, gh)
    for design in (dir_design, omni_design):
        d0, d = design(sc0, eps, 2), design(sc, eps, 2)
        assert d.d_min > d0.d_min and d.d_max < d0.d_max
        # d_max is the worst-case reach: the farthest actual drone position is exactly at range r
        assert math.hypot(d.d_max + gd, 15 + gh) == pytest.approx(150)


@pytest.mark.parametrize("planner", ["omni", "dir"])
@pytest.mark.parametrize("gd, eps", [(0.5, 0.3), (0.5, 1.2), (1.0, 2.0), (0.0, 0.2)])
def test_below_the_floor_is_infeasible_with_the_numbers(planner, gd, eps):
    """Theorem 1: E_d >= gamma_d + eps_s and 1/sin(beta_min/2) >= 2, so eps_L <= 2 (eps_s + gamma_d) is impossible."""
    design = get_planner(planner).make_design(_sc(gd, 0.2), precision=eps, i_w=2)
    assert not design.feasible and design.constraint in ("Eq. (4.4)", "Eq. (7.2)")
    floor = 2 * (0.1 + gd)
    assert f"2*(eps_s + gamma_d) = {floor:g} m" in design.reason or f"2 eps_s = {floor:g} m" in design.reason
    assert design.suggestions["precision"] > floor
    if gd and eps / 2 - 0.1 > 0:
        assert design.suggestions["gamma_d"] < eps / 2 - 0.1  # a GPS that would do
        assert "--gamma-d below" in design.reason
    # just above the floor some (large) d_min works
    d_min = (omni_d_min if planner == "omni" else dir_d_min)(floor * 1.01, 15, 0.5, 0.1, gd, 0.2)
    assert math.isfinite(d_min) and d_min > 15


def test_way_out_suggestions_account_for_the_errors():
    iw = max_feasible_i_w(1.5, 15, 150, 0.1, 0.5, 0.2)
    h = max_feasible_altitude(1.5, 150, 2, 0.1, 0.5, 0.2)
    assert iw < max_feasible_i_w(1.5, 15, 150, 0.1) and h < max_feasible_altitude(1.5, 150, 2, 0.1)
    dir_design(_sc(0.5, 0.2), 1.5, iw * 0.99)  # feasible
    with pytest.raises(InfeasibleError) as exc:
        dir_design(_sc(0.5, 0.2), 1.5, iw * 1.02)
    assert exc.value.suggestions["i_w"] == pytest.approx(iw, abs=0.011)


# ---------------------------------------------------------------------------------------------
# geometry under the displaced drone (docs/decisions/gps.md, DIR)
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("gd, gh, eps", PAIRS)
def test_dir_coverage_from_the_displaced_drone(gd, gh, eps):
    """Theorem 6 with theta_c = theta - delta: a node inside the theta_c sector of the nominal waypoint is
    inside the theta sector of every drone position within gamma_d, so coverage holds physically."""
    plan = plan_dir(_sc(gd, gh), eps, 2)
    theta = plan.guarantee["theta"]
    d_min = plan.guarantee.d_min
    theta_c = theta - math.asin(gd / d_min)
    assert theta_c == pytest.approx(half_beamwidth(2, d_min))
    narrowed = Plan(plan.algorithm, plan.waypoints, plan.scan, plan.number, plan.polyline, plan.altitude,
                    {**plan.guarantee.to_dict(), "theta": theta_c}, plan.params)
    assert check_dir_plan(narrowed, samples=1500, seed=3).ok
    # and the displacement geometry itself: worst offsets (perpendicular, |offset| = gamma_d) at d = d_min
    rng = np.random.default_rng(0)
    w = np.zeros((4000, 2))
    psi = rng.uniform(-theta_c, theta_c, 4000)
    dist = d_min * (1 + rng.random(4000))
    p = np.column_stack([dist * np.cos(psi), dist * np.sin(psi)])
    phi = np.arctan2(p[:, 1], p[:, 0]) + np.pi / 2 * rng.choice([-1, 1], 4000)
    actual = w + gd * np.column_stack([np.cos(phi), np.sin(phi)])
    assert (sector_index(actual, p, theta) == 0).all()


class ActualSectorSource:
    """A simulated source whose beams leave the *actual* drone position (the physical model), not the
    nominal waypoint as :class:`SimulatedSource` does: same keyed offsets as its ranges."""

    def __init__(self, plan, nodes, scenario, key):
        self._inner = SimulatedSource(plan, nodes, scenario, key)
        self._w, self._p = plan.waypoints, np.asarray(nodes, float)
        self._key, self._gd = int(key), scenario.drone.gamma_d
        self._t = transform_of(plan)
        self.n_nodes = self._inner.n_nodes

    def pairs(self, *a, **k):
        return self._inner.pairs(*a, **k)

    def near(self, wp):
        return self._inner.near(wp)

    def measure(self, wi, ni):
        return self._inner.measure(wi, ni)

    def sectors(self, wi, ni, theta):
        wi, ni = np.broadcast_arrays(np.asarray(wi, np.int64), np.asarray(ni, np.int64))
        u = keyed_uniforms(self._key, wi, ni)  # the streams of measure_keyed: radius, angle
        rho, phi = self._gd * np.sqrt(u[0]), 2 * np.pi * u[1]
        actual = self._w[wi] + np.stack([rho * np.cos(phi), rho * np.sin(phi)], -1)
        t = self._t  # the orientations of Table 7.1 are relative to the scans: the canonical frame
        return sector_index(t.to_canonical(actual), t.to_canonical(self._p[ni]), theta)


def _campaign(planner, plan, sc, n=120, missions=3, seed=7, physical=False):
    e = get_planner(planner)
    if not physical:
        return run_campaign(e.simulate, plan, sc, n, missions, seed=seed)
    out = []
    for i in range(missions):
        nodes = deploy_uniform(sc.area, n, seed * 1000 + i)
        out.append(MissionResult.of(localize_dir(plan, ActualSectorSource(plan, nodes, sc, seed + i)), nodes))
    return out


@pytest.mark.parametrize("gd, gh, eps", PAIRS)
@pytest.mark.parametrize("planner, physical", [("omni", False), ("dir", False), ("dir", True)])
def test_monte_carlo_every_mission_within_the_promise(planner, physical, gd, gh, eps):
    """Missions with the drone's position errors switched on: every mission's worst error <= eps_L and
    every node localized (DIR also with the beams leaving the displaced drone)."""
    sc = _sc(gd, gh)
    plan = get_planner(planner).make_plan(sc, precision=eps, i_w=2.0, scan_direction="y")
    assert get_planner(planner).check(plan, samples=1500).ok
    res = _campaign(planner, plan, sc, physical=physical)
    worst = max(r.worst_error for r in res)
    assert worst <= eps, (worst, eps)
    assert all(r.localized.all() for r in res)


# ---------------------------------------------------------------------------------------------
# an optimizing adversary: the worst errors the model allows, at the worst points of the area
# ---------------------------------------------------------------------------------------------

def _range_box(anchors, p, h, eps_s, gd, gh):
    """Exact interval of the measured ground distance for each anchor (ch. 3, the cylinder of Fig. 3.2)."""
    d = np.hypot(*(anchors - p).T)
    s_hi = np.hypot(d + gd, h + gh) + eps_s
    s_lo = np.hypot(np.maximum(d - gd, 0), np.maximum(h - gh, 0)) - eps_s
    return np.sqrt(np.maximum(s_lo ** 2 - h ** 2, 0)), np.sqrt(s_hi ** 2 - h ** 2)


def _adversary(anchors, p, h, eps_s, gd, gh, refine: bool) -> float:
    """Largest least-squares error over every admissible error: all 8 corners of the box, then a
    bounded local maximization (L-BFGS-B) from the worst corner."""
    lo, hi = _range_box(anchors, p, h, eps_s, gd, gh)
    corners = np.array([[(lo, hi)[(k >> i) & 1][i] for i in range(3)] for k in range(8)])
    x0 = np.repeat(p[None], 8, 0)
    est = trilaterate(np.repeat(anchors[None], 8, 0), corners, x0=x0).position
    err = np.hypot(*(est - p).T)
    best = float(np.nanmax(err))
    if refine:
        start = corners[int(np.nanargmax(err))]

        def f(r):
            return -float(np.linalg.norm(trilaterate_reference(anchors[None], r[None], x0=p[None]).position - p))

        res = minimize(f, start, method="L-BFGS-B", bounds=list(zip(lo, hi)))
        best = max(best, -res.fun)
    return best


@pytest.mark.parametrize("gd, gh, eps", PAIRS)
@pytest.mark.parametrize("planner", ["omni", "dir"])
def test_optimizing_adversary_stays_within_the_promise(planner, gd, gh, eps):
    sc = _sc(gd, gh)
    plan = get_planner(planner).make_plan(sc, precision=eps, i_w=2.0, scan_direction="y")
    pts = transform_of(plan).to_area(area_samples(*plan.params["area"], 1200, seed=1))
    # the protocol's own ranging triangle of each point (noise free), then Eq. (3.9) at each
    quiet = Scenario(sc.area, Radio(sc.radio.r, 0.0), Drone(sc.drone.h))
    sim = simulate_omni if planner == "omni" else simulate_dir
    r = sim(plan, pts, quiet, 0)
    assert r.localized.all()
    tri = plan.waypoints[r.waypoints_used]
    d = np.hypot(*(tri - pts[:, None]).transpose(2, 0, 1)).min(1)
    bound = localization_precision(ground_error_combined(d, sc.drone.h, 0.1, gd, gh), beta_min(pts, tri))
    assert bound.max() <= eps * (1 + 1e-9)
    worst = np.argsort(bound)[::-1][:40]
    adv = [_adversary(tri[i], pts[i], sc.drone.h, 0.1, gd, gh, refine=k < 4) for k, i in enumerate(worst)]
    assert max(adv) <= eps, (max(adv), eps)
    assert max(adv) > 0.5 * eps  # the adversary is not toothless: it gets close to the star's vertex
