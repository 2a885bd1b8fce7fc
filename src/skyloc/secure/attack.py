"""Attack campaigns against a secure-localization plan: how many attacks move an accepted position.

:func:`simulate_attacks` draws victims (uniform in Q for a localization mission; the prior
positions of a verification plan, the actual node within eps_P of its prior), places them in a
world that obeys a :class:`~skyloc.secure.threat.ThreatModel` (antenna heights up to z_max, the
drone within gamma_d / gamma_h of its planned waypoints, noise within eps_s), lets an adversary of
:mod:`skyloc.secure.adversaries` (or the optimizing one of :mod:`skyloc.secure.optimizer`)
manipulate each victim's distance-bounding exchanges, runs verifiable multilateration
(:mod:`skyloc.secure.multilateration`) and, for verification plans, the verification test of
Sec. 5.4.1, and counts

* ``rejected``: the position (or the prior) was not accepted;
* ``accepted_displaced``: accepted although the position is more than ``error_bound`` from the
  truth (or, for a verification, the node is more than eps_P + slack + error_bound from the
  position it claims): **the security property is that this is 0**;
* ``accepted_honest``: accepted and within the bound;
* for a verification, ``verified_within_m`` = eps_P + slack + error_bound, what "verified" promises
  (the node is within it of its prior), and ``verified_beyond_eps_p``: verified nodes farther than
  eps_P from their prior (verification displacements: inside the promise, beyond the prior's own
  precision), with ``max_verified_distance_from_prior_m`` (docs/decisions/ch5.md, Sec. 2);

and, beside them, the *honest* acceptance: the share of unattacked nodes accepted, and the
quantiles of their certified bounds (what error bound honest nodes need).

The pipeline per strategy is :func:`draw_victims` -> :func:`observe` -> the strategy's replies
(:func:`strategy_replies`) -> :func:`verify` -> :func:`tally`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from scipy.spatial import cKDTree

from .._validate import KeywordSettings, check_int, check_nonnegative, check_positive
from ..exceptions import ParameterError
from ..seeding import SeedLike, as_generator
from .adversaries import (
    STRATEGIES,
    AttackBatch,
    attack_late_reply,
    attack_random,
    attack_relay,
    best_response,
)
from .multilateration import SecureResult, resolve_model, verifiable_multilateration
from .optimizer import optimize_attacks
from .threat import ThreatModel, default_error_bound
from .verification import verify_priors

if TYPE_CHECKING:  # a type only: secure/ sits below planning/ (docs/architecture.md, "Layers")
    from ..planning.plan import Plan

__all__ = ["AttackSettings", "Campaign", "draw_victims", "honest_acceptance", "localization_strategies", "observe",
           "simulate_attacks", "strategy_replies", "tally", "verification_strategies", "verify"]


def localization_strategies() -> tuple[str, ...]:
    """Strategies that apply to a localization (LocalizerBee) plan."""
    return tuple(s for s in STRATEGIES if s != "liar")


def verification_strategies() -> tuple[str, ...]:
    """Strategies that apply to a verification (VerifierBee, PreciseVerifierBee) plan."""
    return STRATEGIES


@dataclass(frozen=True)
class Campaign:
    """Everything a campaign needs from the plan and the parameters (built by :func:`_campaign`)."""

    plan: Plan
    wps: np.ndarray
    tris: np.ndarray
    reach: float
    h: float
    area: tuple[float, float]
    priors: np.ndarray
    eps_p: float
    slack: float
    verification: bool
    error_bound: float
    certify: bool
    world: ThreatModel
    verifier: ThreatModel

    @property
    def verified_within(self) -> float:
        """What a verified prior promises: the node is within eps_P + slack + error_bound of it (m).

        |P_hat - P'| <= eps_P + slack (the test) and |P_hat - p| <= error_bound (the certified rule).
        """
        return self.eps_p + self.slack + self.error_bound


def _campaign(plan: Plan, eps_s, error_bound, slack, certify, model, verifier_model) -> Campaign:
    world = resolve_model(None if eps_s is None else check_nonnegative("eps_s", eps_s, "simulate_attacks"), model)
    verifier = world if verifier_model is None else verifier_model
    error_bound = default_error_bound(verifier) if error_bound is None else check_positive(
        "error_bound", error_bound, "simulate_attacks")
    verification = plan.algorithm in ("verifier-bee", "precise-verifier-bee")
    if "r" not in plan.params:
        raise ParameterError("The plan has no range r in its params: build it with skyloc secure plan.")
    r, h = float(plan.params["r"]), float(plan.altitude)
    world.check_altitude(h, "simulate_attacks")
    if certify:
        verifier.check_altitude(h, "simulate_attacks")
    wps = np.asarray(plan.waypoints, float)
    priors = np.asarray(plan.params.get("priors", np.zeros((0, 2))), float).reshape(-1, 2)
    if verification and len(priors) == 0:
        raise ParameterError("A verification plan needs its prior positions (params['priors']).")
    area = plan.params.get("area", [wps[:, 0].max(), wps[:, 1].max()])
    return Campaign(
        plan=plan, wps=wps, tris=np.asarray(plan.params.get("triangles", []), int).reshape(-1, 3),
        reach=math.sqrt(r * r - h * h), h=h, area=(float(area[0]), float(area[1])), priors=priors,
        eps_p=float(plan.params.get("eps_p", 0.0)),
        slack=error_bound if slack is None else check_nonnegative("slack", slack, "simulate_attacks"),
        verification=verification, error_bound=error_bound, certify=bool(certify), world=world, verifier=verifier)


def _random_dirs(rng, n):
    th = rng.uniform(0, 2 * np.pi, n)
    return np.stack([np.cos(th), np.sin(th)], 1)


# ============================================================================================
# Victims and what the drone measures
# ============================================================================================

def _boundary_victims(c: Campaign, n: int, rng):
    """Nodes just outside an edge of a plan triangle, the fake just inside (module docstring)."""
    wps, tris = c.wps, c.tris
    t = tris[rng.integers(0, len(tris), n)]
    e = rng.integers(0, 3, n)
    a = wps[t[np.arange(n), e]]
    b = wps[t[np.arange(n), (e + 1) % 3]]
    cc = wps[t[np.arange(n), (e + 2) % 3]]
    q = a + rng.uniform(0.05, 0.95, (n, 1)) * (b - a)
    nrm = np.stack([-(b - a)[:, 1], (b - a)[:, 0]], 1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm *= np.sign(np.sum((cc - q) * nrm, 1))[:, None]          # inward
    fake = q + rng.uniform(0.0, 0.5, (n, 1)) * nrm
    p = q - c.error_bound * rng.uniform(0.5, 4.0, (n, 1)) * nrm
    return p, fake


def draw_victims(c: Campaign, kind: str, n: int, rng: np.random.Generator
                 ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """True positions p (n, 2), claimed priors (n, 2) or None, and the fake target (n, 2) or None."""
    if c.verification:
        i = rng.integers(0, len(c.priors), n)
        claim = c.priors[i].copy()
        p = claim + (c.eps_p * np.sqrt(rng.random(n)))[:, None] * _random_dirs(rng, n)
    else:
        claim = None
        p = rng.random((n, 2)) * np.array(c.area)
    fake = None
    if kind == "boundary":
        p, fake = _boundary_victims(c, n, rng)
        if c.verification:
            claim = fake.copy()
    elif kind == "liar" or (kind == "optimizing" and c.verification):
        assert claim is not None  # both on verification plans ("liar" is not in localization_strategies())
        liar = np.ones(n, bool) if kind == "liar" else rng.random(n) < 0.5
        dist = c.verified_within * np.exp(rng.uniform(0.0, math.log(20.0), n))
        if kind == "liar":  # also liars inside the promise, beyond eps_P: the verification displacements
            dist = np.where(rng.random(n) < 0.5, rng.uniform(c.eps_p, c.verified_within, n), dist)
        p = np.where(liar[:, None], claim + dist[:, None] * _random_dirs(rng, n), p)
        fake = claim.copy()
    elif kind == "best-response":
        dist = c.error_bound * np.exp(rng.uniform(0.0, math.log(50.0), n))
        fake = p + dist[:, None] * _random_dirs(rng, n)
    return p, claim, fake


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


def observe(c: Campaign, p: np.ndarray, rng: np.random.Generator, z: np.ndarray | None = None) -> AttackBatch:
    """The exchanges of victims at ``p`` (heights ``z``, default uniform in [0, z_max]) in the world.

    A waypoint takes part when the planned ground distance is within sqrt(r^2 - h^2) (Sec. 5.4.2);
    the drone is really within gamma_d (uniform in the disc) and gamma_h (uniform) of it, and the
    honest instrumental error is uniform in [-eps_s, eps_s].
    """
    world = c.world
    n = len(p)
    z = rng.uniform(0.0, world.node_height_max, n) if z is None else np.asarray(z, float)
    idx, mask = _in_range(c.wps, p, c.reach)
    w = c.wps[idx]
    g = np.hypot(w[..., 0] - p[:, None, 0], w[..., 1] - p[:, None, 1])
    mask &= g <= c.reach
    rad = world.gamma_d * np.sqrt(rng.random(mask.shape))
    th = rng.uniform(0, 2 * np.pi, mask.shape)
    w_true = w + np.stack([rad * np.cos(th), rad * np.sin(th)], -1)
    h_true = c.h + rng.uniform(-world.gamma_h, world.gamma_h, mask.shape)
    gt = np.hypot(w_true[..., 0] - p[:, None, 0], w_true[..., 1] - p[:, None, 1])
    s_true = np.sqrt(gt * gt + (h_true - z[:, None]) ** 2)
    e_s = rng.uniform(-world.eps_s, world.eps_s, mask.shape)
    return AttackBatch(p=p, z=z, w=w, mask=mask, w_true=w_true, h_true=h_true, s_true=s_true, e_s=e_s,
                       h=c.h, model=world)


# ============================================================================================
# Verification and what counts as displaced
# ============================================================================================

def verify(c: Campaign, w: np.ndarray, replies: np.ndarray, use: np.ndarray, claim: np.ndarray | None,
           certify: bool | None = None) -> tuple[SecureResult, np.ndarray]:
    """Verifiable multilateration (and, for a verification plan, the prior test) of the replies.

    Returns the :class:`SecureResult` and the final acceptance (verified priors for a verification).
    """
    certify = c.certify if certify is None else certify
    res = verifiable_multilateration(w, replies, use, c.h, error_bound=c.error_bound, certify=certify,
                                     model=c.verifier if certify else c.world)
    if c.verification:
        if claim is None:   # never: a verification campaign draws each node's claimed prior
            raise TypeError("verify: a verification plan needs the claimed priors")
        return res, verify_priors(res.position, res.accepted, claim, c.eps_p, c.slack)
    return res, res.accepted


def _displacement(res_pos, p):
    d = np.hypot(*(res_pos - p).T)
    return np.where(np.isfinite(d), d, np.inf)


def _excess(c: Campaign, p, claim):
    """excess(rows, position): how far beyond the promise an accepted position would be (> 0: displaced)."""
    gap = None if claim is None else np.hypot(*(p - claim).T) - (c.eps_p + c.slack + c.error_bound)

    def fn(rows, pos):
        e = _displacement(pos, p[rows]) - c.error_bound
        return e if gap is None else np.maximum(e, gap[rows])
    return fn


def _optimizing(c: Campaign, b: AttackBatch, claim, fake, rng):
    def verifier(rows, w, replies, use):
        res, acc = verify(c, w, replies, use, None if claim is None else claim[rows])
        return res.position, acc, res.bound

    out = optimize_attacks(b, verifier, _excess(c, b.p, claim), rng, c.error_bound,
                           centre=None if fake is None else fake)
    return out.replies, out.drop


def strategy_replies(c: Campaign, kind: str, b: AttackBatch, claim: np.ndarray | None, fake: np.ndarray | None,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The replies (n, k) and suppressed exchanges (n, k) of strategy ``kind``."""
    n, k = b.mask.shape
    if kind == "none":
        return b.honest, np.zeros((n, k), bool)
    if kind == "random":
        return attack_random(b, rng)
    if kind == "late-reply":
        return attack_late_reply(b, rng)
    if kind == "relay":
        return attack_relay(b, rng)
    if kind == "optimizing":
        return _optimizing(c, b, claim, fake, rng)
    # best-response, boundary, liar: half reply the least they can and keep every exchange
    assert fake is not None  # draw_victims draws the fake target of these three
    return best_response(b, fake, least=rng.random(int(n)) < 0.5)  # int: numpy's stubs see shape's n as Any


