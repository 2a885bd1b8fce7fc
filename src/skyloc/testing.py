"""Contract checks a planner author runs on a registered planner (like scikit-learn's estimator checks).

:func:`check_planner` runs every check of :data:`CHECKS` on one registered planner, on the small
scenario of its entry's ``example``: a valid, read-only :class:`~skyloc.planning.plan.Plan` that
returns to its start and round-trips through JSON; a summary that is JSON and agrees with the plan;
a design that predicts the plan; the guarantee verified by the planner's independent checker; one
simulated mission within the promise; bad parameters refused with a :class:`ParameterError` naming
the CLI option. skyloc's own test suite calls it for every registered planner.

Someone adding a planner in their own package registers it (entry point group ``skyloc.planners``,
see :mod:`skyloc.workflows.registry`) and runs, in their tests::

    from skyloc.testing import check_planner
    check_planner("my-planner")
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .scenario import Scenario
    from .workflows.registry import PlannerEntry

__all__ = ["CHECKS", "check_planner", "example_scenario"]


def example_scenario(entry: PlannerEntry) -> tuple[Scenario, dict[str, Any]]:
    """The scenario and planner parameters of ``entry.example()`` (area, h, r, eps_s keys).

    Parameters
    ----------
    entry : PlannerEntry
        A registered planner with an ``example``.

    Returns
    -------
    (Scenario, dict)
        The scenario and the planner's keyword parameters.
    """
    from .scenario import Area, Drone, Radio, Scenario

    if entry.example is None:
        raise AssertionError(f"planner {entry.name!r} has no example=(scenario kwargs, planner kwargs) to check")
    sc_kw, params = entry.example()
    sc = Scenario(Area(*sc_kw["area"]), Radio(r=sc_kw.get("r", 150.0), eps_s=sc_kw.get("eps_s", 0.1)),
                  Drone(h=sc_kw.get("h", 15.0)))
    return sc, dict(params)


def _raises(exc_type, match: str, fn: Callable, *args, **kwargs) -> None:
    """``fn(*args, **kwargs)`` must raise ``exc_type`` whose message contains ``match``."""
    try:
        fn(*args, **kwargs)
    except exc_type as exc:
        assert match in str(exc), f"{exc_type.__name__} message {str(exc)!r} does not name {match!r}"
        return
    raise AssertionError(f"{getattr(fn, '__name__', fn)} did not raise {exc_type.__name__} ({match!r})")


def check_plan_is_valid_and_round_trips(entry) -> None:
    """A valid Plan: (n, 2) finite waypoints, closed polyline of the stated length, read-only, JSON round trip."""
    from ._json import to_jsonable
    from .planning.plan import Plan, polyline_length

    sc, params = example_scenario(entry)
    plan = entry.make_plan(sc, **params)
    assert isinstance(plan, Plan) and plan.algorithm == entry.name, "plan.algorithm must be the entry's name"
    w = plan.waypoints
    assert w.ndim == 2 and w.shape[1] == 2 and len(w) >= 3 and np.isfinite(w).all(), "waypoints: finite (n, 2)"
    assert plan.scan.shape == plan.number.shape == (len(w),), "scan and number: one per waypoint"
    assert np.allclose(plan.polyline[0], plan.polyline[-1]), "the path returns to its start"
    assert math.isclose(plan.length, polyline_length(plan.polyline)), "length is the polyline's"
    assert not plan.waypoints.flags.writeable and not plan.polyline.flags.writeable, "the plan is read-only"
    frozen: Any = plan.params   # typed as a read-only Mapping; checked read-only at run time here
    try:
        frozen["x"] = 1
    except TypeError:
        pass
    else:
        raise AssertionError("plan.params must be read-only")
    back = Plan.from_dict(json.loads(json.dumps(to_jsonable(plan.to_dict()))))
    assert back == plan, "the plan round-trips through JSON"
    summary = entry.plan_summary(plan)
    assert math.isclose(summary["path_length_m"], plan.length), "summary path_length_m is the plan's"
    assert summary["n_waypoints"] == plan.n_waypoints, "summary n_waypoints is the plan's"
    json.dumps(to_jsonable(summary))  # the summary is JSON-able
    for label, text in entry.plan_rows(summary):
        assert isinstance(label, str) and isinstance(text, str) and "None" not in text, (label, text)


def check_design_predicts_the_plan(entry) -> None:
    """The cheap design is feasible, promises the plan's guarantee and predicts its length."""
    sc, params = example_scenario(entry)
    design = entry.make_design(sc, **params)
    plan = entry.make_plan(sc, **params)
    assert design.feasible, design.reason
    assert design.guarantee == plan.guarantee, "design and plan promise the same"
    if design.path_length_m is not None:
        assert math.isclose(design.path_length_m, plan.length, rel_tol=1e-9), "design predicts the length"


