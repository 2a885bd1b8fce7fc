"""A planner of another package (entry point group ``skyloc.planners``) gets ``skyloc plan NAME``.

The lazy CLI lists its commands from a generated table; a plugin is in no table, so its command is
built at run time from its registry entry (skyloc/cli/lazy.py, ``_plugin_command``).
"""

import importlib
import json
import subprocess
import sys

import pytest
from cli_helpers import run_cli

#: The package of tests/test_planner_contract.py's plugin, named apart so the two never share a module.
_PLUGIN = """
from skyloc.planning.plan import Plan
from skyloc.workflows.registry import Param, PlannerEntry, register_planner

def plan_square(scenario, margin=10.0):
    qx, qy = scenario.area.qx, scenario.area.qy
    w = [[margin, margin], [qx - margin, margin], [qx - margin, qy - margin], [margin, qy - margin]]
    return Plan("cli-square", w, [-1] * 4, [-1] * 4, w + [w[0]], scenario.drone.h)

register_planner(PlannerEntry(name="cli-square", plan=plan_square,
                              params=(Param("margin", "--margin", float, 10.0, "Margin (m).", "m", ge=0),),
                              example=lambda: (dict(area=(100.0, 80.0)), {})))
"""


def _install(tmp_path):
    """The plugin as an installed distribution in ``tmp_path`` (its module and its entry point)."""
    (tmp_path / "skyloc_cli_square.py").write_text(_PLUGIN)
    info = tmp_path / "skyloc_cli_square-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: skyloc-cli-square\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[skyloc.planners]\ncli-square = skyloc_cli_square\n")


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The plugin installed for this test only: a fresh registry and a fresh lazy command cache."""
    import skyloc.cli.lazy as lazy
    import skyloc.workflows.registry as registry

    registry.planner_names()  # the built-in ones first, as a process that ran other commands has them
    _install(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_ORIGIN", dict(registry._ORIGIN))
    monkeypatch.setattr(registry, "_loaded", False)
    monkeypatch.setattr(lazy, "_BUILT", dict(lazy._BUILT))
    monkeypatch.setattr(lazy, "_REGISTERED", dict(lazy._REGISTERED))
    monkeypatch.delitem(sys.modules, "skyloc_cli_square", raising=False)
    yield
    sys.modules.pop("skyloc_cli_square", None)


def test_plan_plugin_json_through_the_cli(plugin, tmp_path):
    out = tmp_path / "square.json"
    code, stdout, stderr = run_cli(["plan", "cli-square", "--area", "120x90", "--margin", "5", "--json",
                                    "--out", str(out)])
    assert code == 0, stderr
    got = json.loads(stdout)
    assert got["algorithm"] == "cli-square" and got["n_waypoints"] == 4
    assert got["waypoints"] == [[5.0, 5.0], [115.0, 5.0], [115.0, 85.0], [5.0, 85.0]]
    assert got["coverage_ok"] is True  # the registered checker ran (a plan failing it is never printed)
    assert json.loads(out.read_text())["waypoints"] == got["waypoints"]


def test_a_plugin_option_keeps_its_declared_bound(plugin):
    code, stdout, stderr = run_cli(["plan", "cli-square", "--margin", "-1", "--json"])
    assert code == 2 and stdout == "" and len(stderr.strip().splitlines()) == 1 and "--margin" in stderr


def test_an_unknown_planner_is_still_one_line(plugin):
    code, _, stderr = run_cli(["plan", "no-such-planner"])
    assert code == 2 and "No such command" in stderr


def test_plugin_command_in_a_fresh_process(tmp_path):
    """The console script's path: a new process, nothing imported before ``main``."""
    _install(tmp_path)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from skyloc.cli.main import main; "
            "main(['plan', 'cli-square', '--json'])")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["algorithm"] == "cli-square"


def test_plan_help_lists_the_plugin_planner(plugin):
    code, stdout, _ = run_cli(["plan", "--help"])
    assert code == 0
    line = next(ln for ln in stdout.splitlines() if ln.strip().startswith("cli-square"))
    assert "from skyloc_cli_square" in line
    assert any(ln.strip().startswith("omni") for ln in stdout.splitlines())  # the table's commands too
    # no simulator registered: not offered under simulate
    code, stdout, _ = run_cli(["simulate", "--help"])
    assert code == 0 and "cli-square" not in stdout
