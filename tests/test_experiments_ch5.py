"""Quick runs of the ch. 5 experiments."""

import pandas as pd

from skyloc.experiments import all_experiments, run_experiment


def test_registry_lists_ch5():
    assert {"fig5.3", "fig5.5", "fig5.7"} <= {e.id for e in all_experiments()}


def test_fig5_5(tmp_path):
    res = run_experiment("fig5.5", out=tmp_path, quick=True)
    by = {c.quantity: c for c in res.report.comparisons}
    assert by["T_x"].holds and by["T_y"].holds
    assert by["every point of Q in a verifiable triangle (independent check)"].holds
    sec = [c for c in res.report.comparisons if "accepted although displaced" in c.quantity]
    assert sec and all(c.holds and c.ours == 0 for c in sec)
    assert (res.outdir / "fig5_5.png").is_file() and (res.outdir / "summary.md").is_file()


def test_fig5_3(tmp_path):
    res = run_experiment("fig5.3", out=tmp_path, quick=True)
    df = pd.read_csv(res.outdir / "fig5_3_tours.csv")
    assert {"two-opt", "ortools", "christofides"} <= set(df.method)
    gaps = pd.read_csv(res.outdir / "fig5_3_gap_vs_exact.csv")
    assert (gaps[gaps.method != "christofides"].gap <= 0.01).all()
    assert (gaps.gap >= -1e-9).all()
    # a rerun resumes from the cached parts
    again = run_experiment("fig5.3", out=tmp_path, quick=True)
    assert pd.read_csv(again.outdir / "fig5_3_tours.csv")["length_m"].equals(df["length_m"])


def test_fig5_7(tmp_path):
    res = run_experiment("fig5.7", out=tmp_path, quick=True)
    by = {c.quantity: c for c in res.report.comparisons}
    assert by["every path satisfies its constraints (independent checker, all sets)"].holds
    df = pd.read_csv(res.outdir / "fig5_7_runs.csv")
    assert set(df.planner) == {"localizer-bee", "verifier-bee", "precise-verifier-bee"}
    assert df.constraints_ok.all()
    sec = [c for c in res.report.comparisons if "accepted although displaced" in c.quantity]
    assert len(sec) == 2 and all(c.holds for c in sec)
    assert (res.outdir / "fig5_7.png").is_file()


def test_fig5_7_sensitivity_shares_the_figures_own_point(tmp_path):
    """At Fig. 5.7's own (r, eps_P) the sensitivity grid declares the figure's PreciseVerifierBee task
    (planned once for both); its length equals the dedicated sensitivity function's (the reference)."""
    from skyloc.experiments import ch5
    from skyloc.experiments.runner import RunContext

    for quick in (True, False):
        ctx = RunContext("fig5.7", tmp_path, quick=quick)
        runs, _, sens = ch5._fig57_tasks(ctx)
        shared = [t for t in sens if t.fn.endswith(":fig5_7_plan")]
        _, sizes, sets = ch5._sensitivity_setting(quick)
        assert len(shared) == len(sizes) * sets and set(shared) <= set(runs)
        assert all((t.params["r"], t.params["eps_p"]) != (ch5.FIG57_PARAMS["r"], ch5.FIG57_PARAMS["eps_p"])
                   for t in sens if t not in shared)
    ctx = RunContext("fig5.7", tmp_path, quick=True)
    t = next(t for t in ch5._sensitivity_tasks(ctx) if t.fn.endswith(":fig5_7_plan"))
    p = t.params
    ref = ch5.fig5_7_sensitivity_set(p["seed"], p["n"], p["j"], ch5.FIG57_PARAMS["r"], ch5.FIG57_PARAMS["eps_p"],
                                     p["area"])
    assert ch5._sensitivity_length(t.run()) == ref
