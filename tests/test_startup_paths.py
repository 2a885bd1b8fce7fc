"""The start-up fast paths of issue 27 against their references: scipy's brentq, scipy's k-d tree and a
brute-force search, shapely's rotation, typer's pydantic coercion, and the checkers before the change."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq as scipy_brentq
from scipy.spatial import cKDTree
from shapely import affinity

from skyloc.planning import roots
from skyloc.planning.dir import dir_d_min, plan_dir
from skyloc.planning.fields import _quarter_turn_bounds
from skyloc.planning.neighbours import pairs_within, pairs_within_reference
from skyloc.planning.omni import omni_d_min
from skyloc.scenario import Area, Drone, Radio, Scenario


def _bits(x):
    return np.float64(x).tobytes()


# --- brentq: the same compiled routine as scipy.optimize.brentq ------------------------------------------

@given(st.floats(0.01, 10.0), st.floats(-50.0, 50.0), st.floats(1e-14, 1e-6), st.sampled_from([1e-14, 4e-15, 1e-9]))
def test_brentq_is_scipys_bit_for_bit(scale, shift, xtol, rtol):
    def f(x):
        return math.tanh((x - shift) / scale) + 0.1 * (x - shift)

    a, b = shift - 100.0, shift + 77.0
    assert _bits(roots.brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=500)) == _bits(
        scipy_brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=500))


def test_brentq_loads_scipys_routine_and_refuses_like_it():
    assert roots._compiled() is not None        # the fast path is the one in use here
    with pytest.raises(ValueError, match="different signs"):
        roots.brentq(lambda x: x * x + 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        roots.brentq(lambda x: float("nan") if x > 0.5 else -1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="rtol too small"):
        roots.brentq(lambda x: x, -1.0, 1.0, rtol=1e-17)


def test_brentq_falls_back_to_scipy_optimize(monkeypatch):
    monkeypatch.setattr(roots, "_zeros", False)   # "the private module could not be loaded"
    def f(x):
        return x ** 3 - 2.0

    assert _bits(roots.brentq(f, 0.0, 2.0)) == _bits(scipy_brentq(f, 0.0, 2.0))


@pytest.mark.parametrize("precision, h, iw, gd, gh", [(0.3, 15, 2, 0, 0), (0.6, 30, 10, 0, 0), (1.0, 15, 2, 0.3, 0.2)])
def test_d_min_is_the_one_scipy_brentq_gives(monkeypatch, precision, h, iw, gd, gh):
    ours = omni_d_min(precision, h, iw, 0.1, gd, gh), dir_d_min(precision, h, iw, 0.1, gd, gh)
    monkeypatch.setattr(roots, "_zeros", False)
    assert [_bits(v) for v in ours] == [_bits(omni_d_min(precision, h, iw, 0.1, gd, gh)),
                                        _bits(dir_d_min(precision, h, iw, 0.1, gd, gh))]


# --- fixed-radius neighbours ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(40))
def test_pairs_within_is_the_brute_force_search(seed):
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-3, 4)
    p = rng.uniform(-1, 1, (int(rng.integers(0, 250)), 2)) * scale * 2 + rng.normal() * scale
    c = rng.uniform(-1, 1, (int(rng.integers(0, 250)), 2)) * scale
    if seed % 4 == 0 and len(c):
        c = np.round(c / scale * 10) * scale / 10            # a lattice with duplicates
    if seed % 5 == 0 and len(c) and len(p):
        p[: len(p) // 2] = c[rng.integers(0, len(c), len(p) // 2)]   # points on centres (distance 0)
    r = 0.0 if seed % 7 == 0 else scale * 10 ** rng.uniform(-3, 0.5)
    pi, ci, d = pairs_within(p, c, r, block=int(rng.integers(1, 64)))
    assert np.all(np.diff(pi) >= 0)
    o = np.lexsort((ci, pi))
    ref = pairs_within_reference(p, c, r)
    for got, want in zip((pi[o], ci[o], d[o]), ref):
        assert np.array_equal(got, want)
    if len(c):
        hits = cKDTree(c).query_ball_point(p, r) if len(p) else []
        assert sorted(zip(pi.tolist(), ci.tolist())) == sorted((i, j) for i, h in enumerate(hits) for j in h)


def test_pairs_within_far_points_and_empty_inputs():
    assert [len(a) for a in pairs_within(np.zeros((0, 2)), [[0.0, 0.0]], 1.0)] == [0, 0, 0]
    pi, ci, _ = pairs_within([[1e300, -1e300], [0.5, 0.0]], [[0.0, 0.0], [1.0, 0.0]], 0.6)
    assert pi.tolist() == [1, 1] and sorted(ci.tolist()) == [0, 1]


# --- the rectangle's quarter turns without shapely ------------------------------------------------------

@given(st.floats(1e-3, 1e5), st.floats(1e-3, 1e5), st.sampled_from([0.0, -math.pi / 2]))
def test_quarter_turn_bounds_are_shapelys(qx, qy, angle):
    want = affinity.rotate(shapely.box(0.0, 0.0, qx, qy), -angle, origin=(0.0, 0.0), use_radians=True).bounds
    assert [_bits(v) for v in _quarter_turn_bounds(qx, qy, angle)] == [_bits(v) for v in want]


# --- the DIR checker's sector search: the plain sector test on every pair -------------------------------

def test_dir_checker_sector_shortcut_is_the_plain_sector_test():
    from skyloc.model.antennas import ORIENTATIONS, in_sector
    from skyloc.planning.coverage import _precision_at, check_dir_plan

    sc = Scenario(Area(300, 200), Radio(150, 0.1), Drone(30))
    plan = plan_dir(sc, 0.6, 10)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-30, 330, (400, 2))
    got = check_dir_plan(plan, pts)
    # the reference: every pair within d_max, the six sector tests of model.antennas, np.minimum.at
    g, w = plan.guarantee, plan.waypoints
    pi, wi, dist = pairs_within_reference(pts, w, g.d_max * (1 + 1e-9))
    keep = dist >= g.d_min * (1 - 1e-9)
    pi, wi = pi[keep], wi[keep]
    first = np.full((len(pts), 3), np.iinfo(np.int64).max, np.int64)
    for o in ORIENTATIONS:
        sel = in_sector(w[wi], pts[pi], o.psi, float(g["theta"]))
        np.minimum.at(first[:, {"hor": 0, "up": 1, "dw": 2}[o.type]], pi[sel], wi[sel])
    missing = (first == np.iinfo(np.int64).max).any(axis=1)
    assert got.details["failures_by_constraint"]["a type (hor, up, dw) cannot measure the point (Theorem 6)"] \
        == int(missing.sum())
    assert 0 < missing.sum() < len(pts)     # the sample has both kinds of points
    ok = np.flatnonzero(~missing)
    with np.errstate(invalid="ignore", divide="ignore"):
        worst = float(np.nanmax(_precision_at(pts[ok], w[first[ok]], plan)))
    assert _bits(got.details["worst_precision_m"]) == _bits(worst)   # the same triples were chosen


# --- JSON text: json.dumps(indent=2)'s, by the C encoder's runs -----------------------------------------

_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=True),
                     st.text(max_size=8))
_JSON = st.recursive(_SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                        st.dictionaries(st.text(max_size=5), inner, max_size=4),
                                                        st.lists(st.lists(st.floats(), max_size=3), max_size=4)),
                     max_leaves=30)


@given(_JSON, st.sampled_from([1, 2, 4]))
def test_dumps_is_json_dumps_with_indent(obj, indent):
    import json

    from skyloc._json import dumps

    assert dumps(obj, indent) == json.dumps(obj, indent=indent)


def test_dir_checker_wide_beams_take_the_general_superset():
    """A plan claiming theta >= pi/6 (sectors overlap): the superset by bearing near psi, same verdicts as
    the plain sector test on every pair."""
    import dataclasses

    from skyloc.model.antennas import ORIENTATIONS, in_sector
    from skyloc.planning.coverage import check_dir_plan

    plan = plan_dir(Scenario(Area(300, 200), Radio(150, 0.1), Drone(30)), 0.6, 10)
    g = dataclasses.replace(plan.guarantee, extra={**plan.guarantee.extra, "theta": 0.7})
    wide = dataclasses.replace(plan, guarantee=g)
    pts = np.random.default_rng(2).uniform(-30, 330, (300, 2))
    got = check_dir_plan(wide, pts)
    w = plan.waypoints
    pi, wi, dist = pairs_within_reference(pts, w, g.d_max * (1 + 1e-9))
    keep = dist >= g.d_min * (1 - 1e-9)
    pi, wi = pi[keep], wi[keep]
    first = np.full((len(pts), 3), np.iinfo(np.int64).max, np.int64)
    for o in ORIENTATIONS:
        sel = in_sector(w[wi], pts[pi], o.psi, 0.7)
        np.minimum.at(first[:, {"hor": 0, "up": 1, "dw": 2}[o.type]], pi[sel], wi[sel])
    missing = (first == np.iinfo(np.int64).max).any(axis=1)
    assert got.details["failures_by_constraint"]["a type (hor, up, dw) cannot measure the point (Theorem 6)"] \
        == int(missing.sum())


def test_pairs_within_an_annulus_with_offsets():
    rng = np.random.default_rng(9)
    p, c = rng.uniform(0, 100, (300, 2)), rng.uniform(0, 100, (400, 2))
    pi, ci, d, dx, dy = pairs_within(p, c, 30.0, r_min=10.0, offsets=True)
    rpi, rci, rd = pairs_within_reference(p, c, 30.0)
    keep = rd >= 10.0
    o = np.lexsort((ci, pi))
    assert np.array_equal(pi[o], rpi[keep]) and np.array_equal(ci[o], rci[keep]) and np.array_equal(d[o], rd[keep])
    assert np.array_equal(dx, p[pi, 0] - c[ci, 0]) and np.array_equal(dy, p[pi, 1] - c[ci, 1])
