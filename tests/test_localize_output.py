"""The per-node result dicts built from whole arrays equal the per-node loop they replace."""

import numpy as np
import pytest

import skyloc.localize.solve as solve
from skyloc.localize import LocalizeOptions, read_range_log, write_range_log
from skyloc.localize.simlog import simulate_log
from skyloc.mission.campaign import campaign_deployment
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario


def _records(tmp_path, protocol, nlos, extra_rows=True):
    world = Scenario(Area(150, 110), Radio(r=80, eps_s=0.1), Drone(h=15, gamma_d=0.3, gamma_h=0.1))
    planner = plan_omni if protocol == "omni" else plan_dir
    plan = planner(world if protocol == "omni" else Scenario(world.area, world.radio, Drone(15)), 3.0, 5)
    log = simulate_log(plan, campaign_deployment(world, 25, 5, 0), world, 17, protocol, nlos, seed=4)
    a = {k: np.asarray(v) for k, v in log.arrays.items()}
    if extra_rows:  # a node of 2 ranges, a node of 3 collinear ones, a node with an impossible range
        n0 = len(a["time"])
        add = {"time": np.arange(8.0) + 1e4, "node": ["few"] * 2 + ["line"] * 3 + ["bad"] * 3,
               "x": [0, 10, 0, 10, 20, 0, 40, 20], "y": [0, 0, 0, 0, 0, 0, 0, 40], "z": [15.0] * 8,
               "range_": [20, 20, 20, 18, 20, 25, 25, 60]}
        if "orientation" in a:
            add["orientation"] = [0] * 8
        a = {k: np.r_[a[k], np.asarray(add[k], dtype=a[k].dtype if k != "node" else object)] for k in add}
        assert len(a["time"]) == n0 + 8
    p = tmp_path / f"{protocol}.csv"
    write_range_log(p, a["time"], a["node"], a["x"], a["y"], a["z"], a["range_"], a.get("orientation"))
    return read_range_log(p)


@pytest.mark.parametrize("protocol, nlos, kw", [
    ("omni", 0.08, dict(precision=0.85)),
    ("dir", 0.05, dict(precision=1.3, secure=True)),
    ("omni", 0.0, dict(secure=True)),
])
def test_node_dicts_equal_the_per_node_reference(tmp_path, monkeypatch, protocol, nlos, kw):
    log = _records(tmp_path, protocol, nlos)
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.3, gamma_h=0.1, **kw)
    seen = []
    fast = solve.node_dicts
    monkeypatch.setattr(solve, "node_dicts", lambda o: seen.append(o) or fast(o))
    got = solve.localize_records(log.records, opts, log.node_names)
    ref = solve.node_dicts_reference(seen[0])
    assert got == ref
    assert [list(d) for d in got] == [list(d) for d in ref]  # the same keys in the same order (the JSON)
    assert [list(d.get("triple", ())) for d in got] == [list(d.get("triple", ())) for d in ref]
    flags = {f for d in got for f in d["flags"]}
    reasons = {d["reason"] for d in got}
    assert {"outliers" if nlos else "too_few_ranges", "too_few_ranges"} <= flags and len(reasons) >= 3
    if "precision" in kw:
        assert {"below_d_min", "above_precision"} & flags
    if kw.get("secure"):
        assert all("secure" in d for d in got)


def test_sort_and_duplicate_shortcuts_equal_the_general_sorts():
    from skyloc.localize.rangelog import RECORD_DTYPE, find_duplicates

    rng = np.random.default_rng(3)
    r = np.zeros(3000, RECORD_DTYPE)
    r["line"] = np.cumsum(rng.integers(1, 3, len(r)))
    r["node"] = rng.integers(0, 40, len(r))
    r["range"] = rng.integers(0, 5, len(r))  # many equal rows
    r["quality"] = np.where(rng.random(len(r)) < 0.5, np.nan, 1.0)
    assert np.array_equal(solve._by_node_then_line(r), np.lexsort((r["line"], r["node"])))
    shuffled = rng.permutation(len(r))
    dup, first = find_duplicates(r)                # rows in file order: the stable hash sort
    dup2, first2 = find_duplicates(r[shuffled])    # any order: the lexsort
    assert dup.sum() > 100
    assert np.array_equal(dup[shuffled], dup2) and np.array_equal(first[shuffled][dup2], first2[dup2])
    assert np.array_equal(solve._by_node_then_line(r[shuffled]), np.lexsort((r["line"][shuffled], r["node"][shuffled])))