def _displaced(c: Campaign, b: AttackBatch, position, claim):
    disp = _displacement(position, b.p)
    out = disp > c.error_bound
    if c.verification:
        out |= np.hypot(*(b.p - claim).T) > c.eps_p + c.slack + c.error_bound
    return out, disp


def tally(c: Campaign, b: AttackBatch, res: SecureResult, accepted: np.ndarray, claim: np.ndarray | None,
          thesis: tuple | None = None) -> dict:
    """Counts of one strategy's attacks (module docstring).

    ``thesis`` = (SecureResult, accepted) of the thesis's rules on the same replies (default:
    ``res`` is already the thesis rule's).
    """
    displaced, disp = _displaced(c, b, res.position, claim)
    t_res, t_acc = (res, accepted) if thesis is None else thesis
    t_displaced = displaced if thesis is None else _displaced(c, b, t_res.position, claim)[0]
    out = {
        "attacks": len(b.p),
        "rejected": int((~accepted).sum()),
        "accepted_displaced": int((accepted & displaced).sum()),
        "accepted_honest": int((accepted & ~displaced).sum()),
        "thesis_rule_accepted_displaced": int((t_acc & t_displaced).sum()),
        "max_accepted_displacement_m": float(disp[accepted].max()) if accepted.any() else 0.0,
    }
    if c.verification:  # the verification displacements: verified though farther than eps_P from the prior
        gap = np.hypot(*(b.p - claim).T)
        out["verified_beyond_eps_p"] = int((accepted & (gap > c.eps_p)).sum())
        out["max_verified_distance_from_prior_m"] = float(gap[accepted].max()) if accepted.any() else 0.0
    return out


