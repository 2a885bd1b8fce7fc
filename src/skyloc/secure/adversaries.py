"""Adversaries that try to move a node's securely computed position (threat model of Sec. 5.3).

The threat model is :mod:`skyloc.secure.threat`.

Every strategy acts on a batch of attacks at once. An attack sees one victim node (true ground
position p, antenna height z), the waypoints in range of it (padded arrays, ``mask``), where the
drone really was at each exchange, the true slant distances and the honest instrumental errors,
and returns

* ``replies`` (n, k): the measured slant distances it produces, never below
  ``s_min = s_true - eps_s - delta_r`` (:meth:`AttackBatch.clip`: distance bounding lets it choose
  its noise and a PHY-level gain of at most delta_r, nothing more; any enlargement is possible), and
* ``drop`` (n, k) bool: exchanges the adversary suppresses (a compromised node not answering, an
  external attacker jamming).

The adversaries are deliberately strong: they know the honest instrumental errors, the drone's
position errors, the whole plan and the acceptance rule.

=================  ============================================================================
``random``         a random subset of the distances enlarged by random amounts (0-30 m).
``late-reply``     a compromised node delaying its replies (0-200 ns: up to 30 m), by one delay
                   for all exchanges or one per exchange.
``relay``          an external attacker on the ground near the node relaying (replaying) the node's
                   replies with a processing delay, for a random subset of the exchanges.
``best-response``  pushes the estimate toward a fake position F (random direction, 1-50 x the
                   error bound away): every distance is enlarged to the one consistent with F
                   where that is an enlargement; half of the attacks suppress the exchanges that
                   would need a reduction (while three remain), the other half reply the least
                   they can there (max(distance to F, s_min)).
``boundary``       best response for a node placed just outside an edge of one of the plan's
                   verifiable triangles toward a point just inside it: exploits the instrumental
                   tolerance, the case where the thesis's rule alone is weakest.
``liar``           (verification missions) a node that moved away from its prior position P' and
                   best-responds toward F = P'.
``optimizing``     the strongest: a best response *found by search* within the model
                   (:mod:`skyloc.secure.optimizer`): the claim and the replies maximizing the
                   displacement of an accepted position.
=================  ============================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .bounding import delay_to_distance, relay_enlargement
from .threat import ThreatModel

__all__ = [
    "STRATEGIES",
    "AttackBatch",
    "attack_late_reply",
    "attack_random",
    "attack_relay",
    "best_response",
    "claim_slants",
]


@dataclass
class AttackBatch:
    """What the adversary sees for n attacks with up to k waypoints each.

    p : (n, 2) true ground positions; z : (n,) antenna heights.
    w : (n, k, 2) waypoints as planned (what the verifier uses); mask : (n, k) in range.
    w_true : (n, k, 2), h_true : (n, k) where the drone really was (within gamma_d, gamma_h).
    s_true : (n, k) true slant distances |W~_i - P|; e_s : (n, k) honest instrumental errors.
    h : planned altitude; model : the threat model the world obeys.
    """

    p: np.ndarray
    z: np.ndarray
    w: np.ndarray
    mask: np.ndarray
    w_true: np.ndarray
    h_true: np.ndarray
    s_true: np.ndarray
    e_s: np.ndarray
    h: float
    model: ThreatModel

    @property
    def honest(self) -> np.ndarray:
        """The honest measurements s_true + e_s."""
        return self.s_true + self.e_s

    @property
    def s_min(self) -> np.ndarray:
        """The least reply the adversary can produce: s_true - eps_s - delta_r."""
        return self.s_true - self.model.eps_s - self.model.distance_reduction

    def clip(self, replies: ArrayLike) -> np.ndarray:
        """Replies as distance bounding lets them through: never below :attr:`s_min`."""
        return np.maximum(np.asarray(replies, float), self.s_min)

    def take(self, rows: np.ndarray) -> AttackBatch:
        """The sub-batch of the given attack rows (index array or boolean mask)."""
        return AttackBatch(p=self.p[rows], z=self.z[rows], w=self.w[rows], mask=self.mask[rows],
                           w_true=self.w_true[rows], h_true=self.h_true[rows], s_true=self.s_true[rows],
                           e_s=self.e_s[rows], h=self.h, model=self.model)


def claim_slants(w: np.ndarray, claim: np.ndarray, h: float) -> np.ndarray:
    """Slant distances a ground node at ``claim`` (n, 2) would read from waypoints ``w`` (n, k, 2) at h."""
    d = np.hypot(w[..., 0] - claim[:, None, 0], w[..., 1] - claim[:, None, 1])
    return np.sqrt(d * d + h * h)


def attack_random(b: AttackBatch, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random subset, random enlargements in [0, 30] m."""
    n, k = b.mask.shape
    frac = rng.uniform(0.1, 1.0, (n, 1))
    subset = (rng.random((n, k)) < frac) & b.mask
    enl = np.where(subset, rng.uniform(0.0, 30.0, (n, k)), 0.0)
    drop = (rng.random((n, k)) < 0.05) & b.mask
    return b.clip(b.honest + enl), drop


