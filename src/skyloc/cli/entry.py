"""The ``skyloc`` console entry point: a Ctrl-C while the CLI is still starting is one line and 130 too.

Importing :mod:`skyloc.cli.main` loads typer, rich and the command modules (about half a second,
several seconds on a loaded machine); a KeyboardInterrupt raised by that import would otherwise
print Python's traceback before :func:`skyloc.cli.main.main` can catch anything. The handler also
remembers the interrupt: CPython drops an exception raised while it runs a weakref callback
(e.g. inside the import machinery), and a Ctrl-C must never be lost.
"""

from __future__ import annotations

import signal
import sys

_interrupted = False


def _on_sigint(signum, frame):  # noqa: ARG001  (the signal module's signature)
    global _interrupted
    _interrupted = True
    raise KeyboardInterrupt


def interrupt_pending() -> bool:
    """True once a Ctrl-C arrived, also one CPython dropped (raised inside a weakref callback of an import)."""
    return _interrupted


def _stop() -> None:
    sys.stderr.write("interrupted\n")
    raise SystemExit(130)


def main(argv: list[str] | None = None) -> int:
    """Import the app and run it (see :func:`skyloc.cli.main.main`); Ctrl-C while importing exits 130."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not when the shell ignores it
        signal.signal(signal.SIGINT, _on_sigint)
    try:
        from .main import main as run
    except KeyboardInterrupt:
        _stop()
    if _interrupted:  # the KeyboardInterrupt was swallowed while importing
        _stop()
    rc = run(argv)
    if _interrupted:  # ... or during the work, where main() reports it itself unless it was swallowed
        _stop()
    return rc


if __name__ == "__main__":
    main()
