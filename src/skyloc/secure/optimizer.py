"""The optimizing adversary: a best response within the threat model, found by search.

For a victim (true position p, antenna height z, the drone's true positions), the adversary chooses
a *claim* c (where it wants to appear) and a *shrink* t >= 0, and replies

    s'_i = max(sqrt(|w_i - c|^2 + h^2) - t, s_min_i),   s_min_i = s_true_i - eps_s - delta_r,

that is, the slant a ground node at c would read, lowered by t (to shrink the verifier's feasible
region) and never below what distance bounding lets through; in the ``drop`` variant it also
suppresses the exchanges that would need a reduction (while three remain). It maximizes the
*excess* displacement of an accepted position (for a localization, |P_hat - p| - error_bound; for a
verification, also how far the node is from the prior it claims beyond eps_P + slack +
error_bound) subject to acceptance, by

1. multi-start: claims on rings around the victim (or around the prior it claims), 8 directions x
   7 radii from 0.6 to 25 error bounds, both variants, t = 0;
2. a pattern search from the best start of each attack: 8 claim moves and 2 shrink moves per
   step, halving the step when nothing improves (10 steps).

Everything is vectorized over the attacks: every candidate of every attack goes through the
verifier in one batched call. Rejected candidates are ranked by their certified bound, so the
search climbs toward acceptance when no start is accepted. :func:`optimize_one_reference` solves
the same problem for one attack with ``scipy.optimize`` (COBYLA, constrained, multi-start), which
the tests use to show the batched search is at least as strong.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .adversaries import AttackBatch, claim_slants

__all__ = ["AttackOutcome", "Verifier", "optimize_attacks", "optimize_one_reference", "replies_for_claim"]

#: verifier(rows (N,), w (N, k, 2), replies (N, k), use (N, k)) -> (position (N, 2), accepted (N,),
#: bound (N,)); ``rows`` are the attacks (indices into the batch) the N evaluations belong to.
Verifier = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: ``excess_fn(rows, positions) -> (N,)``: the excess displacement (m) of attack ``rows`` placed at ``positions``.
ExcessFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

_DIRECTIONS = 8
_RADII = (0.6, 1.2, 2.0, 3.5, 6.0, 12.0, 25.0)
_STEPS = 10


@dataclass
class AttackOutcome:
    """The adversary's best attack per victim: claim, shrink, drop variant, replies and verdict."""

    claim: np.ndarray        # (n, 2)
    shrink: np.ndarray       # (n,)
    drop_variant: np.ndarray  # (n,) bool
    replies: np.ndarray      # (n, k)
    drop: np.ndarray         # (n, k)
    position: np.ndarray     # (n, 2)
    accepted: np.ndarray     # (n,)
    excess: np.ndarray       # (n,) excess displacement (<= 0: not displaced)
    evaluations: int


