"""The closing note's script, reduced (issue 26): the terrain designs keep eps_L, the flat planner does not."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


def _bench():
    p = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_terrain.py"
    spec = importlib.util.spec_from_file_location("bench_terrain", p)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_closing_note_reduced(tmp_path):
    out = _bench().run(size=200.0, nodes=30, missions=1, workdir=tmp_path)
    rows = {(r["algorithm"], r["mode"]): r for r in out["rows"]}
    for alg in ("omni", "dir"):
        follow = rows[(alg, "follow")]
        assert follow["check_ok"] and follow["within_eps"]
        assert follow["amsl_export_min_clearance_m"] >= 15.0 - 0.01
        flat = rows[(alg, "flat planner (no DEM)")]
        assert flat["min_clearance_m"] < 0  # the flat plan's route runs into the slope
        amsl = rows[(alg, "amsl")]
        if "refused" in amsl:
            assert "worst relative height" in amsl["refused"]
        else:
            assert amsl["check_ok"] and amsl["within_eps"]
            assert amsl["h_design_m"] > follow["h_design_m"]


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_localize_reduced(tmp_path):
    """``--localize``, reduced: over the DEM every node is localized within its bound; flat, most are refused."""
    out = _bench().localize_run(nodes=30, every=30, workdir=tmp_path)
    runs = out["runs"]
    dem = runs["--dem"]
    assert dem["localized"] == "30/30" and dem["errors_beyond_bound"] == 0 and dem["terrain"]["converged"]
    flat = runs["flat (no --dem)"]
    assert int(flat["localized"].split("/")[0]) < 15
    assert flat["terrain"] == "assumes flat ground at the take-off altitude"
