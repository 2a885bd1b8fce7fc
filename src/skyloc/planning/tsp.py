"""Closed TSP tours from a fixed home waypoint, behind one interface with interchangeable backends.

LocalizerBee, VerifierBee and PreciseVerifierBee (Secs. 5.5-5.7) use a TSP solver "as a building
block": given ground waypoints, find a short closed path that starts at the home waypoint, visits
every waypoint once and flies back home. :func:`solve_tsp` is that building block; the backend is
chosen with ``method=`` from a registry (networkx style), ``None`` meaning
:data:`DEFAULT_TSP_METHOD`:

=================  ===========================================================================
``"fast-tsp"``     fast-tsp (MIT, Rust): Lin-Kernighan local search with alpha-nearness
                   candidates and kicks, exact below 21 points. Anytime: it uses its whole time
                   budget (default :func:`fast_tsp_budget`). Its weights are 16-bit integers:
                   distances are scaled so the longest one is 65535 (see ``_fast_tsp``).
``"exact"``        Held-Karp dynamic programming, optimal, for at most :data:`EXACT_MAX_POINTS`
                   points (home included): the optimality reference of the contract tests.
``"ortools"``      OR-Tools routing (Apache-2.0), guided local search (50 m solutions or 2 s
                   without a time limit). Its costs are integers: we scale distances to
                   **millimetres** (``round(1000 * d)``).
``"lkh"``          LKH-3 (chained Lin-Kernighan, the thesis's choice for Fig. 5.5) through the
                   optional ``elkai`` package (non-commercial licence: not installed by default,
                   ``pip install elkai``). LKH rounds weights to integers, so we pass
                   millimetres too.
``"christofides"`` networkx's Christofides 3/2-approximation (deterministic).
``"two-opt"``      nearest neighbour + 2-opt + Or-opt local search, iterated with seeded
                   double-bridge kicks; compiled with numba (lazily). Deterministic for a seed,
                   accepts an ``initial`` tour to improve. O(m^2) per round (distance matrix).
``"or-opt"``       the default: Hilbert-curve construction, 2-opt + Or-opt with 10 nearest
                   neighbours (cKDTree) and don't-look bits, iterated with seeded segment-swap
                   kicks up to a count (:func:`or_opt_kicks`) or until :func:`or_opt_patience`
                   kicks in a row gain nothing; numba, no distance matrix (O(m k) memory).
                   Deterministic for a seed, accepts an ``initial`` tour.
=================  ===========================================================================

Whatever the backend, the returned :class:`Tour` is re-measured in floating point (``length`` is
the Euclidean length of the closed polyline, never the integer objective of a backend).

Guards (issues 9 and 11): unknown options are refused with the list of the backend's options;
the memory a backend needs (its distance matrices, graphs, lists) is estimated before anything is
allocated and refused above ``memory_limit`` (default :data:`MEMORY_LIMIT_BYTES`); two-opt's local
search is bounded (:data:`TWO_OPT_MAX_ROUNDS`, improvements below rounding are not moves); and a
KeyboardInterrupt (Ctrl-C) during any backend propagates as a plain KeyboardInterrupt once the
backend has stopped (OR-Tools, fast-tsp and two-opt within about 50 ms; LKH, which cannot be
interrupted, when its run ends), leaving no thread behind.
"""

from __future__ import annotations

import contextlib
import importlib.util
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_int, check_positive
from ..exceptions import ParameterError, caused_by_interrupt
from ..seeding import SeedLike, as_generator

__all__ = [
    "DEFAULT_TSP_METHOD",
    "EXACT_MAX_POINTS",
    "MEMORY_LIMIT_BYTES",
    "MM_PER_M",
    "Tour",
    "available_tsp_methods",
    "estimate_tsp_memory",
    "fast_tsp_budget",
    "held_karp",
    "hilbert_order",
    "neighbour_distances",
    "neighbour_lists",
    "or_opt_kicks",
    "or_opt_patience",
    "register_tsp",
    "solve_tsp",
    "tour_length",
    "tsp_methods",
    "tsp_options",
]

#: Backend of ``solve_tsp(method=None)``, hence of the bee planners and ``secure tsp`` when they
#: pass ``tsp=None``: the seeded or-opt, within 0.5 % of fast-tsp at <= 3x its time from 100 to
#: 10^4 points and reproducible for a seed (a kick count, not a clock), where fast-tsp's release
#: (0.2.2) takes no seed (docs/decisions/perf.md sec. 8, ``test_default_method_is_reproducible_for_a_seed``).
DEFAULT_TSP_METHOD = "or-opt"

#: Held-Karp is O(2^N N^2) in time and O(2^N N) in memory: 12 points (home included) is instant.
EXACT_MAX_POINTS = 12

#: Integer backends (OR-Tools, LKH) see distances in millimetres: ``round(MM_PER_M * d)``.
MM_PER_M = 1000.0
#: Largest integer weight handed to LKH (its internal x100 must stay within 32-bit integers).
LKH_MAX_WEIGHT = 2.0e7
#: fast-tsp stores distances as unsigned 16-bit integers (``u16`` in its Rust core).
FAST_TSP_MAX_WEIGHT = 65535

#: Default memory limit of one solve (bytes); ``solve_tsp(memory_limit=...)`` overrides it.
MEMORY_LIMIT_BYTES = 2 * 2**30

