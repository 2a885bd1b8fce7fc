"""The task store: atomic records, no duplicates, unreadable rows and files recovered, one run at a time."""

import sqlite3
import subprocess
import sys

import pytest

from skyloc.exceptions import SkylocError
from skyloc.experiments.store import Record, Store, StoreBusyError
from skyloc.experiments.tasks import Task, encode


def _rec(key, value, exp="x"):
    return Record(key, exp, "m:f", "{}", 0, "code", encode(value), 0.1, "w")


def test_put_get_replace_and_no_duplicates(tmp_path):
    with Store(tmp_path) as st:
        st.put([_rec("a", [1.5, float("nan")]), _rec("b", {"x": 1})])
        st.put([_rec("a", [2.0])])  # same key: replaced, never duplicated
        got = st.get_many(["a", "b", "c"])
        assert got == {"a": [2.0], "b": {"x": 1}} and st.count() == 2
        db = sqlite3.connect(st.path)
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        with pytest.raises(sqlite3.IntegrityError):
            db.execute("INSERT INTO results VALUES ('a','x','m:f','{}',0,'c','1',0,'w',0)")


def test_floats_round_trip_exactly(tmp_path):
    vals = [0.1 + 0.2, 1 / 3, 1e-310, -0.0, 2 ** 0.5, float("inf")]
    with Store(tmp_path) as st:
        st.put([_rec("k", vals)])
        back = st.get_many(["k"])["k"]
    assert [v.hex() for v in back] == [v.hex() for v in vals]


def test_unreadable_row_is_reported_and_skipped(tmp_path):
    with Store(tmp_path) as st:
        st.put([_rec("a", 1), _rec("b", 2)])
        st._db.execute("UPDATE results SET value = '[1,' WHERE key = 'a'")
        with pytest.warns(RuntimeWarning, match="unreadable; recomputing"):
            assert st.get_many(["a", "b"]) == {"b": 2}


def test_a_file_that_is_not_a_database_is_moved_aside(tmp_path):
    (tmp_path / "tasks.sqlite").write_bytes(b"this is not sqlite" * 100)
    with pytest.warns(RuntimeWarning, match="not a readable database"):
        st = Store(tmp_path)
    st.put([_rec("a", 1)])
    assert st.get_many(["a"]) == {"a": 1}
    st.close()
    assert list(tmp_path.glob("tasks.sqlite.corrupt-*"))


def test_a_second_run_on_the_same_store_refuses_with_one_line(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from skyloc.experiments.store import Store; s = Store(sys.argv[1]); "
         "s.lock('skyloc reproduce all'); print('locked', flush=True); time.sleep(3600)", str(tmp_path)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        st = Store(tmp_path)
        with pytest.raises(StoreBusyError) as err:
            st.lock()
        msg = str(err.value)
        assert isinstance(err.value, SkylocError) and "\n" not in msg
        assert "in use by another run (skyloc reproduce all, pid" in msg and "--out" in msg
        st.close()
    finally:
        holder.kill()
        holder.wait()
    with Store(tmp_path) as st:  # the kernel released the dead holder's lock: no stale lock
        st.lock()


def test_task_keys_name_experiment_parameters_seed_and_code():
    t = Task("m:f", {"a": 1, "b": [0.3, 2]})
    k = t.key("fig4.6", 0, "c0")
    assert k == Task("m:f", {"b": [0.3, 2], "a": 1}).key("fig4.6", 0, "c0")  # parameter order does not matter
    assert len({k, t.key("fig4.7", 0, "c0"), t.key("fig4.6", 1, "c0"), t.key("fig4.6", 0, "c1"),
                Task("m:f", {"a": 1, "b": [0.30000000000000004, 2]}).key("fig4.6", 0, "c0")}) == 5
