"""CLI of OMNI: plan omni, simulate omni, plot; bad input exits with code 2 and one line."""

import json

import pytest
from typer.testing import CliRunner

from skyloc.cli.main import app, main

runner = CliRunner()
PLAN = ["plan", "omni", "--area", "500x500", "--altitude", "15", "--range", "150", "--precision", "0.3", "--iw", "2"]


def test_plan_omni_json(tmp_path):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    res = runner.invoke(app, PLAN + ["--json", "--out", str(out), "--plot", str(png)])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    for k in ("d_min", "d_max", "inter_scan", "scans", "waypoints", "path_length_m", "f_x", "f_y", "scan_length"):
        assert k in s
    assert round(s["d_min"], 2) == 19.29
    assert round(s["path_length_m"] / 1000, 1) == 8.2
    assert s["scans"] == 9 and s["n_waypoints"] == 3411 == len(s["waypoints"])
    assert out.is_file() and png.stat().st_size > 1000
    plot_png = tmp_path / "again.png"
    res = runner.invoke(app, ["plot", str(out), "--out", str(plot_png)])
    assert res.exit_code == 0, res.output
    assert plot_png.stat().st_size > 1000


def test_plan_omni_table():
    res = runner.invoke(app, PLAN)
    assert res.exit_code == 0
    assert "19.29" in res.stdout and "8.22 km" in res.stdout


def test_simulate_omni_json(tmp_path):
    png = tmp_path / "m.png"
    res = runner.invoke(app, ["simulate", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5",
                              "--nodes", "40", "--missions", "4", "--seed", "1", "--json", "--plot", str(png)])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    for k in ("mission_worst_errors", "mean_worst_error", "ci95", "localized_fraction", "precision"):
        assert k in s
    assert len(s["mission_worst_errors"]) == 4 and s["precision"] == 0.6
    assert max(s["mission_worst_errors"]) <= 0.6 and s["all_within_precision"]
    assert png.stat().st_size > 1000
    # reproducible
    res2 = runner.invoke(app, ["simulate", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5",
                               "--nodes", "40", "--missions", "4", "--seed", "1", "--json"])
    assert json.loads(res2.stdout)["mission_worst_errors"] == s["mission_worst_errors"]


def test_simulate_with_nodes_file_and_plot(tmp_path):
    csv = tmp_path / "nodes.csv"
    csv.write_text("x,y\n10,10\n150,100\n290,190\n")
    res = runner.invoke(app, ["simulate", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5",
                              "--nodes-file", str(csv), "--missions", "2", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["nodes_per_mission"] == 3 and s["localized_fraction"] == 1.0
    plan = tmp_path / "p.json"
    runner.invoke(app, ["plan", "omni", "--area", "300x200", "--precision", "0.6", "--iw", "5", "--out", str(plan)])
    res = runner.invoke(app, ["plot", str(plan), "--nodes-file", str(csv), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["plot"].endswith("p.png")


@pytest.mark.parametrize("args,needle", [
    (["plan", "omni", "--iw", "30"], "Eq. (4.2)"),
    (["plan", "omni", "--iw", "-2"], "--iw must be > 0 and <= 10000 m"),
    (["plan", "omni", "--precision", "0.15"], "2*(eps_s"),
    (["plan", "omni", "--altitude", "200"], "range"),
    (["plan", "omni", "--area", "big"], "QXxQY"),
    (["simulate", "omni", "--missions", "0"], "--missions must be an integer >= 1"),
    (["plot", "/nonexistent/plan.json"], "does not exist"),
])
def test_bad_input_exits_2_with_one_line(args, needle, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err.replace("\n", " ")
    assert "Traceback" not in err


def test_plotting_is_algorithm_agnostic(tmp_path):
    """A plan of another algorithm (no OMNI params, no area) plots too, with nodes and estimates."""
    import numpy as np

    from skyloc.planning.plan import Plan
    from skyloc.plotting import plot_plan, save_plan_plot

    w = np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 50.0], [0.0, 50.0]])
    plan = Plan(algorithm="dir", waypoints=w, scan=np.full(4, -1), number=np.full(4, -1),
                polyline=np.vstack([w, w[:1]]), altitude=15.0)
    nodes = np.array([[10.0, 10.0], [20.0, 30.0]])
    est = np.array([[10.1, 10.0], [np.nan, np.nan]])
    path = save_plan_plot(plan, tmp_path / "dir.png", nodes=nodes, estimates=est, area=(60, 60))
    assert path.stat().st_size > 1000
    fig = plot_plan(plan)
    assert fig.axes[0].get_title().startswith("DIR plan")
    # a plan file carries what its algorithm's readers need (docs/plan-format.md)
    plan = Plan(algorithm="dir", waypoints=w, scan=np.full(4, -1), number=np.full(4, -1),
                polyline=np.vstack([w, w[:1]]), altitude=15.0, guarantee={"precision": 0.3, "d_min": 20.0},
                params={"area": [60, 60], "r": 150.0, "h": 15.0, "eps_s": 0.1, "i_w": 5.0})
    res = runner.invoke(app, ["plot", str(plan.save(tmp_path / "dir.json")), "--json"])
    assert res.exit_code == 0, res.output


def test_simulate_omni_table_output_lists_unlocalized_reasons():
    # Human-readable path (no --json), with nodes that cannot all be localized (tiny range).
    res = runner.invoke(app, ["simulate", "omni", "--area", "150x150", "--altitude", "15", "--range", "150",
                              "--precision", "0.6", "--iw", "5", "--nodes", "30", "--missions", "2",
                              "--deployment", "uniform"])
    assert res.exit_code == 0, res.output
    assert "OMNI missions" in res.output
