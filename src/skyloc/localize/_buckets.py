"""A range log's usable rows, grouped into buckets of nodes (node id mod B) for the solve.

:class:`Buckets` keeps them in memory when the log is small enough for it, else in one file per
bucket (bounded memory for any log size); one rule decides (:func:`in_memory_rows`). In memory, the
rows are appended straight to their bucket in one reserved mapping (:func:`_scatter_kernel`), and
the worker processes, forked after the read, see them without a copy (copy-on-write). In files, the
rows are sorted by bucket and appended to each bucket's file (:meth:`Buckets._spill_to_files`, the
reference the memory path is compared with, ``tests/test_localize_parallel.py``). Either way a
bucket holds its rows in file order. docs/decisions/localize.md ("Buckets in memory") has the
measurements.
"""

from __future__ import annotations

import mmap
import os
import platform
import sys
import tempfile
from collections import deque
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from .rangelog import RECORD_DTYPE, RecordPool, take_records

#: The fewest bytes of a usable row: six non-empty fields, five separators and a line end (a last
#: line without one is a bad row, :mod:`~skyloc.localize.rangelog`): ``N`` bytes hold at most
#: ``N // 12 + 1`` rows, whatever the log.
MIN_ROW_BYTES = 12
#: The share of the memory available at the start that the rows may take in memory, at worst.
MEMORY_SHARE = 0.5
#: ``MAP_NORESERVE`` where Linux's generic value holds (Python 3.11's mmap does not name it).
_MAP_NORESERVE = 0x4000 if sys.platform.startswith("linux") and platform.machine().lower() in (
    "x86_64", "amd64", "aarch64", "arm64", "riscv64", "s390x") else 0


def memory_available() -> int | None:
    """Bytes of memory available now, or None: Linux's ``MemAvailable`` (else the free pages), and
    no more than the room left under this process's cgroup memory limit (:func:`_cgroup_room`: in a
    container the machine's memory is not ours)."""
    avail = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, AttributeError):
            return None
    room = _cgroup_room()
    return avail if room is None else min(avail, room)


