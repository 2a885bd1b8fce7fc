"""Output files that are never lost or half written.

Every file skyloc writes (``--out``, ``--plot``, experiment tables and figures, caches, mission
exports) goes through this module: the bytes are written to a temporary file *in the target
folder* (same file system, so the final rename is atomic), flushed and fsynced, then renamed
over the target with :func:`os.replace`. A full disk, a killed process or a Ctrl-C leaves the
previous file intact and no partial file behind.

:func:`check_writable` validates an output path *before* long work starts, so a typo in a
folder name fails in a second, not after an hour of simulation.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from .exceptions import OutputError

if TYPE_CHECKING:  # an annotation only: matplotlib is loaded by the commands that plot
    from matplotlib.figure import Figure

__all__ = ["atomic_output", "atomic_write_bytes", "atomic_write_text", "check_writable", "ensure_folder",
           "save_figure"]


def check_writable(path: str | os.PathLike, option: str = "--out", suffixes: tuple[str, ...] = ()) -> Path:
    """Check that ``path`` can be written as a file; return it as a :class:`~pathlib.Path`.

    Parameters
    ----------
    path : the output file.
    option : the CLI option that named it (used in the message).
    suffixes : accepted suffixes (lower case, with the dot), e.g. ``(".png",)``; empty: any.

    Raises
    ------
    OutputError
        the folder is missing or not writable, the path is a folder, or the suffix is wrong.
    """
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise OutputError(f"{option} {p}: expected a file ending in {' or '.join(suffixes)}.")
    if p.is_dir():
        raise OutputError(f"{option} {p} is a folder; give a file name inside it.")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{option} {p}: folder {parent} does not exist; create it first.")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {p}: folder {parent} is not writable.")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"{option} {p} exists and is not writable.")
    return p


def ensure_folder(path: str | os.PathLike, option: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents), or raise :class:`OutputError` in one line.

    For commands writing several files (``demo``, ``reproduce``): checked before any work, so a
    bad ``--out`` (an existing file, an unwritable place) never fails after the work was done.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{option} {p} is a file, not a folder; give a folder (it is created if missing).")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {p}: cannot create the folder ({exc.strerror or exc}); give a writable "
                          "place.") from None
    probe = p / ".skyloc-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"{option} {p}: the folder is not writable ({exc.strerror or exc}).") from None
    return p


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Context manager yielding a file object whose content replaces ``path`` only on success.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_output(d / "a.txt") as fh:
    ...     _ = fh.write("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """
    target = Path(path)
    binary = "b" in mode
    if target.exists() and not target.is_file():
        # A device or pipe (/dev/null, /dev/full, a FIFO): write through it; renaming over it
        # would replace the device node itself.
        with _translated(target):
            with open(target, mode, **_text_kw(binary, encoding)) as fh:
                yield fh
        return
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    try:
        # mkstemp creates the file 0600: give it the mode a plain open() would (the replaced file's, or
        # 0666 less the umask), so that an atomic write does not change who may read the result
        os.chmod(tmp, _mode_for(target))
        with os.fdopen(fd, mode, **_text_kw(binary, encoding)) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        _discard(tmp)
        if isinstance(exc, OSError):
            raise _output_error(target, exc) from None
        raise


def _output_error(target: Path, exc: OSError) -> OutputError:
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return OutputError(f"No space left to write {target}; the previous file (if any) is intact.")
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return OutputError(f"Cannot write {target}: permission denied.")
    return OutputError(f"Cannot write {target}: {exc.strerror or exc}.")


@contextlib.contextmanager
def _translated(target: Path) -> Iterator[None]:
    try:
        yield
    except OSError as exc:
        raise _output_error(target, exc) from None


def _text_kw(binary: bool, encoding: str | None) -> dict[str, Any]:
    return {} if binary else {"encoding": encoding}


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _discard(tmp: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; return the path."""
    with atomic_output(path, "w", encoding) as fh:
        fh.write(text)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_output(path, "wb", None) as fh:
        fh.write(data)
    return Path(path)


def save_figure(fig: Figure, path: str | os.PathLike, dpi: int = 130) -> Path:
    """Save a matplotlib figure as PNG to ``path`` atomically (the format does not depend on the name)."""
    with atomic_output(path, "wb", None) as fh:
        fig.savefig(fh, dpi=dpi, bbox_inches="tight", format="png")
    return Path(path)
