"""skyloc sweep: value specs, parameter checks (one line, exit 2), the table (CSV and Parquet) and plot, resume."""

import json
import subprocess
import sys

import pandas as pd
import pytest
from typer.testing import CliRunner

from skyloc.cli.main import app
from skyloc.exceptions import ParameterError
from skyloc.experiments.sweep import parse_param, sweep_axes
from skyloc.planning.registry import get_planner

runner = CliRunner()
OMNI = get_planner("omni")


def test_value_specs():
    assert parse_param("altitude=15:60:5", OMNI).values == tuple(float(v) for v in range(15, 61, 5))
    assert parse_param("iw=2,5,10", OMNI).values == (2.0, 5.0, 10.0)
    a = parse_param("precision=0.1:0.3:0.1", OMNI)  # decimal steps: the values as typed
    assert a.values == (0.1, 0.2, 0.3) and a.target == "plan" and a.key == "precision"
    s = parse_param("eps_s=0.05", OMNI)
    assert s.target == "scenario" and s.key == "eps_s" and s.values == (0.05,)
    assert parse_param("--iw=3", OMNI).key == "i_w"
    assert parse_param("scan-direction=x,y", OMNI).values == ("x", "y")


@pytest.mark.parametrize("spec, match", [
    ("foo=1", "omni has no parameter 'foo'; sweepable:"),
    ("iw=1:5", "a range is FIRST:LAST:STEP"),
    ("iw=5:1:1", "LAST must be >= FIRST"),
    ("iw=1:5:0", "STEP must be > 0"),
    ("iw=-2", "--param iw: --iw must be > 0"),
    ("altitude=x", "'x' is not a number"),
    ("range=0", "--range must be > 0"),
    ("scan-direction=z", "--scan-direction must be one of"),
    ("iw", "write NAME=SPEC"),
    ("iw=1:100000000:1", "use a larger STEP"),
])
def test_bad_params_are_one_line(spec, match):
    with pytest.raises(ParameterError, match=match) as err:
        sweep_axes(OMNI, [spec])
    assert "\n" not in str(err.value)


def test_cli_refuses_with_exit_2_and_one_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "sweep", "omni", "--param", "iw=-1",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "--iw must be > 0" in p.stderr
    assert "Traceback" not in p.stderr
    r = runner.invoke(app, ["sweep", "localizer-bee", "--param", "seed=1", "--out", str(tmp_path)])
    assert r.exit_code != 0
    r = runner.invoke(app, ["sweep", "omni", "--param", "iw=2", "--param", "i_w=3", "--out", str(tmp_path)])
    assert r.exit_code != 0


def test_sweep_table_plot_and_resume(tmp_path):
    args = ["sweep", "dir", "--param", "altitude=15,60", "--param", "iw=5,30", "--nodes", "30", "--missions", "2",
            "--out", str(tmp_path), "--jobs", "1", "--json"]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["points"] == 4 and d["tasks_reused"] == 0 and d["tasks"] == 2 * sum(row["feasible"] for row in d["rows"])
    csv, pq = pd.read_csv(tmp_path / "sweep.csv"), pd.read_parquet(tmp_path / "sweep.parquet")
    assert list(csv.altitude) == [15.0, 15.0, 60.0, 60.0] and list(csv.iw) == [5.0, 30.0, 5.0, 30.0]
    pd.testing.assert_frame_equal(csv[["altitude", "iw", "eps_L_bar"]], pq[["altitude", "iw", "eps_L_bar"]])
    feas = csv[csv.feasible]
    assert len(feas) >= 2 and (feas.max_eps_L_M <= feas.precision).all() and feas.within_precision.all()
    assert not csv.feasible.all() and csv[~csv.feasible].infeasible.str.len().gt(0).all()  # I_w = 30 m at 60 m
    assert (tmp_path / "sweep.png").stat().st_size > 0
    again = runner.invoke(app, args)
    assert again.exit_code == 0 and json.loads(again.stdout)["tasks_reused"] == d["tasks"] > 0  # all from the store
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "sweep.csv"), csv)
