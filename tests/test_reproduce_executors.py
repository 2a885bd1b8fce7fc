"""Same tasks, same bits: the serial executor, a local pool of 2 processes and a Dask LocalCluster
(processes=False) store identical results and write identical tables."""

import sqlite3

import pandas as pd
import pytest

from skyloc.experiments.executors import (
    Call,
    CodeMismatchError,
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    make_executor,
    run_call,
)
from skyloc.experiments.runner import run_experiments

IDS = ["fig3.14", "fig4.7", "fig7.13"]


def _rows(out) -> dict:
    db = sqlite3.connect(out / "tasks.sqlite")
    try:
        return dict(db.execute("SELECT key, value FROM results"))
    finally:
        db.close()


def _tables(out) -> dict:
    return {p.relative_to(out).as_posix(): pd.read_csv(p) for p in sorted(out.glob("*/*.csv"))}


def test_results_are_bit_identical_whatever_the_executor(tmp_path):
    pytest.importorskip("distributed")
    runs = {}
    for name, make in (("serial", SerialExecutor), ("pool", lambda: ProcessExecutor(2)),
                       ("dask", lambda: DaskExecutor(jobs=2, processes=False))):
        with make() as ex:
            res = run_experiments(IDS, out=tmp_path / name, quick=True, executor=ex)
        assert all(r.reused == 0 for r in res)
        runs[name] = (_rows(tmp_path / name), _tables(tmp_path / name))
    ref_rows, ref_tables = runs["serial"]
    assert len(ref_rows) == 2 + 8 + 4  # fig3.14 panels, fig4.7 and fig7.13 missions
    for name in ("pool", "dask"):
        rows, tables = runs[name]
        assert rows == ref_rows, name  # same keys, same JSON text of every result
        assert tables.keys() == ref_tables.keys()
        for f, df in tables.items():
            pd.testing.assert_frame_equal(df, ref_tables[f], check_exact=True)


def test_a_worker_with_other_code_refuses_the_task():
    call = Call("skyloc.experiments.ch3:fig3_14_trials", '{"panel":"a","quick":true,"seed":0}', "not-this-code")
    with pytest.raises(CodeMismatchError, match="install the same skyloc on every worker"):
        run_call(call)


def test_executor_options_are_checked():
    from skyloc.exceptions import ParameterError

    with pytest.raises(ParameterError, match="--scheduler or --dask-local, not both"):
        make_executor(scheduler="tcp://x:8786", dask_local=True)
    assert isinstance(make_executor(jobs=1), SerialExecutor)
