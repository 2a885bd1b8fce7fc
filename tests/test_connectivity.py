"""DF-RGG / DI-RGG builders (ch. 6): fast == naive == brute force, edge by edge; components."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skyloc.connectivity import (
    DISC_RADIUS,
    BeamParams,
    component_labels,
    component_labels_reference,
    connectivity,
    df_rgg,
    di_rgg,
    edges_brute,
    edges_fast,
    edges_naive,
    iter_edges,
    largest_component_fraction,
    link_mask_reference,
    omni_rgg,
)
from skyloc.exceptions import ParameterError
from skyloc.model.gain import alpha_opt_fading, theta_of_n


def _same(mesh, params=None):
    eb = edges_brute(mesh)
    ef = edges_fast(mesh, params)
    en = edges_naive(mesh)
    assert np.array_equal(eb, ef), (len(eb), len(ef))
    assert np.array_equal(eb, en), (len(eb), len(en))
    return eb


@pytest.mark.parametrize("n", [2, 16, 256, 4096])
@pytest.mark.parametrize("factor", [0.3, 1.0, 4.0])
def test_fading_builders_identical(n, factor):
    mesh = df_rgg(2500, n, alpha=factor * alpha_opt_fading(n), seed=n + int(10 * factor))
    e = _same(mesh)
    assert len(e) > 100


@pytest.mark.parametrize("theta", [theta_of_n(16), theta_of_n(1024), 0.05, 1.0, math.pi / 2])
@pytest.mark.parametrize("factor", [0.5, 1.0, 3.0])
def test_ideal_builders_identical(theta, factor):
    from skyloc.model.gain import alpha_opt_ideal

    mesh = di_rgg(2500, theta, alpha=factor * alpha_opt_ideal(theta), seed=int(100 * theta * factor))
    e = _same(mesh)
    assert len(e) > 50


def test_omni_builders_identical():
    _same(omni_rgg(3000, seed=1))


def test_identical_at_20000_nodes():
    """The size the issue names, once per model (brute force examines 2e8 pairs)."""
    _same(df_rgg(20_000, 1024, seed=7))
    _same(di_rgg(20_000, theta_of_n(64), seed=8))


@settings(max_examples=25, deadline=None)
@given(n=st.sampled_from([2, 4, 8, 32, 128, 512, 2048, 8192]), logf=st.floats(-1.5, 1.5),
       c=st.floats(-2.0, 3.0), seed=st.integers(0, 2 ** 31 - 1),
       near=st.floats(0.05, 3.0), shells=st.integers(1, 4), cell=st.floats(0.3, 4.0),
       bins=st.floats(0.3, 3.0))
def test_fast_equals_brute_any_tuning(n, logf, c, seed, near, shells, cell, bins):
    """The tuning knobs change speed, never the edge set."""
    mesh = df_rgg(400, n, alpha=math.exp(logf) * alpha_opt_fading(n), c=c, seed=seed)
    p = BeamParams(near=near, shells=shells, cell=cell, bins=bins)
    assert np.array_equal(edges_brute(mesh), edges_fast(mesh, p))


@settings(max_examples=20, deadline=None)
@given(model=st.sampled_from(["ideal", "omni"]), n=st.sampled_from([4, 64, 1024]), logf=st.floats(-1.5, 1.5),
       seed=st.integers(0, 2 ** 31 - 1), cell=st.floats(0.3, 4.0), bins=st.floats(0.3, 3.0),
       slots=st.sampled_from([4096, 1 << 14, 1 << 24]))
def test_fast_equals_brute_ideal_omni_and_small_grids(model, n, logf, seed, cell, bins, slots):
    """Same for the ideal and omni models, including grids coarsened by a small max_slots."""
    if model == "ideal":
        th = theta_of_n(n)
        from skyloc.model.gain import alpha_opt_ideal

        mesh = di_rgg(400, th, alpha=math.exp(logf) * alpha_opt_ideal(th), seed=seed)
    else:
        mesh = omni_rgg(400, alpha=math.exp(logf), seed=seed)
    p = BeamParams(cell=cell, bins=bins, max_slots=slots)
    assert np.array_equal(edges_brute(mesh), edges_fast(mesh, p))


def test_coarsening_terminates_for_narrow_beams_and_tiny_budget():
    # Found in review: with the bin count at 1 the loop used to stop shrinking the grid.
    mesh = di_rgg(300, 0.0063, alpha=3.4e-6, seed=1)
    assert np.array_equal(edges_brute(mesh), edges_fast(mesh, BeamParams(max_slots=4096)))


def test_orientations_are_wrapped_and_points_checked():
    from skyloc.connectivity.graphs import Mesh

    base = df_rgg(600, 16, seed=4)
    for shift in (2 * math.pi, -4 * math.pi):
        moved = Mesh(base.points, base.orientations + shift, base.gain, base.alpha, base.r_o, base.c)
        assert np.array_equal(edges_brute(moved), edges_fast(moved))
    signed = Mesh(base.points, np.where(base.orientations > math.pi, base.orientations - 2 * math.pi,
                                        base.orientations), base.gain, base.alpha, base.r_o, base.c)
    assert np.array_equal(edges_fast(signed), edges_brute(base))
    with pytest.raises(ParameterError, match="unit-area disc"):
        Mesh(base.points * 1.5, base.orientations, base.gain, base.alpha, base.r_o, base.c)


def test_omni_pair_exactly_at_range_is_linked():
    # Found in review: sqrt(r2max)**2 can round below r2max; the full-range pass must not skip the pair.
    from skyloc.connectivity.graphs import Mesh

    base = omni_rgg(10, seed=0)
    found = 0
    for k in range(200):
        d = math.sqrt(base.r2max) * (1 - k * 1e-17)
        mesh = Mesh(np.array([[0.0, 0.0], [d, 0.0]]), np.zeros(2), base.gain, base.alpha, base.r_o, base.c)
        eb, ef = edges_brute(mesh), edges_fast(mesh)
        assert np.array_equal(eb, ef) and np.array_equal(eb, edges_naive(mesh))
        found += len(eb)
    assert found > 0


def test_small_buffers_resume_exactly():
    """Chunked builders (tiny buffers force many restarts) lose and repeat nothing."""
    mesh = df_rgg(3000, 64, alpha=3 * alpha_opt_fading(64), seed=3)
    ref = edges_brute(mesh)
    for method in ("fast", "naive", "brute"):
        chunks = list(iter_edges(mesh, method, chunk=500))
        if method != "naive":  # the naive grid has one cell here: its buffer grows to fit it
            assert len(chunks) > 1
            assert all(len(ci) <= max(500, mesh.m) for ci, _ in chunks)
        ei = np.concatenate([c[0] for c in chunks])
        ej = np.concatenate([c[1] for c in chunks])
        got = np.column_stack([np.minimum(ei, ej), np.maximum(ei, ej)])
        got = got[np.lexsort((got[:, 1], got[:, 0]))]
        assert np.array_equal(got, ref)


@pytest.mark.parametrize("mk", [lambda: df_rgg(1500, 16, alpha=0.5, seed=2),
                                lambda: di_rgg(1500, 0.3, alpha=0.2, seed=3)])
def test_kernel_predicate_matches_gain_functions(mk):
    """The kernel's cosine form of Eq. (6.7) equals the angle/gain-function form on all pairs."""
    mesh = mk()
    i, j = np.triu_indices(mesh.m, 1)
    mask = link_mask_reference(mesh, i, j)
    ref = np.column_stack([i[mask], j[mask]])
    got = edges_brute(mesh)
    # decisions may only differ on pairs within rounding of the threshold: allow none here
    assert np.array_equal(got, ref)


