"""The security property: no attack gets a position accepted more than the error bound away."""

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.planning.bees import plan_localizer_bee, plan_precise_verifier_bee, plan_verifier_bee
from skyloc.scenario import Area, deploy_uniform
from skyloc.secure.adversaries import STRATEGIES
from skyloc.secure.attack import simulate_attacks
from skyloc.secure.verification import verify_priors


@pytest.fixture(scope="module")
def plans():
    pri = deploy_uniform(Area(500, 500), 20, 4)
    return {
        "localizer-bee": plan_localizer_bee(Area(500, 500), 100, 30),
        "verifier-bee": plan_verifier_bee(pri, 150, 30, 1.0),
        "precise-verifier-bee": plan_precise_verifier_bee(pri, 150, 30, 1.0),
    }


@pytest.mark.parametrize("name", ["localizer-bee", "verifier-bee", "precise-verifier-bee"])
def test_no_displaced_position_is_accepted(plans, name):
    res = simulate_attacks(plans[name], attacks=3000, seed=1, honest=1000)
    assert res["attacks"] == 3000
    assert res["rejected"] + res["accepted_displaced"] + res["accepted_honest"] == 3000
    assert res["accepted_displaced"] == 0
    assert res["max_accepted_displacement_m"] <= res["error_bound_m"]
    for s, v in res["by_strategy"].items():
        assert v["accepted_displaced"] == 0, s
    assert res["honest"]["accepted_displaced"] == 0


def test_honest_nodes_accepted(plans):
    lb = simulate_attacks(plans["localizer-bee"], attacks=10, seed=2, honest=2000)
    pv = simulate_attacks(plans["precise-verifier-bee"], attacks=10, seed=2, honest=2000)
    assert lb["honest"]["accepted_rate"] > 0.9
    assert pv["honest"]["accepted_rate"] > 0.97


def test_thesis_rule_alone_is_not_enough_with_noise(plans):
    """Without the certified bound, tolerance-exploiting attacks get displaced positions accepted."""
    res = simulate_attacks(plans["localizer-bee"], attacks=3000, seed=3, strategies=("best-response", "boundary"),
                           honest=10)
    assert res["thesis_rule_accepted_displaced"] > 0
    assert res["accepted_displaced"] == 0
    thesis = simulate_attacks(plans["localizer-bee"], attacks=3000, seed=3, strategies=("best-response", "boundary"),
                              honest=10, certify=False)
    assert thesis["accepted_displaced"] == res["thesis_rule_accepted_displaced"]


def test_reproducible_and_strategy_checks(plans):
    a = simulate_attacks(plans["verifier-bee"], attacks=600, seed=9, honest=50)
    b = simulate_attacks(plans["verifier-bee"], attacks=600, seed=9, honest=50)
    assert a == b
    assert set(a["by_strategy"]) == set(STRATEGIES)
    with pytest.raises(ParameterError, match="does not apply"):
        simulate_attacks(plans["localizer-bee"], attacks=10, strategies=("liar",))
    with pytest.raises(ParameterError):
        simulate_attacks(plans["localizer-bee"], attacks=0)


def test_verify_priors():
    est = np.array([[0.0, 0.0], [3.0, 0.0], [np.nan, np.nan]])
    pri = np.zeros((3, 2))
    assert verify_priors(est, [True, True, True], pri, 1.0, 1.0).tolist() == [True, False, False]
    assert verify_priors(est, [False, True, True], pri, 5.0).tolist() == [False, True, False]
