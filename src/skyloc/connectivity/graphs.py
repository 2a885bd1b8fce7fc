"""Directional random geometric graphs DF-RGG(m, n, alpha) and DI-RGG(m, theta, alpha) (Sec. 6.3.3).

Setting (Gupta–Kumar, Eq. (6.5)): ``m`` nodes uniform in the disc of unit AREA (radius
``1/sqrt(pi)``, centred at the origin), so ``pi r_o^2 = (log m + c)/m``. Every node draws a fixed
orientation ``xi`` uniformly in ``[0, 2 pi)``. Nodes ``u, v`` at distance ``d`` are linked iff
``d^2 <= alpha r_o^2 G(beta_u) G(beta_v)`` (Eq. (6.7); the same for both directions by
reciprocity), ``beta_u`` being the angle between ``u``'s orientation and ``u -> v``.

Three builders, identical edge sets by construction (same predicate, see :mod:`._kernels`):

* :func:`edges_brute` — every pair, O(m^2): the obviously correct reference for small ``m``;
* :func:`edges_naive` — every pair within the maximum range ``r_G(alpha)`` (Eq. (6.8)) via a
  grid, then filtered: ``(log m + c)/gamma_G`` candidates per node, hopeless for narrow beams;
* :func:`edges_fast` — only candidates inside each node's beam: a short-range grid pass for
  ``d <= rho`` and, for ``rho < d``, a grid over (orientation, x, y) scanned along the beam.

Bounds of the fast builder (fading gain, pair at distance ``d > a``): ``(cos b_u cos b_v)^(n/2)
>= d / R > a / R`` with ``R = r_G(alpha)``; as ``cos b_v <= 1``, ``|b_u| < arccos((a/R)^(2/n))``;
and as ``cos b_u cos b_v <= cos^2((b_u - b_v)/2)`` with ``b_u - b_v = xi_v - xi_u - pi (mod 2 pi)``,
the orientations satisfy ``|xi_v - xi_u - pi| < 2 arccos((a/R)^(1/n))``. Ideal gain: ``|b_u| <=
theta``, ``|xi_v - xi_u - pi| <= 2 theta``, ``d <= R``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from .._validate import check_int, check_positive
from ..exceptions import ParameterError
from ..model.gain import FadingGain, IdealGain, OmniGain, omni_radius
from ..seeding import SeedLike, as_generator
from . import _kernels as K

__all__ = [
    "BUILDERS",
    "DISC_RADIUS",
    "BeamParams",
    "Mesh",
    "canonical_edges",
    "df_rgg",
    "di_rgg",
    "edges_brute",
    "edges_fast",
    "edges_naive",
    "iter_edges",
    "link_mask_reference",
    "omni_rgg",
    "sample_mesh",
]

#: Radius of the unit-area disc of the Gupta–Kumar setting.
DISC_RADIUS = 1.0 / math.sqrt(math.pi)

Gain = FadingGain | IdealGain | OmniGain

_SLACK_ANGLE = 1e-9  # radians added to every angular bound of the fast builder
_SLACK_DIST = 1e-9  # absolute distance slack (coordinates are O(1))


@dataclass(frozen=True)
class Mesh:
    """One realization: node positions ``(m, 2)``, orientations ``(m,)`` and the link rule."""

    points: np.ndarray
    orientations: np.ndarray
    gain: Gain
    alpha: float
    r_o: float
    c: float = 0.0
    seed: object = field(default=None, compare=False)

    def __post_init__(self) -> None:
        # The fast builder bins orientations on [0, 2 pi) and space on the disc's bounding box:
        # wrap the first and refuse points outside the disc rather than silently miss edges.
        pts = np.asarray(self.points, dtype=np.float64).reshape(-1, 2)
        xi = np.mod(np.asarray(self.orientations, dtype=np.float64).reshape(-1), 2 * math.pi)
        if len(xi) != len(pts):
            raise ParameterError(f"Mesh needs one orientation per node: {len(pts)} points, {len(xi)} orientations.")
        if len(pts) and np.max(np.hypot(pts[:, 0], pts[:, 1])) > DISC_RADIUS * (1 + 1e-9):
            raise ParameterError(f"Mesh points must lie in the unit-area disc of radius {DISC_RADIUS:.6f} "
                                 "centred at the origin (Sec. 6.3.3); rescale the deployment.")
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "orientations", xi)

    @property
    def m(self) -> int:
        """Number of nodes."""
        return int(self.points.shape[0])

    @property
    def max_range(self) -> float:
        """``r_G(alpha) = sqrt(alpha) G(0) r_o`` (Eq. (6.8))."""
        return self.gain.max_range(self.alpha, self.r_o)

    @property
    def r2max(self) -> float:
        """``alpha r_o^2 G(0)^2``: the link threshold of Eq. (6.7) at both gains maximal."""
        return self.alpha * self.r_o ** 2 * self.gain.g0 ** 2

    def _model(self) -> tuple[int, float, float]:
        if isinstance(self.gain, FadingGain):
            return K.MODEL_FADING, float(self.gain.n), 0.0
        if isinstance(self.gain, IdealGain):
            return K.MODEL_IDEAL, 0.0, math.cos(self.gain.theta)
        return K.MODEL_OMNI, 0.0, 0.0

    def _arrays(self):
        x = np.ascontiguousarray(self.points[:, 0], dtype=np.float64)
        y = np.ascontiguousarray(self.points[:, 1], dtype=np.float64)
        xi = np.ascontiguousarray(self.orientations, dtype=np.float64)
        return x, y, np.cos(xi), np.sin(xi), xi


def sample_mesh(m: int, gain: Gain, alpha: float | None = None, c: float = 0.0,
                seed: SeedLike = None) -> Mesh:
    """Draw ``m`` nodes uniform in the unit-area disc with uniform orientations (Sec. 6.3.3).

    ``alpha=None`` means the optimal power ``alpha*`` of the gain (Eqs. (6.13)/(6.14); 1 for omni).
    Draw order: one ``(m, 3)`` block of uniforms (radius², angle, orientation) from the generator.
    """
    m = check_int("m", m, "sample_mesh", minimum=2)
    a = gain.alpha_opt if alpha is None else check_positive("alpha", alpha, "sample_mesh")
    r_o = omni_radius(m, c)
    rng = as_generator(seed)
    u = rng.random((m, 3))
    rad = DISC_RADIUS * np.sqrt(u[:, 0])
    phi = 2 * math.pi * u[:, 1]
    pts = np.column_stack([rad * np.cos(phi), rad * np.sin(phi)])
    xi = 2 * math.pi * u[:, 2]
    return Mesh(pts, xi, gain, float(a), r_o, float(c), seed if isinstance(seed, int) else None)


def df_rgg(m: int, n: int, alpha: float | None = None, c: float = 0.0, seed: SeedLike = None) -> Mesh:
    """DF-RGG(m, n, alpha): a directional mesh with the fading gain of Eq. (6.2) (Sec. 6.3.3).

    ``m`` nodes uniform in the unit-area disc, each with a uniform fixed orientation and the gain
    G_f^n(psi) = G_f^n(0) cos^n(psi) on |psi| < pi/2 (Eqs. 6.2-6.3); u and v are linked iff
    d(u, v)^2 <= alpha r_o^2 G(beta_u) G(beta_v) (Eq. 6.7), r_o the Gupta-Kumar radius of
    Eq. (6.5).

    Parameters
    ----------
    m : int
        Number of nodes, >= 2.
    n : int
        Even exponent n of the fading gain (Table 6.1: 16 ... 8192).
    alpha : float, optional
        Power level alpha = P_T^d / P_T^o, > 0; None: the optimal power alpha_f*(n) of Eq. (6.13).
    c : float, default 0
        The c(m) of Eq. (6.5) in r_o = sqrt((log m + c) / (m pi)).
    seed : int, numpy.random.Generator or None
        Randomness of the positions and orientations.

    Returns
    -------
    Mesh
        Positions, orientations, gain, alpha and r_o; the edges are built by
        :func:`edges_fast` (or :func:`iter_edges` chunk by chunk).

    Raises
    ------
    ParameterError
        m not an integer >= 2, n not an even integer >= 2, or alpha not > 0.

    Examples
    --------
    >>> mesh = df_rgg(2000, n=16, seed=1)
    >>> round(mesh.alpha, 4)                  # alpha_f*(16); Table 6.1 prints 0.0952
    0.0952
    >>> from skyloc.connectivity import largest_component_fraction
    >>> largest_component_fraction(mesh.m, edges_fast(mesh))
    0.935
    """
    return sample_mesh(m, FadingGain(n), alpha, c, seed)


def di_rgg(m: int, theta: float, alpha: float | None = None, c: float = 0.0,
           seed: SeedLike = None) -> Mesh:
    """DI-RGG(m, theta, alpha): a directional mesh with the ideal sector gain of Eq. (6.4) (Sec. 6.3.3).

    As :func:`df_rgg` with the gain G_i^theta = 2 / (1 - cos theta) within the beam |psi| <= theta
    and 0 outside (Eq. 6.4).

    Parameters
    ----------
    m : int
        Number of nodes, >= 2.
    theta : float
        Half beamwidth theta (radians), in (0, pi/2].
    alpha : float, optional
        Power level, > 0; None: the optimal power alpha_i*(theta) of Eq. (6.14).
    c : float, default 0
        The c(m) of Eq. (6.5).
    seed : int, numpy.random.Generator or None
        Randomness of the positions and orientations.

    Returns
    -------
    Mesh
        As :func:`df_rgg`.

    Raises
    ------
    ParameterError
        m not an integer >= 2, theta not in (0, pi/2], or alpha not > 0.

    Examples
    --------
    >>> mesh = di_rgg(2000, theta=math.radians(16.74), seed=1)    # theta(16) of Table 6.1
    >>> round(mesh.alpha, 4)                  # alpha_i*(theta) of Eq. (6.14); Table 6.1: 0.0519
    0.0519
    """
    return sample_mesh(m, IdealGain(theta), alpha, c, seed)


def omni_rgg(m: int, alpha: float = 1.0, c: float = 0.0, seed: SeedLike = None) -> Mesh:
    """The omnidirectional RGG of radius ``sqrt(alpha) r_o`` (Gupta–Kumar, ``alpha = 1``)."""
    return sample_mesh(m, OmniGain(), alpha, c, seed)


# ----------------------------------------------------------------------------- references

def link_mask_reference(mesh: Mesh, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Eq. (6.7) in plain numpy, from angles and the gain functions themselves (slow, for tests).

    Decisions can differ from the kernel predicate only on pairs within rounding of the threshold.
    """
    p = mesh.points
    dvec = p[j] - p[i]
    d2 = np.einsum("ij,ij->i", dvec, dvec)
    phi = np.arctan2(dvec[:, 1], dvec[:, 0])
    beta_u = phi - mesh.orientations[i]
    beta_v = phi + math.pi - mesh.orientations[j]
    gu = np.asarray(mesh.gain(beta_u), dtype=float)
    gv = np.asarray(mesh.gain(beta_v), dtype=float)
    return (d2 > 0) & (d2 <= mesh.alpha * mesh.r_o ** 2 * gu * gv)


