"""Plans and missions over relief (issue 26, steps 2-4): relief analysis, AMSL / terrain-following
designs, the independent checker, the Monte Carlo on the terrain and the property test."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from skyloc import Area, Drone, Radio, Scenario
from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.field.geodesy import LocalFrame
from skyloc.field.terrain import FlatGround, local_dem, open_dem
from skyloc.mission.terrain import simulate_on_terrain
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.planning.relief import (
    NodeAntenna,
    TerrainPlan,
    check_terrain_plan,
    densify,
    plan_on_terrain,
    reach_extremes,
    relief_of,
    terrain_flight_time,
)

SC = Scenario(Area(120, 100), Radio(60, 0.1), Drone(10))
#: per algorithm, a scenario and precision that a 10 % slope with a 15 m hill admits in both modes
CASES = {"omni": (Scenario(Area(120, 100), Radio(150, 0.1), Drone(10)), 1.5), "dir": (SC, 2.0)}


@dataclass(frozen=True)
class Analytic:
    """A ground given by a formula (the property test: no raster per example)."""

    fn: object
    accuracy: float = 0.0
    flat: bool = False
    pixel_m: float = 4.0
    statement: str = "analytic test ground"

    def height(self, xy):
        p = np.asarray(xy, float)
        return np.asarray(self.fn(p[..., 0], p[..., 1]), float)


def slope_hill(s=0.10, hill=15.0, cx=60.0, cy=50.0, sigma=30.0):
    return lambda x, y: 200.0 + s * x + hill * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sigma ** 2))


@pytest.mark.parametrize("algorithm", ["omni", "dir"])
def test_flat_ground_gives_the_core_plan_bit_for_bit(algorithm):
    tp = plan_on_terrain(algorithm, SC, 1.0, 2.0, FlatGround(0.0), "follow")
    core = (plan_omni if algorithm == "omni" else plan_dir)(SC, 1.0, 2.0)
    assert tp.plan == core and tp.h_design == 10.0 and tp.terrain == "assumes flat ground at the take-off altitude"
    assert check_terrain_plan(tp, FlatGround(0.0), samples=200).ok


def test_reach_extremes_bound_the_disc():
    g = Analytic(slope_hill())
    pts = np.array([[0.0, 0.0], [60.0, 50.0], [130.0, -20.0]])
    lo, hi, slope = reach_extremes(g, pts, 40.0, step=2.0)
    assert 0.10 < slope < 0.5
    for p, a, b in zip(pts, lo, hi):
        rr, th = np.meshgrid(np.linspace(0, 40, 81), np.linspace(0, 2 * np.pi, 181))
        disc = p + np.stack([rr * np.cos(th), rr * np.sin(th)], -1).reshape(-1, 2)
        z = g.height(disc)
        assert a <= z.min() + 1e-9 and b >= z.max() - 1e-9        # conservative
        assert z.min() - a < 2.0 and b - z.max() < 2.0              # and tight (margin ~ slope * 2 step)


def test_relief_of_on_a_plane_is_the_slope_times_the_reach():
    g = Analytic(lambda x, y: 0.1 * x)
    rel = relief_of(np.array([[0.0, 0.0]]), np.array([10.0]), g, 50.0, NodeAntenna(0.0, 1.0), step=1.0)
    assert rel.h_hi[0] == pytest.approx(15.0, abs=0.3) and rel.h_lo[0] == pytest.approx(10 - 5 - 1, abs=0.3)


@pytest.mark.parametrize("algorithm", ["omni", "dir"])
def test_dem_plans_keep_the_guarantee(tmp_path, algorithm):
    """A raster DEM (UTM) of a 10 % slope with a 15 m hill: both modes pass the checker, follow is lower."""
    frame = LocalFrame(43.0921, 12.3884, 200.0)
    dem = open_dem(local_dem(tmp_path / "r.tif", frame, slope_hill(), (-420, -420, 560, 540), pixel=4.0), frame,
                   accuracy=0.05)
    sc, eps = CASES[algorithm]
    plans = {m: plan_on_terrain(algorithm, sc, eps, 2.0, dem, m) for m in ("amsl", "follow")}
    for tp in plans.values():
        c = check_terrain_plan(tp, dem, samples=300)
        assert c.ok, c.failures[:3]
        assert c.details["terrain"]["min_clearance_m"] >= 10.0 - 1e-6
        assert tp.relief.worst <= tp.h_design
    assert plans["follow"].h_design < plans["amsl"].h_design
    assert np.ptp(plans["amsl"].route_z) == 0 and np.ptp(plans["follow"].route_z) > 20
    t = terrain_flight_time(plans["follow"], sc.drone)
    assert t["flight_time_s"] > 0 and t["vertical_slowdown_s"] >= 0


def test_checker_catches_a_flat_design_over_relief():
    g = Analytic(slope_hill())
    sc, eps = CASES["omni"]
    tp = plan_on_terrain("omni", sc, eps, 2.0, g, "follow")
    core = plan_omni(sc, eps, 2.0)
    flat = TerrainPlan(core, "follow", 10.0, g.height(core.waypoints) + 10,
                       tp.route_xy, tp.route_z, tp.relief, SC.drone.gamma_h, 0.0, NodeAntenna(), "x", 0.0)
    c = check_terrain_plan(flat, g, samples=200)
    assert not c.ok and any("relative height above h_design" in f for f in c.failures)


def test_relief_no_design_absorbs_is_refused_with_the_numbers():
    # a 45 m cliff: the DEM read at an estimate eps_L off may be 45 m wrong (the s_max eps_L term of gamma_v)
    cliff = Analytic(lambda x, y: np.where(x < 60, 0.0, 45.0), pixel_m=2.0)
    with pytest.raises(InfeasibleError, match=r"worst relative height.*gamma_v = \d+\.\d\d m.*"
                                              r"the design accepts a worst relative height of at most"):
        plan_on_terrain("omni", SC, 1.0, 2.0, cliff, "amsl")
    # a smooth 60 m hill: the relief itself (measured) is too much at constant AMSL
    hill = Analytic(slope_hill(0.0, 60.0, 60.0, 50.0, 60.0))
    sc, eps = CASES["dir"]
    with pytest.raises(InfeasibleError, match=r"worst relative height over the waypoints' reach is \d+\.\d m"):
        plan_on_terrain("dir", sc, eps, 2.0, hill, "amsl")


def test_terrain_mission_within_eps_and_the_flat_user_is_not():
    g = Analytic(slope_hill(0.10, 15.0), accuracy=0.05)
    nodes = np.random.default_rng(2).uniform([0, 0], [120, 100], (150, 2))
    tp = plan_on_terrain("dir", SC, 1.0, 2.0, g, "follow")
    res = simulate_on_terrain(tp.plan, nodes, SC, 5, tp.z, g, g, tp.antenna)
    assert res["n_localized"] == 150 and res["max_error"] <= 1.0
    flat = plan_dir(SC, 1.0, 2.0)
    home = float(g.height(flat.polyline[:1])[0])
    z = np.full(flat.n_waypoints, home + 10.0)
    res_flat = simulate_on_terrain(flat, nodes, SC, 5, z, g, FlatGround(home), NodeAntenna())
    assert res_flat["n_localized"] < 150 or res_flat["max_error"] > 1.0


def test_densify():
    p = densify(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0]]), 4.0)
    assert len(p) == 5 and np.hypot(*np.diff(p, axis=0).T).max() <= 4.0


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(s=st.floats(0.0, 0.2), hill=st.floats(-20.0, 30.0), cx=st.floats(0, 120), cy=st.floats(0, 100),
       mode=st.sampled_from(["amsl", "follow"]), algorithm=st.sampled_from(["omni", "dir"]),
       seed=st.integers(0, 1000))
# a valley that needs so fine a DIR grid that the waypoint guard refuses it (found by a CI run)
@example(s=0.07015624046277928, hill=-16.51953125, cx=0.0, cy=1.0, mode="amsl", algorithm="dir", seed=0)
def test_property_within_eps_or_refused(s, hill, cx, cy, mode, algorithm, seed):
    """Random slopes and hills: the simulated worst error is within eps_L, or the design refuses."""
    g = Analytic(slope_hill(s, hill, cx, cy, 25.0), accuracy=0.05)
    sc, eps = CASES[algorithm]
    try:
        tp = plan_on_terrain(algorithm, sc, eps, 2.0, g, mode)
    except InfeasibleError as e:
        assert "worst relative height" in str(e)
        return
    except ParameterError as e:  # the design is too fine for a flyable plan: refused by guards.check_waypoints
        assert "waypoints (limit" in str(e)
        return
    nodes = np.random.default_rng(seed).uniform([0, 0], [120, 100], (60, 2))
    res = simulate_on_terrain(tp.plan, nodes, sc, seed, tp.z, g, g, tp.antenna)
    assert res["n_localized"] == 60
    assert res["max_error"] <= eps, (res["max_error"], tp.to_dict())
    assert not math.isnan(res["max_error"])


def test_auto_mode_picks_the_shorter_feasible_flight():
    from skyloc.planning.relief import plan_on_terrain_auto

    g = Analytic(slope_hill(), accuracy=0.05)
    sc, eps = CASES["dir"]
    both = {m: terrain_flight_time(plan_on_terrain("dir", sc, eps, 2.0, g, m), sc.drone)["flight_time_s"]
            for m in ("amsl", "follow")}
    tp = plan_on_terrain_auto("dir", sc, eps, 2.0, g)
    assert tp.mode == min(both, key=both.get)
    with pytest.raises(InfeasibleError, match="amsl.*follow|follow.*amsl"):
        plan_on_terrain_auto("dir", sc, 0.3, 2.0, g)


def test_antenna_height_range_enters_the_design_and_the_mission():
    """Nodes on 0.5-1.5 m poles: gamma_v grows by the half spread, the missions stay within eps_L."""
    g = Analytic(slope_hill(), accuracy=0.05)
    sc, eps = CASES["dir"]
    ant = NodeAntenna(0.5, 1.5)
    tp = plan_on_terrain("dir", sc, eps, 2.0, g, "follow", ant)
    tp0 = plan_on_terrain("dir", sc, eps, 2.0, g, "follow")
    assert tp.gamma_v == pytest.approx(tp0.gamma_v + 0.5)
    assert check_terrain_plan(tp, g, samples=200).ok
    nodes = np.random.default_rng(4).uniform([0, 0], [120, 100], (120, 2))
    res = simulate_on_terrain(tp.plan, nodes, sc, 9, tp.z, g, g, ant)
    assert res["n_localized"] == 120 and res["max_error"] <= eps


def test_terrain_source_on_flat_ground_is_the_flat_source():
    """Reference: over flat ground at z = h (no DEM error, antenna 0) the terrain source measures what
    SimulatedSource measures, pair by pair (same keyed noise, same model)."""
    from skyloc.mission.source import SimulatedSource
    from skyloc.mission.terrain import TerrainSource

    sc = Scenario(Area(120, 100), Radio(60, 0.1), Drone(10, gamma_d=0.3, gamma_h=0.2))
    plan = plan_dir(sc, 2.0, 2.0)
    nodes = np.random.default_rng(0).uniform([0, 0], [120, 100], (30, 2))
    flat, ter = SimulatedSource(plan, nodes, sc, 11), TerrainSource(
        plan, nodes, sc, 11, np.full(plan.n_waypoints, 10.0), FlatGround(0.0), FlatGround(0.0), NodeAntenna())
    wi, ni = np.meshgrid(np.arange(0, plan.n_waypoints, 7), np.arange(30))
    a, b = flat.measure(wi, ni), ter.measure(wi, ni)
    assert (a.in_range == b.in_range).all() and b.in_range.any()
    m = a.in_range
    np.testing.assert_allclose(b.slant[m], a.slant[m], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.ground[m], a.ground[m], rtol=0, atol=1e-9)
    assert (a.below[m] == b.below[m]).all()