#: fast-tsp's default wall-clock budget: ``FAST_TSP_SECONDS_PER_POINT * m`` clipped to
#: [FAST_TSP_MIN_SECONDS, FAST_TSP_MAX_SECONDS] (benchmarks/bench_tsp.py).
FAST_TSP_SECONDS_PER_POINT = 4e-4
FAST_TSP_MIN_SECONDS = 0.05
FAST_TSP_MAX_SECONDS = 2.0

#: two-opt: a local search ends at a local optimum or after this many rounds (one round is a
#: 2-opt sweep and the Or-opt sweeps, O(m^2)); from a nearest-neighbour tour of 2000 random
#: points the optimum is reached in well under 100.
TWO_OPT_MAX_ROUNDS = 1000
#: two-opt: a move counts only if it shortens the tour by more than
#: max(1e-9 m, TWO_OPT_REL_EPS * the longest distance): below that the gain is rounding noise,
#: and accepting noise makes the search cycle forever (seen with a home point 10^7 m away).
TWO_OPT_REL_EPS = 1e-13

#: Rows of the distance matrix computed at a time (bounds the temporaries to a few MB).
_BLOCK_ROWS = 256


@dataclass(frozen=True)
class Tour:
    """A closed tour.

    Attributes
    ----------
    order : ndarray (m + 1,) of int
        Indices into the input points, a permutation of ``range(m)`` that starts at ``home`` with
        ``home`` appended at the end (closed tour).
    length : float
        Euclidean length of the closed tour (m), recomputed in floating point.
    method : str
        Backend used.
    seconds : float
        CPU time of the solve (``time.process_time``).
    optimal : bool
        True when the backend proves optimality (``"exact"``, or m <= 3).
    history : tuple of (float, float)
        Anytime curve where the backend reports one: (wall-clock seconds since the start, tour
        length in metres) of each improving solution (OR-Tools: its integer objective in metres,
        exact to m/2 mm; two-opt: after the first descent and each successful kick).
    """

    order: np.ndarray
    length: float
    method: str
    seconds: float
    optimal: bool = False
    history: tuple = field(default=(), compare=False)


def tour_length(points: np.ndarray, order: np.ndarray) -> float:
    """Length of the polyline ``points[order]`` (pass a closed order to get a closed tour)."""
    p = np.asarray(points, float)[np.asarray(order, int)]
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def _dist_blocks(p: np.ndarray) -> Iterator[tuple[slice, np.ndarray]]:
    """Euclidean distances, ``_BLOCK_ROWS`` rows at a time (no (m, m, 2) temporary)."""
    x, y = p[:, 0], p[:, 1]
    for i in range(0, len(p), _BLOCK_ROWS):
        rows = slice(i, min(i + _BLOCK_ROWS, len(p)))
        yield rows, np.hypot(x[rows, None] - x[None, :], y[rows, None] - y[None, :])


def _dist_matrix(p: np.ndarray) -> np.ndarray:
    d = np.empty((len(p), len(p)))
    for rows, block in _dist_blocks(p):
        d[rows] = block
    return d


# --------------------------------------------------------------------------------------------
# registry
# --------------------------------------------------------------------------------------------

_Solve = Callable[[np.ndarray, np.random.Generator, float | None, dict], tuple[np.ndarray, bool]]


@dataclass(frozen=True)
class _Backend:
    solve: _Solve
    options: dict           # option name -> one-line description
    memory: Callable[[int], tuple[float, str]]
    needs: str | None       # optional package (import name) or None
    validate: Callable[[int, dict], None] | None


def _matrix_memory(bytes_per_entry: float, what: str) -> Callable[[int], tuple[float, str]]:
    # + the row block being computed and its two difference temporaries
    return lambda m: (bytes_per_entry * m * m + 32.0 * _BLOCK_ROWS * m, what)


_REGISTRY: dict[str, _Backend] = {}


def register_tsp(name: str, options: dict | None = None, memory: Callable[[int], tuple[float, str]] | None = None,
                 needs: str | None = None, validate: Callable[[int, dict], None] | None = None
                 ) -> Callable[[_Solve], _Solve]:
    """Register a backend ``fn(points (m, 2), rng, time_limit, options) -> (order (m,), optimal)``.

    The backend returns an open order starting at index 0 (the caller has moved home to index 0);
    :func:`solve_tsp` closes it, re-measures it and checks it is a permutation.

    Parameters
    ----------
    name : str
        Backend name for ``method=``.
    options : dict, optional
        The options it accepts (name -> description); any other option is refused.
    memory : callable, optional
        ``m -> (bytes, what)``: the peak memory of a solve on m points and what takes it
        (default: one float64 distance matrix).
    needs : str, optional
        Import name of an optional package (the backend is then listed by
        :func:`available_tsp_methods` only where it is installed).
    validate : callable, optional
        ``(m, options) -> None``, raises :class:`ParameterError` before the memory check.
    """

    def deco(fn: _Solve) -> _Solve:
        _REGISTRY[name] = _Backend(fn, dict(options or {}),
                                   memory or _matrix_memory(8.0, "a float64 distance matrix"), needs, validate)
        return fn

    return deco


def tsp_methods() -> list[str]:
    """Every registered backend name (some may need an optional package)."""
    return sorted(_REGISTRY)


