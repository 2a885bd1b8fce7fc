"""One version (the package metadata, from pyproject.toml), the licence and the citation file."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_version_is_pyprojects():
    import skyloc

    assert skyloc.__version__ == PYPROJECT["project"]["version"]


def test_version_falls_back_to_pyproject_in_a_bare_source_tree(monkeypatch):
    import importlib.metadata

    import skyloc

    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", not_installed)
    assert skyloc._version() == PYPROJECT["project"]["version"]


def test_cli_and_module_print_the_same_version():
    import skyloc

    script = Path(sys.executable).with_name("skyloc")
    cli = [str(script)] if script.exists() else [sys.executable, "-c", "from skyloc.cli.entry import main; main()"]
    a = subprocess.run([*cli, "--version"], capture_output=True, text=True, timeout=120)
    b = subprocess.run([sys.executable, "-m", "skyloc", "--version"], capture_output=True, text=True, timeout=120)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert a.stdout == b.stdout == f"skyloc {skyloc.__version__}\n"


def test_license_is_the_declared_mit():
    text = (ROOT / "LICENSE").read_text()
    assert PYPROJECT["project"]["license"] == "MIT"
    assert text.startswith("MIT License") and "the skyloc developers" in text
    assert "LICENSE" in PYPROJECT["project"]["license-files"]


def test_citation_cites_the_software_and_the_thesis():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    assert cff["version"] == PYPROJECT["project"]["version"]
    assert cff["license"] == "MIT"
    for key in ("message", "title", "authors"):
        assert cff[key]
    thesis = cff["preferred-citation"]
    assert thesis["type"] == "thesis"
    assert thesis["title"] == "Localization of Terrestrial Objects Using a Drone with UWB Antennas"
    assert thesis["authors"][0] == {"family-names": "Betti Sorbelli", "given-names": "Francesco"}


def test_changelog_keeps_a_changelog():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert "keepachangelog.com" in text
    assert "## [Unreleased]" in text
    assert f"## [{PYPROJECT['project']['version']}]" in text
