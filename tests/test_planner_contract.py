"""The planner contract: every registered planner passes :func:`skyloc.testing.check_planner`.

The checks themselves ship in the package (skyloc/testing.py) so that a planner registered by
another package can run them; here they run on every registered planner, and on a planner
registered from a separate package through the ``skyloc.planners`` entry point group.
"""

import subprocess
import sys
import textwrap

import pytest

from skyloc.exceptions import ParameterError
from skyloc.planning.registry import get_planner, planner_names
from skyloc.testing import CHECKS, check_planner

NAMES = planner_names()


def test_registry_lists_the_thesis_planners():
    assert {"omni", "dir", "localizer-bee", "verifier-bee", "precise-verifier-bee"} <= set(NAMES)
    with pytest.raises(ParameterError, match="Unknown planner 'nope'; choose from"):
        get_planner("nope")


@pytest.mark.parametrize("check", list(CHECKS))
@pytest.mark.parametrize("name", NAMES)
def test_contract(name, check):
    """skyloc.testing.check_planner, one check at a time so that a failure names both."""
    assert check_planner(name, [check]) == [check]


def test_check_planner_reports_a_broken_planner():
    from dataclasses import replace

    from skyloc.planning.registry import CheckResult
    from skyloc.testing import check_guarantee_verified_by_independent_checker

    broken = replace(get_planner("omni"), check=lambda plan, **_: CheckResult(False, 1, ((0.0, 0.0),)))
    with pytest.raises(AssertionError, match="'ok': False"):
        check_guarantee_verified_by_independent_checker(broken)


#: A planner package of its own: registered through the ``skyloc.planners`` entry point group,
#: with the five lines of docs/architecture.md (no title, no section, no summary).
_PLUGIN = """
from skyloc.planning.plan import Plan
from skyloc.planning.registry import Param, PlannerEntry, register_planner

def plan_square(scenario, margin=10.0):
    qx, qy = scenario.area.qx, scenario.area.qy
    w = [[margin, margin], [qx - margin, margin], [qx - margin, qy - margin], [margin, qy - margin]]
    return Plan("square", w, [-1] * 4, [-1] * 4, w + [w[0]], scenario.drone.h)

register_planner(PlannerEntry(name="square", plan=plan_square,
                              params=(Param("margin", "--margin", float, 10.0, "Margin (m).", "m", ge=0),),
                              example=lambda: (dict(area=(100.0, 80.0)), {})))
"""


def test_a_separate_package_registers_a_planner_through_the_entry_point(tmp_path):
    (tmp_path / "skyloc_square.py").write_text(_PLUGIN)
    info = tmp_path / "skyloc_square-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: skyloc-square\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[skyloc.planners]\nsquare = skyloc_square\n")
    code = textwrap.dedent("""
        import sys
        sys.path.insert(0, sys.argv[1])
        from skyloc.planning.registry import get_planner, planner_names
        from skyloc.testing import check_planner, example_scenario
        names = planner_names()
        assert names[:2] == ["omni", "dir"] and names[-1] == "square", names
        print(",".join(check_planner("square")))
        entry = get_planner("square")
        sc, params = example_scenario(entry)
        print(entry.title, entry.plan_rows(entry.plan_summary(entry.make_plan(sc, **params))))
    """)
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == ",".join(CHECKS)
    assert lines[1].startswith("square [('algorithm', 'square'), ('path length', '0.28 km'), ('waypoints', '4')")


def test_registry_order_does_not_depend_on_what_was_imported_first():
    """``planner_names()`` follows ENTRY_MODULES even when a baseline module is imported first."""
    code = ("import skyloc.workflows.baselines\n"
            "from skyloc.planning.registry import planner_names\n"
            "print(','.join(planner_names()))")
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    from skyloc.planning.registry import planner_names

    assert first.stdout.strip() == ",".join(planner_names())
    assert planner_names()[:2] == ["omni", "dir"]
