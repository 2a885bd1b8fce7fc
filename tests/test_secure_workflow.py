"""The secure-plan use case as a request and a report (issue 22): the CLI parses its generated options
(one declaration each, planning/params.py), calls ``secure_plan_run``, prints."""

import pytest
from typer.main import get_command

from skyloc.cli.main import app
from skyloc.planning.params import DISTANCE_REDUCTION, ERROR_BOUND, HONEST_NODES, NODE_HEIGHT_MAX
from skyloc.scenario import deploy_uniform
from skyloc.secure.threat import threat_model
from skyloc.workflows.secure import SecurePlanRequest, bee_scenario, secure_plan_run


def test_secure_plan_run_plans_checks_and_reports():
    sc = bee_scenario("300x300", 150.0, 30.0)
    req = SecurePlanRequest("verifier-bee", sc, {"priors": deploy_uniform(sc.area, 6, 0), "eps_p": 1.0,
                                                  "home": "0,0", "tsp": "two-opt", "seed": 0},
                            threat_model("thesis"), honest_nodes=20, battery_m=1000.0)
    rep = secure_plan_run(req)
    assert rep.check["ok"] and rep.payload["constraints_ok"]
    assert rep.payload["assumptions"] == threat_model("thesis").assumptions()
    assert rep.payload["honest"]["nodes"] == 20
    assert rep.sorties is not None and rep.payload["sorties"]["sorties"]


def _secure_commands():
    root = get_command(app)
    secure = root.get_command(None, "secure")
    plan = root.get_command(None, "plan")
    out = {("secure", name): secure.get_command(None, name) for name in ("attack", "check")}
    for bee in ("localizer-bee", "verifier-bee", "precise-verifier-bee"):
        out[("plan", bee)] = plan.get_command(None, bee)
    return out


@pytest.mark.parametrize("param", [NODE_HEIGHT_MAX, DISTANCE_REDUCTION, ERROR_BOUND, HONEST_NODES],
                         ids=lambda p: p.option)
def test_a_threat_option_means_one_thing_in_every_secure_command(param):
    seen = 0
    for path, cmd in _secure_commands().items():
        opts = [p for p in cmd.params if param.option in p.opts]
        if not opts:
            continue
        seen += 1
        assert opts[0].help.endswith(f"[{param.rule()}]"), (path, opts[0].help)
        assert opts[0].callback is not None   # checked against the declaration while parsing
    assert seen >= 3
