"""The range-log format: every bad-row case with its message, file-level errors, the writer."""

import os

import numpy as np
import pytest

from skyloc.exceptions import InputFileError, ParameterError
from skyloc.localize import find_duplicates, localize_log, read_range_log, write_range_log

HEADER = "time,node,x,y,z,range,orientation\n"
GOOD = "1,A,0,0,10,20,0\n"


def _log(tmp_path, body, header=HEADER, name="log.csv"):
    p = tmp_path / name
    p.write_bytes((header + body).encode("utf-8") if isinstance(body, str) else header.encode() + body)
    return p


@pytest.mark.parametrize("row, message", [
    ("2,B,abc,0,10,20,0", "x 'abc' is not a number"),
    ("2,B,0,0,10,inf,0", "range inf is not finite"),
    ("2,B,0,nan,10,20,0", "y nan is not finite"),
    ("2,B,0,0,10,-5,0", "range -5 m is negative"),
    ("2,B,0,0,-1,20,0", "altitude -1 m is below the ground (z is the height above the ground)"),
    ("2,B,0,0,10,20,6", "orientation 6 is not a register index 0..5 (Tab. 7.1)"),
    ("2,B,0,0,10,20,1.5", "orientation 1.5 is not a register index 0..5 (Tab. 7.1)"),
    ("2,B,0,0,10,20,0,7", "more than the 7 fields of the header"),
    ("2,B,0,0", "missing z"),
    (",B,0,0,10,20,0", "missing time"),
    ("later,B,0,0,10,20,0", "time 'later' is neither seconds nor an ISO 8601 timestamp"),
    ("1,A,0,0,10,20,0", "duplicate of line 2"),
])
def test_each_bad_row_is_reported_with_line_and_reason(tmp_path, row, message):
    log = read_range_log(_log(tmp_path, GOOD + row + "\n" + "3,C,1,1,10,30,2\n"))
    assert [(b.line, b.reason) for b in log.bad_rows] == [(3, message)]
    assert log.n_bad == 1 and len(log.records) == 2


def test_non_utf8_row_and_blank_lines(tmp_path):
    p = _log(tmp_path, GOOD.encode() + b"\n2,B\xff,0,0,10,20,1\n\n3,C,1,1,10,30,2\n")
    log = read_range_log(p)
    assert [(b.line, b.reason) for b in log.bad_rows] == [(4, "bytes that are not UTF-8 text (save the log as UTF-8)")]
    assert log.node_names == ["A", "C"] and log.records["line"].tolist() == [2, 6]


def test_iso_times_and_optional_columns(tmp_path):
    p = _log(tmp_path, "2024-05-01T10:00:01Z,7,0,0,10,20,0.5\n2024-05-01T10:00:03Z,8,1,1,10,20,\n",
             header="time,node,x,y,z,range,quality\n")
    log = read_range_log(p)
    assert log.n_bad == 0 and not log.has_orientation
    assert np.diff(log.records["time"]).tolist() == [2.0]
    assert log.records["quality"][0] == 0.5 and np.isnan(log.records["quality"][1])
    assert log.node_names == ["7", "8"]


