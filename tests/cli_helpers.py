"""Helpers shared by test modules (not a test module itself)."""

import contextlib
import io

from skyloc.cli.main import main


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """Run ``skyloc ARGV`` in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(argv)
            code = 0
        except SystemExit as e:
            code = int(e.code or 0)
    return code, out.getvalue(), err.getvalue()
