"""Entry point of the ``skyloc`` command: the app, its groups, and one way errors reach a user.

Each area of the tool adds its commands from its own module (:data:`COMMAND_MODULES`); ``plan``
and ``simulate`` are groups shared by the planners, whose commands are generated from the planner
registry (:mod:`skyloc.cli.planners`). A module is imported only when one of its commands runs
(:mod:`skyloc.cli.lazy`, listing from the generated table :mod:`skyloc.cli.commands_table`). Every user
mistake -- a :class:`~skyloc.exceptions.SkylocError` or a usage error -- becomes one line on stderr and exit
code 2; Ctrl-C exits 130. No traceback reaches a user. Heavy modules are imported inside the commands, so
``skyloc --help`` is quick.
"""

from __future__ import annotations

import os
import sys

import typer

try:  # typer >= 0.20 vendors click; older releases depend on it
    from typer._click import exceptions as _click_exc
except ImportError:  # pragma: no cover - depends on the installed typer
    from click import exceptions as _click_exc  # type: ignore[no-redef]

from ..exceptions import SkylocError, caused_by_interrupt
from . import output
from .lazy import LazyGroup, LazyPlanGroup, LazySimulateGroup
from .output import settings

__all__ = ["app", "main", "COMMAND_MODULES"]

# Exit/Abort live in typer and, depending on its version, in (vendored) click too
_EXITS = tuple({typer.Exit, getattr(_click_exc, "Exit", typer.Exit)})
_ABORTS = tuple({typer.Abort, getattr(_click_exc, "Abort", typer.Abort)})

#: Modules whose ``register(app, groups)`` adds commands. After adding one (or a command), regenerate
#: the lazy-loading table: ``python -m skyloc.cli.lazy > src/skyloc/cli/commands_table.py``.
COMMAND_MODULES = ["model", "planners", "auto", "plot", "secure", "mesh", "reproduce", "sweep", "export", "localize",
                   "view", "join"]

_CONTEXT = {"help_option_names": ["-h", "--help"]}

app = typer.Typer(
    cls=LazyGroup,
    name="skyloc",
    help="Localize ground sensors with a drone ranging them over IR-UWB.",
    no_args_is_help=True,
    add_completion=True,  # skyloc --install-completion / --show-completion (bash, zsh, fish, powershell)
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings=_CONTEXT,
)


def _version(value: bool) -> None:
    if value:
        from .. import __version__  # importlib.metadata: only for --version (start-up, issue 27)

        typer.echo(f"skyloc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress output on stderr."),
) -> None:
    """Localize ground sensors with a drone ranging them over IR-UWB (precision-guaranteed paths,
    mission simulation, secure verification, directional meshes, the thesis reproduced)."""
    settings.quiet = quiet


plan_app = typer.Typer(cls=LazyPlanGroup, help="Plan a static path that guarantees a precision.",
                       no_args_is_help=True, context_settings=_CONTEXT)
simulate_app = typer.Typer(cls=LazySimulateGroup, help="Simulate localization missions on random deployments.",
                           no_args_is_help=True, context_settings=_CONTEXT)
app.add_typer(plan_app, name="plan")
app.add_typer(simulate_app, name="simulate")
GROUPS = {"plan": plan_app, "simulate": simulate_app}

# The command modules register lazily (skyloc.cli.lazy): imported when one of their commands runs.


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _interrupted() -> None:
    """Ctrl-C: one line, saying what was kept only when the command keeps finished work; exit 130."""
    note = settings.interrupt_note
    output.err_console.print("interrupted" + (f": {note}" if note else ""), highlight=False, soft_wrap=True)
    sys.exit(130)


#: The root's options a user may also give after the subcommand (``skyloc plan omni --quiet``).
_ROOT_FLAGS = ("--quiet", "-q")


def _root_flags_first(argv: list[str]) -> list[str]:
    """Move ``--quiet``/``-q`` (before any ``--``) to the front, where the root's callback reads them.

    No subcommand has an option of these names (``tests/test_cli_help.py`` checks it).
    """
    end = argv.index("--") if "--" in argv else len(argv)
    flags = [a for a in argv[:end] if a in _ROOT_FLAGS]
    return flags + [a for a in argv[:end] if a not in _ROOT_FLAGS] + argv[end:]


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point: run the app, turn every user error into one line and exit 2."""
    os.environ.setdefault("MPLBACKEND", "Agg")  # the command draws files, never windows
    settings.interrupt_note = None
    try:
        # prog_name: `python -m skyloc` completes, and names itself, as the `skyloc` command
        rc = app(args=_root_flags_first(list(sys.argv[1:] if argv is None else argv)), standalone_mode=False,
                 prog_name="skyloc")
        # outside standalone mode typer *returns* the code of an Exit (Ctrl-C becomes Exit(130))
        if isinstance(rc, int) and rc == 130:
            raise KeyboardInterrupt
        if isinstance(rc, int) and rc:
            sys.exit(rc)
    except SkylocError as exc:
        output.err_console.print(f"[red]error:[/red] {_one_line(exc)}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except _click_exc.NoArgsIsHelpError as exc:  # a group called without a command: its help
        typer.echo(exc.ctx.get_help() if exc.ctx else str(exc))
        sys.exit(0)
    except _click_exc.UsageError as exc:
        hint = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx is not None else ""
        output.err_console.print(f"[red]error:[/red] {_one_line(exc.format_message())}{hint}", highlight=False,
                          soft_wrap=True)
        sys.exit(2)
    except _EXITS as exc:
        sys.exit(exc.exit_code)
    except _ABORTS:
        output.err_console.print("interrupted", highlight=False)
        sys.exit(130)
    except KeyboardInterrupt:
        _interrupted()
    except BrokenPipeError:  # `skyloc ... | head`
        sys.exit(0)
    except Exception as exc:  # a bug, not a user mistake: one line, the traceback on demand
        if caused_by_interrupt(exc):  # Ctrl-C inside a compiled kernel comes back as a SystemError
            _interrupted()
        if os.environ.get("SKYLOC_DEBUG"):
            raise
        output.err_console.print(f"[red]internal error[/red] ({type(exc).__name__}: {_one_line(exc)}); this is a "
                                 "bug in skyloc: rerun with SKYLOC_DEBUG=1 for the traceback and report it.",
                                 highlight=False, soft_wrap=True)
        sys.exit(70)
    return 0


if __name__ == "__main__":  # pragma: no cover
    main()
