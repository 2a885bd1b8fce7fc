"""The independent checker of ch. 5 paths (skyloc.secure.verification): its blocked evaluation of the
tolerance-circle samples gives the answers of one sample point at a time, and of a literal formula."""

import math

import numpy as np
import pytest

from skyloc.secure.verification import _disc_samples, _precise_ok, check_verification_path


def _literal_precise_ok(q, t, d_min, beta_min, tol):
    """Sec. 5.7 at one point q for one triangle t, with math: every vertex >= d_min, every angle between two
    lines q-v at least beta_min (an angle between lines: min(alpha, pi - alpha))."""
    d = [math.dist(q, v) for v in t]
    if d_min > 0 and min(d) < d_min - tol:
        return False
    if beta_min > 0:
        for i, j in ((0, 1), (1, 2), (0, 2)):
            u = [(t[i][k] - q[k]) / max(d[i], 1e-300) for k in (0, 1)]
            v = [(t[j][k] - q[k]) / max(d[j], 1e-300) for k in (0, 1)]
            a = math.acos(min(1.0, max(-1.0, u[0] * v[0] + u[1] * v[1])))
            if min(a, math.pi - a) < beta_min - 1e-7:
                return False
    return True


@pytest.mark.parametrize("d_min,beta_min", [(20.0, math.radians(40)), (0.0, math.radians(40)), (20.0, 0.0)])
def test_a_block_of_sample_points_gives_the_one_point_answers(d_min, beta_min):
    rng = np.random.default_rng(7)
    tri = rng.uniform(-120, 120, (300, 3, 2))
    qs = _disc_samples(np.array([3.0, -2.0]), 5.0)
    block = _precise_ok(qs, tri, d_min, beta_min, 1e-6)
    assert block.shape == (len(qs), len(tri))
    assert 0 < block.sum() < block.size                       # both answers occur
    for s, q in enumerate(qs):
        assert np.array_equal(block[s], _precise_ok(q[None], tri, d_min, beta_min, 1e-6)[0])
    for s in range(0, len(qs), 16):
        for k in range(0, len(tri), 7):
            assert block[s, k] == _literal_precise_ok(qs[s], tri[k], d_min, beta_min, 1e-6)


def test_the_checker_rejects_a_triangle_failing_at_one_sample_point_only():
    """A triangle that meets beta_min at the prior and on most of the tolerance circle but not at one
    sample point is rejected (the blocked samples keep the whole circle's verdict)."""
    p = np.array([0.0, 0.0])
    r_tol, bmin = 1.0, math.radians(40)
    qs = _disc_samples(p, r_tol)
    best = None
    for scale in np.linspace(3.0, 30.0, 400):        # shrink a regular triangle until some samples fail
        ang = np.pi / 2 + np.array([0.0, 2.2, 4.2])
        t = scale * np.stack([np.cos(ang), np.sin(ang)], 1)
        ok = _precise_ok(qs, t[None], 0.0, bmin, 1e-6)[:, 0]
        if ok[0] and 0 < (~ok).sum() <= 3:
            best = t
            break
    assert best is not None
    chk = check_verification_path(best, p[None], 150, 30, r_tol, 0.0, bmin)
    assert not chk["ok"] and chk["failures"] == [0]
    assert check_verification_path(best, p[None], 150, 30, r_tol, 0.0, 0.0)["ok"]
