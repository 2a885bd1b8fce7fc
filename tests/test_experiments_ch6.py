"""Quick runs of the ch. 6 experiments (reduced sizes) and their reports."""

from __future__ import annotations

import json

import pytest

from skyloc.experiments import run_experiment


@pytest.mark.parametrize("exp_id", ["tab6.1", "fig6.3", "fig6.4", "fig6.5", "fig6.6"])
def test_quick_run(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, quick=True)
    out = res.outdir
    assert (out / "summary.md").is_file() and (out / "meta.json").is_file()
    assert any(f.endswith(".csv") for f in res.files)
    if exp_id != "tab6.1":
        assert any(f.endswith(".png") for f in res.files)
    assert res.report.comparisons
    json.dumps(res.to_dict())  # JSON-able


def test_tab61_flags_exactly_the_misprint(tmp_path):
    res = run_experiment("tab6.1", out=tmp_path, quick=True)
    failing = [c.quantity for c in res.report.comparisons if c.holds is False]
    assert failing == ["gamma_f n=256"]
    assert any("Misprint" in n and "n = 256" in n for n in res.report.notes)


def test_fig66_scale_factors_and_resume(tmp_path):
    res = run_experiment("fig6.6", out=tmp_path, quick=True)
    f = {c.quantity: c for c in res.report.comparisons if c.quantity.startswith("scale F")}
    assert [c.holds for c in f.values()] == [False, True, True]  # 0.64984 is the m = 1e5 value
    assert any("m = 1e5" in n for n in res.report.notes)
    assert res.tasks > 0 and res.reused == 0
    again = run_experiment("fig6.6", out=tmp_path, quick=True)  # resumes from the store
    assert again.reused == again.tasks
    assert [c.ours for c in again.report.comparisons] == [c.ours for c in res.report.comparisons]


def test_fig64_curves_monotone_in_power(tmp_path):
    import pandas as pd

    df = pd.read_csv(run_experiment("fig6.4", out=tmp_path, quick=True).outdir / "fig6.4.csv")
    for _, d in df.groupby("n"):
        d = d.sort_values("alpha")
        assert (d.largest.diff().dropna() >= 0).all()
        assert (d.edges.diff().dropna() > 0).all()
