"""Issue 24, localize: the certified bound holds for raised antennas and real drones; --secure prints what it certified.

Reduced versions of ``benchmarks/bench_localize_field.py`` and a hypothesis property over antenna
heights and drone errors (every truth inside its bound), plus the exact annulus with the antenna term.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from skyloc.localize import LocalizeOptions, localize_log, localize_records, write_range_log
from skyloc.localize.certify import annulus_bounds, vertical_range
from skyloc.localize.fieldsim import (
    FieldWorld,
    bound_report,
    honest_arrays,
    lawnmower,
    liar_arrays,
    records,
    secure_report,
)

WAY = lawnmower(120.0, 120.0, 10.0, 10.0)


def _campaign(world, opts, nodes=30, seed=0, per_row=None, extreme=0.5):
    rng = np.random.default_rng(seed)
    arr = honest_arrays(WAY, rng.random((nodes, 2)) * 120.0, world, seed=seed + 100, per_row_gamma=per_row,
                        extreme=extreme)
    rec, names = records(arr)
    return bound_report(localize_records(rec, opts, names), arr["truth"]), arr


def test_annulus_with_the_antenna_height_is_attained_at_both_ends():
    """U and L are reached by admissible worlds (drone offset, vertical error, antenna height, noise): exact."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        z, gd, gh, a, eps = rng.uniform(0, 30), rng.uniform(0, 1.5), rng.uniform(0, 1.5), rng.uniform(0, 3), 0.1
        s = math.hypot(rng.uniform(5, 80), z)
        low, up = (float(v) for v in annulus_bounds(s, z, eps, gd, gh, a))
        v_lo, v_hi = (float(v) for v in vertical_range(z, gh, a))
        # the farthest node: drone gamma_d toward it, least vertical gap, noise -eps_s
        assert math.isclose(math.hypot(up - gd, v_lo) - eps, s, rel_tol=1e-9)
        if low > 0:  # the nearest node: drone gamma_d away from it, largest vertical gap, noise +eps_s
            assert math.isclose(math.hypot(low + gd, v_hi) + eps, s, rel_tol=1e-9)
        # both vertical extremes are vertical differences the model admits
        assert v_lo in (0.0, z - gh - a) or math.isclose(v_lo, z - gh - a)
        assert math.isclose(v_hi, max(z + gh, a + gh - z))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a_max=st.floats(0.0, 3.0), gd=st.floats(0.0, 1.5), gh=st.floats(0.0, 1.5), eps=st.floats(0.02, 0.3),
       h=st.floats(6.0, 30.0), extreme=st.floats(0.0, 1.0), seed=st.integers(0, 10_000), oriented=st.booleans())
def test_property_every_truth_within_its_bound(a_max, gd, gh, eps, h, extreme, seed, oriented):
    """Antennas anywhere in [0, a_max], the drone anywhere within gamma_d / gamma_h, noise within eps_s:
    every localized node's truth lies within its certified bound (issue 24, sec. 2)."""
    world = FieldWorld(eps_s=eps, gamma_d=gd, gamma_h=gh, node_height_max=a_max, h=h, r=50.0)
    opts = LocalizeOptions(eps_s=eps, gamma_d=gd, gamma_h=gh, node_height_max=a_max)
    rng = np.random.default_rng(seed)
    arr = honest_arrays(lawnmower(80.0, 80.0, 10.0, 10.0), rng.random((5, 2)) * 80.0, world, seed=seed,
                        extreme=extreme, orientation=oriented)  # oriented: a DIR log (wedges of Tab. 7.1)
    rec, names = records(arr)
    rep = bound_report(localize_records(rec, opts, names), arr["truth"])
    assert rep["outside_bound"] == 0, rep


def test_honest_campaign_field_defaults_localize_everyone_inside_the_bound():
    """Antennas 0-2 m, GPS errors up to the defaults: 0 outside, all localized; the former model localizes few."""
    after, arr = _campaign(FieldWorld(), LocalizeOptions())
    assert after["outside_bound"] == 0 and after["localized"] == after["nodes"] == 30
    assert arr["below_altitude"] > 0  # ranges below the altitude are in the log and used
    before, _ = _campaign(FieldWorld(), LocalizeOptions(gamma_d=0.0, gamma_h=0.0, node_height_max=0.0))
    assert before["localized"] + before["outside_bound"] < 30 or before["outside_bound"] > 0
    # an exact drone: the antenna term alone keeps every truth inside, and the bound is much smaller
    exact, _ = _campaign(FieldWorld(gamma_d=0.0, gamma_h=0.0), LocalizeOptions(gamma_d=0.0, gamma_h=0.0))
    assert exact["outside_bound"] == 0 and exact["localized"] == 30
    assert exact["median_bound_m"] < after["median_bound_m"]


