"""Entry point of the ``skyloc`` command: the app, error handling, ``reproduce`` and ``demo``.

Each area of the tool adds its commands from its own module (``omni``, ``dir``, ``secure``,
``mesh``), so their owners never edit this file; ``plan`` and ``simulate`` are groups shared by
the planners (``skyloc plan omni``, ``skyloc plan dir``). A :class:`~skyloc.exceptions.SkylocError` becomes one line
on stderr and exit code 2; no traceback reaches a user.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from ..exceptions import SkylocError
from . import dir as dir_cmds
from . import mesh, model, omni, secure
from .output import emit_json, err_console, print_table, progress

app = typer.Typer(
    name="skyloc",
    help="Localize ground sensors with a drone ranging them over IR-UWB.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

plan_app = typer.Typer(help="Plan a static path that guarantees a precision.", no_args_is_help=True)
simulate_app = typer.Typer(help="Simulate localization missions on random deployments.", no_args_is_help=True)
app.add_typer(plan_app, name="plan")
app.add_typer(simulate_app, name="simulate")
GROUPS = {"plan": plan_app, "simulate": simulate_app}

for _module in (model, omni, dir_cmds, secure, mesh):
    _module.register(app, GROUPS)


@app.command()
def reproduce(
    exp_id: Optional[str] = typer.Argument(None, help="Experiment id (fig3.9, tab4.1, ...) or 'all'."),
    list_: bool = typer.Option(False, "--list", help="List the experiments and exit."),
    out: Path = typer.Option(Path("results"), "--out", help="Results folder."),
    seed: int = typer.Option(0, "--seed", help="Master seed (recorded in meta.json)."),
    quick: bool = typer.Option(False, "--quick", help="Reduced sizes (what the tests run)."),
    json_: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """Reproduce a table or figure of the thesis: CSV data, PNG plot, summary.md beside the thesis."""
    from ..experiments import all_experiments, run_experiment

    if list_ or exp_id is None:
        exps = all_experiments()
        if json_:
            emit_json([{"id": e.id, "title": e.title, "chapter": e.chapter} for e in exps])
        else:
            print_table("skyloc experiments", ["id", "chapter", "title"],
                        [(e.id, e.chapter, e.title) for e in exps])
        return
    ids = [e.id for e in all_experiments()] if exp_id == "all" else [exp_id]
    results = []
    for i in ids:
        if not json_:
            err_console.print(f"[bold]{i}[/bold] running ...")
        res = run_experiment(i, out=out, seed=seed, quick=quick, progress=progress(not json_))
        results.append(res)
        if not json_:
            _print_report(res)
    if json_:
        emit_json(results[0].to_dict() if len(results) == 1 else [r.to_dict() for r in results])


def _print_report(res) -> None:
    rows = [(c.quantity, c.thesis, c.ours, c.unit,
             "" if c.holds is None else ("yes" if c.holds else "NO")) for c in res.report.comparisons]
    if rows:
        print_table(f"{res.exp_id}: {res.title}", ["quantity", "thesis", "ours", "unit", "holds"], rows)
    for n in res.report.notes:
        typer.echo(n)
    typer.echo(f"-> {res.outdir}/summary.md ({res.seconds:.1f} s)")


@app.command()
def demo(
    out: Path = typer.Option(Path("results/demo"), "--out", help="Folder for the demo's table and PNG."),
    json_: bool = typer.Option(False, "--json", help="Machine-readable output."),
) -> None:
    """The main job on built-in defaults: the error model of ch. 3 and the planners built so far."""
    from ..demo import run_demo

    result = run_demo(out)
    if json_:
        emit_json(result["json"])
        return
    for title, columns, rows in result["tables"]:
        print_table(title, columns, rows)
    for line in result["lines"]:
        typer.echo(line)


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point."""
    try:
        app(args=argv, standalone_mode=True)
    except SkylocError as exc:
        err_console.print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
        return_code = 2
        sys.exit(return_code)
    return 0


if __name__ == "__main__":  # pragma: no cover
    main()
