"""Closed TSP tours from a fixed home waypoint, behind one interface with interchangeable backends.

LocalizerBee, VerifierBee and PreciseVerifierBee (Secs. 5.5-5.7) use a TSP solver "as a building
block": given ground waypoints, find a short closed path that starts at the home waypoint, visits
every waypoint once and flies back home. :func:`solve_tsp` is that building block; the backend is
chosen with ``method=`` from a registry (networkx style):

=================  ===========================================================================
``"exact"``        Held-Karp dynamic programming, optimal, for at most :data:`EXACT_MAX_POINTS`
                   points (home included): the optimality reference of the contract tests.
``"ortools"``      OR-Tools routing (Apache-2.0), guided local search (50 m solutions or 2 s
                   without a time limit). Its costs are integers:
                   we scale distances to **millimetres** (``round(1000 * d)``).
``"lkh"``          LKH-3 (chained Lin-Kernighan, the thesis's choice for Fig. 5.5) through the
                   optional ``elkai`` package (non-commercial licence: not installed by default,
                   ``pip install elkai``). LKH rounds weights to integers, so we pass
                   millimetres too.
``"christofides"`` networkx's Christofides 3/2-approximation (deterministic).
``"two-opt"``      nearest neighbour + 2-opt + Or-opt local search, iterated with seeded
                   double-bridge kicks; compiled with numba. Fast: the default inside the bees,
                   which call the solver many times.
=================  ===========================================================================

Whatever the backend, the returned :class:`Tour` is re-measured in floating point (``length`` is
the Euclidean length of the closed polyline, never the integer objective of a backend).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_nonnegative
from ..exceptions import ParameterError
from ..seeding import SeedLike, as_generator

__all__ = [
    "EXACT_MAX_POINTS",
    "MM_PER_M",
    "Tour",
    "available_tsp_methods",
    "held_karp",
    "register_tsp",
    "solve_tsp",
    "tour_length",
    "tsp_methods",
]

#: Held-Karp is O(2^N N^2) in time and O(2^N N) in memory: 12 points (home included) is instant.
EXACT_MAX_POINTS = 12

#: Integer backends (OR-Tools, LKH) see distances in millimetres: ``round(MM_PER_M * d)``.
MM_PER_M = 1000.0
#: Largest integer weight handed to LKH (its internal x100 must stay within 32-bit integers).
LKH_MAX_WEIGHT = 2.0e7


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
    """

    order: np.ndarray
    length: float
    method: str
    seconds: float
    optimal: bool = False


def tour_length(points: np.ndarray, order: np.ndarray) -> float:
    """Length of the polyline ``points[order]`` (pass a closed order to get a closed tour)."""
    p = np.asarray(points, float)[np.asarray(order, int)]
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def _dist_matrix(p: np.ndarray) -> np.ndarray:
    diff = p[:, None, :] - p[None, :, :]
    return np.hypot(diff[..., 0], diff[..., 1])


_Backend = Callable[[np.ndarray, np.random.Generator, float | None, dict], tuple[np.ndarray, bool]]
_REGISTRY: dict[str, _Backend] = {}


def register_tsp(name: str) -> Callable[[_Backend], _Backend]:
    """Register a backend ``fn(points (m, 2), rng, time_limit, options) -> (order (m,), optimal)``.

    The backend returns an open order starting at index 0 (the caller has moved home to index 0);
    :func:`solve_tsp` closes it, re-measures it and checks it is a permutation.
    """

    def deco(fn: _Backend) -> _Backend:
        _REGISTRY[name] = fn
        return fn

    return deco


def tsp_methods() -> list[str]:
    """Every registered backend name (some may need an optional package)."""
    return sorted(_REGISTRY)


def available_tsp_methods() -> list[str]:
    """Registered backends whose dependencies are importable here."""
    out = []
    for m in tsp_methods():
        if m == "lkh":
            try:
                import elkai  # noqa: F401
            except ImportError:
                continue
        out.append(m)
    return out


