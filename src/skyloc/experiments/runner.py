"""Run experiments: their tasks on an executor, through the store, then their reduce steps.

For each experiment the runner asks for its task grid (``exp.tasks(ctx)``), looks every task up
in the store of the results folder (:mod:`.store`: key = experiment, task parameters, master
seed, code fingerprint), sends the missing ones to the executor (:mod:`.executors`: serial,
local processes, Dask) -- the tasks of *all* the experiments of a run at once, longest first, so
every worker stays busy -- stores each result the moment it arrives, and runs an experiment's
reduce step (tables, figure, report) as soon as its last task is in. A rerun, or a run resumed
after a kill, recomputes nothing that was stored.

Layout of ``<out>/``: ``tasks.sqlite`` (the store, shared by every run into ``<out>``) and one
folder per experiment run (:func:`run_folder`) with ``*.csv`` tables, ``*.png`` figures,
``summary.md`` (thesis beside ours) and ``meta.json`` (id, seed, quick flag, version, code
fingerprint, tasks computed and reused, executor, wall time, files).
"""

from __future__ import annotations

import hashlib
import json
import platform
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_output, atomic_write_text, save_figure
from ..seeding import task_generator
from .registry import Experiment, Report, get
from .tasks import Task

__all__ = ["RunContext", "RunResult", "Results", "run_experiment", "run_experiments", "run_folder",
           "code_fingerprint", "module_fingerprint", "Progress", "Grid", "run_grids"]


class Results(dict):
    """Task -> decoded result, handed to a reduce step (``results[task]``)."""

    def __missing__(self, task: Task) -> Any:
        raise KeyError(f"no result for task {task.label or task.fn} {task.params_json()}: the experiment's "
                       "reduce asked for a task its grid did not declare")


@dataclass
class RunContext:
    """What an experiment gets: where to write, its seed, reduced size or not."""

    exp_id: str
    outdir: Path
    seed: int = 0
    quick: bool = False
    progress: Any = None  # kept for callers of the earlier API; the runner reports progress itself
    files: list[str] = field(default_factory=list)

    def rng(self, *task: int) -> np.random.Generator:
        """The random stream of one task, addressed by integers: reproducible in any order."""
        return task_generator(self.seed, *task)

    def task_seed(self, *task: int) -> int:
        """An integer seed drawn from :meth:`rng` (to pass to a task as a parameter)."""
        return int(self.rng(*task).integers(0, 2 ** 31 - 1))

    def write_table(self, name: str, table: Any) -> Path:
        """Write a pandas DataFrame (or dict of columns) to ``<name>.csv``."""
        import pandas as pd

        df = table if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
        path = self.outdir / f"{name}.csv"
        with atomic_output(path) as fh:
            df.to_csv(fh, index=False)
        self._record(path)
        return path

    def save_figure(self, fig: Any, name: str = "figure") -> Path:
        """Save a matplotlib figure to ``<name>.png`` and close it."""
        import matplotlib.pyplot as plt

        path = self.outdir / f"{name}.png"
        save_figure(fig, path)
        plt.close(fig)
        self._record(path)
        return path

    def compute(self, tasks: Iterable[Task]) -> Results:
        """Run ``tasks`` here, serially, without a store (ad-hoc use of one part of an experiment).

        Results go through the same encoding as in the runner, so they equal what a reduce gets.
        """
        from .tasks import decode, encode

        return Results({t: decode(encode(t.run())) for t in dict.fromkeys(tasks)})

    def _record(self, path: Path) -> None:
        if path.name not in self.files:
            self.files.append(path.name)


@dataclass
class RunResult:
    """What one experiment run produced: its report, files, timing and task counts."""

    exp_id: str
    title: str
    outdir: Path
    report: Report
    seconds: float
    files: list[str]
    tasks: int = 0
    reused: int = 0
    compute_seconds: float = 0.0
    seed: int = 0
    quick: bool = False

    def to_dict(self) -> dict:
        """The JSON of the run (``result.json``)."""
        return {
            "id": self.exp_id, "title": self.title, "outdir": str(self.outdir),
            "seconds": round(self.seconds, 3), "files": self.files,
            "tasks": self.tasks, "tasks_reused": self.reused, "compute_seconds": round(self.compute_seconds, 3),
            "comparisons": [
                {"quantity": c.quantity, "thesis": _jsonable(c.thesis), "ours": _jsonable(c.ours),
                 "unit": c.unit, "holds": c.holds, "note": c.note}
                for c in self.report.comparisons
            ],
            "notes": self.report.notes,
        }