def _cgroup_room(proc_cgroup: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup") -> int | None:
    """The limit minus the usage of this process's memory cgroup (v2 ``memory.max``/``memory.current``,
    v1 ``memory.limit_in_bytes``/``memory.usage_in_bytes``), or None: no limit found."""
    try:
        with open(proc_cgroup) as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    where = []
    for line in lines:
        _, ctrl, path = (line.split(":", 2) + ["", ""])[:3]
        if ctrl == "":  # v2
            where.append((os.path.join(root, path.lstrip("/")), "memory.max", "memory.current"))
        elif "memory" in ctrl.split(","):  # v1
            for base in (os.path.join(root, "memory", path.lstrip("/")), os.path.join(root, "memory")):
                where.append((base, "memory.limit_in_bytes", "memory.usage_in_bytes"))
    for base, lim, use in where:
        try:
            with open(os.path.join(base, lim)) as fh:
                text = fh.read().strip()
            if text == "max" or int(text) >= 1 << 60:
                continue
            with open(os.path.join(base, use)) as fh:
                return max(0, int(text) - int(fh.read().strip()))
        except (OSError, ValueError):
            continue
    return None


def in_memory_rows(log_bytes: int, available: int | None = None) -> int | None:
    """The rows a bucket must hold in memory for a log of ``log_bytes`` bytes, or None: files.

    The rule: in memory when even the most rows such a log can have (:data:`MIN_ROW_BYTES`) fit in
    :data:`MEMORY_SHARE` of the memory available (``available``, default :func:`memory_available`);
    the rows really stored take ~1.6 bytes per byte of a typical log (77-byte records, ~48-byte
    rows), so memory stays bounded however the rows fall into buckets.
    """
    available = memory_available() if available is None else available
    rows = log_bytes // MIN_ROW_BYTES + 1
    if not _MAP_NORESERVE or available is None or rows * RECORD_DTYPE.itemsize > MEMORY_SHARE * available:
        return None
    return rows


def _reserve(n: int, rows: int) -> tuple[mmap.mmap, np.ndarray] | None:
    """``n`` buckets of ``rows`` records as one private anonymous mapping (address space only), or None.

    ``MAP_NORESERVE``: no memory is committed for the reservation (n times the worst case), only
    the pages written take memory; transparent huge pages where the system allows them (writing a
    4 KiB page first costs a fault and its zeroing: 2 MiB ones ~2x less per byte). Private, not
    shared: the workers are forked after the rows are written and read them copy-on-write.
    """
    try:
        mm = mmap.mmap(-1, n * rows * RECORD_DTYPE.itemsize, flags=mmap.MAP_PRIVATE | _MAP_NORESERVE)
    except (OSError, ValueError, OverflowError):  # no such address space here (ulimit -v, 32 bits)
        return None
    try:
        mm.madvise(mmap.MADV_HUGEPAGE)
    except (OSError, AttributeError):  # pragma: no cover - no transparent huge pages: 4 KiB pages
        pass
    return mm, np.frombuffer(mm, RECORD_DTYPE, count=n * rows).reshape(n, rows)


@njit(cache=True, nogil=True)
def _scatter_kernel(rec, n, rows, fill, last, ordered):  # pragma: no cover - numba
    """Append each row of ``rec`` to bucket ``node % n`` of ``rows`` (at ``fill``, in order).

    ``last``/``ordered``: each bucket's last node id and whether its ids never decreased so far.
    Returns -1, or the row that found its bucket full (nothing of it or after it stored).
    """
    cap = rows.shape[1]
    for i in range(rec.shape[0]):
        node = rec[i].node
        b = node % n
        j = fill[b]
        if j == cap:
            return i
        rows[b, j] = rec[i]
        fill[b] = j + 1
        if node < last[b]:
            ordered[b] = False
        last[b] = node
    return -1


class Buckets:
    """Rows kept per bucket of nodes (node id mod B): in memory, in one file per bucket, or one list (B = 1).

    ``rows``: the rows a bucket must be able to hold in memory (:func:`in_memory_rows`), or None:
    files. Rows are added chunk by chunk in one writer thread (numba's scatter and numpy's sort
    and file writes release the GIL), so the reader numbers the next block meanwhile; chunks are
    stored in the order they were added, at most two waiting (bounded memory). A stored chunk goes
    back to ``buffers`` (the reader's :class:`~skyloc.localize.rangelog.RecordPool`); the files
    path sorts its rows into one array reused for every chunk. :meth:`parts` gives each bucket's
    rows (in memory: a view of the mapping; else the file's path) and stops the writer thread, so
    no thread of ours runs when the workers are forked.
    """

    def __init__(self, n_buckets: int, folder: str | None, buffers: RecordPool | None = None,
                 rows: int | None = None):
        self.n = n_buckets
        self.mem: list[np.ndarray] = []
        reserved = _reserve(n_buckets, rows) if n_buckets > 1 and rows else None
        self._map: mmap.mmap | None = reserved[0] if reserved is not None else None
        self._rows: np.ndarray | None = reserved[1] if reserved is not None else None
        self._fill = np.zeros(n_buckets, np.int64)
        self._last = np.full(n_buckets, -1, np.int64)
        self._ordered = np.ones(n_buckets, np.bool_)
        self.in_memory = reserved is not None
        files = n_buckets > 1 and not self.in_memory
        self.dir = tempfile.TemporaryDirectory(prefix="skyloc-log-", dir=folder) if files else None
        self.paths = [os.path.join(self.dir.name, f"b{i}.bin") for i in range(n_buckets)] if self.dir else []
        self._writer = ThreadPoolExecutor(1) if n_buckets > 1 else None
        self._pending: deque = deque()
        self._buffers = buffers
        self._sorted = np.empty(0, RECORD_DTYPE)  # the writer thread's

    def add(self, rec: np.ndarray) -> None:
        if self._writer is None:
            self.mem.append(rec)
            return
        self._pending.append(self._writer.submit(self._spill, rec))
        while len(self._pending) > 2:
            self._pending.popleft().result()

    def _spill(self, rec: np.ndarray) -> None:
        if self._rows is not None:
            full = _scatter_kernel(np.ascontiguousarray(rec), self.n, self._rows, self._fill, self._last,
                                   self._ordered)
            if full >= 0:  # pragma: no cover - in_memory_rows bounds the rows of any log
                raise RuntimeError(f"a bucket is full ({self._rows.shape[1]} rows): rows of log line "
                                   f"{rec['line'][full]} on are lost; please report this")
        else:
            self._spill_to_files(rec)
        if self._buffers is not None:
            self._buffers.give(rec)

    def _spill_to_files(self, rec: np.ndarray) -> None:
        b = (rec["node"] % self.n).astype(np.uint16 if self.n < 1 << 16 else np.int64)
        order = np.argsort(b, kind="stable")  # a radix sort for 16-bit keys; stable keeps the file order
        bounds = np.searchsorted(b[order], np.arange(self.n + 1))
        if len(self._sorted) < len(rec):
            self._sorted = np.empty(len(rec) + len(rec) // 16, RECORD_DTYPE)
        srt = take_records(rec, order, self._sorted[:len(rec)])
        for i in range(self.n):
            if bounds[i + 1] > bounds[i]:
                with open(self.paths[i], "ab") as fh:
                    srt[bounds[i]:bounds[i + 1]].tofile(fh)

    def flush(self) -> None:
        """Wait until every chunk added is stored (and raise what storing raised)."""
        while self._pending:
            self._pending.popleft().result()

    def parts(self) -> list:
        """Each bucket: its records (in memory) or the path of its spill file (read by the solver)."""
        if self._writer is None:
            return [np.concatenate(self.mem) if self.mem else np.empty(0, RECORD_DTYPE)]
        self.flush()
        self._writer.shutdown(wait=True)
        if self._rows is not None:
            return [self._rows[b, :self._fill[b]] for b in range(self.n)]
        return list(self.paths)

    def node_sorted(self) -> list[bool]:
        """Per bucket (after :meth:`parts`): whether its rows are known to come in non-decreasing node id
        order (a log written node by node), so a node's rows are one run (:func:`~skyloc.localize.solve.check_bounds`
        finds them by binary search). Known in memory; False for files and one bucket (not tracked)."""
        if self.in_memory:
            return self._ordered.tolist()
        return [False] * self.n

    def close(self) -> None:
        if self._writer is not None:
            self._writer.shutdown(wait=True, cancel_futures=True)
        if self._map is not None:
            self._rows = None
            try:
                self._map.close()
            except BufferError:  # a part is still referenced: unmapped when the last one goes
                pass
            self._map = None
        if self.dir is not None:
            self.dir.cleanup()


def load_bucket(part: str | np.ndarray) -> np.ndarray:
    """A bucket's records: ``part`` itself (in memory), or its spill file's (none when no row went to it).

    A file is mapped copy-on-write instead of read (``np.fromfile``): the pages come straight from
    the page cache where the parent wrote them, no copy into this process (~13 ms less CPU per 10^6
    rows); the solve copies the records it sorts anyway. A plain ndarray view, so numba and numpy
    see the same array type as before.
    """
    if not isinstance(part, str):
        return part
    if not os.path.exists(part) or os.path.getsize(part) == 0:
        return np.empty(0, RECORD_DTYPE)
    return np.memmap(part, RECORD_DTYPE, mode="c").view(np.ndarray)