def _run(c: Campaign, kind: str, n: int, rng) -> dict:
    p, claim, fake = draw_victims(c, kind, n, rng)
    attacked = kind != "none"
    # an attacker stands as high as the model allows (shortest true slants: most room to lie)
    b = observe(c, p, rng, z=np.full(n, c.world.node_height_max) if attacked else None)
    replies, drop = strategy_replies(c, kind, b, claim, fake, rng)
    use = b.mask & ~drop
    res, accepted = verify(c, b.w, replies, use, claim)
    thesis = verify(c, b.w, replies, use, claim, certify=False) if c.certify else None
    out = tally(c, b, res, accepted, claim, thesis)
    if not attacked:
        fin = res.bound[np.isfinite(res.bound)]
        out["bound_quantiles_m"] = {f"q{q}": float(np.quantile(fin, q / 100)) for q in (10, 50, 90)} if len(fin) else {}
    return out


# ============================================================================================
# The campaign
# ============================================================================================

def _split(attacks: int, strategies) -> list[tuple[str, int]]:
    counts = np.full(len(strategies), attacks // len(strategies))
    counts[: attacks % len(strategies)] += 1
    return [(s, int(k)) for s, k in zip(strategies, counts) if k > 0]


def _check_strategies(c: Campaign, strategies):
    allowed = verification_strategies() if c.verification else localization_strategies()
    strategies = tuple(strategies) if strategies else allowed
    for s in strategies:
        if s not in allowed:
            raise ParameterError(
                f"Strategy {s!r} does not apply to {c.plan.algorithm}; choose from {', '.join(allowed)}.")
    return strategies


def _honest(hon: dict, c: Campaign) -> dict:
    accepted = hon["accepted_honest"] + hon["accepted_displaced"]
    out = {"nodes": hon["attacks"], "accepted": accepted, "accepted_rate": accepted / hon["attacks"],
           "accepted_displaced": hon["accepted_displaced"],
           "certified_bound_quantiles_m": hon.get("bound_quantiles_m", {})}
    if c.verification:
        out["verified_within_m"] = c.verified_within
    return out


def honest_acceptance(plan: Plan, nodes: int = 2000, seed: SeedLike = 0, error_bound: float | None = None,
                      certify: bool = True, model: ThreatModel | None = None) -> dict:
    """Share of unattacked nodes the plan's verification accepts, and their certified-bound quantiles.

    The cost of security, beside it: nodes drawn as the victims of :func:`simulate_attacks` (heights
    uniform in [0, z_max], drone errors and noise within the model), replies honest.

    Returns
    -------
    dict with ``nodes``, ``accepted``, ``accepted_rate``, ``accepted_displaced`` (0 when the world obeys
    the model), ``certified_bound_quantiles_m`` (q10, q50, q90), ``error_bound_m``.
    """
    nodes = check_int("nodes", nodes, "honest_acceptance", 1)
    c = _campaign(plan, None, error_bound, None, certify, model, None)
    return {**_honest(_run(c, "none", nodes, as_generator(seed)), c), "error_bound_m": c.error_bound}


def _summary(c: Campaign, strategies, by: dict, hon: dict) -> dict:
    keys: tuple[str, ...] = ("attacks", "rejected", "accepted_displaced", "accepted_honest",
                             "thesis_rule_accepted_displaced")
    keys += ("verified_beyond_eps_p",) if c.verification else ()
    out: dict[str, Any] = {k: int(sum(v[k] for v in by.values())) for k in keys}
    out["max_accepted_displacement_m"] = max((v["max_accepted_displacement_m"] for v in by.values()), default=0.0)
    out.update({
        "planner": c.plan.algorithm,
        "rule": "certified" if c.certify else "thesis",
        "error_bound_m": c.error_bound,
        "eps_s": c.world.eps_s,
        "certify": c.certify,
        "strategies": list(strategies),
        "by_strategy": by,
        "honest": _honest(hon, c),
        "assumptions": c.world.assumptions(),
    })
    if c.verifier != c.world:
        out["verifier_assumptions"] = c.verifier.assumptions()
    if c.verification:
        out.update({"eps_p": c.eps_p, "slack_m": c.slack, "verified_within_m": c.verified_within,
                    "max_verified_distance_from_prior_m": max(
                        (v["max_verified_distance_from_prior_m"] for v in by.values()), default=0.0)})
    return out


@dataclass(frozen=True)
class AttackSettings(KeywordSettings):
    """An attack campaign's settings: what :func:`simulate_attacks` takes besides the plan.

    One object instead of ten keywords (issue 22); :func:`simulate_attacks` still takes them as
    keywords (applied over the object) for one release. Each attribute is the parameter of the same
    name of :func:`simulate_attacks`.

    Examples
    --------
    >>> AttackSettings(attacks=200).with_keywords({"seed": 3})
    AttackSettings(attacks=200, seed=3, eps_s=None, error_bound=None, strategies=None, slack=None, certify=True, \
honest=None, model=None, verifier_model=None)
    """

    _where: ClassVar[str] = "simulate_attacks"

    attacks: int = 10_000
    seed: SeedLike = 0
    eps_s: float | None = None
    error_bound: float | None = None
    strategies: tuple[str, ...] | None = None
    slack: float | None = None
    certify: bool = True
    honest: int | None = None
    model: ThreatModel | None = None
    verifier_model: ThreatModel | None = None


def simulate_attacks(plan: Plan, settings: AttackSettings | int | None = None, **keywords: Any) -> dict:
    """Run ``attacks`` attacks against ``plan`` and count the outcomes (module docstring).

    Each attack manipulates a victim's distance-bounding replies under the threat model of
    Sec. 5.3 (:mod:`skyloc.secure.threat`), then verifiable multilateration
    (:func:`~skyloc.secure.multilateration.verifiable_multilateration`, Secs. 5.3-5.4) and, for a
    verification plan, the verification test of Sec. 5.4.1 decide. The security property is
    ``accepted_displaced == 0``.

    Parameters
    ----------
    plan : Plan
        A LocalizerBee, VerifierBee or PreciseVerifierBee plan (``params`` holds r, triangles,
        and the priors and eps_P for verification plans).
    settings : AttackSettings, optional
        The settings below in one object; keywords of the same names are applied over it (the
        earlier signature, kept for one release; an int here is ``attacks``, as it was).
    attacks : int, default 10000
        Number of attacks (>= 1), spread evenly over ``strategies``.
    seed : int, numpy.random.Generator or None, default 0
        Randomness of the victims, the world and the adversaries.
    eps_s : float, optional
        Instrumental slant precision (m); default the model's.
    error_bound : float, optional
        Displacement (m) tolerated on an accepted position (default
        :func:`~skyloc.secure.threat.default_error_bound` of the verifier's model).
    strategies : tuple of str, optional
        Subset of :data:`skyloc.secure.adversaries.STRATEGIES` (default: all that apply).
    slack : float, optional
        Verification tolerance beyond eps_P (m); default ``error_bound``.
    certify : bool, default True
        The certified rule (``False``: the thesis's rules only).
    honest : int, optional
        Number of honest nodes localized to measure the honest acceptance (default
        ``min(attacks, 10000)``).
    model : ThreatModel, optional
        The threat model the world obeys (default :data:`~skyloc.secure.threat.FIELD`).
    verifier_model : ThreatModel, optional
        The one the verifier assumes (default ``model``; give
        :data:`~skyloc.secure.threat.THESIS` to attack the thesis's setting in a field world).

    Returns
    -------
    dict
        ``attacks``, ``rejected``, ``accepted_displaced``, ``accepted_honest``,
        ``by_strategy``, ``honest`` (acceptance and certified-bound quantiles),
        ``thesis_rule_accepted_displaced`` (what the thesis's rules alone would have accepted
        though displaced, on the same replies), ``assumptions`` and the parameters used.

    Raises
    ------
    ParameterError
        Bad counts or bounds, a strategy that does not apply, a plan without its parameters.

    Examples
    --------
    >>> from skyloc import Area, plan_localizer_bee
    >>> plan = plan_localizer_bee(Area(200, 200), r=100, h=30)
    >>> out = simulate_attacks(plan, attacks=60, seed=0, honest=30)
    >>> out["attacks"], out["accepted_displaced"], out["rejected"] + out["accepted_honest"]
    (60, 0, 60)
    >>> round(out["honest"]["accepted_rate"], 2)
    0.83
    """
    if isinstance(settings, (int, np.integer)) and not isinstance(settings, bool):  # the earlier positional attacks
        keywords = {"attacks": int(settings), **keywords}
        settings = None
    if settings is not None and not isinstance(settings, AttackSettings):
        raise TypeError(f"simulate_attacks(): settings must be an AttackSettings (or keywords); got {settings!r}")
    o = (settings or AttackSettings()).with_keywords(keywords)
    attacks = check_int("attacks", o.attacks, "simulate_attacks", 1)
    c = _campaign(plan, o.eps_s, o.error_bound, o.slack, o.certify, o.model, o.verifier_model)
    strategies = _check_strategies(c, o.strategies)
    rng = as_generator(o.seed)
    by = {kind: _run(c, kind, n, rng) for kind, n in _split(attacks, strategies)}
    n_h = min(attacks, 10_000) if o.honest is None else check_int("honest", o.honest, "simulate_attacks", 1)
    return _summary(c, strategies, by, _run(c, "none", n_h, rng))
