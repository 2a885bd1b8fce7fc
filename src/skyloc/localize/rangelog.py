"""The range-log format: one UWB range per CSV row, read in chunks with a report of every bad row.

Format (docs/decisions/localize.md, Sec. 1)::

    time,node,x,y,z,range[,orientation][,quality][,gamma_d][,gamma_h]        local metres
    time,node,lat,lon,alt,range[,orientation][,quality][,gamma_d][,gamma_h]  WGS84 (needs --origin)

* ``time``: seconds (any origin) or an ISO 8601 timestamp;
* ``node``: any string id of the ground node;
* ``x, y, z``: the drone's *logged* (GPS / barometer) position, z above the ground (m);
* ``range``: the measured slant distance s' (m) from the drone to the node;
* ``orientation``: register index 0..5 of Tab. 7.1 for DIR flights (empty: no orientation);
* ``quality``: any number (e.g. the UWB first-path power); carried along, not used;
* ``gamma_d``, ``gamma_h``: the bound (m) of this row's logged horizontal / vertical drone position
  error, the meaning of ``--gamma-d`` / ``--gamma-h`` (e.g. from the GPS fix's accuracy); where a row
  has one it replaces the option for that row (empty: the option).

Columns may come in any order, names are case-insensitive. Rows that cannot be used are
:class:`BadRow` (line number and reason): missing or non-numeric values, non-finite values,
negative range, altitude or position precision, an orientation that is not a register of
Tab. 7.1, bytes that are not UTF-8, too many fields, and duplicates of an earlier row. A range
shorter than the altitude is *not* a bad row: an elevated antenna right below the drone gives one
(the error model decides, :func:`skyloc.localize.certify.annulus_bounds`).
A wrong header or an empty file is an :class:`InputFileError`.
Lines with no field at all are blank lines and ignored.

:class:`RangeLogReader` streams the file in blocks of about ``chunk_rows`` rows (views of the file
mapped in memory; a numba scanner for a local log's plain blocks, pyarrow for the others; with
``threads`` > 1 the next blocks of a local log parsed ahead in threads; pandas, the reference, for
a block with something to report), so memory stays bounded whatever the size of the log;
:func:`read_range_log` reads a whole (small) log; :func:`write_range_log` writes the format from
plain arrays, atomically.
"""

from __future__ import annotations

import io
import mmap
import os
import re
import threading
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]  # numba's own dependency, no stubs
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .._io import atomic_output
from ..exceptions import InputFileError, ParameterError
from ._readkernels import (
    N_ORIENTATIONS,
    _count_newlines,
    _fill_batch,
    _put_nodes,
    _scan_kernel,
    _string_codes_kernel,
)

if TYPE_CHECKING:
    import pandas as pd
    from numpy.typing import ArrayLike

    from ..field.geodesy import LocalFrame

__all__ = [
    "BadRow",
    "LOCAL_COLUMNS",
    "OPTIONAL_COLUMNS",
    "RECORD_DTYPE",
    "RangeLog",
    "RangeLogReader",
    "WGS84_COLUMNS",
    "find_duplicates",
    "find_duplicates_reference",
    "read_range_log",
    "take_records",
    "write_range_log",
]

LOCAL_COLUMNS = ("time", "node", "x", "y", "z", "range")
WGS84_COLUMNS = ("time", "node", "lat", "lon", "alt", "range")
OPTIONAL_COLUMNS = ("orientation", "quality", "gamma_d", "gamma_h")
#: Optional columns holding a precision (m): empty means "use the option", a value must be >= 0.
PRECISION_COLUMNS = ("gamma_d", "gamma_h")
#: A first line ``# skyloc-frame {json}`` gives the local frame of x, y (``skyloc join`` writes it).
FRAME_PREFIX = "# skyloc-frame "

#: One range, as the localizer stores it (node as an integer id into ``node_names``;
#: orientation -1 when absent, quality, gamma_d, gamma_h NaN when absent).
RECORD_DTYPE = np.dtype([("line", "<i8"), ("node", "<i4"), ("time", "<f8"), ("x", "<f8"),
                         ("y", "<f8"), ("z", "<f8"), ("range", "<f8"), ("orientation", "i1"),
                         ("quality", "<f8"), ("gamma_d", "<f8"), ("gamma_h", "<f8")])

#: Extra column slots: a row with more fields than the header fills them and is reported.
_EXTRA = 4
#: At most this many bad rows are kept with their reason (all are counted).
MAX_LISTED = 100_000


class RecordPool:
    """Arrays a consumer is done with, written again by the next blocks (thread-safe).

    Memory new to a process is zeroed by the kernel page by page as it is first written: a
    10^7-row log's blocks are ~1 GB of records, node codes and name spans, ~0.4 s CPU of page
    faults and zeroing alone (perf; docs/decisions/perf.md §12e). :meth:`take` returns ``n`` rows
    of an array given back (or of a new one, with some room: blocks differ a little in rows);
    :meth:`give` takes back an array ``take`` returned and ignores any other. It holds no more
    arrays than were out at once. ``reuse=False``: every ``take`` is new memory of ``n`` rows
    exactly, ``give`` does nothing (the arrays are the caller's to keep).
    """

    def __init__(self, reuse: bool = True) -> None:
        self.reuse = reuse
        self._lock = threading.Lock()
        self._free: dict[tuple, list[np.ndarray]] = {}
        self._made: list[np.ndarray] = []

    def take(self, n: int, dtype=RECORD_DTYPE, width: int = 0) -> np.ndarray:
        """``n`` rows (of ``width`` columns if > 0) of ``dtype``, contents undefined."""
        if not self.reuse:
            return np.empty((n, width) if width else n, dtype)
        key = (np.dtype(dtype), width)
        with self._lock:
            free = self._free.setdefault(key, [])
            while free:
                base = free.pop()
                if len(base) >= n:
                    return base[:n]
                self._made = [b for b in self._made if b is not base]  # too small: let it go
            m = n + n // 16 + 16
            base = np.empty((m, width) if width else m, dtype)
            self._made.append(base)
        return base[:n]

    def give(self, arr: np.ndarray) -> None:
        """Take back an array :meth:`take` returned (no one may use it any more); others are ignored."""
        base = arr.base if arr.base is not None else arr
        with self._lock:
            if any(base is b for b in self._made):
                free = self._free[(base.dtype, base.shape[1] if base.ndim == 2 else 0)]
                if not any(base is b for b in free):
                    free.append(base)


#: Arrays for a reader without a pool: new ones, the caller's to keep.
_NEW_ARRAYS = RecordPool(reuse=False)


@dataclass(frozen=True)
class BadRow:
    """A row of the log that cannot be used: its 1-based line number in the file and why."""

    line: int
    reason: str

    def to_dict(self) -> dict:
        """The JSON form ``{"line": ..., "reason": ...}``."""
        return {"line": self.line, "reason": self.reason}


def _preamble(path: Path) -> tuple[int, dict | None]:
    """Lines starting with '#' before the header, and the frame dict of a ``# skyloc-frame`` one."""
    import json

    n, frame = 0, None
    with path.open("rb") as fh:
        for line in fh:
            if not line.startswith(b"#"):
                break
            n += 1
            text = line.decode("utf-8", "replace").strip()
            if text.startswith(FRAME_PREFIX.strip()):
                try:
                    frame = json.loads(text[len(FRAME_PREFIX.strip()):])
                except ValueError:
                    raise InputFileError(f"{path}:{n}: the skyloc-frame line is not JSON; rewrite it with "
                                         "skyloc join or remove it and pass --origin.") from None
    return n, frame


