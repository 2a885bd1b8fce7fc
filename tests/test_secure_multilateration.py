"""Verifiable multilateration: the certified bound is exact under the threat model (brute force over
the 3-D geometry), the centre is optimal (Nelder-Mead), the batched rules match the per-node
reference, the elevated-node reproducer of issue 10 is rejected, and noise-free thesis security."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from skyloc.exceptions import ParameterError
from skyloc.secure.multilateration import (
    ACCEPTED,
    REJ_OUTSIDE,
    REJ_TRILATERATION,
    certified_bound,
    certified_bound_reference,
    region_centre,
    verifiable_multilateration,
    verifiable_multilateration_reference,
)
from skyloc.secure.threat import FIELD, THESIS, ground_radius, threat_model

H, EPS = 30.0, 0.1


def _random_case(n, k, seed, eps=EPS, spread=60.0, model=THESIS):
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2)) * 100
    w = p[:, None, :] + rng.normal(0, spread, (n, k, 2))
    z = rng.uniform(0, model.node_height_max, (n, 1))
    off = model.gamma_d * np.sqrt(rng.random((n, k)))[..., None] * np.stack(
        [np.cos(a := rng.uniform(0, 2 * np.pi, (n, k))), np.sin(a)], -1)
    g = np.hypot(*(w + off - p[:, None]).transpose(2, 0, 1))
    hz = H + rng.uniform(-model.gamma_h, model.gamma_h, (n, k)) - z
    s = np.sqrt(g ** 2 + hz ** 2) + rng.uniform(-eps, eps, (n, k))
    mask = rng.random((n, k)) < 0.85
    return p, w, s, mask


# --------------------------------------------------------------------------------------------
# The issue-10 reproducer
# --------------------------------------------------------------------------------------------

def _reproducer():
    """Three waypoints 25 m around the origin (90, 210, 330 deg) at h = 30 m; the device is really at
    (3, 0) with its antenna 2 m up and claims (0, 0): reply max(ground-node slant at (0, 0), true - eps_s)."""
    ang = np.radians([90.0, 210.0, 330.0])
    w = 25.0 * np.stack([np.cos(ang), np.sin(ang)], 1)
    true = np.sqrt(((w - [3.0, 0.0]) ** 2).sum(1) + (H - 2.0) ** 2)
    claim = np.sqrt((w ** 2).sum(1) + H ** 2)
    return w[None], np.maximum(claim, true - EPS)[None], np.ones((1, 3), bool)


def test_reproducer_breaks_the_ground_model():
    """In the thesis's setting (nodes on the ground) the attack gets a 2.83 m displacement accepted
    with a 0.5 m certificate: the model, not the algebra, is what an elevated node violates."""
    w, s, m = _reproducer()
    res = verifiable_multilateration(w, s, m, H, error_bound=1.0, model=THESIS)
    assert res.accepted[0] and res.bound[0] < 0.6
    assert math.hypot(*(res.position[0] - [3.0, 0.0])) == pytest.approx(2.83, abs=0.02)


@pytest.mark.parametrize("model", [FIELD, threat_model("thesis", node_height_max=2.0)])
def test_reproducer_is_rejected_once_the_model_admits_the_height(model):
    w, s, m = _reproducer()
    res = verifiable_multilateration(w, s, m, H, error_bound=1.0, model=model)
    assert not res.accepted[0]
    # the certificate, wherever the centre is, covers the true displacement
    assert res.bound[0] >= math.hypot(*(res.position[0] - [3.0, 0.0]))
    # accepted only with a bound that covers the truth
    big = verifiable_multilateration(w, s, m, H, error_bound=50.0, model=model)
    assert big.accepted[0] and big.bound[0] >= math.hypot(*(big.position[0] - [3.0, 0.0]))


# --------------------------------------------------------------------------------------------
# Exactness of the certified bound against a brute force over the threat model's geometry
# --------------------------------------------------------------------------------------------

def _brute_force_feasible(w, s, model, h, box, step):
    """Ground points p of a grid over ``box`` for which *some* antenna height z in [0, z_max] and,
    per exchange, some drone position within (gamma_d, gamma_h) of the plan explain every reply:
    |W~_i - P| - eps_s - delta_r <= s'_i. Sampled directly from the 3-D geometry (no disc formula)."""
    xs = np.arange(box[0], box[1] + step / 2, step)
    ys = np.arange(box[2], box[3] + step / 2, step)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([gx.ravel(), gy.ravel()], 1)
    ang = np.linspace(0, 2 * np.pi, 121)[:-1]
    drone = [(0.0, 0.0)] + [(rr * math.cos(a), rr * math.sin(a)) for rr in (model.gamma_d,) if rr > 0 for a in ang]
    drone = np.array(drone)                                                   # (D, 2)
    dz = np.unique([-model.gamma_h, 0.0, model.gamma_h])
    zs = np.unique(np.linspace(0, model.node_height_max, 3))
    feas = np.zeros(len(pts), bool)
    for z in zs:
        ok = np.ones(len(pts), bool)
        for wi, si in zip(w, s):
            wt = wi + drone                                                   # (D, 2)
            hor = np.hypot(pts[:, None, 0] - wt[None, :, 0], pts[:, None, 1] - wt[None, :, 1])   # (N, D)
            vert = np.abs(h + dz[None, None, :] - z)                          # (1, 1, Z)
            dist = np.sqrt(hor[..., None] ** 2 + vert ** 2).min(axis=(1, 2))
            ok &= dist - model.eps_s - model.distance_reduction <= si
        feas |= ok
    return pts[feas]