def test_per_row_precision_columns_tighten_the_bound_and_keep_it():
    """A log carrying each row's gamma_d / gamma_h: used per row (0 outside), smaller bounds than the 1 m defaults."""
    rows, arr = _campaign(FieldWorld(), LocalizeOptions(), per_row=(0.05, 0.3))
    assert rows["outside_bound"] == 0 and rows["localized"] == 30
    rec, names = records({k: v for k, v in arr.items() if k not in ("gamma_d", "gamma_h")})
    ignored = bound_report(localize_records(rec, LocalizeOptions(), names), arr["truth"])
    assert ignored["outside_bound"] == 0 and rows["median_bound_m"] < 0.8 * ignored["median_bound_m"]


def test_a_node_right_below_the_drone_is_localized_from_the_file(tmp_path):
    """Ranges shorter than the logged altitude (antenna 2 m up, drone overhead) go through the reader."""
    world = FieldWorld(gamma_d=0.0, gamma_h=0.0)
    arr = honest_arrays(WAY, np.array([[60.0, 60.0], [30.0, 90.0]]), world, seed=5, heights=[2.0, 2.0])
    assert arr["below_altitude"] > 0
    p = tmp_path / "log.csv"
    write_range_log(p, arr["time"], arr["node"], arr["x"], arr["y"], arr["z"], arr["range_"])
    res = localize_log(p)
    assert res.n_bad == 0
    rep = bound_report(res.nodes, arr["truth"])
    assert rep["localized"] == 2 and rep["outside_bound"] == 0


def test_a_range_impossible_in_the_model_makes_the_node_inconsistent():
    """s' + eps_s below the least drone-antenna height difference: no world within the model explains it."""
    world = FieldWorld(gamma_d=0.0, gamma_h=0.0, node_height_max=0.0)
    arr = honest_arrays(WAY, np.array([[60.0, 60.0]]), world, seed=2)
    arr["range_"][3] = 5.0  # the drone logs 15 m above ground, the antenna is at most 2 m up
    rec, names = records(arr)
    d = localize_records(rec, LocalizeOptions(gamma_d=0.0, gamma_h=0.0), names)[0]
    assert d["reason"] == "inconsistent ranges" and "shorter than the least drone-antenna" in d["why"]


@pytest.mark.slow
def test_liar_campaign_no_accepted_node_printed_outside_its_secure_bound():
    """Optimizing liars against ``localize --secure`` (field threat model): accepted nodes are printed at the
    certified centre, never outside their secure bound (issue 24, sec. 3)."""
    from skyloc import Area, plan_localizer_bee

    plan = plan_localizer_bee(Area(200.0, 200.0), r=100.0, h=30.0)
    arr = liar_arrays(plan, liars=16, honest=8, seed=3)
    rec, names = records(arr)
    nodes = localize_records(rec, LocalizeOptions(secure=True), names)
    rep = secure_report(nodes, arr["truth"], arr["liar"])
    assert rep["accepted_liars"] > 0 and rep["printed_outside_secure_bound"] == 0, rep
    acc = [d for d in nodes if d["secure"]["accepted"]]
    assert all(d["position"] == "secure_centre" for d in acc)


def test_per_row_columns_equal_to_the_option_change_nothing():
    """Columns holding the option's value give the same results as no columns (DIR wedges included)."""
    world = FieldWorld(gamma_d=0.4, gamma_h=0.3)
    opts = LocalizeOptions(gamma_d=0.4, gamma_h=0.3)
    rng = np.random.default_rng(8)
    arr = honest_arrays(WAY, rng.random((12, 2)) * 120.0, world, seed=9, orientation=True)
    rec, names = records(arr)
    plain = localize_records(rec, opts, names)
    m = len(arr["range_"])
    rec2, _ = records({**arr, "gamma_d": np.full(m, 0.4), "gamma_h": np.full(m, 0.3)})
    assert localize_records(rec2, LocalizeOptions(gamma_d=1.0, gamma_h=1.0), names) == plain
    assert bound_report(plain, arr["truth"])["outside_bound"] == 0