@pytest.mark.parametrize("content, message", [
    ("", "is empty: a range log starts with the header line time,node,x,y,z,range"),
    ("\n\n", "is empty"),
    ("time,node,x,y,z\n1,A,0,0,10\n", "wrong header 'time,node,x,y,z'; expected time,node,x,y,z,range"),
    ("time,node,x,y,z,range,orient\n1,A,0,0,10,20,0\n", "unknown column(s) 'orient' in the header"),
    ("time,node,x,y,z,range\n", "holds a header but no ranges"),
])
def test_file_level_errors(tmp_path, content, message):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    with pytest.raises(InputFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_range_log(p)


def test_non_utf8_header_missing_file_and_wgs84(tmp_path):
    p = tmp_path / "l1.csv"
    p.write_bytes(b"t\xefme,node,x,y,z,range\n1,A,0,0,10,20\n")
    with pytest.raises(InputFileError, match="the header is not UTF-8 text"):
        read_range_log(p)
    with pytest.raises(InputFileError, match="does not exist"):
        read_range_log(tmp_path / "missing.csv")
    w = tmp_path / "w.csv"
    w.write_text("time,node,lat,lon,alt,range\n1,A,43.07,12.61,30,40\n")
    with pytest.raises(InputFileError, match=r"WGS84 log \(lat,lon,alt\): give --origin LAT,LON"):
        read_range_log(w)


def test_wgs84_log_through_the_local_frame(tmp_path):
    """A lat,lon,alt log read with --origin gives the local log's positions back (skyloc.field.geodesy)."""
    from skyloc.field.geodesy import LocalFrame

    frame = LocalFrame(43.0921, 12.3884, 185.0, heading_deg=30.0)
    xy = np.array([[0.0, 0.0], [120.5, -40.25], [-300.0, 250.0]])
    lat, lon = frame.to_wgs84(xy)
    rows = "".join(f"{i},n{i},{a:.10f},{b:.10f},{185 + 15:.3f},{20 + i}\n" for i, (a, b) in enumerate(zip(lat, lon)))
    p = tmp_path / "w.csv"
    p.write_text("time,node,lat,lon,alt,range\n" + rows + "9,n9,95,12.4,200,30\n9,n8,43.1,12.4,180,30\n")
    log = read_range_log(p, frame=frame)
    np.testing.assert_allclose(np.column_stack([log.records["x"], log.records["y"]]), xy, atol=1e-4)
    np.testing.assert_allclose(log.records["z"], 15.0)  # AMSL minus the origin's ground altitude
    assert [(b.line, b.reason) for b in log.bad_rows] == [
        (5, "latitude 95 is outside [-90, 90] degrees"),
        (6, "altitude -5 m is below the ground (z is the height above the ground)")]


def test_far_too_many_fields_names_the_line(tmp_path):
    p = _log(tmp_path, GOOD + "2,B," + ",".join(["1"] * 20) + "\n")
    with pytest.raises(InputFileError, match="line 3"):
        read_range_log(p)


def test_chunked_reading_equals_one_chunk(tmp_path):
    rows = "".join(f"{i},n{i % 4},{i},{2 * i},10,{30 + i},{i % 6}\n" for i in range(50))
    p = _log(tmp_path, rows + "7,n3,7,14,10,-1,1\n" + "3,n3,3,6,10,33,3\n")
    a, b = read_range_log(p, chunk_rows=7), read_range_log(p)
    assert a.records.tobytes() == b.records.tobytes() and a.bad_rows == b.bad_rows and a.node_names == b.node_names
    assert [x.reason for x in a.bad_rows] == ["range -1 m is negative", "duplicate of line 5"]


def test_find_duplicates_keeps_the_earliest():
    from skyloc.localize.rangelog import RECORD_DTYPE

    r = np.zeros(5, RECORD_DTYPE)
    r["line"] = [9, 3, 5, 7, 2]
    r["range"] = [1, 1, 2, 1, 1]
    r["quality"] = np.nan
    r["node"] = [0, 0, 0, 0, 1]
    dup, first = find_duplicates(r)
    assert dup.tolist() == [True, False, False, True, False]
    assert first[dup].tolist() == [3, 3]


def test_bad_rows_stop_localize_unless_skipped(tmp_path):
    body = GOOD + "2,A,10,0,10,-3,1\n3,A,0,10,10,20,2\n4,A,5,5,10,20,9\n"
    p = _log(tmp_path, body)
    with pytest.raises(InputFileError, match=r"2 bad rows \(line 3: range -3 m is negative; line 5: orientation 9 "
                                             r"is not.*--skip-bad-rows") as ei:
        localize_log(p)
    assert [b.line for b in ei.value.bad_rows] == [3, 5]
    res = localize_log(p, skip_bad_rows=True)
    assert res.n_bad == 2 and res.nodes[0]["reason"] == "too few measurements"


def test_a_range_below_the_altitude_is_data_not_a_bad_row(tmp_path):
    """Issue 24: an antenna on a stake right below the drone gives s' < z; the error model takes it."""
    p = _log(tmp_path, GOOD + "2,B,0,0,10,9.5,0\n")
    log = read_range_log(p)
    assert log.n_bad == 0 and log.records["range"].tolist() == [20.0, 9.5]
    write_range_log(tmp_path / "w.csv", [0, 1], ["a", "b"], [0, 1], [0, 1], [10, 10], [9.5, 20])  # writable too


def test_per_row_precision_columns(tmp_path):
    """gamma_d / gamma_h columns: read per row (empty = the option), a negative one is a bad row."""
    p = _log(tmp_path, "1,A,0,0,10,20,0.05,\n2,A,1,0,10,20,,0.3\n3,A,2,0,10,20,-1,0\n",
             header="time,node,x,y,z,range,gamma_d,gamma_h\n")
    for engine in ("auto", "pandas"):
        log = read_range_log(p, engine=engine)
        assert [(b.line, b.reason) for b in log.bad_rows] == [(4, "gamma_d -1 m is negative (a precision)")]
        np.testing.assert_array_equal(log.records["gamma_d"], [0.05, np.nan])
        np.testing.assert_array_equal(log.records["gamma_h"], [np.nan, 0.3])
    q = tmp_path / "clean.csv"
    q.write_text("time,node,x,y,z,range,gamma_d,gamma_h\n1,A,0,0,10,20,0.05,0.1\n2,A,1,0,10,20,0.5,0.3\n")
    assert read_range_log(q).n_bad == 0
    w = tmp_path / "w.csv"
    write_range_log(w, [0, 1], ["a", "a"], [0, 1], [0, 0], [10, 10], [20, 20], gamma_d=[0.05, np.nan],
                    gamma_h=[0.1, 0.2])
    back = read_range_log(w)
    np.testing.assert_array_equal(back.records["gamma_d"], [0.05, np.nan])
    np.testing.assert_array_equal(back.records["gamma_h"], [0.1, 0.2])


def test_writer_round_trip_and_atomicity(tmp_path):
    p = tmp_path / "out.csv"
    t = np.arange(4.0)
    write_range_log(p, t, ["a", "b", "a", "c"], t, 2 * t, np.full(4, 15.0), 20 + t, orientation=[0, 1, 5, 3],
                    quality=[1, 2, 3, 4])
    log = read_range_log(p)
    assert log.n_bad == 0 and log.node_names == ["a", "b", "c"]
    assert np.allclose(log.records["range"], 20 + t) and log.records["orientation"].tolist() == [0, 1, 5, 3]
    before = p.read_bytes()
    with pytest.raises(ParameterError, match="negative range"):
        write_range_log(p, t, ["a"] * 4, t, t, np.full(4, 15.0), [20, 20, -14, 20])
    assert p.read_bytes() == before and os.listdir(tmp_path) == ["out.csv"]


@pytest.mark.parametrize("kw, message", [
    (dict(orientation=[0, 6]), "register index 0..5"),
    (dict(node=["a,b", "c"]), "has a comma"),
    (dict(range_=[20, np.nan]), "non-finite"),
    (dict(z=[-1, 10]), "negative altitude"),
    (dict(x=[0, 0, 0]), "'x' has 3 entries"),
])
def test_writer_refuses_what_the_reader_would_refuse(tmp_path, kw, message):
    args = dict(time=[0, 1], node=["a", "b"], x=[0, 1], y=[0, 1], z=[10, 10], range_=[20, 21])
    args.update(kw)
    with pytest.raises(ParameterError, match=message):
        write_range_log(tmp_path / "w.csv", **args)
