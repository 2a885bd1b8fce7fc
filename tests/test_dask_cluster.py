"""Cluster runs: a Dask scheduler found through its scheduler file, and failed tasks retried.

The cluster is an in-process LocalCluster (threads), the same Dask client/scheduler protocol a
remote cluster speaks; the scheduler file is the JSON ``dask scheduler --scheduler-file`` writes.
"""

import json
import threading

import pytest

from skyloc.exceptions import ParameterError
from skyloc.experiments import executors
from skyloc.experiments.executors import Call, DaskExecutor, SerialExecutor, make_executor
from skyloc.experiments.runner import module_fingerprint

distributed = pytest.importorskip("distributed")

FN = "skyloc.experiments.ch3:fig3_14_trials"


def _calls() -> list[Call]:
    code = module_fingerprint(FN.partition(":")[0])
    return [Call(FN, json.dumps({"panel": p, "quick": True, "seed": 0}), code) for p in ("a", "b")]


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as c:
        yield c


def _scheduler_file(cluster, tmp_path):
    path = tmp_path / "scheduler.json"
    path.write_text(json.dumps({"type": "Scheduler", "address": cluster.scheduler_address, "services": {}}))
    return path


def test_scheduler_file_runs_the_tasks_bit_identical_to_serial(cluster, tmp_path):
    calls = _calls()
    with SerialExecutor() as ex:
        ref = dict(ex.run(calls))
    with make_executor(scheduler_file=_scheduler_file(cluster, tmp_path)) as ex:
        assert ex.name.startswith("dask (scheduler file") and ex.retries == executors.DASK_RETRIES
        got = dict(ex.run(calls))
    assert {i: d.value for i, d in got.items()} == {i: d.value for i, d in ref.items()}


_FAILED: set[str] = set()
_LOCK = threading.Lock()
_REAL_RUN_CALL = executors.run_call


def _flaky_run_call(call):
    """Fails once per task, as on a worker that died (module level: Dask pickles it by reference)."""
    with _LOCK:
        first = call.params_json not in _FAILED
        _FAILED.add(call.params_json)
    if first:
        raise OSError("worker lost")
    return _REAL_RUN_CALL(call)


def test_a_failed_task_is_retried(cluster, tmp_path, monkeypatch):
    monkeypatch.setattr(executors, "run_call", _flaky_run_call)
    path = _scheduler_file(cluster, tmp_path)
    _FAILED.clear()
    with DaskExecutor(scheduler_file=path, retries=1) as ex:
        assert len(dict(ex.run(_calls()))) == 2
    assert len(_FAILED) == 2  # each task failed once, then ran again
    _FAILED.clear()
    with DaskExecutor(scheduler_file=path, retries=0) as ex, pytest.raises(OSError, match="worker lost"):
        dict(ex.run(_calls()))


def test_cluster_options_are_checked(tmp_path):
    with pytest.raises(ParameterError, match="--scheduler-file .*no such file"):
        make_executor(scheduler_file=tmp_path / "none.json")
    with pytest.raises(ParameterError, match="not both"):
        make_executor(scheduler="tcp://x:8786", scheduler_file=tmp_path / "s.json")
    with pytest.raises(ParameterError, match="--retries applies to Dask runs"):
        make_executor(jobs=1, retries=3)
