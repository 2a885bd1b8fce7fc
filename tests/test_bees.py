"""LocalizerBee, VerifierBee and PreciseVerifierBee: Fig. 5.5 numbers, and every returned path
checked by the independent checker of skyloc.secure.verification."""

import math

import numpy as np
import pytest

from skyloc.exceptions import InfeasibleError, ParameterError
from skyloc.model.errors import ground_error_instrumental, localization_precision
from skyloc.planning.bees import (
    DEFAULT_BETA_MIN_DEG,
    localizer_grid,
    plan_localizer_bee,
    plan_precise_verifier_bee,
    plan_verifier_bee,
    precise_d_min,
)
from skyloc.planning.plan import Plan
from skyloc.scenario import Area, deploy_uniform
from skyloc.secure.verification import check_localizer_coverage, check_verification_path


def test_fig5_5_grid():
    g = localizer_grid(Area(500, 500), 100, 30)
    assert g.l_max == pytest.approx(math.sqrt(100 ** 2 - 30 ** 2))
    assert g.t_x == pytest.approx(83.33, abs=0.005) and g.t_y == pytest.approx(83.33, abs=0.005)
    assert g.n_x == 6 and g.n_y == 6
    # each row: 2 n_x - 1 whole triangles plus 2 halved ones
    assert len(g.triangles) == g.n_y * (2 * g.n_x - 1 + 2)
    # the union of the triangles is exactly Q: areas add up and every vertex is in Q
    w = g.waypoints[g.triangles]
    u, v = w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    assert area.sum() == pytest.approx(500 * 500)
    assert Area(500, 500).contains(g.waypoints, tol=1e-9).all()
    sides = np.linalg.norm(w - np.roll(w, 1, axis=1), axis=2)
    assert sides.max() <= g.l_max + 1e-9


@pytest.mark.parametrize("qx,qy,r,h",
                         [(500, 500, 100, 30), (1000, 1000, 150, 30), (320, 170, 60, 20), (90, 400, 120, 10)])
def test_localizer_bee_covers_q(qx, qy, r, h):
    plan = plan_localizer_bee(Area(qx, qy), r, h)
    assert isinstance(plan, Plan) and plan.algorithm == "localizer-bee"
    assert np.allclose(plan.polyline[0], [0, 0]) and np.allclose(plan.polyline[-1], [0, 0])
    assert check_localizer_coverage(plan.waypoints, qx, qy, r, h, samples=25)["ok"]
    # plan round-trips through JSON
    assert Plan.from_dict(plan.to_dict()).length == pytest.approx(plan.length)


def test_localizer_coverage_checker_detects_a_hole():
    plan = plan_localizer_bee(Area(500, 500), 100, 30)
    w = plan.waypoints.copy()
    i = int(np.argmin(np.linalg.norm(w - [250, 250], axis=1)))
    res = check_localizer_coverage(np.delete(w, i, axis=0), 500, 500, 100, 30, samples=51)
    assert not res["ok"]


def test_localizer_bee_tsp_backends_agree_on_waypoints():
    a = plan_localizer_bee(Area(500, 500), 100, 30, tsp="two-opt")
    b = plan_localizer_bee(Area(500, 500), 100, 30, tsp="ortools")

    def key(p):
        return sorted(map(tuple, np.round(p.waypoints, 6)))

    assert key(a) == key(b)
    assert a.length < 1.15 * b.length and b.length < 1.15 * a.length


def test_precise_d_min_inverts_eq_3_9():
    for beta in (30, 40, 60):
        d = precise_d_min(0.5, 0.1, 30.0, math.radians(beta))
        el = localization_precision(ground_error_instrumental(d, 30.0, 0.1), math.radians(beta))
        assert float(el) == pytest.approx(0.5)
    with pytest.raises(InfeasibleError):
        precise_d_min(0.5, 0.1, 30.0, math.radians(20))  # 5 sin(10 deg) < 1


def _check(plan, priors, r, h):
    g = plan.guarantee
    return check_verification_path(plan.waypoints, priors, r, h, g["r_tol"], g.get("d_min", 0.0),
                                   math.radians(g.get("beta_min_deg", 0.0)))


