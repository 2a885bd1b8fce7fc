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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri

from ..scenario import Drone, Radio

__all__ = ["Measurements", "measure", "measure_keyed", "keyed_uniforms"]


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


def measure(waypoints_xy, nodes_xy, drone: Drone, radio: Radio, rng: np.random.Generator) -> Measurements:
    """Simulate the measurement of every pair (waypoint, node); inputs broadcast over leading axes.

    ``waypoints_xy`` and ``nodes_xy`` are (..., 2) ground positions. Draws from ``rng``.
    """
    wx, wy = _split(waypoints_xy)
    px, py = _split(nodes_xy)
    shape = np.broadcast_shapes(wx.shape, px.shape)
    u = rng.random((4, *shape))
    return _measure_from_uniforms(wx, wy, px, py, u, drone, radio)


_M1 = np.uint64(0x9E3779B97F4A7C15)
_M2 = np.uint64(0xBF58476D1CE4E5B9)
_M3 = np.uint64(0x94D049BB133111EB)
_C_WP = np.uint64(0xD1B54A32D192ED03)
_C_NODE = np.uint64(0xABC98388FB8FAC03)
_C_STREAM = np.uint64(0x8CB92BA72F3D8DD7)


def _splitmix64(x: np.ndarray) -> np.ndarray:
    # SplitMix64 finalizer (Steele, Lea & Flood 2014): a bijective, well-mixing 64-bit hash.
    # Hand-written because numpy's bit generators cannot be addressed per (waypoint, node) pair
    # without materializing every stream; this is a few vectorized integer operations.
    x = x + _M1
    x = (x ^ (x >> np.uint64(30))) * _M2
    x = (x ^ (x >> np.uint64(27))) * _M3
    return x ^ (x >> np.uint64(31))


def keyed_uniforms(key: int, wp_index, node_index, n_streams: int = 4) -> np.ndarray:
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


def measure_keyed(waypoints_xy, nodes_xy, wp_index, node_index, drone: Drone, radio: Radio,
                  key: int) -> Measurements:
    """Like :func:`measure`, but pair (wp_index, node_index) always gets the same noise for ``key``."""
    wx, wy = _split(waypoints_xy)
    px, py = _split(nodes_xy)
    u = keyed_uniforms(key, wp_index, node_index)
    shape = np.broadcast_shapes(wx.shape, px.shape, u.shape[1:])
    u = np.broadcast_to(u, (4, *shape))
    return _measure_from_uniforms(wx, wy, px, py, u, drone, radio)