def available_tsp_methods() -> list[str]:
    """Registered backends whose dependencies are installed here (checked without importing them)."""
    return [m for m in tsp_methods()
            if (need := _REGISTRY[m].needs) is None or importlib.util.find_spec(need) is not None]


def tsp_options(method: str | None = None) -> dict:
    """The options ``method`` accepts (name -> description)."""
    return dict(_backend(method)[1].options)


def estimate_tsp_memory(m: int, method: str | None = None) -> tuple[float, str]:
    """Estimated peak memory (bytes) of ``solve_tsp`` on ``m`` points, and what takes it."""
    return _backend(method)[1].memory(int(m))


def fast_tsp_budget(m: int) -> float:
    """fast-tsp's default wall-clock budget (s) for ``m`` points, see FAST_TSP_SECONDS_PER_POINT."""
    return float(np.clip(FAST_TSP_SECONDS_PER_POINT * m, FAST_TSP_MIN_SECONDS, FAST_TSP_MAX_SECONDS))


def _backend(method: str | None) -> tuple[str, _Backend]:
    name = DEFAULT_TSP_METHOD if method is None else method
    if name not in _REGISTRY:
        raise ParameterError(f"Unknown TSP method {name!r}; choose one of {', '.join(tsp_methods())}.")
    return name, _REGISTRY[name]


def _gib(b: float) -> str:
    g = b / 2**30
    return f"{g:,.0f} GiB" if g >= 10 else (f"{g:.3g} GiB" if g >= 0.1 else f"{b / 2**20:.3g} MiB")


def solve_tsp(points: ArrayLike, home: int = 0, method: str | None = None, seed: SeedLike = 0,
              time_limit: float | None = None, memory_limit: float | None = None, **options) -> Tour:
    """Shortest closed tour from ``home`` through every point (approximately, except ``"exact"``).

    The TSP "building block" of LocalizerBee, VerifierBee and PreciseVerifierBee (Secs. 5.5-5.7):
    a closed path that starts at the home waypoint, visits every waypoint once and flies back.
    The backends are listed in the module docstring.

    Parameters
    ----------
    points : array (m, 2)
        Ground waypoints in metres (floats).
    home : int
        Index of the home waypoint: the tour starts and ends there.
    method : str, optional
        Backend name, see the module docstring and :func:`tsp_methods`; None:
        :data:`DEFAULT_TSP_METHOD`.
    seed : int | Generator | None
        Seed of the randomized backends (``"two-opt"`` kicks); the others are deterministic or,
        like fast-tsp (whose release has no seed), draw their own randomness.
    time_limit : float, optional
        Wall-clock budget in seconds (> 0) for the anytime backends (``"fast-tsp"``,
        ``"ortools"``, ``"two-opt"``). Results are reproducible only when the backend stops on its
        own limits first (never for fast-tsp beyond 20 points).
    memory_limit : float, optional
        Bytes a solve may use (default :data:`MEMORY_LIMIT_BYTES`); see :func:`estimate_tsp_memory`.
    **options
        Backend specific, see :func:`tsp_options` (two-opt: ``kicks``, default 50, and
        ``initial``: an open order starting at home to improve instead of the nearest-neighbour
        tour; or-opt: ``kicks`` (:func:`or_opt_kicks`), ``patience`` (:func:`or_opt_patience`) and
        ``initial``; lkh: ``runs``, default 1; ortools: ``solution_limit``; exact: ``max_points``).

    Returns
    -------
    Tour
        The closed ``order`` (home first and last), its Euclidean ``length``, the backend used.

    Raises
    ------
    ParameterError
        Bad points, home, time limit, method or option, or a solve that would need more memory
        than ``memory_limit``.
    KeyboardInterrupt
        On Ctrl-C, once the backend has stopped.

    Examples
    --------
    >>> pts = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [5, 5]], float)
    >>> tour = solve_tsp(pts, method="exact")
    >>> tour.order, round(tour.length, 3), tour.optimal
    (array([0, 4, 3, 2, 1, 0]), 44.142, True)
    >>> round(solve_tsp(pts, seed=0).length, 3)     # the default backend finds the optimum here
    44.142
    >>> solve_tsp(pts, method="two-opt", kick=3)
    Traceback (most recent call last):
    ...
    skyloc.exceptions.ParameterError: Unknown option 'kick' for the 'two-opt' TSP; its options: initial, kicks.
    """
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError(f"The 'points' parameter of solve_tsp must have shape (m, 2). Got {p.shape} instead.")
    if not np.all(np.isfinite(p)):
        raise ParameterError("The 'points' parameter of solve_tsp must be finite.")
    m = len(p)
    if m == 0:
        raise ParameterError("The 'points' parameter of solve_tsp must hold at least the home waypoint.")
    home = check_int("home", home, "solve_tsp", 0)
    if home >= m:
        raise ParameterError(f"The 'home' parameter of solve_tsp must be < {m}. Got {home} instead.")
    if time_limit is not None:
        time_limit = check_positive("time_limit", time_limit, "solve_tsp")
    method, backend = _backend(method)
    unknown = sorted(set(options) - set(backend.options))
    if unknown:
        valid = ", ".join(sorted(backend.options)) or "none"
        raise ParameterError(f"Unknown option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
                             f"for the {method!r} TSP; its options: {valid}.")
    if backend.validate is not None:
        backend.validate(m, options)
    limit = MEMORY_LIMIT_BYTES if memory_limit is None else check_positive("memory_limit", memory_limit, "solve_tsp")
    need, what = backend.memory(m)
    if m > 3 and need > limit:
        raise ParameterError(f"The {method!r} TSP on {m} points needs about {_gib(need)} ({what}), above the "
                             f"memory limit of {_gib(limit)}: use fewer points, or raise memory_limit.")
    rng = as_generator(seed)
    # Move home to index 0 so every backend starts there.
    perm = np.concatenate([[home], np.delete(np.arange(m), home)])
    q = p[perm]
    if options.get("initial") is not None:
        inv = np.empty(m, int)
        inv[perm] = np.arange(m)
        init = np.asarray(options["initial"], int)
        init = init[:-1] if len(init) == m + 1 else init
        if len(init) != m or init[0] != home or sorted(init.tolist()) != list(range(m)):
            raise ParameterError("The 'initial' option of solve_tsp must be a permutation starting at home.")
        options = {**options, "initial": inv[init]}
    history: list = []
    t0 = time.process_time()
    if m <= 3:
        local, optimal = np.arange(m), True
    else:
        try:
            local, optimal = backend.solve(q, rng, time_limit, {**options, "_history": history})
        except SystemError as exc:          # numba wraps a Ctrl-C that lands inside compiled code
            if caused_by_interrupt(exc):
                raise KeyboardInterrupt from None
            raise
    seconds = time.process_time() - t0
    local = np.asarray(local, int)
    if local[0] != 0 or sorted(local.tolist()) != list(range(m)):
        raise RuntimeError(f"TSP backend {method!r} returned a non-permutation")  # a bug, not a user error
    order = np.concatenate([perm[local], [home]])
    return Tour(order=order, length=tour_length(p, order), method=method, seconds=seconds, optimal=optimal,
                history=tuple(history))


