"""Flight model: route (waypoints merged into the path), stop-and-go path time against a step-by-step
reference, hover rules, battery verdict, Drone validation."""

import dataclasses
import math

import numpy as np
import pytest

from skyloc.exceptions import InputFileError, ParameterError
from skyloc.field.flight_time import flight_estimate, path_time, path_time_reference, route_stops
from skyloc.field.route import (
    HOVER_KEYS,
    N_ORIENTATIONS,
    build_route,
    default_hover_s,
    plan_hover_s,
)
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.planning.plan import Plan
from skyloc.scenario import Area, Drone, Radio, Scenario

SC = Scenario(Area(300, 200), Radio(r=150), Drone(h=15))


@pytest.fixture(scope="module")
def plans():
    return {"omni": plan_omni(SC, 0.3, 10.0), "dir": plan_dir(SC, 0.3, 10.0)}


def test_single_leg_closed_forms():
    v, a = 7.0, 2.5
    long_leg = np.array([[0.0, 0.0], [100.0, 0.0]])
    t, n = path_time(long_leg, np.zeros(2), v, a)
    assert n == 2 and t == pytest.approx(100 / v + v / a)  # trapezoid: cruise + one v/a
    short = np.array([[0.0, 0.0], [10.0, 0.0]])  # 10 m < v^2/a = 19.6 m
    assert path_time(short, np.zeros(2), v, a)[0] == pytest.approx(2 * math.sqrt(10 / a))
    # collinear vertices are flown through; a 90 degree corner is a stop
    straight = np.array([[0.0, 0], [40, 0], [100, 0]])
    assert path_time(straight, np.zeros(3), v, a)[0] == pytest.approx(100 / v + v / a)
    corner = np.array([[0.0, 0], [50, 0], [50, 50]])
    assert path_time(corner, np.zeros(3), v, a)[0] == pytest.approx(2 * (50 / v + v / a))
    assert route_stops(corner, np.zeros(3)).tolist() == [True, True, True]
    assert route_stops(straight, np.array([0, 3.0, 0])).tolist() == [True, True, True]


@pytest.mark.parametrize("seed", range(4))
def test_path_time_matches_step_by_step_reference(seed):
    rng = np.random.default_rng(seed)
    k = 7
    pts = np.cumsum(rng.normal(0, 25, (k, 2)), axis=0)
    pts[2] = pts[1] + 0.5 * (pts[3] - pts[1])  # a collinear pass-through vertex
    hold = np.where(rng.random(k) < 0.3, 2.0, 0.0)
    v, a = float(rng.uniform(4, 12)), float(rng.uniform(1.5, 4))
    fast, _ = path_time(pts, hold, v, a)
    slow = path_time_reference(pts, hold, v, a, dt=2e-4)
    assert fast == pytest.approx(slow, rel=2e-3, abs=0.02)


def test_route_merges_hover_waypoints_in_flight_order(plans):
    for p in plans.values():
        r0 = build_route(p, 0.0)
        assert np.allclose(r0.points, p.polyline) and r0.n_hover == 0
        r = build_route(p, 3.0)
        assert r.length == pytest.approx(p.length, rel=1e-12)
        idx = r.waypoint[r.waypoint >= 0]
        assert idx.tolist() == list(range(p.n_waypoints))  # every waypoint once, in order
        assert np.allclose(r.points[r.waypoint >= 0], p.waypoints)
        assert np.all(r.hold_s[r.waypoint >= 0] == 3.0) and np.all(r.hold_s[r.waypoint < 0] == 0)
        # every polyline vertex is on the route
        for q in p.polyline:
            assert np.min(np.hypot(*(r.points - q).T)) < 1e-9


def test_route_refuses_waypoints_off_the_path(plans):
    p = plans["dir"]
    bad = dataclasses.replace(p, waypoints=p.waypoints + [0.0, 0.5])
    with pytest.raises(InputFileError, match="does not lie on the plan's path"):
        build_route(bad, 3.0)
    rev = dataclasses.replace(p, waypoints=p.waypoints[::-1].copy())  # not in flight order
    with pytest.raises(InputFileError, match="flight order"):
        build_route(rev, 3.0)
    with pytest.raises(ParameterError):
        build_route(p, -1.0)


def test_hover_rules():
    d = Drone()
    assert default_hover_s("dir", d) == N_ORIENTATIONS * d.antenna_switch_s == 0.0  # an antenna array
    rotating = dataclasses.replace(d, antenna_switch_s=0.5)  # one rotating antenna: hover per orientation
    assert default_hover_s("dir", rotating) == 3.0
    assert default_hover_s("omni", d) == 0.0
    assert (
        default_hover_s("localizer-bee", d)
        == default_hover_s("precise-verifier-bee", d)
        == d.ranging_hover_s
    )
    assert default_hover_s("something-else", d) == 0.0