def check_guarantee_verified_by_independent_checker(entry) -> None:
    """The planner's independent checker passes on its own plan (and samples something if there is a promise)."""
    sc, params = example_scenario(entry)
    plan = entry.make_plan(sc, **params)
    res = entry.check(plan)
    assert res.ok, res.to_dict()
    if plan.guarantee.promised or entry.has("secure"):
        assert res.samples > 0, "a promise is checked on at least one sample"


def check_one_mission_keeps_the_promise(entry) -> None:
    """One simulated mission (when the entry has a simulator) localizes every node within the promise."""
    if entry.simulate is None:
        return
    from .scenario import deploy_uniform

    sc, params = example_scenario(entry)
    plan = entry.make_plan(sc, **params)
    nodes = deploy_uniform(sc.area, 40, seed=3)
    res = entry.simulate(plan, nodes, sc, 11)
    assert res.localized.shape == (40,), "one verdict per node"
    if plan.guarantee.promised:
        assert res.localized.all(), "a promise localizes every node"
        assert res.worst_error <= plan.guarantee.precision, (res.worst_error, plan.guarantee.precision)


def check_bad_parameters_raise_parameter_error(entry) -> None:
    """An unknown keyword and every out-of-bound numeric value raise ParameterError naming the option."""
    from .exceptions import ParameterError

    sc, params = example_scenario(entry)
    _raises(ParameterError, "takes no parameter 'bogus'", entry.make_plan, sc, **params, bogus=1)
    for p in entry.params:
        if p.kind is not float or (p.gt is None and p.ge is None):
            continue
        bound = p.gt if p.gt is not None else p.ge
        for bad in (bound - 1.0, float("nan"), float("inf"), "abc"):
            _raises(ParameterError, p.option, entry.make_plan, sc, **{**params, p.name: bad})


#: The contract, by name: each takes a :class:`~skyloc.workflows.registry.PlannerEntry` and raises
#: AssertionError (or the planner's own error) when the planner breaks it.
CHECKS: dict[str, Callable] = {
    "plan_is_valid_and_round_trips": check_plan_is_valid_and_round_trips,
    "design_predicts_the_plan": check_design_predicts_the_plan,
    "guarantee_verified_by_independent_checker": check_guarantee_verified_by_independent_checker,
    "one_mission_keeps_the_promise": check_one_mission_keeps_the_promise,
    "bad_parameters_raise_parameter_error": check_bad_parameters_raise_parameter_error,
}


def check_planner(name: str, checks: Iterable[str] | None = None) -> list[str]:
    """Run the planner contract (:data:`CHECKS`) on the registered planner ``name``.

    Parameters
    ----------
    name : str
        A name of :func:`~skyloc.workflows.registry.planner_names` (built in, or registered by a
        package through the ``skyloc.planners`` entry point group).
    checks : iterable of str, optional
        Names of :data:`CHECKS` to run; all by default.

    Returns
    -------
    list of str
        The checks that ran (all passed).

    Raises
    ------
    AssertionError
        The first check the planner fails, with what failed.

    Examples
    --------
    >>> check_planner("omni", ["plan_is_valid_and_round_trips", "design_predicts_the_plan"])
    ['plan_is_valid_and_round_trips', 'design_predicts_the_plan']
    """
    from .workflows.registry import get_planner

    entry = get_planner(name)
    names = list(CHECKS) if checks is None else list(checks)
    for n in names:
        try:
            CHECKS[n](entry)
        except AssertionError as exc:
            raise AssertionError(f"planner {name!r} fails {n}: {exc}") from exc
    return names