def _header(path: Path) -> tuple[list[str], str]:
    """The column names of ``path`` (lower case, stripped) and the log kind ``"local"``/``"wgs84"``."""
    if not path.is_file():
        raise InputFileError(f"Range log {path} does not exist.")
    with path.open("rb") as fh:
        first = fh.readline()
        while first.startswith(b"#"):  # preamble lines (the frame of a joined log): see _preamble
            first = fh.readline()
        rest = fh.read(1)
    expected = ",".join(LOCAL_COLUMNS)
    if not first.strip():
        raise InputFileError(f"{path} is empty: a range log starts with the header line {expected}.")
    try:
        text = first.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputFileError(f"{path}:1: the header is not UTF-8 text; save the log as UTF-8 CSV "
                             f"with the header {expected}.") from None
    cols = [c.strip().lower() for c in text.strip().split(",")]
    kind = None
    for name, req in (("local", LOCAL_COLUMNS), ("wgs84", WGS84_COLUMNS)):
        if set(req) <= set(cols):
            kind = name
            required = req
    if kind is None:
        raise InputFileError(
            f"{path}:1: wrong header {text.strip()!r}; expected {expected}[,orientation][,quality]"
            f"[,gamma_d][,gamma_h] (local metres) or {','.join(WGS84_COLUMNS)}[,...] (WGS84).")
    unknown = [c for c in cols if c not in required and c not in OPTIONAL_COLUMNS]
    dup = sorted({c for c in cols if cols.count(c) > 1})
    if unknown or dup:
        what = f"unknown column(s) {', '.join(map(repr, unknown))}" if unknown else \
            f"repeated column(s) {', '.join(map(repr, dup))}"
        raise InputFileError(f"{path}:1: {what} in the header; allowed: {','.join(required)} "
                             f"and optionally {','.join(OPTIONAL_COLUMNS)}.")
    if not rest:
        raise InputFileError(f"{path} holds a header but no ranges.")
    return cols, kind


