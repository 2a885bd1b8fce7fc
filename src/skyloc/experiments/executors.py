"""Executors: where tasks run, behind one interface.

* :class:`SerialExecutor` -- in this process, one task after another (``--jobs 1``, the Python API's default).
* :class:`ProcessExecutor` -- a local pool of ``jobs`` processes (the CLI's default: every core).
* :class:`DaskExecutor` -- a Dask distributed cluster (``--scheduler tcp://HOST:8786``, or
  ``--scheduler-file PATH``, the JSON file ``dask scheduler --scheduler-file`` writes on a shared
  disk of an HPC cluster) or a ``LocalCluster`` it starts (``--dask-local``); needs the optional
  extra ``skyloc[dask]``. A task that fails on a worker (a node lost, out of memory) is run again up
  to ``retries`` times (``--retries``, default :data:`DASK_RETRIES`) before the run stops: tasks
  are pure, so a retried task gives the same bits.

Every executor runs the same worker function, :func:`run_call`, on the same :class:`Call`: it
checks that the worker's code is the code the run is keyed by (its fingerprint; a cluster whose
workers run another skyloc refuses the task instead of storing foreign results), runs the task
and returns its result *encoded* (JSON text). Results are therefore bit-identical whatever the
executor and the number of workers: a task is a pure function of its parameters.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from ..exceptions import ParameterError, SkylocError

__all__ = ["Call", "Done", "Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor",
           "run_call", "CodeMismatchError", "default_jobs"]


class CodeMismatchError(SkylocError):
    """A worker runs other skyloc code than the run is keyed by."""


@dataclass(frozen=True)
class Call:
    """What travels to a worker: the task's function, parameters, and the code it must run."""

    fn: str
    params_json: str
    code: str


@dataclass(frozen=True)
class Done:
    """What comes back: the encoded result, the compute time, the worker's name."""

    value: str
    seconds: float
    worker: str


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def run_call(call: Call) -> Done:
    """Run one task on this worker (every executor calls exactly this)."""
    from .runner import module_fingerprint
    from .tasks import decode, encode, resolve

    module = call.fn.partition(":")[0]
    here = module_fingerprint(module)
    if here != call.code:
        raise CodeMismatchError(
            f"worker {_worker_name()} runs other code for {module} (fingerprint {here}, the run expects "
            f"{call.code}); install the same skyloc on every worker.")
    t0 = time.perf_counter()
    value = resolve(call.fn)(**decode(call.params_json))
    return Done(encode(value), time.perf_counter() - t0, _worker_name())