def test_duplicate_kernel_equals_the_sort_reference():
    from skyloc.localize.rangelog import RECORD_DTYPE, find_duplicates, find_duplicates_reference

    rng = np.random.default_rng(11)
    for trial in range(6):
        m = int(rng.integers(2, 4000))
        r = np.zeros(m, RECORD_DTYPE)
        r["line"] = rng.permutation(m) + 2 if trial % 2 else np.arange(m) + 2
        for f, top in (("node", 5), ("time", 3), ("x", 3), ("range", 4), ("orientation", 2)):
            r[f] = rng.integers(-1 if f == "orientation" else 0, top, m)
        r["quality"] = np.where(rng.random(m) < 0.5, np.nan, rng.integers(0, 2, m))
        dup, first = find_duplicates(r)
        dup_r, first_r = find_duplicates_reference(r)
        assert dup.sum() > 0 or m < 50
        assert np.array_equal(dup, dup_r) and np.array_equal(first[dup], first_r[dup_r])


def test_selection_keys_kernel_equals_numpy_keys():
    from skyloc.localize.outliers import _keys, _keys_kernel

    rng = np.random.default_rng(8)
    n = 3000
    k = rng.integers(1, 200, n)
    node = np.repeat(np.arange(n), k)
    m = len(node)
    ref = rng.uniform(-500, 500, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, m)
    ang[::7] = np.pi / 6 * rng.integers(0, 12, len(ang[::7]))  # directions on the bin boundaries
    dist = rng.uniform(0, 150, m)
    wx, wy = ref[node, 0] - dist * np.cos(ang), ref[node, 1] - dist * np.sin(ang)
    wx[::11], wy[::13] = ref[node[::11], 0], ref[node[::13], 1]  # axis-aligned
    low = rng.uniform(0, 150, m)
    up = low + rng.uniform(0, 2, m)
    up[::101] = np.inf
    g = (low + up) / 2 + rng.normal(0, 0.5, m)
    with np.errstate(invalid="ignore"):  # the infinite upper bounds
        b_ref, key_ref = _keys(node, wx, wy, low, up, g, ref)
    offsets = np.r_[0, np.cumsum(k)]
    b, key = _keys_kernel(offsets, wx, wy, low, up, g, ref)
    assert np.array_equal(key, key_ref)
    # bins differ only on a boundary, where the two atan2 (numpy's is vectorized) differ in the last bit
    a = np.mod(np.arctan2(ref[node, 1] - wy, ref[node, 0] - wx), 2 * np.pi) / (np.pi / 6)
    near = np.abs(a - np.round(a)) < 1e-9
    diff = b != b_ref
    assert diff[~near].sum() == 0 and near.sum() > 10_000
    assert np.all(np.abs(b[diff] - b_ref[diff]) % 11 <= 1)  # neighbouring bins (11 and 0 wrap around)


def test_provably_long_kernel_equals_numpy_reference():
    rng = np.random.default_rng(2)
    n = 400
    k = rng.integers(1, 60, n)
    offsets = np.r_[0, np.cumsum(k)].astype(np.int64)
    m = int(offsets[-1])
    wx, wy = rng.uniform(-100, 100, m), rng.uniform(-100, 100, m)
    est = rng.uniform(-100, 100, (n, 2))
    node = np.repeat(np.arange(n), k)
    dist = np.hypot(est[node, 0] - wx, est[node, 1] - wy)
    low = np.maximum(dist + rng.normal(0, 2, m), 0)
    up = low + rng.uniform(0, 3, m)
    bnd = rng.uniform(0, 1.5, n)
    bnd[::9] = np.inf
    good = np.flatnonzero(rng.random(n) < 0.8)
    in_s, is_out = rng.random(m) < 0.1, rng.random(m) < 0.05
    a = solve._provably_long_rows(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up)
    b = solve._provably_long_rows_reference(offsets, good, in_s, is_out, est, bnd, wx, wy, low, up)
    assert a[0].sum() > 50 and a[1].sum() > 20
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