def _clustered(n, seed):
    rng = np.random.default_rng(seed)
    centres = rng.random((3, 2)) * 800 + 100
    return centres[rng.integers(0, 3, n)] + rng.normal(0, 15, (n, 2))


@pytest.mark.parametrize("precise", [False, True])
@pytest.mark.parametrize("case", ["uniform30", "uniform60", "clustered", "single", "near-home"])
def test_every_path_satisfies_every_constraint(precise, case):
    r, h, eps_p = 150.0, 30.0, 1.0
    if case == "uniform30":
        pri = deploy_uniform(Area(1000, 1000), 30, 1)
    elif case == "uniform60":
        pri = deploy_uniform(Area(600, 600), 60, 2)
    elif case == "clustered":
        pri = _clustered(40, 3)
    elif case == "single":
        pri = np.array([[500.0, 500.0]])
    else:
        pri = np.array([[0.5, 0.5], [3.0, 1.0], [1.0, 4.0], [200.0, 10.0]])
    fn = plan_precise_verifier_bee if precise else plan_verifier_bee
    plan = fn(pri, r, h, eps_p, seed=0)
    res = _check(plan, pri, r, h)
    assert res["ok"], res["failures"]
    # the optimizer shortened the initial 3n + 1 path and never lengthened it
    hist = plan.params["length_history"]
    assert plan.length <= hist[0] + 1e-6
    assert plan.n_waypoints <= 3 * len(pri)
    assert np.allclose(plan.polyline[0], [0, 0]) and np.allclose(plan.polyline[-1], [0, 0])
    if precise:
        assert plan.guarantee["beta_min_deg"] == DEFAULT_BETA_MIN_DEG
        assert plan.guarantee["eps_L"] == pytest.approx(0.5)


def test_waypoints_are_shared_between_nodes():
    pri = deploy_uniform(Area(1000, 1000), 60, 7)
    plan = plan_verifier_bee(pri, 150, 30, 1.0)
    assert plan.n_waypoints < 2 * len(pri)          # pruning merged many of the 3n waypoints
    assert plan.length < plan.params["length_history"][0]


def test_precise_is_longer_than_plain_and_both_are_reproducible():
    pri = deploy_uniform(Area(1000, 1000), 40, 11)
    v1, v2 = plan_verifier_bee(pri, 150, 30, 1.0, seed=5), plan_verifier_bee(pri, 150, 30, 1.0, seed=5)
    assert np.array_equal(v1.waypoints, v2.waypoints)
    p = plan_precise_verifier_bee(pri, 150, 30, 1.0, seed=5)
    assert v1.length <= p.length


def test_checker_detects_violations():
    pri = deploy_uniform(Area(500, 500), 10, 3)
    plan = plan_precise_verifier_bee(pri, 150, 30, 1.0)
    g = plan.guarantee
    # a larger tolerance radius, a shorter range or a wider beta_min breaks the certificate
    assert not check_verification_path(plan.waypoints, pri, 150, 30, 50.0)["ok"]
    assert not check_verification_path(plan.waypoints, pri, 150, 30, 1.0, g["d_min"] + 200)["ok"]
    # moving the priors far away breaks it too
    assert not check_verification_path(plan.waypoints, pri + 400.0, 150, 30, 1.0)["ok"]
    # the regular initial triangle at exactly 2 r_tol contains the tolerance circle (boundary case)
    ang = np.pi / 2 + np.array([0, 2, 4]) * np.pi / 3
    tri = np.stack([np.cos(ang), np.sin(ang)], 1) * 2.0 + [10, 10]
    assert check_verification_path(tri, [[10, 10]], 150, 30, 1.0)["ok"]
    assert not check_verification_path(tri * 0.99 + 0.1, [[10, 10]], 150, 30, 1.0)["ok"]


def test_bad_inputs():
    with pytest.raises(ParameterError):
        plan_verifier_bee(np.zeros((0, 2)), 150, 30, 1.0)
    with pytest.raises(ParameterError):
        plan_verifier_bee([[1, 2]], 150, 30, -1.0)
    with pytest.raises(InfeasibleError):
        plan_verifier_bee([[1, 2]], 150, 160, 1.0)
    with pytest.raises(InfeasibleError):
        plan_verifier_bee([[1, 2]], 50, 30, 15.0)          # 2 r_tol > d_max
    with pytest.raises(ParameterError):
        plan_precise_verifier_bee([[1, 2]], 150, 30, 1.0, beta_min=math.radians(80))
    with pytest.raises(InfeasibleError):
        localizer_grid(Area(100, 100), 30, 30)