def solve_tsp(points, home: int = 0, method: str = "two-opt", seed: SeedLike = 0,
              time_limit: float | None = None, **options) -> Tour:
    """Shortest closed tour from ``home`` through every point (approximately, except ``"exact"``).

    Parameters
    ----------
    points : array (m, 2)
        Ground waypoints in metres (floats).
    home : int
        Index of the home waypoint: the tour starts and ends there.
    method : str
        Backend name, see the module docstring and :func:`tsp_methods`.
    seed : int | Generator | None
        Seed of the randomized backends (``"two-opt"`` kicks); the others are deterministic.
    time_limit : float, optional
        Wall-clock budget in seconds for the anytime backends (``"ortools"``, ``"two-opt"``).
        Results are reproducible only when the backend stops on its own limits first.
    **options
        Backend specific (``kicks`` for two-opt, default 50, and ``initial``: an open order starting at home to improve
        instead of the nearest-neighbour tour; ``runs`` for lkh, default 1).

    Returns
    -------
    Tour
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
        check_nonnegative("time_limit", time_limit, "solve_tsp")
    if method not in _REGISTRY:
        raise ParameterError(f"Unknown TSP method {method!r}; choose one of {', '.join(tsp_methods())}.")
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
    t0 = time.process_time()
    if m <= 3:
        local, optimal = np.arange(m), True
    else:
        local, optimal = _REGISTRY[method](q, rng, time_limit, options)
    seconds = time.process_time() - t0
    local = np.asarray(local, int)
    if local[0] != 0 or sorted(local.tolist()) != list(range(m)):
        raise RuntimeError(f"TSP backend {method!r} returned a non-permutation")  # a bug, not a user error
    order = np.concatenate([perm[local], [home]])
    return Tour(order=order, length=tour_length(p, order), method=method, seconds=seconds, optimal=optimal)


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
    order = []
    mask = full - 1
    while j >= 0:
        order.append(j + 1)
        pj = int(parent[mask, j])
        mask ^= 1 << j
        j = pj
    return np.array([0] + order[::-1]), total


@register_tsp("exact")
def _exact(q, rng, time_limit, options):
    m = len(q)
    limit = int(options.get("max_points", EXACT_MAX_POINTS))
    if m > limit:
        raise ParameterError(f"The exact TSP (Held-Karp) handles at most {limit} points; got {m}. "
                             "Use --tsp ortools, lkh, christofides or two-opt.")
    order, _ = held_karp(_dist_matrix(q))
    return order, True


# --------------------------------------------------------------------------------------------
# christofides (networkx)
# --------------------------------------------------------------------------------------------

@register_tsp("christofides")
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
# ortools
# --------------------------------------------------------------------------------------------

@register_tsp("ortools")
def _ortools(q, rng, time_limit, options):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    m = len(q)
    # OR-Tools routing wants integer arc costs: millimetres.
    cost = np.rint(_dist_matrix(q) * MM_PER_M).astype(np.int64)
    manager = pywrapcp.RoutingIndexManager(m, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitMatrix(cost.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    # Guided local search. Without a time limit it stops after 50 m solutions (deterministic:
    # reproducible) or after a 2 s safety cap, whichever comes first; with a time limit it runs
    # until then (anytime, not reproducible across machines).
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    if time_limit is None:
        params.solution_limit = int(options.get("solution_limit", 50 * m))
        params.time_limit.FromMilliseconds(2000)
    else:
        params.time_limit.FromMilliseconds(max(1, int(1000 * time_limit)))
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

@register_tsp("lkh")
def _lkh(q, rng, time_limit, options):
    try:
        import elkai
    except ImportError:
        raise ParameterError("The 'lkh' TSP needs the optional package elkai (non-commercial licence): "
                             "pip install elkai, or use --tsp ortools.") from None
    # LKH silently rounds weights to integers: hand it millimetres. It also multiplies weights by
    # 100 internally in 32-bit integers, so beyond ~21 km between two waypoints millimetres would
    # overflow (a wrong tour or an abort): then use the finest unit that keeps weights <= 2e7.
    dist = _dist_matrix(q)
    scale = min(MM_PER_M, LKH_MAX_WEIGHT / max(float(dist.max()), 1e-9))
    cost = np.rint(dist * scale).astype(np.int64)
    cycle = elkai.DistanceMatrix(cost.tolist()).solve_tsp(runs=int(options.get("runs", 1)))
    cycle = list(cycle)
    if len(cycle) == len(q) + 1:
        cycle = cycle[:-1]
    i = cycle.index(0)
    return np.array(cycle[i:] + cycle[:i]), False


# --------------------------------------------------------------------------------------------
# two-opt (numba)
# --------------------------------------------------------------------------------------------

try:  # numba is a core dependency; the pure-python fallback keeps the module importable anyway
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*a, **k):
        return (lambda f: f) if not (a and callable(a[0])) else a[0]


@njit(cache=True)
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


@njit(cache=True)
def _local_search(tour, d):
    """2-opt and Or-opt (segments of 1-3 moved, possibly reversed) to a local optimum; node 0 fixed first."""
    m = tour.shape[0]
    eps = 1e-9
    improved = True
    while improved:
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
    return tour


@njit(cache=True)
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


@register_tsp("two-opt")
def _two_opt(q, rng, time_limit, options):
    d = _dist_matrix(q)
    init = options.get("initial")
    start = _nearest_neighbour(d) if init is None else np.asarray(init, np.int64).copy()
    tour = _local_search(start, d)
    best_len = _closed_len(tour, d)
    kicks = int(options.get("kicks", 50))
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    best = tour.copy()
    for _ in range(kicks if len(q) >= 8 else 0):
        if deadline is not None and time.perf_counter() > deadline:
            break
        cand = _local_search(_double_bridge(best, rng), d)
        cl = _closed_len(cand, d)
        if cl < best_len - 1e-9:
            best, best_len = cand, cl
    return best, False