@pytest.mark.parametrize("model", [THESIS, FIELD, threat_model("thesis", node_height_max=2.0),
                                   threat_model("thesis", gamma_d=1.0), threat_model("thesis", gamma_h=1.0)])
@pytest.mark.parametrize("seed", [0, 1])
def test_certified_bound_is_exact_against_brute_force(model, seed):
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.2, 4.1]) + rng.normal(0, 0.2, 3)
    dist = rng.uniform(15, 45, 3)
    w = np.stack([dist * np.cos(ang), dist * np.sin(ang)], 1)
    true = np.sqrt((w ** 2).sum(1) + (H - model.node_height_max / 2) ** 2)
    s = true + rng.uniform(-model.eps_s, model.eps_s, 3) + np.where(rng.random(3) < 0.4, rng.uniform(0, 1.0, 3), 0.0)
    R, ok = ground_radius(s, H, model)
    assert ok.all()
    c, b = region_centre(w[None], R[None], np.ones((1, 3), bool))
    span = b[0] + 0.5
    step = max(span / 70, 0.01)
    pts = _brute_force_feasible(w, s, model, H, (c[0, 0] - span, c[0, 0] + span, c[0, 1] - span, c[0, 1] + span), step)
    assert len(pts) > 50
    brute = np.hypot(*(pts - c[0]).T).max()
    # the brute force samples a subset of the feasible set: never above the exact bound (up to its
    # sampling of the drone circle), and within a grid step of it
    assert brute <= b[0] + 1e-3 * (1 + model.gamma_d) + 1e-9
    assert brute >= b[0] - 1.5 * step - 1e-3 * (1 + model.gamma_d)
    # and the bound at any centre matches the plain-Python reference
    assert certified_bound(c, w[None], R[None], np.ones((1, 3), bool))[0] == pytest.approx(
        certified_bound_reference(c[0], [(x, y, r) for (x, y), r in zip(w, R)]), rel=1e-12)


def test_centre_minimizes_the_bound():
    """Our centre's bound is the minimum over all centres (Nelder-Mead from several starts)."""
    for model, offset in ((THESIS, 0.0), (FIELD, 0.0), (THESIS, 1000.0)):
        p, w, s, mask = _random_case(15, 6, 7, model=model)
        w = w + offset        # field coordinates (~1e3 m) around a ~1 m region: found in the campaigns
        R, _ = ground_radius(s, H, model)
        c, b = region_centre(w, R, mask)
        for i in range(len(p)):
            if not np.isfinite(b[i]):
                continue
            discs = [(w[i, j, 0], w[i, j, 1], R[i, j]) for j in range(6) if mask[i, j]]
            best = min(minimize(lambda x, discs=discs: certified_bound_reference(x, discs), c[i] + d,
                                method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 3000}).fun
                       for d in (np.zeros(2), np.array([0.5, -0.3])))
            assert b[i] <= best * (1 + 1e-4) + 1e-9


