"""``skyloc localize``: JSON and CSV output on the shipped example, bad rows (exit 2, listed), flags, --secure."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from skyloc.cli import localize as cli_localize
from skyloc.cli.main import main
from skyloc.localize.simlog import EXAMPLE, read_truth

EX = Path(__file__).resolve().parents[1] / "examples"
runner = CliRunner()


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    cli_localize.register(a, {})
    a.command("noop")(lambda: None)  # two commands: typer keeps the sub-command name
    return a


GAMMAS = ["--gamma-d", str(EXAMPLE["gamma_d"]), "--gamma-h", str(EXAMPLE["gamma_h"])]


def test_example_json_every_truth_within_its_bound(app, tmp_path):
    out = tmp_path / "pos.csv"
    res = runner.invoke(app, ["localize", str(EX / "range_log.csv"), *GAMMAS, "--json", "-o", str(out)])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert set(doc) >= {"nodes", "bad_rows"} and doc["bad_rows"] == []
    truth = read_truth(EX / "range_log_truth.csv")
    assert len(doc["nodes"]) == len(truth)
    for d in doc["nodes"]:
        assert {"node", "x", "y", "bound_m", "ranges_used", "outliers", "flags"} <= set(d)
        assert np.hypot(d["x"] - truth[d["node"]][0], d["y"] - truth[d["node"]][1]) <= d["bound_m"]
        assert d["triple"]["beta_min_deg"] > 0 and d["triple"]["eq39_m"] > 0
    assert sum(d["outliers"] for d in doc["nodes"]) > 0
    assert doc["summary"]["bounds_rechecked"] > 0
    head = out.read_text().splitlines()[0]
    assert head.startswith("node,x,y,bound_m,ranges,ranges_used,outliers,reason,flags")


def test_human_output(app):
    res = runner.invoke(app, ["localize", str(EX / "range_log.csv"), *GAMMAS])
    assert res.exit_code == 0, res.output
    assert "nodes localized, worst certified bound" in res.stdout


def test_precision_flags(app, tmp_path):
    res = runner.invoke(app, ["localize", str(EX / "range_log.csv"), *GAMMAS, "--precision", "0.81", "--json"])
    doc = json.loads(res.stdout)
    # eps_L = 0.81 m needs d >= 205 m at beta_min = 60 deg (Eqs. 3.6, 3.9): no triple of this small mission has it
    assert all("below_d_min" in d["flags"] and d["d_min_implied_m"] > d["triple"]["d_min_m"] for d in doc["nodes"])
    from skyloc.localize.simlog import write_example

    log = tmp_path / "l.csv"
    write_example(log, tmp_path / "t.csv", dict(gamma_d=0.0, gamma_h=0.0))
    for p in (0.21, 0.3):
        exact = ["--gamma-d", "0", "--gamma-h", "0", "--node-height-max", "0"]  # the world of this log
        nodes = json.loads(runner.invoke(app, ["localize", str(log), *exact, "--precision", str(p),
                                               "--json"]).stdout)["nodes"]
        assert all(("above_precision" in d["flags"]) == (d["bound_m"] > p) for d in nodes)
        assert all(("below_d_min" in d["flags"]) == (d["triple"]["d_min_m"] < d["d_min_implied_m"] - 1e-9)
                   for d in nodes)


def test_bad_rows_exit_2_with_their_list_then_skip(tmp_path, capsys):
    log = tmp_path / "log.csv"
    text = (EX / "range_log.csv").read_text().splitlines()
    text.insert(3, "oops,n1,0,0,10,20")
    text.insert(5, text[1])  # a duplicate of line 2
    log.write_text("\n".join(text) + "\n")
    with pytest.raises(SystemExit) as e:
        main(["localize", str(log), "--json"])
    assert e.value.code == 2
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["nodes"] == [] and [b["line"] for b in doc["bad_rows"]] == [4, 6]
    assert doc["bad_rows"][0]["reason"] == "time 'oops' is neither seconds nor an ISO 8601 timestamp"
    assert doc["bad_rows"][1]["reason"] == "duplicate of line 2"
    assert err.count("\n") == 1 and "2 bad rows" in err and "--skip-bad-rows" in err
    with pytest.raises(SystemExit) as e:
        main(["localize", str(log)])
    _, err = capsys.readouterr()
    assert "line 4: time 'oops'" in err and "line 6: duplicate of line 2" in err and e.value.code == 2
    main(["localize", str(log), "--skip-bad-rows", "--json", *GAMMAS])
    doc = json.loads(capsys.readouterr().out)
    assert doc["bad_rows_total"] == 2 and len(doc["nodes"]) == 8


@pytest.mark.parametrize("args, message", [
    (["--secure", "--node-height-max", "-1"], "node_height_max"),
    (["--precision", "0.2"], "--precision 0.2 m is not above 2 (eps_s + gamma_d)"),
    (["--origin", "95,12.61"], "latitude 95 is outside [-90, 90] degrees"),
    (["-o", "/nonexistent/p.csv"], "folder /nonexistent does not exist"),
])
def test_user_errors_are_one_line_exit_2(args, message, capsys):
    with pytest.raises(SystemExit) as e:
        main(["localize", str(EX / "range_log.csv"), *args])
    err = capsys.readouterr().err
    assert e.value.code == 2 and message in " ".join(err.split()) and err.count("\n") == 1


def test_secure_verdict(app, tmp_path):
    """Surrounded nodes are accepted by verifiable multilateration; a node ranged from one side only
    (as an OMNI flight leaves it, the drone going away) lies outside every verifiable triangle."""
    from skyloc.localize import write_range_log

    rng = np.random.default_rng(1)
    rows = []
    for name, (px, py), arc in (("a", (0, 0), 2 * np.pi), ("b", (100, 50), 2 * np.pi), ("c", (300, 0), np.pi / 2)):
        for t in np.linspace(0, arc, 7)[:-1] if arc > 3 else np.linspace(0, arc, 6):
            wx, wy = px + 40 * np.cos(t), py + 40 * np.sin(t)
            rows.append((name, wx, wy, np.hypot(40, 15) + rng.uniform(-0.1, 0.1)))
    name, wx, wy, s = zip(*rows)
    log = tmp_path / "l.csv"
    write_range_log(log, np.arange(len(s)), name, wx, wy, np.full(len(s), 15.0), s)
    # the thesis's setting: ground nodes, an exact drone
    ground = ["--node-height-max", "0", "--distance-reduction", "0", "--gamma-d", "0", "--gamma-h", "0"]
    res = runner.invoke(app, ["localize", str(log), "--secure", "--error-bound", "1.0", *ground, "--json"])
    assert res.exit_code == 0, res.output
    nodes = {d["node"]: d for d in json.loads(res.stdout)["nodes"]}
    v = {k: d["secure"] for k, d in nodes.items()}
    assert v["a"]["accepted"] and v["b"]["accepted"] and v["a"]["bound_m"] <= 1.0
    assert not v["c"]["accepted"]
    # issue 24: an accepted node is printed at the centre its verdict certifies, the least squares beside it
    assert nodes["a"]["position"] == "secure_centre" and "least_squares" in nodes["a"]
    assert nodes["c"]["position"] == "least_squares" and "least_squares" not in nodes["c"]
    assert math.hypot(nodes["a"]["x"], nodes["a"]["y"]) <= v["a"]["bound_m"]  # the truth is (0, 0)
    csv_out = tmp_path / "pos.csv"
    runner.invoke(app, ["localize", str(log), "--secure", "--error-bound", "1.0", *ground, "-o", str(csv_out)])
    import csv

    rows = {r["node"]: r for r in csv.DictReader(csv_out.open())}
    assert rows["a"]["position"] == "secure_centre"
    assert float(rows["a"]["x"]) == pytest.approx(nodes["a"]["x"], abs=1e-6)
    assert float(rows["a"]["secure_bound_m"]) == pytest.approx(v["a"]["bound_m"], abs=1e-6)
    # the field threat model (antennas up to 2 m, PHY gain 0.3 m) certifies a larger bound: a 1 m
    # tolerance no longer accepts, whereas 5 m does
    field = runner.invoke(app, ["localize", str(log), "--secure", "--error-bound", "1.0", "--json"])
    f = {d["node"]: d["secure"] for d in json.loads(field.stdout)["nodes"]}
    assert f["a"]["bound_m"] > v["a"]["bound_m"] and not f["a"]["accepted"]
    wide = runner.invoke(app, ["localize", str(log), "--secure", "--error-bound", "5.0", "--json"])
    assert {d["node"]: d["secure"] for d in json.loads(wide.stdout)["nodes"]}["a"]["accepted"]


def test_wgs84_log_gives_the_local_positions_and_lat_lon(app, tmp_path):
    from skyloc.field.geodesy import LocalFrame

    frame = LocalFrame(43.0921, 12.3884, None, heading_deg=90.0)
    lines = (EX / "range_log.csv").read_text().splitlines()
    out = ["time,node,lat,lon,alt,range"]
    for ln in lines[1:]:
        t, n, x, y, z, r = ln.split(",")
        (la,), (lo,) = frame.to_wgs84([[float(x), float(y)]])
        out.append(f"{t},{n},{la:.10f},{lo:.10f},{z},{r}")
    w = tmp_path / "w.csv"
    w.write_text("\n".join(out) + "\n")
    a = json.loads(runner.invoke(app, ["localize", str(EX / "range_log.csv"), *GAMMAS, "--json"]).stdout)["nodes"]
    r = runner.invoke(app, ["localize", str(w), *GAMMAS, "--origin", "43.0921,12.3884", "--json"])
    assert r.exit_code == 0, r.output
    b = json.loads(r.stdout)["nodes"]
    for u, v in zip(a, b):
        assert u["node"] == v["node"] and abs(u["x"] - v["x"]) < 1e-3 and abs(u["bound_m"] - v["bound_m"]) < 1e-3
        assert -90 <= v["lat"] <= 90 and "lat" not in u


def test_json_states_the_field_model_and_the_help_states_it(app):
    """Issue 24: safe field defaults (gamma_d = gamma_h = 1 m, antennas up to 2 m), stated as ``assumptions``."""
    res = runner.invoke(app, ["localize", str(EX / "range_log.csv"), "--json"])
    assert res.exit_code == 0, res.output
    a = json.loads(res.stdout)["assumptions"]
    assert a["error_model"] == "field"
    assert a["parameters"] == {"eps_s": 0.1, "gamma_d": 1.0, "gamma_h": 1.0, "node_height_max": 2.0, "tolerate": 1}
    assert any("antenna" in w for w in a["world"]) and "bound_m" in a["guarantee"]
    sec = json.loads(runner.invoke(app, ["localize", str(EX / "range_log.csv"), "--secure", "--json"]).stdout)
    assert sec["assumptions"]["secure"]["threat_model"] == "field"
    assert sec["assumptions"]["secure"]["error_bound_m"] == 5.0
    helptext = runner.invoke(app, ["localize", "--help"], terminal_width=200).stdout
    assert "--node-height-max" in helptext and "field model" in helptext


def test_eps_s_zero_is_refused_in_one_line(capsys):
    """Issue 23: ``--eps-s 0`` is a user mistake (exit 2, one line), not a run that localizes nothing."""
    with pytest.raises(SystemExit) as e:
        main(["localize", str(EX / "range_log.csv"), "--eps-s", "0"])
    _, err = capsys.readouterr()
    assert e.value.code == 2 and err.count("\n") == 1 and "--eps-s must be > 0" in err


def test_no_node_localized_exits_2_after_writing_its_outputs(tmp_path, capsys):
    """Issue 23: when no node could be localized the outputs are written and the exit code is 2."""
    from skyloc.localize import write_range_log

    log = tmp_path / "few.csv"
    write_range_log(log, [0, 1, 2, 3], ["a", "a", "b", "b"], [0, 10, 0, 10], [0, 0, 5, 5], [15] * 4, [20] * 4)
    out = tmp_path / "pos.csv"
    with pytest.raises(SystemExit) as e:
        main(["localize", str(log), "--json", "-o", str(out)])
    o, err = capsys.readouterr()
    assert e.value.code == 2
    doc = json.loads(o)
    assert doc["summary"]["localized"] == 0 and len(doc["nodes"]) == 2
    assert out.read_text().count("\n") == 3  # header + 2 nodes
    lines = err.strip().splitlines()  # "wrote pos.csv" (may wrap on a narrow console), then the one error line
    assert lines[0].startswith("wrote") and "no node could be localized" in lines[-1]
    assert sum(ln.startswith("error:") for ln in lines) == 1 and lines[-1].startswith("error:")
    with pytest.raises(SystemExit) as e:
        main(["localize", str(log)])
    o, err = capsys.readouterr()
    assert e.value.code == 2 and "0/2 nodes localized" in o and "no node could be localized" in err
