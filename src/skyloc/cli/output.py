"""Output helpers shared by every command: JSON for scripts, rich tables for people, progress on stderr.

Progress is drawn as a rich bar on a terminal; when stderr is not a terminal (a log file, CI) it
is printed as a plain line at most every :attr:`settings.every <_Settings.every>` seconds, through
:func:`progress_line` (the one writer of such lines); ``skyloc --quiet`` silences it. A progress line
never comes before a refusal of the inputs: commands validate everything before the work starts.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

from .._io import atomic_write_text
from .._json import dumps, to_jsonable

__all__ = ["console", "err_console", "emit_json", "print_table", "progress", "progress_line", "to_jsonable",
           "settings", "write_json", "report_written"]


console: Any  # rich Consoles of stdout and stderr, made on first use (_console)
err_console: Any


def _console(stderr: bool = False) -> Any:
    """The rich Console of stdout (or stderr), made on first use: rich costs start-up (issue 27) and a
    ``--json`` run never prints through it. ``console`` / ``err_console`` are these (PEP 562)."""
    key = "err_console" if stderr else "console"
    made = globals().get(key)
    if made is None:
        from rich.console import Console

        made = globals()[key] = Console(stderr=stderr)
    return made


def __getattr__(name: str) -> Any:
    if name in ("console", "err_console"):
        return _console(name == "err_console")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Settings:
    """Process-wide output settings set by the app's callback (``--quiet``)."""

    quiet: bool = False
    #: Seconds between two plain progress lines (stderr not a terminal). The tests set 0: every step
    #: printed, as on the slowest machine, so what they check does not depend on the machine's speed.
    every: float = 5.0
    #: Where :func:`progress_line` writes (None: stderr); the tests record the lines here.
    progress_to: Any = None
    #: What a Ctrl-C leaves behind, said after "interrupted" (None: nothing was saved). Set by the
    #: commands that keep finished work (``reproduce``, ``sweep``: the task store).
    interrupt_note: str | None = None


settings = _Settings()


def emit_json(obj: Any) -> None:
    """Print ``obj`` as JSON on stdout (nothing else goes to stdout with --json)."""
    sys.stdout.write(dumps(to_jsonable(obj), indent=2) + "\n")  # json.dumps's text, faster (issue 27)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as JSON to ``path``, atomically."""
    return atomic_write_text(path, dumps(to_jsonable(obj), indent=2))


def print_sorties(sorties: dict) -> None:
    """The sorties of a split plan (``Sorties.to_dict()``): one row each against both limits of a charge
    (length and usable endurance), the limits and the makespan in the title.

    Sorties and drones are numbered from 1, as the mission files (``NAME_1.plan``, ...) and their
    names ("sortie 1") are; the JSON keeps list positions (from 0).
    """
    length, time_ = sorties.get("length_limit_m"), sorties.get("time_limit_s")
    parts = ([] if length is None else [f"{length / 1000:.2f} km"]) + ([] if time_ is None else [f"{time_:.0f} s"])
    limits = " and ".join(parts) or "none"
    print_table(f"{len(sorties['sorties'])} sorties ({sorties.get('method', '')}), "
                f"makespan {sorties.get('makespan_s', 0):.0f} s; limits per sortie: {limits} "
                "(numbered from 1, as the files)",
                ["sortie", "drone", "length (km)", "length margin (km)", "flight time (s)", "time margin (s)",
                 "battery"],
                [(i, x.get("drone", 0) + 1, f"{x['length_m'] / 1000:.2f}",
                  "" if x.get("length_margin_m") is None else f"{x['length_margin_m'] / 1000:+.2f}",
                  f"{x['flight_time_s']:.0f}", "" if x.get("time_margin_s") is None else f"{x['time_margin_s']:+.0f}",
                  "OK" if x.get("battery_ok") else "NOT ENOUGH")
                 for i, x in enumerate(sorties["sorties"], start=1)])


def print_table(title: str, columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Print a rich table to stdout; a narrow terminal wraps cells (``overflow="fold"``), never cuts them."""
    from rich.table import Table

    t = Table(title=title)
    for c in columns:
        t.add_column(c, justify="right" if c else "left", overflow="fold")
    for r in rows:
        t.add_row(*[_cell(v) for v in r])
    _console().print(t)


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if hasattr(v, "dtype"):
        return _cell(v.item())
    return str(v)


def report_written(paths: Sequence[str | PathLike[str] | None]) -> None:
    """List the files a command wrote (stderr, so stdout stays clean for --json)."""
    for p in paths:
        if p is not None:
            _console(True).print(f"wrote {p}", highlight=False, soft_wrap=True)


def progress_line(text: str) -> None:
    """Write one plain progress line on stderr (every throttled progress line goes through here)."""
    out = settings.progress_to or sys.stderr
    out.write(text + "\n")
    out.flush()


def stop_if_interrupted() -> None:
    """Raise, at the next step of the work, a Ctrl-C that CPython dropped (see :mod:`skyloc.cli.entry`).

    A KeyboardInterrupt raised while the import machinery runs a weakref callback is printed as
    "Exception ignored" and lost; the work would then run to its end before exiting 130.
    """
    entry = sys.modules.get("skyloc.cli.entry")
    if entry is not None and entry.interrupt_pending():
        raise KeyboardInterrupt


def progress(enabled: bool = True, every: float | None = None):
    """A progress factory ``(iterable, total=None, description='') -> iterable`` drawn on stderr.

    A rich bar on a terminal, a throttled plain line (at most every ``every`` seconds, default
    :attr:`settings.every <_Settings.every>`) otherwise; a pass-through when disabled or with ``--quiet``.
    No line is printed for the last item: the command's own output follows at once.
    """
    if not enabled or settings.quiet:
        return lambda items, total=None, description="": items
    if _console(True).is_terminal:
        from rich.progress import track

        def bar(items, total=None, description=""):
            for item in track(items, total=total, description=description or "working", console=_console(True),
                              transient=True):
                stop_if_interrupted()
                yield item

        return bar

    def lines(items, total=None, description=""):
        gap = settings.every if every is None else every
        t0 = last = time.monotonic()
        done = 0
        for item in items:
            stop_if_interrupted()
            yield item
            done += 1
            now = time.monotonic()
            if now - last >= gap and done != total:
                last = now
                eta = (now - t0) / done * (total - done) if total else None
                tail = f", about {eta:.0f} s left" if eta is not None else ""
                progress_line(f"{description or 'working'}: {done}/{total or '?'} done{tail}")

    return lines
