"""The package as a user gets it: build the sdist and the wheel, install the wheel in a fresh venv, run it.

The wheel is built from the sdist (``python -m build``), so the sdist is proven complete too. The
fresh virtual environment borrows the test environment's installed dependencies through a ``.pth``
line (no network, seconds instead of minutes) and gets the wheel with ``pip install --no-deps``;
the tests assert that the ``skyloc`` imported there is the wheel's, not the source tree's.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
#: What a build reads: the package metadata and the sources (the rest of the checkout is not shipped).
BUILD_INPUTS = ["pyproject.toml", "README.md", "LICENSE", "src"]

pytestmark = pytest.mark.slow


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    return env


@pytest.fixture(scope="module")
def dists(tmp_path_factory) -> dict[str, Path]:
    pytest.importorskip("build", reason="python -m build is not installed: pip install -e '.[test]'")
    src = tmp_path_factory.mktemp("src")
    for name in BUILD_INPUTS:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("dist")
    # --no-isolation: the build backend of this environment (setuptools >= 77 is in the test extra)
    proc = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(src)],
                          capture_output=True, text=True, timeout=600, env=_clean_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (wheel,) = out.glob("skyloc-*.whl")
    (sdist,) = out.glob("skyloc-*.tar.gz")
    return {"wheel": wheel, "sdist": sdist}


def test_wheel_ships_license_typing_marker_and_assets(dists):
    names = zipfile.ZipFile(dists["wheel"]).namelist()
    assert dists["wheel"].name.startswith(f"skyloc-{VERSION}-")
    assert f"skyloc-{VERSION}.dist-info/licenses/LICENSE" in names
    assert "skyloc/py.typed" in names
    assert {"skyloc/viewer_assets/viewer.html", "skyloc/viewer_assets/viewer.js",
            "skyloc/viewer_assets/viewer.css"} <= set(names)
    assert "skyloc/__main__.py" in names and "skyloc/cli/main.py" in names
    meta = zipfile.ZipFile(dists["wheel"]).read(f"skyloc-{VERSION}.dist-info/METADATA").decode()
    assert f"Version: {VERSION}" in meta and "License-Expression: MIT" in meta
    entry = zipfile.ZipFile(dists["wheel"]).read(f"skyloc-{VERSION}.dist-info/entry_points.txt").decode()
    assert "skyloc = skyloc.cli.entry:main" in entry


def test_sdist_holds_license_and_sources(dists):
    with tarfile.open(dists["sdist"]) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert {"LICENSE", "pyproject.toml", "README.md", "src/skyloc/py.typed", "src/skyloc/__init__.py"} <= names


@pytest.fixture(scope="module")
def fresh(dists, tmp_path_factory) -> Path:
    """A new venv holding the wheel; the test environment's dependencies are borrowed, skyloc is not."""
    venv = tmp_path_factory.mktemp("fresh") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # a plain path line: the borrowed folder's own .pth files (the editable skyloc) are not run
    (site / "_borrowed_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                           "--quiet", str(dists["wheel"])], capture_output=True, text=True, timeout=600,
                          env=_clean_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return venv


def _run(venv: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=900, cwd=cwd,
                          env=_clean_env())


def test_the_installed_skyloc_is_the_wheels(fresh, tmp_path):
    py = fresh / "bin" / "python"
    proc = _run(fresh, py, "-c", "import importlib.metadata as m, skyloc; "
                "print(skyloc.__file__); print(skyloc.__version__); print(m.version('skyloc'))", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    where, version, meta = proc.stdout.split()
    assert Path(where).is_relative_to(fresh), f"imported {where}, not the wheel in {fresh}"
    assert version == meta == VERSION
    assert (Path(where).parent / "py.typed").is_file()


def test_the_wheels_command_runs(fresh, tmp_path):
    exe = fresh / "bin" / "skyloc"
    for cmd in ([exe, "--version"], [fresh / "bin" / "python", "-m", "skyloc", "--version"]):
        proc = _run(fresh, *cmd, cwd=tmp_path)
        assert proc.returncode == 0 and proc.stdout == f"skyloc {VERSION}\n", proc.stderr
    proc = _run(fresh, exe, "plan", "omni", "--area", "200x150", "--altitude", "15", "--range", "150",
                "--precision", "0.6", "--iw", "5", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    plan = json.loads(proc.stdout)
    assert plan["algorithm"].lower() == "omni" and plan["check"]["ok"] is True
    proc = _run(fresh, exe, "plan", "omni", "--precision", "0.01", cwd=tmp_path)  # a user mistake
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_the_wheels_library_plans_and_simulates(fresh, tmp_path):
    code = """
import skyloc
sc = skyloc.Scenario(skyloc.Area(200, 150), skyloc.Radio(r=150), skyloc.Drone(h=15))
omni = skyloc.get_planner("omni")
plan = omni.make_plan(sc, precision=0.6, i_w=5.0)
assert omni.check(plan).ok
result = omni.simulate(plan, skyloc.deploy_cells(sc.area, 20, seed=1), sc, 1)
print(result.localized_fraction, bool(result.worst_error <= 0.6))
"""
    proc = _run(fresh, fresh / "bin" / "python", "-c", code, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.split() == ["1.0", "True"]
