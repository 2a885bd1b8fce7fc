"""The ``skyloc`` console entry point: a Ctrl-C while the CLI is still starting is one line and 130 too.

Importing :mod:`skyloc.cli.main` loads typer, rich and the command modules (about half a second,
several seconds on a loaded machine); a KeyboardInterrupt raised by that import would otherwise
print Python's traceback before :func:`skyloc.cli.main.main` can catch anything.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Import the app and run it (see :func:`skyloc.cli.main.main`); Ctrl-C while importing exits 130."""
    try:
        from .main import main as run
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
    return run(argv)


if __name__ == "__main__":
    main()
