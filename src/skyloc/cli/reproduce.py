"""``skyloc reproduce`` (the thesis's tables and figures) and ``skyloc demo`` (the main job on defaults).

``reproduce`` runs the task grids of the experiments on every core (``--jobs N``), on a Dask
cluster (``--scheduler tcp://HOST:8786``) or on a Dask LocalCluster (``--dask-local``), through the
store of the results folder (a rerun or a resumed run recomputes nothing finished; ``--force``
recomputes), and ``reproduce all`` writes the report (``REPORT.md``, ``report.html``).
"""

from __future__ import annotations

import contextlib
import shlex
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from ..planning.params import SEED
from .choices import completer, experiment_ids
from .common import JsonOpt, option
from .output import emit_json, err_console, print_table, progress_line, report_written, settings

__all__ = ["demo", "register", "reproduce", "RunProgress", "executor_options"]


class RunProgress:
    """Per-experiment progress on stderr: tasks done / total and the time left.

    A rich display on a terminal; plain lines at most every ``every`` seconds otherwise (a log, CI);
    nothing with ``skyloc --quiet`` or ``--json``.
    """

    def __init__(self, enabled: bool = True, every: float | None = None):
        self.enabled = enabled and not settings.quiet
        self.every = settings.every if every is None else every
        self._rich = None
        self._ids: dict[str, Any] = {}  # rich TaskIDs
        self._state: dict[str, list] = {}  # exp -> [done, total, t_first, reused]
        self._last = 0.0
        self._t0 = time.monotonic()
        if self.enabled and err_console.is_terminal:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._rich = Progress(TextColumn("{task.description:<8}"), BarColumn(), MofNCompleteColumn(),
                                  TextColumn("tasks"), TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
                                  console=err_console, transient=True)
            self._rich.start()

    def start(self, exp_id: str, total: int, done: int) -> None:
        self._state[exp_id] = [done, total, None, done]
        if self._rich is not None and total:
            self._ids[exp_id] = self._rich.add_task(exp_id, total=total, completed=done)

    def advance(self, exp_id: str, n: int = 1) -> None:
        st = self._state[exp_id]
        st[0] += n
        if st[2] is None:
            st[2] = time.monotonic()
        if self._rich is not None:
            self._rich.advance(self._ids[exp_id], n)
        elif self.enabled:
            now = time.monotonic()
            if now - self._last >= self.every:
                self._last = now
                # experiments under way first (those with results), then those still waiting
                open_ = [(e, d, t) for e, (d, t, *_) in self._state.items() if d < t]
                open_.sort(key=lambda x: self._state[x[0]][2] is None)
                busy = [f"{e} {d}/{t}{self._eta(e)}" for e, d, t in open_]
                left = sum(t - d for _, d, t in open_)
                total = sum(t for _, t, *_ in self._state.values())
                progress_line(f"[{now - self._t0:.0f} s] {total - left}/{total} tasks done; " + ", ".join(busy[:5])
                              + (f" and {len(busy) - 5} more experiments" if len(busy) > 5 else ""))

    def _eta(self, exp_id: str) -> str:
        done, total, t_first, reused = self._state[exp_id]
        ran = done - reused
        if t_first is None or ran < 2:
            return ""
        rate = (time.monotonic() - t_first) / (ran - 1)
        return f" (about {rate * (total - done):.0f} s left)"

    def finish(self, exp_id: str, seconds: float) -> None:
        if self._rich is not None and exp_id in self._ids:
            self._rich.remove_task(self._ids[exp_id])
        if self.enabled:
            done, total, _, reused = self._state[exp_id]
            what = f"{total} tasks, {reused} from the store" if total else "closed form"
            err_console.print(f"{exp_id} done at {seconds:.1f} s ({what})", highlight=False)

    def close(self) -> None:
        if self._rich is not None:
            self._rich.stop()
            self._rich = None


def executor_options(jobs: int | None, scheduler: str | None, dask_local: bool, **cluster):
    """The executor of ``--jobs``, ``--scheduler``, ``--dask-local`` and ``cluster`` (``scheduler_file``,
    ``retries``; shared with ``skyloc sweep``)."""
    from ..experiments.executors import make_executor

    return make_executor(jobs=jobs, scheduler=scheduler, dask_local=dask_local, **cluster)


@contextlib.contextmanager
def running(jobs: int | None, scheduler: str | None, dask_local: bool, what: str, out: Path, json_: bool,
            **cluster):
    """The executor of the options, open, with a progress display: ``(executor, progress)``.

    Says what runs where (unless ``--json`` or ``--quiet``) and closes the progress whatever happens;
    shared by ``skyloc reproduce`` and ``skyloc sweep``.
    """
    from ..experiments.executors import describe

    with executor_options(jobs, scheduler, dask_local, **cluster) as executor:
        if not json_ and not settings.quiet:
            err_console.print(f"{what} on {describe(executor)}; store {out / 'tasks.sqlite'}", highlight=False)
        progress = RunProgress(enabled=not json_)
        settings.interrupt_note = (f"the finished tasks are kept in {out / 'tasks.sqlite'}; the same command "
                                   "resumes from them")
        try:
            yield executor, progress
        finally:
            progress.close()


JobsOpt = Annotated[int | None, typer.Option("--jobs", "-j", help="Local worker processes (default: every core).",
                                             min=1)]
