import numpy as np

from skyloc.mission.flight import pairs_in_range, pairs_in_range_reference, reach
from skyloc.scenario import Area, Drone, Radio, Scenario


def test_pairs_match_bruteforce_in_flight_order():
    rng = np.random.default_rng(1)
    W, P = rng.random((700, 2)) * 500, rng.random((300, 2)) * 500
    got = [np.concatenate(x) for x in zip(*pairs_in_range(W, P, 150.0, chunk_waypoints=64))]
    ref = pairs_in_range_reference(W, P, 150.0)
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    assert np.all(np.diff(got[0]) >= 0)


def test_reach_covers_position_errors():
    s = Scenario(Area(100, 100), Radio(r=150), Drone(h=15, gamma_d=1, gamma_h=0.5))
    assert reach(s) >= s.d_max + 1
