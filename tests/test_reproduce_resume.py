"""A campaign killed with SIGKILL mid-way resumes without recomputing what was stored, and its
results equal an uninterrupted run's, with no torn or duplicated record."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pandas as pd


def _cmd(out, *extra):
    return [sys.executable, "-m", "skyloc.cli.main", "--quiet", "reproduce", "fig4.6", "--quick", "--out", str(out),
            *extra]


def _count(db_path) -> int:
    if not db_path.exists():
        return 0
    try:
        db = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True, timeout=5)
        try:
            return db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        finally:
            db.close()
    except sqlite3.OperationalError:  # the writer is creating the table
        return 0


def _rows(db_path) -> dict:
    db = sqlite3.connect(db_path)
    try:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        return dict(db.execute("SELECT key, value FROM results"))
    finally:
        db.close()


def test_sigkill_mid_campaign_then_resume_equals_an_uninterrupted_run(tmp_path):
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    # the whole process group (the run and its worker processes) dies at once, as in a power loss
    p = subprocess.Popen(_cmd(killed, "--jobs", "2"), start_new_session=True, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    deadline = time.monotonic() + 1200  # a hang guard: cold numba caches on a loaded core take minutes
    while _count(killed / "tasks.sqlite") < 3 and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    stored = _rows(killed / "tasks.sqlite")
    assert 3 <= len(stored) < 24, (len(stored), p.stderr.read())
    assert all(json.loads(v)["nodes"] == 50 for v in stored.values())  # every stored record whole

    res = subprocess.run(_cmd(killed, "--jobs", "1", "--json"), capture_output=True, text=True, check=True)
    d = json.loads(res.stdout)
    assert d["tasks"] == 24 and d["tasks_reused"] == len(stored)  # nothing finished was recomputed
    after = _rows(killed / "tasks.sqlite")
    assert len(after) == 24 and all(after[k] == v for k, v in stored.items())

    subprocess.run(_cmd(clean, "--jobs", "1"), check=True)
    assert after == _rows(clean / "tasks.sqlite")  # the same records, bit for bit
    for name in ("fig4.6.csv", "fig4.6_missions.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(killed / "fig4.6-quick" / name),
                                      pd.read_csv(clean / "fig4.6-quick" / name), check_exact=True)