_ROOT = Path(__file__).resolve().parents[1]
_MODULE_NAME = re.compile(r"skyloc(\.[A-Za-z_]\w*)*")


def _module_file(name: str) -> Path | None:
    """Source file of the skyloc module ``name`` (``skyloc.a.b``), or None."""
    parts = name.split(".")[1:]
    if not parts:
        return _ROOT / "__init__.py"
    rel = Path(*parts)
    for cand in (_ROOT / rel.with_suffix(".py"), _ROOT / rel / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports_of(path: Path, name: str) -> set[str]:
    """The skyloc modules that ``path`` (module ``name``) imports or names.

    Imports anywhere (lazy ones included), and module names in strings (registries that import by
    name, e.g. ENTRY_MODULES).

    Imports under ``if TYPE_CHECKING:`` are not counted (never run).
    """
    import ast

    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    # imports under ``if TYPE_CHECKING:`` are annotations only, never run (the root package names
    # its whole API there for type checkers): not dependencies
    annotations_only = {id(n) for node in ast.walk(tree)
                        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
                        for child in node.body for n in ast.walk(child)}
    for node in ast.walk(tree):
        if id(node) in annotations_only:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = pkg.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _MODULE_NAME.fullmatch(node.value):
            out.add(node.value)
    return {m for m in out if _MODULE_NAME.fullmatch(m)}


@cache
def module_fingerprint(module: str) -> str:
    """Short hash of the source of ``module`` and of every skyloc module it depends on.

    The dependencies are found statically (every import, lazy ones included), so an edit to a
    module an experiment does not use leaves its cached parts valid, and an edit to one it uses
    invalidates them.
    """
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        f = _module_file(m)
        if f is None:
            continue
        seen[m] = f
        todo.extend(_imports_of(f, m) - set(seen) - _MACHINERY)
    h = hashlib.sha256()
    for m in sorted(seen):
        h.update(m.encode())
        h.update(seen[m].read_bytes())
    return h.hexdigest()[:16]


#: Run-time machinery whose edits cannot change a task's result: left out of the fingerprints
#: (an edit to the report or the store must not throw away a 20-minute run).
_MACHINERY = {f"skyloc.experiments.{m}" for m in ("runner", "store", "executors", "report", "tasks", "registry")}


def code_fingerprint(exp_id: str | None = None) -> str:
    """Fingerprint of the code experiment ``exp_id`` runs (of the whole package when None)."""
    from ..exceptions import ParameterError

    try:
        return module_fingerprint(get(exp_id).func.__module__ if exp_id is not None else "skyloc")
    except ParameterError:  # a context of no registered experiment (tests, ad-hoc use)
        return module_fingerprint("skyloc")


def _jsonable(v: object) -> object:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


def _fmt(v: object) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if v is None:
        return "—"
    return str(v)


def _markdown(exp_id: str, title: str, seed: int, quick: bool, report: Report, files: list[str]) -> str:
    lines = [f"# {exp_id}: {title}", "",
             f"seed {seed}{' (quick, reduced size)' if quick else ''}; rerun: "
             f"`skyloc reproduce {exp_id} --seed {seed}{' --quick' if quick else ''}`", ""]
    if report.comparisons:
        lines += ["| quantity | thesis | ours | unit | holds | note |", "|---|---|---|---|---|---|"]
        for c in report.comparisons:
            holds = "" if c.holds is None else ("yes" if c.holds else "**no**")
            lines.append(f"| {c.quantity} | {_fmt(c.thesis)} | {_fmt(c.ours)} | {c.unit} | {holds} | {c.note} |")
        lines.append("")
    for n in report.notes:
        lines += [n, ""]
    figs = [f for f in files if f.endswith(".png")]
    for f in figs:
        lines += [f"![{f}]({f})", ""]
    data = [f for f in files if f.endswith(".csv")]
    if data:
        lines += ["Data: " + ", ".join(f"`{f}`" for f in data), ""]
    return "\n".join(lines)


def run_folder(out: str | Path, exp_id: str, seed: int = 0, quick: bool = False) -> Path:
    """Where a run goes: ``<out>/<id>`` for the full run at seed 0, ``<id>-quick``, ...

    ``<id>-seed<k>``, ``<id>-seed<k>-quick`` otherwise, so that a quick or another seed's run never overwrites (or
    resumes from) a full run's results.
    """
    name = exp_id + (f"-seed{seed}" if seed else "") + ("-quick" if quick else "")
    return Path(out) / name




class Progress:
    """Progress callbacks of a run (the CLI draws them; this one is silent)."""

    def start(self, exp_id: str, total: int, done: int) -> None:
        """``exp_id`` has ``total`` tasks, ``done`` of them already in the store."""

    def advance(self, exp_id: str, n: int = 1) -> None:
        """``n`` more tasks of ``exp_id`` finished."""

    def finish(self, exp_id: str, seconds: float) -> None:
        """``exp_id``'s reduce step is done (``seconds`` after the run started)."""

    def close(self) -> None:
        """Nothing to close (a progress reporter may override it)."""


@dataclass
class Grid:
    """A named list of tasks and what to do once all their results are in (``done(results)``)."""

    name: str
    tasks: list[Task]
    done: Callable[[Results], Any]
    keys: list[str] = field(default_factory=list)
    results: Results = field(default_factory=Results)
    missing: int = 0
    reused: int = 0
    compute_seconds: float = 0.0
    outcome: Any = None


@cache
def _task_code(module: str) -> str:
    return module_fingerprint(module)


def run_grids(grids: Sequence[Grid], out: str | Path, seed: int = 0, executor: Any = None, force: bool = False,
              progress: Progress | None = None, lock_label: str = "skyloc") -> list[Grid]:
    """Run every grid's missing tasks on ``executor`` through the store of ``out``.

    Call each grid's ``done`` as soon as its last result is in (in this process). Returns the grids, with
    ``outcome`` = what ``done`` returned.

    The tasks of all the grids are sent at once, longest first (``Task.cost``); a task shared by two
    grids runs once. Each result is committed to the store the moment it arrives.
    """
    from .executors import Call, SerialExecutor
    from .store import Record, Store
    from .tasks import decode

    progress = progress or Progress()
    executor = executor or SerialExecutor()
    with Store(out) as store:
        store.lock(lock_label)
        for g in grids:
            g.tasks = list(dict.fromkeys(g.tasks))
            g.keys = [t.key(g.name, seed, _task_code(t.module)) for t in g.tasks]
            stored = {} if force else store.get_many(g.keys)
            g.results = Results({t: stored[k] for t, k in zip(g.tasks, g.keys) if k in stored})
            g.reused = len(g.results)
            g.missing = len(g.tasks) - g.reused
            progress.start(g.name, len(g.tasks), g.reused)
        calls: dict[tuple[str, str, str], list[tuple[Grid, Task, str]]] = {}
        for g in grids:
            for t, k in zip(g.tasks, g.keys):
                if t not in g.results:
                    calls.setdefault((t.fn, t.params_json(), _task_code(t.module)), []).append((g, t, k))
        order = sorted(calls, key=lambda c: -max(t.cost for _, t, _ in calls[c]))  # longest first (stable)
        for g in grids:
            if g.missing == 0:
                g.outcome = g.done(g.results)
        if order:
            for i, done in executor.run([Call(*c) for c in order]):
                users = calls[order[i]]
                value = decode(done.value)
                store.put([Record(k, g.name, t.fn, t.params_json(), seed, order[i][2], done.value,
                                  done.seconds, done.worker) for g, t, k in users])
                for g, t, _ in users:
                    g.results[t] = value
                    g.missing -= 1
                    g.compute_seconds += done.seconds
                    progress.advance(g.name)
                    if g.missing == 0:
                        g.outcome = g.done(g.results)
    progress.close()
    return list(grids)


def run_experiments(ids: Sequence[str], out: str | Path = "results", seed: int = 0, quick: bool = False,
                    executor: Any = None, force: bool = False, progress: Progress | None = None,
                    on_result: Callable[[RunResult], None] | None = None) -> list[RunResult]:
    """Run the experiments ``ids`` into ``out``: every missing task on ``executor``, then each reduce.

    Parameters
    ----------
    ids : experiment ids, in the order of the returned results.
    out : results folder (holds the store ``tasks.sqlite`` and one folder per experiment run).
    seed, quick : master seed, reduced sizes.
    executor : an :class:`~skyloc.experiments.executors.Executor` (default: serial, in this process).
    force : recompute every task even if stored (the new results replace the stored ones).
    progress : a :class:`Progress` (default silent).
    on_result : called with each :class:`RunResult` as soon as its experiment is reduced.

    Raises
    ------
    StoreBusyError
        another run holds ``out``'s store.
    """
    from .executors import SerialExecutor

    progress = progress or Progress()
    executor = executor or SerialExecutor()
    t0 = time.perf_counter()
    grids = []
    for exp_id in ids:
        exp = get(exp_id)
        outdir = run_folder(out, exp.id, seed, quick)
        outdir.mkdir(parents=True, exist_ok=True)
        ctx = RunContext(exp.id, outdir, seed=seed, quick=quick)
        tasks = list(exp.tasks(ctx)) if exp.tasks is not None else []
        grid = Grid(exp.id, tasks, lambda results: None)

        def done(results, exp=exp, ctx=ctx, grid=grid):
            res = _reduce(exp, ctx, grid, seed, quick, time.perf_counter() - t0, executor)
            progress.finish(exp.id, res.seconds)
            if on_result is not None:
                on_result(res)
            return res

        grid.done = done
        grids.append(grid)
    label = f"skyloc reproduce {' '.join(ids) if len(ids) < 4 else f'({len(ids)} experiments)'}"
    run_grids(grids, out, seed, executor, force, progress, lock_label=label)
    return [g.outcome for g in grids]


def _reduce(exp: Experiment, ctx: RunContext, job: Grid, seed: int, quick: bool, elapsed: float,
            executor: Any) -> RunResult:
    """The reduce step of one experiment, then its summary.md and meta.json."""
    from .. import __version__
    from .executors import describe

    r0 = time.perf_counter()
    report = exp.func(ctx, job.results)
    seconds = elapsed + (time.perf_counter() - r0)
    outdir = ctx.outdir
    atomic_write_text(outdir / "summary.md", _markdown(exp.id, exp.title, seed, quick, report, ctx.files))
    meta = {"id": exp.id, "title": exp.title, "seed": seed, "quick": quick, "skyloc": __version__,
            "code": code_fingerprint(exp.id), "python": platform.python_version(),
            "seconds": round(seconds, 3), "reduce_seconds": round(time.perf_counter() - r0, 3),
            "tasks": len(job.tasks), "tasks_reused": job.reused,
            "tasks_computed": len(job.tasks) - job.reused, "compute_seconds": round(job.compute_seconds, 3),
            "executor": describe(executor), "files": ctx.files}
    atomic_write_text(outdir / "meta.json", json.dumps(meta, indent=2))
    return RunResult(exp.id, exp.title, outdir, report, seconds, list(ctx.files), len(job.tasks), job.reused,
                     job.compute_seconds, seed, quick)


def run_experiment(exp_id: str, out: str | Path = "results", seed: int = 0, quick: bool = False,
                   progress: Any = None, executor: Any = None, force: bool = False) -> RunResult:
    """Run experiment ``exp_id`` into :func:`run_folder` (serially unless ``executor`` is given).

    The experiment's tasks that ``out``'s store (``tasks.sqlite``) lacks are computed, each stored
    as it finishes, then the reduce step writes the tables (CSV), figures (PNG), ``summary.md``
    (ours beside the thesis) and ``meta.json``. A rerun recomputes nothing (unless ``force``).

    Parameters
    ----------
    exp_id : str
        Experiment id (``fig3.9``, ``tab4.1``, ...; :func:`~skyloc.experiments.all_experiments`).
    out : str or Path
        Results folder: holds the store and one folder per experiment run.
    seed : int
        Master seed; every task's random stream derives from it (:func:`skyloc.seeding.task_generator`).
    quick : bool
        Reduced sizes (what the tests run), into a folder of its own (``<id>-quick``).
    progress : Progress, optional
        Progress callbacks (default: silent).
    executor : Executor, optional
        Where the tasks run (:func:`skyloc.experiments.executors.make_executor`; default: serially,
        in this process). The results are the same on every executor.
    force : bool
        Recompute every task even if the store has it.

    Returns
    -------
    RunResult
        ``outdir``, ``files`` written, the ``report`` (comparisons with the thesis, notes),
        ``tasks`` and ``reused`` counts, wall ``seconds``.

    Raises
    ------
    ParameterError
        Unknown ``exp_id`` (the message lists the known ones).
    StoreBusyError
        Another run holds ``out``'s store.

    Examples
    --------
    >>> import tempfile
    >>> from skyloc import run_experiment
    >>> with tempfile.TemporaryDirectory() as out:
    ...     res = run_experiment("tab4.1", out)
    ...     (res.outdir / "summary.md").is_file(), res.tasks
    (True, 0)
    >>> sum(bool(c.holds) for c in res.report.comparisons) > 0
    True
    """
    prog = progress if isinstance(progress, Progress) else None
    return run_experiments([exp_id], out=out, seed=seed, quick=quick, executor=executor, force=force,
                           progress=prog)[0]
