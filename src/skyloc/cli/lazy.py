"""Lazy command loading: ``skyloc --help`` and ``skyloc plan omni`` import only what they run.

Every command module (:data:`skyloc.cli.main.COMMAND_MODULES`) keeps its ``register(app, groups)``.
The root app and the shared groups (``plan``, ``simulate``) are :class:`LazyGroup` s: they list
their commands from the static table :data:`skyloc.cli.commands_table.COMMANDS` (path ->
module, short help, whether it is a group) and import a module, and run its ``register`` on a scratch app, only when
one of its commands is invoked (or completed). Help listings show the table's text without
importing any command module. A command module missing from the table still works: an unknown name loads
every module the table does not cover. A planner another package registers through the entry point
group ``skyloc.planners`` is in no table: ``skyloc plan NAME`` / ``skyloc simulate NAME`` of a name
the table does not know asks the planner registry (which loads the entry points) and, for a
registered planner, builds the command from its entry (:data:`PLANNER_MODULE`'s ``register`` makes
one for every registered planner). The ``plan``/``simulate`` help listings add those planners after the
table's commands (:func:`_plugin_listing`; loading the registry and its entry points, ~0.2 s, is paid
by those two help screens; ``skyloc --help`` and commands that use no planner never load them, a
``plan``/``simulate`` run loads the registry anyway).
Regenerate the table after adding or renaming a command:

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
#: The command module whose ``register`` builds ``plan NAME`` / ``simulate NAME`` for every registered planner.
PLANNER_MODULE = "planners"


def _modules() -> list[str]:
    from .main import COMMAND_MODULES

    return list(COMMAND_MODULES)


def build_module(module: str, only: tuple[str, str] | None = None) -> dict[str, dict[str, Any]]:
    """Import ``skyloc.cli.<module>``, run its ``register`` on a scratch app and return its commands.

    Returns {group: {name: click command}}, group "" being the root.
    ``only=(group, name)``: convert that command alone (typer builds every parameter of every command
    it converts: about 0.1 s for the 19 commands of ``planners``, as much as importing numpy). The
    module registers once per process either way, so aliases share their callbacks.
    """
    key = module if only is None else f"{module}:{only[0]}:{only[1]}"
    got = _BUILT.get(key) or (_BUILT.get(module) if only is not None else None)
    if got is not None:
        return got
    if module not in _REGISTERED:
        mod = importlib.import_module(f"{__package__}.{module}")
        from .output import stop_if_interrupted

        stop_if_interrupted()                       # a Ctrl-C the import machinery dropped: stop before the work
        _REGISTERED[module] = _scratch()
        mod.register(*_REGISTERED[module])
    app, groups = _REGISTERED[module]
    if only is not None:
        app, groups = _only(app, groups, *only)
    root = coercion.install(typer.main.get_command(app))  # plain values without pydantic (start-up)
    out: dict[str, dict[str, Any]] = {"": {}}
    for name, cmd in cast(Any, root).commands.items():  # typer's app with callback: a click Group
        if name in SHARED_GROUPS:
            out[name] = dict(cmd.commands)
        else:
            out[""][name] = cmd
    _BUILT[key] = out
    return out


_REGISTERED: dict[str, tuple[typer.Typer, dict[str, typer.Typer]]] = {}   # module -> its scratch app, registered


def _scratch() -> tuple[typer.Typer, dict[str, typer.Typer]]:
    """An empty root app (a group even with one command) holding the shared groups."""
    app = typer.Typer(context_settings=_CONTEXT, rich_markup_mode=None)
    app.callback()(lambda: None)
    groups = {g: typer.Typer(context_settings=_CONTEXT, rich_markup_mode=None) for g in SHARED_GROUPS}
    for g, sub in groups.items():
        sub.callback()(lambda: None)
        app.add_typer(sub, name=g)
    return app, groups


def _only(app: typer.Typer, groups: dict[str, typer.Typer], group: str, name: str):
    """A scratch app with the one command (or group) ``group name`` of the registered ``app``."""
    def named(info: Any) -> str | None:
        return info.name or (typer.main.get_command_name(info.callback.__name__) if info.callback else None)

    new_app, new_groups = _scratch()
    for g, sub, new in [("", app, new_app), *((g, groups[g], new_groups[g]) for g in SHARED_GROUPS)]:
        if g != group:
            continue
        new.registered_commands = [c for c in sub.registered_commands if named(c) == name]
        new.registered_groups += [t for t in sub.registered_groups
                                  if t.name not in (SHARED_GROUPS if g == "" else ()) and t.name in (name, None)]
    return new_app, new_groups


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
        # the eager order: commands, then groups (the app's own, then the modules'), then plugins' planners
        entries = self._entries()
        own = list(super().list_commands(ctx))
        names = [n for n, e in entries.items() if not e[2] and n not in own]
        names += own + [n for n, e in entries.items() if e[2] and n not in own]
        if self._placeholders:
            names += [n for n in _plugin_listing(self.lazy_prefix.strip()) if n not in names]
        return names

    def get_command(self, ctx: Any, name: str) -> Any:
        cmd = super().get_command(ctx, name)
        if cmd is not None:
            return cmd
        entry = self._entries().get(name)
        if entry is not None and self._placeholders:
            placeholder = typer.core.TyperGroup if entry[2] else typer.core.TyperCommand
            return placeholder(name=name, help=entry[1], short_help=entry[1])
        plugin = _plugin_listing(self.lazy_prefix.strip()).get(name) if self._placeholders else None
        if plugin is not None:
            return typer.core.TyperCommand(name=name, help=plugin, short_help=plugin)
        group = self.lazy_prefix.strip()
        mods = [entry[0]] if entry is not None else [m for m in _modules() if m not in _covered()]
        for m in mods:
            cmd = build_module(m, (group, name)).get(group, {}).get(name)
            if cmd is not None:
                return cmd
        return _plugin_command(group, name) if entry is None and group in SHARED_GROUPS else None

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


def _plugin_listing(group: str) -> dict[str, str]:
    """{name: short help} of the planners other packages register, for the ``plan``/``simulate`` listings.

    Help screens only: it loads the registry and the entry points (~0.2 s), which ``skyloc --help``
    and the commands that use no planner never pay (a ``plan``/``simulate`` run loads the registry
    for its own command anyway). The text is the one
    :mod:`skyloc.cli.planners` gives the command, with the package that registered it.
    """
    if group not in SHARED_GROUPS:
        return {}
    from ..workflows.registry import get_planner, planner_names, planner_origin

    known = {k.split(" ", 1)[1] for k in _table() if k.startswith(group + " ")}
    out = {}
    for name in planner_names():
        entry = get_planner(name)
        if name in known or entry.has("secure") or (group == "simulate" and entry.simulate is None):
            continue
        out[name] = f"{entry.title or name} ({entry.section or 'plugin'}), from {planner_origin(name)}."
    return out


def _plugin_command(group: str, name: str) -> Any:
    """``plan NAME`` / ``simulate NAME`` of a planner registered by another package (entry point), or None."""
    from ..workflows.registry import planner_names

    if name not in planner_names():             # loads the built-in planners and the entry points
        return None
    cmd = build_module(PLANNER_MODULE).get(group, {}).get(name)
    if cmd is None and PLANNER_MODULE in _REGISTERED:  # built before the plugin registered (one process, many runs)
        for key in [k for k in _BUILT if k.split(":")[0] == PLANNER_MODULE]:
            del _BUILT[key]
        del _REGISTERED[PLANNER_MODULE]                 # register again: the registry has the plugin now
        cmd = build_module(PLANNER_MODULE).get(group, {}).get(name)
    return cmd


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
