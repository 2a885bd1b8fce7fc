"""Several range logs as one (one per sortie or per drone): ``skyloc localize A.csv B.csv``.

A node's ranges are combined across the logs (its id names it in every log). Line numbers stay
unique: a row of the k-th log (k = 0, 1, ...) has line ``k * LINE_STRIDE + its line in that file``,
so bad rows and the lines of a triple name the file as well (``bad_rows`` reasons also start with
the file's name). Logs written by ``skyloc join`` carry their local frame (``# skyloc-frame``):
x, y of a log whose frame differs from the first one's are carried through WGS84 into the first
log's frame; z stays each sortie's height above its own take-off point (the flat-field
assumption of the range log, docs/decisions/join.md Sec. 6).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InputFileError
from .rangelog import BadRow, RangeLogReader

if TYPE_CHECKING:
    from ..field.geodesy import LocalFrame

__all__ = ["LINE_STRIDE", "ChainedReader", "open_range_logs"]

#: Line numbers of the k-th log are offset by k x this.
LINE_STRIDE = 1_000_000_000


def _frame(meta):
    if not meta:
        return None
    from ..field.geodesy import LocalFrame

    try:
        return LocalFrame.from_dict(meta)
    except Exception as exc:  # noqa: BLE001 - a hand-edited frame line
        raise InputFileError(f"the skyloc-frame line is not a local frame ({exc}).") from None


class ChainedReader:
    """The :class:`RangeLogReader` interface over several logs sharing one node numbering."""

    def __init__(self, paths: Iterable[str | os.PathLike], chunk_rows: int, frame: LocalFrame | None = None) -> None:
        self.paths = [Path(p) for p in paths]
        self.readers = [RangeLogReader(p, chunk_rows, frame) for p in self.paths]
        first = self.readers[0]
        for r in self.readers[1:]:  # one numbering of the nodes across the logs
            r._ids, r.node_names = first._ids, first.node_names
        self.frames = [_frame(r.frame_meta) for r in self.readers]
        if len(set(map(bool, self.frames))) > 1:
            which = [p.name for p, f in zip(self.paths, self.frames) if f is None]
            raise InputFileError(f"{', '.join(which)} carr{'ies' if len(which) == 1 else 'y'} no skyloc-frame line "
                                 "but the other logs do: their x, y are in different frames; join them again "
                                 "with skyloc join (or give all of them in one frame).")
        self.path = self.paths[0] if len(self.paths) == 1 else Path(", ".join(map(str, self.paths)))
        self.bad_rows: list[BadRow] = []
        self.n_bad = 0

    @property
    def frame_meta(self) -> dict | None:
        """The first log's ``# skyloc-frame`` dict (or None); the others are carried into its frame."""
        return self.readers[0].frame_meta

    @property
    def node_names(self) -> list[str]:
        """Node id strings, one numbering shared by every log."""
        return self.readers[0].node_names

    @property
    def rows(self) -> int:
        """Data rows read, over all the logs."""
        return sum(r.rows for r in self.readers)

    @property
    def n_good(self) -> int:
        """Usable rows, over all the logs."""
        return sum(r.n_good for r in self.readers)

    @property
    def n_fast_rows(self) -> int:
        """Rows read by the fast (pyarrow) path, over all the logs."""
        return sum(r.n_fast_rows for r in self.readers)

    @property
    def has_orientation(self) -> bool:
        """Whether any log has DIR's ``orientation`` column."""
        return any(r.has_orientation for r in self.readers)

    @property
    def kind(self) -> str:
        """The first log's kind (``"local"``/``"wgs84"``)."""
        return self.readers[0].kind

    @property
    def columns(self) -> list[str]:
        """The first log's column names."""
        return self.readers[0].columns

    def add_bad(self, lines: Iterable[int], reasons: Iterable[str]) -> None:
        """Record bad rows found later (duplicates), lines in the chained numbering."""
        for ln, why in zip(lines, reasons):
            self.n_bad += 1
            if len(self.bad_rows) < 100_000:
                k = int(ln) // LINE_STRIDE
                self.bad_rows.append(BadRow(int(ln), f"{self.paths[k].name}: {why}"))

    def chunks(self) -> Iterator[np.ndarray]:
        """The records of every log in turn (lines offset, x, y in the first log's frame)."""
        f0 = self.frames[0]
        for k, r in enumerate(self.readers):
            fk = self.frames[k]
            same = fk is None or (fk.origin_lat, fk.origin_lon, fk.heading_deg) == \
                (f0.origin_lat, f0.origin_lon, f0.heading_deg)
            for rec in r.chunks():
                rec["line"] += k * LINE_STRIDE
                if not same and len(rec):
                    lat, lon = fk.to_wgs84(np.column_stack([rec["x"], rec["y"]]))
                    xy = f0.from_wgs84(lat, lon)
                    rec["x"], rec["y"] = xy[:, 0], xy[:, 1]
                yield rec
            for b in r.bad_rows:
                self.n_bad += 1
                self.bad_rows.append(BadRow(b.line + k * LINE_STRIDE, f"{self.paths[k].name}: {b.reason}"))
            self.n_bad += r.n_bad - len(r.bad_rows)


def open_range_logs(path: str | os.PathLike | list | tuple, chunk_rows: int,
                    frame: LocalFrame | None = None) -> RangeLogReader | ChainedReader:
    """A :class:`RangeLogReader` for one path, a :class:`ChainedReader` for a list of several."""
    if isinstance(path, (list, tuple)):
        if len(path) == 1:
            return RangeLogReader(Path(path[0]), chunk_rows, frame)
        return ChainedReader(path, chunk_rows, frame)
    return RangeLogReader(Path(path), chunk_rows, frame)


def frame_of(reader):
    """The local frame a log declares (its ``# skyloc-frame`` line), or None."""
    return _frame(reader.frame_meta)
