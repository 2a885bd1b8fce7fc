"""Quick runs of the ch. 3 experiments: files written, seeds reproduce, exact bounds never violated."""

import json

import pandas as pd
import pytest

from skyloc.experiments import all_experiments, run_experiment


@pytest.mark.parametrize("exp_id", ["fig3.9", "fig3.10", "fig3.12", "fig3.14"])
def test_runs_and_writes(exp_id, tmp_path):
    res = run_experiment(exp_id, out=tmp_path, quick=True, seed=1)
    out = res.outdir
    assert out == tmp_path / f"{exp_id}-seed1-quick"
    assert (out / "summary.md").is_file() and (out / f"{exp_id}.png").is_file()
    assert json.loads((out / "meta.json").read_text())["seed"] == 1
    for c in res.report.comparisons:
        if "exact worst case" in c.quantity or "intended beta_min" in c.quantity:
            assert c.holds, c


def test_rerun_is_identical(tmp_path):
    ra = run_experiment("fig3.14", out=tmp_path / "a", quick=True, seed=3)
    rb = run_experiment("fig3.14", out=tmp_path / "b", quick=True, seed=3)
    a = pd.read_csv(ra.outdir / "fig3.14.csv")
    b = pd.read_csv(rb.outdir / "fig3.14.csv")
    pd.testing.assert_frame_equal(a, b)


def test_fig3_12_worst_case_and_trends(tmp_path):
    df = pd.read_csv(run_experiment("fig3.12", out=tmp_path, quick=True).outdir / "fig3.12.csv")
    assert (df.max_abs_error <= df.exact_worst + 1e-9).all()


def test_registry_lists_ch3():
    ids = [e.id for e in all_experiments()]
    assert {"fig3.9", "fig3.10", "fig3.12", "fig3.14"} <= set(ids)


def test_stored_tasks_resume_and_are_tied_to_code(tmp_path, monkeypatch):
    from skyloc.experiments import runner

    a = run_experiment("fig3.12", out=tmp_path, quick=True, seed=1)
    assert a.tasks == 2 and a.reused == 0
    b = run_experiment("fig3.12", out=tmp_path, quick=True, seed=1)
    assert b.reused == 2  # resumed from the store, not recomputed
    pd.testing.assert_frame_equal(pd.read_csv(a.outdir / "fig3.12.csv"), pd.read_csv(b.outdir / "fig3.12.csv"))
    runner._task_code.cache_clear()
    monkeypatch.setattr(runner, "module_fingerprint", lambda module: "other-code")
    c = run_experiment("fig3.12", out=tmp_path, quick=True, seed=1)
    assert c.reused == 0  # other code: recomputed
    runner._task_code.cache_clear()
    monkeypatch.undo()
    assert run_experiment("fig3.12", out=tmp_path, quick=True, seed=2).reused == 0  # another seed
    runner._task_code.cache_clear()


def test_fingerprint_follows_the_modules_an_experiment_uses():
    from skyloc.experiments import runner

    deps_ch3 = runner.module_fingerprint("skyloc.experiments.ch3")
    assert runner.code_fingerprint("fig3.9") == deps_ch3
    # ch. 6's meshes do not use the OMNI planner, ch. 7's campaigns do (through the registry)
    import skyloc.experiments.runner as r

    def files(module):
        seen, todo = set(), [module]
        while todo:
            m = todo.pop()
            f = r._module_file(m)
            if m in seen or f is None:
                continue
            seen.add(m)
            todo.extend(r._imports_of(f, m))
        return seen

    assert "skyloc.planning.omni" in files("skyloc.experiments.ch7")
    assert "skyloc.planning.omni" not in files("skyloc.experiments.ch6")
    assert "skyloc.connectivity.graphs" not in files("skyloc.experiments.ch4")


def test_runs_are_kept_apart_and_a_corrupt_record_is_recomputed(tmp_path):
    import sqlite3

    from skyloc.experiments import runner

    full = runner.run_folder(tmp_path, "fig3.9")
    assert full == tmp_path / "fig3.9"
    assert runner.run_folder(tmp_path, "fig3.9", quick=True) == tmp_path / "fig3.9-quick"
    assert runner.run_folder(tmp_path, "fig3.9", seed=3) == tmp_path / "fig3.9-seed3"
    quick = run_experiment("fig3.9", out=tmp_path, quick=True)
    assert quick.outdir == tmp_path / "fig3.9-quick" and not full.exists()  # a quick run never writes the full one
    a = run_experiment("fig3.14", out=tmp_path, quick=True)
    db = sqlite3.connect(tmp_path / "tasks.sqlite")
    with db:
        db.execute("UPDATE results SET value = '{' WHERE experiment = 'fig3.14' AND params LIKE '%\"a\"%'")
    db.close()
    with pytest.warns(RuntimeWarning, match="unreadable; recomputing"):
        b = run_experiment("fig3.14", out=tmp_path, quick=True)
    assert b.reused == 1  # the other panel came from the store
    pd.testing.assert_frame_equal(pd.read_csv(a.outdir / "fig3.14.csv"), pd.read_csv(b.outdir / "fig3.14.csv"))
    assert run_experiment("fig3.14", out=tmp_path, quick=True).reused == 2  # recomputed and stored again
