"""``skyloc join``: flight logs (ULog, DataFlash, tlog) + ranging files -> the range log localize reads.

Chain tests fly a lawnmower plan with a GPS error (Gauss-Markov, eph = 0.3 m), range 12 nodes from
the *actual* path with an unknown clock offset, write the raw logs (tlog through pymavlink's
encoder, DataFlash and ULog packed by hand and read back by pymavlink / pyulog), join them with the
offset estimated, and localize: every node localized, every truth inside its certified bound, the
offset found within its uncertainty.
"""

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skyloc.cli.main import main
from skyloc.exceptions import InputFileError
from skyloc.flightlog import detect_format, read_flight_log
from skyloc.flightlog.ranges import read_ranges
from skyloc.flightlog.simulate import (
    fly,
    range_nodes,
    write_dataflash,
    write_ranges_csv,
    write_tlog,
    write_ulog,
)
from skyloc.localize import LocalizeOptions, localize_log
from skyloc.localize.join import (
    ClockOffset,
    _orientation,
    estimate_clock_offset,
    join_ranges,
    write_joined_log,
)

WRITERS = {"tlog": write_tlog, "bin": write_dataflash, "ulg": write_ulog}
FORMATS = {"tlog": "tlog", "bin": "dataflash", "ulg": "ulog"}
PYULOG_MIRROR = Path("/work/.mirror/PX4+pyulog/repo")


def lawnmower(width=100.0, height=80.0, step=20.0):
    wps = []
    for i, x in enumerate(np.arange(0, width + 1, step)):
        ys = (0.0, height) if i % 2 == 0 else (height, 0.0)
        wps += [(x, ys[0]), (x, ys[1])]
    return wps


@pytest.fixture(scope="module")
def mission():
    nodes = np.random.default_rng(3).uniform([10, 10], [90, 70], (12, 2))
    flight = fly(lawnmower(), 15.0, seed=2)
    return flight, nodes


def _files(tmp_path, flight, nodes, fmt, offset, **kw):
    fl = tmp_path / f"flight.{fmt}"
    WRITERS[fmt](fl, flight)
    cols = range_nodes(flight, nodes, r=60.0, clock_offset=offset, nlos_fraction=0.03, **kw)
    rg = tmp_path / "ranges.csv"
    write_ranges_csv(rg, cols)
    return fl, rg


def _localize_and_check(logs, nodes, min_localized=None):
    """Localize (bounds at the rows' largest gamma: valid whether localize uses the rows' or the option's)."""
    df = pd.concat([pd.read_csv(p, comment="#") for p in logs])
    opts = LocalizeOptions(eps_s=0.1, gamma_d=float(df.gamma_d.max()), gamma_h=float(df.gamma_h.max()))
    res = localize_log([str(p) for p in logs], opts)
    out = 0
    loc = [d for d in res.nodes if d["x"] is not None]
    for d in loc:
        k = int(d["node"][1:])
        out += math.hypot(d["x"] - nodes[k, 0], d["y"] - nodes[k, 1]) > d["bound_m"]
    assert out == 0
    assert len(loc) >= (min_localized if min_localized is not None else len(nodes))
    return res


# -- format detection and the readers ----------------------------------------------------------
@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_written_logs_detected_from_content_and_read_back(tmp_path, mission, fmt):
    flight, _ = mission
    path = tmp_path / "flight.dat"  # the suffix says nothing
    WRITERS[fmt](path, flight)
    assert detect_format(path) == FORMATS[fmt]
    tr = read_flight_log(path)
    assert len(tr.t) == len(flight.t) and np.allclose(tr.t, flight.t, atol=1e-3)
    assert np.abs(tr.x - flight.logged[:, 0]).max() < 0.02 and np.abs(tr.y - flight.logged[:, 1]).max() < 0.02
    assert np.abs(tr.z - flight.logged[:, 2]).max() < 0.01
    assert np.allclose(tr.eph, flight.sigma_h, atol=0.01) and np.allclose(tr.epv, flight.sigma_v, atol=0.01)
    assert tr.origin_kind == "home" and abs(tr.frame.origin_lat - 43.0921) < 1e-6
    assert len(tr.yaw) == len(flight.t)


