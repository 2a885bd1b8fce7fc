"""Chapter 7 experiments in quick mode: they run, write their data, and the checkable claims hold."""

import json

import pandas as pd
import pytest

from skyloc.experiments import run_experiment


def _run(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, seed=0, quick=True)
    assert (res.outdir / "summary.md").is_file()
    assert any(f.endswith(".csv") for f in res.files) and any(f.endswith(".png") for f in res.files)
    return res


def _holds(res):
    return {c.quantity: c.holds for c in res.report.comparisons}


def test_tab7_2(tmp_path):
    res = _run("tab7.2", tmp_path)
    h = _holds(res)
    assert len(h) == 18 and all(h.values())
    df = pd.read_csv(res.outdir / "tab7.2.csv")
    assert df.match.all()


def test_fig7_12_guarantee(tmp_path):
    res = _run("fig7.12", tmp_path)
    h = _holds(res)
    assert h["every mission: eps_L(M) <= eps_L"] and h["every node localized with one trilateration"]
    df = pd.read_csv(res.outdir / "fig7.12.csv")
    assert set(df.panel) == {"a", "b"} and (df.max_eps_L_M <= df.eps_L).all()
    # One task per mission, stored: a rerun reuses them all.
    assert res.tasks == 8  # (0.3, 0.9) x I_w = 10 x n = 50 at h = 15, and h in (15, 60): 4 configurations x 2 missions
    again = run_experiment("fig7.12", out=tmp_path, seed=0, quick=True)
    assert again.reused == again.tasks == res.tasks
    assert json.loads((again.outdir / "meta.json").read_text())["tasks_reused"] == res.tasks


def test_fig7_13_and_7_14(tmp_path):
    pytest.importorskip("skyloc.mission.omni")
    res = _run("fig7.13", tmp_path)
    h = _holds(res)
    assert h["OMNI: every mission eps_L(M) <= 0.3"] and h["DIR: every mission eps_L(M) <= 0.3"]
    res = _run("fig7.14", tmp_path)
    h = _holds(res)
    assert h["DIR unaffected (no first estimate): every mission <= 0.3, all localized"]
    df = pd.read_csv(res.outdir / "fig7.14.csv")
    assert sorted(set(df.p_hat_mult)) == [0, 1, 2, 3]
    om = df[df.algorithm == "omni"].set_index("p_hat_mult")
    assert om.loc[3, "localized_fraction"] <= om.loc[0, "localized_fraction"]


def test_fig7_15_paths(tmp_path):
    pytest.importorskip("skyloc.planning.omni")
    res = _run("fig7.15", tmp_path)
    h = _holds(res)
    for q in ("DIR path, I_w=2, d_min=16.75", "DIR path, I_w=10, d_min=33.25",
              "OMNI path, I_w=2, d_min=19.29", "OMNI path, I_w=10, d_min=43.42"):
        assert h[q], q
    df = pd.read_csv(res.outdir / "fig7.15.csv")
    piv = df.pivot_table(index=["h", "eps_L", "i_w"], columns="algorithm", values="path_length_m").dropna()
    assert (piv.dir < piv.omni).all()
