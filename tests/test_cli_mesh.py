"""CLI of ch. 6: ``skyloc antenna table`` and ``skyloc connectivity``."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from skyloc.cli.main import app
from skyloc.connectivity import df_rgg, edges_brute
from skyloc.exceptions import ParameterError

runner = CliRunner()
SKYLOC = Path(sys.executable).with_name("skyloc")

KEYS = {"n", "theta_deg", "g0_fading", "gamma_ideal", "alpha_ideal", "gamma_fading", "alpha_fading"}


def test_antenna_table_json():
    res = runner.invoke(app, ["antenna", "table", "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert [r["n"] for r in rows] == [16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192]
    assert all(set(r) == KEYS for r in rows)
    r256 = next(r for r in rows if r["n"] == 256)
    assert r256["gamma_fading"] == pytest.approx(6.2049e-4, rel=1e-4)  # the thesis prints 0.00620
    assert r256["theta_deg"] == pytest.approx(4.21, abs=0.01)


def test_antenna_table_pick_rows_and_human_output():
    res = runner.invoke(app, ["antenna", "table", "--n", "16,32", "--json"])
    assert [r["n"] for r in json.loads(res.stdout)] == [16, 32]
    res = runner.invoke(app, ["antenna", "table", "--n", "64"])
    assert res.exit_code == 0 and "Table 6.1" in res.stdout


def test_connectivity_json_matches_library():
    res = runner.invoke(app, ["connectivity", "--model", "fading", "--n", "64", "--nodes", "3000",
                              "--optimal", "--c", "0.5", "--seed", "3", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert {"nodes", "edges", "largest_component_fraction", "alpha", "seconds"} <= set(out)
    mesh = df_rgg(3000, 64, c=0.5, seed=3)
    assert out["edges"] == len(edges_brute(mesh))
    assert out["alpha"] == pytest.approx(mesh.gain.alpha_opt)
    assert 0 < out["largest_component_fraction"] <= 1


def test_connectivity_ideal_theta_and_methods_agree():
    base = ["connectivity", "--model", "ideal", "--nodes", "2000", "--alpha", "0.05", "--seed", "1", "--json"]
    a = json.loads(runner.invoke(app, base + ["--n", "16"]).stdout)
    b = json.loads(runner.invoke(app, base + ["--theta-deg", str(math.degrees(math.acos(2 ** (-1 / 16)))),
                                              "--method", "brute"]).stdout)
    assert a["theta_deg"] == pytest.approx(16.7437, abs=1e-4)
    assert a["edges"] == b["edges"] and a["alpha"] == 0.05
    om = json.loads(runner.invoke(app, ["connectivity", "--model", "omni", "--nodes", "2000", "--json"]).stdout)
    assert om["alpha"] == 1.0 and om["c"] == pytest.approx(math.log(math.log(2000)))


@pytest.mark.parametrize("args", [
    ["--n", "3"], ["--nodes", "1"], ["--alpha", "-1"], ["--alpha", "0.1", "--optimal"],
    ["--model", "ideal", "--theta-deg", "120"], ["--theta-deg", "10"],  # --model yagi: a choice (test_cli_choices.py)
    ["--c", "-50"],
])
def test_connectivity_bad_input_is_a_parameter_error(args):
    res = runner.invoke(app, ["connectivity", "--nodes", "500", *args])  # a later --nodes wins
    assert isinstance(res.exception, ParameterError), res.output


def test_bad_input_exit_code_2_and_one_line():
    p = subprocess.run([str(SKYLOC), "connectivity", "--n", "3", "--nodes", "100"], capture_output=True, text=True,
                       check=False)
    assert p.returncode == 2
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1 and "'n'" in p.stderr
    p = subprocess.run([str(SKYLOC), "antenna", "table", "--n", "16,x"], capture_output=True, text=True, check=False)
    assert p.returncode == 2
