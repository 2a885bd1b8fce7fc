"""Independent checkers of the OMNI and DIR guarantees on sample points of the area.

A plan claims that every node of the area is localized within epsilon_L. These checkers test the
claim point by point, noise free, on a grid plus random samples of the area, with formulas of
their own (fixed-radius lookups of the plan's waypoints, :mod:`skyloc.planning.neighbours`, the
error model of ch. 3), not with the planner's index arithmetic:

* OMNI (Theorems 3-4): the three ranging waypoints the protocol picks for P (its diamond,
  Eqs. 4.5/4.6) are waypoints of the plan, each at a ground distance in [d_min, d_max] from P,
  and Eq. (3.9) at P -- E_d at the smallest of the three distances (Eq. 3.1, or Eq. 3.7 with drone
  position errors) over sin(beta_min(P)/2) -- is at most epsilon_L;
* DIR (Theorems 6-8): for each orientation type (hor, up, dw) some waypoint of the plan sees P in
  one of its sectors (Fig. 7.2) at a ground distance in [d_min, d_max]; the triple the protocol
  uses (the earliest waypoint of each type along the flight, Algorithm 3) has beta_min(P) >=
  pi/3 - 2 theta (Theorem 7) and Eq. (3.9) at P within epsilon_L.

A failure names the point and the constraint; the CLI never prints a plan that fails.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..exceptions import InputFileError
from ..model.antennas import ORIENTATIONS, in_sector_polar
from ..model.errors import ground_error_combined, localization_precision
from ..model.geometry import beta_min
from ..seeding import as_generator
from .contract import CheckResult
from .neighbours import pairs_within
from .plan import Plan

__all__ = ["area_samples", "check_omni_plan", "check_dir_plan"]

#: Relative tolerance on distances and on the precision (floating point, not slack).
_TOL = 1e-9


def area_samples(qx: float, qy: float, n: int = 2000, seed: int = 0) -> np.ndarray:
    """About ``n`` points of Q = [0, qx] x [0, qy]: a grid with the borders, then uniform points."""
    n_grid = max(4, n // 2)
    nx = max(2, int(round(math.sqrt(n_grid * qx / max(qy, 1e-12)))))
    ny = max(2, n_grid // nx)
    gx, gy = np.meshgrid(np.linspace(0.0, qx, nx), np.linspace(0.0, qy, ny))
    rnd = as_generator(seed).random((max(0, n - nx * ny), 2)) * [qx, qy]
    return np.vstack([np.column_stack([gx.ravel(), gy.ravel()]), rnd])


def _frame(plan: Plan, points, samples: int, seed: int):
    """The plan in its canonical frame, and the points to check in that frame.

    ``points`` are in the plan's (area) frame; by default the plan's field polygon is sampled
    (grid, random and boundary points, holes excluded) or, for a plan over a rectangle, its
    rectangle (``params["area"]``, which is the canonical rectangle the scans were laid over).
    """
    from .frames import canonical, transform_of

    t = transform_of(plan)
    if points is not None:
        return canonical(plan), t.to_canonical(np.asarray(points, float).reshape(-1, 2))
    field = plan.params.get("field")
    if field is None:
        qx, qy = plan.params["area"]
        return canonical(plan), area_samples(qx, qy, samples, seed)
    from ..field.areas import polygon_from_dict
    from ..field.sampling import sample_polygon

    n = max(samples, 8)
    pts = sample_polygon(polygon_from_dict(field), n_grid=n // 2, n_random=n // 4, n_boundary=n // 4,
                         seed=seed).points
    return canonical(plan), t.to_canonical(pts)


def _to_area(plan: Plan):
    from .frames import transform_of

    return transform_of(plan).to_area


def _on_path(plan: Plan, xy: np.ndarray) -> np.ndarray:
    """Whether a waypoint of the plan is at each of ``xy`` (..., 2) (within 1e-6 m)."""
    pi, _, _ = pairs_within(xy.reshape(-1, 2), plan.waypoints, 1e-6)
    exists = np.zeros(xy.size // 2, bool)
    exists[pi] = True
    return exists.reshape(xy.shape[:-1])


def _precision_at(points, tri, plan: Plan) -> np.ndarray:
    """Eq. (3.9) at each point for its triangle (n, 3, 2): E_d(min distance) / sin(beta_min / 2)."""
    p = plan.params
    d = np.hypot(*(tri - points[:, None, :]).transpose(2, 0, 1)).min(axis=1)
    e_d = ground_error_combined(d, plan.altitude, p["eps_s"], p.get("gamma_d", 0.0), p.get("gamma_h", 0.0))
    return localization_precision(e_d, beta_min(points, tri))


def _result(points, bad: dict[str, np.ndarray], details: dict) -> CheckResult:
    failures = []
    for constraint, mask in bad.items():
        for q in points[mask][:20]:
            failures.append((float(q[0]), float(q[1]), constraint))
    ok = not any(m.any() for m in bad.values())
    counts = {k: int(m.sum()) for k, m in bad.items()}
    return CheckResult(ok, len(points), tuple(failures),
                       constraint="; ".join(f"{k}: {v}" for k, v in counts.items() if v) or "all satisfied",
                       details={**details, "failures_by_constraint": counts})


class _Promise(NamedTuple):
    """What an OMNI or DIR plan's guarantee promises (all three are set for both)."""

    d_min: float
    d_max: float
    precision: float