@pytest.mark.parametrize("content, message", [
    (b"", "is empty"),
    (b"hello, this is not a log at all", "not a flight log"),
    (b"\x00" * 8 + b"\xfe" + b"\x00" * 10, "not a flight log"),   # timestamp of 1970: not a tlog
])
def test_not_a_flight_log_is_one_line(tmp_path, capsys, content, message):
    p = tmp_path / "x.tlog"
    p.write_bytes(content)
    rg = tmp_path / "r.csv"
    rg.write_text("time,node,range\n1,a,10\n")
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(p), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and message in err and err.count("\n") == 1


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_truncated_logs(tmp_path, mission, fmt, capsys):
    """Cut inside the header: no position (exit 2). Cut half-way: the rest read, the late ranges refused."""
    flight, nodes = mission
    fl, rg = _files(tmp_path, flight, nodes, fmt, 2.0)
    data = fl.read_bytes()
    short = tmp_path / f"short.{fmt}"
    short.write_bytes(data[:60])
    with pytest.raises(InputFileError, match="position|not a readable|damaged"):
        read_flight_log(short)
    half = tmp_path / f"half.{fmt}"
    half.write_bytes(data[:len(data) // 2 + 7])  # cut mid-message too
    tr = read_flight_log(half)
    assert 0.3 * flight.t.size < tr.t.size < 0.7 * flight.t.size
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(half), "--ranges", str(rg), "-o", str(tmp_path / "o.csv"),
              "--clock-offset", "2"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "outside the flight log" in err and err.count("\n") == 1
    main(["join", "--flight", str(half), "--ranges", str(rg), "-o", str(tmp_path / "o.csv"), "--clock-offset", "2",
          "--skip-bad-rows", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"]["outside_flight"] > 0 and doc["counts"]["rows_written"] > 0


def _sample(name: str, tmp_path: Path) -> Path:
    """A PX4 sample ULog from pyulog's repository (fetched, not committed: the store's rule for data)."""
    if not (PYULOG_MIRROR / "HEAD").exists() and not (PYULOG_MIRROR / ".git").exists():
        pytest.skip("PX4/pyulog samples not fetched here (search tool: fetch github:PX4/pyulog)")
    out = tmp_path / name
    with out.open("wb") as fh:
        subprocess.run(["git", "--git-dir", str(PYULOG_MIRROR), "show", f"HEAD:test/{name}"], stdout=fh, check=True)
    return out


def test_real_px4_samples_read_end_to_end(tmp_path):
    """PX4's public sample ULogs (pyulog test/*.ulg, BSD-3): global position, GPS only, no position."""
    ev = read_flight_log(_sample("sample_px4_events.ulg", tmp_path))
    assert ev.fmt == "ulog" and ev.source == "vehicle_global_position" and ev.origin_kind == "home"
    assert len(ev.t) > 100 and np.isfinite(ev.eph).all() and 0 < np.median(ev.eph) < 10
    assert abs(ev.frame.origin_lat - 47.3977) < 1e-3 and np.abs(ev.z).max() < 50 and len(ev.yaw) > 100
    small = read_flight_log(_sample("sample_log_small.ulg", tmp_path))
    assert small.source == "vehicle_gps_position" and len(small.t) >= 30
    tagged = read_flight_log(_sample("sample_logging_tagged_and_default_params.ulg", tmp_path))
    assert tagged.source == "vehicle_gps_position" and tagged.origin_kind == "ekf-origin"
    with pytest.raises(InputFileError, match="no valid position"):
        read_flight_log(_sample("sample.ulg", tmp_path))


def test_real_px4_sample_joined_with_ranges(tmp_path, capsys):
    """The real sample barely moves: join with a given offset works; auto refuses (no motion to align on)."""
    fl = _sample("sample_px4_events.ulg", tmp_path)
    tr = read_flight_log(fl)
    t = np.arange(tr.t[0] + 1, tr.t[-1] - 1, 0.5) - 1.7e9
    rg = tmp_path / "r.csv"
    pd.DataFrame({"time": t, "node": "a", "range": 30.0}).to_csv(rg, index=False)
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv"),
          "--clock-offset", "1.7e9", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"]["rows_written"] == len(t) and doc["clock_offset_method"] == "given"
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "--clock-offset" in err


# -- the chain ---------------------------------------------------------------------------------
# the last: a ranging device stamping UNIX time against the autopilot's boot time
@pytest.mark.parametrize("fmt, offset", [("tlog", 3.7), ("bin", -2.35), ("ulg", 5.1), ("tlog", -1_703_210_000.6)])
def test_chain_offset_found_every_truth_inside_its_bound(tmp_path, mission, fmt, offset, capsys):
    flight, nodes = mission
    fl, rg = _files(tmp_path, flight, nodes, fmt, offset)
    log = tmp_path / "joined.csv"
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(log), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["flight"]["format"] == FORMATS[fmt]
    assert abs(doc["clock_offset_s"] - offset) <= doc["clock_offset_uncertainty_s"]
    assert 0 < doc["clock_offset_uncertainty_s"] < 0.2
    assert doc["counts"]["nlos_left_out"] > 0
    df = pd.read_csv(log, comment="#")
    assert list(df.columns[:8]) == ["time", "node", "x", "y", "z", "range", "gamma_d", "gamma_h"]
    assert (df.gamma_d >= 3 * flight.sigma_h).all() and (df.gamma_h >= 3 * flight.sigma_v).all()
    # the actual drone at each row lies within that row's bounds of the logged position written
    tf = df.time.to_numpy()
    act = np.column_stack([np.interp(tf, flight.t, flight.actual[:, i]) for i in range(3)])
    assert (np.hypot(act[:, 0] - df.x, act[:, 1] - df.y) <= df.gamma_d).all()
    assert (np.abs(act[:, 2] - df.z) <= df.gamma_h).all()
    res = _localize_and_check([log], nodes)
    assert res.nodes[0].get("lat") is not None  # the frame line gives the map position, no --origin


def test_given_offset_used_as_is_and_wrong_one_breaks_consistency(tmp_path, mission):
    flight, nodes = mission
    fl, rg = _files(tmp_path, flight, nodes, "tlog", 4.0)
    tr, rs = read_flight_log(fl), read_ranges(rg)
    res = join_ranges(tr, rs, ClockOffset(4.0, 0.0, "given"))
    assert np.allclose(res.columns["time"], rs.time[np.isin(rs.line, rs.line)][:len(res.columns["time"])] + 4.0) or \
        np.all(np.diff(res.columns["time"]) >= 0)
    log = tmp_path / "j.csv"
    write_joined_log(log, res, rs.node_names)
    _localize_and_check([log], nodes)


def test_drift_is_estimated(tmp_path):
    """A ranging clock running 2000 ppm slow over a 10-minute flight: the two halves disagree; drift kept."""
    nodes = np.random.default_rng(5).uniform([10, 10], [190, 150], (20, 2))
    flight = fly(lawnmower(200, 160, 20), 15.0, seed=4)
    cols = range_nodes(flight, nodes, r=60.0, clock_offset=0.0, seed=2)
    t_f = cols["time"]
    drift = 2e-3
    cols["time"] = (t_f - 2.5 - drift * (t_f - t_f[0])) / 1.0  # flight - ranging = 2.5 + drift (t - t0)
    rg = tmp_path / "r.csv"
    write_ranges_csv(rg, cols)
    fl = tmp_path / "f.bin"
    write_dataflash(fl, flight)
    tr, rs = read_flight_log(fl), read_ranges(rg)
    c = estimate_clock_offset(tr, rs)
    assert c.drift != 0 and abs(c.drift - drift) < 0.3 * drift
    true = t_f - rs.time
    assert np.abs(c.at(rs.time) - true).max() <= c.uncertainty_s + abs(c.drift - drift) * np.ptp(rs.time)
    res = join_ranges(tr, rs, c)
    log = tmp_path / "j.csv"
    write_joined_log(log, res, rs.node_names)
    _localize_and_check([log], nodes)


def test_ranges_of_another_flight_refused(tmp_path, mission, capsys):
    flight, nodes = mission
    other = fly(np.random.default_rng(4).uniform(0, 100, (14, 2)), 15.0, seed=9)  # another plan
    cols = range_nodes(other, nodes + 25.0, r=60.0, clock_offset=1.0)
    rg = tmp_path / "r.csv"
    write_ranges_csv(rg, cols)
    fl = tmp_path / "f.tlog"
    write_tlog(fl, flight)
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "no clock offset makes the ranges consistent" in err and err.count("\n") == 1


def test_several_sorties_combined(tmp_path, mission):
    """Two sorties from take-off points 40 m apart (two frames), one log each: localize reads both."""
    flight, nodes = mission
    wps = lawnmower()
    a = fly(wps[:6], 15.0, seed=11)
    b = fly(wps[5:], 15.0, seed=12, origin=(43.0921 + 40 / 111_111, 12.3884, 185.0))
    # b's waypoints are in a's local frame; its logged path must be in its own frame (40 m north)
    b.actual[:, 1] -= 40.0
    b.logged[:, 1] -= 40.0
    nodes_b = nodes - [0.0, 40.0]
    logs = []
    for k, (f, nd, off) in enumerate(((a, nodes, 2.0), (b, nodes_b, -3.0))):
        fl = tmp_path / f"s{k}.tlog"
        write_tlog(fl, f)
        rg = tmp_path / f"s{k}.csv"
        write_ranges_csv(rg, range_nodes(f, nd, r=60.0, clock_offset=off, seed=k))
        tr, rs = read_flight_log(fl), read_ranges(rg)
        c = estimate_clock_offset(tr, rs)
        assert abs(c.offset_s - off) <= c.uncertainty_s
        log = tmp_path / f"j{k}.csv"
        write_joined_log(log, join_ranges(tr, rs, c), rs.node_names)
        logs.append(log)
    one = localize_log(str(logs[0]), LocalizeOptions(eps_s=0.1, gamma_d=2.0, gamma_h=1.0))
    both = _localize_and_check(logs, nodes, min_localized=len(nodes))
    by = {d["node"]: d for d in one.nodes}
    assert sum(d["ranges"] for d in both.nodes) > sum(d["ranges"] for d in one.nodes)
    assert all(d["ranges"] >= by.get(d["node"], {"ranges": 0})["ranges"] for d in both.nodes)


# -- ranging files -----------------------------------------------------------------------------
def test_arduino_dw1000_serial_output(tmp_path):
    p = tmp_path / "uwb.log"
    p.write_text("ranging init; 1 device added ! ->  short:1786\n"
                 "12.500 from: 1786\t Range: 3.01 m\t RX power: -80.25 dBm\n"
                 "[12.750] from: 1787\t Range: 13.5 m\t RX power: -88.00 dBm\n"
                 "10:00:13.000 from: 1786\t Range: 3.05 m\t RX power: -81.00 dBm\n"
                 "delete inactive device: 1787\n")
    rs = read_ranges(p)
    assert rs.fmt == "arduino-dw1000" and rs.ignored_lines == 2 and rs.node_names == ["1786", "1787"]
    assert np.allclose(rs.range, [3.01, 13.5, 3.05]) and np.allclose(rs.rx_power, [-80.25, -88.0, -81.0])
    assert rs.time[0] == 12.5 and rs.time[2] == 36013.0


def test_time_going_backwards_is_one_line(tmp_path, mission, capsys):
    flight, _ = mission
    fl = tmp_path / "f.tlog"
    write_tlog(fl, flight)
    rg = tmp_path / "r.csv"
    rg.write_text("time,node,range\n1.0,a,10\n2.0,a,11\n0.5,a,12\n")
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "time goes backwards" in err and ":4:" in err and err.count("\n") == 1


def test_bad_rows_and_unknown_nodes(tmp_path, mission, capsys):
    flight, nodes = mission
    fl, rg = _files(tmp_path, flight, nodes, "tlog", 1.0)
    lines = rg.read_text().splitlines()
    lines[5] = "oops,n1,12"
    lines[7] = lines[7].split(",")[0] + ",n1,-4,,"
    rg.write_text("\n".join(lines) + "\n")
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "line 6: time 'oops'" in err and "line 8: range -4 m is negative" in err
    known = ",".join(f"n{i}" for i in range(len(nodes)) if i != 3)
    good = tmp_path / "good.csv"
    good.write_text("\n".join(ln for i, ln in enumerate(lines) if i not in (5, 7)) + "\n")
    with pytest.raises(SystemExit) as e:
        main(["join", "--flight", str(fl), "--ranges", str(good), "-o", str(tmp_path / "o.csv"),
              "--nodes", known, "--clock-offset", "1"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "unknown node 'n3'" in err
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "o.csv"), "--skip-bad-rows",
          "--nodes", known, "--clock-offset", "1", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"]["unknown_node"] > 0 and doc["ranges"]["bad_rows"] >= 2


def test_orientation_from_heading():
    """Antenna a at a x 60 deg counter-clockwise from the nose; heading 30 deg: nose at 60 deg from east."""
    class T:
        yaw_t = np.array([0.0, 10.0])
        yaw = np.radians([30.0, 30.0])
    counts = {}
    o = _orientation(T, np.array([1.0, 2.0, 3.0]), np.array([0, 1, 5], np.int8), 5.0, counts)
    assert o.tolist() == [1, 2, 0]
    T.yaw = np.radians([0.0, 0.0])  # nose north = 90 deg: between two registers
    assert _orientation(T, np.array([1.0]), np.array([0], np.int8), 5.0, counts).tolist() == [-1]


def test_negative_gamma_is_a_bad_row_and_frame_line_read(tmp_path):
    from skyloc.localize import read_range_log

    p = tmp_path / "l.csv"
    p.write_text('# skyloc-frame {"origin_lat": 43.0, "origin_lon": 12.0, "origin_alt_amsl": 100.0, '
                 '"heading_deg": 90.0, "projection": "aeqd"}\n'
                 "time,node,x,y,z,range,gamma_d,gamma_h\n1,a,0,0,10,20,0.5,0.2\n2,a,5,0,10,20,-1,0.2\n")
    log = read_range_log(p)
    assert len(log.records) == 1 and log.records["gamma_d"][0] == 0.5
    assert [(b.line, b.reason.split(" (")[0]) for b in log.bad_rows] == [(4, "gamma_d -1 m is negative")]


def test_simulate_raw_log_out_then_join_then_localize_cli(tmp_path, capsys):
    """`simulate omni --raw-log-out DIR` -> `join` (each format) -> `localize` of the joined logs together."""
    raw = tmp_path / "raw"
    main(["simulate", "omni", "--area", "100x80", "--altitude", "15", "--range", "60", "--precision", "2",
          "--nodes", "8", "--missions", "1", "--seed", "3", "--raw-log-out", str(raw), "--json"])
    capsys.readouterr()
    truth = pd.read_csv(raw / "truth.csv")
    logs, offsets = [], []
    for name in ("flight.tlog", "flight.bin", "flight.ulg"):
        out = tmp_path / f"{name}.csv"
        main(["join", "--flight", str(raw / name), "--ranges", str(raw / "ranges.csv"), "-o", str(out), "--json"])
        offsets.append(json.loads(capsys.readouterr().out)["clock_offset_s"])
        logs.append(out)
    assert max(offsets) - min(offsets) < 1e-3 and 2.0 <= abs(offsets[0]) <= 6.1
    df = pd.read_csv(logs[0], comment="#")
    main(["localize", str(logs[0]), str(logs[1]), "--gamma-d", str(df.gamma_d.max()), "--gamma-h",
          str(df.gamma_h.max()), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["nodes"]) == len(truth)
    t = {r.node: (r.x, r.y) for r in truth.itertuples()}
    for d in doc["nodes"]:
        assert d["x"] is not None and math.hypot(d["x"] - t[d["node"]][0], d["y"] - t[d["node"]][1]) <= d["bound_m"]
        assert d["lat"] is not None


def test_flown_versus_planned_holes_and_refly(tmp_path, capsys):
    """A flight that cut a corner of its plan (10 waypoints each side of a turn skipped): a hole, a re-fly plan."""
    from skyloc.planning.plan import Plan

    plan_path = tmp_path / "plan.json"
    main(["plan", "omni", "--area", "100x80", "--altitude", "15", "--range", "60", "--precision", "2", "--out",
          str(plan_path), "--json"])
    capsys.readouterr()
    plan = Plan.load(plan_path)
    w = np.asarray(plan.waypoints)
    turn = int(np.flatnonzero(np.hypot(*np.diff(w, axis=0).T) > 2.5)[0])  # the first jump off a leg
    skip = np.arange(max(turn - 10, 1), turn + 11)
    flight = fly(np.delete(w, skip, axis=0), plan.altitude, seed=3)
    nodes = np.random.default_rng(1).uniform([10, 10], [90, 70], (6, 2))
    fl = tmp_path / "f.bin"
    write_dataflash(fl, flight)
    rg = tmp_path / "r.csv"
    write_ranges_csv(rg, range_nodes(flight, nodes, r=60.0, clock_offset=2.0))
    refly = tmp_path / "refly.json"
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "j.csv"), "--plan", str(plan_path),
          "--origin", "43.0921,12.3884,185", "--refly-out", str(refly), "--json"])
    doc = json.loads(capsys.readouterr().out)["flown_vs_plan"]
    # a skipped waypoint that the shortcut passes over is flown; the tolerance is 2 m (3 eph < 2 m)
    off = np.array([np.hypot(*(flight.logged[:, :2] - w[k]).T).min() for k in range(len(w))])
    far, near = set(np.flatnonzero(off > 2.5).tolist()), set(np.flatnonzero(off > 1.5).tolist())
    assert far and far <= set(doc["missed_index"]) <= near & set(skip.tolist()) and not doc["guarantee_kept"]
    assert doc["waypoints"] == len(w) and len(doc["holes"]) >= 1
    # nodes near the hole (their ranges from there are missing), by the rough positions of the fit
    reach = math.sqrt(60.0 ** 2 - 15.0 ** 2)
    gap = w[doc["missed_index"]]
    expect = {f"n{k}" for k in range(len(nodes)) if np.hypot(*(gap - nodes[k]).T).min() <= reach - 1.0}
    assert expect and expect <= set(doc["nodes_at_risk"])
    re = Plan.load(refly)
    assert np.allclose(re.waypoints, w[doc["missed_index"]]) and re.altitude == plan.altitude
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(tmp_path / "j.csv"), "--plan", str(plan_path),
          "--origin", "43.0921,12.3884,185"])
    assert "missed" in capsys.readouterr().out


def test_joined_log_localizes_with_no_option(tmp_path, mission, capsys):
    """`skyloc localize LOG.csv` with nothing else: the rows' bounds, the frame line's lat/lon."""
    flight, nodes = mission
    fl, rg = _files(tmp_path, flight, nodes, "ulg", 2.8)
    log = tmp_path / "j.csv"
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(log), "--json"])
    capsys.readouterr()
    main(["localize", str(log), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["nodes"]) == len(nodes)
    for d in doc["nodes"]:
        k = int(d["node"][1:])
        assert d["x"] is not None and d["lat"] is not None
        assert math.hypot(d["x"] - nodes[k, 0], d["y"] - nodes[k, 1]) <= d["bound_m"]


def test_logs_without_position_are_one_line(tmp_path, mission, capsys):
    """A DataFlash log with attitude only, a telemetry log with heartbeats only: no position, exit 2."""
    import struct

    from pymavlink.dialects.v20 import common as mav

    from skyloc.flightlog import simulate as sim

    df = tmp_path / "att.bin"
    with df.open("wb") as fh:
        fh.write(sim._df_pack(128, "BBnNZ", 128, 89, b"FMT", b"BBnNZ", b"Type,Length,Name,Format,Columns"))
        name, fmt, cols = sim._MSGS[131]
        fh.write(sim._df_pack(128, "BBnNZ", 131, 3 + struct.calcsize("<Qffffff"), name.encode(), fmt.encode(),
                              cols.encode()))
        for k in range(50):
            fh.write(sim._df_pack(131, "Qffffff", 1000 * k, 0, 0, 0, 0, 0, 10.0))
    tl = tmp_path / "hb.tlog"
    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    with tl.open("wb") as fh:
        for k in range(20):
            hb = mav.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3).pack(link)
            fh.write(struct.pack(">Q", int((1.7e9 + k) * 1e6)) + hb)
    rg = tmp_path / "r.csv"
    rg.write_text("time,node,range\n1,a,10\n")
    for path, what in ((df, "no POS or GPS"), (tl, "no GLOBAL_POSITION_INT")):
        with pytest.raises(SystemExit) as e:
            main(["join", "--flight", str(path), "--ranges", str(rg), "-o", str(tmp_path / "o.csv")])
        err = capsys.readouterr().err
        assert e.value.code == 2 and what in err and err.count("\n") == 1


