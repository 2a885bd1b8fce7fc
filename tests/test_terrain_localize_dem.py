"""``skyloc localize --dem`` (issue 26): each node's ground from the DEM, iterated; the DEM in the certified bound.

Rasters are written with rasterio in tmp_path (a slope with a hill in UTM, the same in WGS84 degrees, a
nodata hole); logs are simulated inside the error model over them (nodes on the DEM + a DEM error within
its accuracy + an antenna height, the drone within gamma_d / gamma_h of its logged position).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import run_cli

from skyloc.field.geodesy import LocalFrame
from skyloc.field.terrain import FLAT_STATEMENT, local_dem, open_dem
from skyloc.field.terrain_localize import ground_range, ground_range_reference
from skyloc.localize import LocalizeOptions, localize_log, write_range_log
from skyloc.localize.terrain import localize_log_on_dem, simulate_log_on_dem

FRAME = LocalFrame(43.0921, 12.3884, 300.0)
ORIGIN = "43.0921,12.3884,300"
BOX = (-250.0, -250.0, 350.0, 350.0)


def slope_hill(x, y):
    """300 m + 10 % along x + a 15 m hill (sigma 30 m) at (60, 50)."""
    return 300.0 + 0.10 * x + 15.0 * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / (2 * 30.0 ** 2))


_run = run_cli


@pytest.fixture(scope="module")
def rasters(tmp_path_factory):
    d = tmp_path_factory.mktemp("dem")
    utm = local_dem(d / "utm.tif", FRAME, slope_hill, BOX, pixel=5.0)
    geo = local_dem(d / "geo.tif", FRAME, slope_hill, BOX, pixel=4.0, crs="EPSG:4326")
    # a hole of nodata (-9999) around (60, 50), where nodes stand
    hole = local_dem(d / "hole.tif", FRAME, lambda x, y: np.where(np.hypot(x - 60, y - 50) < 12, -9999.0,
                                                                  slope_hill(x, y)), BOX, pixel=5.0, nodata=-9999.0)
    return {"utm": str(utm), "geo": str(geo), "hole": str(hole), "dir": d}


def _log(path, dem, n=30, seed=0, antenna=(0.0, 2.0), gamma=1.0):
    """A log over the DEM: a 20 m grid of waypoints flown 40 m above the ground, every pair within 120 m."""
    xs, ys = np.meshgrid(np.arange(-20.0, 141.0, 20.0), np.arange(-20.0, 121.0, 20.0))
    w = np.column_stack([xs.ravel(), ys.ravel()])
    z = dem.height(w) + 40.0
    nodes = np.random.default_rng(seed).uniform([0, 0], [120, 100], (n, 2))
    a = simulate_log_on_dem(w, z, nodes, dem, 120.0, 0.10, gamma, gamma, antenna, seed=seed + 1)
    write_range_log(path, a["time"], a["node"], a["x"], a["y"], a["z"], a["range_"])
    return {f"N{j}": p for j, p in enumerate(a["truth"])}


def _errors(res, truth):
    loc = [d for d in res.nodes if d["x"] is not None]
    err = np.array([np.hypot(d["x"] - truth[d["node"]][0], d["y"] - truth[d["node"]][1]) for d in loc])
    bound = np.array([d["bound_m"] for d in loc])
    return err, bound


@pytest.mark.parametrize("kind", ["utm", "geo"])
def test_ground_range_holds_the_dem_over_every_disc(rasters, kind):
    dem = open_dem(rasters[kind], FRAME, 0.0)
    rng = np.random.default_rng(3)
    c = rng.uniform(-50, 150, (40, 2))
    rad = rng.uniform(0.5, 30.0, 40)
    lo, hi = ground_range(dem, c, rad)
    for j in range(40):
        # the vectorized candidates equal the one-disc reference
        r_lo, r_hi = ground_range_reference(dem, c[j], rad[j])
        assert lo[j] == pytest.approx(r_lo, abs=1e-9) and hi[j] == pytest.approx(r_hi, abs=1e-9)
        # and hold the (bilinear) DEM at dense points of the disc; tight: the box's corners stick out of the
        # disc by 0.42 R at most, on slopes below 0.5
        t = rng.uniform(0, 2 * np.pi, 400)
        q = c[j] + rad[j] * np.sqrt(rng.uniform(size=400))[:, None] * np.column_stack([np.cos(t), np.sin(t)])
        g = dem.height(np.vstack([q, c[j]]))
        assert lo[j] <= g.min() + 1e-9 and g.max() <= hi[j] + 1e-9
        assert hi[j] - lo[j] <= (g.max() - g.min()) + 2 * 0.5 * 0.45 * rad[j] + 0.2


def test_localize_on_a_slope_and_a_hill_keeps_every_bound(rasters, tmp_path):
    dem = open_dem(rasters["utm"], FRAME, 0.1)
    truth = _log(tmp_path / "log.csv", dem)
    res = localize_log_on_dem(tmp_path / "log.csv", dem, LocalizeOptions(), frame=FRAME)
    err, bound = _errors(res, truth)
    t = res.to_dict()["terrain"]
    assert t["converged"] and t["rounds"] >= 2 and t["dem_accuracy_m"] == 0.1
    assert len(err) == len(truth) and np.all(err <= bound)
    # the ground each node was given is the DEM around its estimate: over the box of the disc of its bound
    # (slopes up to ~0.45 here)
    for d in res.nodes:
        lo, hi = d["ground_range_m"]
        assert lo - 1e-9 <= d["ground_m"] <= hi + 1e-9 and hi - lo < 2 * 0.45 * 1.42 * d["bound_m"] + 0.2
    # the flat localizer on the same log: the relief (up to 27 m) is far beyond its 2 m node height, so its
    # model refuses most nodes (ranges it cannot explain) -- what --dem changes
    flat = localize_log(tmp_path / "log.csv", LocalizeOptions(), frame=FRAME)
    assert sum(d["x"] is not None for d in flat.nodes) < len(truth) // 2
    assert flat.to_dict()["terrain"] == FLAT_STATEMENT


def test_the_dem_accuracy_widens_the_bound_and_is_honoured(rasters, tmp_path):
    dem = open_dem(rasters["utm"], FRAME, 0.1)
    truth = _log(tmp_path / "log.csv", dem, n=15, seed=4, antenna=(0.0, 0.0), gamma=0.2)
    opts = LocalizeOptions(gamma_d=0.2, gamma_h=0.2, node_height_max=0.0)
    tight = localize_log_on_dem(tmp_path / "log.csv", dem, opts, frame=FRAME)
    loose = localize_log_on_dem(tmp_path / "log.csv", rasters["utm"], opts, dem_accuracy=1.5, frame=FRAME)
    e1, b1 = _errors(tight, truth)
    e2, b2 = _errors(loose, truth)
    assert np.all(e1 <= b1) and np.all(e2 <= b2) and len(e2) == len(truth)
    assert np.median(b2) > np.median(b1) + 0.1
    # the DEM error the log was drawn with (0.1 m) is inside both accuracies


def test_secure_verdict_runs_over_relief(rasters, tmp_path):
    dem = open_dem(rasters["utm"], FRAME, 0.1)
    truth = _log(tmp_path / "log.csv", dem, n=10, seed=6)
    res = localize_log_on_dem(tmp_path / "log.csv", dem, LocalizeOptions(secure=True), frame=FRAME)
    err, bound = _errors(res, truth)
    assert np.all(err <= bound)
    assert all("secure" in d for d in res.nodes)


def test_cli_json_and_flat_statement(rasters, tmp_path):
    dem = open_dem(rasters["utm"], FRAME, 0.1)
    _log(tmp_path / "log.csv", dem, n=8, seed=8)
    code, out, err = _run(["localize", str(tmp_path / "log.csv"), "--dem", rasters["utm"], "--dem-accuracy",
                           "0.1", "--origin", ORIGIN, "--json"])
    assert code == 0, err
    d = json.loads(out)
    assert d["terrain"]["terrain"].startswith("ground from the DEM utm.tif") and d["terrain"]["converged"]
    assert any(w.startswith("terrain: ground from the DEM") for w in d["assumptions"]["world"])
    code, out, _ = _run(["localize", str(tmp_path / "log.csv"), "--json"])
    d = json.loads(out)
    assert d["terrain"] == FLAT_STATEMENT and any(FLAT_STATEMENT in w for w in d["assumptions"]["world"])
    code, out, _ = _run(["localize", str(tmp_path / "log.csv")])
    assert f"terrain: {FLAT_STATEMENT}." in out


@pytest.mark.parametrize("argv,needle", [
    (["--dem", "{hole}", "--origin", ORIGIN], "has nodata where"),
    (["--dem", "{utm}"], "--dem needs --origin"),
    (["--dem-accuracy", "1"], "--dem-accuracy is the accuracy of a --dem"),
    (["--dem", "{utm}", "--origin", ORIGIN, "--dem-accuracy", "-1"], "--dem-accuracy must be >= 0"),
    (["--dem", "{missing}", "--origin", ORIGIN], "Cannot read the DEM"),
])
def test_bad_input_is_one_line_exit_2(rasters, tmp_path, argv, needle):
    dem = open_dem(rasters["utm"], FRAME, 0.1)
    _log(tmp_path / "log.csv", dem, n=8, seed=9)
    paths = {"hole": rasters["hole"], "utm": rasters["utm"], "missing": str(tmp_path / "nope.tif")}
    code, _, err = _run(["localize", str(tmp_path / "log.csv"), *[a.format(**paths) for a in argv]])
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_the_kernel_over_relief_agrees_with_the_slow_oracle(rasters, tmp_path):
    """localize_records and localize_reference take the same per-node ground (node_heights)."""
    from dataclasses import replace

    from skyloc.localize import localize_records, localize_reference, read_range_log

    dem = open_dem(rasters["utm"], FRAME, 0.1)
    truth = _log(tmp_path / "log.csv", dem, n=12, seed=11)
    res = localize_log_on_dem(tmp_path / "log.csv", dem, LocalizeOptions(), frame=FRAME, max_iter=2)
    opts = replace(LocalizeOptions(), ground=res.options.ground)
    L = read_range_log(tmp_path / "log.csv")
    fast = localize_records(L.records, opts, L.node_names)
    slow = localize_reference(L.records, opts, L.node_names)
    compared = 0
    for d in fast:
        ref = slow[L.node_names.index(d["node"])]
        if ref["x"] is not None:
            assert np.hypot(ref["x"] - truth[d["node"]][0], ref["y"] - truth[d["node"]][1]) <= ref["bound_m"] + 1e-9
        if d["x"] is not None and ref["x"] is not None and set(d["outlier_lines"]) == set(ref["outlier_lines"]):
            assert np.hypot(d["x"] - ref["x"], d["y"] - ref["y"]) < 1e-5 and ref["bound_m"] <= d["bound_m"] + 1e-6
            compared += 1
    assert compared >= 6


def test_secure_threat_model_over_relief(rasters):
    """z_max over a DEM: the antenna above the local ground + the relief above the take-off (+ accuracy)."""
    from skyloc.field.terrain import FlatGround
    from skyloc.secure.threat import FIELD, over_relief

    dem = open_dem(rasters["utm"], FRAME, 0.1)
    area = [[0.0, 0.0], [120.0, 100.0]]
    m = over_relief(FIELD, dem, area)
    xs, ys = np.meshgrid(np.linspace(-40, 160, 81), np.linspace(-40, 140, 73))
    top = dem.height(np.stack([xs, ys], -1)).max()  # (the disc around the area reaches beyond it)
    relief = top - dem.height(np.zeros((1, 2)))[0]
    assert m.node_height_max >= FIELD.node_height_max + relief + 0.1 - 1e-9
    assert m.node_height_max <= FIELD.node_height_max + relief + 0.1 + 0.5 * 10  # one 5 m pixel of slack each side
    a = m.assumptions()
    assert m.name == "custom" and a["terrain"].startswith("ground from the DEM utm.tif")
    assert a["parameters"]["node_height_max"] == m.node_height_max
    # flat ground: the budget stays, and the outputs say what it assumes
    flat = over_relief(FIELD, FlatGround(300.0), area)
    assert flat == FIELD and FIELD.assumptions()["terrain"] == FLAT_STATEMENT
    assert any("flat ground" in c for c in FIELD.assumptions()["adversary_can"])


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_property_random_slopes_and_hills_keep_every_bound(tmp_path_factory):
    """Random slopes (up to 20 %) and hills (up to 20 m): every localized node is within its certified bound."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    @settings(max_examples=5, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(sx=st.floats(-0.2, 0.2), sy=st.floats(-0.2, 0.2), hill=st.floats(-20, 20), sigma=st.floats(15, 60),
           acc=st.sampled_from([0.0, 0.1, 0.5]), seed=st.integers(0, 1000))
    def check(sx, sy, hill, sigma, acc, seed):
        d = tmp_path_factory.mktemp("p")

        def fn(x, y):
            return 200.0 + sx * x + sy * y + hill * np.exp(-((x - 60) ** 2 + (y - 50) ** 2) / (2 * sigma ** 2))

        dem = open_dem(local_dem(d / "r.tif", FRAME, fn, BOX, pixel=5.0), FRAME, acc)
        truth = _log(d / "log.csv", dem, n=12, seed=seed)
        res = localize_log_on_dem(d / "log.csv", dem, LocalizeOptions(), frame=FRAME)
        err, bound = _errors(res, truth)
        assert len(err) >= 6 and np.all(err <= bound + 1e-9)

    check()