def _promised(plan: Plan) -> _Promise:
    g = plan.guarantee
    if g.d_min is None or g.d_max is None or g.precision is None:
        raise InputFileError(f"The {plan.algorithm} plan's guarantee lacks d_min, d_max or its precision "
                             "(an edited plan file?); re-plan it.")
    return _Promise(g.d_min, g.d_max, g.precision)


def check_omni_plan(plan: Plan, points: np.ndarray | None = None, samples: int = 2000, seed: int = 0) -> CheckResult:
    """Check an OMNI plan's guarantee (Theorems 3-4) at ``points``.

    ``points`` are in the area frame; default: samples of the plan's field polygon or rectangle.
    """
    from .omni import design_from_plan, omni_ranging_waypoints

    to_area = _to_area(plan)
    plan, pts = _frame(plan, points, samples, seed)
    design = design_from_plan(plan)
    g = _promised(plan)
    rw = omni_ranging_waypoints(pts, design)
    exists = _on_path(plan, rw.xy)
    flown = rw.valid & exists.all(axis=1)
    d = np.hypot(*(rw.xy - pts[:, None, :]).transpose(2, 0, 1))
    near = (d < g.d_min * (1 - _TOL)).any(axis=1)
    far = (d > g.d_max * (1 + _TOL)).any(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        eps = _precision_at(pts, rw.xy, plan)
    imprecise = ~(eps <= g.precision * (1 + _TOL))
    bad = {"ranging waypoints not on the path": ~flown, "a ranging waypoint closer than d_min": flown & near,
           "a ranging waypoint beyond d_max": flown & far,
           "Eq. (3.9) above the precision": flown & ~near & ~far & imprecise}
    worst = float(np.nanmax(np.where(flown, eps, np.nan))) if flown.any() else float("nan")
    return _result(to_area(pts), bad, {"worst_precision_m": worst, "promised_m": g.precision})


def check_dir_plan(plan: Plan, points: np.ndarray | None = None, samples: int = 2000, seed: int = 0) -> CheckResult:
    """Check a DIR plan's guarantee (Theorems 6-8) at ``points``.

    ``points`` are in the area frame; default: samples of the plan's field polygon or rectangle.
    """
    to_area = _to_area(plan)
    plan, pts = _frame(plan, points, samples, seed)
    g = _promised(plan)
    theta = float(plan.guarantee["theta"])
    w = plan.waypoints
    n = len(pts)
    # earliest flight index per (point, type) among waypoints seeing the point at d in [d_min, d_max]
    first = np.full((n, 3), np.iinfo(np.int64).max, np.int64)
    # the pairs at d in [d_min, d_max], sorted by point, with P - w
    pi, wi, dist, dx, dy = pairs_within(pts, w, g.d_max * (1 + _TOL), r_min=g.d_min * (1 - _TOL), offsets=True)
    bearing = np.arctan2(dy, dx)  # of P seen from the waypoint, in [-pi, pi]
    # The sector test (model.antennas) runs on a cheap superset of each orientation's pairs: with disjoint
    # sectors (theta < pi/6) a pair can only be in the orientation nearest its bearing; else near psi mod 2 pi.
    nearest = np.rint(bearing * (3 / math.pi)).astype(np.int64) % 6 if theta < math.pi / 6 - 1e-6 else None
    types = {"hor": 0, "up": 1, "dw": 2}
    for o in ORIENTATIONS:
        if nearest is not None:
            near = np.flatnonzero(nearest == o.index)
        else:
            x = bearing - o.psi                      # in (-3 pi, pi]: near 0 or -2 pi
            lim = theta + 1e-6
            near = np.flatnonzero((np.abs(x) <= lim) | (np.abs(x + 2 * math.pi) <= lim))
        sel = near[in_sector_polar(bearing[near], dist[near], o.psi, theta)]   # ascending: pairs sorted by point
        if sel.size:  # the earliest waypoint of each point seen: a minimum over its run of pairs
            seen, starts = np.unique(pi[sel], return_index=True)
            t = types[o.type]
            first[seen, t] = np.minimum(first[seen, t], np.minimum.reduceat(wi[sel], starts))
    missing = (first == np.iinfo(np.int64).max).any(axis=1)
    ok_idx = np.flatnonzero(~missing)
    low_beta = np.zeros(n, bool)
    imprecise = np.zeros(n, bool)
    worst = float("nan")
    if ok_idx.size:
        tri = w[first[ok_idx]]
        b = beta_min(pts[ok_idx], tri)
        low_beta[ok_idx] = ~(b >= (math.pi / 3 - 2 * theta) * (1 - 1e-7))
        with np.errstate(invalid="ignore", divide="ignore"):
            eps = _precision_at(pts[ok_idx], tri, plan)
        imprecise[ok_idx] = ~(eps <= g.precision * (1 + _TOL))
        worst = float(np.nanmax(eps))
    bad = {"a type (hor, up, dw) cannot measure the point (Theorem 6)": missing,
           "beta_min below pi/3 - 2 theta (Theorem 7)": low_beta,
           "Eq. (3.9) above the precision (Theorem 8)": imprecise & ~low_beta}
    return _result(to_area(pts), bad, {"worst_precision_m": worst, "promised_m": g.precision})