@contextlib.contextmanager
def _sigint_as_flag() -> Iterator[list]:
    """Turn Ctrl-C into a flag for the duration of a C++ search (OR-Tools), raised again on exit.

    The search swallows exceptions raised in its Python callbacks: the callback polls the flag
    and cancels the search; on exit a KeyboardInterrupt is raised if Ctrl-C came. Only in the
    main thread with Python's default handler (anything else is left to whoever installed it).
    """
    flag = [False]
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield flag
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: flag.__setitem__(0, True))
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)
    if flag[0]:
        raise KeyboardInterrupt


# --------------------------------------------------------------------------------------------
# exact: Held-Karp
# --------------------------------------------------------------------------------------------

def held_karp(dist: np.ndarray) -> tuple[np.ndarray, float]:
    """Optimal closed tour from node 0 by Held-Karp dynamic programming, O(2^m m^2).

    Written by hand in numpy rather than taken from ``python-tsp``: python-tsp depends on
    ``tsplib95``, which pins ``networkx < 3`` and so conflicts with the networkx 3 we use for
    Christofides.

    Parameters
    ----------
    dist : (m, m) array of float distances.

    Returns
    -------
    order : (m,) open tour starting at 0; cost : its closed length.
    """
    d = np.asarray(dist, float)
    m = len(d)
    if m <= 3:
        order = np.arange(m)
        return order, float(sum(d[order[i], order[(i + 1) % m]] for i in range(m)) if m > 1 else 0.0)
    k = m - 1                      # cities 1..m-1 are bits 0..k-1
    full = 1 << k
    cost = np.full((full, k), np.inf)
    parent = np.full((full, k), -1, dtype=np.int64)
    dd = d[1:, 1:]
    for j in range(k):
        cost[1 << j, j] = d[0, j + 1]
    bits = (np.arange(full)[:, None] >> np.arange(k)[None, :]) & 1
    popcount = bits.sum(1)
    for size in range(2, k + 1):
        masks = np.flatnonzero(popcount == size)
        mb = bits[masks].astype(bool)                        # (M, k)
        for j in range(k):
            sel = mb[:, j]
            if not sel.any():
                continue
            ms = masks[sel]
            prev = ms ^ (1 << j)
            cand = cost[prev] + dd[:, j][None, :]            # (M', k): come from i to j
            cand[~bits[prev].astype(bool)] = np.inf
            best = np.argmin(cand, axis=1)
            cost[ms, j] = cand[np.arange(len(ms)), best]
            parent[ms, j] = best
    last = cost[full - 1] + d[1:, 0]
    j = int(np.argmin(last))
    total = float(last[j])
    path: list[int] = []
    mask = full - 1
    while j >= 0:
        path.append(j + 1)
        pj = int(parent[mask, j])
        mask ^= 1 << j
        j = pj
    return np.array([0] + path[::-1]), total


def _exact_validate(m: int, options: dict) -> None:
    limit = int(options.get("max_points", EXACT_MAX_POINTS))
    if m > limit:
        raise ParameterError(f"The exact TSP (Held-Karp) handles at most {limit} points; got {m}. "
                             "Use --tsp fast-tsp, ortools, lkh, christofides or two-opt.")


def _exact_memory(m: int) -> tuple[float, str]:
    k = max(m - 1, 1)
    # cost (float64), parent and bits (int64) tables of 2^k x k, plus the bits[masks] copies
    return 4.0 * 8.0 * k * 2.0 ** min(k, 1000), "Held-Karp's 2^(m-1) x (m-1) tables"


