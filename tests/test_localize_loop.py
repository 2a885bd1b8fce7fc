"""Closing the loop: simulated OMNI and DIR logs (drone errors, NLOS outliers) -> every truth within its
certified bound or the node flagged; an optimizing single-outlier adversary; fast vs the slow oracle;
the shipped example regenerated."""

from pathlib import Path

import numpy as np
import pytest

from skyloc.localize import (
    LocalizeOptions,
    localize_log,
    localize_records,
    localize_reference,
    read_range_log,
)
from skyloc.localize.certify import annulus_bounds
from skyloc.localize.rangelog import RECORD_DTYPE, write_range_log
from skyloc.localize.simlog import EXAMPLE, read_truth, simulate_log, write_example
from skyloc.mission.campaign import campaign_deployment
from skyloc.planning.dir import plan_dir
from skyloc.planning.omni import plan_omni
from skyloc.scenario import Area, Drone, Radio, Scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _world(gd, gh):
    return Scenario(Area(150, 110), Radio(r=80, eps_s=0.1), Drone(h=15, gamma_d=gd, gamma_h=gh))


def _log(tmp_path, protocol, gd, gh, nlos, n=30):
    world = _world(gd, gh)
    planner = plan_omni if protocol == "omni" else plan_dir
    plan_world = world if protocol == "omni" else Scenario(world.area, world.radio, Drone(15))
    plan = planner(plan_world, 1.0 if gd == 0 else 3.5, 5)
    nodes = campaign_deployment(world, n, 5, 0)
    log = simulate_log(plan, nodes, world, 17, protocol, nlos, seed=9)
    a = log.arrays
    p = tmp_path / f"{protocol}.csv"
    write_range_log(p, a["time"], a["node"], a["x"], a["y"], a["z"], a["range_"], a.get("orientation"))
    return p, log


def _harmful(log, path, eps, gd, gh):
    """Injected outliers that break the error model (the truth is outside their annulus)."""
    rec = read_range_log(path).records
    lo, _ = annulus_bounds(rec["range"], rec["z"], eps, gd, gh)
    names = read_range_log(path).node_names
    truth = np.array([log.truth[names[i]] for i in rec["node"]])
    rho = np.hypot(rec["x"] - truth[:, 0], rec["y"] - truth[:, 1])
    return set((rec["line"][log.nlos[rec["line"] - 2] & (lo > rho + 1e-6)]).tolist())


@pytest.mark.parametrize("protocol", ["omni", "dir"])
@pytest.mark.parametrize("gd, gh", [(0.0, 0.0), (0.5, 0.2)])
@pytest.mark.parametrize("nlos", [0.0, 0.08])
def test_every_truth_within_its_bound_or_flagged(tmp_path, protocol, gd, gh, nlos):
    path, log = _log(tmp_path, protocol, gd, gh, nlos)
    res = localize_log(path, LocalizeOptions(eps_s=0.1, gamma_d=gd, gamma_h=gh))
    injected = set((np.flatnonzero(log.nlos) + 2).tolist())
    harmful = _harmful(log, path, 0.1, gd, gh)
    found = {ln for d in res.nodes for ln in d["outlier_lines"]}
    broke = 0
    for d in res.nodes:
        tx, ty = log.truth[d["node"]]
        if d["x"] is None:
            assert d["flags"], d
            continue
        err = np.hypot(d["x"] - tx, d["y"] - ty)
        broke += err > d["bound_m"]
    missed = harmful - found
    print(f"{protocol} gd={gd} gh={gh}: {len(injected)} injected ({len(harmful)} beyond the model), "
          f"{len(found & injected)} found, {len(missed)} harmful missed, {len(found - injected)} false, "
          f"{sum(d['x'] is None for d in res.nodes)} unlocalized, {broke} bounds broken")
    assert broke == 0
    assert res.checked > 0
    if nlos:
        assert len(found & harmful) >= 0.9 * len(harmful)
    else:
        assert not found
        assert all(d["x"] is not None for d in res.nodes)