def canonical_edges(ei: np.ndarray, ej: np.ndarray) -> np.ndarray:
    """Edges as an ``(E, 2)`` int64 array with ``i < j``, sorted lexicographically."""
    lo = np.minimum(ei, ej).astype(np.int64)
    hi = np.maximum(ei, ej).astype(np.int64)
    order = np.lexsort((hi, lo))
    return np.column_stack([lo[order], hi[order]])


def _buffer(cap: int):
    return np.empty(cap, dtype=np.int32), np.empty(cap, dtype=np.int32)


def _drain(kernel, begin: int, end: int, cap: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Call ``kernel(begin, end, out_i, out_j) -> (count, next)`` until ``next == end``.

    Memory stays bounded by the buffer: each call fills at most ``cap`` edges, which are
    copied out before the next call; the buffer doubles only if one item cannot fit alone.
    """
    out_i, out_j = _buffer(cap)
    pos = begin
    while pos < end:
        cnt, nxt = kernel(pos, end, out_i, out_j)
        if cnt:
            yield out_i[:cnt].copy(), out_j[:cnt].copy()
        if nxt == pos and cnt == 0:
            cap *= 2
            out_i, out_j = _buffer(cap)
        pos = nxt


def _iter_brute(mesh: Mesh, cap: int):
    x, y, ox, oy, _ = mesh._arrays()
    model, n, cos_t = mesh._model()
    r2 = mesh.r2max
    cap = max(cap, mesh.m)

    def kernel(b, e, oi, oj):
        return K.brute_pairs(x, y, ox, oy, model, r2, n, cos_t, b, e, oi, oj)

    yield from _drain(kernel, 0, mesh.m, cap)


def _grid_sort(x, y, cell: float, lo: float, ncell: int):
    ix = np.clip(np.floor((x - lo) / cell).astype(np.int64), 0, ncell - 1)
    iy = np.clip(np.floor((y - lo) / cell).astype(np.int64), 0, ncell - 1)
    key = ix * ncell + iy
    order = np.argsort(key, kind="stable")
    start = np.zeros(ncell * ncell + 1, dtype=np.int64)
    np.cumsum(np.bincount(key, minlength=ncell * ncell), out=start[1:])
    return order, start


def _iter_grid(mesh: Mesh, rho: float, cap: int, max_cells: int = 4096):
    """All linked pairs at distance ``<= rho`` through a square grid of side ``>= rho``."""
    x, y, ox, oy, _ = mesh._arrays()
    model, n, cos_t = mesh._model()
    lo = -DISC_RADIUS - 1e-9
    span = 2 * DISC_RADIUS + 2e-9
    ncell = int(max(1, min(max_cells, math.floor(span / rho)))) if rho > 0 else 1
    cell = span / ncell
    if ncell > 1 and cell < rho:  # never happens by construction (one cell holds every pair)
        raise AssertionError("grid cell smaller than the pass radius")
    order, start = _grid_sort(x, y, cell, lo, ncell)
    xs, ys, oxs, oys = x[order], y[order], ox[order], oy[order]
    ids = order.astype(np.int64)
    # A full-range pass must use the link threshold itself: sqrt(r2max)**2 may round below it.
    rho2 = mesh.r2max if rho >= math.sqrt(mesh.r2max) else rho * rho
    r2 = mesh.r2max

    def kernel(b, e, oi, oj):
        return K.grid_pairs(xs, ys, oxs, oys, ids, start, ncell, ncell, rho2, model, r2, n, cos_t,
                            b, e, oi, oj)

    yield from _drain(kernel, 0, ncell * ncell, cap)


@dataclass(frozen=True)
class BeamParams:
    """Tuning of the fast builder (they change its speed, never its edges).

    ``near``: the short-range pass covers ``d <= near * R / sqrt(n)`` (fading only);
    ``shells``: number of geometric distance shells between that radius and ``R``;
    ``cell``: grid side as a fraction of the narrowest beam width; ``bins``: orientation bins
    per narrowest orientation window; ``max_slots``: cap on grid size (memory).
    """

    near: float = 0.55
    shells: int = 2
    cell: float = 2.0
    bins: float = 1.0
    max_slots: int = 1 << 24


def _fading_shells(mesh: Mesh, p: BeamParams):
    R = math.sqrt(mesh.r2max)
    if not isinstance(mesh.gain, FadingGain):   # the caller dispatches on the gain model
        raise TypeError(f"fading shells need a FadingGain, not {type(mesh.gain).__name__}")
    n = mesh.gain.n
    rho = min(R, p.near * R / math.sqrt(n))
    S = max(1, int(p.shells))
    radii = [rho * (R / rho) ** (j / S) for j in range(S)] + [R]
    lo2, hi2, b, half, dori = [], [], [], [], []
    for j in range(S):
        a = radii[j]
        x = a / R
        lo2.append(a * a)
        hi2.append(radii[j + 1] ** 2 if j < S - 1 else np.inf)
        b.append(radii[j + 1] * (1 + 1e-9) + _SLACK_DIST)
        half.append(min(math.pi / 2, math.acos(min(1.0, x ** (2.0 / n))) + _SLACK_ANGLE))
        dori.append(min(math.pi, 2 * math.acos(min(1.0, x ** (1.0 / n))) + _SLACK_ANGLE))
    return rho, np.array(lo2), np.array(hi2), np.array(b), np.array(half), np.array(dori)


def _iter_fast(mesh: Mesh, cap: int, params: BeamParams | None = None):
    p = params or BeamParams()
    if isinstance(mesh.gain, OmniGain):  # no beam: the grid pass is the fast builder
        yield from _iter_grid(mesh, math.sqrt(mesh.r2max), cap)
        return
    R = math.sqrt(mesh.r2max)
    if isinstance(mesh.gain, FadingGain):
        rho, lo2, hi2, b, half, dori = _fading_shells(mesh, p)
        yield from _iter_grid(mesh, rho, cap)
    else:
        th = mesh.gain.theta
        lo2 = np.array([0.0])
        hi2 = np.array([np.inf])
        b = np.array([R * (1 + 1e-9) + _SLACK_DIST])
        half = np.array([min(math.pi / 2, th + _SLACK_ANGLE)])
        dori = np.array([min(math.pi, 2 * th + _SLACK_ANGLE)])
    x, y, ox, oy, xi = mesh._arrays()
    model, n, cos_t = mesh._model()
    # grid geometry: cell ~ narrowest beam width, bins ~ narrowest orientation window
    width = float(np.min(np.minimum(b, 2 * DISC_RADIUS) * np.sin(half)))
    span = 2 * DISC_RADIUS + 2e-9
    lo = -DISC_RADIUS - 1e-9
    cell = max(p.cell * width, span / 4096)
    nbins = int(min(4096, max(1, math.ceil(2 * math.pi / (float(np.min(dori)) / p.bins)))))
    ncell = max(1, math.ceil(span / cell))
    while nbins * ncell * ncell > p.max_slots:  # bounded memory: coarsen the grid
        if ncell > 64 or nbins == 1:
            ncell = max(1, int(ncell / 1.25))
        else:
            nbins = max(1, int(nbins / 1.25))
    cell = span / ncell
    wbin = 2 * math.pi / nbins
    ix = np.clip(np.floor((x - lo) / cell).astype(np.int64), 0, ncell - 1)
    iy = np.clip(np.floor((y - lo) / cell).astype(np.int64), 0, ncell - 1)
    kb = np.clip(np.floor(xi / wbin).astype(np.int64), 0, nbins - 1)
    key = (kb * ncell + ix) * ncell + iy
    order = np.argsort(key, kind="stable")
    start = np.zeros(nbins * ncell * ncell + 1, dtype=np.int64)
    np.cumsum(np.bincount(key, minlength=nbins * ncell * ncell), out=start[1:])
    del key, ix, iy, kb
    xs, ys, oxs, oys, xis = x[order], y[order], ox[order], oy[order], xi[order]
    ids = order.astype(np.int64)
    r2 = mesh.r2max

    def kernel(bg, e, oi, oj):
        return K.beam_pairs(xs, ys, oxs, oys, xis, ids, start, lo, cell, ncell, ncell, nbins,
                            lo2, hi2, b, half, dori, _SLACK_DIST, model, r2, n, cos_t,
                            bg, e, oi, oj)

    yield from _drain(kernel, 0, mesh.m, max(cap, mesh.m))


BUILDERS = ("fast", "naive", "brute")


def iter_edges(mesh: Mesh, method: str = "fast", chunk: int = 1 << 22,
               params: BeamParams | None = None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield the edges as chunks ``(i, j)`` of int32 arrays (bounded memory; order unspecified)."""
    if method == "fast":
        return _iter_fast(mesh, chunk, params)
    if method == "naive":
        return _iter_grid(mesh, math.sqrt(mesh.r2max), chunk)
    if method == "brute":
        return _iter_brute(mesh, chunk)
    raise ParameterError(f"The 'method' parameter of iter_edges must be one of {BUILDERS}. "
                         f"Got {method!r} instead.")


def _collect(chunks) -> np.ndarray:
    parts_i, parts_j = [], []
    for ci, cj in chunks:
        parts_i.append(ci)
        parts_j.append(cj)
    if not parts_i:
        return np.empty((0, 2), dtype=np.int64)
    return canonical_edges(np.concatenate(parts_i), np.concatenate(parts_j))


def edges_brute(mesh: Mesh) -> np.ndarray:
    """All linked pairs by examining every pair (O(m^2)); canonical ``(E, 2)`` array."""
    return _collect(_iter_brute(mesh, 1 << 22))


def edges_naive(mesh: Mesh) -> np.ndarray:
    """All pairs within ``r_G(alpha)`` through a grid, filtered by Eq. (6.7); canonical array."""
    return _collect(iter_edges(mesh, "naive"))


def edges_fast(mesh: Mesh, params: BeamParams | None = None) -> np.ndarray:
    """Beam-restricted builder (see module docstring); canonical ``(E, 2)`` array."""
    return _collect(iter_edges(mesh, "fast", params=params))
