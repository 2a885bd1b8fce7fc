"""Contract tests of the TSP layer, run against every backend (skipping the optional ones)."""

import itertools

import numpy as np
import pytest

from skyloc.exceptions import ParameterError
from skyloc.planning.tsp import (
    EXACT_MAX_POINTS,
    MM_PER_M,
    held_karp,
    solve_tsp,
    tour_length,
    tsp_methods,
)

BACKENDS = tsp_methods()


def _need(method):
    if method == "lkh":
        pytest.importorskip("elkai")


def _points(n, seed):
    return np.random.default_rng(seed).random((n, 2)) * 500.0


def _brute_force(p, home=0):
    others = [i for i in range(len(p)) if i != home]
    best = np.inf
    for perm in itertools.permutations(others):
        best = min(best, tour_length(p, [home, *perm, home]))
    return best


def test_registry_has_the_issue_backends():
    assert {"exact", "ortools", "lkh", "christofides", "two-opt"} <= set(BACKENDS)


@pytest.mark.parametrize("method", BACKENDS)
@pytest.mark.parametrize("n,home", [(1, 0), (2, 1), (3, 2), (9, 4), (40, 7)])
def test_tour_is_closed_permutation_with_exact_length(method, n, home):
    _need(method)
    if method == "exact" and n > EXACT_MAX_POINTS:
        pytest.skip("exact is limited to small instances")
    p = _points(n, n)
    t = solve_tsp(p, home=home, method=method, seed=3)
    assert t.order[0] == home and t.order[-1] == home
    assert sorted(t.order[:-1].tolist()) == list(range(n))
    assert t.length == pytest.approx(tour_length(p, t.order), abs=1e-9)
    assert t.seconds >= 0 and t.method == method


#: Options that take the wall clock out of a backend's result (any machine, any load).
_UNCAPPED = {"ortools": {"time_cap": 600.0}}


@pytest.mark.parametrize("method", BACKENDS)
def test_seeds_reproduce(method):
    _need(method)
    # OR-Tools stops on its deterministic solution limit; its 2 s safety cap is raised so that a
    # slow, busy machine cannot stop one of the two runs earlier than the other.
    p = _points(10 if method == "exact" else (20 if method == "ortools" else 60), 5)
    opts = _UNCAPPED.get(method, {})
    a = solve_tsp(p, method=method, seed=42, **opts)
    b = solve_tsp(p, method=method, seed=42, **opts)
    assert np.array_equal(a.order, b.order) and a.length == b.length


@pytest.mark.parametrize("method", BACKENDS)
def test_quality_against_held_karp(method):
    """Within 1 % of the optimum on exactly solvable instances (Christofides: its 3/2 bound)."""
    _need(method)
    factor = 1.5 if method == "christofides" else 1.01
    for seed in range(5):
        p = _points(EXACT_MAX_POINTS, 100 + seed)
        opt = solve_tsp(p, method="exact").length
        assert solve_tsp(p, method=method, seed=seed, **_UNCAPPED.get(method, {})).length <= factor * opt + 1e-9


def test_held_karp_is_optimal_against_brute_force():
    for seed in range(4):
        p = _points(8, seed)
        d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
        order, cost = held_karp(d)
        assert cost == pytest.approx(_brute_force(p), rel=1e-12)
        assert cost == pytest.approx(tour_length(p, list(order) + [0]), rel=1e-12)


def test_exact_refuses_large_instances():
    with pytest.raises(ParameterError, match="at most"):
        solve_tsp(_points(EXACT_MAX_POINTS + 1, 0), method="exact")


def test_bad_inputs():
    with pytest.raises(ParameterError):
        solve_tsp(np.zeros((3, 3)))
    with pytest.raises(ParameterError):
        solve_tsp(_points(4, 0), home=4)
    with pytest.raises(ParameterError, match="Unknown TSP method"):
        solve_tsp(_points(4, 0), method="concorde")
    with pytest.raises(ParameterError):
        solve_tsp(np.array([[0.0, np.nan], [1.0, 1.0]]))


