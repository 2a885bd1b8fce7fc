"""The layering of docs/architecture.md ("Layers") holds: no module imports a layer above its own.

Every import counts: module-level, function-local, and the module strings given to
``registry.lazy()`` / ``importlib.import_module()`` (tools/import_map.py parses them with ast).
Imports under ``if TYPE_CHECKING:`` are annotations only. The re-exports kept at the old import
paths for one release (``moved(...)``, skyloc/_compat.py) are listed here by name, so that a new one
is a decision, not an accident.
"""

import importlib
import importlib.util
import pathlib

import pytest
from package_tree import write_package

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "skyloc"


def _tool():
    spec = importlib.util.spec_from_file_location("import_map", ROOT / "tools" / "import_map.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


TOOL = _tool()

#: old path -> the module that holds its names now (issue 22); remove with the next release.
COMPAT = {
    "skyloc.planning.registry": "skyloc.workflows.registry",
    "skyloc.planning.catalog": "skyloc.workflows.catalog",
    "skyloc.planning.auto": "skyloc.workflows.auto",
    "skyloc.planning.baselines": "skyloc.workflows.baselines",
    "skyloc.planning.sorties": "skyloc.workflows.sorties",
    "skyloc.mission.comparison": "skyloc.workflows.compare",
}


def test_every_top_level_module_has_a_layer():
    names = {p.stem if p.suffix == ".py" else p.name for p in SRC.iterdir()
             if (p.suffix == ".py" and p.stem != "__init__") or (p.is_dir() and (p / "__init__.py").exists())}
    placed = set().union(*TOOL.LAYERS)
    assert names <= placed, f"give these a layer in tools/import_map.py LAYERS: {sorted(names - placed)}"


def test_no_upward_import():
    up = [f"{src}:{line} imports {dst}" for src, line, dst in TOOL.upward(SRC)]
    assert not up, "imports above their layer (docs/architecture.md, Layers):\n" + "\n".join(up)


def test_planning_never_reaches_into_mission():
    pm = [(s, ln, d) for s, ln, d in TOOL.imports(SRC) if TOOL.top(s) == "planning" and TOOL.top(d) == "mission"]
    assert pm == []


def test_the_parser_sees_every_kind_of_import(tmp_path):
    """A module-level, a function-local and a lazy-string import are each found (the guard guards)."""
    pkg = write_package(tmp_path, {
        "mission/__init__.py": "",
        "planning/x.py": ("from ..mission import a\n"
                          "def f():\n    from ..mission.b import c\n"
                          "E = lazy('..mission.d', 'g')\n"
                          "from typing import TYPE_CHECKING\n"
                          "if TYPE_CHECKING:\n    from ..mission.e import T\n"),
    })
    found = sorted(d for _, _, d in TOOL.upward(pkg))
    assert found == ["skyloc.mission", "skyloc.mission.b", "skyloc.mission.d"]


def test_re_exports_at_old_paths_are_the_listed_ones_and_resolve():
    found = {src: dst for src, _line, dst in TOOL.imports(SRC, compat=True)}
    assert found == COMPAT
    for old, new in COMPAT.items():
        assert TOOL.layer(TOOL.top(new)) > TOOL.layer(TOOL.top(old)), (old, new)


@pytest.mark.parametrize(("old", "name"), [
    ("skyloc.planning.registry", "get_planner"), ("skyloc.planning.registry", "PlannerEntry"),
    ("skyloc.planning.registry", "Param"), ("skyloc.planning.catalog", "parse_home"),
    ("skyloc.planning.auto", "plan_auto"), ("skyloc.planning.baselines", "BASELINES"),
    ("skyloc.planning.sorties", "simulate_sorties"), ("skyloc.mission.comparison", "compare_planners"),
])
def test_old_import_paths_still_work(old, name):
    new = importlib.import_module(COMPAT[old])
    obj = getattr(importlib.import_module(old), name)
    assert obj is getattr(new, name)


def test_a_whole_moved_module_is_the_new_one():
    """monkeypatch on an old path reaches the code (the old name is the new module)."""
    import skyloc.planning.auto
    import skyloc.workflows.auto

    assert skyloc.planning.auto is skyloc.workflows.auto
