"""Issue 27: the reader's fast parts against their references, bit for bit.

:func:`_line_blocks` (memory-mapped views, numba line count) against :func:`_line_blocks_reference`
(reads and bytes copies); :func:`_arrow_parse` (one numba pass per record batch) against
:func:`_arrow_parse_reference` (numpy, column by column): the same refusals, the same records.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.localize.rangelog import (
    _arrow_options,
    _arrow_parse,
    _arrow_parse_reference,
    _line_blocks,
    _line_blocks_reference,
)

pytest.importorskip("pyarrow")

LINES = ["1,n1,0,0,10,30", "", "\r", "2,n2,1,1,10,31\r", "# c", "3,n3,-0,0,10,32," + "7" * 300, "x"]


@settings(max_examples=150, deadline=None)
@given(lines=st.lists(st.sampled_from(LINES), max_size=30), end=st.sampled_from(["", "\n", "\r", "\r\n"]),
       size=st.integers(1, 400), skip=st.integers(0, 2))
def test_line_blocks_are_the_reference_blocks(tmp_path_factory, lines, end, size, skip):
    """Every cut (long lines, blank lines, CR, no final line end, preamble lines) as the reads cut it."""
    p = tmp_path_factory.mktemp("blocks") / "log.csv"
    p.write_bytes(("# skyloc-frame {}\n" * skip + "time,node,x,y,z,range\n" + "\n".join(lines) + end).encode())
    fast = [(bytes(b), first, n, last) for b, first, n, last in _line_blocks(p, size, skip)]
    assert fast == list(_line_blocks_reference(p, size, skip))



def test_line_blocks_past_the_first_pages(tmp_path):
    """Blocks mapped from offsets beyond the first page (maps start on a page boundary)."""
    rng = np.random.default_rng(3)
    lines = [LINES[i] for i in rng.integers(0, len(LINES), 3000)]
    p = tmp_path / "log.csv"
    p.write_bytes(("time,node,x,y,z,range\n" + "\n".join(lines)).encode())
    for size in (1000, 4095, 4096, 5000, 70_000, 10**6):
        fast = [(bytes(b), first, n, last) for b, first, n, last in _line_blocks(p, size)]
        assert fast == list(_line_blocks_reference(p, size)), size
        assert len(fast) > 1 or size == 10**6


GOOD = {"time": ["0", "1.5", "-3", "1e5", "-0"], "x": ["0", "-0", "12.25", "-40.5"],
        "y": ["0", "-0", "7.125", "-1e3"], "z": ["0", "-0", "10", "200.5"], "range": ["0", "-0", "30.5", "44"],
        "orientation": ["", "0", "5", "3", "2.0"], "quality": ["", "0.5", "-2", "-0"],
        "gamma_d": ["", "0", "-0", "1.5"], "gamma_h": ["", "0.25", "3"]}
WGS84 = {"lat": ["43.0921", "-0", "89.9", "-90"], "lon": ["12.3884", "180", "-179.5", "-0"],
         "alt": ["185", "200.5", "1e3"]}
BAD = ["nan", "inf", "-inf", "1e400", "-1", "-0.5", "6", "2.5", "91", "-181", "-200", ""]


def _columns(draw, geo):
    opt = [c for c in ("orientation", "quality", "gamma_d", "gamma_h") if draw(st.booleans())]
    return (["time", "node", "lat", "lon", "alt", "range"] if geo else ["time", "node", "x", "y", "z", "range"]) + opt


@st.composite
def blocks(draw):
    """A block of rows of a local or WGS84 log, mostly good; some fields replaced by a bad token."""
    geo = draw(st.booleans())
    cols = _columns(draw, geo)
    pool = {**GOOD, **WGS84}
    n = draw(st.integers(1, 60))
    rows = [[draw(st.sampled_from(["n1", "n2", " n3 ", "b"])) if c == "node" else draw(st.sampled_from(pool[c]))
             for c in cols] for _ in range(n)]
    for _ in range(draw(st.integers(0, 2)) if draw(st.booleans()) else 0):
        i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, len(cols) - 1))
        if cols[j] != "node":
            rows[i][j] = draw(st.sampled_from(BAD))
    return geo, cols, ("\n".join(",".join(r) for r in rows) + "\n").encode(), n


@settings(max_examples=300, deadline=None)
@given(case=blocks(), block_size=st.sampled_from([64, 200, 1 << 22]), first_line=st.integers(2, 10**9))
def test_arrow_parse_is_the_reference(case, block_size, first_line):
    """The numba pass refuses exactly the blocks the numpy checks refuse, and writes the same bytes.

    Small pyarrow block sizes give tables of several record batches (a kernel call each).
    """
    import pyarrow.csv as pacsv

    from skyloc.field.geodesy import LocalFrame

    geo, cols, block, n = case
    pa, _, ro, po, co = _arrow_options(cols)
    arrow = (pa, pacsv, pacsv.ReadOptions(column_names=cols, use_threads=False, block_size=block_size), po, co)
    frame = LocalFrame(43.0921, 12.3884, 185.0, heading_deg=30.0) if geo else None
    kind = "wgs84" if geo else "local"
    fast = _arrow_parse(block, first_line, n, arrow, cols, kind, frame)
    ref = _arrow_parse_reference(block, first_line, n, arrow, cols, kind, frame)
    assert (fast is None) == (ref is None)
    if fast is not None:
        for rec in (fast[0], ref[0]):
            rec["node"] = 0  # left to RangeLogReader._arrow_finish
        assert fast[0].tobytes() == ref[0].tobytes()
        assert np.array_equal(fast[1], ref[1]) and fast[2] == ref[2]


def test_arrow_parse_accepts_good_blocks_of_many_batches():
    """Not only refusals: a clean block of every optional column is accepted, over several batches."""
    import pyarrow.csv as pacsv

    cols = ["time", "node", "x", "y", "z", "range", "orientation", "quality", "gamma_d", "gamma_h"]
    block = "".join(f"{i},n{i % 3},{i * 0.5},-0,10,{30 + i},{i % 6},{'' if i % 4 else i},{i % 5},\n"
                    for i in range(200)).encode()
    pa, _, ro, po, co = _arrow_options(cols)
    arrow = (pa, pacsv, pacsv.ReadOptions(column_names=cols, use_threads=False, block_size=512), po, co)
    assert pacsv.read_csv(pa.py_buffer(block), read_options=arrow[2], parse_options=po,
                          convert_options=co).column("time").num_chunks > 3
    fast = _arrow_parse(block, 2, 200, arrow, cols, "local", None)
    ref = _arrow_parse_reference(block, 2, 200, arrow, cols, "local", None)
    assert fast is not None and ref is not None
    fast[0]["node"], ref[0]["node"] = 0, 0
    assert fast[0].tobytes() == ref[0].tobytes() and fast[2] == ref[2] == ["n0", "n1", "n2"]
    assert list(fast[0]["line"][:3]) == [2, 3, 4] and np.isnan(fast[0]["gamma_h"]).all()


@settings(max_examples=200, deadline=None)
@given(words=st.lists(st.text(min_size=1, max_size=12), min_size=1, max_size=40),
       picks=st.lists(st.integers(0, 39), max_size=3000), cut=st.integers(0, 5))
def test_string_codes_are_arrows_dictionary_encode(words, picks, cut):
    """Codes in order of first appearance and the first rows, as ``dictionary_encode`` (runs, long strings, slices)."""
    import pyarrow as pa

    from skyloc.localize.rangelog import _string_codes

    arr = pa.array([words[i % len(words)] for i in picks], pa.string())[cut:]
    codes, first = _string_codes(arr)
    enc = arr.dictionary_encode()
    assert codes.dtype == np.int32 and np.array_equal(codes, enc.indices.to_numpy(zero_copy_only=False))
    assert arr.take(pa.array(first, pa.int64())).equals(enc.dictionary)


def test_string_codes_grow_the_table():
    """Many distinct strings (the table doubles several times), short and long, in random order."""
    import pyarrow as pa

    from skyloc.localize.rangelog import _string_codes

    rng = np.random.default_rng(7)
    names = [f"n{i}" for i in range(3000)] + [f"sensor-{i:06d}-long" for i in range(3000)]
    arr = pa.array([names[i] for i in rng.integers(0, len(names), 40_000)])
    codes, first = _string_codes(arr)
    enc = arr.dictionary_encode()
    assert len(first) > 5000 and np.array_equal(codes, enc.indices.to_numpy())
    assert arr.take(pa.array(first)).equals(enc.dictionary)
    assert [len(x) for x in _string_codes(arr[:0])] == [0, 0]


def test_a_new_reader_has_its_kernels_loaded(tmp_path):
    """Made before localize_log forks its workers, a reader leaves numba set up (the workers inherit it),
    each kernel with the one signature its real inputs have."""
    from skyloc.localize.rangelog import (
        RangeLogReader,
        _count_newlines,
        _fill_batch,
        _put_nodes,
        _scan_kernel,
        _string_codes_kernel,
    )

    p = tmp_path / "log.csv"
    p.write_text("time,node,x,y,z,range,quality\n1,a,0,0,10,30,\n2,b,0,1,10,30,0.5\n")
    r = RangeLogReader(p)
    kernels = (_count_newlines, _fill_batch, _string_codes_kernel, _scan_kernel, _put_nodes)
    assert all(len(k.signatures) == 1 for k in kernels)
    assert len(next(r.chunks())) == 2 and all(len(k.signatures) == 1 for k in kernels)


def _plain_number(draw, negative_ok=True, long_ok=False):
    """A decimal as loggers write it, up to 17 digits (beyond the scanner's 15: pyarrow's turn)."""
    long = long_ok and draw(st.integers(0, 9)) == 0
    whole = draw(st.text("0123456789", min_size=1, max_size=9 if long else 5))
    frac = draw(st.text("0123456789", max_size=8 if long else 4))
    sign = "-" if negative_ok and draw(st.booleans()) else ""
    return sign + whole + ("." + frac if frac else "")


@st.composite
def plain_blocks(draw):
    """Blocks of a local log in plain form (mostly accepted by the scanner), some with a twist."""
    cols = [c for c in _columns(draw, False)]
    if draw(st.booleans()):  # any column order
        cols = draw(st.permutations(cols))
    n = draw(st.integers(1, 40))
    long_ok = draw(st.integers(0, 3)) == 0
    twists = ["", "+1", "1e3", "nan", ".5", "5.", "-", "1.5e-3", '"7"', " 7", "0x1f", "-1", "\r", "6", "2.5"]
    rows = []
    for _ in range(n):
        row = []
        for c in cols:
            if c == "node":
                row.append(draw(st.sampled_from(["n1", "n2", " n3 ", "node-with-a-long-name", "b#1", "x"])))
            elif c == "orientation":
                row.append(draw(st.sampled_from(["", "0", "5", "3", "2.0", "04"])))
            elif c in ("z", "range", "gamma_d", "gamma_h"):
                row.append("" if c.startswith("gamma") and draw(st.booleans()) else _plain_number(draw, False, long_ok))
            elif c == "quality" and draw(st.booleans()):
                row.append("")
            else:
                row.append(_plain_number(draw, True, long_ok))
        rows.append(row)
    if draw(st.integers(0, 3)) == 0:
        i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, len(cols) - 1))
        rows[i][j] = draw(st.sampled_from(twists))
    eol = draw(st.sampled_from(["\n", "\r\n"]))
    return list(cols), (eol.join(",".join(r) for r in rows) + eol).encode(), n


@settings(max_examples=400, deadline=None)
@given(case=plain_blocks(), first_line=st.integers(2, 10**9))
def test_scanned_blocks_are_the_reference(case, first_line):
    """What the scanner accepts, pyarrow and the numpy checks accept too, with the same bits (Clinger's
    fast path is correctly rounded like pyarrow's fast_float); what it leaves, pyarrow decides."""
    from skyloc.localize.rangelog import _scan_parse

    cols, block, n = case
    arrow = _arrow_options(cols)
    scanned = _scan_parse(block, first_line, n, cols)
    ref = _arrow_parse_reference(block, first_line, n, arrow, cols, "local", None)
    if scanned is not None:
        assert ref is not None
        scanned[0]["node"], ref[0]["node"] = 0, 0
        assert scanned[0].tobytes() == ref[0].tobytes()
        assert np.array_equal(scanned[1], ref[1]) and scanned[2] == ref[2]
    assert _arrow_parse(block, first_line, n, arrow, cols, "local", None) is not None or ref is None


@pytest.mark.parametrize("token", ["9007199254740992", "9007199254740993", "900719925474099.2", "0.9007199254740993",
                                   "1700000000.123456", "999999999999999999", "1234567890123456789", "0.1", "0.3",
                                   "2.675", "1e-3", "000000000000000000001.5"])
def test_scanner_numbers_near_the_exact_limit(token):
    """Around m = 2^53 and at 18-19 digits: scanned values are pyarrow's bits, or the block is pyarrow's."""
    from skyloc.localize.rangelog import _scan_parse

    cols = ["time", "node", "x", "y", "z", "range"]
    block = f"{token},n1,-{token},0,1,{token}\n".encode()
    ref = _arrow_parse_reference(block, 2, 1, _arrow_options(cols), cols, "local", None)
    scanned = _scan_parse(block, 2, 1, cols)
    if scanned is not None:
        scanned[0]["node"], ref[0]["node"] = 0, 0
        assert scanned[0].tobytes() == ref[0].tobytes()
    m = int(token.replace(".", "")) if token.replace(".", "").isdigit() else None
    assert (scanned is not None) == (m is not None and m <= 2**53 and len(token.replace(".", "")) <= 18)


def test_scanner_reads_plain_logs_and_leaves_the_rest():
    from skyloc.localize.rangelog import _scan_parse

    cols = ["time", "node", "x", "y", "z", "range", "gamma_d"]
    good = b"0.5,n1,-0,12.25,10,30.0001,\n1,n2,007,-3.5,0,44,0.2\n"
    rec, codes, names = _scan_parse(good, 5, 2, cols)
    assert names == ["n1", "n2"] and list(codes) == [0, 1] and list(rec["line"]) == [5, 6]
    assert not np.signbit(rec["x"][0]) and rec["x"][1] == 7.0 and np.isnan(rec["gamma_d"][0])
    others = [b"0.5,n1,1e2,1,10,30,\n", b"0.5,n1,0,1,10,30,\r0\n", b"0.5,n1\r,0,1,10,30,\n", b"0.5,n1,0,1,10,-30,\n",
              b"0.5,n\xc3\xa9,0,1,10,30,\n", b"0.5,n1,0,1,10,30,0.1\n\n", b"0.5,n1,0,1,10,30\n",
              b"0.5,n1,0,1,10,12345678901.1234567,\n", b"0.5,,0,1,10,30,\n", b"0.5,n1,0,1,10,30,", b"0.5,n1,0,1,,30,\n"]
    rec2, _, _ = _scan_parse(good.replace(b"\n", b"\r\n"), 5, 2, cols)
    rec["node"], rec2["node"] = 0, 0  # left to RangeLogReader._arrow_finish
    assert rec2.tobytes() == rec.tobytes()
    for other in others:
        assert _scan_parse(other, 5, max(1, other.count(b"\n")), cols) is None, other


def _scan_both(block, cols, n, first_line=2):
    """``(k, records, codes, spans)`` of :func:`_scan_kernel` and of :func:`_scan_kernel_reference` on one block."""
    from skyloc.localize._readkernels import _scan_kernel, _scan_kernel_reference
    from skyloc.localize.rangelog import (
        _P10,
        _SCAN_DIGITS,
        _SCAN_MAX_MANTISSA,
        _SCAN_SLOTS,
        RECORD_DTYPE,
    )

    octets = np.frombuffer(block, np.uint8)
    kinds = np.array([-1 if c == "node" else _SCAN_SLOTS.index(c) for c in cols], np.int64)
    out = []
    for kernel in (_scan_kernel, _scan_kernel_reference):
        rec, codes, spans = np.zeros(n, RECORD_DTYPE), np.zeros(n, np.int32), np.zeros((n, 2), np.int64)
        k = kernel(octets, kinds, rec, first_line, codes, spans, _P10, _SCAN_DIGITS, _SCAN_MAX_MANTISSA)
        out.append((k, rec.tobytes(), codes.tobytes(), spans[:max(k, 0)].tobytes()) if k >= 0 else k)
    return out


#: Node names that share their first 8 bytes, are 8 bytes long or just under / over, repeat in runs.
_NAMES = ["n1", "n2", "node-wit", "node-with", "node-with-a-long-name", "node-with-a-long-nam", "node-wi", "x",
          "b#1", " n3 "]


@st.composite
def scanner_blocks(draw):
    """Blocks for the scanner: runs of one node, names alike in their first 8 bytes, LF or CR LF, twists."""
    cols, block, n = draw(plain_blocks())
    if "node" in cols and draw(st.booleans()):  # rewrite the node column: runs of look-alike names
        j = cols.index("node")
        eol = b"\r\n" if block.endswith(b"\r\n") else b"\n"
        rows = [r.split(b",") for r in block[:-len(eol)].split(eol)]
        name = draw(st.sampled_from(_NAMES))
        for r in rows:
            if len(r) == len(cols):
                if draw(st.integers(0, 3)) == 0:
                    name = draw(st.sampled_from(_NAMES))
                r[j] = name.encode()
        block = eol.join(b",".join(r) for r in rows) + eol
    if draw(st.integers(0, 5)) == 0:  # a twist anywhere: a byte changed or cut off
        i = draw(st.integers(0, len(block) - 1))
        byte = draw(st.sampled_from([b"", b"\r", b"\n", b",", b"-", b".", b"\xff", b"\x00"]))
        block = block[:i] + byte + block[i + 1:]
    return cols, block, n


@settings(max_examples=500, deadline=None)
@given(case=scanner_blocks(), first_line=st.integers(2, 10**9))
def test_scan_kernel_is_its_reference(case, first_line):
    """The fast scanner (no negative-index tests, the previous node kept in registers) gives its reference's
    results bit for bit: the same refusals, records, codes and name spans."""
    cols, block, n = case
    fast, ref = _scan_both(block, cols, n, first_line)
    assert fast == ref


def test_scan_kernel_is_its_reference_on_a_bench_log_slice():
    """A slice of the benchmark's synthetic log (long runs of one node, many nodes), and the same with CR LF."""
    rng = np.random.default_rng(7)
    rows = [f"{t}.0,n{t // 40},{rng.integers(0, 400) * 5}.000,{rng.integers(0, 400) * 5}.000,15.0,"
            f"{rng.integers(100, 2_000_000) / 10_000:.4f}" for t in range(3000)]
    for eol in ("\n", "\r\n"):
        block = (eol.join(rows) + eol).encode()
        fast, ref = _scan_both(block, ["time", "node", "x", "y", "z", "range"], len(rows))
        assert fast == ref and fast[0] == 75
