"""Ctrl-C anywhere, also inside the compiled TSP: exit 130, one line, no traceback."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: the console script a user runs (``pip install`` writes it beside the interpreter)
SKYLOC = str(Path(sys.executable).with_name("skyloc"))
#: A hang guard only, far above an honest exit after Ctrl-C (even on one loaded core).
HANG_S = 600


@pytest.mark.parametrize("args", [
    ["secure", "tsp", "--points", "4000", "--method", "two-opt", "--time-limit", "600"],
    ["simulate", "dir", "--nodes", "2000", "--missions", "2000"],
])
def test_ctrl_c_exits_130_with_one_line(args, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    # a background job may inherit SIGINT ignored: give the child the default, as a terminal would
    p = subprocess.Popen([SKYLOC, *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(4.0)  # past the imports and the numba compilation, inside the work (or not, on a loaded machine:
    # a Ctrl-C during start-up must give the same exit and line)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=HANG_S)
    assert p.returncode == 130, (p.returncode, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip() and "done" not in ln]  # progress lines aside
    assert len(lines) == 1 and "interrupted" in lines[0], err


def _wait_until_loaded(p: subprocess.Popen, library: str) -> None:
    """Wait until the child has mapped a shared library whose path contains ``library``.

    A phase marker that does not depend on the machine's speed: numpy's extension is loaded by the
    command's imports, after :mod:`skyloc.cli.entry` has installed its handler. (Before that --
    interpreter start-up and the import of the tiny entry module itself, whose bytecode a fresh
    clone compiles first -- no Python program can turn a Ctrl-C into one line.)
    """
    deadline = time.monotonic() + HANG_S
    while p.poll() is None and time.monotonic() < deadline:
        try:
            with open(f"/proc/{p.pid}/maps") as maps:
                if library in maps.read():
                    return
        except FileNotFoundError:  # pragma: no cover - the child just exited
            return
        time.sleep(0.005)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the child's memory map through /proc")
@pytest.mark.parametrize("delay", [0.0, 0.3, 1.0])
def test_ctrl_c_while_starting_is_one_line_too(delay, tmp_path):
    """A Ctrl-C during the imports (before any command runs) exits 130 with one line, no traceback."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.Popen([SKYLOC, "simulate", "dir", "--nodes", "2000", "--missions", "2000"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _wait_until_loaded(p, "/numpy/")  # inside the command's imports, on any machine
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=HANG_S)
    assert p.returncode == 130, (p.returncode, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip() and "done" not in ln]
    assert len(lines) == 1 and "interrupted" in lines[0], err


def test_ctrl_c_inside_a_compiled_kernel_is_an_interrupt_not_a_bug(monkeypatch):
    """numba turns a KeyboardInterrupt raised as its dispatcher returns into a SystemError: still 130."""
    import skyloc.cli.main as cli

    def app(**_):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(<function k>) returned a result with an exception set") from exc

    monkeypatch.setattr(cli, "app", app)
    with pytest.raises(SystemExit) as stop:
        cli.main([])
    assert stop.value.code == 130


def test_a_dropped_ctrl_c_stops_the_work_at_its_next_step(monkeypatch):
    """CPython drops a KeyboardInterrupt raised in an import's weakref callback ("Exception ignored"):
    seen once on a loaded core, after which ``simulate`` ran its 2000 missions. The entry point's flag
    stops the work at the next progress step instead."""
    import skyloc.cli.entry as entry
    from skyloc.cli.output import progress, settings

    monkeypatch.setattr(settings, "quiet", False)
    monkeypatch.setattr(entry, "_interrupted", False)
    seen = []
    with pytest.raises(KeyboardInterrupt):
        for i in progress(True, every=1e9)(range(100), total=100):
            seen.append(i)
            if i == 3:
                entry._interrupted = True   # what the handler does when its exception is dropped
    assert seen == [0, 1, 2, 3]
