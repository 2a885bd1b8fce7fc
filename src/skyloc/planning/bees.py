"""Paths for secure localization and verification: LocalizerBee, VerifierBee, PreciseVerifierBee (ch. 5).

* :func:`plan_localizer_bee` (Sec. 5.5): a grid of isosceles verifiable triangles whose union is
  exactly the area Q, ordered by a TSP tour from the home waypoint in the south-west corner.
* :func:`plan_verifier_bee` (Sec. 5.6, Algorithm 1) and :func:`plan_precise_verifier_bee`
  (Sec. 5.7): for prior positions P'_i known within eps_P, a path whose waypoints form, for every
  node, a verifiable triangle containing the tolerance circle (centre P'_i, radius r_tol = eps_P)
  with every vertex within d_max = sqrt(r^2 - h^2) - r_tol (Eq. 5.1) of P'_i; the precise variant
  also keeps every vertex at ground distance >= d_min and the angles beta_i >= beta_min, so that
  E_L <= eps_L by Eq. (3.9).

The iterative improvement (the thesis leaves its move set open) is documented in
docs/decisions/ch5.md; :func:`skyloc.secure.verification.check_verification_path` is the
independent checker the tests run on every returned path.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validate import check_int, check_nonnegative, check_positive
from ..exceptions import CheckFailedError, InfeasibleError, ParameterError
from ..model.errors import ground_error_instrumental, localization_precision
from ..model.geometry import beta_min as _beta_min
from ..scenario import Area
from ..seeding import SeedLike, as_generator
from .plan import Guarantee, Plan, polyline_length
from .tsp import solve_tsp, tsp_options

__all__ = [
    "DEFAULT_BETA_MIN_DEG",
    "LocalizerGrid",
    "VerifierConstraints",
    "initial_radius",
    "localizer_grid",
    "plan_localizer_bee",
    "plan_precise_verifier_bee",
    "plan_verifier_bee",
    "precise_d_min",
    "triangles_feasible",
]


def _bee_hover() -> dict[str, int]:
    """A bee's hover rule for its plan's ``params``: one ``ranging_hover_s`` per waypoint (distance bounding)."""
    from ..field.route import hover_params  # on use: field/ pulls geodesy and the exporters

    return hover_params(ranging_hovers=1)


#: beta_min used by PreciseVerifierBee when none is given (degrees). The thesis fixes eps_L = 5 eps_s
#: but not the split of Eq. (3.9) between d_min and beta_min: see docs/decisions/ch5.md.
DEFAULT_BETA_MIN_DEG = 40.0


# ============================================================================================
# LocalizerBee
# ============================================================================================

@dataclass(frozen=True)
class LocalizerGrid:
    """The waypoint grid of LocalizerBee (Fig. 5.4).

    Attributes
    ----------
    l_max, t_x, t_y, t_y_max : float
        Maximal side L_max = sqrt(r^2 - h^2), base T_x, height T_y and T_y,max (Sec. 5.5).
    n_x, n_y : int
        ceil(Q_x / L_max) bases per row and ceil(Q_y / T_y,max) triangle rows.
    waypoints : (m, 2) array
        Grid points, line by line from the south.
    triangles : (k, 3) int array
        The verifiable triangles (indices into ``waypoints``), halved ones included.
    """

    l_max: float
    t_x: float
    t_y: float
    t_y_max: float
    n_x: int
    n_y: int
    waypoints: np.ndarray
    triangles: np.ndarray


def localizer_grid(area: Area, r: float, h: float) -> LocalizerGrid:
    """Grid of isosceles triangles of base T_x and height T_y covering Q exactly (Sec. 5.5, Fig. 5.4).

    L_max = sqrt(r^2 - h^2); T_x = Q_x / ceil(Q_x / L_max); T_y,max = sqrt(L_max^2 - (T_x/2)^2);
    T_y = Q_y / ceil(Q_y / T_y,max). Horizontal lines y_j = j T_y; even lines hold the points
    x = 0, T_x, ..., Q_x, odd lines the points x = 0, T_x/2, 3T_x/2, ..., Q_x - T_x/2, Q_x (the end
    points close the two halved triangles of every row). Each row has 2 n_x - 1 whole triangles
    plus 2 halved ones.
    """
    r = check_positive("r", r, "localizer_grid")
    h = check_nonnegative("h", h, "localizer_grid")
    if h >= r:
        raise InfeasibleError(f"Altitude h = {h:g} m is not below the range r = {r:g} m: no verifiable "
                              "triangle exists; fly lower or use a longer range.")
    l_max = math.sqrt(r * r - h * h)
    n_x = max(1, math.ceil(area.qx / l_max - 1e-12))
    t_x = area.qx / n_x
    t_y_max = math.sqrt(l_max ** 2 - (t_x / 2) ** 2)
    n_y = max(1, math.ceil(area.qy / t_y_max - 1e-12))
    t_y = area.qy / n_y
    pts: list[tuple[float, float]] = []
    line_idx: list[list[int]] = []
    for j in range(n_y + 1):
        y = j * t_y
        if j % 2 == 0:
            xs = [i * t_x for i in range(n_x + 1)]
        else:
            xs = [0.0] + [(i + 0.5) * t_x for i in range(n_x)] + [area.qx]
        idx = []
        for x in xs:
            idx.append(len(pts))
            pts.append((x, y))
        line_idx.append(idx)
    tris: list[tuple[int, int, int]] = []
    for j in range(n_y):
        lo, hi = line_idx[j], line_idx[j + 1]
        even, odd = (lo, hi) if j % 2 == 0 else (hi, lo)
        # odd line: [0, c_0, ..., c_{n_x-1}, Q_x]; even line: [e_0, ..., e_{n_x}]
        c = odd[1:-1]
        tris.append((even[0], odd[0], c[0]))                     # halved, west end
        for i in range(n_x):
            tris.append((even[i], even[i + 1], c[i]))            # base on the even line
            if i + 1 < n_x:
                tris.append((c[i], c[i + 1], even[i + 1]))       # base on the odd line
        tris.append((even[-1], odd[-1], c[-1]))                  # halved, east end
    return LocalizerGrid(l_max, t_x, t_y, t_y_max, n_x, n_y, np.array(pts, float), np.array(tris, int))


def plan_localizer_bee(area: Area, r: float, h: float, tsp: str | None = None, seed: SeedLike = 0,
                       time_limit: float | None = None, check_samples: int = 41) -> Plan:
    """LocalizerBee (Sec. 5.5): the triangle grid of :func:`localizer_grid`, then a TSP tour from home.

    Phase (i), waypoint grid construction: isosceles triangles of base T_x = Q_x / ceil(Q_x / L_max)
    and height T_y = Q_y / ceil(Q_y / T_y,max), T_y,max = sqrt(L_max^2 - (T_x / 2)^2), with the
    maximal side L_max = sqrt(r^2 - h^2) (Sec. 5.5, Fig. 5.4). Phase (ii), waypoint ordering: a TSP
    tour from the home waypoint, the south-west corner (0, 0), itself a grid point. Every point of
    Q lies in a verifiable triangle whose sides are <= L_max, hence within range of its three
    vertices (verifiable multilateration, Sec. 5.4).

    Parameters
    ----------
    area : Area
        The deployment area Q.
    r : float
        Communication range r (m), > 0.
    h : float
        Altitude h (m), >= 0 and < r.
    tsp : str, optional
        TSP backend (:func:`skyloc.planning.tsp.solve_tsp`); ``None``: its default.
    seed : int, numpy.random.Generator or None, default 0
        Randomness of the TSP solver.
    time_limit : float, optional
        Time budget of the TSP solver (s).
    check_samples : int, default 41
        Grid of the independent coverage check run on the result
        (:func:`skyloc.secure.verification.check_localizer_coverage`).

    Returns
    -------
    Plan
        ``algorithm="localizer-bee"``; ``params["triangles"]`` holds the verifiable triangles as
        indices into ``waypoints`` (flight order); the guarantee covers the area (no precision).

    Raises
    ------
    ParameterError
        r not > 0 or h not >= 0.
    InfeasibleError
        h >= r.
    CheckFailedError
        The coverage check fails (a bug: the grid covers Q by construction).

    Examples
    --------
    >>> from skyloc import Area
    >>> plan = plan_localizer_bee(Area(200, 200), r=100, h=30)
    >>> plan.n_waypoints, round(plan.length), round(plan.guarantee["l_max"], 2)
    (18, 1082, 95.39)
    """
    from ..secure.verification import check_localizer_coverage

    grid = localizer_grid(area, r, h)
    home = int(np.flatnonzero((grid.waypoints[:, 0] == 0) & (grid.waypoints[:, 1] == 0))[0])
    t0 = time.perf_counter()
    tour = solve_tsp(grid.waypoints, home=home, method=tsp, seed=seed, time_limit=time_limit)
    seconds = time.perf_counter() - t0
    cov = check_localizer_coverage(grid.waypoints, area.qx, area.qy, r, h, samples=check_samples)
    if not cov["ok"]:
        raise CheckFailedError(f"LocalizerBee grid leaves {len(cov['uncovered'])} sample points of Q outside every "
                               f"verifiable triangle (first {cov['uncovered'][0]}); please report this.")
    order = tour.order[:-1]
    inv = np.empty(len(order), int)
    inv[order] = np.arange(len(order))
    wps = grid.waypoints[order]
    return Plan(
        algorithm="localizer-bee",
        waypoints=wps,
        scan=np.full(len(wps), -1),
        number=np.full(len(wps), -1),
        polyline=np.vstack([wps, wps[:1]]),
        altitude=float(h),
        guarantee=Guarantee(covers="area", basis="Sec. 5.5 (verifiable triangles with sides <= L_max)",
                            extra={"verifiable_triangles": "cover Q", "l_max": grid.l_max}),
        params={"area": [area.qx, area.qy], "r": float(r), "h": float(h), "tsp": tour.method,
                "t_x": grid.t_x, "t_y": grid.t_y, "t_y_max": grid.t_y_max, "n_x": grid.n_x,
                "n_y": grid.n_y, "triangles": inv[grid.triangles].tolist(), "solve_seconds": seconds,
                "home": [0.0, 0.0], **_bee_hover()},
    )


# ============================================================================================
# VerifierBee / PreciseVerifierBee
# ============================================================================================

def precise_d_min(eps_l: float, eps_s: float, h: float, beta_min: float) -> float:
    """d_min such that E_L = eps_L at beta_min, from Eq. (3.9) with the instrumental E_d of Eq. (3.1).

    eps_L = eps_s sqrt(1 + h^2/d_min^2) / sin(beta_min/2)  =>  d_min = h / sqrt(k^2 - 1),
    k = (eps_L / eps_s) sin(beta_min / 2). Raises :class:`InfeasibleError` when k <= 1 (the
    precision cannot be met at that beta_min even from infinitely far).
    """
    k = eps_l / eps_s * math.sin(beta_min / 2) if eps_s > 0 else math.inf
    if k <= 1.0:
        raise InfeasibleError(
            f"Precision eps_L = {eps_l:g} m is unreachable with eps_s = {eps_s:g} m at beta_min = "
            f"{math.degrees(beta_min):.1f} deg (needs eps_L > eps_s / sin(beta_min/2)); raise eps_L or beta_min.")
    if h == 0 or math.isinf(k):
        return 0.0
    d = h / math.sqrt(k * k - 1.0)
    # sanity: Eq. (3.9) at d_min gives back eps_L
    assert (abs(float(localization_precision(ground_error_instrumental(d, h, eps_s), beta_min)) - eps_l)
            < 1e-6 * max(1.0, eps_l))
    return d


@dataclass(frozen=True)
class VerifierConstraints:
    """Per-node constraints of a verification path (Secs. 5.6-5.7).

    r_tol : tolerance radius (= eps_P); d_max : Eq. (5.1); d_min, beta_min : PreciseVerifierBee
    only (0 for VerifierBee).
    """

    r_tol: float
    d_max: float
    d_min: float = 0.0
    beta_min: float = 0.0


def triangles_feasible(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                       cons: VerifierConstraints, margin: float = 1e-7) -> np.ndarray:
    """Whether triangle (a, b, c) serves node p (all arrays (..., 2), broadcast): the optimizer's test.

    * every vertex at ground distance <= d_max (Eq. 5.1) and >= d_min + r_tol;
    * the tolerance circle (p, r_tol) inside the triangle: p on the inner side of every edge line at
      distance >= r_tol (this also rules out collinear waypoints);
    * beta_min(p) >= beta_min + 2 asin(r_tol / d) with d the nearest vertex (Sec. 5.7; skipped
      when beta_min = 0).

    The node may be anywhere in its tolerance circle, so the precise constraints must hold for
    every point of it, as Eq. (5.1) already does for d_max: a point q within r_tol of p is at least
    d - r_tol from each vertex, and each line q-v turns by at most asin(r_tol / |v - p|) from p-v,
    so each beta_i moves by at most twice that.
    """
    ok = np.ones(np.broadcast_shapes(p.shape, a.shape, b.shape, c.shape)[:-1], bool)
    hi2 = (cons.d_max - margin) ** 2
    lo2 = (cons.d_min + cons.r_tol + margin) ** 2
    for v in (a, b, c):
        dist2 = (v[..., 0] - p[..., 0]) ** 2 + (v[..., 1] - p[..., 1]) ** 2
        ok &= dist2 <= hi2
        if cons.d_min > 0:
            ok &= dist2 >= lo2
    area2 = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
    sgn = np.sign(area2)
    ok &= sgn != 0
    need = cons.r_tol + margin
    for u, v in ((a, b), (b, c), (c, a)):
        ex, ey = v[..., 0] - u[..., 0], v[..., 1] - u[..., 1]
        # signed distance >= need  <=>  sgn * cross >= need * |edge|  (NaN-free, no division)
        cr = sgn * (ex * (p[..., 1] - u[..., 1]) - ey * (p[..., 0] - u[..., 0]))
        ok &= cr >= need * np.hypot(ex, ey)
    if cons.beta_min > 0 and ok.any():
        shape = ok.shape
        pp = np.broadcast_to(p, shape + (2,))[ok]
        tri = np.stack([np.broadcast_to(a, shape + (2,))[ok], np.broadcast_to(b, shape + (2,))[ok],
                        np.broadcast_to(c, shape + (2,))[ok]], axis=1)
        bm = _beta_min(pp, tri)
        dnear = np.min(np.hypot(*(tri - pp[:, None, :]).transpose(2, 0, 1)), axis=1)
        slack = 2 * np.arcsin(np.minimum(1.0, cons.r_tol / np.maximum(dnear, 1e-300)))
        sub = np.nan_to_num(bm, nan=0.0) >= cons.beta_min + slack + 1e-9
        ok[ok] = sub
    return ok


def _initial_waypoints(priors: np.ndarray, rho: float) -> np.ndarray:
    """Vertices of the regular triangle centred on each prior at distance rho (Sec. 5.6), (n, 3, 2)."""
    ang = np.pi / 2 + np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    off = rho * np.stack([np.cos(ang), np.sin(ang)], 1)
    return priors[:, None, :] + off[None]


class _VerifierState:
    """Waypoints in flight order (index 0 = home, never moved or pruned) and one triangle per node."""

    def __init__(self, w: np.ndarray, tri: np.ndarray, priors: np.ndarray, cons: VerifierConstraints,
                 indexed: bool = True, incremental: bool | None = None):
        self.w = w
        self.tri = tri
        self.p = priors
        self.cons = cons
        # indexed=True: neighbour queries through k-d trees (near-linear in the priors);
        # False: the former all-pairs searches, kept as the slow reference (same plans).
        self.indexed = indexed
        self._ptree = None
        # persistent waypoint ids and per-node "neighbourhood versions", so that a failed
        # re-triangulation is not retried until a waypoint near the node has changed
        self.ids = np.arange(len(w))
        self.node_ver = np.zeros(len(priors), np.int64)
        self.rt_fail: dict[tuple[int, int], int] = {}
        # incremental (default: with the k-d trees): a round recomputes only the waypoints whose
        # inputs may have changed (_RoundCache); False recomputes every waypoint every round
        self.cache = _RoundCache(len(w)) if (indexed if incremental is None else incremental) else None

    def near_nodes(self, points: np.ndarray) -> np.ndarray:
        """The nodes within d_max (+ 1e-6) of one of ``points`` (k, 2): sorted, unique."""
        points = np.asarray(points, float).reshape(-1, 2)
        lim2 = (self.cons.d_max + 1e-6) ** 2
        if len(points) == 0:
            return np.zeros(0, np.int64)
        if not self.indexed:
            d2 = ((self.p[:, None, :] - points[None, :, :]) ** 2).sum(-1)
            return np.flatnonzero((d2 <= lim2).any(1))
        if self._ptree is None:
            self._ptree = _kdtree(self.p)
        rows, cols = _ball_pairs(self._ptree, points, self.cons.d_max + 1e-6)
        d2 = ((self.p[cols] - points[rows]) ** 2).sum(-1)      # the same test as the reference
        return np.unique(cols[d2 <= lim2])

    def touch(self, points: np.ndarray) -> np.ndarray:
        """Bump the version of every node within d_max of one of ``points`` (k, 2); returns those nodes."""
        nodes = self.near_nodes(points)
        self.node_ver[nodes] += 1
        return nodes

    def invalidate(self, nodes: np.ndarray, reassigned: list[int]) -> None:
        """Mark stale the cached results a round's changes may alter (see :class:`_RoundCache`).

        ``nodes``: the nodes near a moved or pruned waypoint; ``reassigned``: the waypoints a
        re-assigned node left or joined (their user sets changed). Stale: every waypoint of the
        current triangle of those nodes and of the nodes near a re-assigned waypoint (their
        substitutes' user counts changed), and the re-assigned waypoints themselves. A waypoint
        whose own or tour neighbours' positions changed is found stale by the next round.
        """
        assert self.cache is not None
        wps = np.asarray(reassigned, np.int64)
        nodes = np.union1d(nodes, self.near_nodes(self.w[wps])) if len(wps) else np.asarray(nodes, np.int64)
        stale = np.union1d(self.tri[nodes].ravel(), wps)
        self.cache.valid[self.ids[stale]] = False

    def length(self) -> float:
        return polyline_length(np.vstack([self.w, self.w[:1]]))

    def reorder(self, order: np.ndarray) -> None:
        inv = np.empty(len(order), int)
        inv[order] = np.arange(len(order))
        self.w = self.w[order]
        self.ids = self.ids[order]
        self.tri = inv[self.tri]
        self._reset_cache()            # new tour neighbours, and ties between waypoints break by index

    def _reset_cache(self) -> None:
        if self.cache is not None:
            self.cache = _RoundCache(int(self.ids.max()) + 1)

    def insert(self, point) -> int:
        """Insert ``point`` where it lengthens the closed tour least; returns its index."""
        w = self.w
        nxt = np.roll(np.arange(len(w)), -1)
        q = np.asarray(point, float)
        cost = np.hypot(*(w - q).T) + np.hypot(*(w[nxt] - q).T) - np.hypot(*(w[nxt] - w).T)
        at = int(np.argmin(cost)) + 1
        self.w = np.insert(w, at, q, axis=0)
        self.ids = np.insert(self.ids, at, self.ids.max() + 1)
        self.tri = np.where(self.tri >= at, self.tri + 1, self.tri)
        self._reset_cache()
        return at

    def compact(self, alive: np.ndarray) -> None:
        newidx = np.cumsum(alive) - 1
        self.w = self.w[alive]
        self.ids = self.ids[alive]
        self.tri = newidx[self.tri]


#: Waypoint-moving candidates: directions relative to the way to the projection on the segment
#: between the tour neighbours, and fractions of that way (docs/decisions/ch5.md).
_DIRS = np.deg2rad(np.array([0.0, 45.0, -45.0, 90.0, -90.0]))
_STEPS = np.array([1.0, 0.5, 0.25, 0.125, 0.0625])


_NEAREST = 14
_COMBOS = np.array(list(itertools.combinations(range(_NEAREST), 3)))


def _kdtree(points: np.ndarray):
    """A k-d tree (scipy cKDTree) over ``points``; scipy is imported on first use, not at module import."""
    from scipy.spatial import cKDTree

    return cKDTree(points)


def _ball_pairs(tree, queries: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Every (query row, tree point) pair within ``radius`` (slightly widened: callers re-test exactly).

    Returns (rows, cols), sorted by row then by point index.
    """
    lists = tree.query_ball_point(queries, radius * (1 + 1e-9) + 1e-9)
    sizes = np.fromiter((len(x) for x in lists), np.int64, len(lists))
    rows = np.repeat(np.arange(len(lists)), sizes)
    cols = np.fromiter(itertools.chain.from_iterable(sorted(x) for x in lists), np.int64, int(sizes.sum()))
    return rows, cols


def _nearest_in_range(w, pts, ks, cons, tree=None):
    """The ``_NEAREST`` waypoints closest to each node within d_max, home and ks[r] excluded.

    Returns (idx (R, kk), valid (R, kk)), kk = min(_NEAREST, m), sorted by distance. With ``tree``
    (a k-d tree over ``w``) only the _NEAREST + 3 nearest are measured; without it, all-pairs
    (the reference). Both measure distances with the same formula and break ties between equal
    distances (merged waypoints) by the lower index; the former unstable argsort broke them in an
    unspecified order (docs/decisions/ch5.md, sec. 12).
    """
    R, m = len(pts), len(w)
    kk = min(_NEAREST, m)
    if tree is None:
        d = np.hypot(w[None, :, 0] - pts[:, None, 0], w[None, :, 1] - pts[:, None, 1])
        ok = d <= cons.d_max
        ok[:, 0] = False
        ok[np.arange(R), ks] = False
        dm = np.where(ok, d, np.inf)
        idx = np.argsort(dm, axis=1, kind="stable")[:, :kk]      # equal distances: lower index first
        return idx, np.isfinite(np.take_along_axis(dm, idx, 1))
    q = min(_NEAREST + 3, m)          # home and ks[r] are excluded, one spare for the boundary
    _, near = tree.query(pts, k=q)
    near = np.sort(np.asarray(near, np.int64).reshape(R, q), axis=1)   # index order, so ties break as above
    d = np.hypot(w[near, 0] - pts[:, None, 0], w[near, 1] - pts[:, None, 1])
    ok = (d <= cons.d_max) & (near != 0) & (near != np.asarray(ks)[:, None])
    dm = np.where(ok, d, np.inf)
    order = np.argsort(dm, axis=1, kind="stable")[:, :kk]
    idx = np.take_along_axis(near, order, 1)
    valid = np.isfinite(np.take_along_axis(dm, order, 1))
    if idx.shape[1] < kk:                                     # fewer points than kk: pad invalid
        pad = kk - idx.shape[1]
        idx = np.hstack([idx, np.zeros((R, pad), np.int64)])
        valid = np.hstack([valid, np.zeros((R, pad), bool)])
    return idx, valid


def _retriangulate(w, pts, ks, cons, users, tree=None):
    """A new feasible triangle per node, or a -1 row when none: (R, 3) int.

    For each node pts[r] (R, 2), the triangle is chosen among the waypoints in range, avoiding
    ks[r] and home.
    Searches the ``_NEAREST`` waypoints closest to the node within d_max and prefers the triangle
    whose vertices already serve the most nodes (merging); among equals, the first in
    ``_COMBOS`` order.

    A node with v waypoints in range (the first v of its list) is tested on the triangles among
    them only (most nodes have 2-8 of the 14): ``_COMBOS`` restricted to indices < v, in their
    order, so the first best triangle is the one the full table would pick.
    """
    R, m = len(pts), len(w)
    out = np.full((R, 3), -1, int)
    if R == 0 or m < 4:
        return out
    idx, valid = _nearest_in_range(w, pts, ks, cons, tree)
    n_in = valid.sum(1)
    assert np.array_equal(valid, np.arange(valid.shape[1]) < n_in[:, None])   # in range first
    for v in np.unique(n_in[n_in >= 3]).tolist():
        combos = _COMBOS[_COMBOS[:, 2] < v]
        rows_v = np.flatnonzero(n_in == v)
        step = max(1, (1 << 18) // len(combos))                   # bounded memory
        for lo in range(0, len(rows_v), step):
            rows = rows_v[lo:lo + step]
            tri = idx[rows][:, combos]                             # (r, T, 3)
            feas = triangles_feasible(pts[rows][:, None, :], w[tri[..., 0]], w[tri[..., 1]], w[tri[..., 2]], cons)
            score = np.where(feas, users[tri].sum(-1), -1)
            best = np.argmax(score, axis=1)
            has = feas.any(1)
            out[rows[has]] = tri[np.arange(len(rows)), best][has]
    return out


@dataclass
class _Round:
    """What one improvement round reads: the tour geometry and who uses which waypoint.

    ``prev``/``nxt``: tour neighbours; ``cur``: |W_prev W_k| + |W_k W_next|; the flat arrays list
    every (node, slot) of the assigned triangles with its waypoint; ``users[k]``: how many
    (node, slot) use waypoint k; ``verts``: (n, 3, 2) triangle vertices; ``by_wp[wp_start[k]:
    wp_start[k + 1]]``: the flat entries using waypoint k (in flat order); ``tree``: a k-d tree over
    the waypoints (None for the all-pairs reference).
    """

    prev: np.ndarray
    nxt: np.ndarray
    cur: np.ndarray
    flat_wp: np.ndarray
    flat_node: np.ndarray
    flat_slot: np.ndarray
    users: np.ndarray
    verts: np.ndarray
    by_wp: np.ndarray
    wp_start: np.ndarray
    tree: object = None

    @classmethod
    def of(cls, state: _VerifierState) -> _Round:
        w, tri = state.w, state.tri
        m, n = len(w), len(state.p)
        prev = np.roll(np.arange(m), 1)
        nxt = np.roll(np.arange(m), -1)
        cur = np.hypot(*(w - w[prev]).T) + np.hypot(*(w[nxt] - w).T)
        flat_wp = tri.ravel()                                      # (3n,) waypoint of (node, slot)
        users = np.bincount(flat_wp, minlength=m)
        return cls(prev=prev, nxt=nxt, cur=cur, flat_wp=flat_wp, flat_node=np.repeat(np.arange(n), 3),
                   flat_slot=np.tile(np.arange(3), n), users=users, verts=w[tri],
                   by_wp=np.argsort(flat_wp, kind="stable"), wp_start=np.concatenate([[0], np.cumsum(users)]),
                   tree=_kdtree(w) if state.indexed else None)

    def nodes_of(self, k: int, gone: dict, came: dict) -> np.ndarray:
        """The nodes whose *current* triangle uses waypoint k (sorted, unique).

        The grouping is of the round's start; ``gone[k]`` / ``came[k]`` are the nodes a prune of
        this round re-assigned away from / onto k (the former code scanned the current triangles).
        """
        base = self.flat_node[self.by_wp[self.wp_start[k]:self.wp_start[k + 1]]]
        g, c = gone.get(k, ()), came.get(k, ())
        if g or c:
            base = np.array(sorted((set(base.tolist()) - (set(g) - set(c))) | set(c)), np.int64)
        return base


def _with_vertex(verts, rows, slots, points):
    """Triangles ``verts[rows]`` (R, 3, 2) with the vertex in ``slots`` replaced: (R, C, 3, 2).

    Each of ``points`` ((R, C, 2) or (C, 2)) takes the place of the vertex in turn.
    """
    C = points.shape[-2]
    vv = np.broadcast_to(verts[rows][:, None, :, :], (len(rows), C, 3, 2)).copy()
    vv[np.arange(len(rows)), :, slots, :] = points
    return vv


def _feasible_with(state, rows, vv):
    """(R, C) feasibility of the candidate triangles vv (R, C, 3, 2) for the nodes ``rows``."""
    return triangles_feasible(state.p[rows][:, None, :], vv[..., 0, :], vv[..., 1, :], vv[..., 2, :], state.cons)


def _move_candidates(state: _VerifierState, rd: _Round, ks: np.ndarray | None = None):
    """Waypoint moving: candidates toward the projection on the segment prev-next (docs/decisions/ch5.md).

    For the waypoints ``ks`` (default: all m, in index order; each row depends only on its own
    waypoint, so a subset gives the same rows bit for bit). Returns the candidates (R, C, 2), the
    best feasible one per waypoint and its gain (-inf if none).
    """
    w = state.w
    m = len(w)
    ks = np.arange(m) if ks is None else np.asarray(ks, np.int64)
    R = len(ks)
    wk, a, b = w[ks], w[rd.prev[ks]], w[rd.nxt[ks]]
    ab = b - a
    L2 = np.sum(ab * ab, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(np.where(L2 > 0, np.sum((wk - a) * ab, 1) / L2, 0.0), 0.0, 1.0)
    vec = a + t[:, None] * ab - wk                             # (R, 2) toward the projection
    cosd, sind = np.cos(_DIRS), np.sin(_DIRS)
    rot = np.stack([vec[:, None, 0] * cosd - vec[:, None, 1] * sind,
                    vec[:, None, 0] * sind + vec[:, None, 1] * cosd], -1)   # (R, D, 2)
    cand = (wk[:, None, None, :] + _STEPS[None, None, :, None] * rot[:, :, None, :]).reshape(R, -1, 2)
    C = cand.shape[1]
    new_cost = (np.hypot(*(cand - a[:, None, :]).transpose(2, 0, 1))
                + np.hypot(*(b[:, None, :] - cand).transpose(2, 0, 1)))
    gain = rd.cur[ks][:, None] - new_cost                      # (R, C)
    feas = np.ones((R, C), bool)
    feas[ks == 0] = False                                      # home never moves
    # every (node, slot) using waypoint k must stay feasible with k moved
    row = np.full(m, -1, np.int64)
    row[ks] = np.arange(R)
    sel = row[rd.flat_wp] >= 0
    fr, fn = row[rd.flat_wp[sel]], rd.flat_node[sel]
    okp = _feasible_with(state, fn, _with_vertex(rd.verts, fn, rd.flat_slot[sel], cand[fr]))
    bad = np.zeros((R, C), int)
    np.add.at(bad, fr, (~okp).astype(int))
    feas &= bad == 0
    gain = np.where(feas, gain, -np.inf)
    best_c = np.argmax(gain, 1)
    return cand, best_c, gain[np.arange(R), best_c]


def _single_substitutes(state: _VerifierState, rd: _Round, pi, ps, pk):
    """The waypoints j that can replace waypoint pk[r] in slot ps[r] of node pi[r]'s triangle.

    Returns CSR arrays (offsets (R + 1,), js): row r's substitutes are ``js[offsets[r]:offsets[r+1]]``,
    ascending. Indexed: only the waypoints within d_max of the node (a necessary condition of
    :func:`triangles_feasible`) are tested; the reference tests all (R, m) pairs.
    """
    w, tri = state.w, state.tri
    R = len(pi)
    if rd.tree is None:
        okj = _feasible_with(state, pi, _with_vertex(rd.verts, pi, ps, w))
        okj[:, 0] = False                                      # home does not range
        okj[np.arange(R), pk] = False
        for s in range(3):                                     # j must not be already in the triangle
            okj[np.arange(R), tri[pi, s]] = False
        rows, js = np.nonzero(okj)
    else:
        rows, js = _ball_pairs(rd.tree, state.p[pi], state.cons.d_max)
        node = pi[rows]
        keep = (js != 0) & (js != pk[rows])
        for s in range(3):
            keep &= js != tri[node, s]
        rows, js, node = rows[keep], js[keep], node[keep]
        vv = rd.verts[node].copy()
        vv[np.arange(len(rows)), ps[rows]] = w[js]
        ok = triangles_feasible(state.p[node], vv[:, 0], vv[:, 1], vv[:, 2], state.cons)
        rows, js = rows[ok], js[ok]
    return np.searchsorted(rows, np.arange(R + 1)), js


def _retriangulations(state: _VerifierState, rd: _Round, pi, pk, need):
    """New triangles (len(need), 3) for the rows ``need`` that have no single substitute.

    -1 rows where none exists. A failure is remembered until a waypoint near the node changes.
    """
    rt = np.full((len(need), 3), -1, int)
    if not len(need):
        return rt
    ids, ver = state.ids, state.node_ver
    todo = np.array([state.rt_fail.get((int(pi[rr]), int(ids[pk[rr]]))) != ver[pi[rr]] for rr in need], bool)
    if todo.any():
        sub = need[todo]
        rt[todo] = _retriangulate(state.w, state.p[pi[sub]], pk[sub], state.cons, rd.users, rd.tree)
        for q, rr in zip(np.flatnonzero(todo), sub):
            if rt[q, 0] < 0:
                state.rt_fail[(int(pi[rr]), int(ids[pk[rr]]))] = int(ver[pi[rr]])
    return rt


#: A round's prunes: waypoint -> [(node, its new triangle), ...] for the nodes using the waypoint.
Substitutions = dict[int, list[tuple[int, tuple[int, ...]]]]


def _prune_gains(state: _VerifierState, rd: _Round) -> np.ndarray:
    """The length saved by removing each waypoint, |W_prev W_k| + |W_k W_next| - |W_prev W_next| (-inf at home)."""
    w = state.w
    prune_gain = rd.cur - np.hypot(*(w[rd.nxt] - w[rd.prev]).T)
    prune_gain[0] = -np.inf
    return prune_gain


def _prune_candidates(state: _VerifierState, rd: _Round, min_gain: float, retriangulate: bool):
    """Waypoint pruning: the gain of removing each waypoint k and the nodes' new triangles.

    Every node using k takes another waypoint j in place of k, or is re-triangulated. Returns the
    gain of removing each waypoint and, for the prunable ones, the new triangles
    {k: [(node, (a, b, c)), ...]} (empty list: an unused waypoint), unused waypoints first, then
    the used ones in index order.
    """
    prune_gain = _prune_gains(state, rd)
    cand_k = np.flatnonzero(prune_gain > min_gain)
    subst: Substitutions = {k: [] for k in cand_k[rd.users[cand_k] == 0].tolist()}
    used_k = cand_k[rd.users[cand_k] > 0]
    for k, choice in zip(used_k.tolist(), _prune_choices(state, rd, used_k, retriangulate)):
        if choice is not None:
            subst[k] = choice
    return prune_gain, subst


def _prune_choices(state: _VerifierState, rd: _Round, used_k: np.ndarray, retriangulate: bool):
    """For each used waypoint k of ``used_k`` (ascending), the new triangles of its nodes, or None.

    None: a node of k has neither a single substitute nor a re-triangulation, so k stays. Each
    waypoint's answer depends only on its own nodes and their neighbourhoods, so a subset of the
    waypoints gets the same answers as all of them.
    """
    tri = state.tri
    if not len(used_k):
        return []
    sel = np.isin(rd.flat_wp, used_k)
    pi, ps, pk = rd.flat_node[sel], rd.flat_slot[sel], rd.flat_wp[sel]
    off, sub_js = _single_substitutes(state, rd, pi, ps, pk)
    need = np.flatnonzero(np.diff(off) == 0)
    rt = _retriangulations(state, rd, pi, pk, need) if retriangulate else np.full((len(need), 3), -1, int)
    size = np.diff(off)
    new_tri = tri[pi]                                          # (R, 3): each row's triangle without k
    hr = np.flatnonzero(size > 0)
    if len(hr):
        # prefer a substitute already serving many nodes (merges waypoints); among equals the last
        # one (the former argmax of users + 1e-9 * position), by an integer key per CSR segment
        width = int(size.max()) + 1
        pos = np.arange(len(sub_js)) - np.repeat(off[:-1], size)
        best = np.maximum.reduceat(rd.users[sub_js].astype(np.int64) * width + pos, off[hr])
        new_tri[hr, ps[hr]] = sub_js[off[hr] + best % width]
    new_tri[need] = rt
    row_ok = np.ones(len(pi), bool)
    row_ok[need] = rt[:, 0] >= 0                              # no substitute and no re-triangulation
    by_k = np.argsort(pk, kind="stable")                       # rows grouped by waypoint, in row order
    k_start = np.searchsorted(pk[by_k], used_k)
    k_end = np.searchsorted(pk[by_k], used_k, side="right")
    k_ok = np.logical_and.reduceat(row_ok[by_k], k_start)      # every used waypoint has a row
    out: list[list[tuple[int, tuple[int, ...]]] | None] = [None] * len(used_k)
    for q in np.flatnonzero(k_ok).tolist():
        rows = by_k[k_start[q]:k_end[q]]
        out[q] = list(zip(pi[rows].tolist(), map(tuple, new_tri[rows].tolist())))
    return out


def _apply(state: _VerifierState, rd: _Round, moves, best_pt, subst) -> bool:
    """Apply the non-interacting moves and prunes, best first; True if anything changed.

    ``best_pt[k]``: where a move of waypoint k takes it. A change locks its waypoint, its tour
    neighbours and every waypoint of the nodes it touches.
    """
    m, n = len(state.w), len(state.p)
    locked = np.zeros(m, bool)
    locked_node = np.zeros(n, bool)
    alive = np.ones(m, bool)
    node_of_wp: dict[int, np.ndarray] = {}
    changed = False
    changed_pts: list[np.ndarray] = []
    gone: dict[int, set[int]] = {}          # waypoint -> nodes re-assigned away from it this round
    came: dict[int, set[int]] = {}          # waypoint -> nodes re-assigned onto it this round
    for _, kind, k in moves:
        if locked[k]:
            continue
        nodes_k = node_of_wp.get(k)
        if nodes_k is None:
            nodes_k = node_of_wp[k] = (rd.nodes_of(k, gone, came) if state.indexed
                                       else np.unique(rd.flat_node[rd.flat_wp == k]))   # flat_wp views tri
        if kind == "move":
            if locked_node[nodes_k].any():
                continue
            changed_pts.append(state.w[k].copy())
            state.w[k] = best_pt[k]
            changed_pts.append(state.w[k].copy())
            touched_nodes = nodes_k
        else:
            js = sorted({v for (_, t) in subst[k] for v in t})
            tn = np.array([i for (i, _) in subst[k]], int)
            if locked_node[tn].any() or (js and locked[js].any()):
                continue
            for i, t in subst[k]:
                for v in state.tri[i].tolist():
                    gone.setdefault(v, set()).add(i)
                for v in t:
                    came.setdefault(v, set()).add(i)
                state.tri[i] = t
            alive[k] = False
            changed_pts.append(state.w[k].copy())
            touched_nodes = tn
            if js:
                locked[js] = True
        changed = True
        locked[[k, rd.prev[k], rd.nxt[k]]] = True
        if len(touched_nodes):
            locked_node[touched_nodes] = True
            locked[state.tri[touched_nodes].ravel()] = True
    near = state.touch(np.array(changed_pts).reshape(-1, 2))
    if state.cache is not None:
        state.invalidate(near, sorted(set(gone) | set(came)))
    if not alive.all():
        state.compact(alive)
    return changed


class _RoundCache:
    """Each waypoint's last move and prune results, by persistent id, and the inputs they came from.

    A round recomputes only the stale waypoints (the don't-look bits of perf.md sec. 9): those
    whose own or tour neighbours' positions differ from the recorded ones (compared bit for bit)
    and those :meth:`_VerifierState.invalidate` marked, i.e. where a node using the waypoint saw
    a waypoint within d_max move, vanish or change its users, or was itself re-assigned. Both
    results depend on nothing else (:func:`_move_candidates`, :func:`_prune_choices`), so the
    rounds, and the plans, are those of the full recomputation. Cleared on a reorder or an insert.
    """

    def __init__(self, size: int):
        self.valid = np.zeros(size, bool)
        self.geom = np.zeros((size, 3, 2), np.int64)   # bits of w[k], w[prev], w[next]
        self.gain = np.full(size, -np.inf)             # best move's gain (-inf: none feasible)
        self.best = np.zeros((size, 2))                # where that move takes the waypoint
        self.prunable = np.zeros(size, bool)
        self.choice: dict[int, list[tuple[int, tuple[int, ...]]]] = {}   # id -> prune's triangles, as ids


def _incremental_candidates(state: _VerifierState, rd: _Round, min_gain: float, retriangulate: bool):
    """The round's moves and prunes, recomputing only the stale waypoints (:class:`_RoundCache`).

    The same lists as :func:`_move_candidates` and :func:`_prune_candidates` over all waypoints.

    Returns the move gains (m,), the moves' targets (m, 2), the prune gains (m,) and the
    substitutions, in the order :func:`_prune_candidates` lists them.
    """
    c, w, ids = state.cache, state.w, state.ids
    assert c is not None
    geom = np.ascontiguousarray(np.stack([w, w[rd.prev], w[rd.nxt]], 1)).view(np.int64)
    stale = ~c.valid[ids] | np.any(c.geom[ids] != geom, axis=(1, 2))
    ks = np.flatnonzero(stale)
    for lo in range(0, len(ks), 4096):                 # blocks: bounded memory on the first round
        block = ks[lo:lo + 4096]
        sid = ids[block]
        cand, best_c, gain = _move_candidates(state, rd, block)
        c.gain[sid], c.best[sid] = gain, cand[np.arange(len(block)), best_c]
        c.geom[sid], c.valid[sid], c.prunable[sid] = geom[block], True, False
        for i in sid.tolist():
            c.choice.pop(i, None)
    prune_gain = _prune_gains(state, rd)
    cand_k = np.flatnonzero(prune_gain > min_gain)
    subst: Substitutions = {k: [] for k in cand_k[rd.users[cand_k] == 0].tolist()}
    used_k = cand_k[rd.users[cand_k] > 0]
    todo = used_k[stale[used_k]]
    for lo in range(0, len(todo), 4096):
        block = todo[lo:lo + 4096]
        for k, choice in zip(block.tolist(), _prune_choices(state, rd, block, retriangulate)):
            if choice is not None:
                c.prunable[ids[k]] = True
                c.choice[int(ids[k])] = [(i, tuple(ids[list(t)].tolist())) for i, t in choice]
    prunable = used_k[c.prunable[ids[used_k]]]
    if len(prunable):
        index = np.full(len(c.valid), -1, np.int64)
        index[ids] = np.arange(len(ids))
        for k in prunable.tolist():
            subst[k] = [(i, tuple(index[list(t)].tolist())) for i, t in c.choice[int(ids[k])]]
    return c.gain[ids], c.best[ids], prune_gain, subst


def _round(state: _VerifierState, min_gain: float, retriangulate: bool = True) -> bool:
    """One round of batched best-improvement; True if anything changed.

    Generate every move (:func:`_move_candidates`) and every prune (:func:`_prune_candidates`),
    then apply the non-interacting improving ones in decreasing order of gain (:func:`_apply`).
    With the round cache only the stale waypoints' candidates are regenerated
    (:func:`_incremental_candidates`, the same lists).
    """
    if len(state.w) <= 1:
        return False
    rd = _Round.of(state)
    if state.cache is not None:
        move_gain, best_pt, prune_gain, subst = _incremental_candidates(state, rd, min_gain, retriangulate)
    else:
        cand, best_c, move_gain = _move_candidates(state, rd)
        best_pt = cand[np.arange(len(cand)), best_c]
        prune_gain, subst = _prune_candidates(state, rd, min_gain, retriangulate)
    moves = [(float(move_gain[k]), "move", int(k)) for k in np.flatnonzero(move_gain > min_gain)]
    moves += [(float(prune_gain[k]), "prune", int(k)) for k in subst]
    if not moves:
        return False
    moves.sort(key=lambda x: -x[0])
    return _apply(state, rd, moves, best_pt, subst)


def _improve(state: _VerifierState, min_gain: float, max_rounds: int) -> bool:
    start = state.length()
    for _ in range(max_rounds):
        if not _round(state, min_gain):
            break
    return state.length() < start - min_gain


def _check_inputs(priors, r, h, eps_p, where):
    p = np.asarray(priors, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        raise ParameterError(
            f"The 'priors' parameter of {where} must have shape (n, 2) with n >= 1. Got {p.shape} instead.")
    if not np.all(np.isfinite(p)):
        raise ParameterError(f"The 'priors' parameter of {where} must be finite.")
    check_positive("r", r, where)
    check_nonnegative("h", h, where)
    check_positive("eps_p", eps_p, where)
    if h >= r:
        raise InfeasibleError(f"Altitude h = {h:g} m is not below the range r = {r:g} m; fly lower.")
    return p


def initial_radius(r_tol: float, d_min: float = 0.0, beta_min: float = 0.0) -> float:
    """Vertex distance rho of the initial regular triangle around a prior (Algorithm 1, Secs. 5.6-5.7).

    rho >= 2 r_tol: the inradius rho/2 holds the tolerance circle (Sec. 5.6); precise variant,
    rho >= d_min + r_tol: every point of the circle stays >= d_min from the vertices; and
    rho >= r_tol / sin((60 deg - beta_min) / 2): seen from any point of the circle each angle of the
    regular triangle (60 deg at the centre) stays >= beta_min (each line turns by at most
    asin(r_tol / rho), the robust constraint of :func:`triangles_feasible`). Without the last term
    the start violates that constraint for eps_P >~ 4.5 m and its waypoints can never move.
    """
    rho = 2 * r_tol
    if beta_min > 0:
        rho = max(rho, d_min + r_tol)
        room = math.sin((math.pi / 3 - beta_min) / 2)
        rho = max(rho, r_tol / room if room > 0 else (math.inf if r_tol > 0 else 0.0))
    return rho * (1 + 1e-6) + 1e-6


def _constraints(r, h, eps_p, precise, eps_s, eps_l, beta_min, where):
    """The per-node constraints and the initial radius (Eq. 5.1, Sec. 5.7; InfeasibleError if none)."""
    r_tol = float(eps_p)
    d_max = math.sqrt(r * r - h * h) - r_tol                   # Eq. (5.1)
    d_min, bmin = 0.0, 0.0
    if precise:
        check_positive("eps_s", eps_s, where)
        eps_l = 5.0 * eps_s if eps_l is None else check_positive("eps_l", eps_l, where)
        bmin = math.radians(DEFAULT_BETA_MIN_DEG) if beta_min is None else float(beta_min)
        if not (0 < bmin <= math.pi / 3):
            raise ParameterError(f"The 'beta_min' parameter of {where} must be in (0, 60] degrees. "
                                 f"Got {math.degrees(bmin):g} instead.")
        d_min = precise_d_min(eps_l, eps_s, h, bmin)
    rho = initial_radius(r_tol, d_min, bmin)
    if rho > d_max - 1e-6:
        what = (f"r_tol / sin((60 - beta_min)/2) with beta_min = {math.degrees(bmin):g} deg" if precise else "2 r_tol")
        raise InfeasibleError(
            f"The minimal verifiable triangle needs vertices at {rho:.2f} m ({what}), beyond d_max = {d_max:.2f} m "
            "(Eq. 5.1): lower --prior-precision, --beta-min or the altitude, or use a longer --range.",
            constraint="Eq. (5.1)", suggestions={"r": math.hypot(rho + r_tol, h) + 1e-3})
    return VerifierConstraints(r_tol=r_tol, d_max=d_max, d_min=d_min, beta_min=bmin), rho, eps_l


def _optimize(state: _VerifierState, tsp, rng, max_iterations: int, min_gain: float):
    """Algorithm 1: TSP, then iterative improvement and reordering until the length stops falling.

    Returns the backend used, the iterations and the length history.
    """
    tour = solve_tsp(state.w, home=0, method=tsp, seed=rng)
    method = tour.method
    state.reorder(tour.order[:-1])
    history = [state.length()]
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        if not _improve(state, min_gain, max_rounds=10_000):
            break
        history.append(state.length())
        before = state.length()
        # a backend that improves a given tour never makes the path longer (two-opt, or-opt)
        opts: dict[str, Any] = {"initial": np.arange(len(state.w))} if "initial" in tsp_options(method) else {}
        tour = solve_tsp(state.w, home=0, method=method, seed=rng, **opts)
        if tour.length < before - min_gain:
            state.reorder(tour.order[:-1])
            history.append(state.length())
        else:
            break
    return method, iterations, history


def _checked(state: _VerifierState, p, r, h, cons, rho, where):
    """Run the independent checker on the path, repair what it rejects, or raise.

    The checker is :func:`skyloc.secure.verification.check_verification_path`; a node it rejects
    gets its initial triangle back (cheapest insertion into the tour), and a node still rejected
    raises: a plan failing its checker is never returned.

    Returns the number of repaired nodes.

    Raises
    ------
    InfeasibleError
        naming the nodes and the constraint the checker found unmet.
    """
    from ..secure.verification import check_verification_path

    def check():
        return check_verification_path(state.w[1:], p, r, h, cons.r_tol, cons.d_min, cons.beta_min)

    chk = check()
    if chk["ok"]:
        return 0
    bad = np.asarray(chk["failures"], int)
    for i, verts in zip(bad, _initial_waypoints(p[bad], rho)):
        state.tri[i] = [state.insert(v) for v in verts]
    chk = check()
    if chk["ok"]:
        return len(bad)
    nodes = chk["failures"]
    reason = chk["reasons"][0] if chk.get("reasons") else "no verifiable triangle"
    listed = ", ".join(str(i) for i in nodes[:10]) + (" ..." if len(nodes) > 10 else "")
    raise InfeasibleError(
        f"{where}: {len(nodes)} of {len(p)} nodes fail the independent check ({reason}) even from their "
        f"initial triangle: nodes {listed}; lower --prior-precision or --beta-min, or use a longer --range.",
        constraint=reason)


def _plan_verifier(priors, r, h, eps_p, *, precise: bool, eps_s: float, eps_l: float | None,
                   beta_min: float | None, home, tsp: str | None, seed: SeedLike, max_iterations: int,
                   min_gain: float, indexed: bool = True, incremental: bool | None = None) -> Plan:
    """The planner behind both bees; ``indexed=False`` runs the all-pairs reference searches.

    ``incremental`` (default: as ``indexed``): regenerate only the stale waypoints' candidates
    each round (:class:`_RoundCache`); False regenerates all of them (the same plans).
    """
    where = "plan_precise_verifier_bee" if precise else "plan_verifier_bee"
    p = _check_inputs(priors, r, h, eps_p, where)
    check_int("max_iterations", max_iterations, where, 0)
    cons, rho, eps_l = _constraints(r, h, eps_p, precise, eps_s, eps_l, beta_min, where)
    rng = as_generator(seed)
    home = np.asarray([0.0, 0.0] if home is None else home, float).reshape(2)
    t0 = time.perf_counter()
    n = len(p)
    w = np.vstack([home[None], _initial_waypoints(p, rho).reshape(-1, 2)])
    state = _VerifierState(w, 1 + np.arange(3 * n).reshape(n, 3), p, cons, indexed=indexed, incremental=incremental)
    method, iterations, history = _optimize(state, tsp, rng, max_iterations, min_gain)
    repaired = _checked(state, p, r, h, cons, rho, where)
    seconds = time.perf_counter() - t0
    wps = state.w
    if precise:
        guarantee = Guarantee(precision=eps_l, d_min=cons.d_min, d_max=cons.d_max, beta_min=cons.beta_min,
                              covers="priors", basis="Eq. (3.9), Sec. 5.7 (instrumental error, ground nodes)",
                              extra={"r_tol": cons.r_tol, "beta_min_deg": math.degrees(cons.beta_min)})
    else:
        guarantee = Guarantee(d_max=cons.d_max, covers="priors", basis="Sec. 5.6, Eq. (5.1)",
                              extra={"r_tol": cons.r_tol})
    return Plan(
        algorithm="precise-verifier-bee" if precise else "verifier-bee",
        waypoints=wps[1:].copy(),
        scan=np.full(len(wps) - 1, -1),
        number=np.full(len(wps) - 1, -1),
        polyline=np.vstack([wps, wps[:1]]),
        altitude=float(h),
        guarantee=guarantee,
        params={"r": float(r), "h": float(h), "eps_p": float(eps_p), "eps_s": float(eps_s),
                "tsp": method, "home": home.tolist(), "priors": p.tolist(),
                "triangles": (state.tri - 1).tolist(), "solve_seconds": seconds,
                "iterations": iterations, "length_history": history, "repaired_nodes": repaired,
                "initial_radius": rho, **_bee_hover()},
    )


def plan_verifier_bee(priors: ArrayLike, r: float, h: float, eps_p: float, home: ArrayLike | None = None,
                      tsp: str | None = None, seed: SeedLike = 0, max_iterations: int = 50, min_gain: float = 1e-3,
                      eps_s: float = 0.10) -> Plan:
    """VerifierBee (Sec. 5.6, Algorithm 1): a short path verifying the prior positions.

    Initial path: home plus, for each prior P'_i, the regular triangle centred on it with vertices
    at 2 r_tol (r_tol = eps_P), ordered by the TSP solver. Then, until the length stops falling:
    iterative improvement (waypoint moving and pruning, docs/decisions/ch5.md) and TSP reordering.
    Every node keeps a verifiable triangle that contains its tolerance circle (centre P'_i,
    radius r_tol) with every vertex within d_max = sqrt(r^2 - h^2) - r_tol of P'_i (Eq. 5.1).

    Parameters
    ----------
    priors : array_like, shape (n, 2)
        Prior positions P'_i (m), n >= 1.
    r : float
        Communication range r (m), > 0.
    h : float
        Altitude h (m), >= 0 and < r.
    eps_p : float
        Prior position precision eps_P = r_tol (m), > 0.
    home : array_like, shape (2,), optional
        Home waypoint, default (0, 0) (south-west corner of Q).
    tsp : str, optional
        TSP backend (:func:`skyloc.planning.tsp.solve_tsp`); ``None``: its default
        (:data:`~skyloc.planning.tsp.DEFAULT_TSP_METHOD`).
    seed : int, numpy.random.Generator or None, default 0
        Randomness of the TSP solver.
    max_iterations : int, default 50
        Rounds of improvement + reordering of Algorithm 1, at most.
    min_gain : float, default 1e-3
        Smallest length gain (m) that counts as an improvement.
    eps_s : float, default 0.10
        Instrumental precision eps_s (m), recorded in ``params`` (VerifierBee promises no precision).

    Returns
    -------
    Plan
        ``waypoints`` are the ranging waypoints in flight order (home excluded; the polyline starts
        and ends at home); ``params["triangles"]`` gives each node's verifiable triangle as indices
        into ``waypoints``. The path has passed the independent checker
        (:func:`skyloc.secure.verification.check_verification_path`); nodes it rejected got their
        initial triangle back (``params["repaired_nodes"]``).

    Raises
    ------
    ParameterError
        malformed priors, non-positive eps_P or r.
    InfeasibleError
        h >= r; the initial triangle beyond d_max (Eq. 5.1); nodes failing the checker even from
        their initial triangle (named in the message).

    Examples
    --------
    >>> priors = np.array([[50.0, 60.0], [120.0, 40.0], [90.0, 150.0]])
    >>> plan = plan_verifier_bee(priors, r=100, h=30, eps_p=1.0)
    >>> plan.n_waypoints, round(plan.length, 1), round(plan.guarantee.d_max, 2)   # d_max of Eq. (5.1)
    (8, 421.1, 94.39)
    >>> len(plan.params["triangles"])                    # one verifiable triangle per node
    3
    """
    return _plan_verifier(priors, r, h, eps_p, precise=False, eps_s=eps_s, eps_l=None, beta_min=None,
                          home=home, tsp=tsp, seed=seed, max_iterations=max_iterations, min_gain=min_gain)


def plan_precise_verifier_bee(priors: ArrayLike, r: float, h: float, eps_p: float, eps_s: float = 0.10,
                              eps_l: float | None = None, beta_min: float | None = None, home: ArrayLike | None = None,
                              tsp: str | None = None, seed: SeedLike = 0, max_iterations: int = 50,
                              min_gain: float = 1e-3) -> Plan:
    """PreciseVerifierBee (Sec. 5.7): VerifierBee plus d >= d_min and beta >= beta_min for every node.

    eps_L defaults to 5 eps_s (Sec. 5.8); beta_min (radians) defaults to
    :data:`DEFAULT_BETA_MIN_DEG`; d_min follows from Eq. (3.9) with the instrumental ground error
    of Eq. (3.1), E_L = eps_s sqrt(1 + h^2 / d_min^2) / sin(beta_min / 2) = eps_L
    (:func:`precise_d_min`). The initial triangles have their vertices at :func:`initial_radius`
    (the thesis's max{2 r_tol, d_min}, made robust over the tolerance circle).

    Parameters
    ----------
    priors : array_like, shape (n, 2)
        Prior positions P'_i (m), n >= 1.
    r : float
        Communication range r (m), > 0.
    h : float
        Altitude h (m), >= 0 and < r.
    eps_p : float
        Prior position precision eps_P = r_tol (m), > 0.
    eps_s : float, default 0.10
        Instrumental slant precision eps_s (m), > 0.
    eps_l : float, optional
        Required localization precision eps_L (m); default 5 eps_s (Sec. 5.8).
    beta_min : float, optional
        Smallest angle beta_min (radians) in (0, pi/3]; default :data:`DEFAULT_BETA_MIN_DEG`.
    home : array_like, shape (2,), optional
        Home waypoint, default (0, 0).
    tsp : str, optional
        TSP backend; ``None``: :data:`~skyloc.planning.tsp.DEFAULT_TSP_METHOD`.
    seed : int, numpy.random.Generator or None, default 0
        Randomness of the TSP solver.
    max_iterations : int, default 50
        Rounds of improvement + reordering of Algorithm 1, at most.
    min_gain : float, default 1e-3
        Smallest length gain (m) that counts as an improvement.

    Returns
    -------
    Plan
        As :func:`plan_verifier_bee`, with a guarantee of precision eps_L (``precision``,
        ``d_min``, ``d_max``, ``beta_min``) over the tolerance circles of the priors.

    Raises
    ------
    ParameterError
        As :func:`plan_verifier_bee`; beta_min outside (0, 60] deg; eps_s or eps_L not > 0.
    InfeasibleError
        As :func:`plan_verifier_bee`; eps_L unreachable at beta_min (eps_L <= eps_s / sin(beta_min / 2)).

    Examples
    --------
    >>> priors = np.array([[50.0, 60.0], [120.0, 40.0], [90.0, 150.0]])
    >>> plan = plan_precise_verifier_bee(priors, r=100, h=30, eps_p=1.0)
    >>> g = plan.guarantee
    >>> g.precision, round(g.d_min, 2), round(float(np.degrees(g.beta_min)))
    (0.5, 21.63, 40)
    >>> plan.n_waypoints, round(plan.length, 1)
    (6, 489.6)
    """
    return _plan_verifier(priors, r, h, eps_p, precise=True, eps_s=eps_s, eps_l=eps_l, beta_min=beta_min,
                          home=home, tsp=tsp, seed=seed, max_iterations=max_iterations, min_gain=min_gain)