def test_optimizing_single_outlier_adversary_breaks_no_bound():
    """For each node and each range, the adversary tries every lengthening on a grid and keeps the one
    that pushes the estimate furthest outside its bound: never outside (tolerate = 1); with
    tolerate = 0 it succeeds, which is why one undetected outlier is tolerated."""
    world = Scenario(Area(120, 100), Radio(r=80, eps_s=0.1), Drone(h=15))
    plan = plan_dir(world, 1.0, 5)
    nodes = campaign_deployment(world, 12, 3, 0)[:7]
    log = simulate_log(plan, nodes, world, 11, "dir", 0.0, seed=5)
    a = log.arrays
    names = list(log.truth)
    base = np.zeros(len(a["time"]), RECORD_DTYPE)
    base["line"] = np.arange(len(base)) + 2
    base["node"] = [names.index(x) for x in a["node"]]
    for f, k in (("time", "time"), ("x", "x"), ("y", "y"), ("z", "z"), ("range", "range_"),
                 ("orientation", "orientation")):
        base[f] = a[k]
    base["quality"] = np.nan
    deltas = np.r_[np.linspace(0.2, 2, 7), 3.0, 6.0, 12.0, 20.0]
    parts, meta = [], []
    for j in range(len(names)):
        rows = np.flatnonzero(base["node"] == j)
        for i in rows:
            for dl in deltas:
                r = base[rows].copy()
                r["node"] = len(meta)
                r["range"][rows == i] += dl
                parts.append(r)
                meta.append(j)
    rec = np.concatenate(parts)
    margins = {}
    for tol in (1, 0):
        res = localize_records(rec, LocalizeOptions(tolerate=tol))
        m = [np.hypot(d["x"] - nodes[j][0], d["y"] - nodes[j][1]) - d["bound_m"]
             for d, j in zip(res, meta) if d["x"] is not None]
        margins[tol] = max(m)
    assert margins[1] < 0
    assert margins[0] > 0


def test_fast_path_agrees_with_the_slow_exact_oracle(tmp_path):
    """The oracle uses every range (not a certifying subset) and scipy least squares: a smaller region,
    so its bound is at most the fast one; the estimates agree; both contain the truth."""
    path, log = _log(tmp_path, "dir", 0.3, 0.1, 0.05, n=5)
    opts = LocalizeOptions(eps_s=0.1, gamma_d=0.3, gamma_h=0.1)
    L = read_range_log(path)
    fast = localize_records(L.records, opts, L.node_names)
    slow = localize_reference(L.records, opts)
    compared = 0
    for d in fast:
        ref = slow[L.node_names.index(d["node"])]
        tx, ty = log.truth[d["node"]]
        if ref["x"] is not None:
            assert np.hypot(ref["x"] - tx, ref["y"] - ty) <= ref["bound_m"] + 1e-9
        if d["x"] is None or ref["x"] is None:
            continue
        if set(d["outlier_lines"]) == set(ref["outlier_lines"]):
            assert np.hypot(d["x"] - ref["x"], d["y"] - ref["y"]) < 1e-5
            assert ref["bound_m"] <= d["bound_m"] + 1e-6
            compared += 1
    assert compared >= 3


def test_shipped_example_is_reproduced_and_certified(tmp_path):
    log = write_example(tmp_path / "range_log.csv", tmp_path / "range_log_truth.csv")
    assert (tmp_path / "range_log.csv").read_bytes() == (EXAMPLES / "range_log.csv").read_bytes()
    assert (tmp_path / "range_log_truth.csv").read_bytes() == (EXAMPLES / "range_log_truth.csv").read_bytes()
    assert 200 <= len(log.arrays["time"]) <= 600 and log.nlos.sum() > 0
    truth = read_truth(EXAMPLES / "range_log_truth.csv")
    res = localize_log(EXAMPLES / "range_log.csv",
                       LocalizeOptions(eps_s=EXAMPLE["eps_s"], gamma_d=EXAMPLE["gamma_d"], gamma_h=EXAMPLE["gamma_h"]))
    assert all(np.hypot(d["x"] - truth[d["node"]][0], d["y"] - truth[d["node"]][1]) <= d["bound_m"] for d in res.nodes)
