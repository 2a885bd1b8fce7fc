"""Missions in strips on threads (localize_in_parts): the results do not depend on the partition."""

import numpy as np
import pytest

from skyloc.mission.dir import simulate_dir
from skyloc.mission.omni import simulate_omni
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario, deploy_uniform


def _same(a, b):
    for name in ("estimates", "reason", "waypoints_used", "trilaterations"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.measurements == b.measurements
    assert a.extra.keys() == b.extra.keys()
    for k in set(a.extra) - {"chunks_flown"}:  # (how many blocks the vectorized pass streamed: not a result)
        np.testing.assert_array_equal(a.extra[k], b.extra[k], err_msg=k)


@pytest.mark.parametrize("threads", [2, 3])
def test_omni_in_parts_is_bit_identical(threads):
    plan = plan_omni(Scenario(Area(300, 200), Radio(150, 0.1), Drone(15)), 0.6, 5)
    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(15, 0.6, 0.2))   # GPS errors: recoveries too
    nodes = deploy_uniform(sc.area, 400, seed=4)
    one = simulate_omni(plan, nodes, sc, seed=3, p_hat_err=5.0, threads=1)
    assert one.extra["recovered"].any()
    _same(one, simulate_omni(plan, nodes, sc, seed=3, p_hat_err=5.0, threads=threads))


@pytest.mark.parametrize("threads", [2, 3])
def test_dir_in_parts_is_bit_identical(threads):
    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(15))
    plan = plan_dir(sc, 0.6, 5)
    nodes = deploy_uniform(sc.area, 400, seed=4)
    _same(simulate_dir(plan, nodes, sc, seed=3, threads=1), simulate_dir(plan, nodes, sc, seed=3, threads=threads))


def test_strip_threads_run_the_serial_kernels_with_the_same_bits():
    """A strip's thread (serial_kernels_here) runs the serial measurement and trilateration kernels,
    bit-identical to the parallel ones the main thread runs on large blocks."""
    import threading

    from skyloc.model import ranging, trilateration
    from skyloc.model.ranging import measure_keyed_at, serial_kernels_here
    from skyloc.model.trilateration import trilaterate

    rng = np.random.default_rng(2)
    W, P = rng.uniform(0, 500, (300, 2)), rng.uniform(0, 500, (900, 2))
    m = ranging.PARALLEL_MIN_PAIRS + 777
    wi, ni = rng.integers(0, 300, m), rng.integers(0, 900, m)
    n = trilateration.PARALLEL_MIN_NODES + 321
    A = rng.uniform(0, 300, (n, 3, 2))
    truth = rng.uniform(0, 300, (n, 2))
    d = np.hypot(*(A - truth[:, None]).transpose(2, 0, 1)) + rng.uniform(-0.1, 0.1, (n, 3))

    def run():
        mm = measure_keyed_at(W, P, wi, ni, Drone(15, 0.5, 0.2), Radio(150, 0.1), key=9)
        return mm, trilaterate(A, d)

    main = run()
    out = {}

    def worker():
        serial_kernels_here(True)
        out["serial"] = run()

    t = threading.Thread(target=worker)
    t.start()
    t.join()
    (ma, ta), (mb, tb) = main, out["serial"]
    for f in ("slant", "ground", "below", "in_range", "true_ground"):
        np.testing.assert_array_equal(getattr(ma, f), getattr(mb, f))
    np.testing.assert_array_equal(ta.position, tb.position)
    np.testing.assert_array_equal(ta.status, tb.status)
