"""The ranging device's own file: when, which node, how far, on the *ranging* clock.

Two formats, recognised from the content (docs/decisions/join.md, Sec. 4):

* **generic CSV** ``time,node,range[,fp_power][,rx_power][,antenna]`` -- ``time`` seconds on the
  ranging device's clock (any origin), ``node`` any id, ``range`` metres; ``fp_power`` and
  ``rx_power`` the first-path and total received power (dBm); ``antenna`` the index 0..5 of the
  drone antenna (DIR sector) that measured, at ``antenna`` x 60 deg counter-clockwise from the nose.
  Columns in any order, names case-insensitive.
* **arduino-dw1000** -- the serial output of the ``DW1000Ranging`` examples of the arduino-dw1000
  library (thotro/arduino-dw1000, the stack of most ESP32/Arduino DW1000 boards), one line per range
  ``from: 1786<TAB> Range: 3.01 m<TAB> RX power: -80.25 dBm``, each line prefixed by the time the
  serial logger stamped it (seconds, ``[seconds]``, ``HH:MM:SS.mmm`` or ISO 8601). Other lines the
  library prints (``ranging init; 1 device added ! ...``) are skipped and counted.

Non-line-of-sight indicator: ``rx_power - fp_power`` (dB). Decawave's APS006 Part 3 (DW1000
diagnostics for NLOS channels) reads a difference below 6 dB as likely line of sight and above
10 dB as likely NLOS; :data:`NLOS_DB` = 10 is the default cut of ``skyloc join``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..exceptions import InputFileError
from ..localize.rangelog import BadRow

__all__ = ["NLOS_DB", "RANGE_COLUMNS", "RangeSet", "read_ranges"]

#: rx_power - fp_power (dB) above which a range is taken as non-line-of-sight (APS006 Part 3).
NLOS_DB = 10.0
RANGE_COLUMNS = ("time", "node", "range")
OPTIONAL = ("fp_power", "rx_power", "antenna")


@dataclass
class RangeSet:
    """The usable rows of a ranging file, in file order, on the ranging clock."""

    time: np.ndarray
    node: np.ndarray          # int32 index into node_names
    node_names: list
    range: np.ndarray
    fp_power: np.ndarray      # NaN where absent
    rx_power: np.ndarray
    antenna: np.ndarray       # int8, -1 where absent
    line: np.ndarray          # 1-based line of each row in the file
    fmt: str
    bad_rows: list = field(default_factory=list)
    n_bad: int = 0
    ignored_lines: int = 0

    def __len__(self) -> int:
        return len(self.time)

    def subset(self, keep: np.ndarray) -> RangeSet:
        """The rows where ``keep``, same node names."""
        return RangeSet(self.time[keep], self.node[keep], self.node_names, self.range[keep], self.fp_power[keep],
                        self.rx_power[keep], self.antenna[keep], self.line[keep], self.fmt, self.bad_rows,
                        self.n_bad, self.ignored_lines)


def _sniff(path: Path) -> str:
    with path.open("rb") as fh:
        head = fh.read(8192)
    if not head.strip():
        raise InputFileError(f"Ranging file {path} is empty.")
    text = head.decode("utf-8", "replace")
    first = text.splitlines()[0].strip().lower()
    cols = [c.strip() for c in first.split(",")]
    if set(RANGE_COLUMNS) <= set(cols):
        return "csv"
    if re.search(r"from:\s*[0-9A-Fa-f]+\s+Range:", text):
        return "arduino-dw1000"
    raise InputFileError(
        f"{path}: not a ranging file skyloc reads: expected the header time,node,range[,fp_power][,rx_power]"
        f"[,antenna] or arduino-dw1000 lines 'from: ID  Range: M m  RX power: P dBm'; the first line is "
        f"{first[:60]!r}.")


def _parse_times(s: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Seconds of each entry (numbers; ISO 8601 as UNIX seconds; HH:MM:SS[.f] as seconds of the day)."""
    v = np.array(pd.to_numeric(s, errors="coerce"), dtype=float)  # a writable copy
    bad = np.isnan(v) & s.notna().to_numpy()
    if bad.any():
        idx = np.flatnonzero(bad)
        txt = s.iloc[idx].astype(str).str.strip()
        hms = txt.str.fullmatch(r"\d{1,2}:\d{2}:\d{2}(\.\d+)?").to_numpy()
        if hms.any():
            parts = txt[hms].str.split(":", expand=True).astype(float)
            v[idx[hms]] = parts[0].to_numpy() * 3600 + parts[1].to_numpy() * 60 + parts[2].to_numpy()
        rest = ~hms
        if rest.any():
            ts = pd.to_datetime(txt[rest], format="ISO8601", utc=True, errors="coerce")
            ok = ts.notna().to_numpy()
            v[idx[rest][ok]] = (ts[ok] - pd.Timestamp(0, tz="UTC")).dt.total_seconds().to_numpy()
        bad = np.isnan(v) & s.notna().to_numpy()
    return v, bad


