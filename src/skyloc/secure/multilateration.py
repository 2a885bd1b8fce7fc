"""Verifiable multilateration with a drone (Secs. 5.3-5.4), batched over many nodes.

Two acceptance rules.

**certified** (default, ours; docs/decisions/ch5.md, "Threat model" and Sec. 1). Under a
:class:`~skyloc.secure.threat.ThreatModel` every distance-bounded reply s'_i from waypoint w_i
confines the node's true ground position p to the disc |p - w_i| <= R_i
(:func:`skyloc.secure.threat.ground_radius`), and the intersection F of those discs is *exactly*
the set of positions consistent with the replies. The verifier reports the centre c of F that
minimizes the worst case (the centre of F's smallest enclosing circle, :func:`region_centre`) and
its certified bound B = max_{q in F} |q - c| (:func:`certified_bound`, exact). It accepts iff at
least three waypoints ranged the node, F is not empty and B <= error_bound: then
|c - p| <= B <= error_bound whatever the adversary did within the model. Replies below the
altitude are kept (they are strong constraints: the node is nearly below the drone).

**thesis** (Sec. 5.3; ``certify=False``). Least-squares trilateration (Eq. 3.8) of the ground
distances sqrt(s'^2 - h^2) (replies below h dropped); accepted iff the estimate lies inside a
verifiable triangle of three of the ranging waypoints and every range is consistent with it,
|d_i - |w_i - P_hat|| <= E_d(d_i) + error_bound (E_d of Eq. 3.1). Provably secure only with exact
distances and ground nodes: an adversary exploits the noise tolerance (about sqrt(2 L eps_s) for a
triangle edge of length L) or an elevated antenna. Kept for the reproduction and as the baseline
the attack campaigns compare with.

:func:`verifiable_multilateration_reference` decides the same one node at a time in plain Python;
the tests also check :func:`certified_bound` against a dense brute-force search of the feasible
set built from the threat model's 3-D geometry.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ParameterError
from ..model.errors import ground_error_instrumental
from ..model.trilateration import trilaterate
from . import _region
from .bounding import ground_from_slant
from .threat import FIELD, ThreatModel, ground_radius

__all__ = [
    "ACCEPTED",
    "REASON_NAMES",
    "REJ_INCONSISTENT",
    "REJ_OUTSIDE",
    "REJ_TRILATERATION",
    "REJ_UNCERTIFIED",
    "SecureResult",
    "certified_bound",
    "certified_bound_reference",
    "inside_verifiable_triangle",
    "region_centre",
    "resolve_model",
    "verifiable_multilateration",
    "verifiable_multilateration_reference",
]

ACCEPTED, REJ_TRILATERATION, REJ_OUTSIDE, REJ_INCONSISTENT, REJ_UNCERTIFIED = 0, 1, 2, 3, 4
REASON_NAMES = {ACCEPTED: "accepted", REJ_TRILATERATION: "fewer than 3 ranges (or collinear, thesis rule)",
                REJ_OUTSIDE: "outside every verifiable triangle", REJ_INCONSISTENT: "ranges inconsistent",
                REJ_UNCERTIFIED: "certified displacement bound above the error bound"}

#: Relative tolerance of "inside a disc" (shared with the compiled kernels).
_TOL = _region.TOL
#: Polishing iterations of the centre (Badoiu-Clarkson steps on the exact farthest point).
_POLISH = 8


@dataclass(frozen=True)
class SecureResult:
    """Outcome of verifiable multilateration per node.

    position : (n, 2) reported position: the centre of the feasible region (certified rule) or the
        least-squares estimate (thesis rule); NaN where none exists.
    accepted : (n,) bool.
    reason : (n,) int8 (``ACCEPTED`` or the first failed rule).
    bound : (n,) certified bound max_{q in F} |q - position| (inf where F is empty or unknown).
    in_triangle : (n,) bool, the thesis's rule 1 (thesis rule only; all False under the certified one).
    consistent : (n,) bool: ranges consistent (thesis rule 2; certified rule: F not empty).
    rule : ``"certified"`` or ``"thesis"``.
    """

    position: np.ndarray
    accepted: np.ndarray
    reason: np.ndarray
    bound: np.ndarray
    in_triangle: np.ndarray
    consistent: np.ndarray
    rule: str = "certified"


def resolve_model(eps_s: float | None, model: ThreatModel | None) -> ThreatModel:
    """The threat model to use: ``model`` (default :data:`~skyloc.secure.threat.FIELD`) with ``eps_s``.

    Raises
    ------
    ParameterError
        ``eps_s`` and ``model.eps_s`` both given and different.
    """
    if model is None:
        return FIELD if eps_s is None or eps_s == FIELD.eps_s else FIELD.replace(eps_s=float(eps_s))
    if eps_s is not None and float(eps_s) != model.eps_s:
        raise ParameterError(f"eps_s = {eps_s:g} m differs from the threat model's eps_s = {model.eps_s:g} m; "
                             "give one of them.")
    return model


# ============================================================================================
# Thesis rule 1: inside a verifiable triangle
# ============================================================================================

def inside_verifiable_triangle(est: ArrayLike, waypoints: ArrayLike, mask: ArrayLike, tol: float = 1e-9) -> np.ndarray:
    """True where ``est`` (n, 2) lies in a non-degenerate triangle of three masked waypoints (n, k, 2).

    Compiled angular-gap test (:func:`skyloc.secure._region.in_triangle`); the reference loops over
    every triangle (:func:`verifiable_multilateration_reference`).
    """
    p = np.ascontiguousarray(np.asarray(est, float).reshape(-1, 2))
    w = np.ascontiguousarray(np.asarray(waypoints, float))
    return _region.in_triangle(p, w, np.ascontiguousarray(np.asarray(mask, bool)), float(tol))


# ============================================================================================
# The feasible region F = intersection of the discs D(w_i, R_i): exact farthest point, centre
# ============================================================================================

def _prepare(waypoints, radius, mask):
    w = np.ascontiguousarray(np.asarray(waypoints, float))
    R = np.asarray(radius, float)
    m = np.asarray(mask, bool) & np.isfinite(R)
    return w, np.ascontiguousarray(np.where(m, R, 0.0)), np.ascontiguousarray(m)


def certified_bound(centre: ArrayLike, waypoints: ArrayLike, radius: ArrayLike, mask: ArrayLike) -> np.ndarray:
    """Exact bound max_{q in F} |q - centre| over F = intersection of the masked discs D(w_i, R_i).

    Parameters
    ----------
    centre : (n, 2) reported positions.
    waypoints : (n, k, 2) ground waypoints; radius : (n, k) disc radii R_i
        (:func:`skyloc.secure.threat.ground_radius`); mask : (n, k) which discs are real.

    Returns
    -------
    (n,) the bound; inf where F is empty or ``centre`` is not finite. The farthest point of F is a
    vertex of F or a farthest point of one circle (:mod:`skyloc.secure._region`).
    """
    w, R, m = _prepare(waypoints, radius, mask)
    c = np.ascontiguousarray(np.asarray(centre, float).reshape(-1, 2))
    return _region.bound_at(c, w, R, m)


def region_centre(waypoints: ArrayLike, radius: ArrayLike, mask: ArrayLike, polish: int = _POLISH,
                  stop_above: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """Centre of the feasible region F minimizing the certified bound, and that bound (exact).

    The minimizer of max_{q in F} |q - c| is the centre of F's smallest enclosing circle. We start
    from the smallest circle enclosing F's vertices (exact enumeration when they are at most 8) or
    from the centre of their bounding box, and polish with Badoiu-Clarkson steps toward the exact
    farthest point, keeping the best centre; when one disc lies inside all the others F is that disc
    and its centre is exact. The bound returned is exact for the centre returned, whatever its
    optimality (which only affects how many honest nodes pass, never soundness; the tests compare it
    with a Nelder-Mead minimization).

    Parameters
    ----------
    waypoints, radius, mask : as :func:`certified_bound`.
    polish : refinement steps.
    stop_above : do not search a centre where F's vertices already span more than twice this (the
        node is rejected at any centre for an error bound below it).

    Returns
    -------
    centre : (n, 2), NaN where F is empty.
    bound : (n,) exact certified bound at ``centre`` (inf where F is empty).
    """
    w, R, m = _prepare(waypoints, radius, mask)
    return _region.region(w, R, m, int(polish), float(stop_above))


# ============================================================================================
# The two rules
# ============================================================================================

def _thesis_rule(w, s, mask, h, eps_s, error_bound):
    n = len(s)
    ground = ground_from_slant(np.where(mask, s, 0.0), h)
    usable = mask & (ground > 0)
    tri = trilaterate(w, np.where(usable, ground, np.nan), mask=usable)
    est = tri.position
    ok = tri.ok & np.all(np.isfinite(est), axis=1)
    reason = np.full(n, ACCEPTED, np.int8)
    reason[~ok] = REJ_TRILATERATION
    est_safe = np.where(ok[:, None], est, 0.0)
    in_tri = np.zeros(n, bool)
    in_tri[ok] = inside_verifiable_triangle(est_safe[ok], w[ok], usable[ok])
    reason[(reason == ACCEPTED) & ~in_tri] = REJ_OUTSIDE
    fit = np.hypot(est_safe[:, None, 0] - w[..., 0], est_safe[:, None, 1] - w[..., 1])
    tol = ground_error_instrumental(np.where(usable, ground, 1.0), h, eps_s) + error_bound
    consistent = ok & np.all(~usable | (np.abs(ground - fit) <= tol), axis=1)
    reason[(reason == ACCEPTED) & ~consistent] = REJ_INCONSISTENT
    return est, reason, in_tri, consistent, usable


def verifiable_multilateration(waypoints: ArrayLike, slant: ArrayLike, mask: ArrayLike, h: float,
                               eps_s: float | None = None, error_bound: float = 1.0, certify: bool = True,
                               model: ThreatModel | None = None) -> SecureResult:
    """Secure position of each node from its distance-bounded slant ranges (Sec. 5.3; module docstring).

    Verifiable multilateration (Secs. 5.3-5.4): distance bounding lets a node enlarge a range but
    not shorten it, so a position inside a verifiable triangle of consistent ranges cannot be
    moved. The certified rule accepts iff the positions consistent with the replies fit within
    ``error_bound`` of the reported one; the thesis rule (``certify=False``) trilaterates (Eq. 3.8)
    and tests the verifiable triangle and the consistency |d_i - |w_i - P_hat|| <= E_d(d_i) +
    error_bound (E_d of Eq. 3.1).

    Parameters
    ----------
    waypoints : array_like, shape (n, k, 2)
        Ground waypoints (as the drone believes them) that ranged each node (padded).
    slant : array_like, shape (n, k)
        Measured slant distances s' (m), possibly enlarged by an adversary.
    mask : array_like of bool, shape (n, k)
        Which entries are real measurements.
    h : float
        Altitude the drone believes it flies at (m).
    eps_s : float, optional
        Instrumental slant precision (m); default the threat model's.
    error_bound : float, default 1.0
        Largest certified displacement accepted (m), > 0; the thesis rule's consistency
        tolerance beyond E_d.
    certify : bool, default True
        ``True``: the certified rule under ``model``; ``False``: the thesis's rules only.
    model : ThreatModel, optional
        Threat model of the certified rule (default :data:`~skyloc.secure.threat.FIELD` with
        ``eps_s``); ignored by the thesis rule except for eps_s.

    Returns
    -------
    SecureResult
        ``bound`` is the exact certified bound at ``position`` under ``model`` (for the thesis rule
        too, so that campaigns can report it).

    Raises
    ------
    ParameterError
        ``eps_s`` disagrees with ``model``, ``error_bound`` not > 0, or h is not above
        gamma_h + node_height_max.

    Examples
    --------
    The elevated-node attack of issue 10: a node really at (3, 0) with its antenna 2 m up claims
    (0, 0) to three waypoints 25 m around the origin at h = 30 m.

    >>> from skyloc.secure.threat import FIELD, THESIS
    >>> ang = np.radians([90.0, 210.0, 330.0])
    >>> w = 25.0 * np.stack([np.cos(ang), np.sin(ang)], 1)
    >>> true = np.sqrt(((w - [3.0, 0.0]) ** 2).sum(1) + 28.0 ** 2)
    >>> s = np.maximum(np.sqrt((w ** 2).sum(1) + 900.0), true - 0.1)
    >>> thesis = verifiable_multilateration(w[None], s[None], np.ones((1, 3), bool), 30.0, model=THESIS)
    >>> bool(thesis.accepted[0]), round(float(thesis.bound[0]), 2)      # fooled: the node is 2.8 m away
    (True, 0.5)
    >>> field = verifiable_multilateration(w[None], s[None], np.ones((1, 3), bool), 30.0, model=FIELD)
    >>> bool(field.accepted[0])
    False
    """
    model = resolve_model(eps_s, model)
    if not error_bound > 0:
        raise ParameterError(
            f"The 'error_bound' parameter of verifiable_multilateration must be > 0. Got {error_bound!r} instead.")
    w = np.asarray(waypoints, float)
    s = np.asarray(slant, float)
    mask = np.asarray(mask, bool) & np.isfinite(s)
    n = len(s)
    R, possible = ground_radius(np.where(mask, s, 0.0), h, model)
    if certify:
        model.check_altitude(h, "verifiable_multilateration")
        centre, bound = region_centre(w, R, mask, stop_above=error_bound)
        enough = mask.sum(1) >= 3
        nonempty = np.isfinite(bound) & np.all(possible | ~mask, axis=1)
        reason = np.full(n, ACCEPTED, np.int8)
        reason[~enough] = REJ_TRILATERATION
        reason[(reason == ACCEPTED) & ~nonempty] = REJ_INCONSISTENT
        reason[(reason == ACCEPTED) & ~(bound <= error_bound)] = REJ_UNCERTIFIED
        bound = np.where(nonempty, bound, np.inf)
        return SecureResult(position=centre, accepted=reason == ACCEPTED, reason=reason, bound=bound,
                            in_triangle=np.zeros(n, bool), consistent=nonempty, rule="certified")
    est, reason, in_tri, consistent, _ = _thesis_rule(w, s, mask, h, model.eps_s, error_bound)
    ok = np.all(np.isfinite(est), axis=1)
    bound = np.full(n, np.inf)
    if ok.any():
        bound[ok] = certified_bound(est[ok], w[ok], R[ok], mask[ok])
    return SecureResult(position=est, accepted=reason == ACCEPTED, reason=reason, bound=bound,
                        in_triangle=in_tri, consistent=consistent, rule="thesis")


# ============================================================================================
# Reference (plain Python, one node at a time)
# ============================================================================================

def certified_bound_reference(centre: Sequence[float] | np.ndarray,
                              discs: Sequence[tuple[float, float, float]]) -> float:
    """max_{q in F} |q - centre| for F = intersection of ``discs`` [(x, y, R), ...], in plain Python.

    Same candidate points as :func:`certified_bound` (circle intersections, farthest points), written
    with math only; ``inf`` when F is empty.
    """
    cx, cy = float(centre[0]), float(centre[1])

    def inside(x, y):
        return all(math.hypot(x - a, y - b) <= r * (1 + _TOL) + _TOL for a, b, r in discs)

    best = -math.inf
    for (x1, y1, r1), (x2, y2, r2) in itertools.combinations(discs, 2):
        d = math.hypot(x2 - x1, y2 - y1)
        if d <= 1e-12 or d > (r1 + r2) * (1 + _TOL) + _TOL or d < abs(r1 - r2) * (1 - _TOL) - _TOL:
            continue
        a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
        hh = math.sqrt(max(r1 * r1 - a * a, 0.0))
        ux, uy = (x2 - x1) / d, (y2 - y1) / d
        for sg in (1.0, -1.0):
            x, y = x1 + a * ux - sg * hh * uy, y1 + a * uy + sg * hh * ux
            if inside(x, y):
                best = max(best, math.hypot(x - cx, y - cy))
    for a, b, r in discs:
        vx, vy = a - cx, b - cy
        nv = math.hypot(vx, vy)
        ux, uy = (vx / nv, vy / nv) if nv > 1e-12 else (1.0, 0.0)
        x, y = a + r * ux, b + r * uy
        if inside(x, y):
            best = max(best, math.hypot(x - cx, y - cy))
    return best if best >= 0 else math.inf


def verifiable_multilateration_reference(waypoints: ArrayLike, slant: ArrayLike, mask: ArrayLike, h: float,
                                         eps_s: float | None = None, error_bound: float = 1.0, certify: bool = True,
                                         model: ThreatModel | None = None,
                                         centre: ArrayLike | None = None) -> SecureResult:
    """One node at a time in plain Python (the oracle of :func:`verifiable_multilateration`).

    The certified rule evaluates the bound at ``centre`` (default: the batched
    :func:`region_centre`, whose optimality is tested separately) with
    :func:`certified_bound_reference`; the thesis rule uses the batched trilateration's estimate (the
    same least-squares problem) and loops over triangles. Only the acceptance rules are compared.
    """
    model = resolve_model(eps_s, model)
    w = np.asarray(waypoints, float)
    s = np.asarray(slant, float)
    mask = np.asarray(mask, bool) & np.isfinite(s)
    n, k = mask.shape
    v = model.vertical_clearance(h)
    radius = np.zeros((n, k))
    possible = np.ones((n, k), bool)
    for i in range(n):
        for j in range(k):
            if mask[i, j]:
                S = s[i, j] + model.eps_s + model.distance_reduction
                radius[i, j] = model.gamma_d + math.sqrt(max(S * S - v * v, 0.0))
                possible[i, j] = S >= v
    if certify:
        centres = region_centre(w, radius, mask)[0] if centre is None else np.asarray(centre, float)
        reason = np.zeros(n, np.int8)
        bound = np.full(n, np.inf)
        cons = np.zeros(n, bool)
        for i in range(n):
            discs = [(w[i, j, 0], w[i, j, 1], radius[i, j]) for j in range(k) if mask[i, j]]
            if len(discs) < 3:
                reason[i] = REJ_TRILATERATION
            c = centres[i]
            if np.all(np.isfinite(c)) and discs and all(possible[i, j] for j in range(k) if mask[i, j]):
                bound[i] = certified_bound_reference(c, discs)
            cons[i] = math.isfinite(bound[i])
            if reason[i] == ACCEPTED and not cons[i]:
                reason[i] = REJ_INCONSISTENT
            elif reason[i] == ACCEPTED and not bound[i] <= error_bound:
                reason[i] = REJ_UNCERTIFIED
        return SecureResult(position=np.asarray(centres, float), accepted=reason == ACCEPTED, reason=reason,
                            bound=bound, in_triangle=np.zeros(n, bool), consistent=cons, rule="certified")
    ground = ground_from_slant(np.where(mask, s, 0.0), h)
    usable = mask & (ground > 0)
    tri = trilaterate(w, np.where(usable, ground, np.nan), mask=usable)
    reason = np.zeros(n, np.int8)
    bound = np.full(n, np.inf)
    in_tri = np.zeros(n, bool)
    cons = np.zeros(n, bool)
    for i in range(n):
        p = tri.position[i]
        if not (tri.ok[i] and np.all(np.isfinite(p))):
            reason[i] = REJ_TRILATERATION
            continue
        idx = [j for j in range(k) if usable[i, j]]
        for a, b, c in itertools.combinations(idx, 3):
            A, B, C = w[i, a], w[i, b], w[i, c]
            area = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0])
            if abs(area) <= 1e-9:
                continue
            sg = math.copysign(1.0, area)
            e = [sg * ((V[0] - U[0]) * (p[1] - U[1]) - (V[1] - U[1]) * (p[0] - U[0])) / abs(area)
                 for U, V in ((A, B), (B, C), (C, A))]
            if min(e) >= -1e-9:
                in_tri[i] = True
                break
        cons[i] = all(abs(ground[i, j] - math.dist(p, w[i, j]))
                      <= float(ground_error_instrumental(ground[i, j], h, model.eps_s)) + error_bound for j in idx)
        discs = [(w[i, j, 0], w[i, j, 1], radius[i, j]) for j in range(k) if mask[i, j]]
        bound[i] = certified_bound_reference(p, discs) if discs else math.inf
        if not in_tri[i]:
            reason[i] = REJ_OUTSIDE
        elif not cons[i]:
            reason[i] = REJ_INCONSISTENT
    return SecureResult(position=tri.position, accepted=reason == ACCEPTED, reason=reason, bound=bound,
                        in_triangle=in_tri, consistent=cons, rule="thesis")
