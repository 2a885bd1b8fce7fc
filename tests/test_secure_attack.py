"""The security property: no attack gets a position accepted more than the error bound away, in a
world obeying the threat model, against the strongest (optimizing) adversary; honest acceptance
beside it."""

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
from skyloc.scenario import Area, deploy_uniform
from skyloc.secure import attack as A
from skyloc.secure.adversaries import STRATEGIES
from skyloc.secure.attack import honest_acceptance, simulate_attacks
from skyloc.secure.optimizer import optimize_attacks, optimize_one_reference
from skyloc.secure.threat import FIELD, THESIS, threat_model
from skyloc.secure.verification import verify_priors

NAMES = ["localizer-bee", "verifier-bee", "precise-verifier-bee"]


@pytest.fixture(scope="module")
def plans():
    pri = deploy_uniform(Area(500, 500), 20, 4)
    return {
        "localizer-bee": plan_localizer_bee(Area(500, 500), 100, 30),
        "verifier-bee": plan_verifier_bee(pri, 150, 30, 1.0),
        "precise-verifier-bee": plan_precise_verifier_bee(pri, 150, 30, 1.0),
    }


@pytest.mark.parametrize("model", [FIELD, THESIS], ids=["field", "thesis"])
@pytest.mark.parametrize("name", NAMES)
def test_no_displaced_position_is_accepted(plans, name, model):
    res = simulate_attacks(plans[name], attacks=1400, seed=1, honest=500, model=model)
    assert res["attacks"] == 1400
    assert res["rejected"] + res["accepted_displaced"] + res["accepted_honest"] == 1400
    assert res["accepted_displaced"] == 0
    assert res["max_accepted_displacement_m"] <= res["error_bound_m"]
    for s, v in res["by_strategy"].items():
        assert v["accepted_displaced"] == 0, s
    assert res["honest"]["accepted_displaced"] == 0
    assert res["assumptions"]["threat_model"] == model.name
    assert res["error_bound_m"] == (1.0 if model is THESIS else 5.0)


def test_optimizer_is_strong_against_the_thesis_rule(plans):
    """Against the thesis's rule (thesis world) the optimizing adversary gets nearly every attack
    accepted displaced, far more than the old strongest strategy; against the certified rule, none."""
    pl = plans["localizer-bee"]
    res = simulate_attacks(pl, attacks=400, seed=2, strategies=("optimizing", "best-response"), honest=10,
                           certify=False, model=THESIS)
    opt, br = res["by_strategy"]["optimizing"], res["by_strategy"]["best-response"]
    assert opt["accepted_displaced"] >= 0.75 * opt["attacks"]
    assert opt["accepted_displaced"] > 3 * br["accepted_displaced"]
    cert = simulate_attacks(pl, attacks=200, seed=2, strategies=("optimizing",), honest=10, model=THESIS)
    assert cert["accepted_displaced"] == 0 and cert["thesis_rule_accepted_displaced"] > 0


def test_optimizer_displaces_verifications_against_the_thesis_rule(plans):
    """Verification plans: every displacement attack (node near its prior) succeeds against the
    thesis rule; liars far from their prior cannot (distance bounding)."""
    c = A._campaign(plans["precise-verifier-bee"], None, 1.0, None, False, THESIS, None)
    rng = np.random.default_rng(0)
    p, claim, fake = A.draw_victims(c, "optimizing", 200, rng)
    b = A.observe(c, p, rng, z=np.zeros(len(p)))
    rep, drop = A.strategy_replies(c, "optimizing", b, claim, fake, rng)
    res, acc = A.verify(c, b.w, rep, b.mask & ~drop, claim)
    near = np.hypot(*(p - claim).T) <= c.eps_p + 1e-9
    displaced = np.hypot(*(res.position - p).T) > 1.0
    assert near.sum() > 50 and (acc & displaced)[near].mean() >= 0.75


def test_the_model_matters_elevated_nodes_break_a_ground_verifier(plans):
    """Nodes up to 2 m high and 1 m drone errors (field world) against a verifier assuming the thesis's
    setting: the optimizer gets displaced positions certified. With the field model: none."""
    pl = plans["precise-verifier-bee"]
    bad = simulate_attacks(pl, attacks=200, seed=3, strategies=("optimizing",), honest=10, model=FIELD,
                           verifier_model=THESIS, error_bound=1.0)
    assert bad["accepted_displaced"] > 0.2 * 200
    good = simulate_attacks(pl, attacks=200, seed=3, strategies=("optimizing",), honest=10, model=FIELD,
                            error_bound=1.0)
    assert good["accepted_displaced"] == 0


def test_batched_optimizer_at_least_as_strong_as_scipy(plans):
    """On single attacks against the thesis rule, the batched search finds at least the excess
    displacement COBYLA (multi-start, scipy) finds."""
    c = A._campaign(plans["localizer-bee"], None, 1.0, None, False, THESIS, None)
    rng = np.random.default_rng(5)
    p, _, _ = A.draw_victims(c, "optimizing", 2, rng)
    b = A.observe(c, p, rng, z=np.zeros(2))
    excess = A._excess(c, b.p, None)

    def verifier(rows, w, replies, use):
        res, acc = A.verify(c, w, replies, use, None)
        return res.position, acc, res.bound

    ours = optimize_attacks(b, verifier, excess, np.random.default_rng(0), 1.0)
    for i in range(2):
        bi = b.take([i])
        ref = optimize_one_reference(bi, verifier, A._excess(c, bi.p, None), 1.0, starts=3, seed=i)
        assert ours.excess[i] >= ref - 0.05, (i, ours.excess[i], ref)
        assert ours.accepted[i]