def _check(path, cols: dict, line: np.ndarray, fmt: str, ignored: int = 0) -> RangeSet:
    """Per-row checks (one reason per bad row, the first failing), node ids, monotonic time."""
    n = len(line)
    reason = np.full(n, None, dtype=object)
    has = np.zeros(n, bool)

    def mark(mask, make):
        idx = np.flatnonzero(mask & ~has)
        has[idx] = True
        for i in idx:
            reason[i] = make(i)

    node = cols["node"]
    raw = {c: cols[c] for c in cols}
    for c in RANGE_COLUMNS:
        mark(raw[c].isna().to_numpy(), lambda i, c=c: f"missing {c}")
    t, bad_t = _parse_times(raw["time"])
    mark(bad_t, lambda i: f"time {raw['time'].iloc[i]!r} is neither seconds nor a timestamp")
    vals = {"time": t}
    for c in ("range",) + OPTIONAL:
        if c not in raw:
            continue
        v = np.array(pd.to_numeric(raw[c], errors="coerce"), dtype=float)
        present = raw[c].notna().to_numpy()
        mark(present & np.isnan(v), lambda i, c=c: f"{c} {raw[c].iloc[i]!r} is not a number")
        mark(present & ~np.isnan(v) & ~np.isfinite(v), lambda i, c=c: f"{c} {raw[c].iloc[i]} is not finite")
        vals[c] = v
    mark(~np.isfinite(t) & ~bad_t & raw["time"].notna().to_numpy(), lambda i: "time is not finite")
    s = vals["range"]
    mark(s < 0, lambda i: f"range {s[i]:g} m is negative")
    if "antenna" in vals:
        a = vals["antenna"]
        mark(np.isfinite(a) & ~((a == np.round(a)) & (a >= 0) & (a < 6)),
             lambda i: f"antenna {a[i]:g} is not a sector index 0..5")
    names = node.astype(str).str.strip()
    mark(node.notna().to_numpy() & (names == "").to_numpy(), lambda i: "empty node id")
    good = ~has
    if n and _cut_short(path):
        has[-1], reason[-1] = True, "no line end: the file looks truncated (the last row may be cut short)"
        good = ~has
    bad = [BadRow(int(line[i]), str(reason[i])) for i in np.flatnonzero(has)[:100_000]]
    tg = t[good]
    back = np.flatnonzero(np.diff(tg) < 0)
    if len(back):
        i = back[0]
        ln = line[good]
        raise InputFileError(
            f"{path}:{ln[i + 1]}: time goes backwards ({tg[i]:.6f} s at line {ln[i]}, then {tg[i + 1]:.6f} s): the "
            "ranging clock was reset or the file is not in time order; sort it, or split it at that line and "
            "join each part.")
    codes, uniques = pd.factorize(names[good].to_numpy(dtype=object))
    nan = np.full(int(good.sum()), np.nan)
    ant = vals.get("antenna")
    return RangeSet(time=tg, node=codes.astype(np.int32), node_names=[str(u) for u in uniques],
                    range=s[good], fp_power=vals["fp_power"][good] if "fp_power" in vals else nan,
                    rx_power=vals["rx_power"][good] if "rx_power" in vals else nan.copy(),
                    antenna=(np.nan_to_num(ant[good], nan=-1).astype(np.int8) if ant is not None
                             else np.full(len(nan), -1, np.int8)),
                    line=line[good], fmt=fmt, bad_rows=bad, n_bad=int(has.sum()), ignored_lines=ignored)


