"""OMNI mission simulator (Sec. 4.3.3): fast == reference, noise-free exactness, the guarantee."""

import numpy as np
import pytest

from skyloc.mission.campaign import run_campaign
from skyloc.mission.metrics import summarize_missions
from skyloc.mission.omni import (
    REASON_LOCALIZED,
    REASON_NOT_FLOWN,
    REASON_OUT_OF_RANGE,
    simulate_omni,
    simulate_omni_reference,
)
from skyloc.planning.omni import design_from_plan, omni_ranging_waypoints, plan_omni, waypoint_index
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

CASES = [((200, 150), 15, 5, 0.6, 0.0), ((200, 150), 15, 2, 0.9, 0.5), ((250, 120), 30, 10, 0.3, 0.0),
         ((160, 160), 15, 5, 0.3, 2.0)]


@pytest.mark.parametrize("area,h,iw,prec,phe", CASES)
def test_fast_equals_reference(area, h, iw, prec, phe):
    sc = Scenario(Area(*area), Radio(150, 0.1), Drone(h))
    plan = plan_omni(sc, prec, iw)
    nodes = deploy_uniform(sc.area, 30, seed=5)
    a = simulate_omni(plan, nodes, sc, seed=99, p_hat_err=phe, chunk_pairs=97)
    b = simulate_omni_reference(plan, nodes, sc, seed=99, p_hat_err=phe)
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_array_equal(a.localized, b.localized)
    np.testing.assert_array_equal(a.waypoints_used, b.waypoints_used)
    np.testing.assert_array_equal(a.extra["rough_waypoints"], b.extra["rough_waypoints"])
    np.testing.assert_array_equal(a.extra["case"], b.extra["case"])
    np.testing.assert_array_equal(a.trilaterations, b.trilaterations)
    assert a.measurements == b.measurements
    np.testing.assert_allclose(a.extra["p_hat"], b.extra["p_hat"], atol=1e-6)
    np.testing.assert_allclose(a.estimates, b.estimates, atol=1e-6)
    # chunking does not matter
    c = simulate_omni(plan, nodes, sc, seed=99, p_hat_err=phe, chunk_pairs=10**8)
    np.testing.assert_array_equal(a.estimates, c.estimates)
    assert a.measurements == c.measurements


def test_noise_free_recovers_positions_exactly():
    sc = Scenario(Area(300, 200), Radio(150, 0.0), Drone(15))
    plan = plan_omni(Scenario(Area(300, 200), Radio(150, 0.1), Drone(15)), 0.6, 5)
    nodes = deploy_uniform(sc.area, 200, seed=1)
    r = simulate_omni(plan, nodes, sc, seed=0)
    assert r.localized.all()
    np.testing.assert_allclose(r.estimates, nodes, atol=1e-6)
    assert r.extra["same_diamond"].all()
    # the final waypoints are exactly those of the node's own diamond (Theorem 3 applies)
    d = design_from_plan(plan)
    rw = omni_ranging_waypoints(nodes, d)
    np.testing.assert_array_equal(r.waypoints_used, waypoint_index(d, rw.scan, rw.number))
    assert (r.trilaterations == 2).all()


def test_guarantee_every_mission_within_precision():
    """Guarantee test (reduced Fig. 4.6): eps_L(M) <= eps_L in every mission, fixed seeds."""
    for h, iw, prec in [(15, 2, 0.3), (30, 10, 0.6), (15, 5, 0.6)]:
        sc = Scenario(Area(500, 500), Radio(150, 0.1), Drone(h))
        plan = plan_omni(sc, prec, iw)
        res = run_campaign(simulate_omni, plan, sc, 100, 5, seed=2024)
        s = summarize_missions(res, prec)
        assert s["all_within_precision"], s["mission_worst_errors"]
        assert max(s["mission_worst_errors"]) <= prec
        assert s["localized_fraction"] >= 0.99
        for r in res:  # each localized node is also within the Eq. (3.9) bound of its own geometry
            ok = r.localized
            assert (r.errors[ok] <= r.extra["bound"][ok] + 1e-12).all()
            assert (r.extra["beta_min"][ok & r.extra["same_diamond"]] >= plan.guarantee["beta_min"] - 1e-9).all()


def test_p_hat_err_is_uniform_box_and_keyed():
    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.6, 5)
    nodes = deploy_uniform(sc.area, 300, seed=2)
    a = simulate_omni(plan, nodes, sc, seed=4, recover=False)
    b = simulate_omni(plan, nodes, sc, seed=4, p_hat_err=3.0, recover=False)
    diff = b.extra["p_hat"] - a.extra["p_hat"]
    assert np.nanmax(np.abs(diff)) <= 3.0 and np.nanmax(np.abs(diff)) > 2.0
    assert (b.extra["same_diamond"].mean() < a.extra["same_diamond"].mean())
    b2 = simulate_omni(plan, nodes, sc, seed=4, p_hat_err=3.0, recover=False)
    np.testing.assert_array_equal(b.estimates, b2.estimates)