def _init_worker() -> None:
    """Worker start-up: one thread per process (the pool is the parallelism), files only for plots."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    os.environ.setdefault("MPLBACKEND", "Agg")


def default_jobs() -> int:
    """Cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Executor:
    """Runs calls and yields ``(index, Done)`` as they finish (any order); a failed task raises."""

    workers: int = 1
    name: str = "executor"

    def run(self, calls: Sequence[Call]) -> Iterator[tuple[int, Done]]:  # pragma: no cover - interface
        """Run ``calls``: yield ``(index, Done)`` as each finishes, in any order."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the executor's workers (nothing to release here)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialExecutor(Executor):
    """In this process, in order."""

    name = "serial"

    def run(self, calls: Sequence[Call]) -> Iterator[tuple[int, Done]]:
        """Run ``calls`` one after the other in this process."""
        for i, c in enumerate(calls):
            yield i, run_call(c)


class ProcessExecutor(Executor):
    """A pool of ``jobs`` local processes (spawned: no state inherited from the parent)."""

    name = "processes"

    def __init__(self, jobs: int) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.workers = int(jobs)
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context("spawn"),
                                         initializer=_init_worker)

    def run(self, calls: Sequence[Call]) -> Iterator[tuple[int, Done]]:
        """Run ``calls`` on the process pool; yield each result as it arrives."""
        from concurrent.futures import FIRST_COMPLETED, wait

        futures = {self._pool.submit(run_call, c): i for i, c in enumerate(calls)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=futures.__getitem__):
                    yield futures[f], f.result()
        finally:
            for f in pending:
                f.cancel()

    def close(self) -> None:
        """Shut the pool down, cancelling the calls not started."""
        self._pool.shutdown(wait=True, cancel_futures=True)


#: Times Dask runs a failed task again on a cluster (``--retries``).
DASK_RETRIES = 2


class DaskExecutor(Executor):
    """Tasks on a Dask distributed cluster.

    ``address`` (``tcp://host:8786``), ``scheduler_file`` (the scheduler's JSON file) or a new
    LocalCluster; a failed task is retried ``retries`` times.
    """

    name = "dask"

    def __init__(self, address: str | None = None, jobs: int | None = None, processes: bool = True,
                 scheduler_file: str | os.PathLike | None = None, retries: int = DASK_RETRIES) -> None:
        try:
            from distributed import Client, LocalCluster
        except ModuleNotFoundError:
            raise ParameterError("--scheduler and --dask-local need Dask distributed: pip install 'skyloc[dask]'.") \
                from None
        if retries < 0:
            raise ParameterError(f"--retries must be >= 0. Got {retries}.")
        self.retries = int(retries)
        self._cluster = None
        if scheduler_file is not None:
            if not os.path.isfile(scheduler_file):
                raise ParameterError(f"--scheduler-file {scheduler_file}: no such file; start the scheduler with "
                                     "`dask scheduler --scheduler-file PATH` on a disk this machine sees.")
            try:
                self._client = Client(scheduler_file=os.fspath(scheduler_file), timeout=20)
            except (OSError, TimeoutError, ValueError, KeyError) as exc:
                raise ParameterError(f"--scheduler-file {scheduler_file}: cannot reach the Dask scheduler it names "
                                     f"({exc.__class__.__name__}: {exc}).") from None
            address = f"scheduler file {scheduler_file}"
        elif address is None:
            n = int(jobs or default_jobs())
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(address, timeout=20)
            except (OSError, TimeoutError) as exc:
                raise ParameterError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc}); check "
                                     "the address and that `dask scheduler` runs there.") from None
        self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                  self._client.scheduler_info().get("workers", {}).values()))
        self.name = f"dask ({address or 'LocalCluster'})"

    def run(self, calls: Sequence[Call]) -> Iterator[tuple[int, Done]]:
        """Run ``calls`` on the Dask cluster; yield each result as it arrives (a failure is retried)."""
        from distributed import as_completed

        futures = self._client.map(run_call, list(calls), pure=False, retries=self.retries)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                yield index[f.key], f.result()
        finally:
            for f in futures:
                if not f.done():
                    f.cancel()

    def close(self) -> None:
        """Close the client (and the LocalCluster this executor started)."""
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(jobs: int | None = None, scheduler: str | None = None, dask_local: bool = False,
                  scheduler_file: str | os.PathLike | None = None, retries: int | None = None) -> Executor:
    """The executor the CLI options ask for (``jobs=None``: every core; ``retries=None``: :data:`DASK_RETRIES`)."""
    if sum((scheduler is not None, scheduler_file is not None, bool(dask_local))) > 1:
        raise ParameterError("Give --scheduler or --dask-local, not both (nor either with --scheduler-file).")
    if jobs is not None and jobs < 1:
        raise ParameterError(f"--jobs must be >= 1. Got {jobs}.")
    dask = scheduler is not None or scheduler_file is not None or dask_local
    if retries is not None and not dask:
        raise ParameterError("--retries applies to Dask runs (--scheduler, --scheduler-file, --dask-local); "
                             "a local pool stops at a failed task.")
    r = DASK_RETRIES if retries is None else retries
    if scheduler is not None or scheduler_file is not None:
        return DaskExecutor(address=scheduler, scheduler_file=scheduler_file, retries=r)
    if dask_local:
        return DaskExecutor(jobs=jobs, retries=r)
    n = default_jobs() if jobs is None else jobs
    return SerialExecutor() if n == 1 else ProcessExecutor(n)


def describe(executor: Executor) -> str:
    return f"{executor.name}, {executor.workers} worker{'s' if executor.workers != 1 else ''}"