def _cut_short(path) -> bool:
    """The file does not end with a line end (a copy or a logger interrupted)."""
    with open(path, "rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1) not in (b"\n", b"\r")


def _read_csv(path: Path) -> RangeSet:
    with path.open("rb") as fh:
        header = fh.readline().decode("utf-8-sig", "replace")
    cols = [c.strip().lower() for c in header.strip().split(",")]
    unknown = [c for c in cols if c not in RANGE_COLUMNS + OPTIONAL]
    if unknown or len(set(cols)) != len(cols):
        what = "unknown column(s) " + ", ".join(map(repr, unknown)) if unknown else "repeated column"
        raise InputFileError(f"{path}:1: {what} "
                             f"in the header; allowed: time,node,range and optionally {','.join(OPTIONAL)}.")
    try:  # the fast path: pyarrow, typed; any irregularity goes to the reporting reader below
        import pyarrow as pa
        import pyarrow.csv as pacsv

        types = {c: (pa.string() if c == "node" else pa.float64()) for c in cols}
        tab = pacsv.read_csv(path, read_options=pacsv.ReadOptions(column_names=cols, skip_rows=1),
                             convert_options=pacsv.ConvertOptions(column_types=types, null_values=[""],
                                                                  strings_can_be_null=True))
        n = tab.num_rows
        df = {c: tab.column(c).to_pandas() for c in cols}
        lines_total = _count_lines(path)
        if lines_total != n + 1:  # blank lines: line numbers would shift
            raise ValueError
        return _check(path, df, np.arange(2, n + 2, dtype=np.int64), "csv")
    except InputFileError:
        raise
    except Exception:  # noqa: BLE001 - ArrowInvalid, a blank line, no pyarrow: the reference reads it
        pass
    df = pd.read_csv(path, header=0, names=cols, dtype=str, keep_default_na=False, na_values=[""],
                     skip_blank_lines=False, encoding_errors="replace", on_bad_lines="skip", engine="python")
    line = np.arange(2, len(df) + 2, dtype=np.int64)
    blank = df.isna().all(axis=1).to_numpy()
    df = df[~blank]
    return _check(path, {c: df[c].reset_index(drop=True) for c in cols}, line[~blank], "csv")


def _count_lines(path: Path) -> int:
    n, last = 0, b"\n"
    with path.open("rb") as fh:
        while True:
            b = fh.read(1 << 24)
            if not b:
                break
            n += b.count(b"\n")
            last = b[-1:]
    return n + (last != b"\n")


_DW = re.compile(r"^\s*\[?\s*(?P<t>[^\]\s,]+(?:[ T]\d{1,2}:\d{2}:\d{2}(?:\.\d+)?(?:[+-]\d{2}:?\d{2}|Z)?)?)?\s*\]?"
                 r"[\s,;]*(?:\S+:\s*)?from:\s*(?P<node>[0-9A-Fa-f]+)\s+Range:\s*(?P<r>\S+)\s*m"
                 r"(?:\s+RX power:\s*(?P<rx>\S+)\s*dBm)?")


def _read_dw1000(path: Path) -> RangeSet:
    rows, ignored = [], 0
    with path.open("r", encoding="utf-8", errors="replace") as fh:
        for ln, text in enumerate(fh, start=1):
            m = _DW.match(text)
            if m is None:
                ignored += bool(text.strip())
                continue
            rows.append((ln, m.group("t"), m.group("node"), m.group("r"), m.group("rx")))
    if not rows:
        raise InputFileError(f"{path}: no 'from: ID  Range: M m' line (arduino-dw1000 serial output).")
    df = pd.DataFrame(rows, columns=["line", "time", "node", "range", "rx_power"])
    return _check(path, {c: df[c] for c in ("time", "node", "range", "rx_power")}, df["line"].to_numpy(np.int64),
                  "arduino-dw1000", ignored)


def read_ranges(path: str | os.PathLike) -> RangeSet:
    """Read a ranging file (module docstring for the formats), listing bad rows; refuse a clock reset.

    Raises
    ------
    InputFileError
        missing or empty file, an unknown format or header, time going backwards.
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileError(f"Ranging file {p} does not exist.")
    kind = _sniff(p)
    rs = _read_csv(p) if kind == "csv" else _read_dw1000(p)
    if not len(rs) and not rs.n_bad:
        raise InputFileError(f"{p} holds no ranges.")
    return rs