@pytest.mark.parametrize("model", [THESIS, FIELD])
def test_truth_in_the_feasible_region_under_any_enlargement(model):
    p, w, s, mask = _random_case(2000, 7, 3, model=model)
    rng = np.random.default_rng(4)
    s = s + np.where(rng.random(s.shape) < 0.5, rng.exponential(5.0, s.shape), 0.0)
    res = verifiable_multilateration(w, s, mask, H, error_bound=1.0 if model is THESIS else 5.0, model=model)
    err = np.hypot(*(res.position - p).T)
    fin = np.isfinite(res.bound)
    assert fin.sum() > 1000
    assert np.all(err[fin] <= res.bound[fin] + 1e-9)
    assert res.accepted.sum() > 20
    assert np.all(err[res.accepted] <= res.bound[res.accepted] + 1e-9)


# --------------------------------------------------------------------------------------------
# Batched rules against the per-node reference; the thesis rule
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("certify,model", [(True, THESIS), (True, FIELD), (False, THESIS)])
def test_fast_matches_reference(certify, model):
    _, w, s, mask = _random_case(300, 6, 1, model=model)
    rng = np.random.default_rng(2)
    s = s + np.where(rng.random(s.shape) < 0.3, rng.uniform(0, 20, s.shape), 0.0)
    eb = 1.0 if model is THESIS else 5.0
    a = verifiable_multilateration(w, s, mask, H, error_bound=eb, certify=certify, model=model)
    b = verifiable_multilateration_reference(w, s, mask, H, error_bound=eb, certify=certify, model=model,
                                             centre=a.position if certify else None)
    assert np.array_equal(a.reason, b.reason)
    assert np.array_equal(a.in_triangle, b.in_triangle)
    assert np.array_equal(a.consistent, b.consistent)
    fin = np.isfinite(a.bound)
    assert np.array_equal(fin, np.isfinite(b.bound))
    assert np.allclose(a.bound[fin], b.bound[fin], rtol=1e-9, atol=1e-9)
    assert (a.reason == ACCEPTED).sum() > 10


def test_readings_below_the_altitude_are_kept():
    """A node almost below a waypoint reads s' < h: the certified rule keeps it as a strong constraint
    (the node is within a couple of metres of that waypoint); the thesis rule has no ground distance
    for it and drops it, leaving two ranges."""
    w = np.array([[[0.0, 0.0], [40.0, 0.0], [0.0, 40.0]]])
    p = np.array([0.3, 0.2])
    s = np.sqrt(((w[0] - p) ** 2).sum(1) + H ** 2)
    s[0] = H - 0.05                                   # true slant 30.002: an honest reading 0.05 m below h
    res = verifiable_multilateration(w, s[None], np.ones((1, 3), bool), H, error_bound=2.5, model=THESIS)
    assert res.accepted[0] and np.hypot(*(res.position[0] - p)) <= res.bound[0] <= 2.5
    thesis = verifiable_multilateration(w, s[None], np.ones((1, 3), bool), H, error_bound=2.5, certify=False,
                                        model=THESIS)
    assert thesis.reason[0] == REJ_TRILATERATION


def test_noise_free_thesis_rule_is_secure():
    """With exact distance bounding an accepted position cannot move (Sec. 5.3), whatever is enlarged."""
    p, w, s, mask = _random_case(3000, 5, 5, eps=0.0)
    rng = np.random.default_rng(6)
    s = s + np.where(rng.random(s.shape) < 0.5, rng.uniform(0, 30, s.shape), 0.0)
    res = verifiable_multilateration(w, s, mask, H, error_bound=1e-6, certify=False, model=THESIS.replace(eps_s=0.0))
    err = np.hypot(*(res.position - p).T)
    assert res.accepted.any()
    assert np.all(err[res.accepted] <= 1e-3)


