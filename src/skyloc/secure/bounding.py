"""Distance bounding: what an adversary can and cannot do to a measured distance (Sec. 5.3).

A distance bounding protocol measures the round-trip time of a challenge-response exchange whose
messages nobody can predict: neither an external attacker (the challenge is fresh, the response
depends on the node's secret k) nor the node itself (the response depends on the challenge). So a
measured slant distance can be **enlarged** (a late reply, a relayed or replayed message, a
blocked and re-sent frame) but **never reduced** below the true distance minus the instrumental
error:

    s_measured = s_true + e_s + delta,   |e_s| <= eps_s,   delta >= 0.

With the drone at altitude h (gamma_d = gamma_h = 0 in ch. 5, Sec. 5.4.1) the true ground distance
is therefore at most sqrt((s_measured + eps_s)^2 - h^2): the only fact verifiable multilateration
relies on (:func:`ground_upper_bound`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "SPEED_OF_LIGHT",
    "bounded_slant",
    "delay_to_distance",
    "ground_from_slant",
    "ground_upper_bound",
    "relay_enlargement",
]

#: m/s; a reply late by tau enlarges the one-way distance by c tau / 2.
SPEED_OF_LIGHT = 299_792_458.0


def delay_to_distance(delay_s: ArrayLike) -> np.ndarray:
    """One-way distance added by a reply delayed by ``delay_s`` seconds: c tau / 2 (round trip halved)."""
    return SPEED_OF_LIGHT * np.asarray(delay_s, float) / 2.0


def bounded_slant(true_slant: ArrayLike, e_s: ArrayLike, enlargement: ArrayLike) -> np.ndarray:
    """Measured slant distance of a distance bounding exchange: s_true + e_s + max(delta, 0).

    Negative enlargements are clipped to 0: a reduction attack is infeasible (Sec. 5.3), whatever
    an adversary model asks for.
    """
    return np.asarray(true_slant, float) + np.asarray(e_s, float) + np.maximum(np.asarray(enlargement, float), 0.0)


def ground_from_slant(slant: ArrayLike, h: float) -> np.ndarray:
    """Ground distance sqrt(s^2 - h^2) (0 where s < h), as the drone computes it (Sec. 3.2)."""
    s = np.asarray(slant, float)
    return np.sqrt(np.maximum(s * s - h * h, 0.0))


def ground_upper_bound(measured_slant: ArrayLike, h: float, eps_s: float) -> np.ndarray:
    """Secure upper bound of the true ground distance: sqrt((s' + eps_s)^2 - h^2).

    Holds whatever the adversary did, because s' >= s_true - eps_s (distance bounding).
    """
    s = np.asarray(measured_slant, float) + eps_s
    return np.sqrt(np.maximum(s * s - h * h, 0.0))


def relay_enlargement(waypoint_xyz: ArrayLike, node_xyz: ArrayLike, attacker_xyz: ArrayLike,
                      delay_s: ArrayLike = 0.0) -> np.ndarray:
    """Enlargement of a distance measured through an attacker who relays the node's reply.

    The challenge reaches the node directly, the reply travels node -> attacker -> drone and the
    attacker adds its processing delay: the measured one-way distance is
    (|W P| + |P A| + |A W| + c tau) / 2, never below |W P| (triangle inequality). Returns that minus
    |W P| (>= 0). Arrays broadcast over the leading axes, last axis of length 3.
    """
    w = np.asarray(waypoint_xyz, float)
    p = np.asarray(node_xyz, float)
    a = np.asarray(attacker_xyz, float)
    wp = np.linalg.norm(w - p, axis=-1)
    pa = np.linalg.norm(p - a, axis=-1)
    aw = np.linalg.norm(a - w, axis=-1)
    return np.maximum((wp + pa + aw) / 2.0 + delay_to_distance(delay_s) - wp, 0.0)