def test_precise_guarantee_holds_anywhere_in_the_tolerance_circle():
    """Found in review: checking d_min and beta_min only at the prior let E_L exceed eps_L nearby."""
    from skyloc.model.errors import ground_error_instrumental, localization_precision
    from skyloc.model.geometry import beta_min

    r, h, eps_p, eps_s = 150.0, 30.0, 1.0, 0.1
    pri = deploy_uniform(Area(600, 600), 40, 5)
    plan = plan_precise_verifier_bee(pri, r, h, eps_p, eps_s=eps_s, seed=0)
    tri = np.asarray(plan.params["triangles"])
    w = plan.waypoints
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    worst = 0.0
    for rad in (0.0, 0.5, 1.0):
        for a in ang:
            q = pri + rad * eps_p * np.array([np.cos(a), np.sin(a)])
            W = w[tri]
            d = np.hypot(*(W - q[:, None, :]).transpose(2, 0, 1)).min(1)
            el = localization_precision(ground_error_instrumental(d, h, eps_s), beta_min(q, W))
            worst = max(worst, float(el.max()))
    assert worst <= plan.guarantee["eps_L"] + 1e-9, worst


def test_checker_rejects_a_triangle_good_only_at_the_prior():
    from skyloc.secure.verification import check_verification_path

    d_min = 20.0
    p = np.array([[0.0, 0.0]])
    ang = np.pi / 2 + np.array([0, 2, 4]) * np.pi / 3
    tri = d_min * 1.0001 * np.stack([np.cos(ang), np.sin(ang)], 1)  # d = d_min at p, less nearby
    assert check_verification_path(tri, p, 150, 30, 1.0, d_min=d_min - 1.01, beta_min=np.radians(40))["ok"]
    assert not check_verification_path(tri, p, 150, 30, 1.0, d_min=d_min, beta_min=np.radians(40))["ok"]


# --------------------------------------------------------------------------------------------
# Issue 10: a plan that fails its independent checker is never returned
# --------------------------------------------------------------------------------------------

def test_initial_radius_keeps_the_start_feasible_for_large_prior_errors():
    """For eps_P >~ 4.5 m the thesis's start max(2 r_tol, d_min + r_tol) violates the robust beta
    constraint (so its waypoints can never move); rho >= r_tol / sin((60 - beta_min)/2) does not."""
    from skyloc.planning.bees import (
        VerifierConstraints,
        _initial_waypoints,
        initial_radius,
        triangles_feasible,
    )

    bmin, r_tol = math.radians(DEFAULT_BETA_MIN_DEG), 5.0
    d_min = precise_d_min(0.5, 0.1, 30.0, bmin)
    cons = VerifierConstraints(r_tol=r_tol, d_max=150.0, d_min=d_min, beta_min=bmin)
    p = np.array([[0.0, 0.0]])
    too_far = max(2 * r_tol, d_min + r_tol) * (1 + 1e-6) + 1e-6
    for rho, ok in ((too_far, False), (initial_radius(r_tol, d_min, bmin), True)):
        t = _initial_waypoints(p, rho)[0]
        assert bool(triangles_feasible(p, t[0:1], t[1:2], t[2:3], cons)[0]) is ok
        assert check_verification_path(t, p, 300, 30, r_tol, d_min, bmin)["ok"] or not ok
    assert initial_radius(r_tol, d_min, bmin) == pytest.approx(r_tol / math.sin(math.radians(10)), rel=1e-5)
    with pytest.raises(InfeasibleError, match="beta_min"):
        plan_precise_verifier_bee([[0, 0]], 150, 30, 1.0, beta_min=math.radians(60))