def test_honest_acceptance_beside_security(plans):
    """The certified rule keeps honest nodes: thesis setting (centre of the feasible region instead of
    the least-squares point, readings below h kept) and field setting at its default bound."""
    th = {n: honest_acceptance(plans[n], 2000, seed=2, model=THESIS)["accepted_rate"] for n in NAMES}
    assert th["localizer-bee"] > 0.95 and th["precise-verifier-bee"] > 0.97
    assert th["verifier-bee"] > 0.45          # least-squares point and thesis rule: about 0.23 (issue 10)
    fi = {n: honest_acceptance(plans[n], 2000, seed=2, model=FIELD) for n in NAMES}
    assert fi["localizer-bee"]["accepted_rate"] > 0.6 and fi["precise-verifier-bee"]["accepted_rate"] > 0.6
    q = fi["precise-verifier-bee"]["certified_bound_quantiles_m"]
    assert q["q10"] <= q["q50"] <= q["q90"] and fi["precise-verifier-bee"]["error_bound_m"] == 5.0


def test_thesis_rule_alone_is_not_enough_with_noise(plans):
    """Without the certified bound, tolerance-exploiting attacks get displaced positions accepted; the
    thesis_rule_accepted_displaced count of a certified campaign is what the thesis rule does."""
    kw = {"attacks": 1500, "seed": 3, "strategies": ("best-response", "boundary"), "honest": 10, "model": THESIS}
    res = simulate_attacks(plans["localizer-bee"], **kw)
    assert res["thesis_rule_accepted_displaced"] > 0
    assert res["accepted_displaced"] == 0
    thesis = simulate_attacks(plans["localizer-bee"], certify=False, **kw)
    assert thesis["accepted_displaced"] == res["thesis_rule_accepted_displaced"]


def test_reproducible_and_strategy_checks(plans):
    a = simulate_attacks(plans["verifier-bee"], attacks=350, seed=9, honest=50)
    b = simulate_attacks(plans["verifier-bee"], attacks=350, seed=9, honest=50)
    assert a == b
    assert set(a["by_strategy"]) == set(STRATEGIES)
    with pytest.raises(ParameterError, match="does not apply"):
        simulate_attacks(plans["localizer-bee"], attacks=10, strategies=("liar",))
    with pytest.raises(ParameterError):
        simulate_attacks(plans["localizer-bee"], attacks=0)
    with pytest.raises(ParameterError, match="node height max"):
        simulate_attacks(plans["localizer-bee"], attacks=10, model=threat_model("field", node_height_max=40))


def test_verify_priors():
    est = np.array([[0.0, 0.0], [3.0, 0.0], [np.nan, np.nan]])
    pri = np.zeros((3, 2))
    assert verify_priors(est, [True, True, True], pri, 1.0, 1.0).tolist() == [True, False, False]
    assert verify_priors(est, [False, True, True], pri, 5.0).tolist() == [False, True, False]


def test_verified_within_is_reported_and_verification_displacements_counted(plans):
    """Issue 24, sec. 4: "verified" promises eps_P + slack + error_bound (``verified_within_m``); the campaign
    counts verified nodes farther than eps_P from their prior, and none beyond the promise."""
    res = simulate_attacks(plans["precise-verifier-bee"], attacks=300, seed=2, honest=100, strategies=("liar",))
    assert res["verified_within_m"] == res["eps_p"] + res["slack_m"] + res["error_bound_m"] == 11.0
    assert res["honest"]["verified_within_m"] == 11.0
    liar = res["by_strategy"]["liar"]
    # half of the liars stand between eps_P and the promise: verified ones are verification displacements
    assert liar["verified_beyond_eps_p"] > 0
    assert liar["verified_beyond_eps_p"] == liar["accepted_honest"] + liar["accepted_displaced"]
    assert res["accepted_displaced"] == 0 and res["max_verified_distance_from_prior_m"] <= res["verified_within_m"]
    loc = simulate_attacks(plans["localizer-bee"], attacks=20, seed=2, honest=10, strategies=("random",))
    assert "verified_within_m" not in loc and "verified_within_m" not in loc["honest"]


def test_attack_settings_and_the_earlier_keywords_give_the_same_campaign():
    plan = plan_localizer_bee(Area(200, 200), r=100, h=30)
    a = simulate_attacks(plan, A.AttackSettings(attacks=60, seed=4, honest=20))
    b = simulate_attacks(plan, attacks=60, seed=4, honest=20)
    c = simulate_attacks(plan, 60, seed=4, honest=20)  # the earlier positional ``attacks``
    assert a == b == c
    with pytest.raises(TypeError, match="unexpected keyword argument 'atacks'"):
        simulate_attacks(plan, atacks=60)
