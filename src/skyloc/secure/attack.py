"""Attack campaigns against a secure-localization plan: how many attacks move an accepted position.

:func:`simulate_attacks` draws victims (uniform in Q for a localization mission; the prior
positions of a verification plan, the actual node within eps_P of its prior), lets an adversary
of :mod:`skyloc.secure.adversaries` manipulate each victim's distance-bounding exchanges, runs
verifiable multilateration (:mod:`skyloc.secure.multilateration`) and, for verification plans,
the verification test of Sec. 5.4.1, and counts

* ``rejected``: the position (or the prior) was not accepted;
* ``accepted_displaced``: accepted although the estimate is more than ``error_bound`` from the
  truth (or, for a verification, the node is more than eps_P + slack + error_bound from the
  position it claims): **the security property is that this is 0**;
* ``accepted_honest``: accepted and within the bound.

Everything is vectorized over the attacks: 10^4 attacks take about a second.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from .._validate import check_int, check_nonnegative, check_positive
from ..exceptions import ParameterError
from ..planning.plan import Plan
from ..seeding import SeedLike, as_generator
from .adversaries import (
    STRATEGIES,
    AttackBatch,
    attack_late_reply,
    attack_random,
    attack_relay,
    best_response,
)
from .multilateration import ACCEPTED, REJ_UNCERTIFIED, verifiable_multilateration
from .verification import verify_priors

__all__ = ["localization_strategies", "simulate_attacks", "verification_strategies"]


def localization_strategies() -> tuple[str, ...]:
    return tuple(s for s in STRATEGIES if s != "liar")


def verification_strategies() -> tuple[str, ...]:
    return STRATEGIES


def _in_range(wps: np.ndarray, p: np.ndarray, reach: float):
    tree = cKDTree(wps)
    lists = tree.query_ball_point(p, reach)
    k = max(3, max((len(x) for x in lists), default=0))
    idx = np.zeros((len(p), k), int)
    mask = np.zeros((len(p), k), bool)
    for i, lst in enumerate(lists):
        idx[i, :len(lst)] = lst
        mask[i, :len(lst)] = True
    return idx, mask


def _random_dirs(rng, n):
    th = rng.uniform(0, 2 * np.pi, n)
    return np.stack([np.cos(th), np.sin(th)], 1)


def simulate_attacks(plan: Plan, attacks: int = 10_000, seed: SeedLike = 0, eps_s: float = 0.10,
                     error_bound: float = 1.0, strategies: tuple[str, ...] | None = None,
                     slack: float | None = None, certify: bool = True, honest: int | None = None) -> dict:
    """Run ``attacks`` attacks against ``plan`` and count the outcomes (module docstring).

    Parameters
    ----------
    plan : a LocalizerBee, VerifierBee or PreciseVerifierBee plan (``params`` holds r, triangles,
        and the priors and eps_P for verification plans).
    attacks : number of attacks, spread evenly over ``strategies``.
    eps_s : instrumental slant precision (errors uniform in [-eps_s, eps_s]).
    error_bound : displacement (m) tolerated on an accepted position.
    strategies : subset of :data:`skyloc.secure.adversaries.STRATEGIES` (default: all that apply).
    slack : verification tolerance beyond eps_P (default ``error_bound``).
    certify : use the certified-bound rule (``False``: the thesis's rules only).
    honest : number of honest nodes localized to measure the honest acceptance rate (default
        ``min(attacks, 10000)``).

    Returns
    -------
    dict with ``attacks``, ``rejected``, ``accepted_displaced``, ``accepted_honest``,
    ``by_strategy``, ``honest`` (rate), ``thesis_rule_accepted_displaced`` (what the thesis's rules
    alone would have accepted though displaced) and the parameters used.
    """
    attacks = check_int("attacks", attacks, "simulate_attacks", 1)
    eps_s = check_nonnegative("eps_s", eps_s, "simulate_attacks")
    error_bound = check_positive("error_bound", error_bound, "simulate_attacks")
    rng = as_generator(seed)
    verification = plan.algorithm in ("verifier-bee", "precise-verifier-bee")
    allowed = verification_strategies() if verification else localization_strategies()
    strategies = tuple(strategies) if strategies else allowed
    for s in strategies:
        if s not in allowed:
            raise ParameterError(f"Strategy {s!r} does not apply to {plan.algorithm}; choose from {', '.join(allowed)}.")
    if "r" not in plan.params:
        raise ParameterError("The plan has no range r in its params: build it with skyloc secure plan.")
    r, h = float(plan.params["r"]), float(plan.altitude)
    reach = math.sqrt(r * r - h * h)
    wps = np.asarray(plan.waypoints, float)
    tris = np.asarray(plan.params.get("triangles", []), int).reshape(-1, 3)
    eps_p = float(plan.params.get("eps_p", 0.0))
    slack = error_bound if slack is None else check_nonnegative("slack", slack, "simulate_attacks")
    priors = np.asarray(plan.params.get("priors", np.zeros((0, 2))), float).reshape(-1, 2)
    if verification and len(priors) == 0:
        raise ParameterError("A verification plan needs its prior positions (params['priors']).")

    def victims(n):
        if verification:
            i = rng.integers(0, len(priors), n)
            claim = priors[i]
            rad = eps_p * np.sqrt(rng.random(n))
            return claim + rad[:, None] * _random_dirs(rng, n), claim.copy()
        qx, qy = plan.params.get("area", [wps[:, 0].max(), wps[:, 1].max()])
        return rng.random((n, 2)) * np.array([qx, qy]), None

    def run(kind: str, n: int) -> dict:
        p, claim = victims(n)
        fake = None
        if kind == "boundary":
            t = tris[rng.integers(0, len(tris), n)]
            e = rng.integers(0, 3, n)
            a = wps[t[np.arange(n), e]]
            b = wps[t[np.arange(n), (e + 1) % 3]]
            c = wps[t[np.arange(n), (e + 2) % 3]]
            q = a + rng.uniform(0.05, 0.95, (n, 1)) * (b - a)
            nrm = np.stack([-(b - a)[:, 1], (b - a)[:, 0]], 1)
            nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
            nrm *= np.sign(np.sum((c - q) * nrm, 1))[:, None]          # inward
            fake = q + rng.uniform(0.0, 0.5, (n, 1)) * nrm
            p = q - error_bound * rng.uniform(0.5, 4.0, (n, 1)) * nrm
            if verification:
                claim = fake.copy()
        elif kind == "liar":
            dist = (eps_p + slack + error_bound) * np.exp(rng.uniform(0.0, math.log(20.0), n))
            p = claim + dist[:, None] * _random_dirs(rng, n)
            fake = claim.copy()
        elif kind == "best-response":
            dist = error_bound * np.exp(rng.uniform(0.0, math.log(50.0), n))
            fake = p + dist[:, None] * _random_dirs(rng, n)
        idx, mask = _in_range(wps, p, reach)
        w = wps[idx]
        g = np.hypot(w[..., 0] - p[:, None, 0], w[..., 1] - p[:, None, 1])
        mask &= g <= reach
        s_true = np.sqrt(g ** 2 + h * h)
        e_s = rng.uniform(-eps_s, eps_s, mask.shape)
        batch = AttackBatch(p=p, w=w, mask=mask, s_true=s_true, e_s=e_s, h=h)
        if kind == "none":
            enl, drop = np.zeros(mask.shape), np.zeros(mask.shape, bool)
        elif kind == "random":
            enl, drop = attack_random(batch, rng)
        elif kind == "late-reply":
            enl, drop = attack_late_reply(batch, rng)
        elif kind == "relay":
            enl, drop = attack_relay(batch, rng)
        else:
            # Half of these adversaries are the strongest the threat model allows: they also pick the
            # instrumental error of every exchange within [-eps_s, eps_s] (the only reduction
            # distance bounding leaves) and keep every exchange, so each measured distance is
            # max(distance to F, true - eps_s) clipped above by enlargement (found in review).
            strong = rng.random(n) < 0.5
            s_f = np.sqrt(np.hypot(w[..., 0] - fake[:, None, 0], w[..., 1] - fake[:, None, 1]) ** 2 + h * h)
            e_s = np.where(strong[:, None], np.clip(s_f - s_true, -eps_s, eps_s), e_s)
            batch = AttackBatch(p=p, w=w, mask=mask, s_true=s_true, e_s=e_s, h=h)
            enl, drop = best_response(batch, fake)
            drop &= ~strong[:, None]
        meas = s_true + e_s + np.maximum(enl, 0.0)      # distance bounding: never below s_true - eps_s
        use = mask & ~drop
        res = verifiable_multilateration(w, meas, use, h, eps_s, error_bound, certify=certify)
        disp = np.hypot(*(res.position - p).T)
        disp = np.where(np.isfinite(disp), disp, np.inf)
        thesis_acc = (res.reason == ACCEPTED) | (res.reason == REJ_UNCERTIFIED)
        if verification:
            ver = verify_priors(res.position, res.accepted, claim, eps_p, slack)
            ver_thesis = verify_priors(res.position, thesis_acc, claim, eps_p, slack)
            claim_gap = np.hypot(*(p - claim).T)
            displaced = (disp > error_bound) | (claim_gap > eps_p + slack + error_bound)
            accepted, thesis_acc = ver, ver_thesis
        else:
            displaced = disp > error_bound
            accepted = res.accepted
        return {
            "attacks": int(n),
            "rejected": int((~accepted).sum()),
            "accepted_displaced": int((accepted & displaced).sum()),
            "accepted_honest": int((accepted & ~displaced).sum()),
            "thesis_rule_accepted_displaced": int((thesis_acc & displaced).sum()),
            "max_accepted_displacement_m": float(disp[res.accepted].max()) if res.accepted.any() else 0.0,
        }

    counts = np.full(len(strategies), attacks // len(strategies))
    counts[: attacks % len(strategies)] += 1
    by = {}
    for kind, n in zip(strategies, counts):
        if n > 0:
            by[kind] = run(kind, int(n))
    n_h = min(attacks, 10_000) if honest is None else check_int("honest", honest, "simulate_attacks", 1)
    hon = run("none", n_h)
    keys = ("attacks", "rejected", "accepted_displaced", "accepted_honest", "thesis_rule_accepted_displaced")
    out = {k: int(sum(v[k] for v in by.values())) for k in keys}
    out["max_accepted_displacement_m"] = max((v["max_accepted_displacement_m"] for v in by.values()), default=0.0)
    out.update({
        "planner": plan.algorithm,
        "error_bound_m": error_bound,
        "eps_s": eps_s,
        "certify": certify,
        "strategies": list(strategies),
        "by_strategy": by,
        "honest": {"nodes": hon["attacks"], "accepted": hon["accepted_honest"] + hon["accepted_displaced"],
                   "accepted_rate": (hon["accepted_honest"] + hon["accepted_displaced"]) / hon["attacks"],
                   "accepted_displaced": hon["accepted_displaced"]},
    })
    if verification:
        out.update({"eps_p": eps_p, "slack_m": slack})
    return out