def test_prior_precision_5_passes_the_checker():
    """The issue's case (eps_P = 5 m over 1000 x 1000) on fewer priors: the checker passes."""
    pri = deploy_uniform(Area(1000, 1000), 25, 0)
    plan = plan_precise_verifier_bee(pri, 150, 30, 5.0)
    assert _check(plan, pri, 150, 30)["ok"]
    assert plan.params["repaired_nodes"] == 0
    assert plan.params["initial_radius"] == pytest.approx(5.0 / math.sin(math.radians(10)), rel=1e-5)


def _optimized_state(pri, precise=True, eps_p=1.0):
    from skyloc.planning.bees import _constraints, _initial_waypoints, _optimize, _VerifierState

    cons, rho, _ = _constraints(150.0, 30.0, eps_p, precise, 0.1, None, None, "test")
    n = len(pri)
    w = np.vstack([[[0.0, 0.0]], _initial_waypoints(pri, rho).reshape(-1, 2)])
    st = _VerifierState(w, 1 + np.arange(3 * n).reshape(n, 3), pri, cons)
    _optimize(st, "two-opt", np.random.default_rng(0), 50, 1e-3)
    return st, cons, rho


def test_a_node_failing_the_checker_is_repaired():
    from skyloc.planning.bees import _checked

    pri = deploy_uniform(Area(600, 600), 12, 3)
    st, cons, rho = _optimized_state(pri)
    far = int(np.argmax(np.hypot(*(pri - pri[0]).T)))
    st.tri[0] = st.tri[far]                       # node 0 now points at a triangle 100s of m away
    for k in range(len(st.w)):                    # ... and no other triple serves it either
        if k and np.hypot(*(st.w[k] - pri[0])) < 200:
            st.w[k] = st.w[k] + 1000.0
    before = len(st.w)
    assert _checked(st, pri, 150.0, 30.0, cons, rho, "test") >= 1
    assert len(st.w) >= before + 3
    assert check_verification_path(st.w[1:], pri, 150, 30, cons.r_tol, cons.d_min, cons.beta_min)["ok"]


def test_a_node_that_cannot_be_repaired_is_refused_by_name():
    from skyloc.planning.bees import _checked

    pri = np.array([[300.0, 300.0], [700.0, 700.0]])
    st, cons, _ = _optimized_state(pri)
    st.w[1:] += 500.0                             # every waypoint far from both nodes
    with pytest.raises(InfeasibleError, match=r"tolerance circle.*nodes 0, 1"):
        _checked(st, pri, 150.0, 30.0, cons, 0.5, "test")    # a start radius that cannot hold r_tol


def test_tsp_none_picks_the_solvers_default():
    from skyloc.planning import tsp as tsp_module

    expected = getattr(tsp_module, "DEFAULT_TSP_METHOD", "two-opt")
    pri = deploy_uniform(Area(400, 400), 6, 1)
    assert plan_verifier_bee(pri, 150, 30, 1.0).params["tsp"] == expected
    assert plan_localizer_bee(Area(200, 200), 100, 30).params["tsp"] == expected
    assert plan_verifier_bee(pri, 150, 30, 1.0, tsp="ortools").params["tsp"] == "ortools"


@pytest.mark.parametrize("n,side,seed,precise,eps_p", [(20, 400, 1, False, 1.0), (40, 700, 2, True, 1.0),
                                                       (60, 800, 3, False, 3.0), (60, 800, 4, True, 3.0)])
def test_indexed_searches_give_the_all_pairs_plans(n, side, seed, precise, eps_p):
    """The k-d tree searches (issue 27) return the plans of the former all-pairs searches, bit for bit."""
    from skyloc.planning.bees import _plan_verifier

    pri = deploy_uniform(Area(side, side), n, seed)
    kw = dict(precise=precise, eps_s=0.1, eps_l=None, beta_min=None, home=None, tsp="two-opt", seed=seed,
              max_iterations=50, min_gain=1e-3)
    fast = _plan_verifier(pri, 150, 30, eps_p, indexed=True, **kw)
    ref = _plan_verifier(pri, 150, 30, eps_p, indexed=False, **kw)
    assert np.array_equal(fast.waypoints, ref.waypoints)
    assert fast.params["triangles"] == ref.params["triangles"]
    assert fast.params["length_history"] == ref.params["length_history"]
