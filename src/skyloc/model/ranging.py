"""Measurement simulation: slant ranges from the actual drone position, converted to ground (Secs. 3.2, 4.4, 7.5).

For a waypoint W = (w_x, w_y, h) and a node P on the ground:

* the actual drone position is W~ = W + (rolling offset uniform in the disc of radius gamma_d)
  + (0, 0, altitude offset uniform in [-gamma_h, gamma_h]);
* the measured slant distance is s' = |W~ P| + e_s, with e_s uniform in [-eps_s, eps_s]
  (Secs. 4.4, 7.5) or, as an option, Gaussian with standard deviation eps_s / 3;
* the drone converts it with its nominal altitude: d = sqrt(s'^2 - h^2). When s' < h no ground
  distance exists: the pair is flagged (``below``) and its ground distance set to 0, never NaN;
* the pair can talk only if the actual distance |W~ P| <= r (``in_range``).

Two entry points share one formula (:func:`_measure_from_uniforms`):
:func:`measure` draws the randomness from a ``numpy.random.Generator``; :func:`measure_keyed`
derives it from (key, waypoint index, node index) with a counter-based hash, so a vectorized
simulator and a literal loop-by-loop reference see the very same measurement for each pair,
whatever order or batching they use.

The keyed formula has two implementations that give bit-identical results
(``tests/test_ranging.py``): :func:`measure_keyed_reference`, the numpy statement (hash ->
uniforms -> :func:`_measure_from_uniforms`), and a fused numba kernel (one pass per pair,
everything in registers, parallel over pairs) behind :func:`measure_keyed` and
:func:`measure_keyed_at`, which reads the waypoints and nodes by index instead of asking the
caller to gather them. The kernel draws only the streams whose error is not zero (with
gamma_d = 0 the rolling offset is +-0 whatever its uniforms, and so on), which changes no bit.
The Gaussian error law (``Radio(error="gaussian")``, scipy's ``ndtri``) always takes the numpy
path. numba is imported on the first kernel call only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..scenario import Drone, Radio

# the numba machinery lives in kernels.py (the public kernel surface); these names stay importable
# from here, their old path
from .kernels import LazyKernels, parallel_lock, serial_kernels, serial_kernels_here  # noqa: F401

__all__ = ["Measurements", "measure", "measure_keyed", "measure_keyed_at", "measure_keyed_reference",
           "keyed_uniforms", "LazyKernels"]


@dataclass(frozen=True)
class Measurements:
    """Simulated measurements of pairs (waypoint, node); all arrays share one shape.

    slant : measured slant distance s' (m).
    ground : ground distance sqrt(s'^2 - h^2) (m); 0 where ``below``.
    below : True where s' < h, i.e. no ground distance exists (flagged, Sec. 3.3.2 conversion).
    true_ground : exact ground distance |w P| from the nominal waypoint.
    in_range : True where the actual drone-node distance is <= r.
    """

    slant: np.ndarray
    ground: np.ndarray
    below: np.ndarray
    true_ground: np.ndarray
    in_range: np.ndarray

    @property
    def ground_error(self) -> np.ndarray:
        """Signed ground error d - |w P| of each pair."""
        return self.ground - self.true_ground


def _measure_from_uniforms(wx, wy, px, py, u, drone: Drone, radio: Radio) -> Measurements:
    """Core formula; ``u`` is a (4, ...) stack of uniforms in [0, 1): radius, angle, altitude, e_s."""
    rho = drone.gamma_d * np.sqrt(u[0])
    phi = 2.0 * np.pi * u[1]
    ex, ey = rho * np.cos(phi), rho * np.sin(phi)
    eh = drone.gamma_h * (2.0 * u[2] - 1.0)
    if radio.error == "uniform":
        es = radio.eps_s * (2.0 * u[3] - 1.0)
    else:
        from scipy.special import ndtri  # on first use: scipy costs CLI start-up (issue 27)

        es = (radio.eps_s / 3.0) * ndtri(np.clip(u[3], 1e-300, 1.0 - 1e-16))
    h = drone.h
    true_ground = np.hypot(px - wx, py - wy)
    actual = np.sqrt((px - wx - ex) ** 2 + (py - wy - ey) ** 2 + (h + eh) ** 2)
    slant = actual + es
    below = slant < h
    ground = np.sqrt(np.where(below, 0.0, slant * slant - h * h))
    return Measurements(slant=slant, ground=ground, below=below, true_ground=true_ground,
                        in_range=actual <= radio.r)


def _split(points) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, float)
    return p[..., 0], p[..., 1]


def measure(waypoints_xy: ArrayLike, nodes_xy: ArrayLike, drone: Drone, radio: Radio,
            rng: np.random.Generator) -> Measurements:
    """Simulate the measurement of every pair (waypoint, node), the model of Secs. 3.2, 4.4, 7.5.

    The drone at waypoint W = (w, h) really is at W~ = W + (rolling offset uniform in the disc of
    radius gamma_d) + (0, 0, altitude offset uniform in [-gamma_h, gamma_h]); it measures the
    slant s' = |W~ P| + e_s (e_s uniform in [-eps_s, eps_s], or Gaussian with sigma eps_s / 3)
    and converts it with its nominal altitude, d = sqrt(s'^2 - h^2): the ground distance whose
    error Eqs. (3.1)-(3.7) bound. The pair talks when |W~ P| <= r.

    Parameters
    ----------
    waypoints_xy : (..., 2) float
        Ground positions of the waypoints (m).
    nodes_xy : (..., 2) float
        Ground positions of the nodes (m); broadcast against ``waypoints_xy`` over leading axes.
    drone : Drone
        Altitude h and position errors gamma_d, gamma_h.
    radio : Radio
        Range r, instrumental error eps_s and its law.
    rng : numpy.random.Generator
        Source of the four uniforms of each pair (rolling radius and angle, altitude, e_s).

    Returns
    -------
    Measurements
        ``slant``, ``ground`` (0 where ``below``: s' < h, no ground distance), ``below``,
        ``true_ground`` |w P| and ``in_range``, each of the broadcast shape.

    See Also
    --------
    measure_keyed : The same model with the noise of each pair fixed by (key, waypoint, node).

    Examples
    --------
    A node 50 m from the waypoint, h = 15 m, eps_s = 0.1 m: the ground distance is within the
    instrumental bound of Eq. (3.1), eps_s sqrt(d^2 + h^2) / d, of the truth:

    >>> import numpy as np
    >>> from skyloc import Drone, Radio, measure
    >>> m = measure(np.array([[0.0, 0.0]]), np.array([[30.0, 40.0]]), Drone(15), Radio(150, 0.1),
    ...             np.random.default_rng(0))
    >>> m.in_range, m.below, m.true_ground
    (array([ True]), array([False]), array([50.]))
    >>> bool(abs(m.ground[0] - 50.0) <= 0.1 * np.hypot(50.0, 15.0) / 50.0)
    True
    """
    wx, wy = _split(waypoints_xy)
    px, py = _split(nodes_xy)
    shape = np.broadcast_shapes(wx.shape, px.shape)
    u = rng.random((4, *shape))
    return _measure_from_uniforms(wx, wy, px, py, u, drone, radio)


_M1 = np.uint64(0x9E3779B97F4A7C15)
_M2 = np.uint64(0xBF58476D1CE4E5B9)
_M3 = np.uint64(0x94D049BB133111EB)
#: an array of uint64 or one (the hash is elementwise)
_U64 = TypeVar("_U64", np.ndarray, np.uint64)
_C_WP = np.uint64(0xD1B54A32D192ED03)
_C_NODE = np.uint64(0xABC98388FB8FAC03)
_C_STREAM = np.uint64(0x8CB92BA72F3D8DD7)


def _splitmix64(x: _U64) -> _U64:
    # SplitMix64 finalizer (Steele, Lea & Flood 2014): a bijective, well-mixing 64-bit hash.
    # Hand-written because numpy's bit generators cannot be addressed per (waypoint, node) pair
    # without materializing every stream; this is a few vectorized integer operations.
    x = x + _M1
    x = (x ^ (x >> np.uint64(30))) * _M2
    x = (x ^ (x >> np.uint64(27))) * _M3
    return x ^ (x >> np.uint64(31))


def keyed_uniforms(key: int, wp_index: ArrayLike, node_index: ArrayLike, n_streams: int = 4) -> np.ndarray:
    """Uniforms in [0, 1) of shape (n_streams, ...), a pure function of (key, wp, node, stream)."""
    with np.errstate(over="ignore"):
        k = _splitmix64(np.uint64(int(key) & 0xFFFFFFFFFFFFFFFF))
        wp = np.asarray(wp_index, dtype=np.uint64)
        nd = np.asarray(node_index, dtype=np.uint64)
        base = k ^ (wp * _C_WP) ^ _splitmix64(nd * _C_NODE)
        out = np.empty((n_streams, *np.broadcast_shapes(wp.shape, nd.shape)))
        for s in range(n_streams):
            bits = _splitmix64(base ^ (np.uint64(s + 1) * _C_STREAM))
            out[s] = (bits >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
    return out


def measure_keyed_reference(waypoints_xy: ArrayLike, nodes_xy: ArrayLike, wp_index: ArrayLike,
                            node_index: ArrayLike, drone: Drone, radio: Radio, key: int) -> Measurements:
    """The numpy statement of :func:`measure_keyed` (the reference its kernel is tested against)."""
    wx, wy = _split(waypoints_xy)
    px, py = _split(nodes_xy)
    u = keyed_uniforms(key, wp_index, node_index)
    shape = np.broadcast_shapes(wx.shape, px.shape, u.shape[1:])
    u = np.broadcast_to(u, (4, *shape))
    return _measure_from_uniforms(wx, wy, px, py, u, drone, radio)


def measure_keyed(waypoints_xy: ArrayLike, nodes_xy: ArrayLike, wp_index: ArrayLike, node_index: ArrayLike,
                  drone: Drone, radio: Radio,
                  key: int) -> Measurements:
    """The measurement model of :func:`measure`, the noise of pair (``wp_index``, ``node_index``) keyed by ``key``.

    The model is that of Secs. 3.2, 4.4 and 7.5; Eqs. 3.1-3.7 bound its ground error. The noise of a
    pair is a pure function of ``key`` and the pair's indices, so a vectorized simulator and a literal
    loop-by-loop reference see the very same measurement of each pair, whatever their order or
    batching. The fused kernel (one pass per pair, parallel over pairs); bit-identical to
    :func:`measure_keyed_reference`, the numpy statement. The Gaussian error law takes the numpy path.

    Parameters
    ----------
    waypoints_xy : (..., 2) float
        Ground positions of the waypoints (m).
    nodes_xy : (..., 2) float
        Ground positions of the nodes (m).
    wp_index : int array
        The waypoint index each pair's noise is keyed by.
    node_index : int array
        The node index each pair's noise is keyed by; all four inputs broadcast over their
        leading axes.
    drone : Drone
        Altitude h and position errors gamma_d, gamma_h.
    radio : Radio
        Range r, instrumental error eps_s and its law.
    key : int
        The mission's noise key (e.g. :func:`~skyloc.mission.campaign.campaign_noise_key`).

    Returns
    -------
    Measurements
        ``slant``, ``ground``, ``below``, ``true_ground``, ``in_range`` of the broadcast shape.

    Examples
    --------
    The same pair and key always give the same range; another key gives another draw:

    >>> from skyloc import Drone, Radio, measure_keyed
    >>> a = measure_keyed([[0.0, 0.0]], [[30.0, 40.0]], [3], [8], Drone(15), Radio(150, 0.1), key=5)
    >>> b = measure_keyed([[0.0, 0.0]], [[30.0, 40.0]], [3], [8], Drone(15), Radio(150, 0.1), key=5)
    >>> c = measure_keyed([[0.0, 0.0]], [[30.0, 40.0]], [3], [8], Drone(15), Radio(150, 0.1), key=6)
    >>> bool(a.slant[0] == b.slant[0]), bool(a.slant[0] == c.slant[0])
    (True, False)
    >>> bool(abs(a.slant[0] - 52.2015) <= 0.1 + 1e-4)   # |W P| = sqrt(50^2 + 15^2)
    True
    """
    if radio.error != "uniform":
        return measure_keyed_reference(waypoints_xy, nodes_xy, wp_index, node_index, drone, radio, key)
    w = np.asarray(waypoints_xy, float)
    p = np.asarray(nodes_xy, float)
    wk = np.asarray(wp_index, np.int64)
    nk = np.asarray(node_index, np.int64)
    shape = np.broadcast_shapes(w.shape[:-1], p.shape[:-1], wk.shape, nk.shape)
    m = int(np.prod(shape))
    # as a gather over the broadcast pairs: pair t reads waypoint row t and node row t
    rows = np.arange(m, dtype=np.int64)
    w = np.broadcast_to(w, (*shape, 2)).reshape(m, 2)
    p = np.broadcast_to(p, (*shape, 2)).reshape(m, 2)
    wk = np.broadcast_to(wk, shape).reshape(m)
    nk = np.broadcast_to(nk, shape).reshape(m)
    out = _run_kernel(w, p, rows, rows, wk, nk, drone, radio, key, true_ground=True)
    return Measurements(*(a.reshape(shape) for a in out))


def measure_keyed_at(waypoints: ArrayLike, nodes: ArrayLike, wp_idx: ArrayLike, node_idx: ArrayLike, drone: Drone,
                     radio: Radio, key: int, node_keys: ArrayLike | None = None,
                     true_ground: bool = True) -> Measurements:
    """:func:`measure_keyed` of the pairs (``waypoints[wp_idx[t]]``, ``nodes[node_idx[t]]``), gathered in the kernel.

    Parameters
    ----------
    waypoints : (W, 2) ground waypoints; ``wp_idx`` indexes them and is the waypoint key.
    nodes : (N, 2) ground node positions; ``node_idx`` indexes them.
    wp_idx, node_idx : int arrays of one shape (the pairs).
    drone, radio, key : as :func:`measure_keyed`.
    node_keys : (N,) int, optional
        The node index the noise is keyed by (default: ``node_idx`` itself). A subset of a
        deployment keeps the noise of the whole one with ``node_keys`` = the subset's indices.
    true_ground : compute ``true_ground`` (else it is an empty array: a simulator never needs it).

    Returns
    -------
    Measurements, each array of the pairs' shape; bit-identical to
    ``measure_keyed_reference(waypoints[wp_idx], nodes[node_idx], wp_idx, node_keys[node_idx], ...)``.
    """
    W = np.ascontiguousarray(waypoints, dtype=np.float64).reshape(-1, 2)
    P = np.ascontiguousarray(nodes, dtype=np.float64).reshape(-1, 2)
    wi = np.asarray(wp_idx, np.int64)
    ni = np.asarray(node_idx, np.int64)
    wi, ni = np.broadcast_arrays(wi, ni)
    shape = wi.shape
    if radio.error != "uniform":
        nk = ni if node_keys is None else np.asarray(node_keys, np.int64)[ni]
        ref = measure_keyed_reference(W[wi], P[ni], wi, nk, drone, radio, key)
        return ref if true_ground else Measurements(ref.slant, ref.ground, ref.below, np.zeros(0), ref.in_range)
    wi_f = np.ascontiguousarray(wi).reshape(-1)
    ni_f = np.ascontiguousarray(ni).reshape(-1)
    nk = _IDENTITY if node_keys is None else np.ascontiguousarray(node_keys, np.int64)
    if nk.size and nk.shape != (len(P),):
        raise ValueError("measure_keyed_at: node_keys must hold one key per node")
    out = _run_kernel(W, P, wi_f, ni_f, _IDENTITY, nk, drone, radio, key, true_ground)
    slant, ground, below, true, inr = out
    return Measurements(slant.reshape(shape), ground.reshape(shape), below.reshape(shape),
                        true.reshape(shape) if true_ground else true, inr.reshape(shape))


# ----------------------------------------------------------------------------------------------
# The fused kernel (node_hash, pair_key and pair_measurement are public: skyloc.model.kernels)
# ----------------------------------------------------------------------------------------------

#: This module's numba kernels (:func:`skyloc.model.kernels.ensure_compiled` jits them).
KERNELS = LazyKernels(globals())
_prange = range
_TWO_PI = 2.0 * np.pi
_INV_2_53 = 1.0 / 9007199254740992.0
_S11, _S27, _S30, _S31 = np.uint64(11), np.uint64(27), np.uint64(30), np.uint64(31)
with np.errstate(over="ignore"):
    _STREAM = tuple(np.uint64(s + 1) * _C_STREAM for s in range(4))
_STREAM1, _STREAM2, _STREAM3, _STREAM4 = _STREAM
_IDENTITY = np.zeros(0, np.int64)
#: Below this many pairs the serial kernel runs (a parallel launch costs more than it saves).
PARALLEL_MIN_PAIRS = 20_000


@KERNELS.register(inline="always")
def _mix(x):
    """SplitMix64 finalizer on a uint64 scalar (wrapping arithmetic, as :func:`_splitmix64`)."""
    x = x + _M1
    x = (x ^ (x >> _S30)) * _M2
    x = (x ^ (x >> _S27)) * _M3
    return x ^ (x >> _S31)


@KERNELS.register(inline="always")
def _uniform(base, stream):
    return np.float64(_mix(base ^ stream) >> _S11) * _INV_2_53


@KERNELS.register(inline="always")
def node_hash(nk):
    """The node's part of a pair's key, from its uint64 node key (as :func:`keyed_uniforms`)."""
    return _mix(nk * _C_NODE)


@KERNELS.register(inline="always")
def pair_key(khash, wk, nhash):
    """The key of pair (waypoint key ``wk``, node of :func:`node_hash` ``nhash``), as :func:`keyed_uniforms`.

    Under the hashed mission key ``khash`` (:func:`key_hash`); all uint64.
    """
    return khash ^ (wk * _C_WP) ^ nhash


@KERNELS.register(inline="always")
def pair_measurement(wx, wy, px, py, base, gd, gh, h, eps, r):
    """One pair: the formula of :func:`_measure_from_uniforms`, in the same operation order.

    Returns (slant, ground, below, in_range). A zero error skips its uniforms: the offset it
    multiplies is then +-0, which leaves every result bit unchanged.
    """
    ex = 0.0
    ey = 0.0
    eh = 0.0
    es = 0.0
    if gd != 0.0:
        rho = gd * math.sqrt(_uniform(base, _STREAM1))
        phi = _TWO_PI * _uniform(base, _STREAM2)
        ex = rho * math.cos(phi)
        ey = rho * math.sin(phi)
    if gh != 0.0:
        eh = gh * (2.0 * _uniform(base, _STREAM3) - 1.0)
    if eps != 0.0:
        es = eps * (2.0 * _uniform(base, _STREAM4) - 1.0)
    ax = px - wx - ex
    ay = py - wy - ey
    az = h + eh
    actual = math.sqrt(ax * ax + ay * ay + az * az)
    slant = actual + es
    below = slant < h
    ground = math.sqrt(0.0 if below else slant * slant - h * h)
    return slant, ground, below, actual <= r


@KERNELS.register(inline="always")
def _one(t, W, P, wi, ni, wkeys, nkeys, khash, gd, gh, h, eps, r, slant, ground, below, inr, true, want_true):
    """Pair t (its indices are in bounds: :func:`_run_kernel` checked them)."""
    w = wi[t]
    j = ni[t]
    wx = W[w, 0]
    wy = W[w, 1]
    px = P[j, 0]
    py = P[j, 1]
    wk = wkeys[w] if wkeys.shape[0] else w     # an empty key array: the index is the key
    nk = nkeys[j] if nkeys.shape[0] else j
    base = pair_key(khash, np.uint64(wk), node_hash(np.uint64(nk)))
    s, g, b, ok = pair_measurement(wx, wy, px, py, base, gd, gh, h, eps, r)
    slant[t] = s
    ground[t] = g
    below[t] = b
    inr[t] = ok
    if want_true:
        true[t] = math.hypot(px - wx, py - wy)


@KERNELS.register(nogil=True)
def _measure_serial(W, P, wi, ni, wkeys, nkeys, khash, gd, gh, h, eps, r, slant, ground, below, inr, true,
                    want_true):
    for t in range(wi.shape[0]):
        _one(t, W, P, wi, ni, wkeys, nkeys, khash, gd, gh, h, eps, r, slant, ground, below, inr, true, want_true)


@KERNELS.register(parallel=True)
def _measure_parallel(W, P, wi, ni, wkeys, nkeys, khash, gd, gh, h, eps, r, slant, ground, below, inr, true,
                      want_true):
    for t in _prange(wi.shape[0]):
        _one(t, W, P, wi, ni, wkeys, nkeys, khash, gd, gh, h, eps, r, slant, ground, below, inr, true, want_true)


def key_hash(key: int) -> np.uint64:
    """The hashed key that every keyed stream starts from (as :func:`keyed_uniforms`)."""
    with np.errstate(over="ignore"):
        return _splitmix64(np.uint64(int(key) & 0xFFFFFFFFFFFFFFFF))


def _run_kernel(W, P, wi, ni, wkeys, nkeys, drone: Drone, radio: Radio, key: int, true_ground: bool):
    """Run the kernel over pairs t: waypoint row wi[t] (keyed wkeys[wi[t]]), node row ni[t] (nkeys[ni[t]])."""
    m = wi.shape[0]
    slant, ground, true = np.empty(m), np.empty(m), np.empty(m if true_ground else 0)
    below, inr = np.empty(m, np.bool_), np.empty(m, np.bool_)
    if m:
        # the bounds are checked here, not per pair in the kernel: an early return inside the
        # inlined pair function made the loop ~5x slower (benchmarks/bench_mission_scale.py)
        if wi.min() < 0 or wi.max() >= W.shape[0] or ni.min() < 0 or ni.max() >= P.shape[0]:
            bad = int(np.count_nonzero((wi < 0) | (wi >= W.shape[0]) | (ni < 0) | (ni >= P.shape[0])))
            raise IndexError(f"measure_keyed_at: {bad} waypoint or node indices are out of bounds")
        KERNELS.ensure()
        args = (W, P, wi, ni, wkeys, nkeys, key_hash(key), float(drone.gamma_d), float(drone.gamma_h),
                float(drone.h), float(radio.eps_s), float(radio.r), slant, ground, below, inr, true, bool(true_ground))
        if m >= PARALLEL_MIN_PAIRS and not serial_kernels():
            with parallel_lock():
                _measure_parallel(*args)
        else:
            _measure_serial(*args)
    return slant, ground, below, true, inr