def test_unreachable_and_outside_nodes_have_reasons():
    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.6, 5)
    nodes = np.array([[150.0, 100.0], [5000.0, 5000.0]])
    r = simulate_omni(plan, nodes, sc, seed=0)
    assert r.reason[0] == REASON_LOCALIZED and r.reason[1] == REASON_OUT_OF_RANGE
    assert not r.localized[1] and np.isnan(r.estimates[1]).all()
    assert (r.waypoints_used[1] == -1).all()
    empty = simulate_omni(plan, np.zeros((0, 2)), sc, seed=0)
    assert empty.estimates.shape == (0, 2) and empty.measurements == 0


def test_measurements_stop_once_localized():
    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.6, 5)
    nodes = deploy_uniform(sc.area, 50, seed=3)
    r = simulate_omni(plan, nodes, sc, seed=1)
    # a node answers only until its last ranging waypoint: fewer exchanges than all pairs in range
    w = plan.waypoints
    in_range = np.hypot(w[:, None, 0] - nodes[None, :, 0], w[:, None, 1] - nodes[None, :, 1]) ** 2 + 15**2 <= 150**2
    assert 0 < r.measurements < in_range.sum()
    assert REASON_NOT_FLOWN not in set(r.reason)


def test_alias_retry_fast_equals_reference_and_recovers_nodes():
    """Narrow areas make the thesis's rough triple nearly collinear: P^ is sometimes P's mirror.

    With ``alias_retry`` the drone tries the mirror's ranging waypoints once (docs/decisions/ch4.md).
    """
    sc = Scenario(Area(20, 300), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.3, 2)
    nodes = deploy_uniform(sc.area, 80, seed=1)
    plain = simulate_omni(plan, nodes, sc, seed=5, recover=False)
    assert plain.localized_fraction < 1.0  # the failure mode exists ...
    a = simulate_omni(plan, nodes, sc, seed=5, alias_retry=True, recover=False)
    b = simulate_omni_reference(plan, nodes, sc, seed=5, alias_retry=True, recover=False)
    assert a.localized_fraction == 1.0  # ... and the retry recovers those nodes
    assert a.worst_error <= 0.3
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_array_equal(a.waypoints_used, b.waypoints_used)
    np.testing.assert_array_equal(a.extra["alias_retry"], b.extra["alias_retry"])
    np.testing.assert_array_equal(a.trilaterations, b.trilaterations)
    assert a.measurements == b.measurements > plain.measurements
    np.testing.assert_allclose(a.estimates, b.estimates, atol=1e-6)
    # nodes that did not need the retry are untouched
    same = ~a.extra["alias_retry"]
    np.testing.assert_array_equal(a.estimates[same], plain.estimates[same])


def test_final_below_d_min_fast_equals_reference_and_uses_more_nodes():
    # Fig. 7.14 setting: a perturbed P^ picks wrong diamonds; the drone trilaterates anyway.
    sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.6, 5)
    nodes = deploy_uniform(sc.area, 40, seed=8)
    a = simulate_omni(plan, nodes, sc, seed=3, p_hat_err=15.0, final_below_d_min=True, chunk_pairs=101, recover=False)
    b = simulate_omni_reference(plan, nodes, sc, seed=3, p_hat_err=15.0, final_below_d_min=True, recover=False)
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_allclose(a.estimates, b.estimates, atol=1e-6)
    strict = simulate_omni(plan, nodes, sc, seed=3, p_hat_err=15.0, recover=False)
    assert a.localized.sum() >= strict.localized.sum()
    # Where both localize, they used the same waypoints and measurements: same estimates.
    both = a.localized & strict.localized
    np.testing.assert_allclose(a.estimates[both], strict.estimates[both], atol=1e-9)


def test_stale_plan_file_is_refused():
    import dataclasses

    from skyloc.exceptions import InputFileError

    sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    plan = plan_omni(sc, 0.6, 5)
    moved = plan.waypoints.copy()
    moved[10] += 3.0
    with pytest.raises(InputFileError, match="do not match"):
        simulate_omni(dataclasses.replace(plan, waypoints=moved), deploy_uniform(sc.area, 5, seed=0), sc, seed=1)


RECOVERY_CASES = [  # (area, h, iw, precision, p_hat_err, gamma_d, gamma_h, alias_retry)
    ((20, 300), 15, 2, 0.3, 0.0, 0.0, 0.0, False),   # nearly collinear rough triples: mirrored P^
    ((200, 150), 15, 5, 0.6, 15.0, 0.0, 0.0, False),  # badly perturbed P^: wrong diamonds
    ((250, 200), 15, 5, 0.6, 0.0, 1.0, 1.0, False),   # GPS errors the plan was not designed for
    ((20, 300), 15, 2, 0.3, 0.0, 0.0, 0.0, True),    # alias retry first, then the recovery
]