@register_tsp("exact", options={"max_points": f"refuse more points than this (default {EXACT_MAX_POINTS})"},
              memory=_exact_memory, validate=_exact_validate)
def _exact(q, rng, time_limit, options):
    order, _ = held_karp(_dist_matrix(q))
    return order, True


# --------------------------------------------------------------------------------------------
# christofides (networkx)
# --------------------------------------------------------------------------------------------

@register_tsp("christofides", memory=_matrix_memory(300.0, "a networkx complete graph, ~600 bytes per edge"))
def _christofides(q, rng, time_limit, options):
    import networkx as nx
    from networkx.algorithms.approximation import christofides

    d = _dist_matrix(q)
    g = nx.complete_graph(len(q))
    for u, v in g.edges:
        g[u][v]["weight"] = float(d[u, v])
    cycle = christofides(g, weight="weight")[:-1]
    i = cycle.index(0)
    return np.array(cycle[i:] + cycle[:i]), False


# --------------------------------------------------------------------------------------------
# fast-tsp
# --------------------------------------------------------------------------------------------

def _max_distance(q):
    m = q.shape[0]
    best = 0.0
    for i in range(m):
        for j in range(i + 1, m):
            dx = q[i, 0] - q[j, 0]
            dy = q[i, 1] - q[j, 1]
            best = max(best, dx * dx + dy * dy)
    return np.sqrt(best)


def _u16_weights(q, s, out):
    # whole rows (row-major writes); d(i, j) and d(j, i) are the same floating-point value
    m = q.shape[0]
    for i in range(m):
        for j in range(m):
            dx = q[i, 0] - q[j, 0]
            dy = q[i, 1] - q[j, 1]
            out[i, j] = min(np.rint(np.sqrt(dx * dx + dy * dy) * s), 65535.0)


def fast_tsp_weights(q: np.ndarray) -> tuple[np.ndarray, float]:
    """fast-tsp's 16-bit weights ``round(s * d)`` and the scale s (units per metre).

    s = 65535 / d_max: the longest distance uses the whole 16-bit range, so the unit is
    d_max / 65535. A closed tour of length L has every pairwise distance <= L / 2, so a 20 km
    tour has a unit <= 0.15 m and each weight is within 0.08 m of its distance; the search then
    ranks tours by a sum that is within m * 0.08 m of their true lengths, and the tour it
    returns is re-measured in floating point. (fast-tsp sums tour costs in 64-bit integers: no
    overflow.) Two compiled passes without temporaries: the matrix is the only allocation.
    """
    q = np.ascontiguousarray(q, dtype=np.float64)
    dmax = float(_jit(_max_distance)(q))
    s = FAST_TSP_MAX_WEIGHT / dmax if dmax > 0 else 1.0
    w = np.empty((len(q), len(q)), np.uint16)
    _jit(_u16_weights)(q, s, w)
    return w, s


@register_tsp("fast-tsp", needs="fast_tsp",
              memory=lambda m: (4.0 * m * m + 1e6, "16-bit distance matrices, ours and fast-tsp's copy"))
def _fast_tsp(q, rng, time_limit, options):
    try:
        import fast_tsp
    except ImportError:  # pragma: no cover - a core dependency
        raise ParameterError("The 'fast-tsp' TSP needs the package fast-tsp: pip install fast-tsp, "
                             "or use --tsp two-opt.") from None
    w, _ = fast_tsp_weights(q)
    budget = fast_tsp_budget(len(q)) if time_limit is None else time_limit
    # One search thread: no pool to leave behind, and the machine's other cores stay free.
    # fast-tsp polls Python's signal handlers every 50 ms and raises KeyboardInterrupt itself.
    cycle = list(fast_tsp.find_tour(w, duration_seconds=budget, max_threads=1))
    i = cycle.index(0)
    order = np.array(cycle[i:] + cycle[:i])
    # It returns either direction of a cycle: fix one, so that equal cycles give equal tours.
    return (order if order[1] < order[-1] else np.concatenate([[0], order[:0:-1]])), False


# --------------------------------------------------------------------------------------------
# ortools
# --------------------------------------------------------------------------------------------

#: Safety cap of the reproducible (solution-limited) OR-Tools run. The solution limit ends the
#: search long before it on an idle machine; tests that need the tour to be the same on any
#: machine raise it with the ``time_cap`` option.
ORTOOLS_TIME_CAP_S = 2.0

@register_tsp("ortools", options={"solution_limit": "stop after this many solutions (default 50 m) "
                                                    "when no time_limit is given",
                                  "time_cap": "safety cap in seconds when no time_limit is given "
                                              f"(default {ORTOOLS_TIME_CAP_S:g}); a slow machine that "
                                              "reaches it gets a machine-dependent tour"},
              memory=_matrix_memory(60.0, "float and integer matrices and the list of lists OR-Tools copies"))