SchedulerOpt = Annotated[str | None, typer.Option(
    "--scheduler", help="Run the tasks on a Dask distributed cluster, e.g. tcp://HOST:8786 "
                        "(pip install 'skyloc\\[dask]').")]
SchedulerFileOpt = Annotated[Path | None, typer.Option(
    "--scheduler-file", help="Run the tasks on the Dask cluster whose scheduler wrote this file "
                             "(`dask scheduler --scheduler-file PATH`, e.g. on an HPC cluster's shared disk).")]
RetriesOpt = Annotated[int | None, typer.Option(
    "--retries", min=0, max=100, help="Dask runs: times a task that failed on a worker is run again [default: 2].")]
DaskLocalOpt = Annotated[bool, typer.Option(
    "--dask-local", help="Run the tasks on a Dask LocalCluster of --jobs workers.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Recompute every task even if the store has it.")]


def reproduce(
    exp_id: Annotated[str | None, typer.Argument(autocompletion=completer(experiment_ids),
                                                 help="Experiment id (fig3.9, tab4.1, ...) or 'all'.")] = None,
    list_: Annotated[bool, typer.Option("--list", help="List the experiments and exit.")] = False,
    out: Annotated[Path, typer.Option("--out", "-o", help="Results folder (holds the task store).")] = Path("results"),
    seed: option(SEED, help="Master seed (recorded in meta.json).") = 0,
    quick: Annotated[bool, typer.Option("--quick", help="Reduced sizes (what the tests run).")] = False,
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    scheduler_file: SchedulerFileOpt = None,
    retries: RetriesOpt = None,
    dask_local: DaskLocalOpt = False,
    force: ForceOpt = False,
    json_: JsonOpt = False,
) -> None:
    """Reproduce a table or figure of the thesis (or 'all' and the report): CSV data, PNG plot,
    summary.md beside the thesis. Finished tasks are stored in OUT/tasks.sqlite: a rerun or a run
    resumed after an interruption recomputes nothing finished."""
    from ..experiments import all_experiments, get
    from ..experiments.executors import describe
    from ..experiments.report import report_name, write_report
    from ..experiments.runner import run_experiments, run_folder

    if list_ or exp_id is None:
        exps = all_experiments()
        if json_:
            emit_json([{"id": e.id, "title": e.title, "chapter": e.chapter} for e in exps])
        else:
            print_table("skyloc experiments", ["id", "chapter", "title"], [(e.id, e.chapter, e.title) for e in exps])
        return
    ids = [e.id for e in all_experiments()] if exp_id == "all" else [get(exp_id).id]
    _check_out(out)
    t0 = time.perf_counter()
    what = f"running {len(ids)} experiment{'s' if len(ids) > 1 else ''}"
    with running(jobs, scheduler, dask_local, what, out, json_, scheduler_file=scheduler_file,
                 retries=retries) as (executor, progress):
        results = run_experiments(ids, out=out, seed=seed, quick=quick, executor=executor, force=force,
                                  progress=progress, on_result=None if json_ else _print_report)
        where = describe(executor)
    wall = time.perf_counter() - t0
    written = []
    if exp_id == "all":
        argv = ["skyloc", "reproduce", "all"] + (["--quick"] if quick else []) + ([f"--seed={seed}"] if seed else [])
        written = list(write_report(results, out, " ".join(shlex.quote(a) for a in argv), wall, where, seed, quick,
                                    name=report_name(seed, quick)))
    if json_:
        payload = [r.to_dict() for r in results]
        emit_json(payload[0] if len(payload) == 1 else payload)
        return
    report_written(written)
    if quick or seed:
        full = run_folder(out, ids[0])
        err_console.print(f"results went to {run_folder(out, ids[0], seed, quick)}"
                          f"{' (and the same suffix for every experiment)' if len(ids) > 1 else ''}; a full run "
                          f"at seed 0 keeps its own folder ({full}), never overwritten.", highlight=False)
    err_console.print(f"done in {wall:.1f} s", highlight=False)


def _check_out(out: Path) -> None:
    """Create ``out`` (and its parents) or fail now with one line, not after an hour of work."""
    from .._io import check_writable, ensure_folder

    ensure_folder(out, "--out")
    check_writable(out / "REPORT.md", "--out")


def _print_report(res) -> None:
    rows = [(c.quantity, c.thesis, c.ours, c.unit,
             "" if c.holds is None else ("yes" if c.holds else "NO")) for c in res.report.comparisons]
    if rows:
        print_table(f"{res.exp_id}: {res.title}", ["quantity", "thesis", "ours", "unit", "holds"], rows)
    for n in res.report.notes:
        typer.echo(n)
    typer.echo(f"-> {res.outdir}/summary.md ({res.seconds:.1f} s)")


def demo(
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the demo's tables and figures.")] = Path(
        "results/demo"),
    json_: JsonOpt = False,
) -> None:
    """The main job on built-in defaults: the error model of ch. 3, then OMNI and DIR flown over one deployment."""
    from .._io import ensure_folder
    from ..demo import run_demo

    ensure_folder(out, "--out")
    result = run_demo(out)
    if json_:
        emit_json(result["json"])
        return
    for title, columns, rows in result["tables"]:
        print_table(title, columns, rows)
    for line in result["lines"]:
        typer.echo(line)
    report_written(result.get("files", []))


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    app.command("reproduce")(reproduce)
    app.command("demo")(demo)
