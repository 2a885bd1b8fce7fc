"""Baseline experiments in quick mode: fig7.16, fig2.4 and tab7.3 run, write their data, and the
claims that hold at any size hold."""

import pandas as pd

from skyloc.experiments import run_experiment
from skyloc.experiments.registry import all_experiments


def _run(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, seed=0, quick=True)
    assert (res.outdir / "summary.md").is_file()
    assert any(f.endswith(".csv") for f in res.files) and any(f.endswith(".png") for f in res.files)
    return res, {c.quantity: c for c in res.report.comparisons}


def test_registered():
    ids = {e.id for e in all_experiments()}
    assert {"fig7.16", "fig2.4", "tab7.3"} <= ids


def test_fig7_16(tmp_path):
    res, c = _run("fig7.16", tmp_path)
    assert c["DIR path does not depend on n"].holds
    df = pd.read_csv(res.outdir / "fig7.16.csv")
    assert set(df.algorithm) == {"dir", "rf"} and (df[df.algorithm == "rf"].localized_fraction == 1.0).all()
    lit = df[(df.algorithm == "rf") & (df.min_chord == 150.0)]
    assert (lit.path_length_m >= 4 * df[df.algorithm == "dir"].path_length_m.iloc[0]).all()
    sweep = pd.read_csv(res.outdir / "fig7.16_min_chord.csv")
    # a minimum chord discards chords and buys precision with path length
    by = sweep.groupby("min_chord")
    assert (by.kept_fraction.mean().diff().dropna() < 0).all()
    assert (by.mean_error.mean().diff().dropna() < 0).all()
    assert (by.path_length_m.mean().diff().dropna() > 0).all()


def test_fig2_4(tmp_path):
    res, c = _run("fig2.4", tmp_path)
    assert c["DOUBLESCAN path about twice SCAN's (same spacing)"].holds
    assert any(q.startswith("HILBERT level") and v.holds for q, v in c.items())
    df = pd.read_csv(res.outdir / "fig2.4.csv")
    assert len(df) == 6 and (df.path_length_m > 0).all()


def test_tab7_3(tmp_path):
    res, c = _run("tab7.3", tmp_path)
    assert c["shortest path with a guarantee"].holds
    df = pd.read_csv(res.outdir / "tab7.3.csv")
    assert list(df.planner) == ["omni", "dir", "rf", "scan", "double-scan", "hilbert", "s-curves", "lmat",
                                "random-waypoint"]
    assert df.set_index("planner").guarantee.notna().sum() == 2
    front = pd.read_csv(res.outdir / "tab7.3_frontier.csv")
    assert set(front.planner) == {"scan", "double-scan", "hilbert", "s-curves", "lmat"}
    # coarser resolutions give shorter paths
    for _, g in front.groupby("planner"):
        assert (g.sort_values("value").path_length_m.diff().dropna() <= 1e-9).all()
