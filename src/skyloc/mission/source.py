"""Range sources: where a localization protocol gets its ranges, simulated or replayed from a log.

A protocol (OMNI's rough estimate -> diamond -> final trilateration, DIR's Algorithms 2-3, generic
least squares) never sees the true node positions. It asks a :class:`RangeSource`

* :meth:`~RangeSource.pairs` -- the candidate (waypoint, node) pairs, scan after scan in flight
  order, only pairs (w, j) with w <= ``answer_until[j]`` (the last waypoint node j answers,
  updated by the protocol between blocks); within a block the pairs of each node are contiguous
  and in flight order. The pairs are a superset of those in range: :meth:`~RangeSource.measure`
  decides;
* :meth:`~RangeSource.measure` -- the measurement of given pairs: in range or not, slant range,
  ground distance (``sqrt(s'^2 - h^2)`` with the nominal altitude, Sec. 3.2) and ``below`` (s' < h);
* :meth:`~RangeSource.sectors` -- (DIR) which register slot of Table 7.1 heard each pair, -1 if none;
* :meth:`~RangeSource.near` -- the candidate nodes of one waypoint (for the literal references).

:class:`SimulatedSource` draws the ranges from the model (:func:`~skyloc.model.ranging.measure_keyed`,
keyed by (waypoint, node), so any order or batching sees the same numbers) with the truth hidden
inside it, and can record what the protocol measured (``record=True``). :class:`ReplaySource`
serves the ranges of a log (a recorded simulation or a real flight mapped to the plan's waypoints).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from ..exceptions import InputFileError
from ..model.kernels import LazyKernels, serial_kernels_here
from ..model.ranging import measure_keyed_at
from ..planning.plan import Plan
from ..scenario import Scenario
from .flight import ScanLayout, pairs_in_range, reach, scan_pairs
from .result import Localization

__all__ = ["RangeBatch", "RangeSource", "SimulatedSource", "ReplaySource", "RangeRecord", "sector_slots",
           "localize_in_parts",
           "merge_localizations", "default_threads", "PARALLEL_MIN_NODES"]


@dataclass(frozen=True)
class RangeBatch:
    """Measurements of a batch of (waypoint, node) pairs; all arrays share one shape.

    in_range : the node answered (its range is available).
    slant : measured slant distance s' (m); 0 where not in range.
    ground : ground distance sqrt(s'^2 - h^2) (m); 0 where ``below`` or not in range.
    below : s' < h, no ground distance exists (Sec. 3.3.2).
    """

    in_range: np.ndarray
    slant: np.ndarray
    ground: np.ndarray
    below: np.ndarray


class RangeSource(Protocol):
    """What a protocol may ask of the world (see the module docstring); the truth stays behind it.

    :class:`SimulatedSource` (the model, keyed noise) and :class:`ReplaySource` (a range log) are
    the two implementations; a protocol (``localize_omni``, ``localize_dir``, ...) takes either.

    Attributes
    ----------
    n_nodes : int
        Number of nodes the source answers for (indices 0 .. n_nodes - 1).

    Methods
    -------
    pairs(answer_until, layout=None, chunk_pairs=1_000_000, pad=0.0)
        Candidate (waypoint, node) index arrays in flight order, chunk after chunk, only for the
        nodes whose ``answer_until`` waypoint is not passed yet (they still answer).
    near(wp)
        Nodes that may hear waypoint ``wp``.
    measure(wp_idx, node_idx)
        The :class:`RangeBatch` of the given pairs (in range, slant and ground ranges).
    sectors(wp_idx, node_idx, theta)
        The sector (DIR antenna, half beamwidth ``theta``) that heard each pair, -1 if none.

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario, get_planner
    >>> sc = Scenario(Area(100, 80), Radio(r=150), Drone(h=15))
    >>> plan = get_planner("omni").make_plan(sc, precision=0.6, i_w=5.0)
    >>> src = SimulatedSource(plan, [[50.0, 40.0]], sc, 1)   # a RangeSource
    >>> b = src.measure([plan.n_waypoints // 2], [0])
    >>> src.n_nodes, bool(b.in_range[0]), bool(b.ground[0] < b.slant[0])
    (1, True, True)
    """

    n_nodes: int

    def pairs(self, answer_until: np.ndarray, layout: ScanLayout | None = None, chunk_pairs: int = 1_000_000,
              pad: float = 0.0) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Candidate (waypoint, node) pairs, block after block in flight order.

        Parameters
        ----------
        answer_until : (n_nodes,) int array
            Last waypoint each node still answers; pairs (w, j) with w > ``answer_until[j]`` are
            left out. The protocol updates it between blocks (a node that completed stops).
        layout : ScanLayout, optional
            The plan's scans (canonical frame) when it is a scan plan: a source may then cut the
            blocks scan by scan instead of searching a tree.
        chunk_pairs : int
            About how many pairs a block holds (memory bound).
        pad : float
            Extra reach (m) around the drone's reach of the candidates.

        Yields
        ------
        (wp_idx, node_idx) : tuple of int arrays
            One block: the pairs of each node contiguous and in flight order. A superset of the pairs
            in range: :meth:`measure` decides.
        """

    def near(self, wp: int) -> np.ndarray:
        """Nodes that may hear waypoint ``wp`` (a superset of those in range; the literal references use it).

        Returns
        -------
        (k,) int array
            Node indices.
        """

    def measure(self, wp_idx: ArrayLike, node_idx: ArrayLike) -> RangeBatch:
        """The measurements of the pairs (``wp_idx[i]``, ``node_idx[i]``), broadcast together.

        Returns
        -------
        RangeBatch
            In range or not, the slant range s', the ground distance sqrt(s'^2 - h^2) at the nominal
            altitude (Sec. 3.2), and ``below`` (s' < h).
        """

    def sectors(self, wp_idx: ArrayLike, node_idx: ArrayLike, theta: float) -> np.ndarray:
        """DIR: the register slot (Table 7.1) whose antenna sector heard each pair.

        Parameters
        ----------
        wp_idx, node_idx : int arrays
            The pairs, broadcast together.
        theta : float
            Half beamwidth of a sector (rad).

        Returns
        -------
        int array
            The slot of each pair, -1 if it lies between sectors (or was not heard).
        """


@dataclass(frozen=True)
class RangeRecord:
    """What a protocol measured, pair by pair (the content of a range log).

    wp : waypoint indices; node : node indices; slant : measured slant ranges (m);
    altitude : the nominal altitude the drone reported; orientation : DIR register slot (-1 if none).
    """

    wp: np.ndarray
    node: np.ndarray
    slant: np.ndarray
    altitude: float
    orientation: np.ndarray

    def sorted(self) -> RangeRecord:
        """Flight order (waypoint, then node), duplicates removed."""
        n = int(self.node.max()) + 1 if self.node.size else 1
        key = self.wp.astype(np.int64) * n + self.node
        _, first = np.unique(key, return_index=True)
        return RangeRecord(self.wp[first], self.node[first], self.slant[first], self.altitude,
                           self.orientation[first])


class _Recorder:
    """Accumulates the in-range measurements a protocol asked for."""

    def __init__(self) -> None:
        self.parts: list[tuple[np.ndarray, ...]] = []
        self.slots: list[tuple[np.ndarray, ...]] = []

    def add(self, wi, ni, batch: RangeBatch) -> None:
        m = np.asarray(batch.in_range, bool)
        if m.any():
            self.parts.append((np.asarray(wi, np.int64)[m].ravel(), np.asarray(ni, np.int64)[m].ravel(),
                               np.asarray(batch.slant, float)[m].ravel()))

    def add_sectors(self, wi, ni, slots) -> None:
        s = np.asarray(slots).ravel()
        keep = s >= 0
        self.slots.append((np.asarray(wi, np.int64).ravel()[keep], np.asarray(ni, np.int64).ravel()[keep], s[keep]))

    def record(self, altitude: float) -> RangeRecord:
        if self.parts:
            wp, node, slant = (np.concatenate(c) for c in zip(*self.parts))
        else:
            wp = node = np.zeros(0, np.int64)
            slant = np.zeros(0)
        orient = np.full(len(wp), -1, np.int64)
        if self.slots and len(wp):
            sw, sn, sd = (np.concatenate(c) for c in zip(*self.slots))
            n = int(max(node.max(), sn.max() if sn.size else 0)) + 1
            skey, first = np.unique(sw * n + sn, return_index=True)
            key = wp * n + node
            pos = np.minimum(np.searchsorted(skey, key), max(len(skey) - 1, 0))
            if len(skey):
                hit = skey[pos] == key
                orient[hit] = sd[first][pos[hit]]
        return RangeRecord(wp, node, slant, altitude, orient).sorted()


def sector_slots(waypoints: ArrayLike, nodes: ArrayLike, wp_idx: ArrayLike, node_idx: ArrayLike,
                 theta: float) -> np.ndarray:
    """:func:`~skyloc.model.antennas.sector_index` of the pairs (``waypoints[wp_idx]``, ``nodes[node_idx]``).

    The register slot (Table 7.1) whose sector (half beamwidth theta, Fig. 7.2) holds the node,
    -1 between sectors; bit-identical to ``sector_index(waypoints[wp_idx], nodes[node_idx], theta)``
    (the tests compare them): the offsets are gathered by a kernel, the angle is numpy's
    ``arctan2`` (the same function, hence the same bits, as ``sector_index``'s) and the slot
    arithmetic is a second kernel, so no pair-sized temporary but the offsets and the angle is made.
    """
    if not theta < math.pi / 6:
        raise ValueError("sector_index needs theta < pi/6 (disjoint sectors)")
    W = np.ascontiguousarray(waypoints, dtype=float)
    P = np.ascontiguousarray(nodes, dtype=float)
    wi = np.ascontiguousarray(wp_idx, np.int64)
    ni = np.ascontiguousarray(node_idx, np.int64)
    shape = wi.shape
    wi, ni = wi.reshape(-1), ni.reshape(-1)
    out = np.empty(wi.size, np.int64)
    if wi.size:
        _KERNELS.ensure()
        dx, dy = np.empty(wi.size), np.empty(wi.size)
        if _pair_offsets(W, P, wi, ni, dx, dy):
            raise IndexError("sector_slots: a waypoint or node index is out of bounds")
        _slots_from_angles(np.arctan2(dy, dx), dx, dy, float(theta), out)
    return out.reshape(shape)


_KERNELS = LazyKernels(globals())


@_KERNELS.register(nogil=True)
def _pair_offsets(W, P, wi, ni, dx, dy):
    """dx, dy = P[ni] - W[wi] per pair; returns how many indices were out of bounds."""
    bad = 0
    for t in range(wi.shape[0]):
        w = wi[t]
        j = ni[t]
        if w < 0 or w >= W.shape[0] or j < 0 or j >= P.shape[0]:
            bad += 1
            continue
        dx[t] = P[j, 0] - W[w, 0]
        dy[t] = P[j, 1] - W[w, 1]
    return bad


@_KERNELS.register(nogil=True)
def _slots_from_angles(ang, dx, dy, theta, out):
    """The slot arithmetic of ``sector_index``, the same operations in the same order.

    The nearest of the six orientations d * pi/3, kept if the wrapped deviation is <= theta and P != w.
    """
    step = math.pi / 3
    two_pi = 2 * np.pi
    for t in range(ang.shape[0]):
        d = np.int64(np.rint(ang[t] / step)) % 6
        a = ang[t] - d * step + np.pi
        # a mod 2 pi with numpy's (floor) semantics; |a| < 2 pi here, where fmod(a, 2 pi) = a exactly,
        # so the shortcut gives the same bits as the general case (kept for the others)
        if 0.0 <= a < two_pi:
            r = a
        elif -two_pi < a < 0.0:
            r = a + two_pi
        else:
            r = a % two_pi
        dev = abs(r - np.pi)
        out[t] = d if (dev <= theta and (dx[t] != 0 or dy[t] != 0)) else -1


class SimulatedSource:
    """Ranges drawn from the measurement model of Secs. 3.2, 4.4, 7.5 over hidden true positions.

    Parameters
    ----------
    plan : the plan the drone flies (waypoints in flight order).
    nodes : (n, 2) true node positions (kept private: protocols cannot read them).
    scenario : radio (r, eps_s, error law) and drone (h, gamma_d, gamma_h) of the world.
    key : integer key of the measurement noise: pair (waypoint i, node j) always gets the same noise.
    record : keep every in-range measurement the protocol asked for (:meth:`record`).
    node_keys : (n,) int, optional
        The index each node's noise is keyed by (default 0..n-1). A source over a part of a
        deployment (:meth:`subset`) keys its nodes by their indices in the whole one, so every
        pair keeps its noise.

    Examples
    --------
    A protocol runs on it without seeing the truth (the noise model of Secs. 3.2, 4.4, 7.5, whose
    ground error Eqs. 3.1-3.7 bound); with ``record=True`` it keeps the ranges the protocol asked
    for, the content of a range log (:class:`ReplaySource`):

    >>> from skyloc import Area, Drone, Radio, Scenario, SimulatedSource, localize_omni, plan_omni
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> plan = plan_omni(sc, 0.6, 5)
    >>> src = SimulatedSource(plan, np.array([[50.0, 60.0], [120.0, 30.0]]), sc, key=7, record=True)
    >>> bool(localize_omni(plan, src).localized.all())
    True
    >>> log = src.record()
    >>> int(log.wp.size) > 0, float(log.altitude)
    (True, 15.0)
    """

    def __init__(self, plan: Plan, nodes: np.ndarray, scenario: Scenario, key: int, record: bool = False,
                 node_keys: np.ndarray | None = None) -> None:
        self._plan = plan
        self._nodes = np.ascontiguousarray(nodes, dtype=float).reshape(-1, 2)
        self._node_keys = None if node_keys is None else np.ascontiguousarray(node_keys, np.int64)
        if self._node_keys is not None and self._node_keys.shape != (len(self._nodes),):
            raise ValueError("SimulatedSource: node_keys must hold one key per node")
        self._scenario = scenario
        self._key = int(key)
        self._reach = reach(scenario)
        self._tree: cKDTree | None = None
        self._recorder = _Recorder() if record else None
        self.n_nodes = len(self._nodes)
        from ..planning.frames import transform_of

        self._transform = transform_of(plan)  # scan layouts and antenna orientations: the canonical frame
        self._canon: np.ndarray | None = None
        self._canon_wps: np.ndarray | None = None
        self._x_order: np.ndarray | None = None

    @property
    def node_keys(self) -> np.ndarray:
        """The index each node's noise is keyed by (its index in the whole deployment)."""
        return np.arange(self.n_nodes) if self._node_keys is None else self._node_keys

    def spatial_order(self) -> np.ndarray:
        """The nodes sorted along the plan's canonical x axis (across its vertical scans), stably.

        A protocol run over the nodes in this order reads its per-node state and the node
        positions almost sequentially (a scan's candidates are a contiguous range of nodes).
        """
        if os.environ.get("H8_NOSORT"):
            return np.arange(self.n_nodes)
        return np.argsort(self._canonical_nodes()[:, 0], kind="stable")

    def subset(self, idx: ArrayLike) -> SimulatedSource:
        """A source over the nodes ``idx`` only (numbered 0..len(idx)-1), each keeping its noise."""
        idx = np.asarray(idx, np.int64)
        return SimulatedSource(self._plan, self._nodes[idx], self._scenario, self._key, node_keys=self.node_keys[idx])

    def pairs(self, answer_until: np.ndarray, layout: ScanLayout | None = None, chunk_pairs: int = 1_000_000,
              pad: float = 0.0) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Candidate pairs within the drone's reach (+ ``pad``), see :class:`RangeSource`.

        ``layout`` is in the plan's canonical frame (:func:`skyloc.planning.frames.canonical`).
        """
        if layout is not None:
            canon = self._canonical_nodes()
            if self._x_order is None:
                self._x_order = np.argsort(canon[:, 0], kind="stable")
            yield from scan_pairs(layout, canon, self._reach + pad, answer_until, chunk_pairs, order=self._x_order)
            return
        for wi, ni in pairs_in_range(self._plan.waypoints, self._nodes, self._reach + pad, tree=self._node_tree()):
            live = wi <= answer_until[ni]
            wi, ni = wi[live], ni[live]
            order = np.lexsort((wi, ni))  # node-major, flight order within a node
            yield wi[order], ni[order]

    def near(self, wp: int) -> np.ndarray:
        """Nodes within the drone's reach of waypoint ``wp`` (a superset of those in range)."""
        w = self._plan.waypoints[wp]
        d = np.hypot(self._nodes[:, 0] - w[0], self._nodes[:, 1] - w[1])
        return np.flatnonzero(d <= self._reach + 1e-9)

    def measure(self, wp_idx: ArrayLike, node_idx: ArrayLike) -> RangeBatch:
        """Keyed measurements of the pairs (broadcast over ``wp_idx`` and ``node_idx``)."""
        wi = np.asarray(wp_idx, np.int64)
        ni = np.asarray(node_idx, np.int64)
        m = measure_keyed_at(self._plan.waypoints, self._nodes, wi, ni, self._scenario.drone,
                             self._scenario.radio, self._key, node_keys=self._node_keys, true_ground=False)
        batch = RangeBatch(in_range=m.in_range, slant=m.slant, ground=m.ground, below=m.below)
        if self._recorder is not None:
            bw, bn = np.broadcast_arrays(wi, ni)
            self._recorder.add(bw, bn, batch)
        return batch

    def sectors(self, wp_idx: ArrayLike, node_idx: ArrayLike, theta: float) -> np.ndarray:
        """Register slot (Table 7.1) whose sector holds each node, seen from the nominal waypoint.

        DIR assumes gamma_d = gamma_h = 0 (Sec. 7.2); -1 between sectors.
        """
        wi, ni = np.broadcast_arrays(np.asarray(wp_idx, np.int64), np.asarray(node_idx, np.int64))
        if self._transform.angle:
            if self._canon_wps is None:
                self._canon_wps = self._transform.to_canonical(self._plan.waypoints)
            w, p = self._canon_wps, self._canonical_nodes()
        else:
            w, p = self._plan.waypoints, self._nodes
        slots = sector_slots(w, p, wi, ni, theta)
        if self._recorder is not None:
            bw, bn = np.broadcast_arrays(wi, ni)
            self._recorder.add_sectors(bw, bn, slots)
        return slots

    def record(self) -> RangeRecord:
        """Everything measured in range so far, in flight order (needs ``record=True``)."""
        if self._recorder is None:
            raise RuntimeError("SimulatedSource(record=True) is needed to record the ranges")
        return self._recorder.record(self._scenario.drone.h)

    def _canonical_nodes(self) -> np.ndarray:
        if self._transform.is_identity:
            return self._nodes
        if self._canon is None:
            self._canon = self._transform.to_canonical(self._nodes)
        return self._canon

    def _node_tree(self) -> cKDTree:
        if self._tree is None:
            self._tree = cKDTree(self._nodes)
        return self._tree


class ReplaySource:
    """Ranges of a log, served to a protocol as if measured in flight.

    Parameters
    ----------
    plan : the plan flown (the log's pairs refer to its waypoint indices).
    record : the logged pairs (waypoint index, node index, slant range, orientation slot).
    n_nodes : number of nodes (default: largest node index + 1).

    The ground distance is computed as in flight, ``sqrt(s'^2 - h^2)`` with the logged altitude
    (the conversion whose error Eqs. 3.1-3.7 bound). Pairs absent from the log were not in range.

    Examples
    --------
    A protocol replayed on the log of a simulated flight gives the flight's estimates:

    >>> from skyloc import (Area, Drone, Radio, ReplaySource, Scenario, SimulatedSource,
    ...                     localize_omni, plan_omni)
    >>> sc = Scenario(Area(200, 150), Radio(150, 0.1), Drone(15))
    >>> plan = plan_omni(sc, 0.6, 5)
    >>> src = SimulatedSource(plan, np.array([[50.0, 60.0], [120.0, 30.0]]), sc, key=7, record=True)
    >>> flown = localize_omni(plan, src)
    >>> replayed = localize_omni(plan, ReplaySource(plan, src.record(), n_nodes=2))
    >>> bool(np.allclose(replayed.estimates, flown.estimates))
    True
    """

    def __init__(self, plan: Plan, record: RangeRecord, n_nodes: int | None = None) -> None:
        rec = record.sorted()
        self._plan = plan
        self.n_nodes = int(n_nodes if n_nodes is not None else (rec.node.max() + 1 if rec.node.size else 0))
        if rec.wp.size and (rec.wp.min() < 0 or rec.wp.max() >= plan.n_waypoints):
            raise InputFileError("The range log refers to waypoints that the plan does not have.")
        self._n = max(self.n_nodes, 1)
        self._key = rec.wp.astype(np.int64) * self._n + rec.node
        self._wp, self._node = rec.wp.astype(np.int64), rec.node.astype(np.int64)
        self._slant = rec.slant.astype(float)
        self._orient = rec.orientation.astype(np.int64)
        h = float(rec.altitude)
        self._below = self._slant < h
        self._ground = np.sqrt(np.where(self._below, 0.0, self._slant * self._slant - h * h))
        # group boundaries: the scan of each waypoint (or blocks of waypoints when the plan has no scans)
        scan = np.asarray(plan.scan, np.int64)
        self._group = scan[self._wp] if (scan >= 0).all() and plan.n_waypoints else self._wp // 256

    @classmethod
    def from_positions(cls, plan: Plan, drone_xy: np.ndarray, node: np.ndarray, slant: np.ndarray,
                       altitude: float, orientation: np.ndarray | None = None, tol: float = 0.5,
                       n_nodes: int | None = None) -> ReplaySource:
        """A source from logged drone positions: each row is matched to the nearest plan waypoint.

        Raises :class:`InputFileError` when a logged position lies more than ``tol`` metres from every
        waypoint of the plan (the log was not flown on this plan).
        """
        dist, wp = cKDTree(plan.waypoints).query(np.asarray(drone_xy, float).reshape(-1, 2))
        far = dist > tol
        if far.any():
            raise InputFileError(f"{int(far.sum())} logged drone positions lie more than {tol:g} m from every "
                                 f"waypoint of the plan (first at row {int(np.flatnonzero(far)[0]) + 1}).")
        o = np.full(len(wp), -1, np.int64) if orientation is None else np.asarray(orientation, np.int64)
        return cls(plan, RangeRecord(wp.astype(np.int64), np.asarray(node, np.int64), np.asarray(slant, float),
                                     float(altitude), o), n_nodes)

    def pairs(self, answer_until: np.ndarray, layout: ScanLayout | None = None, chunk_pairs: int = 1_000_000,
              pad: float = 0.0) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """The logged pairs, group (scan) after group in flight order, node-major within a group."""
        if self._wp.size == 0:
            return
        bounds = np.flatnonzero(np.diff(self._group_order_key())) + 1
        order = self._flight_order
        for part in np.split(order, bounds):
            wi, ni = self._wp[part], self._node[part]
            live = wi <= answer_until[ni]
            wi, ni = wi[live], ni[live]
            o = np.lexsort((wi, ni))
            yield wi[o], ni[o]

    def _group_order_key(self) -> np.ndarray:
        if not hasattr(self, "_flight_order"):
            self._flight_order = np.lexsort((self._node, self._wp))  # flight order
        return self._group[self._flight_order]

    def near(self, wp: int) -> np.ndarray:
        """Nodes logged at waypoint ``wp``."""
        lo, hi = np.searchsorted(self._key, [wp * self._n, (wp + 1) * self._n])
        return self._node[lo:hi]

    def _lookup(self, wp_idx: ArrayLike, node_idx: ArrayLike):
        wi, ni = np.broadcast_arrays(np.asarray(wp_idx, np.int64), np.asarray(node_idx, np.int64))
        key = wi * self._n + ni
        pos = np.searchsorted(self._key, key)
        pos_c = np.minimum(pos, max(len(self._key) - 1, 0))
        found = (pos < len(self._key)) & (self._key[pos_c] == key) if len(self._key) else np.zeros(key.shape, bool)
        return found, pos_c

    def measure(self, wp_idx: ArrayLike, node_idx: ArrayLike) -> RangeBatch:
        """The logged measurement of each pair (not in range when the pair is not in the log)."""
        found, pos = self._lookup(wp_idx, node_idx)
        if not len(self._key):
            z = np.zeros(found.shape)
            return RangeBatch(found, z, z, found)
        return RangeBatch(in_range=found, slant=np.where(found, self._slant[pos], 0.0),
                          ground=np.where(found, self._ground[pos], 0.0), below=found & self._below[pos])

    def sectors(self, wp_idx: ArrayLike, node_idx: ArrayLike, theta: float) -> np.ndarray:
        """The logged orientation of each pair (-1 when not logged)."""
        found, pos = self._lookup(wp_idx, node_idx)
        if not len(self._key):
            return np.full(found.shape, -1, np.int64)
        return np.where(found, self._orient[pos], -1)


# ----------------------------------------------------------------------------------------------
# One protocol over the nodes of a simulated source, in spatial order and in parts
# ----------------------------------------------------------------------------------------------

#: Missions with fewer nodes run in one thread (a second one costs more than it saves).
PARALLEL_MIN_NODES = 200_000


def default_threads(n_nodes: int) -> int:
    """Threads for a mission over ``n_nodes`` nodes.

    The cores this process may use above :data:`PARALLEL_MIN_NODES` nodes, else 1. The environment
    variable ``SKYLOC_MISSION_THREADS`` overrides it.
    """
    env = os.environ.get("SKYLOC_MISSION_THREADS")
    if env:
        return max(1, int(env))
    if n_nodes < PARALLEL_MIN_NODES:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores)


def localize_in_parts(localize: Callable[[SimulatedSource], Localization], source: SimulatedSource,
                      node_extras: tuple[str, ...], sum_extras: tuple[str, ...] = (), threads: int | None = None,
                      parts: int | None = None) -> Localization:
    """Run a protocol whose nodes are independent over spatial parts of ``source``, and merge.

    OMNI, DIR and the generic least squares decide each node from that node's own ranges only
    (the drone's path is fixed by the plan), and the simulated noise of a pair is keyed by its
    waypoint and the node's index in the deployment (:attr:`SimulatedSource.node_keys`), so the
    protocol may run on any partition of the nodes, in any order, and give the same per-node
    results; the counts add up. The nodes are sorted along the canonical x axis
    (:meth:`SimulatedSource.spatial_order`: the protocol's memory accesses become almost
    sequential) and cut into ``parts`` strips, run on ``threads`` threads (each with the serial,
    GIL-free kernels: one core each).

    Parameters
    ----------
    localize : ``f(source) -> Localization``, the protocol on a (sub-)source.
    source : the whole deployment's simulated source (not recording: a log keeps the flight order).
    node_extras : keys of ``Localization.extra`` holding one row per node (merged by node).
    sum_extras : keys of scalar extras that add up over parts; the other extras must be equal.
    threads : default :func:`default_threads`.
    parts : default ``threads``.

    Returns
    -------
    Localization over all nodes, in the source's node order (see :func:`merge_localizations`).
    """
    n = source.n_nodes
    threads = default_threads(n) if threads is None else max(1, int(threads))
    parts = max(1, min(threads if parts is None else int(parts), max(n, 1)))
    order = source.spatial_order()
    pieces = np.array_split(order, parts)
    subs = [source.subset(p) for p in pieces]
    if threads > 1 and parts > 1:
        from concurrent.futures import ThreadPoolExecutor

        def run(sub):
            serial_kernels_here(True)
            try:
                return localize(sub)
            finally:
                serial_kernels_here(False)

        with ThreadPoolExecutor(min(threads, parts)) as pool:
            locs = list(pool.map(run, subs))
    else:
        locs = [localize(sub) for sub in subs]
    return merge_localizations(locs, pieces, n, node_extras, sum_extras)


def merge_localizations(locs: list[Localization], pieces: list[np.ndarray], n: int,
                        node_extras: tuple[str, ...], sum_extras: tuple[str, ...] = ()) -> Localization:
    """One Localization of ``n`` nodes from the Localizations of the node sets ``pieces`` (a partition).

    Per-node arrays (and the ``node_extras``) are scattered back to the nodes' indices;
    ``measurements`` and the ``sum_extras`` add up; any other extra must be the same in every
    part (ValueError otherwise).
    """
    def scatter(arrays):
        first = np.asarray(arrays[0])
        out = np.empty((n, *first.shape[1:]), first.dtype)
        for a, idx in zip(arrays, pieces):
            out[idx] = a
        return out

    extra = {}
    for key in locs[0].extra:
        values = [loc.extra[key] for loc in locs]
        if key in node_extras:
            extra[key] = scatter(values)
        elif key in sum_extras:
            extra[key] = type(values[0])(sum(values))
        else:
            if not all(np.array_equal(values[0], v) for v in values[1:]):
                raise ValueError(f"merge_localizations: extra {key!r} differs between parts")
            extra[key] = values[0]
    return Localization(estimates=scatter([x.estimates for x in locs]), reason=scatter([x.reason for x in locs]),
                        waypoints_used=scatter([x.waypoints_used for x in locs]),
                        trilaterations=scatter([x.trilaterations for x in locs]),
                        measurements=int(sum(x.measurements for x in locs)), extra=extra)
