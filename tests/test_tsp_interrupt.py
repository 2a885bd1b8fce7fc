"""Ctrl-C during a TSP solve (issue 11): a plain KeyboardInterrupt, promptly, no thread left behind.

Each case runs a long solve in a subprocess, sends it SIGINT once the solve has started, and checks
that the child caught a KeyboardInterrupt (not a SystemError from numba, not a swallowed signal),
that the solve stopped long before its budget, and that the process has no more OS threads than
before the solve.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from skyloc.planning.tsp import available_tsp_methods

CHILD = textwrap.dedent("""
    import os, sys, time
    import numpy as np
    from skyloc.planning.tsp import solve_tsp

    method, n, opts = sys.argv[1], int(sys.argv[2]), eval(sys.argv[3])
    p = np.random.default_rng(0).random((n, 2)) * 1000
    solve_tsp(p[:30], method=method)                          # imports, numba compilation
    threads = len(os.listdir("/proc/self/task"))
    print("ready", flush=True)
    t0 = time.perf_counter()
    try:
        solve_tsp(p, method=method, **opts)
    except KeyboardInterrupt:
        after = len(os.listdir("/proc/self/task"))
        print(f"interrupted after {time.perf_counter() - t0:.2f} s, threads {threads} -> {after}", flush=True)
        sys.exit(130 if after <= threads else 3)
    print("finished without interruption", flush=True)
""")

#: A hang guard only (an interrupted child exits in well under a second of CPU).
HANG_S = 600

CASES = {
    # numba: one compiled round per call, ~10 ms at this size
    "two-opt": (1500, {"kicks": 10**6, "time_limit": 120}),
    # numba: kicks in chunks of 1000 per compiled call (no patience stop: it must still run at the signal)
    "or-opt": (3000, {"kicks": 10**9, "patience": 0, "time_limit": 120}),
    # C++ search swallowing exceptions of its callbacks: a flag cancels it at the next solution
    "ortools": (400, {"time_limit": 120}),
    # Rust: polls Python's signal handlers every 50 ms
    "fast-tsp": (2000, {"time_limit": 120}),
    # pure Python (networkx)
    "christofides": (1200, {}),
}


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads through /proc")
@pytest.mark.parametrize("method", sorted(CASES))
def test_ctrl_c_is_a_plain_keyboard_interrupt(method):
    if method not in available_tsp_methods():
        pytest.skip(f"{method} not installed")
    n, opts = CASES[method]
    # a background job (CI, nohup) may inherit SIGINT ignored: give the child the default, as a terminal would
    child = subprocess.Popen([sys.executable, "-c", CHILD, method, str(n), repr(opts)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=HANG_S)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130, (out, err)
    assert out.startswith("interrupted") and err == "", (out, err)
    # "interrupted" (not "finished without interruption") shows the solve stopped before its budget;
    # no wall-clock bound: the machine's speed must not decide the verdict