@pytest.mark.parametrize("area,h,iw,prec,phe,gd,gh,alias", RECOVERY_CASES)
def test_recovery_fast_equals_reference_and_loses_no_node(area, h, iw, prec, phe, gd, gh, alias):
    """The default protocol re-localizes failed and wrong-diamond nodes from their stored
    distances (issue: OMNI loses nodes); the literal reference does the same, node by node."""
    plan = plan_omni(Scenario(Area(*area), Radio(150, 0.1), Drone(h)), prec, iw)
    sc = Scenario(Area(*area), Radio(150, 0.1), Drone(h, gd, gh))
    nodes = deploy_uniform(sc.area, 60, seed=11)
    thesis = simulate_omni(plan, nodes, sc, seed=7, p_hat_err=phe, alias_retry=alias, recover=False)
    a = simulate_omni(plan, nodes, sc, seed=7, p_hat_err=phe, alias_retry=alias, chunk_pairs=113)
    b = simulate_omni_reference(plan, nodes, sc, seed=7, p_hat_err=phe, alias_retry=alias)
    np.testing.assert_array_equal(a.reason, b.reason)
    np.testing.assert_array_equal(a.waypoints_used, b.waypoints_used)
    np.testing.assert_array_equal(a.trilaterations, b.trilaterations)
    np.testing.assert_array_equal(a.extra["recovered"], b.extra["recovered"])
    assert a.measurements == b.measurements
    np.testing.assert_allclose(a.estimates, b.estimates, atol=1e-6)
    assert a.localized.all(), a.reason
    assert a.localized.sum() >= thesis.localized.sum()
    assert a.extra["same_diamond"].mean() >= thesis.extra["same_diamond"].mean()
    if gd == gh == 0:  # within the guarantee the plan was designed for
        assert a.worst_error <= prec
    # nodes the thesis's protocol localized in their own diamond are untouched
    fine = thesis.localized & thesis.extra["same_diamond"] & (a.extra["recovered"] == 0)
    np.testing.assert_array_equal(a.estimates[fine], thesis.estimates[fine])


def test_recovery_waits_for_the_next_scan_when_the_rough_triple_is_mirrored():
    """Regression (issue 10, "lose no node"): on a plan designed for GPS errors, a node whose rough
    triple (one waypoint of a scan, two of the next) is nearly collinear gets a mirrored P^ ~265 m
    off; its diamond was flown long ago, so it fails at once, and the distances stored then are
    that triple only: an immediate re-estimate is P^ again and the node was lost. Re-estimated at
    the end of the next scan, it is localized within the plan's precision; fast == literal."""
    from skyloc.mission.campaign import campaign_deployment, campaign_noise_key
    from skyloc.mission.omni import localize_omni, localize_omni_reference
    from skyloc.mission.source import SimulatedSource

    world = Scenario(Area(500, 500), Radio(150, 0.1), Drone(15, 0.6, 0.1))
    plan = plan_omni(world, 2.0, 2)
    node = campaign_deployment(world, 500, 2026, 5)[[420]]   # bench_omni_recovery.py's mission 5

    def source():
        return SimulatedSource(plan, node, world, campaign_noise_key(2026, 5), node_keys=np.array([420]))

    thesis = localize_omni(plan, source(), recover=False)
    assert np.hypot(*(thesis.extra["p_hat"][0] - node[0])) > 100   # the mirrored rough estimate
    assert thesis.reason[0] == REASON_OUT_OF_RANGE
    a = localize_omni(plan, source())
    b = localize_omni_reference(plan, source())
    assert a.reason[0] == b.reason[0] == REASON_LOCALIZED
    assert np.hypot(*(a.estimates[0] - node[0])) <= 2.0
    np.testing.assert_allclose(a.estimates, b.estimates, atol=1e-6)
    np.testing.assert_array_equal(a.trilaterations, b.trilaterations)
    assert a.measurements == b.measurements > thesis.measurements


def test_next_scan_end_is_its_literal_statement():
    from skyloc.mission.omni import _Reference, next_scan_end

    rng = np.random.default_rng(3)
    for _ in range(50):
        scan = np.concatenate([np.full(rng.integers(1, 4), s) for s in rng.integers(0, 4, size=rng.integers(1, 7))])
        ref = _Reference.__new__(_Reference)
        ref.scan_of = [int(s) for s in scan]
        np.testing.assert_array_equal(next_scan_end(scan), [ref.next_end(j) for j in range(scan.size)])