def _ortools(q, rng, time_limit, options):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    m = len(q)
    # OR-Tools routing wants integer arc costs: millimetres.
    cost = np.rint(_dist_matrix(q) * MM_PER_M).astype(np.int64)
    manager = pywrapcp.RoutingIndexManager(m, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitMatrix(cost.tolist())
    del cost
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    # Guided local search. Without a time limit it stops after 50 m solutions (deterministic:
    # reproducible) or after the safety cap (2 s), whichever comes first; with a time limit it runs
    # until then (anytime, not reproducible across machines).
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    if time_limit is None:
        params.solution_limit = int(options.get("solution_limit", 50 * m))
        params.time_limit.FromMilliseconds(int(1000 * float(options.get("time_cap", ORTOOLS_TIME_CAP_S))))
    else:
        params.time_limit.FromMilliseconds(max(1, int(1000 * time_limit)))
    history = options["_history"]
    start = time.perf_counter()
    with _sigint_as_flag() as interrupted:
        def on_solution():
            if interrupted[0]:
                routing.CancelSearch()
                return
            length = routing.CostVar().Max() / MM_PER_M
            if not history or length < history[-1][1]:
                history.append((time.perf_counter() - start, length))

        routing.AddAtSolutionCallback(on_solution)
        sol = routing.SolveWithParameters(params)
    if sol is None:  # pragma: no cover - OR-Tools always finds a TSP tour
        raise RuntimeError("OR-Tools found no tour")
    idx = routing.Start(0)
    order = []
    while not routing.IsEnd(idx):
        order.append(manager.IndexToNode(idx))
        idx = sol.Value(routing.NextVar(idx))
    return np.array(order), False


# --------------------------------------------------------------------------------------------
# lkh (optional: elkai)
# --------------------------------------------------------------------------------------------

@register_tsp("lkh", options={"runs": "LKH runs (default 1)"}, needs="elkai",
              memory=_matrix_memory(60.0, "float and integer matrices and the list of lists elkai copies"))
def _lkh(q, rng, time_limit, options):
    try:
        import elkai
    except ImportError:
        raise ParameterError("The 'lkh' TSP needs the optional package elkai (non-commercial licence): "
                             "pip install elkai, or use --tsp fast-tsp.") from None
    # LKH silently rounds weights to integers: hand it millimetres. It also multiplies weights by
    # 100 internally in 32-bit integers, so beyond ~21 km between two waypoints millimetres would
    # overflow (a wrong tour or an abort): then use the finest unit that keeps weights <= 2e7.
    # LKH cannot be interrupted: Ctrl-C raises KeyboardInterrupt when its run returns.
    dist = _dist_matrix(q)
    scale = min(MM_PER_M, LKH_MAX_WEIGHT / max(float(dist.max()), 1e-9))
    cost = np.rint(dist * scale).astype(np.int64)
    del dist
    cycle = elkai.DistanceMatrix(cost.tolist()).solve_tsp(runs=int(options.get("runs", 1)))
    cycle = list(cycle)
    if len(cycle) == len(q) + 1:
        cycle = cycle[:-1]
    i = cycle.index(0)
    return np.array(cycle[i:] + cycle[:i]), False


# --------------------------------------------------------------------------------------------
# two-opt (numba, compiled on first use)
# --------------------------------------------------------------------------------------------

_JITTED: dict = {}


def _jit(fn):
    """``numba.njit(cache=True)(fn)``, once; numba is imported on the first two-opt solve only."""
    f = _JITTED.get(fn)
    if f is None:
        import numba

        f = _JITTED[fn] = numba.njit(cache=True)(fn)
    return f


def _nearest_neighbour(d):
    m = d.shape[0]
    tour = np.empty(m, np.int64)
    used = np.zeros(m, np.bool_)
    tour[0] = 0
    used[0] = True
    for i in range(1, m):
        last = tour[i - 1]
        best, bj = np.inf, -1
        for j in range(m):
            if not used[j] and d[last, j] < best:
                best, bj = d[last, j], j
        tour[i] = bj
        used[bj] = True
    return tour


def _local_search(tour, d, eps, max_rounds):
    """At most ``max_rounds`` rounds of 2-opt and Or-opt; True at a local optimum.

    Or-opt moves segments of 1-3 nodes, possibly reversed; node 0 stays first. A move counts if
    it gains more than ``eps``. A local optimum is a round without a move.
    """
    m = tour.shape[0]
    for _ in range(max_rounds):
        improved = False
        # 2-opt: reverse tour[i..j]
        for i in range(1, m - 1):
            a, b = tour[i - 1], tour[i]
            for j in range(i + 1, m):
                c = tour[j]
                e = tour[(j + 1) % m]
                delta = d[a, c] + d[b, e] - d[a, b] - d[c, e]
                if delta < -eps:
                    lo, hi = i, j
                    while lo < hi:
                        tour[lo], tour[hi] = tour[hi], tour[lo]
                        lo += 1
                        hi -= 1
                    improved = True
                    a, b = tour[i - 1], tour[i]
        # Or-opt: move segment tour[i..i+L-1] elsewhere
        for L in range(1, 4):
            i = 1
            while i + L - 1 < m:
                s0, s1 = tour[i], tour[i + L - 1]
                p, nx = tour[i - 1], tour[(i + L) % m]
                remove_gain = d[p, s0] + d[s1, nx] - d[p, nx]
                best, bj, brev = -eps, -1, False
                for j in range(m):
                    # insert between tour[j] and tour[j+1], outside the segment and not at its place
                    if j >= i - 1 and j <= i + L - 1:
                        continue
                    u, v = tour[j], tour[(j + 1) % m]
                    add = d[u, s0] + d[s1, v] - d[u, v]
                    add_r = d[u, s1] + d[s0, v] - d[u, v]
                    if remove_gain - add > best + 0.0 and remove_gain - add > eps:
                        best, bj, brev = remove_gain - add, j, False
                    if remove_gain - add_r > best and remove_gain - add_r > eps:
                        best, bj, brev = remove_gain - add_r, j, True
                if bj >= 0:
                    seg = tour[i:i + L].copy()
                    if brev:
                        seg = seg[::-1].copy()
                    rest = np.concatenate((tour[:i], tour[i + L:]))
                    jj = bj if bj < i else bj - L
                    new = np.concatenate((rest[:jj + 1], seg, rest[jj + 1:]))
                    tour[:] = new
                    improved = True
                i += 1
        if not improved:
            return True
    return False


def _closed_len(tour, d):
    m = tour.shape[0]
    s = 0.0
    for i in range(m):
        s += d[tour[i], tour[(i + 1) % m]]
    return s


def _double_bridge(tour: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    m = len(tour)
    a, b, c = np.sort(rng.choice(np.arange(1, m), size=3, replace=False))
    return np.concatenate([tour[:a], tour[c:], tour[b:c], tour[a:b]])


def _descend(tour, d, eps, deadline):
    """Local search to a local optimum, TWO_OPT_MAX_ROUNDS or the deadline.

    One round per compiled call, so that Ctrl-C and the deadline are honoured between rounds.
    """
    search = _jit(_local_search)
    for _ in range(TWO_OPT_MAX_ROUNDS):
        if search(tour, d, eps, 1) or (deadline is not None and time.perf_counter() > deadline):
            break
    return tour


@register_tsp("two-opt", options={"kicks": "double-bridge kicks after the first descent (default 50)",
                                  "initial": "open tour starting at home to improve (default: nearest neighbour)"})
def _two_opt(q, rng, time_limit, options):
    d = _dist_matrix(q)
    eps = max(1e-9, TWO_OPT_REL_EPS * float(d.max()))
    start = time.perf_counter()
    deadline = None if time_limit is None else start + time_limit
    init = options.get("initial")
    tour = _jit(_nearest_neighbour)(d) if init is None else np.asarray(init, np.int64).copy()
    tour = _descend(tour, d, eps, deadline)
    closed_len = _jit(_closed_len)
    best, best_len = tour.copy(), closed_len(tour, d)
    history = options["_history"]
    history.append((time.perf_counter() - start, best_len))
    kicks = check_int("kicks", options.get("kicks", 50), "solve_tsp (two-opt)", 0)
    for _ in range(kicks if len(q) >= 8 else 0):
        if deadline is not None and time.perf_counter() > deadline:
            break
        cand = _descend(_double_bridge(best, rng), d, eps, deadline)
        cl = closed_len(cand, d)
        if cl < best_len - eps:
            best, best_len = cand, cl
            history.append((time.perf_counter() - start, best_len))
    return best, False


# --------------------------------------------------------------------------------------------
# or-opt (numba, compiled on first use): the default
# --------------------------------------------------------------------------------------------

#: or-opt: candidate neighbours per point (k nearest, scipy cKDTree).
OR_OPT_NEIGHBOURS = 10
#: or-opt: seeded kicks after the first descent, at most ``or_opt_kicks(m)`` = max(3000, min(10 m, 20000 + 2 m))
#: (the ``kicks`` option overrides it): a count, not a clock, so a seed gives one tour on any machine.
#: Chosen with benchmarks/bench_tsp.py --only default (docs/decisions/perf.md, sec. 8).
OR_OPT_KICKS_MIN, OR_OPT_KICKS_PER_POINT, OR_OPT_KICKS_BASE, OR_OPT_KICKS_SLOPE = 3000, 10, 20000, 2
#: or-opt: the kicks stop early once ``or_opt_patience(m)`` = max(1000, 3 m) kicks in a row have not
#: shortened the tour (the ``patience`` option overrides it, 0: never): a rule on the seeded kick
#: sequence, not on a clock, so still one tour per seed. At 100 points the search settles within
#: about 1500 kicks; at 1000 and above the cap usually ends it first.
OR_OPT_PATIENCE_MIN, OR_OPT_PATIENCE_PER_POINT = 1000, 3
#: or-opt: longest segment a kick swaps (capped at m / 4); long segments escape deeper local optima.
OR_OPT_KICK_SEGMENT = 100
#: or-opt: kicks per compiled call (Ctrl-C and ``time_limit`` are checked between calls).
OR_OPT_CHUNK = 1000
#: or-opt: moves a local search after a kick may make (bounds a pathological cascade).
OR_OPT_MAX_MOVES = 1000


def _oropt_kernels():
    """The compiled kernels of :mod:`skyloc.planning._oropt` (numba imported on first use)."""
    k = _JITTED.get("or-opt")
    if k is None:
        import numba

        from . import _oropt

        for name in ("_d", "_wrap", "_reverse", "_move2", "_push", "_in_seg", "_improve_node", "_local_search",
                     "_tour_len", "_solve"):
            setattr(_oropt, name, numba.njit(cache=True)(getattr(_oropt, name)))
        k = _JITTED["or-opt"] = _oropt._solve
    return k


def hilbert_order(q: np.ndarray) -> np.ndarray:
    """Points ordered along a Hilbert curve over their bounding square (2^16 cells a side).

    A deterministic space-filling construction: neighbours on the curve are near in the plane
    (about 25 % above the optimal tour on uniform points, Platzman & Bartholdi 1989).
    """
    side = 1 << 16
    lo = q.min(0)
    span = max(float((q.max(0) - lo).max()), 1e-300)
    xy = np.minimum(((q - lo) / span * (side - 1)).astype(np.int64), side - 1)
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    d = np.zeros(len(q), np.int64)
    s = side // 2
    while s > 0:
        rx = ((x & s) > 0).astype(np.int64)
        ry = ((y & s) > 0).astype(np.int64)
        d += s * s * ((3 * rx) ^ ry)
        flip = ry == 0
        mirror = flip & (rx == 1)
        x = np.where(mirror, side - 1 - x, x)
        y = np.where(mirror, side - 1 - y, y)
        x, y = np.where(flip, y, x), np.where(flip, x, y)
        s //= 2
    return np.argsort(d, kind="stable")


def neighbour_distances(q: np.ndarray, nb: np.ndarray) -> np.ndarray:
    """Distances from each point to its neighbours ``nb``, with the kernel's own formula (bit-identical)."""
    d = q[nb] - q[:, None, :]
    return np.ascontiguousarray(np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2))


def neighbour_lists(q: np.ndarray, k: int) -> np.ndarray:
    """(m, min(k, m - 1)) indices of each point's nearest other points, nearest first (cKDTree)."""
    from scipy.spatial import cKDTree

    m = len(q)
    kk = min(k + 1, m)
    _, idx = cKDTree(q).query(q, k=kk)
    idx = np.asarray(idx, np.int64).reshape(m, kk)
    other = idx != np.arange(m)[:, None]                     # drop self (not always column 0)
    order = np.argsort(~other, axis=1, kind="stable")
    return np.ascontiguousarray(np.take_along_axis(idx, order, 1)[:, :kk - 1])


def or_opt_kicks(m: int) -> int:
    """Default largest number of or-opt kicks for ``m`` points, see OR_OPT_KICKS_PER_POINT."""
    return int(max(OR_OPT_KICKS_MIN, min(OR_OPT_KICKS_PER_POINT * m, OR_OPT_KICKS_BASE + OR_OPT_KICKS_SLOPE * m)))


def or_opt_patience(m: int) -> int:
    """Default number of unsuccessful kicks in a row that ends an or-opt search, see OR_OPT_PATIENCE_MIN."""
    return int(max(OR_OPT_PATIENCE_MIN, OR_OPT_PATIENCE_PER_POINT * m))


def _oropt_memory(m: int) -> tuple[float, str]:
    # neighbour lists (int64), the k-d tree query's distances, the neighbour distances and their
    # (m, k, 2) temporary; tour, positions, queue, coordinates
    return 40.0 * m * (OR_OPT_NEIGHBOURS + 1) + 64.0 * m + 2e5, "neighbour lists (no distance matrix)"


@register_tsp("or-opt", options={"kicks": "seeded kicks after the first descent (default: or_opt_kicks(m))",
                                 "patience": "stop after this many kicks in a row without a gain "
                                             "(default: or_opt_patience(m); 0: never)",
                                 "initial": "open tour starting at home to improve (default: Hilbert curve)"},
              memory=_oropt_memory)
def _or_opt(q, rng, time_limit, options):
    m = len(q)
    init = options.get("initial")
    if init is None:
        order = hilbert_order(q)
        s = int(np.flatnonzero(order == 0)[0])
        tour = np.ascontiguousarray(np.roll(order, -s), np.int64)
    else:
        tour = np.asarray(init, np.int64).copy()
    span = float(np.max(q.max(0) - q.min(0)))
    eps = max(1e-9, TWO_OPT_REL_EPS * span * 1.5)
    kicks = check_int("kicks", options.get("kicks", or_opt_kicks(m)), "solve_tsp (or-opt)", 0)
    patience = check_int("patience", options.get("patience", or_opt_patience(m)), "solve_tsp (or-opt)", 0)
    nb = neighbour_lists(q, OR_OPT_NEIGHBOURS)
    nbd = neighbour_distances(q, nb)
    solve = _oropt_kernels()
    start = time.perf_counter()
    deadline = None if time_limit is None else start + time_limit
    x, y = np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1])
    history = options["_history"]
    length, stall = solve(x, y, tour, nb, nbd, eps, 0, 0, OR_OPT_KICK_SEGMENT, OR_OPT_MAX_MOVES, True, 0, 0)
    history.append((time.perf_counter() - start, float(length)))
    # kicks in chunks, each seeded from rng: Ctrl-C and the deadline are honoured between chunks
    done = 0
    while done < kicks and (patience == 0 or stall < patience) and (deadline is None or time.perf_counter() < deadline):
        chunk = min(OR_OPT_CHUNK, kicks - done)
        new, stall = solve(x, y, tour, nb, nbd, eps, chunk, int(rng.integers(0, 2**31 - 1)), OR_OPT_KICK_SEGMENT,
                           OR_OPT_MAX_MOVES, False, patience, stall)
        done += chunk
        if new < length:
            length = new
            history.append((time.perf_counter() - start, float(length)))
    return tour, False
