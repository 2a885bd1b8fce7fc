"""The task store: every finished task's result, kept under its key, never lost, never torn.

One SQLite database per results folder (``<out>/tasks.sqlite``), in WAL mode with
``synchronous=FULL``: each finished task is one transaction (one row, primary key = the task's
key of :meth:`Task.key <skyloc.experiments.tasks.Task.key>`, i.e. experiment, function,
parameters, master seed and code fingerprint). SQLite commits are atomic and durable, so a run
killed at any moment (SIGKILL, power loss) leaves every committed row whole and no partial one;
the primary key makes a duplicate impossible. A rerun reads the rows and skips those tasks. Why
SQLite rather than one file per task or Parquet parts: docs/decisions/reproduce.md.

Two runs on one store at once would compute the same tasks twice and race on the files they
write: :meth:`Store.lock` takes an exclusive ``flock`` on ``tasks.sqlite.lock`` (released by the
kernel when the process dies, so a killed run leaves no stale lock) and a second run refuses
with one line. SQLite's own locking protects the database even without it.

A row whose value cannot be decoded (a hand edit, a disk error) is reported with a warning and
its task recomputed; a database file that is not a database is moved aside with a warning.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
import time
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ..exceptions import SkylocError
from .tasks import decode

__all__ = ["Store", "StoreBusyError", "Record", "STORE_NAME"]

STORE_NAME = "tasks.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS results (
    key TEXT PRIMARY KEY,
    experiment TEXT NOT NULL,
    fn TEXT NOT NULL,
    params TEXT NOT NULL,
    seed INTEGER NOT NULL,
    code TEXT NOT NULL,
    value TEXT NOT NULL,
    seconds REAL,
    worker TEXT,
    finished REAL
)
"""


class StoreBusyError(SkylocError):
    """Another run holds the store's lock."""


@dataclass(frozen=True)
class Record:
    """One finished task as stored."""

    key: str
    experiment: str
    fn: str
    params: str
    seed: int
    code: str
    value: str
    seconds: float | None = None
    worker: str | None = None


class Store:
    """The SQLite task store of one results folder.

    Parameters
    ----------
    folder : the results folder (``--out``); the database is ``folder/tasks.sqlite``.
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path = self.folder / STORE_NAME
        self._lock_fh: IO[str] | None = None
        self._db = self._open()

    # -- opening ------------------------------------------------------------------------------

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None, check_same_thread=False)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=FULL")  # a commit survives power loss, not only SIGKILL
        db.execute(_SCHEMA)
        return db

    def _open(self) -> sqlite3.Connection:
        try:
            return self._connect()
        except sqlite3.DatabaseError as exc:
            if isinstance(exc, sqlite3.OperationalError) and "locked" in str(exc):
                raise
            aside = self.path.with_name(f"{self.path.name}.corrupt-{time.strftime('%Y%m%d-%H%M%S')}")
            for suffix in ("", "-wal", "-shm"):
                with contextlib.suppress(FileNotFoundError):
                    os.replace(f"{self.path}{suffix}", f"{aside}{suffix}")
            warnings.warn(f"{self.path} is not a readable database ({exc}); moved it to {aside.name} and "
                          "starting an empty store (its tasks will be recomputed)", RuntimeWarning, stacklevel=3)
            return self._connect()

    # -- the lock -----------------------------------------------------------------------------

    def lock(self, what: str = "skyloc") -> None:
        """Take the store's exclusive lock, or raise :class:`StoreBusyError` naming the holder."""
        import fcntl

        path = self.path.with_name(self.path.name + ".lock")
        fh = open(path, "a+", encoding="utf-8")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise StoreBusyError(
                f"{self.folder} is in use by another run ({holder}); wait for it to finish or give another "
                "--out folder.") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"{what}, pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}")
        fh.flush()
        self._lock_fh = fh

    def unlock(self) -> None:
        """Release the store's lock file."""
        if self._lock_fh is not None:
            import fcntl

            with contextlib.suppress(OSError):
                self._lock_fh.seek(0)
                self._lock_fh.truncate()
                fcntl.flock(self._lock_fh.fileno(), fcntl.LOCK_UN)
            self._lock_fh.close()
            self._lock_fh = None

    # -- reading and writing ------------------------------------------------------------------

    def get_many(self, keys: Iterable[str]) -> dict[str, Any]:
        """Decoded values of the stored ``keys`` (missing keys absent; unreadable ones warned, absent)."""
        keys = list(keys)
        out: dict[str, Any] = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            q = f"SELECT key, experiment, params, value FROM results WHERE key IN ({','.join('?' * len(chunk))})"
            for key, exp, params, value in self._db.execute(q, chunk):
                try:
                    out[key] = decode(value)
                except (ValueError, TypeError):
                    warnings.warn(f"stored result of {exp} {params} in {self.path} is unreadable; recomputing it",
                                  RuntimeWarning, stacklevel=2)
        return out

    def put(self, records: Iterable[Record]) -> None:
        """Write ``records`` in one transaction (all or none), replacing rows of the same key."""
        rows = [(r.key, r.experiment, r.fn, r.params, int(r.seed), r.code, r.value, r.seconds, r.worker,
                 time.time()) for r in records]
        if not rows:
            return
        self._db.execute("BEGIN IMMEDIATE")
        try:
            self._db.executemany("INSERT OR REPLACE INTO results VALUES (?,?,?,?,?,?,?,?,?,?)", rows)
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def records(self, experiment: str | None = None) -> Iterator[Record]:
        """Every stored record (of ``experiment``), in key order."""
        q = "SELECT key, experiment, fn, params, seed, code, value, seconds, worker FROM results"
        args: tuple = ()
        if experiment is not None:
            q += " WHERE experiment = ?"
            args = (experiment,)
        for row in self._db.execute(q + " ORDER BY key", args):
            yield Record(*row)

    def count(self) -> int:
        """Number of stored results."""
        return int(self._db.execute("SELECT COUNT(*) FROM results").fetchone()[0])

    def seconds(self, keys: Iterable[str]) -> dict[str, float]:
        """Recorded compute time of stored tasks (for scheduling long tasks first)."""
        keys = list(keys)
        out: dict[str, float] = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            q = f"SELECT key, seconds FROM results WHERE key IN ({','.join('?' * len(chunk))})"
            out.update({k: s for k, s in self._db.execute(q, chunk) if s is not None})
        return out

    def close(self) -> None:
        """Unlock and close the database."""
        self.unlock()
        with contextlib.suppress(sqlite3.Error):
            self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
