"""Start-up (issue 27): the CLI imports a command's module only when it runs, and no numba / scipy /
matplotlib / pandas before a kernel needs them; the lazy-loading table matches the modules."""

import subprocess
import sys

import pytest

HEAVY = ("numba", "scipy", "matplotlib", "pandas")


def _imported(args):
    """Top-level package names imported by ``python -X importtime -m skyloc ARGS`` (from its stderr)."""
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "skyloc", *args], capture_output=True,
                         text=True, timeout=300)
    names = set()
    for line in out.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return out, names


@pytest.mark.parametrize("args", [["--help"], ["-h"], ["plan", "--help"], ["simulate", "--help"]])
def test_help_imports_no_heavy_module(args):
    out, names = _imported(args)
    assert out.returncode == 0
    assert not names & set(HEAVY), sorted(names & set(HEAVY))


def test_plan_omni_imports_no_numba_matplotlib_pandas():
    out, names = _imported(["plan", "omni", "--json"])
    assert out.returncode == 0
    assert not names & {"numba", "matplotlib", "pandas"}


#: What a flat plan command must not load (issue 27: each costs as much as numpy or more): the compiled
#: kernels, scipy beyond its package (planning/roots.py loads brentq alone), geodesy and polygons (no
#: field on the command line), typer's pydantic coercion (cli/coercion.py), numpy's masked arrays, rich (--json).
NOT_FOR_A_PLAN = ("numba", "matplotlib", "pandas", "scipy.optimize", "scipy.spatial", "scipy.sparse", "scipy.special",
                  "pyproj", "shapely", "pydantic", "numpy.ma", "rich")


@pytest.mark.parametrize("args", [["plan", "omni", "--json"], ["plan", "dir", "--json"],
                                  ["plan", "omni", "--precision", "0.5", "--area", "800x300", "--json"]])
def test_plan_commands_import_only_what_they_run(args):
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "skyloc", *args], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0
    modules = {line.rsplit("|", 1)[1].strip() for line in out.stderr.splitlines()
               if line.startswith("import time:") and "|" in line}
    loaded = sorted(m for m in modules if any(m == n or m.startswith(n + ".") for n in NOT_FOR_A_PLAN))
    assert not loaded, loaded


def test_help_lists_every_command_with_its_help():
    from skyloc.cli.commands_table import COMMANDS
    from skyloc.cli.lazy import command_table

    assert command_table() == COMMANDS, ("regenerate: python -m skyloc.cli.lazy > "
                                         "src/skyloc/cli/commands_table.py")
    out = subprocess.run([sys.executable, "-m", "skyloc", "--help"], capture_output=True, text=True,
                         timeout=300, env={**__import__("os").environ, "COLUMNS": "200"})
    for path, (_, help_, _) in COMMANDS.items():
        if " " not in path:
            assert path in out.stdout
            assert help_.split()[0] in out.stdout


def test_every_command_module_is_in_the_table():
    from skyloc.cli.commands_table import COMMANDS
    from skyloc.cli.lazy import build_module
    from skyloc.cli.main import COMMAND_MODULES

    covered = {m for m, _, _ in COMMANDS.values()}
    for m in COMMAND_MODULES:
        assert m in covered or not build_module(m), f"{m}: regenerate src/skyloc/cli/commands_table.py"


def test_a_lazily_loaded_command_runs(tmp_path):
    out = subprocess.run([sys.executable, "-m", "skyloc", "precision", "--json"], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and out.stdout.strip().startswith("{")
    bad = subprocess.run([sys.executable, "-m", "skyloc", "no-such-command"], capture_output=True, text=True,
                         timeout=300)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_a_command_built_alone_is_the_command_of_its_whole_module(monkeypatch):
    """A lazy group converts only the command it runs (issue 27): the same parameters, help and callback
    as when its module's every command is converted."""
    from skyloc.cli import lazy
    from skyloc.cli.commands_table import COMMANDS

    paths = [(path.rpartition(" ")[0], path.rpartition(" ")[2], module) for path, (module, _, _) in COMMANDS.items()
             if path.rpartition(" ")[0] in ("", *lazy.SHARED_GROUPS)]   # not inside a module's own group
    monkeypatch.setattr(lazy, "_BUILT", {})            # nothing built yet: each command alone, then the modules
    alone = {(g, n): lazy.build_module(m, (g, n))[g] for g, n, m in paths}
    for g, n, m in paths:
        one, full = alone[g, n], lazy.build_module(m)[g][n]
        assert list(one) == [n], (g, n)
        cmd = one[n]
        assert [(p.name, p.opts, p.default) for p in cmd.params] == [(p.name, p.opts, p.default) for p in full.params]
        def fn(c):
            return getattr(c.callback, "__wrapped__", c.callback)

        assert cmd.help == full.help and fn(cmd) is fn(full), (g, n)
        assert sorted(getattr(cmd, "commands", {})) == sorted(getattr(full, "commands", {})), (g, n)
    assert len(paths) > 20