def test_plans_carry_their_hover_rule_and_old_files_fall_back_by_name(plans):
    """The planners write the hover rule into ``params``; a plan without it gets the rule by name."""
    rotating = Drone(antenna_switch_s=0.5, ranging_hover_s=1.5)
    assert {k: plans["dir"].params[k] for k in HOVER_KEYS} == {"antenna_switches": N_ORIENTATIONS,
                                                                 "ranging_hovers": 0}
    assert {k: plans["omni"].params[k] for k in HOVER_KEYS} == {"antenna_switches": 0, "ranging_hovers": 0}
    for name, plan in plans.items():
        old = dataclasses.replace(plan, params={k: v for k, v in plan.params.items() if k not in HOVER_KEYS})
        assert plan_hover_s(plan, rotating) == plan_hover_s(old, rotating) == default_hover_s(name, rotating)
    # the plan's rule, not its name, decides: a renamed DIR plan still hovers its six switches
    renamed = dataclasses.replace(plans["dir"], algorithm="my-dir")
    assert plan_hover_s(renamed, rotating) == 3.0 and default_hover_s("my-dir", rotating) == 0.0
    bee = dataclasses.replace(plans["omni"], params={"ranging_hovers": 1})
    assert plan_hover_s(bee, rotating) == 1.5


def test_estimate_breakdown_and_verdict(plans):
    for algo, p in plans.items():
        e = flight_estimate(p)
        assert e.flight_time_s == pytest.approx(sum(e.breakdown.values()))
        b = e.breakdown
        assert b["climb_s"] == pytest.approx(15 / 5.0) and b["descent_s"] == pytest.approx(15 / 3.0)
        assert b["cruise_s"] == pytest.approx(p.length / 7.0)
        hover = default_hover_s(algo, Drone())
        assert e.hover_per_waypoint_s == hover and b["hover_s"] == pytest.approx(
            hover * p.n_waypoints
        )
        assert e.n_hover == (p.n_waypoints if hover else 0)
        assert e.margin_s == pytest.approx(e.usable_endurance_s - e.flight_time_s)
        assert e.usable_endurance_s == pytest.approx(1800 * 0.8)
        assert e.margin_fraction == pytest.approx(e.margin_s / e.usable_endurance_s)
        assert e.battery_ok == (e.margin_s >= 0 and e.range_margin_m >= 0)
        # the verdict flips exactly at the flight time
        need = e.flight_time_s / 0.8
        assert flight_estimate(
            p, dataclasses.replace(Drone(), endurance_s=need * 1.001, range_m=None)
        ).battery_ok
        assert not flight_estimate(
            p, dataclasses.replace(Drone(), endurance_s=need * 0.999)
        ).battery_ok
    # the range check alone
    short = dataclasses.replace(Drone(), endurance_s=1e6, range_m=plans["omni"].length * 0.99)
    e = flight_estimate(plans["omni"], short)
    assert not e.battery_ok and e.limiting == "range" and e.range_margin_m < 0
    # hovering costs hover plus the stops it adds
    e0 = flight_estimate(plans["dir"], hover_per_waypoint=0.0)
    e3 = flight_estimate(plans["dir"], dataclasses.replace(Drone(), antenna_switch_s=0.5))
    assert e3.flight_time_s - e0.flight_time_s > e3.breakdown["hover_s"]


def test_estimate_against_reference_on_a_small_dir_plan():
    p = plan_dir(Scenario(Area(60, 200), Radio(r=150), Drone(h=15)), 0.3, 10.0)
    d = Drone()
    e = flight_estimate(p, d)
    r = build_route(p, default_hover_s("dir", d))
    slow = path_time_reference(r.points, r.hold_s, d.cruise_speed, d.accel, dt=2e-4)
    assert e.breakdown["cruise_s"] + e.breakdown["stops_s"] == pytest.approx(slow, rel=2e-3)


def test_bee_plans_hover_at_their_waypoints():
    wps = np.array([[10.0, 0], [10, 10], [0, 10]])
    p = Plan(
        "verifier-bee", wps, np.full(3, -1), np.full(3, -1), np.vstack([[0, 0], wps, [0, 0]]), 15.0
    )
    e = flight_estimate(p)
    assert e.n_hover == 3 and e.breakdown["hover_s"] == 3 * Drone().ranging_hover_s


@pytest.mark.parametrize(
    "field,value",
    [
        ("cruise_speed", 0.0),
        ("climb_rate", -1.0),
        ("descent_rate", float("nan")),
        ("accel", 0.0),
        ("endurance_s", 0.0),
        ("takeoff_s", -1.0),
        ("antenna_switch_s", -0.1),
        ("range_m", 0.0),
        ("battery_reserve", 1.0),
        ("battery_reserve", -0.1),
    ],
)
def test_drone_flight_model_validation(field, value):
    with pytest.raises(ParameterError, match=field):
        Drone(**{field: value})


def test_drone_positional_fields_unchanged():
    d = Drone(15, 0.3, 0.2)
    assert (d.h, d.gamma_d, d.gamma_h) == (15, 0.3, 0.2)
    assert Drone(range_m=None).range_m is None
