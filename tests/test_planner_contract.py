"""The planner contract: every registered planner passes the same checks (scikit-learn style).

A valid Plan; its length is its polyline's and the design's prediction; JSON round trip; the
guarantee verified by the planner's independent checker on a small scenario; one simulated
mission within the promise; bad parameters raise ParameterError naming the CLI option.
"""

import json
import math

import numpy as np
import pytest

from skyloc._json import to_jsonable
from skyloc.exceptions import ParameterError
from skyloc.planning.plan import Plan, polyline_length
from skyloc.planning.registry import get_planner, planner_names
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform

NAMES = planner_names()


def _setup(name):
    entry = get_planner(name)
    sc_kw, params = entry.example()
    sc = Scenario(Area(*sc_kw["area"]), Radio(r=sc_kw.get("r", 150.0), eps_s=sc_kw.get("eps_s", 0.1)),
                  Drone(h=sc_kw.get("h", 15.0)))
    return entry, sc, params


def test_registry_lists_the_thesis_planners():
    assert {"omni", "dir", "localizer-bee", "verifier-bee", "precise-verifier-bee"} <= set(NAMES)
    with pytest.raises(ParameterError, match="Unknown planner 'nope'; choose from"):
        get_planner("nope")


@pytest.mark.parametrize("name", NAMES)
def test_plan_is_valid_and_round_trips(name):
    entry, sc, params = _setup(name)
    plan = entry.make_plan(sc, **params)
    assert isinstance(plan, Plan) and plan.algorithm == name
    w = plan.waypoints
    assert w.ndim == 2 and w.shape[1] == 2 and len(w) >= 3 and np.isfinite(w).all()
    assert plan.scan.shape == plan.number.shape == (len(w),)
    assert np.allclose(plan.polyline[0], plan.polyline[-1]), "the path returns to its start"
    assert math.isclose(plan.length, polyline_length(plan.polyline))
    assert not plan.waypoints.flags.writeable and not plan.polyline.flags.writeable
    with pytest.raises(TypeError):
        plan.params["x"] = 1  # read-only
    back = Plan.from_dict(json.loads(json.dumps(to_jsonable(plan.to_dict()))))
    assert back == plan
    summary = entry.plan_summary(plan)
    assert math.isclose(summary["path_length_m"], plan.length)
    assert summary["n_waypoints"] == plan.n_waypoints
    json.dumps(to_jsonable(summary))  # the summary is JSON-able


@pytest.mark.parametrize("name", NAMES)
def test_design_predicts_the_plan(name):
    entry, sc, params = _setup(name)
    design = entry.make_design(sc, **params)
    plan = entry.make_plan(sc, **params)
    assert design.feasible
    assert design.guarantee == plan.guarantee
    if design.path_length_m is not None:
        assert math.isclose(design.path_length_m, plan.length, rel_tol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_guarantee_verified_by_independent_checker(name):
    entry, sc, params = _setup(name)
    plan = entry.make_plan(sc, **params)
    res = entry.check(plan)
    assert res.ok, res.to_dict()
    if plan.guarantee.promised or entry.has("secure"):
        assert res.samples > 0


@pytest.mark.parametrize("name", [n for n in NAMES if get_planner(n).simulate is not None])
def test_one_mission_keeps_the_promise(name):
    entry, sc, params = _setup(name)
    plan = entry.make_plan(sc, **params)
    nodes = deploy_uniform(sc.area, 40, seed=3)
    res = entry.simulate(plan, nodes, sc, 11)
    assert res.localized.shape == (40,)
    if plan.guarantee.promised:
        assert res.localized.all()
        assert res.worst_error <= plan.guarantee.precision


@pytest.mark.parametrize("name", NAMES)
def test_bad_parameters_raise_parameter_error(name):
    entry, sc, params = _setup(name)
    with pytest.raises(ParameterError, match="takes no parameter 'bogus'"):
        entry.make_plan(sc, **params, bogus=1)
    for p in entry.params:
        if p.kind is not float or (p.gt is None and p.ge is None):
            continue
        bound = p.gt if p.gt is not None else p.ge
        for bad in (bound - 1.0, float("nan"), float("inf"), "abc"):
            with pytest.raises(ParameterError, match=p.option):
                entry.make_plan(sc, **{**params, p.name: bad})


def test_registry_order_does_not_depend_on_what_was_imported_first():
    """``planner_names()`` follows ENTRY_MODULES even when a baseline module is imported first."""
    import subprocess
    import sys

    code = ("import skyloc.planning.baselines\n"
            "from skyloc.planning.registry import planner_names\n"
            "print(','.join(planner_names()))")
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    from skyloc.planning.registry import planner_names

    assert first.stdout.strip() == ",".join(planner_names())
    assert planner_names()[:2] == ["omni", "dir"]