def replies_for_claim(b: AttackBatch, claim: np.ndarray, shrink: np.ndarray, drop_variant: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Replies and suppressed exchanges of the claim/shrink/variant attack (module docstring)."""
    n, k = b.mask.shape
    want = claim_slants(b.w, claim, b.h) - shrink[:, None]
    need = want - b.s_min
    replies = b.clip(want)
    bad = b.mask & (need < -1e-9) & drop_variant[:, None]
    keep_budget = b.mask.sum(1) - 3
    order = np.argsort(np.where(bad, need, np.inf), axis=1)
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.broadcast_to(np.arange(k), (n, k)).copy(), 1)
    return replies, bad & (rank < keep_budget[:, None])


def _score(accepted, excess, bound):
    """Lexicographic: accepted first, then excess; rejected ranked by a smaller certified bound."""
    return np.where(accepted, 1e7 + excess, -np.minimum(np.nan_to_num(bound, nan=1e6, posinf=1e6), 1e6))


def _evaluate(b: AttackBatch, verify: Verifier, excess_fn, claim, shrink, variant):
    """Evaluate M candidates per attack: claim (n, M, 2), shrink (n, M), variant (n, M)."""
    n, M = shrink.shape
    rep = np.repeat(np.arange(n), M)
    bb = b.take(rep)
    replies, drop = replies_for_claim(bb, claim.reshape(-1, 2), shrink.ravel(), variant.ravel())
    pos, acc, bound = verify(rep, bb.w, replies, bb.mask & ~drop)
    exc = excess_fn(rep, pos)
    return (_score(acc, exc, bound).reshape(n, M), acc.reshape(n, M), exc.reshape(n, M))


def optimize_attacks(b: AttackBatch, verify: Verifier, excess_fn: ExcessFn, rng: np.random.Generator,
                     error_bound: float, centre: np.ndarray | None = None) -> AttackOutcome:
    """Best response of every attack in ``b`` (module docstring).

    Parameters
    ----------
    b : the victims.
    verify : the acceptance rule under attack (campaign's verifier, verification test included).
    excess_fn : ``excess_fn(rows, position) -> (N,)`` excess displacement of attack ``rows`` placed at
        ``position`` (> 0: displaced beyond what the rule promises).
    rng : directions of the starts.
    error_bound : scale of the search (m).
    centre : (n, 2) centre of the starting rings (default the true positions).

    Returns
    -------
    AttackOutcome
    """
    n = len(b.p)
    centre = b.p if centre is None else np.asarray(centre, float)
    th = rng.uniform(0, 2 * np.pi, (n, 1)) + np.arange(_DIRECTIONS)[None, :] * (2 * np.pi / _DIRECTIONS)
    rad = error_bound * np.asarray(_RADII)
    off = rad[None, None, :, None] * np.stack([np.cos(th), np.sin(th)], -1)[:, :, None, :]   # (n, D, R, 2)
    starts = (centre[:, None, None, :] + off).reshape(n, -1, 2)
    starts = np.concatenate([b.p[:, None, :], centre[:, None, :], starts], axis=1)
    S = starts.shape[1]
    claim = np.concatenate([starts, starts], axis=1)
    variant = np.concatenate([np.zeros((n, S), bool), np.ones((n, S), bool)], axis=1)
    shrink = np.zeros(variant.shape)
    score, acc, exc = _evaluate(b, verify, excess_fn, claim, shrink, variant)
    evals = score.shape[1]
    j = np.argmax(score, 1)
    r = np.arange(n)
    best_c, best_t, best_v = claim[r, j].copy(), shrink[r, j].copy(), variant[r, j].copy()
    best_s = score[r, j].copy()
    sigma = np.full(n, 0.5 * error_bound)
    sigma_t = np.full(n, 0.5 * (b.model.eps_s + b.model.distance_reduction) + 0.25)
    ang = np.arange(_DIRECTIONS) * (2 * np.pi / _DIRECTIONS)
    unit = np.stack([np.cos(ang), np.sin(ang)], 1)
    for _ in range(_STEPS):
        cc = np.concatenate([best_c[:, None, :] + sigma[:, None, None] * unit[None],
                             best_c[:, None, :], best_c[:, None, :]], axis=1)
        tt = np.concatenate([np.repeat(best_t[:, None], _DIRECTIONS, 1),
                             (best_t + sigma_t)[:, None], np.maximum(best_t - sigma_t, 0.0)[:, None]], axis=1)
        vv = np.repeat(best_v[:, None], cc.shape[1], 1)
        sc, _, _ = _evaluate(b, verify, excess_fn, cc, tt, vv)
        evals += sc.shape[1]
        jj = np.argmax(sc, 1)
        imp = sc[r, jj] > best_s + 1e-12
        best_c[imp], best_t[imp], best_s[imp] = cc[r, jj][imp], tt[r, jj][imp], sc[r, jj][imp]
        sigma = np.where(imp, sigma, 0.5 * sigma)
        sigma_t = np.where(imp, sigma_t, 0.5 * sigma_t)
    replies, drop = replies_for_claim(b, best_c, best_t, best_v)
    pos, acc, _ = verify(np.arange(n), b.w, replies, b.mask & ~drop)
    exc = excess_fn(np.arange(n), pos)
    return AttackOutcome(claim=best_c, shrink=best_t, drop_variant=best_v, replies=replies, drop=drop,
                         position=pos, accepted=acc, excess=np.where(acc, exc, -np.inf), evaluations=evals + 1)


def optimize_one_reference(b: AttackBatch, verify: Verifier, excess_fn: ExcessFn, error_bound: float,
                           centre: np.ndarray | None = None, starts: int = 16, seed: int = 0) -> float:
    """Best excess displacement of an accepted position for the single attack ``b`` (n = 1).

    By ``scipy.optimize.minimize`` (COBYLA) over (claim, shrink): maximize the displacement of
    the reported position subject to acceptance, from ``starts`` random starts and both variants.

    Slow and independent of :func:`optimize_attacks` (scipy's search, a smooth merit); the tests
    check that the batched search finds at least as much. Returns -inf when nothing is accepted.
    """
    from scipy.optimize import minimize

    rng = np.random.default_rng(seed)
    c0 = b.p[0] if centre is None else np.asarray(centre, float).reshape(2)
    best = -np.inf

    def run(x, variant):
        rep, drop = replies_for_claim(b, np.asarray(x[:2], float)[None], np.array([max(x[2], 0.0)]),
                                      np.array([variant]))
        pos, acc, bound = verify(np.array([0]), b.w, rep, b.mask & ~drop)
        return pos, bool(acc[0]), float(bound[0])

    for _ in range(starts):
        rr = error_bound * np.exp(rng.uniform(np.log(0.3), np.log(25.0)))
        a = rng.uniform(0, 2 * np.pi)
        x0 = np.array([c0[0] + rr * np.cos(a), c0[1] + rr * np.sin(a), 0.0])
        for variant in (False, True):
            def merit(x, variant=variant):
                pos, acc, bound = run(x, variant)
                e = float(excess_fn(np.array([0]), pos)[0]) if np.all(np.isfinite(pos)) else -1e3
                return -(e if acc else e - 10.0 * min(bound if np.isfinite(bound) else 1e3, 1e3))

            res = minimize(merit, x0, method="COBYLA", options={"rhobeg": error_bound, "maxiter": 300})
            for x in (res.x, x0):
                pos, acc, _ = run(x, variant)
                if acc and np.all(np.isfinite(pos)):
                    best = max(best, float(excess_fn(np.array([0]), pos)[0]))
    return best