def test_nodes_in_unit_area_disc_and_orientations_uniform():
    mesh = df_rgg(50_000, 16, seed=0)
    r2 = np.sum(mesh.points ** 2, axis=1)
    assert r2.max() <= DISC_RADIUS ** 2
    assert np.mean(r2) == pytest.approx(DISC_RADIUS ** 2 / 2, rel=0.02)  # uniform in area
    assert 0 <= mesh.orientations.min() and mesh.orientations.max() < 2 * math.pi
    assert np.mean(mesh.orientations) == pytest.approx(math.pi, rel=0.02)


def test_interior_degree_is_log_m_plus_c_at_optimal_power():
    """Theorem 5 / Eq. (6.12): at alpha*, pi r^2 gamma m = log m + c neighbours on average."""
    m, c = 20_000, 1.0
    for mesh in (df_rgg(m, 16, c=c, seed=4), di_rgg(m, theta_of_n(16), c=c, seed=5)):
        e = edges_fast(mesh)
        deg = np.bincount(e.ravel(), minlength=m)
        inner = np.sqrt(np.sum(mesh.points ** 2, axis=1)) < DISC_RADIUS - mesh.max_range
        assert inner.sum() > 5000
        assert deg[inner].mean() == pytest.approx(math.log(m) + c, rel=0.05)


def test_components_union_find_equals_csgraph():
    mesh = df_rgg(4000, 32, alpha=0.7 * alpha_opt_fading(32), seed=11)
    e = edges_fast(mesh)
    a = component_labels(mesh.m, e)
    b = component_labels_reference(mesh.m, e)
    # same partition: a bijection between labels
    pairs = set(zip(a.tolist(), b.tolist()))
    assert len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))
    frac = largest_component_fraction(mesh.m, e)
    assert frac == pytest.approx(np.bincount(b).max() / mesh.m)
    res = connectivity(mesh.m, iter_edges(mesh, "fast", chunk=1000))
    assert res.edges == len(e) and res.largest_component_fraction == frac
    assert res.components == len(set(b.tolist()))


def test_components_trivial():
    assert largest_component_fraction(5, np.empty((0, 2), dtype=np.int64)) == pytest.approx(0.2)
    assert largest_component_fraction(4, np.array([[0, 1], [2, 3], [1, 2]])) == 1.0


def test_seed_reproducible():
    a, b = df_rgg(500, 16, seed=5), df_rgg(500, 16, seed=5)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.orientations, b.orientations)


def test_bad_inputs():
    with pytest.raises(ParameterError):
        df_rgg(1, 16)
    with pytest.raises(ParameterError):
        df_rgg(100, 16, alpha=-1.0)
    with pytest.raises(ParameterError):
        iter_edges(df_rgg(100, 16), "magic")
