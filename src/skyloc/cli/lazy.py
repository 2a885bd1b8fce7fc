"""Lazy command loading: ``skyloc --help`` and ``skyloc plan omni`` import only what they run.

Every command module (:data:`skyloc.cli.main.COMMAND_MODULES`) keeps its ``register(app, groups)``.
The root app and the shared groups (``plan``, ``simulate``) are :class:`LazyGroup` s: they list
their commands from the static table :data:`skyloc.cli.commands_table.COMMANDS` (path ->
module, short help, whether it is a group) and import a module, and run its ``register`` on a scratch app, only when
one of its commands is invoked (or completed). Help listings show the table's text without
importing anything. A command module missing from the table still works: an unknown name loads
every module the table does not cover. Regenerate the table after adding or renaming a command:

    python -m skyloc.cli.lazy > src/skyloc/cli/commands_table.py

(``tests/test_cli_startup.py`` fails while the table and the modules disagree.)
"""

from __future__ import annotations

import importlib
from typing import Any, cast

import typer
import typer.core
import typer.main

from . import coercion

#: Groups every command module may add commands to (``groups[name]`` in ``register``).
SHARED_GROUPS = ("plan", "simulate")
_CONTEXT = {"help_option_names": ["-h", "--help"]}

_BUILT: dict[str, dict[str, dict[str, Any]]] = {}      # module -> group ("" = root) -> name -> click command


def _modules() -> list[str]:
    from .main import COMMAND_MODULES

    return list(COMMAND_MODULES)


def build_module(module: str) -> dict[str, dict[str, Any]]:
    """Import ``skyloc.cli.<module>``, run its ``register`` on a scratch app and return its commands.

    Returns {group: {name: click command}}, group "" being the root; {} for a module not written yet.
    """
    got = _BUILT.get(module)
    if got is not None:
        return got
    try:
        mod = importlib.import_module(f"{__package__}.{module}")
    except ModuleNotFoundError as exc:          # a command module not written yet
        if exc.name != f"{__package__}.{module}":
            raise
        _BUILT[module] = {}
        return {}
    from .output import stop_if_interrupted

    stop_if_interrupted()                       # a Ctrl-C the import machinery dropped: stop before the work
    app = typer.Typer(context_settings=_CONTEXT, rich_markup_mode=None)
    app.callback()(lambda: None)                # a group even with one command
    groups = {g: typer.Typer(context_settings=_CONTEXT, rich_markup_mode=None) for g in SHARED_GROUPS}
    for g, sub in groups.items():
        sub.callback()(lambda: None)
        app.add_typer(sub, name=g)
    mod.register(app, groups)
    root = coercion.install(typer.main.get_command(app))  # plain values without pydantic (start-up)
    out: dict[str, dict[str, Any]] = {"": {}}
    for name, cmd in cast(Any, root).commands.items():  # typer's app with callback: a click Group
        if name in SHARED_GROUPS:
            out[name] = dict(cmd.commands)
        else:
            out[""][name] = cmd
    _BUILT[module] = out
    return out


def _table() -> dict[str, tuple[str, str, bool]]:
    from .commands_table import COMMANDS

    return COMMANDS


class LazyGroup(typer.core.TyperGroup):
    """A typer group whose commands come from :data:`COMMANDS` and are imported on first use.

    ``lazy_prefix`` is the group's path in the table: "" for the root, "plan " for ``plan``.
    """

    lazy_prefix = ""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._placeholders = False

    def _entries(self) -> dict[str, tuple[str, str, bool]]:
        p = self.lazy_prefix
        return {k[len(p):]: v for k, v in _table().items() if k.startswith(p) and " " not in k[len(p):]}

    def get_params(self, ctx: Any) -> list[Any]:
        return coercion.fill(super().get_params(ctx))  # plain values without pydantic (start-up)

    def list_commands(self, ctx: Any) -> list[str]:
        # the eager order: commands, then groups (the app's own, then the modules')
        entries = self._entries()
        own = list(super().list_commands(ctx))
        names = [n for n, e in entries.items() if not e[2] and n not in own]
        names += own + [n for n, e in entries.items() if e[2] and n not in own]
        return names

    def get_command(self, ctx: Any, name: str) -> Any:
        cmd = super().get_command(ctx, name)
        if cmd is not None:
            return cmd
        entry = self._entries().get(name)
        if entry is not None and self._placeholders:
            placeholder = typer.core.TyperGroup if entry[2] else typer.core.TyperCommand
            return placeholder(name=name, help=entry[1], short_help=entry[1])
        group = self.lazy_prefix.strip()
        mods = [entry[0]] if entry is not None else [m for m in _modules() if m not in _covered()]
        for m in mods:
            cmd = build_module(m).get(group, {}).get(name)
            if cmd is not None:
                return cmd
        return None

    def format_help(self, ctx: Any, formatter: Any) -> None:
        self._placeholders = True                     # list from the table: import nothing
        try:
            super().format_help(ctx, formatter)
        finally:
            self._placeholders = False


class LazyPlanGroup(LazyGroup):
    lazy_prefix = "plan "


class LazySimulateGroup(LazyGroup):
    lazy_prefix = "simulate "


def _covered() -> set[str]:
    return {e[0] for e in _table().values()}


def command_table() -> dict[str, tuple[str, str, bool]]:
    """The table as the modules register it: {path: (module, short help, is a group)}, in registration order."""
    out: dict[str, tuple[str, str, bool]] = {}
    for m in _modules():
        built = build_module(m)
        for group, cmds in built.items():
            for name, cmd in cmds.items():
                path = f"{group} {name}" if group else name
                text = (cmd.short_help or cmd.help or "").split("\n\n")[0]   # what a listing shows
                out.setdefault(path, (m, text, hasattr(cmd, "commands")))
    return out


def _write() -> str:
    rows = [f"    {path!r}: ({m!r}, {help_!r}, {grp!r})," for path, (m, help_, grp) in command_table().items()]
    return ('"""Generated by ``python -m skyloc.cli.lazy``: which module registers each command, and its\n'
            'short help (read by :mod:`skyloc.cli.lazy`; checked by tests/test_cli_startup.py)."""\n\n'
            "COMMANDS = {\n" + "\n".join(rows) + "\n}\n")


if __name__ == "__main__":  # pragma: no cover
    print(_write(), end="")