def test_integer_backends_see_millimetres():
    """Points 0.4 mm apart would collapse if LKH/OR-Tools saw metres; at mm they stay distinct."""
    assert MM_PER_M == 1000.0
    p = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0], [5.0, 5.0], [5.3, 5.1]])
    opt = solve_tsp(p, method="exact").length
    assert solve_tsp(p, method="ortools").length <= opt * 1.001


def test_two_opt_initial_tour_never_gets_worse():
    p = _points(80, 9)
    init = np.arange(80)
    t = solve_tsp(p, method="two-opt", kicks=0, initial=init)
    assert t.length <= tour_length(p, list(init) + [0]) + 1e-9


def test_lkh_long_distances_do_not_overflow():
    """Found in review: millimetres times LKH's internal x100 overflow 32 bits beyond ~21 km."""
    pytest.importorskip("elkai")
    rng = np.random.default_rng(0)
    pts = rng.random((11, 2)) * 42_000
    assert solve_tsp(pts, method="lkh").length == pytest.approx(solve_tsp(pts, method="exact").length, rel=1e-9)


# --------------------------------------------------------------------------------------------
# fast-tsp, the default, options, memory and termination guards
# --------------------------------------------------------------------------------------------

import subprocess  # noqa: E402
import sys  # noqa: E402
import tracemalloc  # noqa: E402

import skyloc.planning.tsp as tsp_mod  # noqa: E402
from skyloc.planning.tsp import (  # noqa: E402
    DEFAULT_TSP_METHOD,
    FAST_TSP_MAX_WEIGHT,
    MEMORY_LIMIT_BYTES,
    estimate_tsp_memory,
    fast_tsp_weights,
    tsp_options,
)


def test_default_method_is_registered_and_used():
    assert DEFAULT_TSP_METHOD in BACKENDS
    t = solve_tsp(_points(30, 1))
    assert t.method == DEFAULT_TSP_METHOD
    assert solve_tsp(_points(30, 1), method=None).method == DEFAULT_TSP_METHOD


def test_default_method_is_reproducible_for_a_seed():
    """The contract that keeps fast-tsp (no seed in its release) from being the default: the
    bee planners' seeded plans must be identical run after run."""
    p = _points(150, 8)
    a, b = solve_tsp(p, seed=3), solve_tsp(p, seed=3)
    assert np.array_equal(a.order, b.order)


@pytest.mark.parametrize("method", BACKENDS)
def test_unknown_options_are_refused_with_the_valid_ones(method):
    with pytest.raises(ParameterError) as e:
        solve_tsp(_points(6, 0), method=method, kciks=3)
    msg = str(e.value)
    assert "'kciks'" in msg and method in msg and "\n" not in msg
    for name in tsp_options(method):
        assert name in msg
    if not tsp_options(method):
        assert "its options: none" in msg


def test_two_opt_options_still_work_and_are_validated():
    p = _points(30, 2)
    assert solve_tsp(p, method="two-opt", kicks=0).length > 0
    with pytest.raises(ParameterError, match="kicks"):
        solve_tsp(p, method="two-opt", kicks=-1)


def test_time_limit_must_be_positive():
    for bad in (0, -1, float("nan")):
        with pytest.raises(ParameterError, match="time_limit"):
            solve_tsp(_points(10, 0), time_limit=bad)


def test_fast_tsp_weights_use_the_16_bit_range_with_sub_metre_units_for_a_20_km_tour():
    # 400 points on a circle of circumference 20 km: the optimal tour is ~20 km long
    ang = np.random.default_rng(0).random(400) * 2 * np.pi
    p = 20_000 / (2 * np.pi) * np.stack([np.cos(ang), np.sin(ang)], 1)
    w, s = fast_tsp_weights(p)
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
    assert w.dtype == np.uint16 and int(w.max()) == FAST_TSP_MAX_WEIGHT
    assert 1 / s < 0.16                                   # unit: d_max / 65535 <= (L / 2) / 65535
    assert np.abs(w / s - d).max() <= 0.5 / s + 1e-9      # each weight within half a unit
    t = solve_tsp(p, method="fast-tsp")        # its default budget: a tight limit is machine-dependent
    assert t.length == pytest.approx(tour_length(p, t.order), abs=1e-9)
    assert t.length <= 20_000 * 1.001


