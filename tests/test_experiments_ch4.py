"""Quick runs of the ch. 4 experiments: Table 4.1 exact, the guarantee in every mission, caching."""

import json

import pandas as pd
import pytest

from skyloc.experiments import all_experiments, run_experiment
from skyloc.experiments.ch4 import omni_campaign


def test_registry_lists_ch4():
    assert {"tab4.1", "fig4.6", "fig4.7"} <= {e.id for e in all_experiments()}


def test_tab4_1_all_cells_and_path_lengths(tmp_path):
    res = run_experiment("tab4.1", out=tmp_path, quick=True, seed=0)
    assert all(c.holds for c in res.report.comparisons), [c for c in res.report.comparisons if not c.holds]
    df = pd.read_csv(res.outdir / "tab4.1.csv")
    assert len(df) == 18 and df.match_2dp.all() and df.eq4_2_feasible.all()
    assert (res.outdir / "tab4.1.png").is_file()


@pytest.mark.parametrize("exp_id", ["fig4.6", "fig4.7"])
def test_guarantee_holds_in_every_mission(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, quick=True, seed=11)
    by = {c.quantity: c for c in res.report.comparisons}
    assert by["eps_L(M) <= eps_L for each individual mission"].holds
    assert by["eps_L_bar <= eps_L in every configuration"].holds
    assert (res.outdir / f"{exp_id}.png").is_file()
    assert json.loads((res.outdir / "meta.json").read_text())["seed"] == 11


def test_stored_rerun_is_identical(tmp_path):
    a = run_experiment("fig4.7", out=tmp_path, quick=True, seed=5)
    assert a.tasks == 8 and (tmp_path / "tasks.sqlite").is_file()  # one task per mission
    b = run_experiment("fig4.7", out=tmp_path, quick=True, seed=5)  # reuses the store
    assert b.reused == b.tasks == 8
    pd.testing.assert_frame_equal(pd.read_csv(a.outdir / "fig4.7.csv"), pd.read_csv(b.outdir / "fig4.7.csv"))


def test_campaign_guarantee_reduced_sizes():
    """A reduced version of the thesis's claim with fixed seeds: every mission within eps_L."""
    for h, eps, iw in [(15, 0.3, 2), (30, 0.6, 5), (30, 0.3, 10)]:
        c = omni_campaign(h, eps, iw, n=60, missions=4, seed=3)
        assert max(c["worst"]) <= eps, c
        assert c["ci_hi"] <= eps
