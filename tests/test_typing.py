"""``mypy src/skyloc`` is clean under the committed configuration (pyproject.toml, [tool.mypy]).

Runs the mypy of the environment that runs the tests (``pip install -e '.[test]'`` installs it), so a
type error fails the suite with mypy's own report, as tests/test_lint.py does for ruff.
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_src_is_clean(tmp_path):
    pytest.importorskip("mypy", reason="mypy is not installed: pip install -e '.[test]'")
    proc = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "cache"), "src/skyloc"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"mypy src/skyloc found:\n{proc.stdout}{proc.stderr}"
    assert "Success: no issues found" in proc.stdout


def test_py_typed_marker_is_shipped():
    import tomllib

    assert (ROOT / "src" / "skyloc" / "py.typed").is_file()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in config["tool"]["setuptools"]["package-data"]["skyloc"]


def test_the_root_api_is_typed_for_checkers():
    """``skyloc.X`` is imported on first use (``_API``, PEP 562), which a type checker cannot follow:
    the ``if TYPE_CHECKING:`` block of skyloc/__init__.py names the same objects from the same modules."""
    import ast

    import skyloc

    tree = ast.parse((ROOT / "src" / "skyloc" / "__init__.py").read_text())
    typed = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom) and imp.level == 1, ast.unparse(imp)
                typed.update({a.name: f".{imp.module}" for a in imp.names if a.asname is None})
    assert typed == skyloc._API


#: Public functions (the ``__all__`` of every module) with a parameter or the return value unannotated:
#: 193 of 446 before issue 28's typing, 78 of 480 after the first pass, none now (tools/api_annotations.py
#: lists any). Public methods of public classes (the rule is in the tool's docstring) are counted too:
#: 43 of 364 when they were first counted, none now. A new public function or method comes with its hints.
MAX_UNANNOTATED = 0


def test_public_functions_keep_their_type_hints():
    proc = subprocess.run([sys.executable, "tools/api_annotations.py", "--max", str(MAX_UNANNOTATED)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"tools/api_annotations.py --max {MAX_UNANNOTATED}:\n{proc.stdout}{proc.stderr}"