def test_fast_tsp_long_distances_do_not_overflow():
    pts = np.random.default_rng(0).random((11, 2)) * 42_000   # 42 km: millimetres would not fit u16
    exact = solve_tsp(pts, method="exact").length
    assert solve_tsp(pts, method="fast-tsp").length == pytest.approx(exact, rel=1e-4)


def test_fast_tsp_tours_have_one_orientation():
    p = _points(18, 4)          # fast-tsp is exact below 21 points: same cycle, same tour
    a, b = solve_tsp(p, method="fast-tsp"), solve_tsp(p, method="fast-tsp")
    assert np.array_equal(a.order, b.order)
    assert a.order[1] < a.order[-2]


def test_memory_is_estimated_before_allocating_and_refused_above_the_limit():
    big = np.random.default_rng(0).random((100_000, 2)) * 1000
    for method in BACKENDS:
        if method == "or-opt":      # neighbour lists, no matrix: 10^5 points fit in a few MB
            assert estimate_tsp_memory(100_000, method)[0] < 0.05 * MEMORY_LIMIT_BYTES
            continue
        with pytest.raises(ParameterError) as e:
            solve_tsp(big, method=method)
        msg = str(e.value)
        assert ("at most" in msg) if method == "exact" else ("GiB" in msg and "memory limit of 2 GiB" in msg)
    need, _ = estimate_tsp_memory(100_000, "two-opt")
    assert need > MEMORY_LIMIT_BYTES * 30
    p = _points(50, 0)
    with pytest.raises(ParameterError, match="memory limit"):
        solve_tsp(p, method="two-opt", memory_limit=10_000)
    assert solve_tsp(p, method="two-opt", memory_limit=1e8).length > 0


@pytest.mark.parametrize("method", ["two-opt", "or-opt", "fast-tsp", "ortools", "christofides", "lkh"])
def test_memory_estimate_bounds_the_traced_peak(method):
    _need(method)
    m = 100 if method == "christofides" else 300        # tracing slows networkx's Python a lot
    p = _points(m, 3)
    solve_tsp(p[:20], method=method)                        # imports and compilation outside
    tracemalloc.start()
    try:
        solve_tsp(p, method=method, time_limit=0.2 if method in ("fast-tsp", "ortools") else None)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= estimate_tsp_memory(m, method)[0]


def test_two_opt_with_a_very_distant_home_finishes():
    """Issue 11: a home 10^7 m away made two-opt cycle on rounding-level 'gains' forever."""
    code = (
        "import numpy as np\n"
        "from skyloc.planning.tsp import solve_tsp\n"
        "p = np.random.default_rng(1).random((100, 2)) * 500\n"
        "p[0] = [1e7, 3e6]\n"
        "t = solve_tsp(p, method='two-opt')\n"
        "print(t.length)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1200, check=True)
    p = np.random.default_rng(1).random((100, 2)) * 500
    p[0] = [1e7, 3e6]
    assert float(out.stdout) >= 2 * np.hypot(*(p[0] - p[1:]).T).min()


def test_two_opt_round_cap_still_returns_a_tour(monkeypatch):
    monkeypatch.setattr(tsp_mod, "TWO_OPT_MAX_ROUNDS", 1)
    p = _points(120, 5)
    capped = solve_tsp(p, method="two-opt", kicks=0)
    monkeypatch.undo()
    full = solve_tsp(p, method="two-opt", kicks=0)
    assert sorted(capped.order[:-1].tolist()) == list(range(120))
    assert full.length <= capped.length + 1e-9


def test_anytime_backends_report_their_history():
    p = _points(60, 6)
    for method in ("two-opt", "ortools"):
        h = solve_tsp(p, method=method, time_limit=0.3 if method == "ortools" else None).history
        assert len(h) >= 1
        lengths = [v for _, v in h]
        assert lengths == sorted(lengths, reverse=True)
        assert all(t >= 0 for t, _ in h)
