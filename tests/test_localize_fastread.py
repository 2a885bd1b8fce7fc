"""The pyarrow block reader against the pandas reference reader: same records, same bad rows.

The fast path may only *accept* a block in which the reference reports nothing; every token a
field can hold that the reference refuses (or reads differently) must send its block to the
reference. The catalogue below puts each tricky token in each column of an otherwise good log.
"""

import itertools

import numpy as np
import pytest

from skyloc.localize.rangelog import RangeLogReader, read_range_log

pytest.importorskip("pyarrow")

HEADER = "time,node,x,y,z,range,orientation,quality\n"
TOKENS = ["", " ", "nan", "NaN", "-nan", "inf", "-Infinity", "1e400", "-0", "0x10", "1d3", "1.5f", "1_000", "e5",
          "--1", "True", "\u0661", "\ufffd", '"7"', '" 7 "', "7 ", " 7", "+7", ".5", "5.", "-3", "6", "2.5", "12",
          "0.00001", "abc", "2024-05-01T10:00:01Z", '""']


def _good_rows(n, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        x, y = rng.uniform(-50, 50, 2)
        rows.append(f"{i},n{i % 5},{x:.3f},{y:.3f},10,{30 + rng.uniform(0, 5):.4f},{i % 6},{rng.uniform():.2f}")
    return rows


def _same(path, chunk_rows):
    fast = RangeLogReader(path, chunk_rows)
    a = np.concatenate(list(fast.chunks()) or [np.empty(0)])
    ref = RangeLogReader(path, chunk_rows, engine="pandas")
    b = np.concatenate(list(ref.chunks()) or [np.empty(0)])
    assert a.tobytes() == b.tobytes()
    assert fast.bad_rows == ref.bad_rows and fast.n_bad == ref.n_bad
    assert fast.node_names == ref.node_names and fast.rows == ref.rows and fast.n_good == ref.n_good
    assert ref.n_fast_rows == 0
    return fast


@pytest.mark.parametrize("column", range(8))
def test_every_tricky_token_in_every_column_reads_as_the_reference(tmp_path, column):
    good = _good_rows(40)
    for t, token in enumerate(TOKENS):
        rows = list(good)
        fields = rows[17].split(",")
        fields[column] = token
        rows[17] = ",".join(fields)
        p = tmp_path / f"log{t}.csv"
        p.write_text(HEADER + "\n".join(rows) + "\n", encoding="utf-8")
        fast = _same(p, chunk_rows=8)  # several blocks: the others stay on the fast path
        assert fast.n_fast_rows >= 24, token


def test_line_structure_cases_read_as_the_reference(tmp_path):
    good = _good_rows(30, seed=1)
    cases = {
        "blank lines": "\n".join(good[:10] + ["", ""] + good[10:]) + "\n",
        "crlf": "\r\n".join(good) + "\r\n",
        "crlf and a blank line": "\r\n".join(good[:5] + [""] + good[5:]) + "\r\n",
        "no final line end": "\n".join(good),
        "final cr": "\n".join(good) + "\r",
        "quoted line end": "\n".join(good[:4] + ['1,"n\n1",0,0,10,30,0,1'] + good[4:]) + "\n",
        "too many fields": "\n".join(good[:4] + [good[4] + ",9"] + good[5:]) + "\n",
        "too few fields": "\n".join(good[:4] + ["1,n1,0"] + good[5:]) + "\n",
        "spaces only": "\n".join(good[:4] + ["   "] + good[4:]) + "\n",
        "node with blanks": "\n".join(good[:4] + ["1, n1 ,0,0,10,30,0,1"] + good[4:]) + "\n",
        "duplicate": "\n".join(good + [good[3]]) + "\n",
        "empty optionals": "\n".join(good[:4] + ["1,n1,0,0,10,30,,"] + good[4:]) + "\n",
    }
    for name, body in cases.items():
        p = tmp_path / "log.csv"
        p.write_bytes((HEADER.replace("\n", "\r\n") if "crlf" in name else HEADER).encode() + body.encode())
        for chunk_rows in (1, 3, 7, 1000):
            try:
                _same(p, chunk_rows)
            except AssertionError as exc:
                raise AssertionError(f"{name}, chunk_rows={chunk_rows}") from exc


def test_non_utf8_bytes_and_many_random_mixtures(tmp_path):
    good = _good_rows(60, seed=2)
    p = tmp_path / "log.csv"
    p.write_bytes(HEADER.encode() + ("\n".join(good[:20]) + "\n").encode() + b"3,n\xff,0,0,10,30,1,1\n"
                  + ("\n".join(good[20:]) + "\n").encode())
    _same(p, 9)
    rng = np.random.default_rng(5)
    for _trial in range(25):
        rows = list(good)
        for _ in range(rng.integers(0, 4)):
            i, c = rng.integers(len(rows)), rng.integers(8)
            f = rows[i].split(",")
            f[c] = TOKENS[rng.integers(len(TOKENS))]
            rows[i] = ",".join(f)
        p.write_text(HEADER + "\n".join(rows) + "\n" * int(rng.integers(0, 3)), encoding="utf-8")
        _same(p, int(rng.integers(1, 30)))


def test_clean_log_is_read_by_the_fast_path_and_equals_read_range_log(tmp_path):
    p = tmp_path / "log.csv"
    p.write_text(HEADER + "\n".join(_good_rows(500, seed=3)) + "\n")
    fast = _same(p, 64)
    assert fast.n_fast_rows == fast.rows == 500
    a, b = read_range_log(p, chunk_rows=64), read_range_log(p, engine="pandas")
    assert a.records.tobytes() == b.records.tobytes() and a.node_names == b.node_names


def test_wgs84_log_fast_path_equals_the_reference(tmp_path):
    from skyloc.field.geodesy import LocalFrame

    frame = LocalFrame(43.0921, 12.3884, 185.0, heading_deg=30.0)
    lat, lon = frame.to_wgs84(np.array([[float(i), -2.0 * i] for i in range(20)]))
    rows = [f"{i},n{i % 3},{a:.9f},{b:.9f},{200.0 + (i == 7) * -30:.2f},{40 + i}" for i, (a, b) in
            enumerate(zip(lat, lon))]
    p = tmp_path / "w.csv"
    p.write_text("time,node,lat,lon,alt,range\n" + "\n".join(rows) + "\n")
    for chunk_rows in (4, 100):
        fast = RangeLogReader(p, chunk_rows, frame)
        a = np.concatenate(list(fast.chunks()))
        ref = RangeLogReader(p, chunk_rows, frame, engine="pandas")
        b = np.concatenate(list(ref.chunks()))
        assert a.tobytes() == b.tobytes() and fast.bad_rows == ref.bad_rows
        assert [r.line for r in fast.bad_rows] == [9] and (fast.n_fast_rows > 0) == (chunk_rows == 4)


def test_engine_is_checked(tmp_path):
    from skyloc.exceptions import ParameterError

    p = tmp_path / "log.csv"
    p.write_text(HEADER + "\n".join(_good_rows(3)) + "\n")
    with pytest.raises(ParameterError, match="engine"):
        RangeLogReader(p, engine="arrow")
    assert list(itertools.islice(RangeLogReader(p).chunks(), 1))[0].size == 3