def test_honest_inside_accepted_outside_rejected():
    tri = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 90.0]])
    pts = np.array([[50.0, 30.0], [50.0, -20.0]])
    w = np.broadcast_to(tri, (2, 3, 2))
    g = np.hypot(*(w - pts[:, None]).transpose(2, 0, 1))
    s = np.sqrt(g ** 2 + H ** 2)
    res = verifiable_multilateration(w, s, np.ones((2, 3), bool), H, error_bound=1.0, certify=False, model=THESIS)
    assert res.reason[0] == ACCEPTED and np.allclose(res.position[0], pts[0], atol=1e-6)
    assert res.reason[1] == REJ_OUTSIDE
    cert = verifiable_multilateration(w, s, np.ones((2, 3), bool), H, error_bound=1.0, model=THESIS)
    assert cert.accepted.tolist() == [True, False]


def test_degenerate_inputs_rejected():
    w = np.array([[[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]], [[0.0, 0.0], [50.0, 0.0], [100.0, 10.0]]])
    s = np.full((2, 3), 60.0)
    mask = np.array([[True, True, True], [True, True, False]])
    res = verifiable_multilateration(w, s, mask, H, error_bound=1.0, certify=False, model=THESIS)
    assert (res.reason == REJ_TRILATERATION).all() and not res.accepted.any()
    cert = verifiable_multilateration(w, s, mask, H, error_bound=1.0, model=THESIS)
    assert not cert.accepted.any() and cert.reason[1] == REJ_TRILATERATION


def test_certified_bound_regular_triangle():
    """Exact ranges from a regular triangle of circumradius 50 with R = 50.2: the region is a
    curvilinear triangle whose vertices are the pairwise circle intersections."""
    ang = np.pi / 2 + np.array([0, 2, 4]) * np.pi / 3
    w = (50 * np.stack([np.cos(ang), np.sin(ang)], 1))[None]
    R = np.full((1, 3), 50.2)
    c, b = region_centre(w, R, np.ones((1, 3), bool))
    # circles 1 and 2 meet on the ray toward waypoint 0 at |q - w_1| = 50.2
    x = 50.0 * math.cos(math.pi / 6)
    t = math.sqrt(50.2 ** 2 - x ** 2) - 25.0
    assert np.allclose(c[0], 0.0, atol=1e-9) and b[0] == pytest.approx(t)
    assert np.isfinite(certified_bound(np.zeros((1, 2)), w, R, np.array([[True, True, False]]))[0])


def test_model_parameters_checked():
    w, s, m = _reproducer()
    with pytest.raises(ParameterError, match="eps_s"):
        verifiable_multilateration(w, s, m, H, eps_s=0.2, model=THESIS)
    with pytest.raises(ParameterError, match="--node-height-max"):
        verifiable_multilateration(w, s, m, 2.5, model=FIELD)
    with pytest.raises(ParameterError, match="--gamma-d"):
        threat_model("field", gamma_d=-1)


@settings(max_examples=120, deadline=None)
@given(st.lists(st.tuples(st.floats(-140, 140), st.floats(-140, 140), st.floats(-0.1, 0.1),
                          st.floats(0, 40), st.booleans()), min_size=3, max_size=8),
       st.floats(0.2, 6.0), st.sampled_from(["thesis", "field"]), st.floats(0, 2), st.floats(0, 1))
def test_property_accepted_means_within_bound(rows, bound, preset, z, e_h):
    """Whatever waypoints, noise, enlargements, suppressions, antenna height and altitude error within
    the model: accepted => |P_hat - P| <= bound."""
    model = threat_model(preset)
    z = min(z, model.node_height_max)
    e_h = e_h * model.gamma_h
    w = np.array([[x, y] for x, y, *_ in rows])[None]
    g = np.hypot(w[0, :, 0], w[0, :, 1])
    s = (np.sqrt(g ** 2 + (H + e_h - z) ** 2) + np.array([e for *_, e, _, _ in rows])
         + np.array([d for *_, d, _ in rows]) - model.distance_reduction)
    mask = np.array([[keep for *_, keep in rows]])
    res = verifiable_multilateration(w, s[None], mask, H, error_bound=bound, model=model)
    if res.accepted[0]:
        assert np.hypot(*res.position[0]) <= bound + 1e-9
    if np.isfinite(res.bound[0]):
        assert np.hypot(*res.position[0]) <= res.bound[0] + 1e-7


def test_docstring_examples():
    import doctest

    from skyloc.secure import multilateration, threat

    for mod in (multilateration, threat):
        assert doctest.testmod(mod).failed == 0
