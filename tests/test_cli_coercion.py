"""skyloc.cli.coercion: plain option values without pydantic give what typer's own coercion gives."""

from typing import Annotated

import pytest
import typer
import typer.main

from skyloc.cli import coercion

VALUES = [None, "0.3", "-2", "+7", "007", "1e3", "1E-2", ".5", "5.", "1_0", " 0.5 ", "0x10", "inf", "nan", "-inf",
          "1e400", "abc", "", "1.5", "12345678901234567890", "3", 0.25, 15, True, False, "true", "ü"]


def _command():
    app = typer.Typer()

    @app.command()
    def cmd(f: Annotated[float, typer.Option()] = 0.3, i: Annotated[int, typer.Option()] = 2,
            s: Annotated[str, typer.Option()] = "x", of: Annotated[float | None, typer.Option()] = None,
            bounded: Annotated[float, typer.Option(min=0.0, max=10.0)] = 1.0) -> None:
        pass

    return typer.main.get_command(app)


def _outcome(rt, value, param, ctx):
    try:
        out = rt.coerce(value, param=param, ctx=ctx)
        return "ok", type(out), out if out == out else "nan"
    except Exception as exc:  # the error typer raises (BadParameter) and its message
        return "error", type(exc), str(exc)


@pytest.mark.parametrize("name", ["f", "i", "s", "of", "bounded"])
def test_plain_values_are_typers_values_and_errors(name):
    from typer._coercion import build_runtime_param

    cmd = _command()
    ctx = cmd.make_context("cmd", [])
    param = next(p for p in cmd.params if p.name == name)
    ours = coercion.PlainValues(param.type_descriptor, build_runtime_param)
    theirs = build_runtime_param(param.type_descriptor)
    for value in VALUES:
        assert _outcome(ours, value, param, ctx) == _outcome(theirs, value, param, ctx), (name, value)


def test_install_fills_every_parameter_and_the_help_option():
    cmd = coercion.install(_command())
    ctx = cmd.make_context("cmd", ["--f", "0.5"])
    assert ctx.params["f"] == 0.5
    assert all(isinstance(p._runtime_param, coercion.PlainValues) for p in cmd.get_params(ctx))


def test_a_plan_command_imports_no_pydantic():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import sys; from skyloc.cli.main import main\n"
                          "try:\n    main(['plan', 'omni', '--precision', '0.5', '--json'])\nexcept SystemExit: pass\n"
                          "print('pydantic' in sys.modules, file=sys.stderr)"], capture_output=True, text=True,
                         timeout=300)
    assert out.stderr.strip().splitlines()[-1] == "False", out.stderr[-500:]
