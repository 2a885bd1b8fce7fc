"""``skyloc export``: output, --json keys, format from the suffix, bad input = one line / exit 2 / nothing written.

The command is registered on a test app here (cli/main.py gains the one ``export.register`` line
from the lead); errors are checked as cli/main.py turns them into exit 2: a SkylocError, one line.
"""

import json

import pytest
import typer
from typer.testing import CliRunner

from skyloc.cli import export as export_cli
from skyloc.exceptions import SkylocError
from skyloc.field import LocalFrame
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario

runner = CliRunner()
app = typer.Typer()


@app.callback()
def _root() -> None:
    """test root"""


export_cli.register(app, {})
SC = Scenario(Area(300, 200), Radio(r=150), Drone(h=15))
ORIGIN = "43.0502,12.4237,182.5"


@pytest.fixture(scope="module")
def plan_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("plans")
    files = {"omni": d / "omni.json", "dir": d / "dir.json"}
    plan_omni(SC, 0.3, 10.0).save(files["omni"])
    plan_dir(Scenario(Area(500, 500), Radio(r=150), Drone(h=15)), 0.3, 10.0).save(
        files["dir"]
    )  # 80 min
    return files


def _ok(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, (res.output, res.exception)
    return res


def _fails(args, word):
    res = runner.invoke(app, args)
    if res.exit_code == 2 and not isinstance(res.exception, SkylocError):
        # a choice-typed option (--format, --firmware) is refused by click while parsing; the command's
        # entry (cli.main.main) prints that usage error as one line (tests/test_cli_robustness.py)
        assert word in res.output, res.output
        return res.output
    assert isinstance(res.exception, SkylocError), (res.output, res.exception)
    msg = str(res.exception)
    assert word in msg and "\n" not in msg
    return msg


@pytest.mark.parametrize(
    "suffix,fmt",
    [
        (".plan", "qgc"),
        (".waypoints", "wpl"),
        (".kml", "kml"),
        (".geojson", "geojson"),
        (".csv", "csv"),
    ],
)
def test_export_prints_frame_file_time_and_verdict(tmp_path, plan_files, suffix, fmt):
    out = tmp_path / f"m{suffix}"
    res = _ok(["export", str(plan_files["omni"]), "--origin", ORIGIN, "-o", str(out)])
    assert out.is_file()
    text = res.stdout
    assert (
        "altitude frame: relative, 15.00 m relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT = 3)"
        in text
    )
    assert f"wrote {out} ({fmt}" in text and "flight time" in text and "battery OK" in text


def test_export_json_amsl_and_fence(tmp_path, plan_files):
    out = tmp_path / "m.plan"
    res = _ok(
        [
            "export",
            str(plan_files["dir"]),
            "--origin",
            ORIGIN,
            "--heading",
            "30",
            "--format",
            "qgc",
            "--altitude-frame",
            "amsl",
            "--firmware",
            "ardupilot",
            "--fence",
            "--hover",
            "3",
            "-o",
            str(out),
            "--json",
        ]
    )  # a DIR drone with one rotating antenna: 3 s per waypoint
    d = json.loads(res.stdout)
    for k in (
        "path",
        "format",
        "altitude_frame",
        "altitude_frame_code",
        "altitude_m",
        "flight_time_s",
        "battery_ok",
        "estimate",
        "n_items",
        "fence",
        "warnings",
        "roundtrip_max_m",
    ):
        assert k in d
    assert d["altitude_frame"] == "amsl" and d["altitude_frame_code"] == 0
    assert (
        d["altitude_m"] == pytest.approx(182.5 + 15) and d["fence"] and d["firmware"] == "ardupilot"
    )
    assert d["frame"]["heading_deg"] == 30.0 and d["path"] == str(out)
    assert d["battery_ok"] is False and d["estimate"]["hover_per_waypoint_s"] == 3.0
    doc = json.loads(out.read_text())
    assert doc["mission"]["firmwareType"] == 3 and doc["geoFence"]["polygons"]


def test_battery_warning_then_require_battery_exit(tmp_path, plan_files):
    out = tmp_path / "d.plan"  # a DIR drone with one rotating antenna hovers 3 s per waypoint
    res = _ok(["export", str(plan_files["dir"]), "--origin", ORIGIN, "--hover", "3", "-o", str(out)])
    assert "battery NOT ENOUGH" in res.stdout and "warning: battery" in res.stderr
    out2 = tmp_path / "d2.plan"
    _fails(
        [
            "export",
            str(plan_files["dir"]),
            "--origin",
            ORIGIN,
            "--hover",
            "3",
            "-o",
            str(out2),
            "--require-battery",
        ],
        "--require-battery",
    )
    assert not out2.exists()
    # an antenna-array DIR drone ranges on the fly: --hover 0 fits the battery
    res = _ok(
        [
            "export",
            str(plan_files["dir"]),
            "--origin",
            ORIGIN,
            "-o",
            str(out2),
            "--hover",
            "0",
            "--require-battery",
        ]
    )
    assert "battery OK" in res.stdout and out2.exists()


def test_flight_model_options(tmp_path, plan_files):
    out = tmp_path / "m.plan"
    slow = json.loads(
        _ok(
            [
                "export",
                str(plan_files["omni"]),
                "--origin",
                ORIGIN,
                "-o",
                str(out),
                "--json",
                "--speed",
                "3.5",
            ]
        ).stdout
    )
    fast = json.loads(
        _ok(
            ["export", str(plan_files["omni"]), "--origin", ORIGIN, "-o", str(out), "--json"]
        ).stdout
    )
    assert slow["flight_time_s"] > fast["flight_time_s"]
    assert json.loads(out.read_text())["mission"]["items"][1]["params"][1] == 7.0  # DO_CHANGE_SPEED
    short = json.loads(
        _ok(
            [
                "export",
                str(plan_files["omni"]),
                "--origin",
                ORIGIN,
                "-o",
                str(out),
                "--json",
                "--endurance",
                "300",
                "--reserve",
                "0.5",
            ]
        ).stdout
    )
    assert short["estimate"]["usable_endurance_s"] == 150.0 and not short["battery_ok"]


def test_plan_frame_used_when_no_origin(tmp_path):
    p = plan_omni(SC, 0.3, 10.0)
    frame = LocalFrame(43.0, 12.0, 100.0, 45.0)
    import dataclasses

    planned = dataclasses.replace(p, params={**p.params, "frame": frame.to_dict()})
    f = tmp_path / "p.json"
    planned.save(f)
    d = json.loads(_ok(["export", str(f), "-o", str(tmp_path / "m.kml"), "--json"]).stdout)
    assert d["frame"] == frame.to_dict()
    _fails(["export", str(f), "-o", str(tmp_path / "n.kml"), "--heading", "10"], "--heading 10")


@pytest.mark.parametrize(
    "args,word",
    [
        (["-o", "OUT.plan"], "--origin"),  # origin missing
        (["--origin", "43.05,12.42", "--altitude-frame", "amsl", "-o", "OUT.plan"], "ALT_AMSL"),
        (["--origin", "95,12", "-o", "OUT.plan"], "latitude 95"),
        (["--origin", "43,-190", "-o", "OUT.plan"], "longitude -190"),
        (["--origin", "north", "-o", "OUT.plan"], "LAT,LON"),
        (["--origin", ORIGIN, "-o", "OUT.gpx"], "suffix"),
        (["--origin", ORIGIN, "--format", "shp", "-o", "OUT.plan"], "--format"),
        (["--origin", ORIGIN, "--firmware", "inav", "-o", "OUT.plan"], "--firmware"),
        (["--origin", ORIGIN, "--fence", "-o", "OUT.csv"], "geofence"),
        (["--origin", ORIGIN, "--speed", "0", "-o", "OUT.plan"], "cruise_speed"),
    ],
)
def test_bad_input_one_line_nothing_written(tmp_path, plan_files, args, word):
    args = [a.replace("OUT", str(tmp_path / "out")) for a in args]
    _fails(["export", str(plan_files["omni"]), *args], word)
    assert not list(tmp_path.iterdir())


def test_not_a_skyloc_plan(tmp_path):
    qgc = tmp_path / "x.plan"
    qgc.write_text(json.dumps({"fileType": "Plan", "mission": {}}))
    _fails(
        ["export", str(qgc), "--origin", ORIGIN, "-o", str(tmp_path / "y.kml")], "Not a skyloc plan"
    )
    bad = tmp_path / "b.json"
    bad.write_text("{oops")
    _fails(
        ["export", str(bad), "--origin", ORIGIN, "-o", str(tmp_path / "y.kml")], "not valid JSON"
    )
    _fails(
        ["export", str(tmp_path / "none.json"), "--origin", ORIGIN, "-o", str(tmp_path / "y.kml")],
        "does not exist",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.json", "x.plan"]


def test_real_entry_point_exit_2_one_line(tmp_path, plan_files):
    """Through cli/main.py (which registers this module): one line on stderr, exit 2, no file."""
    import subprocess
    import sys

    out = tmp_path / "m.plan"
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "export", str(plan_files["omni"]),
                        "--origin", "43.05,12.42", "--altitude-frame", "amsl", "-o", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "ALT_AMSL" in p.stderr
    assert not out.exists()


def test_plan_splits_into_sorties_that_each_fit_the_battery(tmp_path):
    """``plan dir --battery-m`` splits the path; one mission file per sortie, each within the charge."""
    from skyloc.cli.main import app as main_app

    out = tmp_path / "p.json"
    res = runner.invoke(main_app, ["plan", "dir", "--area", "1000x1000", "--battery-m", "6000",
                                   "--export", str(tmp_path / "m.plan"), "--origin", ORIGIN,
                                   "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    payload = json.loads(out.read_text())
    sorties = payload["sorties"]["sorties"]
    assert len(sorties) > 1 and payload["battery_ok"] and not payload["single_charge_ok"]
    assert all(s["length_m"] <= 6000 + 1e-6 for s in sorties)
    files = payload["exports"]
    assert len(files) == len(sorties) and payload["export"] == files[0]
    for f in files:
        mission = json.loads(open(f["path"]).read())
        assert mission["fileType"] == "Plan" and mission["mission"]["items"]


def test_scan_plans_hold_their_guarantee_under_drone_position_error():
    """``--gamma-d/--gamma-h`` on scan planners: scans come closer (Eq. 3.7) and the check still passes."""
    from skyloc.cli.main import app as main_app

    d = {}
    for g in (["--gamma-d", "0", "--gamma-h", "0"], ["--gamma-d", "0.5", "--gamma-h", "0.2"]):
        res = runner.invoke(main_app, ["plan", "dir", "--area", "500x500", "--precision", "1.5", "--json", *g])
        assert res.exit_code == 0, res.output
        payload = json.loads(res.output)
        d[g[1]] = payload["inter_scan"]
        assert payload["guarantee"]["d_min"] > 0
        assert payload["check"]["ok"]
    assert d["0.5"] < d["0"]
    res = runner.invoke(main_app, ["plan", "dir", "--area", "500x500", "--precision", "1.0",
                                   "--gamma-d", "0.5", "--gamma-h", "0.2"])
    assert res.exit_code != 0
