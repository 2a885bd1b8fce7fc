import numpy as np
import pytest

from skyloc.model.errors import ground_error_worst
from skyloc.model.ranging import keyed_uniforms, measure, measure_keyed
from skyloc.scenario import Drone, Radio


def test_noise_free_is_exact():
    w = np.zeros((4, 2))
    p = np.array([[10, 0], [20, 5], [0, 30], [100, 100.0]])
    m = measure(w, p, Drone(h=15), Radio(eps_s=0.0), np.random.default_rng(0))
    assert np.allclose(m.ground, np.hypot(*p.T))
    assert not m.below.any()
    assert list(m.in_range) == [True, True, True, True]
    m2 = measure(w, p, Drone(h=15), Radio(r=50, eps_s=0.0), np.random.default_rng(0))
    assert list(m2.in_range) == [True, True, True, False]


def test_uniform_instrumental_error_bounds_slant():
    rng = np.random.default_rng(1)
    p = np.column_stack([rng.uniform(0, 100, 5000), np.zeros(5000)])
    m = measure(np.zeros(2), p, Drone(h=10), Radio(eps_s=0.1), rng)
    true_slant = np.hypot(p[:, 0], 10.0)
    err = m.slant - true_slant
    assert np.all(np.abs(err) <= 0.1 + 1e-12)
    assert err.min() < -0.09 and err.max() > 0.09  # spans the interval


def test_below_altitude_flagged_not_nan():
    # Node right below the drone with a negative instrumental error: s' < h.
    m = measure_keyed(np.zeros((200, 2)), np.zeros((200, 2)), np.arange(200), np.zeros(200, int),
                      Drone(h=5), Radio(eps_s=0.1), key=3)
    assert m.below.any() and not np.isnan(m.ground).any()
    assert np.all(m.ground[m.below] == 0)


def test_no_simulated_error_exceeds_exact_worst_case():
    rng = np.random.default_rng(2)
    d = rng.uniform(0, 60, 20000)
    p = np.column_stack([d, np.zeros_like(d)])
    drone, radio = Drone(h=15, gamma_d=1.2, gamma_h=0.2), Radio(eps_s=0.1)
    m = measure(np.zeros(2), p, drone, radio, rng)
    assert np.all(np.abs(m.ground - d) <= ground_error_worst(d, 15, 0.1, 1.2, 0.2) + 1e-9)


def test_keyed_noise_independent_of_order_and_batching():
    rng = np.random.default_rng(3)
    W = rng.random((50, 2)) * 100
    P = rng.random((40, 2)) * 100
    wi, ni = np.meshgrid(np.arange(50), np.arange(40), indexing="ij")
    wi, ni = wi.ravel(), ni.ravel()
    d = Drone(h=15, gamma_d=1, gamma_h=0.5)
    full = measure_keyed(W[wi], P[ni], wi, ni, d, Radio(), key=99)
    perm = rng.permutation(len(wi))
    part = measure_keyed(W[wi[perm]], P[ni[perm]], wi[perm], ni[perm], d, Radio(), key=99)
    assert np.array_equal(full.slant[perm], part.slant)
    other = measure_keyed(W[wi], P[ni], wi, ni, d, Radio(), key=100)
    assert not np.allclose(full.slant, other.slant)


def test_keyed_uniforms_look_uniform():
    u = keyed_uniforms(7, np.arange(200000) % 13, np.arange(200000))
    assert u.shape == (4, 200000)
    assert np.all((u >= 0) & (u < 1))
    assert np.allclose(u.mean(1), 0.5, atol=0.005)
    assert np.allclose(np.corrcoef(u)[np.triu_indices(4, 1)], 0, atol=0.01)


def test_gaussian_option():
    rng = np.random.default_rng(4)
    p = np.column_stack([np.full(20000, 50.0), np.zeros(20000)])
    m = measure(np.zeros(2), p, Drone(h=0), Radio(eps_s=0.3, error="gaussian"), rng)
    assert np.std(m.slant - 50) == pytest.approx(0.1, rel=0.05)


def test_measure_keyed_at_refuses_indices_out_of_bounds():
    """The bounds are checked before the kernel runs (not per pair inside it), for every index."""
    from skyloc.model.ranging import measure_keyed_at

    W, P = np.zeros((4, 2)), np.ones((3, 2))
    ok = measure_keyed_at(W, P, [0, 3], [2, 0], Drone(15), Radio(150, 0.1), key=1)
    assert ok.slant.shape == (2,)
    for wi, ni in (([0, 4], [0, 0]), ([-1, 0], [0, 0]), ([0, 0], [3, 0]), ([0, 0], [0, -2])):
        with pytest.raises(IndexError, match="1 waypoint or node indices are out of bounds"):
            measure_keyed_at(W, P, wi, ni, Drone(15), Radio(150, 0.1), key=1)