@dataclass
class RangeLogReader:
    """Streams a range log in chunks of :data:`RECORD_DTYPE` records, collecting bad rows.

    Parameters
    ----------
    path : the CSV log.
    chunk_rows : about this many rows are parsed at a time (bounds memory).
    frame : :class:`skyloc.field.geodesy.LocalFrame` of a WGS84 log (``--origin``): lat, lon become
        local x, y; ``alt`` is metres above mean sea level when the frame knows the ground's AMSL
        altitude at the origin (``--origin LAT,LON,ALT``), else metres above the ground (like z).
    engine : ``"auto"`` (pyarrow for blocks without a bad row, pandas for the others; see
        :meth:`chunks`) or ``"pandas"`` (the reference reader alone).
    threads : blocks of a local log parsed by pyarrow at once (1: one at a time, in this thread).
    buffers : a :class:`RecordPool` the blocks' records are taken from; the consumer of :meth:`chunks`
        gives each chunk back to it once done with it (default: none, every chunk is new memory).

    Attributes (valid once :meth:`chunks` is exhausted)
    ----------
    bad_rows : list of :class:`BadRow` (the first :data:`MAX_LISTED`), ``n_bad`` all of them.
    node_names : node id strings, indexed by the integer ``node`` of the records.
    rows : data rows read (blank lines excluded), ``n_good`` usable ones, ``n_fast_rows`` of them
        read by pyarrow.

    Raises
    ------
    InputFileError
        missing or empty file, wrong header, a line with far too many fields.

    Duplicates are *not* detected here (they need all of a node's rows): use
    :func:`find_duplicates` on each node's records and :meth:`add_bad`.
    """

    path: Path
    chunk_rows: int = 1_000_000
    frame: LocalFrame | None = None
    engine: str = "auto"
    threads: int = 1
    buffers: RecordPool | None = None
    columns: list[str] = field(init=False)
    kind: str = field(init=False)
    bad_rows: list[BadRow] = field(init=False, default_factory=list)
    n_bad: int = field(init=False, default=0)
    node_names: list[str] = field(init=False, default_factory=list)
    rows: int = field(init=False, default=0)
    n_good: int = field(init=False, default=0)
    n_fast_rows: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        if self.engine not in ("auto", "pandas"):
            raise ParameterError(f"RangeLogReader: engine {self.engine!r} is not 'auto' or 'pandas'.")
        self.path = Path(self.path)
        self.columns, self.kind = _header(self.path)
        self.preamble_lines, self.frame_meta = _preamble(self.path)
        self._ids: dict[str, int] = {}
        _warm_kernels()

    @property
    def has_orientation(self) -> bool:
        """Whether the log has DIR's ``orientation`` column (register slot, Tab. 7.1)."""
        return "orientation" in self.columns

    def add_bad(self, lines: Iterable[int], reasons: Iterable[str]) -> None:
        """Record bad rows (``lines`` and ``reasons`` sequences of equal length)."""
        for ln, why in zip(lines, reasons):
            self.n_bad += 1
            if len(self.bad_rows) < MAX_LISTED:
                self.bad_rows.append(BadRow(int(ln), str(why)))

    def chunks(self) -> Iterator[np.ndarray]:
        """Yield arrays of :data:`RECORD_DTYPE` (the usable rows of each chunk, in file order).

        The file is cut into blocks of whole lines (about ``chunk_rows`` rows each). A block is
        parsed by pyarrow's multithreaded CSV reader (:meth:`_arrow_block`) and accepted only if
        every one of its rows passes every check; any block with something to report (a bad
        row, a blank line, a quoted line end, an ISO time, ...) is parsed again by the pandas
        reader (:meth:`_pandas_block`, the reference), which lists each bad row with its reason.
        ``engine="pandas"`` uses the reference for every block. With ``threads`` > 1 (a local log)
        the pyarrow parse and checks of the next blocks run in that many threads while this one is
        consumed (:func:`_arrow_parse` holds no state of the reader; node ids, counts and the pandas
        fallback are applied here, in file order): the same records as one thread, in less time.
        """
        if self.kind != "local" and self.frame is None:
            raise InputFileError(
                f"{self.path} is a WGS84 log (lat,lon,alt): give --origin LAT,LON[,ALT_AMSL] of the local frame "
                "(and --heading), or convert it to local metres (time,node,x,y,z,range).")
        arrow = _LazyArrow(self.columns) if self.engine != "pandas" else None
        # a file whose last line has no line end was cut short (a copy or a logger interrupted): its
        # last row may be a prefix of the real one, so it is a bad row, not data
        truncated = _last_byte(self.path) not in (b"\n", b"\r")
        blocks = _line_blocks(self.path, max(1, self.chunk_rows) * _BYTES_PER_ROW, self.preamble_lines)
        # pyproj's transformers are not shared across threads: a WGS84 log is parsed in this thread
        pool = (ThreadPoolExecutor(self.threads) if arrow is not None and self.threads > 1 and self.kind == "local"
                else None)
        try:
            for block, first_line, _, last, parsed in _parsed_blocks(blocks, arrow, self, truncated, pool):
                rec = None if parsed is None else self._arrow_finish(parsed)
                if rec is None:
                    rec = self._pandas_block(block, first_line, truncated and last)
                else:
                    self.n_fast_rows += len(rec)
                yield rec
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)

    def _pandas_block(self, block: bytes | memoryview, first_line: int, truncated: bool) -> np.ndarray:
        """The reference reader of one block of lines: pandas' C parser, every check of :meth:`_chunk`."""
        import pandas as pd  # only for a block with something to report: not loaded otherwise

        names = self.columns + [f"_extra{i}" for i in range(_EXTRA)]
        try:
            df = pd.read_csv(
                io.BytesIO(block), header=None, names=names, dtype={"node": str}, skip_blank_lines=False,
                keep_default_na=False, na_values=[""], encoding="utf-8", encoding_errors="replace",
                low_memory=False)
        except pd.errors.EmptyDataError:
            return np.empty(0, RECORD_DTYPE)
        except pd.errors.ParserError as exc:
            # pandas counts the lines of the block: name the line of the file
            msg = re.sub(r"line (\d+)", lambda m: f"line {int(m.group(1)) + first_line - 1}", str(exc))
            raise InputFileError(
                f"{self.path}: {msg}; every line needs the {len(self.columns)} fields of the header "
                f"{','.join(self.columns)}.".replace("Error tokenizing data. C error: ", "")) from None
        return self._chunk(df, first_line + np.arange(len(df), dtype=np.int64), truncated)

    def _arrow_block(self, block: bytes | memoryview, first_line: int, n_lines: int, arrow) -> np.ndarray | None:
        """One block by pyarrow, or None unless every line is a row that passes every check.

        The acceptance test is the conjunction of the reference's checks (:meth:`_chunk`), so an
        accepted block is one where the reference reports no bad row; pyarrow refuses (raises
        on) non-numbers, wrong field counts and bytes that are not UTF-8, and skips blank lines
        (caught by the row count), all of which go to the reference.
        """
        parsed = _arrow_parse(block, first_line, n_lines, arrow, self.columns, self.kind, self.frame)
        return None if parsed is None else self._arrow_finish(parsed)

    def _arrow_finish(self, parsed) -> np.ndarray:
        """Number the nodes of a block :func:`_arrow_parse` accepted and count its rows (file order)."""
        rec, codes, names = parsed
        _put_nodes(rec, self._id_table(names), codes)  # rec["node"] = table[codes], in one pass
        if self.buffers is not None:
            self.buffers.give(codes)
        self.rows += len(rec)
        self.n_good += len(rec)
        return rec

    # -- one chunk -------------------------------------------------------------------------
    def _chunk(self, df: pd.DataFrame, line: np.ndarray, truncated: bool = False) -> np.ndarray:
        import pandas as pd

        n = len(df)
        raw = {c: df[c] for c in df.columns}
        present = {c: raw[c].notna().to_numpy() for c in raw}
        blank = ~np.any(np.column_stack([present[c] for c in raw]), axis=1)
        reason = np.full(n, None, dtype=object)
        has = blank.copy()  # rows with a reason already (or blank): the first failing check wins

        def mark(mask, make):
            idx = np.flatnonzero(mask & ~has)
            has[idx] = True
            for i in idx:
                reason[i] = make(i)

        if truncated and n:
            last = np.zeros(n, bool)
            last[-1] = True
            mark(last & ~blank, lambda i: "no line end: the file looks truncated (the last row may be cut short)")

        extra = np.zeros(n, bool)
        for i in range(_EXTRA):
            extra |= present[f"_extra{i}"]
        n_fields = len(self.columns)
        mark(extra, lambda i: f"more than the {n_fields} fields of the header")
        for c in self.columns:
            if c in OPTIONAL_COLUMNS:
                continue
            mark(~present[c], lambda i, c=c: f"missing {c}")
        text_cols = [c for c in self.columns if raw[c].dtype == object or pd.api.types.is_string_dtype(raw[c])]
        for c in text_cols:
            s = raw[c].astype(str)
            mark(present[c] & s.str.contains("\ufffd", regex=False).to_numpy(),
                 lambda i: "bytes that are not UTF-8 text (save the log as UTF-8)")
        values = {}
        for c in self.columns:
            if c == "node":
                continue
            v, bad_num = self._numeric(c, raw[c], present[c])
            values[c] = v
            what = "neither seconds nor an ISO 8601 timestamp" if c == "time" else "not a number"
            mark(bad_num, lambda i, c=c, what=what: f"{c} {_show(raw[c].iloc[i])} is {what}")
            mark(present[c] & ~bad_num & ~np.isfinite(v), lambda i, c=c: f"{c} {_show(raw[c].iloc[i])} is not finite")
        if self.kind == "wgs84":
            la, lo = values["lat"], values["lon"]
            mark(np.abs(la) > 90, lambda i: f"latitude {la[i]:g} is outside [-90, 90] degrees")
            mark(np.abs(lo) > 180, lambda i: f"longitude {lo[i]:g} is outside [-180, 180] degrees")
            alt0 = getattr(self.frame, "origin_alt_amsl", None)
            values["z"] = values["alt"] - (alt0 if alt0 is not None else 0.0)
        s, z = values["range"], values["z"]
        mark(s < 0, lambda i: f"range {s[i]:g} m is negative")
        mark(z < 0, lambda i: f"altitude {z[i]:g} m is below the ground (z is the height above the ground)")
        for c in PRECISION_COLUMNS:
            if c in values:
                v = values[c]
                mark(present[c] & (v < 0), lambda i, c=c, v=v: f"{c} {v[i]:g} m is negative (a precision)")
        if "orientation" in values:
            o = values["orientation"]
            ok = ~present["orientation"] | ((o == np.round(o)) & (o >= 0) & (o < N_ORIENTATIONS))
            mark(~ok, lambda i: f"orientation {_show(raw['orientation'].iloc[i])} is not a register index 0..5 "
                 "(Tab. 7.1)")
        bad = has & ~blank
        self.add_bad(line[bad], reason[bad])
        good = ~bad & ~blank
        self.rows += int(n - blank.sum())
        self.n_good += int(good.sum())
        rec = np.empty(int(good.sum()), RECORD_DTYPE)
        rec["line"] = line[good]
        rec["node"] = self._node_ids(raw["node"][good])
        if self.kind == "wgs84":
            if self.frame is None:   # never: __post_init__ refuses a WGS84 log without a frame
                raise ParameterError(f"{self.path} is a WGS84 log: give --origin LAT,LON[,ALT_AMSL].")
            xy = self.frame.from_wgs84(values["lat"][good], values["lon"][good]) if good.any() else np.zeros((0, 2))
            values["x"], values["y"] = np.zeros(n), np.zeros(n)
            values["x"][good], values["y"][good] = xy[:, 0], xy[:, 1]
        for c in ("time", "x", "y", "z", "range"):
            rec[c] = values[c][good] + 0.0  # -0.0 becomes 0.0: equal values, equal bits (see _row_hash)
        rec["orientation"] = (np.nan_to_num(values["orientation"][good], nan=-1).astype(np.int8)
                              if "orientation" in values else -1)
        for c in ("quality", *PRECISION_COLUMNS):
            rec[c] = values[c][good] + 0.0 if c in values else np.nan
        return rec

    @staticmethod
    def _numeric(col: str, s: pd.Series, present: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Float values of a column and the mask of present but non-numeric entries."""
        import pandas as pd

        if pd.api.types.is_numeric_dtype(s):
            return s.to_numpy(dtype=float, na_value=np.nan), np.zeros(len(s), bool)
        v = np.array(pd.to_numeric(s, errors="coerce").to_numpy(dtype=float, na_value=np.nan))
        failed = present & np.isnan(v)
        # "nan" written as text parses to NaN: it is a number that is not finite, not text.
        nan_text = s.astype(str).str.strip().str.lower().isin(["nan", "+nan", "-nan"]).to_numpy()
        failed &= ~nan_text
        if col == "time" and failed.any():
            ts = pd.to_datetime(s[failed], format="ISO8601", utc=True, errors="coerce")
            ok = ts.notna().to_numpy()
            idx = np.flatnonzero(failed)
            if ok.any():
                epoch = pd.Timestamp(0, tz="UTC")
                v[idx[ok]] = (ts[ok] - epoch).dt.total_seconds().to_numpy()
            failed[idx[ok]] = False
        return v, failed

    def _node_ids(self, s: pd.Series) -> np.ndarray:
        import pandas as pd

        codes, uniques = pd.factorize(s.to_numpy(dtype=object))
        return self._map_ids(codes, uniques)

    def _map_ids(self, codes: np.ndarray, uniques) -> np.ndarray:
        """Integer ids of the names ``uniques[codes]`` (stripped), new names numbered in order of appearance."""
        return self._id_table(uniques)[codes] if len(codes) else np.empty(0, np.int32)

    def _id_table(self, uniques) -> np.ndarray:
        """The integer id of each of the names ``uniques`` (stripped), new names numbered in order."""
        ids = self._ids
        table = np.empty(len(uniques), np.int32)
        for j, name in enumerate(uniques):
            name = str(name).strip()
            k = ids.get(name)
            if k is None:
                k = ids[name] = len(self.node_names)
                self.node_names.append(name)
            table[j] = k
        return table


def _arrow_table(block, n_lines: int, arrow, columns: list[str]):
    """The pyarrow parse of a block and its node dictionary: ``(table, encoded nodes)``, or None if refused.

    Refused: what pyarrow cannot parse (non-numbers, wrong field counts, bytes that are not UTF-8),
    a row count other than the block's lines (blank lines), a missing value of a required column,
    a node field holding U+FFFD (the reference reports it as bytes that are not UTF-8).
    """
    arrow = arrow.get() if isinstance(arrow, _LazyArrow) else arrow
    if arrow is None:  # pragma: no cover - pyarrow is a dependency; the reference reads alone
        return None
    pa, pacsv, read_opts, parse_opts, convert_opts = arrow
    try:
        tab = pacsv.read_csv(pa.py_buffer(block), read_options=read_opts, parse_options=parse_opts,
                             convert_options=convert_opts)
    except pa.ArrowInvalid:
        return None
    if tab.num_rows != n_lines:
        return None
    if any(tab.column(c).null_count for c in columns if c not in OPTIONAL_COLUMNS):
        return None  # a missing value
    node = tab.column("node").combine_chunks()
    codes, first = _string_codes(node)
    names = node.take(pa.array(first))  # the distinct node fields: one holds U+FFFD iff some row's does
    if len(names) and pa.compute.any(pa.compute.match_substring(names, "\ufffd")).as_py():
        return None  # U+FFFD: the reference reports it as bytes that are not UTF-8
    return tab, (codes, names)


def _node_codes(enc) -> tuple[np.ndarray, list]:
    """The int32 codes of the node column and its distinct names (``(codes, names)`` of :func:`_arrow_table`)."""
    codes, names = enc
    return codes, names.to_pylist()


def _string_codes(arr) -> tuple[np.ndarray, np.ndarray]:
    """The ``dictionary_encode()`` of a pyarrow string array without nulls, as numpy.

    Returns ``(codes, first)``: int32 codes numbering the distinct strings in order of first
    appearance (arrow's dictionary order) and the row of each one's first appearance, so that
    ``arr.take(first)`` is the dictionary. One pass of :func:`_string_codes_kernel`: 2x faster than
    arrow's on a log's node column (runs of one node's rows), as fast without runs; arrow's
    ``dictionary_encode`` is the reference its test compares with.
    """
    n = len(arr)
    if not n:
        return np.empty(0, np.int32), np.empty(0, np.int64)
    _, off, data = arr.buffers()
    offsets = _readonly(np.frombuffer(off, np.int32, n + 1, arr.offset * 4))
    octets = _readonly(np.frombuffer(data, np.uint8) if data is not None else np.empty(0, np.uint8))
    codes = np.empty(n, np.int32)
    first = _string_codes_kernel(offsets, octets, codes)
    return codes, first


def _arrow_parse(block, first_line: int, n_lines: int, arrow, columns: list[str], kind: str, frame,
                 buffers: RecordPool | None = None):
    """The stateless part of :meth:`RangeLogReader._arrow_block`: (records, node codes, node names) or None.

    ``records["node"]`` is left unset; ``codes`` index ``names`` (the block's distinct node fields in
    order of appearance), numbered into the reader's ids by :meth:`RangeLogReader._arrow_finish`.
    The checks and the records are those of :func:`_arrow_parse_reference` (numpy, column by column),
    done here in one pass per record batch of pyarrow's table (:func:`_fill_batch`, numba): no
    combined column copies, no temporaries, each 77-byte record written once. A block of a local log
    in the plain form a logger writes is first tried by :func:`_scan_parse` (3x less CPU than pyarrow's
    parse); pyarrow reads whatever it leaves. The records are taken from ``buffers`` where given.
    """
    if kind == "local":
        scanned = _scan_parse(block, first_line, n_lines, columns, buffers)
        if scanned is not None:
            return scanned
    parsed = _arrow_table(block, n_lines, arrow, columns)
    if parsed is None:
        return None
    tab, enc = parsed
    geo = kind == "wgs84"
    alt0 = getattr(frame, "origin_alt_amsl", None) if geo else None
    names = ("lat", "lon", "alt") if geo else ("x", "y", "z")
    pool = buffers if buffers is not None else _NEW_ARRAYS
    rec = pool.take(tab.num_rows)
    row = 0
    for batch in tab.to_batches():
        col = {c: batch.column(c) for c in columns if c != "node"}
        opt: list[np.ndarray] = []
        for c in OPTIONAL_COLUMNS:
            a = col.get(c)
            opt += [_EMPTY_F8, _EMPTY_B1] if a is None else \
                [_floats_raw(a), _valid(a) if a.null_count else _EMPTY_B1]
        if not _fill_batch(rec, row, first_line, _floats_raw(col["time"]), _floats_raw(col[names[0]]),
                           _floats_raw(col[names[1]]), _floats_raw(col[names[2]]), _floats_raw(col["range"]),
                           geo, 0.0 if alt0 is None else float(alt0), *opt):
            pool.give(rec)
            return None
        row += batch.num_rows
    if geo and len(rec):
        xy = frame.from_wgs84(*(_floats(tab.column(c).combine_chunks()) for c in ("lat", "lon")))
        np.add(xy[:, 0], 0.0, out=rec["x"])
        np.add(xy[:, 1], 0.0, out=rec["y"])
    return (rec, *_node_codes(enc))


#: The value slots of :func:`_scan_kernel`: the five required values, then the optional columns.
_SCAN_SLOTS = ("time", "x", "y", "z", "range", *OPTIONAL_COLUMNS)
#: 10^k, exact in float64 for k <= 22 (5^22 < 2^53).
_P10 = 10.0 ** np.arange(23)
#: Most digits a scanned number may have (its integer m < 10^18 fits int64); m must also be <= 2^53.
_SCAN_DIGITS = 18
#: The largest integer m of a scanned number m / 10^f: every integer up to 2^53 is an exact double.
_SCAN_MAX_MANTISSA = 2**53


def _scan_parse(block, first_line: int, n_lines: int, columns: list[str], buffers: RecordPool | None = None):
    """(records, node codes, node names) of a block of a local log in plain form, or None: pyarrow's turn.

    Plain form: ASCII, LF or CR LF line ends, no quotes, every field present but optional ones (empty:
    absent), numbers written ``-?digits[.digits]`` whose digits make an integer m <= 2^53, and
    every row passing the checks. Such a number is m / 10^f with m and 10^f exact doubles, so one
    IEEE division is its correctly rounded value (Clinger's fast path), the value pyarrow's parser
    (fast_float, correctly rounded) gives: the records, codes and names are those of
    :func:`_arrow_parse_reference` (the test compares them). Anything else (an exponent, a '+',
    "nan", a CR, a blank line, a bad row, ...) returns None, and pyarrow and the reference decide.
    """
    octets = _readonly(np.frombuffer(block, np.uint8))
    kinds = np.array([-1 if c == "node" else _SCAN_SLOTS.index(c) for c in columns], np.int64)
    pool = buffers if buffers is not None else _NEW_ARRAYS
    rec, codes, spans = pool.take(n_lines), pool.take(n_lines, np.int32), pool.take(n_lines, np.int64, 2)
    k = _scan_kernel(octets, kinds, rec, first_line, codes, spans, _P10, _SCAN_DIGITS, _SCAN_MAX_MANTISSA)
    raw = memoryview(block)  # its slices' bytes: 5x cheaper than numpy's per name (this holds the GIL)
    names = [raw[a:b].tobytes().decode("ascii") for a, b in spans[:k].tolist()] if k >= 0 else []
    pool.give(spans)
    if k < 0:
        pool.give(rec)
        pool.give(codes)
        return None
    return rec, codes, names


_EMPTY_F8 = np.empty(0)
_EMPTY_F8.flags.writeable = False  # typed as _floats_raw's views (_readonly): one numba signature
_EMPTY_B1 = np.empty(0, bool)


def _arrow_parse_reference(block, first_line: int, n_lines: int, arrow, columns: list[str], kind: str, frame):
    """:func:`_arrow_parse` in numpy, column by column (combined columns, :func:`_usable`): its oracle."""
    parsed = _arrow_table(block, n_lines, arrow, columns)
    if parsed is None:
        return None
    tab, enc = parsed
    cols = {c: tab.column(c).combine_chunks() for c in columns if c != "node"}
    values = {c: _floats(a) for c, a in cols.items()}
    present = {c: _valid(a) for c, a in cols.items() if c in OPTIONAL_COLUMNS}
    ok = _usable(values, present, kind, frame)
    if ok is None:
        return None
    n = tab.num_rows
    rec = np.empty(n, RECORD_DTYPE)
    rec["line"] = first_line + np.arange(n, dtype=np.int64)
    for c in ("time", "x", "y", "z", "range"):
        # -0.0 becomes 0.0: equal values, equal bits (duplicates hash the bits); written in place
        # (out=: no temporary, half the time of rec[c] = ok[c] + 0.0 on these unaligned fields)
        np.add(ok[c], 0.0, out=rec[c])
    o = values.get("orientation")
    rec["orientation"] = np.nan_to_num(o, nan=-1).astype(np.int8) if o is not None else -1
    for c in ("quality", *PRECISION_COLUMNS):
        if c in values:
            np.add(values[c], 0.0, out=rec[c])
        else:
            rec[c] = np.nan
    return (rec, *_node_codes(enc))


# pyarrow's to_numpy goes through its pandas bridge, which imports pandas (~0.5 s per process): the
# two column kinds the fast path reads (float64, validity bits) are viewed from their buffers instead.
def _valid(arr) -> np.ndarray:
    """Where a pyarrow array holds a value (not null), as numpy booleans."""
    n = len(arr)
    if not arr.null_count:
        return np.ones(n, bool)
    bits = np.unpackbits(np.frombuffer(arr.buffers()[0], np.uint8), bitorder="little")
    return bits[arr.offset:arr.offset + n].astype(bool)


def _floats(arr) -> np.ndarray:
    """A float64 pyarrow array as numpy, NaN where null (what ``to_numpy(zero_copy_only=False)`` gives)."""
    n = len(arr)
    if not n:
        return np.empty(0)
    v = np.frombuffer(arr.buffers()[1], np.float64, n, arr.offset * 8)
    return np.where(_valid(arr), v, np.nan) if arr.null_count else v


def _floats_raw(arr) -> np.ndarray:
    """The value buffer of a float64 pyarrow array, viewed (read-only; undefined where null)."""
    if not len(arr):
        return _EMPTY_F8
    return _readonly(np.frombuffer(arr.buffers()[1], np.float64, len(arr), arr.offset * 8))


def _readonly(a: np.ndarray) -> np.ndarray:
    """``a`` marked read-only, whether pyarrow's buffer under it is mutable or not: one numba signature per kernel."""
    a.flags.writeable = False
    return a


def _warm_kernels() -> None:
    """Dispatch the reader's numba kernels once, on tiny inputs typed as the real ones (numba's cache).

    Called when a reader is made, before it reads: numba's first dispatch in a process (~0.4 s CPU,
    its compiler set up) then happens before :func:`skyloc.localize.solve.localize_log` forks its
    workers, which inherit it (a forked worker's warm-up: 0.43 -> 0.05 s CPU). Later calls: microseconds.
    """
    f8, b1 = _readonly(np.zeros(1)), np.ones(1, bool)
    _count_newlines(_readonly(np.zeros(1, np.uint8)))
    _string_codes_kernel(_readonly(np.array([0, 1], np.int32)), _readonly(np.zeros(1, np.uint8)), np.empty(1, np.int32))
    _fill_batch(np.empty(1, RECORD_DTYPE), 0, 2, f8, f8, f8, f8, f8, False, 0.0, f8, b1, f8, b1, f8, b1, f8, b1)
    _scan_parse(b"1,a,0,0,1,2\n", 2, 1, list(LOCAL_COLUMNS))
    _put_nodes(np.empty(1, RECORD_DTYPE), np.zeros(1, np.int32), np.zeros(1, np.int32))


def _parsed_blocks(blocks, arrow, reader, truncated: bool, pool):
    """``(block, first line, lines, last, parsed)`` for each block, ``parsed`` from :func:`_arrow_parse`.

    None where pyarrow is not used (no pyarrow, ``engine="pandas"``, a truncated last block) or
    refused the block. With a thread ``pool`` the next blocks are parsed ahead (at most one more than
    the threads in flight: memory stays bounded), and yielded in file order.
    """
    cols, kind, frame = reader.columns, reader.kind, reader.frame

    def parse(item):
        block, first_line, n_lines, last = item
        if arrow is None or (last and truncated):
            return None
        return _arrow_parse(block, first_line, n_lines, arrow, cols, kind, frame, reader.buffers)

    if pool is None:
        for item in blocks:
            yield (*item, parse(item))
        return
    ahead: deque = deque()
    for item in blocks:
        ahead.append((item, pool.submit(parse, item)))
        if len(ahead) > reader.threads:
            item0, fut = ahead.popleft()
            yield (*item0, fut.result())
    while ahead:
        item0, fut = ahead.popleft()
        yield (*item0, fut.result())


def _usable(values: dict, present: dict, kind: str, frame) -> dict | None:
    """The block's time, x, y, z, range if *every* row passes every value check of the reference, else None.

    The checks are those of :meth:`RangeLogReader._chunk` (finite values; latitude, longitude in
    range; range, altitude and precisions not negative; orientation a register 0..5 of Tab. 7.1),
    here only as one yes/no per block.
    """
    for c, v in values.items():
        fin = np.isfinite(v)
        if c in present:
            fin |= ~present[c]  # an empty optional field: no orientation, no quality
        if not fin.all():
            return None
    if kind == "wgs84":
        if (np.abs(values["lat"]) > 90).any() or (np.abs(values["lon"]) > 180).any():
            return None
        alt0 = getattr(frame, "origin_alt_amsl", None)
        z = values["alt"] - (alt0 if alt0 is not None else 0.0)
    else:
        z = values["z"]
    s = values["range"]
    if (s < 0).any() or (z < 0).any():
        return None
    for c in PRECISION_COLUMNS:
        if c in values and (present[c] & (values[c] < 0)).any():
            return None
    if "orientation" in values:
        o = values["orientation"]
        good = ~present["orientation"] | ((o == np.round(o)) & (o >= 0) & (o < N_ORIENTATIONS))
        if not good.all():
            return None
    out = {"time": values["time"], "z": z, "range": s}
    if kind == "wgs84":
        xy = frame.from_wgs84(values["lat"], values["lon"]) if len(s) else np.zeros((0, 2))
        out["x"], out["y"] = xy[:, 0], xy[:, 1]
    else:
        out["x"], out["y"] = values["x"], values["y"]
    return out


#: Bytes per row assumed when cutting the file into blocks of about ``chunk_rows`` rows.
_BYTES_PER_ROW = 48


def _line_blocks(path: Path, size: int, skip: int = 0) -> Iterator[tuple[memoryview, int, int, bool]]:
    """Cut the data lines of ``path`` (all but the header) into blocks of whole lines of about ``size`` bytes.

    Yields ``(block, first line number, lines in it, is the last block)``. Lines end with LF (or
    CR LF); the last line may have no line end. The blocks are those of :func:`_line_blocks_reference`
    (its reads of ``size`` bytes, each cut after its last line end), as zero-copy views of the file
    mapped in memory, one map per block (unmapped with its last view: memory stays bounded): pyarrow
    parses the page cache itself, no block is copied or joined, and the line ends are counted by
    :func:`_count_newlines` (bytes.count scans 6x slower).
    """
    with path.open("rb") as fh:
        for _ in range(skip + 1):  # preamble lines, the header (checked by _header)
            fh.readline()
        start, end = fh.tell(), os.fstat(fh.fileno()).st_size
        line, window = 2 + skip, start
        while start < end:
            window = min(window + size, end)  # the end of the reference's next read
            base = start - start % mmap.ALLOCATIONGRANULARITY  # a map starts on a page
            mm = mmap.mmap(fh.fileno(), window - base, access=mmap.ACCESS_READ, offset=base)
            cut = mm.rfind(b"\n", start - base) + 1
            if cut == 0:
                if window == end:  # the rest is one line with no line end: the last block
                    yield memoryview(mm)[start - base:], line, 1, True
                    return
                continue  # one line longer than the block: read on
            n = int(_count_newlines(np.frombuffer(mm, np.uint8, cut - (start - base), start - base)))
            yield memoryview(mm)[start - base:cut], line, n, base + cut == end
            line += n
            start = base + cut


def _line_blocks_reference(path: Path, size: int, skip: int = 0) -> Iterator[tuple[bytes, int, int, bool]]:
    """:func:`_line_blocks` by reads and bytes copies: its oracle."""
    eol = b"\n"
    with path.open("rb") as fh:
        for _ in range(skip):  # preamble lines
            fh.readline()
        fh.readline()  # the header (checked by _header)
        line = 2 + skip
        pending = b""
        while True:
            data = fh.read(size)
            buf = pending + data
            if not data:  # end of file: the rest is the last block
                if buf:
                    yield buf, line, buf.count(eol) + (not buf.endswith(eol)), True
                return
            cut = buf.rfind(eol) + 1
            if cut == 0:  # one line longer than the block: read on
                pending = buf
                continue
            block, pending = buf[:cut], buf[cut:]
            if not pending and not fh.peek(1):
                yield block, line, block.count(eol), True
                return
            n = block.count(eol)
            yield block, line, n, False
            line += n


def _arrow_options(columns: list[str]):
    """The pyarrow CSV reader set up for the log's columns, or None where pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.compute  # noqa: F401  (pa.compute)
        import pyarrow.csv as pacsv
    except ImportError:  # pragma: no cover - pyarrow is a dependency; the reference reads alone
        return None
    types = {c: (pa.string() if c == "node" else pa.float64()) for c in columns}
    return (pa, pacsv,
            pacsv.ReadOptions(column_names=columns, use_threads=True, block_size=1 << 22),
            pacsv.ParseOptions(newlines_in_values=False),
            pacsv.ConvertOptions(column_types=types, null_values=[""], strings_can_be_null=True,
                                 quoted_strings_can_be_null=True, check_utf8=True))


class _LazyArrow:
    """:func:`_arrow_options`, made when a block first needs pyarrow (parse threads may ask at once).

    A log in the plain form a logger writes is all read by the scanner: importing pyarrow would only
    add ~85 ms before its first block.
    """

    def __init__(self, columns: list[str]) -> None:
        self.columns, self._lock, self._made, self._opts = columns, threading.Lock(), False, None

    def get(self):
        with self._lock:
            if not self._made:
                self._opts, self._made = _arrow_options(self.columns), True
        return self._opts


def _last_byte(path: Path) -> bytes:
    with open(path, "rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1)


def _show(v) -> str:
    """A raw field as the user wrote it: 7 (not 7.0), 'abc' quoted."""
    if isinstance(v, (float, np.floating, int, np.integer)):
        return f"{float(v):g}"
    try:
        float(str(v))
        return str(v).strip()
    except ValueError:
        return repr(str(v))


_KEY_FIELDS = ("node", "time", "x", "y", "z", "range", "orientation", "quality", "gamma_d", "gamma_h")
#: Fields that may be NaN (absent): hashed and compared as +inf, so two absent values are equal.
_NAN_FIELDS = ("quality", "gamma_d", "gamma_h")


def _row_hash(rec: np.ndarray) -> np.ndarray:
    """A 64-bit hash of every field but the line (SplitMix64 finalizer over the fields' bits)."""
    h = np.zeros(len(rec), np.uint64)
    with np.errstate(over="ignore"):
        for f in _KEY_FIELDS:
            v = rec[f]
            if f in _NAN_FIELDS:
                v = np.nan_to_num(v, nan=np.inf)
            bits = np.ascontiguousarray(v.astype(np.float64) if v.dtype.kind != "f" else v).view(np.uint64)
            x = h ^ (bits + np.uint64(0x9E3779B97F4A7C15))
            x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            h = x ^ (x >> np.uint64(31))
    return h


def take_records(rec: np.ndarray, idx: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``rec[idx]`` for a contiguous record array, gathered as rows of raw bytes (into ``out`` if given).

    numpy's fancy indexing copies a structured array field by field (5x slower than ``np.take``
    of the same rows as bytes: 0.10 vs 0.02 s for 500 000 records); the result is the same bytes.
    ``out``: a contiguous record array of ``len(idx)`` rows of the same dtype.
    """
    if not rec.flags.c_contiguous or rec.dtype.hasobject:
        if out is None:
            return rec[idx]
        out[...] = rec[idx]
        return out
    raw = rec.view(np.uint8).reshape(len(rec), rec.dtype.itemsize)
    if out is None:
        return np.take(raw, idx, axis=0).view(rec.dtype).reshape(-1)
    # mode="clip": with mode="raise", numpy gathers into a temporary and copies it to ``out``;
    # valid indices are taken the same in every mode
    np.take(raw, idx, axis=0, out=out.view(np.uint8).reshape(len(idx), rec.dtype.itemsize), mode="clip")
    return out


def find_duplicates(rec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows equal in every field to an earlier row (by line): their mask and the line they repeat.

    Returns ``(dup, first_line)`` over ``rec`` (any order); ``first_line[i]`` is the line of the
    earliest equal row (-1 where not ``dup``). NaN qualities, gamma_d, gamma_h compare equal. Two
    numba passes over the records themselves (no copy of their fields): the hash of each row
    (:func:`_record_hashes`, the hash of :func:`_row_hash`), then one pass in line order over a hash
    table of the rows seen (:func:`_dup_kernel`, linear time; equal hashes confirmed field by
    field); :func:`find_duplicates_reference` (sort by hash) is its oracle.
    """
    n = len(rec)
    if n < 2:
        return np.zeros(n, bool), np.full(n, -1, np.int64)
    if n >= _ROW_BITS:  # more rows than a slot's 32 bits number (never in memory): the oracle
        return find_duplicates_reference(rec)
    h, in_line_order = _record_hashes(rec)
    # rows in file order (as the reader and the spill keep them) need no sort: an empty order
    order = np.empty(0, np.int64) if in_line_order else np.argsort(rec["line"], kind="stable")
    slot = np.zeros(1 << (2 * n - 1).bit_length(), np.uint64)  # 2^k >= 2n slots: load factor <= 1/2
    dup, first = np.empty(n, bool), np.empty(n, np.int64)
    _dup_kernel(rec, h, order, slot, dup, first)
    return dup, first


#: The low 32 bits of a slot of :func:`_dup_kernel`'s table: its row + 1 (a slot of 0 is empty); the high
#: 32 bits are those of the row's hash.
_ROW_BITS = 0xFFFFFFFF
#: Rows ahead whose slot :func:`_dup_kernel` prefetches (the table is larger than the caches).
_PREFETCH_AHEAD = 16


@intrinsic
def _prefetch(typingctx, arr, i):
    """Hint the CPU to load ``arr[i]`` into the caches (LLVM's ``llvm.prefetch``; numba has none).

    A hash table's slots are random accesses: loading the slot of a row a few rows ahead overlaps
    the cache misses (2x faster table passes at 10^6 rows).
    """
    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)
        i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = builder.module.declare_intrinsic("llvm.prefetch", [i8p], fnty)
        # read, keep in all cache levels, data cache
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()
    return types.void(arr, types.intp), codegen


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE 754 bits of a float64 as a uint64 (numba has no scalar ``view``: a register bitcast)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.uint64))
    return types.uint64(types.float64), codegen


@njit(inline="always")
def _mix(h, bits):
    """One step of :func:`_row_hash`: the SplitMix64 finalizer of ``h ^ (bits + golden ratio)``."""
    x = h ^ (bits + np.uint64(0x9E3779B97F4A7C15))
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


_MAX_FLOAT = float(np.finfo(np.float64).max)


@njit(inline="always")
def _absent(v):
    """A value of :data:`_NAN_FIELDS` as hashed and compared: ``np.nan_to_num(v, nan=np.inf)``.

    NaN (absent) becomes +inf and, as in numpy, +-inf the largest finite float of its sign.
    """
    if v != v:
        return np.inf
    if v == np.inf:
        return _MAX_FLOAT
    if v == -np.inf:
        return -_MAX_FLOAT
    return v


@njit(inline="always")
def _record_hash(r):
    """:func:`_row_hash` of one record: the fields of :data:`_KEY_FIELDS` in order, as float64 bits."""
    h = _mix(np.uint64(0), _float_bits(float(r.node)))  # type: ignore[call-arg]  # typingctx: numba's
    h = _mix(h, _float_bits(r.time))
    h = _mix(h, _float_bits(r.x))
    h = _mix(h, _float_bits(r.y))
    h = _mix(h, _float_bits(r.z))
    h = _mix(h, _float_bits(r.range))
    h = _mix(h, _float_bits(float(r.orientation)))
    h = _mix(h, _float_bits(_absent(r.quality)))
    h = _mix(h, _float_bits(_absent(r.gamma_d)))
    return _mix(h, _float_bits(_absent(r.gamma_h)))


@njit(inline="always")
def _same_key(r, q):
    """Whether two records are equal in every field of :data:`_KEY_FIELDS` (compared as the reference does)."""
    return (r.node == q.node and r.time == q.time and r.x == q.x and r.y == q.y and r.z == q.z
            and r.range == q.range and r.orientation == q.orientation and _absent(r.quality) == _absent(q.quality)
            and _absent(r.gamma_d) == _absent(q.gamma_d) and _absent(r.gamma_h) == _absent(q.gamma_h))


@njit(cache=True)
def _record_hashes(rec):
    """:func:`_row_hash` of every record, and whether the lines increase (rows in file order)."""
    n = len(rec)
    h = np.empty(n, np.uint64)
    in_order = True
    for i in range(n):
        h[i] = _record_hash(rec[i])
        if i and rec[i].line <= rec[i - 1].line:
            in_order = False
    return h, in_order


@njit(cache=True)
def _dup_kernel(rec, h, order, slot, dup, first):
    """Open addressing (linear probing) over the row hashes ``h``; ``slot`` (all 0) is the table.

    Rows are visited in line order (``order``, or the array's when empty), so the row a duplicate
    matches is the earliest equal one; only rows that are not duplicates enter the table. A slot
    holds the high half of its row's hash beside the row (:data:`_ROW_BITS`): other rows in a
    probe chain are told apart without loading their hash (one cache miss per row, prefetched).
    """
    n = len(rec)
    mask = np.uint64(len(slot) - 1)
    low = np.uint64(_ROW_BITS)
    for t in range(n):
        if t + _PREFETCH_AHEAD < n:
            ahead = order[t + _PREFETCH_AHEAD] if len(order) else t + _PREFETCH_AHEAD
            _prefetch(slot, np.intp(h[ahead] & mask))  # type: ignore[call-arg]  # typingctx: numba's
        i = order[t] if len(order) else t
        dup[i], first[i] = False, -1
        tag = h[i] & ~low
        s = h[i] & mask
        while True:
            e = slot[s]
            if e == 0:
                slot[s] = tag | np.uint64(i + 1)
                break
            if (e & ~low) == tag:
                j = np.int64(e & low) - 1
                if h[j] == h[i] and _same_key(rec[i], rec[j]):
                    dup[i], first[i] = True, rec[j].line
                    break
            s = (s + np.uint64(1)) & mask


def find_duplicates_reference(rec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows equal in every field to an earlier row (by line): their mask and the line they repeat.

    Returns ``(dup, first_line)`` over ``rec`` (any order); ``first_line[i]`` is the line of the
    earliest equal row (meaningful where ``dup``). NaN qualities compare equal. Rows are grouped
    by a hash of their fields and equal hashes confirmed field by field (sorting by hash, then
    line): the oracle of :func:`find_duplicates`.
    """
    n = len(rec)
    dup = np.zeros(n, bool)
    first = np.full(n, -1, np.int64)
    if n < 2:
        return dup, first
    h = _row_hash(rec)
    line = rec["line"]
    # rows in file order (as the reader yields them) need only a stable sort by hash
    order = (np.argsort(h, kind="stable") if np.all(line[1:] > line[:-1]) else np.lexsort((line, h)))
    hs = h[order]
    cand = np.flatnonzero(hs[1:] == hs[:-1]) + 1      # positions (in order) equal-hash to the previous
    if cand.size == 0:
        return dup, first
    r = rec[order]
    same = np.ones(cand.size, bool)
    for f in _KEY_FIELDS:
        v = np.nan_to_num(r[f], nan=np.inf) if f in _NAN_FIELDS else r[f]
        same &= v[cand] == v[cand - 1]
    d = np.zeros(n, bool)
    d[cand[same]] = True
    start = np.maximum.accumulate(np.where(~d, np.arange(n), 0))
    dup[order] = d
    first[order] = r["line"][start]
    return dup, first


@dataclass(frozen=True)
class RangeLog:
    """A whole range log in memory (small logs; the localizer streams large ones).

    records : :data:`RECORD_DTYPE` array of the usable rows (duplicates removed).
    node_names : node id strings indexed by ``records["node"]``.
    bad_rows : the first :data:`MAX_LISTED` bad rows, sorted by line; ``n_bad`` counts them all.
    has_orientation : the log has an ``orientation`` column (a DIR flight).
    """

    records: np.ndarray
    node_names: list[str]
    bad_rows: list[BadRow]
    n_bad: int
    has_orientation: bool
    rows: int


def read_range_log(path: str | os.PathLike, chunk_rows: int = 1_000_000, frame: LocalFrame | None = None,
                   engine: str = "auto") -> RangeLog:
    """Read a whole range log: usable records, node names and the bad rows (duplicates included)."""
    reader = RangeLogReader(Path(path), chunk_rows, frame, engine)
    parts = list(reader.chunks())
    rec = np.concatenate(parts) if parts else np.empty(0, RECORD_DTYPE)
    dup, first = find_duplicates(rec)
    reader.add_bad(rec["line"][dup], [f"duplicate of line {f}" for f in first[dup]])
    bad = sorted(reader.bad_rows, key=lambda b: b.line)
    return RangeLog(records=rec[~dup], node_names=reader.node_names, bad_rows=bad, n_bad=reader.n_bad,
                    has_orientation=reader.has_orientation, rows=reader.rows)


def _column(name: str, values, n: int | None) -> np.ndarray:
    a = np.asarray(values, dtype=float).reshape(-1)
    if n is not None and len(a) != n:
        raise ParameterError(f"write_range_log: '{name}' has {len(a)} entries, 'time' has {n}.")
    if not np.isfinite(a).all():
        raise ParameterError(f"write_range_log: '{name}' has non-finite values (first at row "
                             f"{int(np.flatnonzero(~np.isfinite(a))[0])}).")
    return a


def write_range_log(path: str | os.PathLike, time: ArrayLike, node: ArrayLike, x: ArrayLike, y: ArrayLike,
                    z: ArrayLike, range_: ArrayLike, orientation: ArrayLike | None = None,
                    quality: ArrayLike | None = None, chunk_rows: int = 500_000, gamma_d: ArrayLike | None = None,
                    gamma_h: ArrayLike | None = None) -> Path:
    """Write ranges in the log format (header ``time,node,x,y,z,range[,orientation][,quality][,gamma_d][,gamma_h]``).

    Atomically: the file is replaced only once completely written.

    Parameters
    ----------
    path : the CSV file to write (replaced only once completely written).
    time : (m,) seconds.
    node : (m,) node ids (anything ``str`` turns into an id without a comma or newline).
    x, y, z : (m,) the drone's logged position (local metres, z above the ground).
    range_ : (m,) measured slant distances s' (m).
    orientation : optional (m,) register index 0..5 (Tab. 7.1) of each beacon (DIR).
    quality : optional (m,) numbers.
    gamma_d, gamma_h : optional (m,) per-row bounds of the logged position's horizontal / vertical
        error (m, >= 0; NaN writes an empty field: the reader's option).

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        rows the reader would refuse (non-finite, negative range, altitude or precision,
        orientation outside 0..5), ids with a comma or newline, unequal lengths: a log written
        here is always read back without a bad row.
    """
    t = _column("time", time, None)
    m = len(t)
    cols = {"time": t}
    names = np.asarray(node, dtype=object).reshape(-1)
    if len(names) != m:
        raise ParameterError(f"write_range_log: 'node' has {len(names)} entries, 'time' has {m}.")
    names = np.array([str(v) for v in names], dtype=object)
    bad = [v for v in set(names.tolist()) if ("," in v or "\n" in v or "\r" in v or v.strip() != v or not v)]
    if bad:
        raise ParameterError(f"write_range_log: node id {bad[0]!r} is empty, has a comma, a newline or "
                             "surrounding blanks; use plain ids.")
    cols["node"] = names
    for name, v in (("x", x), ("y", y), ("z", z), ("range", range_)):
        cols[name] = _column(name, v, m)
    if (cols["z"] < 0).any():
        raise ParameterError("write_range_log: negative altitude z (z is the height above the ground).")
    if (cols["range"] < 0).any():
        raise ParameterError("write_range_log: negative range.")
    if orientation is not None:
        o = np.asarray(orientation).reshape(-1)
        if len(o) != m or not np.all((o == np.round(o)) & (o >= 0) & (o < N_ORIENTATIONS)):
            raise ParameterError("write_range_log: 'orientation' must hold one register index 0..5 (Tab. 7.1) per row.")
        cols["orientation"] = o.astype(np.int64)
    if quality is not None:
        cols["quality"] = _column("quality", quality, m)
    for name, g in (("gamma_d", gamma_d), ("gamma_h", gamma_h)):
        if g is not None:
            a = np.asarray(g, float).reshape(-1)
            if len(a) != m or np.isinf(a).any() or (a < 0).any():
                raise ParameterError(f"write_range_log: '{name}' must hold one precision >= 0 (m) or NaN per row.")
            cols[name] = a
    import pandas as pd

    df = pd.DataFrame(cols)
    with atomic_output(path, "w") as fh:
        fh.write(",".join(df.columns) + "\n")
        for lo in range(0, max(m, 1), chunk_rows):
            df.iloc[lo:lo + chunk_rows].to_csv(fh, header=False, index=False, float_format="%.6f",
                                               lineterminator="\n")
    return Path(path)


def _fmt_lines(bad: list[BadRow], n_bad: int, limit: int = 3) -> str:
    """'line 5: missing range; line 9: ...' for messages (the first ``limit``)."""
    shown = "; ".join(f"line {b.line}: {b.reason}" for b in bad[:limit])
    more = n_bad - min(limit, len(bad))
    return shown + (f"; and {more} more" if more > 0 else "")


def bad_rows_error(path, bad: list[BadRow], n_bad: int) -> InputFileError:
    """The one-line error of a log with bad rows (the CLI lists them all before it)."""
    return InputFileError(f"{path}: {n_bad} bad row{'s' if n_bad != 1 else ''} ({_fmt_lines(bad, n_bad)}); "
                          "fix them or pass --skip-bad-rows to leave them out.")

