"""The project's lint rules (pyproject.toml, [tool.ruff]) hold on src/, tests/ and benchmarks/: no ruff finding.

Runs the ruff of the environment that runs the tests (``pip install -e '.[test]'`` installs it),
with the project's configuration, so a finding fails the suite with ruff's own one-line report.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff() -> list[str] | None:
    try:
        import ruff  # noqa: F401  (the pip package ships the executable)
    except ImportError:
        exe = shutil.which("ruff")
        return [exe] if exe else None
    return [sys.executable, "-m", "ruff"]


def _check(*paths: str) -> None:
    cmd = _ruff()
    if cmd is None:
        pytest.skip("ruff is not installed: pip install -e '.[test]' (or pip install ruff)")
    proc = subprocess.run([*cmd, "check", "--no-cache", "--output-format", "concise", *paths],
                          cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, f"ruff check {' '.join(paths)} found:\n{proc.stdout}{proc.stderr}"


def test_ruff_check_src_has_no_findings():
    _check("src")


def test_ruff_check_tests_and_benchmarks_has_no_findings():
    """The test and benchmark code keeps the same rules (but docstrings, pyproject.toml's per-file-ignores)."""
    _check("tests", "benchmarks")


# --------------------------------------------------------------------------------------------
# The curated root API is documented in numpydoc: Parameters (when it takes any), Returns (for a
# function), Examples with a runnable ``>>>`` (run by tests/test_doctests.py).
# --------------------------------------------------------------------------------------------

def _missing_sections(obj) -> list[str]:
    import inspect

    doc = inspect.getdoc(obj) or ""

    def has(section: str) -> bool:
        return f"\n{section}\n{'-' * len(section)}" in f"\n{doc}"

    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        params = [p for p in inspect.signature(target).parameters if p not in ("self", "cls")]
    except (TypeError, ValueError):
        params = []
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        params = ["message"]
    missing = []
    if params and not (has("Parameters") or (inspect.isclass(obj) and has("Attributes"))):
        missing.append("Parameters")
    if not inspect.isclass(obj) and not has("Returns"):
        missing.append("Returns")
    if not (has("Examples") and ">>>" in doc):
        missing.append("Examples")
    return missing


def _root_api():
    import skyloc

    return [n for n in skyloc.__all__ if n != "__version__"]


@pytest.mark.parametrize("name", _root_api())
def test_root_api_docstring_has_numpydoc_sections(name):
    import skyloc

    missing = _missing_sections(getattr(skyloc, name))
    assert not missing, f"skyloc.{name}: the docstring lacks {', '.join(missing)}"