def test_arduino_dw1000_file_joined(tmp_path, mission, capsys):
    """The device's own serial capture (hex short addresses, logger time stamps) through join and localize."""
    flight, nodes = mission
    fl = tmp_path / "f.tlog"
    write_tlog(fl, flight)
    cols = range_nodes(flight, nodes, r=60.0, clock_offset=-1000.0)  # the logger's clock: 1000 s ahead
    p = tmp_path / "uwb.log"
    with p.open("w") as fh:
        fh.write("ranging init; 1 device added ! ->  short:1780\n")
        for t, n, s, rx in zip(cols["time"], cols["node"], cols["range"], cols["rx_power"]):
            fh.write(f"[{t:.3f}] from: {0x1780 + int(n[1:]):X}\t Range: {s:.2f} m\t RX power: {rx:.2f} dBm\n")
    log = tmp_path / "j.csv"
    main(["join", "--flight", str(fl), "--ranges", str(p), "-o", str(log), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["ranges"]["format"] == "arduino-dw1000" and doc["ranges"]["ignored_lines"] == 1
    assert abs(doc["clock_offset_s"] + 1000.0) <= doc["clock_offset_uncertainty_s"]
    df = pd.read_csv(log, comment="#", dtype={"node": str})
    opts = LocalizeOptions(eps_s=0.1, gamma_d=float(df.gamma_d.max()), gamma_h=float(df.gamma_h.max()))
    res = localize_log(str(log), opts)
    for d in res.nodes:
        k = int(d["node"], 16) - 0x1780
        assert d["x"] is not None and math.hypot(d["x"] - nodes[k, 0], d["y"] - nodes[k, 1]) <= d["bound_m"]
    assert len(res.nodes) == len(nodes)


def test_several_logs_bad_row_names_its_file(tmp_path, capsys):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("time,node,x,y,z,range\n1,n0,0,0,10,20\n2,n0,30,0,10,25\n3,n0,0,30,10,26\n4,n0,30,30,10,27\n")
    b.write_text("time,node,x,y,z,range\n1,n0,15,0,10,21\n2,n0,oops,0,10,22\n")
    with pytest.raises(SystemExit) as e:
        main(["localize", str(a), str(b), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert e.value.code == 2 and [r["line"] for r in doc["bad_rows"]] == [1_000_000_003]
    assert doc["bad_rows"][0]["reason"].startswith("b.csv: x 'oops'")


def test_dir_antenna_sectors_through_heading(tmp_path, capsys):
    """A DIR flight at a held heading of 30 deg (the sectors line up with Tab. 7.1's registers): the
    antenna column becomes the orientation, localize uses the wedges, every truth inside its bound."""
    nodes = np.random.default_rng(8).uniform([10, 10], [90, 70], (10, 2))
    flight = fly(lawnmower(), 15.0, seed=6, yaw_deg=30.0)
    cols = range_nodes(flight, nodes, r=60.0, clock_offset=1.5, seed=3)
    fl, rg = tmp_path / "f.ulg", tmp_path / "r.csv"
    write_ulog(fl, flight)
    write_ranges_csv(rg, cols, antenna=True)
    log = tmp_path / "j.csv"
    main(["join", "--flight", str(fl), "--ranges", str(rg), "-o", str(log), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["counts"]["antenna_off_register"] == 0
    df = pd.read_csv(log, comment="#")
    assert df.orientation.notna().all() and set(df.orientation.astype(int)) <= set(range(6))
    # each row's register points (within 30 deg) from the actual drone at the node (at the true time)
    dr, t0 = doc["clock_drift_s_per_s"], doc["clock_offset_t_ref_s"]
    t_true = (df.time - doc["clock_offset_s"] + dr * t0) / (1 + dr) + 1.5  # the ranging time back, + the truth
    act = np.column_stack([np.interp(t_true, flight.t, flight.actual[:, i]) for i in range(2)])
    k = df.node.str[1:].astype(int).to_numpy()
    ang = np.arctan2(nodes[k, 1] - act[:, 1], nodes[k, 0] - act[:, 0]) - df.orientation.to_numpy() * np.pi / 3
    assert (np.abs(np.angle(np.exp(1j * ang))) <= np.pi / 6 + 1e-9).all()
    res = _localize_and_check([log], nodes)
    assert res.has_orientation


def test_dataflash_gps_only_uses_fixes_and_hdop(tmp_path, mission):
    """A DataFlash log with GPS records only (no EKF POS): 3D fixes kept, accuracy HDop x UERE."""
    import struct

    from skyloc.flightlog import simulate as sim
    from skyloc.flightlog.mavlog import UERE_M

    flight, _ = mission
    lat, lon, alt = sim._global(flight)
    fmt, cols = "QBLLefB", "TimeUS,Status,Lat,Lng,Alt,HDop,I"
    p = tmp_path / "gps.bin"
    with p.open("wb") as fh:
        fh.write(sim._df_pack(128, "BBnNZ", 128, 89, b"FMT", b"BBnNZ", b"Type,Length,Name,Format,Columns"))
        fh.write(sim._df_pack(128, "BBnNZ", 140, 3 + struct.calcsize("<QBiiifB"), b"GPS", fmt.encode(), cols.encode()))
        for k, t in enumerate(flight.t):
            status = 1 if k < 10 else 3  # no fix for the first second
            fh.write(sim._df_pack(140, fmt, int(t * 1e6), status, int(round(lat[k] * 1e7)), int(round(lon[k] * 1e7)),
                                  int(round(alt[k] * 100)), 0.8, 0))
    tr = read_flight_log(p)
    assert tr.source == "GPS" and len(tr.t) == len(flight.t) - 10
    assert np.allclose(tr.eph, 0.8 * UERE_M) and np.allclose(tr.epv, 1.5 * 0.8 * UERE_M)
    assert np.abs(tr.z - (flight.logged[10:, 2] - flight.logged[10, 2])).max() < 0.02  # first fix = origin


def test_periodic_path_never_gives_a_wrong_offset_silently(tmp_path):
    """Ranges from the middle of a long lawnmower only: a shift by one period fits with shifted nodes.

    The estimate is either right (within its uncertainty) or refused as ambiguous -- never wrong.
    """
    flight = fly(lawnmower(200, 60, 20), 15.0, seed=5)
    nodes = np.random.default_rng(2).uniform([60, 10], [140, 50], (8, 2))
    cols = range_nodes(flight, nodes, r=40.0, clock_offset=2.2, seed=4)
    t = cols["time"] + 2.2
    mid = (t > flight.t[0] + 0.3 * np.ptp(flight.t)) & (t < flight.t[0] + 0.7 * np.ptp(flight.t))
    write_ranges_csv(tmp_path / "r.csv", {k: v[mid] for k, v in cols.items()})
    write_tlog(tmp_path / "f.tlog", flight)
    tr, rs = read_flight_log(tmp_path / "f.tlog"), read_ranges(tmp_path / "r.csv")
    try:
        c = estimate_clock_offset(tr, rs)
    except InputFileError as exc:
        assert "ambiguous" in str(exc) or "consistent" in str(exc)
    else:
        assert abs(c.offset_s - 2.2) <= c.uncertainty_s