def attack_late_reply(b: AttackBatch, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A compromised node replying late on purpose: tau in [0, 200] ns, shared or per exchange."""
    n, k = b.mask.shape
    shared = rng.random((n, 1)) < 0.6
    tau = np.where(shared, rng.uniform(0, 200e-9, (n, 1)), rng.uniform(0, 200e-9, (n, k)))
    subset = np.where(shared, True, rng.random((n, k)) < 0.7) & b.mask
    return b.clip(b.honest + np.where(subset, delay_to_distance(tau), 0.0)), np.zeros((n, k), bool)


def attack_relay(b: AttackBatch, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """External attacker at A (ground, within 150 m of P) relaying replies with a 0-50 ns delay."""
    n, k = b.mask.shape
    rad = 150.0 * np.sqrt(rng.random(n))
    th = rng.uniform(0, 2 * np.pi, n)
    a = b.p + np.stack([rad * np.cos(th), rad * np.sin(th)], 1)
    w3 = np.concatenate([b.w_true, b.h_true[..., None]], -1)
    p3 = np.concatenate([b.p, b.z[:, None]], -1)[:, None, :]
    a3 = np.concatenate([a, np.zeros((n, 1))], -1)[:, None, :]
    tau = rng.uniform(0, 50e-9, (n, 1))
    enl = relay_enlargement(w3, p3, a3, tau)
    subset = (rng.random((n, k)) < rng.uniform(0.2, 1.0, (n, 1))) & b.mask
    drop = (rng.random((n, k)) < 0.1) & b.mask
    return b.clip(b.honest + np.where(subset, enl, 0.0)), drop


def best_response(b: AttackBatch, fake: np.ndarray, least: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Replies consistent with a ground node at ``fake`` (n, 2) where distance bounding allows.

    ``least`` (n,) bool selects the attacks that reply the least they can where the fake would need
    a reduction (max(distance to F, s_min), every exchange kept: the strongest, since they also
    choose their noise); the others reply honestly there and suppress those exchanges (the worst
    offenders first, keeping at least three).
    """
    n, k = b.mask.shape
    least = np.zeros(n, bool) if least is None else np.asarray(least, bool)
    s_f = claim_slants(b.w, fake, b.h)
    need = s_f - b.honest
    replies = np.where(least[:, None], b.clip(s_f), np.maximum(s_f, b.honest))
    bad = b.mask & (need < 0) & ~least[:, None]
    keep_budget = b.mask.sum(1) - 3
    order = np.argsort(np.where(bad, need, np.inf), axis=1)          # most negative first
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.broadcast_to(np.arange(k), (n, k)).copy(), 1)
    drop = bad & (rank < keep_budget[:, None])
    return b.clip(replies), drop


STRATEGIES = ("random", "late-reply", "relay", "best-response", "boundary", "liar", "optimizing")
