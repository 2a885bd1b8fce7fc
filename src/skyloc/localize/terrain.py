"""``skyloc localize --dem``: certified positions of a range log over relief (issue 26).

A log's z is the drone's height above the take-off ground (the local frame's origin, ``--origin``),
and the flat localizer takes every node's ground at that height (Sec. 7.2). Over relief the node's
ground is DEM(P) - DEM(origin), within the DEM's vertical accuracy ``acc`` (relative to its value
at the take-off, :mod:`skyloc.field.terrain`), at a position P known only up to the certified bound.
The certified localizer (:mod:`skyloc.localize.solve`) already carries a node-height term: the
antenna anywhere in [0, a_max] above the ground (``node_height_max``,
:func:`~skyloc.localize.certify.vertical_range`). Over relief that term is widened, per node, to the
ground the node may stand on: if P lies in a disc D, its ground lies in [lo, hi] = the DEM's range
over D (:func:`~skyloc.field.terrain_localize.ground_range`, exact bounds of the bilinear DEM) +- acc,
so its antenna lies in [lo, hi + a_max]: the flat model with z - lo and node height a_max + (hi - lo)
(:class:`NodeGround`, :func:`~skyloc.localize.solve.node_heights`). The same term gives the secure
verdict's z_max: the antenna above the local ground plus the relief the DEM allows under the node.

**The height iteration.** D must hold P, and the localizer is what says where P is. So:

0. D_0: the disc around the waypoint of the node's shortest range s', of radius gamma_d + s' + eps_s
   -- the drone is within gamma_d of its logged position and the direct path is at most s' + eps_s
   whatever the heights, so P is in D_0 (:func:`first_discs`, one pass over the log);
1. localize with the ground over D_{k-1}: every node gets P^_k and a certified bound B_k, valid
   because P is in D_{k-1}; D_k = the disc (P^_k, B_k) (or D_{k-1} where that is smaller or the
   node was not localized), which holds P again;
2. stop when no node's ground range [lo, hi] moves by more than ``tol`` (default 1 cm) from one
   round to the next, or after ``max_iter`` rounds (the last round's bounds are valid either way:
   each round's ground holds the truth; ``converged`` says which).

The estimator subtracts the middle of [lo, hi + a_max] (:func:`~skyloc.localize.solve.ground_estimate`),
which tends to DEM(P^) + a_max / 2 as the discs shrink: the estimate of
:func:`~skyloc.field.terrain_localize.localize_on_dem`. Each round re-reads the log (memory stays
bounded); a log of a flat field converges in two rounds.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import ParameterError
from .solve import LocalizeOptions, LocalizeResult, localize_log, row_precisions

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..field.geodesy import LocalFrame
    from ..field.terrain import Ground

__all__ = ["NodeGround", "first_discs", "localize_log_on_dem", "simulate_log_on_dem"]


@dataclass(frozen=True, eq=False)
class NodeGround:
    """Each node's ground, relative to the log's z datum: in [lo, lo + span] (m); ``statement`` for the outputs."""

    index: dict
    lo: np.ndarray
    span: np.ndarray
    statement: str = ""

    def rows(self, node_ids: ArrayLike, node_names: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(lo, span) of each row's node (``node_ids`` into ``node_names``; None: the ids as names)."""
        ids = np.asarray(node_ids)
        u, inv = np.unique(ids, return_inverse=True)
        try:
            k = np.array([self.index[str(int(i)) if node_names is None else node_names[int(i)]] for i in u],
                         np.int64)
        except KeyError as e:  # pragma: no cover - every node of the log is in the pre-pass
            raise ParameterError(f"localize --dem: node {e} has no ground (did the log change while it was "
                                 "read?).") from None
        k = k[inv.reshape(-1)]
        return self.lo[k], self.span[k]


