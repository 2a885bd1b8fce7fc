"""Adversaries that try to move a node's securely computed position (threat model of Sec. 5.3).

Every strategy acts on a batch of attacks at once. An attack sees one victim node (true position
P), the waypoints in range of it (padded arrays, ``mask``), the true slant distances and the
instrumental errors of the honest exchanges, and returns

* ``enlargement`` (n, k) >= 0 added to the measured slant distances (the only thing distance
  bounding lets an adversary do, :mod:`skyloc.secure.bounding`), and
* ``drop`` (n, k) bool: exchanges the adversary suppresses (a compromised node not answering, an
  external attacker jamming).

The adversaries are deliberately strong: they know the instrumental errors of the exchanges they
manipulate, the whole plan and the acceptance rule.

=================  ============================================================================
``random``         a random subset of the distances enlarged by random amounts (0-30 m).
``late-reply``     a compromised node delaying its replies (0-200 ns: up to 30 m), by one delay
                   for all exchanges or one per exchange.
``relay``          an external attacker on the ground near the node relaying (replaying) the node's
                   replies with a processing delay, for a random subset of the exchanges.
``best-response``  pushes the estimate toward a fake position F (random direction, 1-50 x the
                   error bound away): every distance is enlarged to the one consistent with F
                   where that is an enlargement, and the exchanges that would need a reduction are
                   suppressed while at least three remain.
``boundary``       best response for a node placed just outside an edge of one of the plan's
                   verifiable triangles toward a point just inside it: exploits the instrumental
                   tolerance, the case where the thesis's rule alone is weakest.
``liar``           (verification missions) a node that moved away from its prior position P' and
                   best-responds toward F = P'.
=================  ============================================================================

For the three strategies with a fake position F, half of the attacks are the strongest the threat
model allows: the adversary also chooses each instrumental error within [-eps_s, eps_s] and keeps
every exchange (measured = max(distance to F, true - eps_s)); see :mod:`skyloc.secure.attack`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bounding import delay_to_distance, relay_enlargement

__all__ = [
    "STRATEGIES",
    "AttackBatch",
    "attack_late_reply",
    "attack_random",
    "attack_relay",
    "best_response",
]


@dataclass
class AttackBatch:
    """What the adversary sees for n attacks with up to k waypoints each."""

    p: np.ndarray          # (n, 2) true positions
    w: np.ndarray          # (n, k, 2) waypoints (padded)
    mask: np.ndarray       # (n, k) in range
    s_true: np.ndarray     # (n, k) true slant distances
    e_s: np.ndarray        # (n, k) instrumental errors of the honest exchanges
    h: float


def attack_random(b: AttackBatch, rng: np.random.Generator):
    """Random subset, random enlargements in [0, 30] m."""
    n, k = b.mask.shape
    frac = rng.uniform(0.1, 1.0, (n, 1))
    subset = (rng.random((n, k)) < frac) & b.mask
    enl = np.where(subset, rng.uniform(0.0, 30.0, (n, k)), 0.0)
    drop = (rng.random((n, k)) < 0.05) & b.mask
    return enl, drop


def attack_late_reply(b: AttackBatch, rng: np.random.Generator):
    """A compromised node replying late on purpose: tau in [0, 200] ns, shared or per exchange."""
    n, k = b.mask.shape
    shared = rng.random((n, 1)) < 0.6
    tau = np.where(shared, rng.uniform(0, 200e-9, (n, 1)), rng.uniform(0, 200e-9, (n, k)))
    subset = np.where(shared, True, rng.random((n, k)) < 0.7) & b.mask
    return np.where(subset, delay_to_distance(tau), 0.0), np.zeros((n, k), bool)


def attack_relay(b: AttackBatch, rng: np.random.Generator):
    """External attacker at A (ground, within 150 m of P) relaying replies with a 0-50 ns delay."""
    n, k = b.mask.shape
    rad = 150.0 * np.sqrt(rng.random(n))
    th = rng.uniform(0, 2 * np.pi, n)
    a = b.p + np.stack([rad * np.cos(th), rad * np.sin(th)], 1)
    w3 = np.concatenate([b.w, np.full(b.w.shape[:-1] + (1,), b.h)], -1)
    p3 = np.concatenate([b.p, np.zeros((n, 1))], -1)[:, None, :]
    a3 = np.concatenate([a, np.zeros((n, 1))], -1)[:, None, :]
    tau = rng.uniform(0, 50e-9, (n, 1))
    enl = relay_enlargement(w3, p3, a3, tau)
    subset = (rng.random((n, k)) < rng.uniform(0.2, 1.0, (n, 1))) & b.mask
    drop = (rng.random((n, k)) < 0.1) & b.mask
    return np.where(subset, enl, 0.0), drop


def best_response(b: AttackBatch, fake: np.ndarray, drop_unreachable: bool = True):
    """Enlarge every distance to the one consistent with ``fake`` (n, 2) where possible.

    Exchanges that would need a reduction below the honest measurement are suppressed (at most
    so many that three remain) when ``drop_unreachable``; otherwise left honest.
    """
    d_f = np.hypot(b.w[..., 0] - fake[:, None, 0], b.w[..., 1] - fake[:, None, 1])
    s_f = np.sqrt(d_f ** 2 + b.h ** 2)
    honest = b.s_true + b.e_s
    need = s_f - honest
    enl = np.where(b.mask, np.maximum(need, 0.0), 0.0)
    drop = np.zeros_like(b.mask)
    if drop_unreachable:
        bad = b.mask & (need < 0)
        # suppress the worst offenders first, keeping at least three exchanges
        keep_budget = b.mask.sum(1) - 3
        order = np.argsort(np.where(bad, need, np.inf), axis=1)     # most negative first
        rank = np.empty_like(order)
        np.put_along_axis(rank, order, np.arange(order.shape[1])[None, :].repeat(len(order), 0), 1)
        drop = bad & (rank < keep_budget[:, None])
    return enl, drop


STRATEGIES = ("random", "late-reply", "relay", "best-response", "boundary", "liar")