def first_discs(paths: str | os.PathLike | list | tuple, opts: LocalizeOptions,
                frame: LocalFrame | None = None, chunk_rows: int = 500_000
                ) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Per node a disc that holds it whatever the terrain: (names, centres (n, 2), radii (n,)).

    The waypoint of the node's shortest range s' and radius gamma_d + s' + eps_s (module doc,
    step 0); the row's own gamma_d where the log has one. One streamed pass over the log(s).
    """
    from .multilog import open_range_logs

    reader = open_range_logs(paths, chunk_rows, frame)
    best = np.zeros(0)
    cx, cy = np.zeros(0), np.zeros(0)
    for rec in reader.chunks():
        if not len(rec):
            continue
        n = int(rec["node"].max()) + 1
        if n > best.size:
            grow = n - best.size
            best, cx, cy = (np.r_[best, np.full(grow, np.inf)], np.r_[cx, np.zeros(grow)], np.r_[cy, np.zeros(grow)])
        gd, _ = row_precisions(rec, opts)
        rad = gd + rec["range"] + opts.eps_s
        order = np.lexsort((rad, rec["node"]))
        nodes = rec["node"][order]
        first = order[np.r_[True, nodes[1:] != nodes[:-1]]]
        ids = rec["node"][first]
        better = rad[first] < best[ids]
        ids, first = ids[better], first[better]
        best[ids], cx[ids], cy[ids] = rad[first], rec["x"][first], rec["y"][first]
    names = list(reader.node_names)
    return names, np.column_stack([cx, cy])[:len(names)], best[:len(names)]


def _open(dem, frame, accuracy, centres, radii):
    """The DEM (a path: read over the discs and the origin; a Ground object: as it is)."""
    if not isinstance(dem, (str, Path)):
        return dem
    from ..field.terrain import open_dem

    if len(centres):
        lo = np.minimum((centres - radii[:, None]).min(0), 0.0)
        hi = np.maximum((centres + radii[:, None]).max(0), 0.0)
    else:
        lo, hi = np.zeros(2), np.zeros(2)
    return open_dem(dem, frame, accuracy, bounds=(lo[0] - 1, lo[1] - 1, hi[0] + 1, hi[1] + 1))


def localize_log_on_dem(path: str | os.PathLike | list, dem: str | os.PathLike | Ground,
                        opts: LocalizeOptions | None = None, *, dem_accuracy: float | None = None,
                        frame: LocalFrame | None = None, tol: float = 0.01, max_iter: int = 12,
                        progress: Callable[[str], None] | None = None, **kwargs: Any) -> LocalizeResult:
    """Localize a range log over relief: :func:`~skyloc.localize.solve.localize_log` with each node's DEM ground.

    Parameters
    ----------
    path : the range log(s), as :func:`~skyloc.localize.solve.localize_log`.
    dem : a DEM file (any raster rasterio reads, any CRS) or a ``Ground`` (:mod:`skyloc.field.terrain`).
    opts : the error model (default the field model); its ``node_height_max`` stays the antenna's.
    dem_accuracy : vertical accuracy (m) of a DEM file (default: its metadata, else 2 m).
    frame : the :class:`~skyloc.field.geodesy.LocalFrame` of the log (``--origin``), else the one the
        log declares; its origin is the take-off, the datum of the log's z.
    tol : the height iteration stops when no node's ground range moves more than this (m).
    max_iter : at most this many rounds of the localizer.
    progress, **kwargs : passed to :func:`~skyloc.localize.solve.localize_log`.

    Returns
    -------
    LocalizeResult
        the last round's; each localized node also has ``ground_m`` (the DEM at its position, m AMSL)
        and ``ground_range_m`` (the DEM's range over the disc its bound rests on); ``extra["terrain"]``
        (the JSON ``terrain``) the DEM, its accuracy, the datum, the rounds and whether they converged.

    Raises
    ------
    ParameterError
        no local frame (a local log without ``--origin`` nor a ``# skyloc-frame`` line).
    InputFileError
        the DEM does not cover a node's disc or has nodata there (one line, the count and the first node).
    """
    from ..field.terrain_localize import ground_range
    from .multilog import frame_of, open_range_logs

    opts = opts or LocalizeOptions()
    if not (math.isfinite(tol) and tol > 0) or int(max_iter) < 1:
        raise ParameterError("localize --dem: the height tolerance must be > 0 m and max_iter >= 1.")
    paths = [Path(p) for p in path] if isinstance(path, (list, tuple)) else [Path(path)]
    if frame is None:
        rd = open_range_logs(paths, 1, None)
        frame = frame_of(rd.readers[0] if hasattr(rd, "readers") else rd)
    if frame is None:
        raise ParameterError("--dem needs --origin LAT,LON (the take-off, the log's local origin) to place the log "
                             "on the DEM.")
    names, centres, radii = first_discs(paths, opts, frame, kwargs.get("chunk_rows", 500_000))
    ground = _open(dem, frame, dem_accuracy, centres, radii)
    acc = float(ground.accuracy)
    datum = float(ground.height(np.zeros((1, 2)))[0])
    index = {nm: i for i, nm in enumerate(names)}
    prev, res, used, runs, moved = None, None, None, 0, math.inf
    while True:
        glo, ghi = ground_range(ground, centres, radii)
        cur = np.c_[glo, ghi]
        if prev is not None:
            moved = float(np.abs(cur - prev).max(initial=0.0))
            if moved <= tol or runs >= int(max_iter):
                break
        node_ground = NodeGround(index, glo - datum - acc, (ghi - glo) + 2 * acc,
                                 f"{ground.statement}; each node's ground from the DEM over the disc its bound "
                                 "rests on (height iteration)")
        res = localize_log(paths, replace(opts, ground=node_ground), frame=frame, progress=progress, **kwargs)
        runs += 1
        used, prev = (glo, ghi), cur
        loc = [d for d in res.nodes if d["x"] is not None and d["bound_m"] is not None]
        if loc:  # the next round's discs: (P^, B) where smaller than the last (both hold the node)
            k = np.array([index[d["node"]] for d in loc], np.int64)
            p = np.array([[d["x"], d["y"]] for d in loc], float)
            b = np.array([d["bound_m"] for d in loc], float)
            smaller = b < radii[k]
            centres[k[smaller]], radii[k[smaller]] = p[smaller], b[smaller]
        if progress:
            progress(f"height iteration {runs}: certified bounds of {len(loc)} nodes")
    assert res is not None and used is not None  # the first round always runs (prev is None)
    lo_used, hi_used = used
    loc = [d for d in res.nodes if d["x"] is not None]
    if loc:
        g = ground.height(np.array([[d["x"], d["y"]] for d in loc], float))
        for d, gj in zip(loc, g.tolist()):
            j = index[d["node"]]
            d["ground_m"] = gj
            d["ground_range_m"] = [float(lo_used[j]), float(hi_used[j])]
    res.extra["terrain"] = {
        "terrain": ground.statement, "dem_accuracy_m": acc, "take_off_ground_m": datum,
        "rounds": runs, "converged": bool(moved <= tol), "height_moved_m": None if not math.isfinite(moved) else moved,
        "tolerance_m": float(tol),
        "model": "each node's antenna anywhere from the lowest DEM height (- accuracy) over the disc its bound "
                 "rests on to node_height_max above the highest (+ accuracy); heights relative to the DEM at the "
                 "take-off (the local origin)"}
    return res



def simulate_log_on_dem(waypoints: ArrayLike, z_amsl: ArrayLike, nodes: ArrayLike, ground: Ground, r: float,
                        eps_s: float = 0.10, gamma_d: float = 0.0,
                        gamma_h: float = 0.0, antenna: tuple[float, float] = (0.0, 0.0), seed: int = 0,
                        dem_error: float | None = None) -> dict:
    """A range log of every (waypoint, node) pair in slant range over relief, inside the error model.

    Node j's antenna at G(P_j) + e_j + a_j (e_j uniform within the DEM accuracy, or ``dem_error``,
    a_j uniform in ``antenna``); the drone at waypoint i within gamma_d (uniform disc) and gamma_h of
    (w_i, z_i AMSL); s' = |W~ P| + e_s, |e_s| <= eps_s (Sec. 3.2). The log's z is z_i - G(origin)
    (the take-off's ground, the datum of a log). Returns the columns of
    :func:`~skyloc.localize.rangelog.write_range_log` (``time, node, x, y, z, range_``) and the truth
    (``truth`` (n, 2), ``heights`` (n,) AMSL antennas).
    """
    rng = np.random.default_rng(seed)
    W = np.asarray(waypoints, float).reshape(-1, 2)
    Z = np.asarray(z_amsl, float).reshape(-1)
    P = np.asarray(nodes, float).reshape(-1, 2)
    acc = float(ground.accuracy if dem_error is None else dem_error)
    hz = ground.height(P) + acc * rng.uniform(-1, 1, len(P)) + rng.uniform(antenna[0], antenna[1], len(P))
    datum = float(ground.height(np.zeros((1, 2)))[0])
    wi_grid, ni_grid = np.meshgrid(np.arange(len(W)), np.arange(len(P)), indexing="ij")
    wi, ni = wi_grid.ravel(), ni_grid.ravel()
    rho, phi = gamma_d * np.sqrt(rng.uniform(size=wi.size)), rng.uniform(0, 2 * math.pi, wi.size)
    dx = P[ni, 0] - W[wi, 0] - rho * np.cos(phi)
    dy = P[ni, 1] - W[wi, 1] - rho * np.sin(phi)
    dz = Z[wi] + gamma_h * rng.uniform(-1, 1, wi.size) - hz[ni]
    actual = np.sqrt(dx * dx + dy * dy + dz * dz)
    keep = actual <= r
    wi, ni = wi[keep], ni[keep]
    slant = actual[keep] + eps_s * rng.uniform(-1, 1, wi.size)
    order = np.lexsort((ni, wi))  # flight order: waypoint by waypoint
    wi, ni, slant = wi[order], ni[order], slant[order]
    return {"time": wi.astype(float), "node": [f"N{j}" for j in ni.tolist()], "x": W[wi, 0], "y": W[wi, 1],
            "z": Z[wi] - datum, "range_": slant, "truth": P, "heights": hz}
