"""The DEM reader (issue 26, step 1): rasters written here with rasterio, sampled at local metres."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rasterio.transform import from_origin

from skyloc.exceptions import InputFileError, ParameterError
from skyloc.field.geodesy import LocalFrame
from skyloc.field.terrain import (
    DEFAULT_DEM_ACCURACY,
    FLAT_STATEMENT,
    FlatGround,
    bilinear,
    bilinear_reference,
    local_dem,
    open_dem,
    write_dem,
)

FRAME = LocalFrame(43.0921, 12.3884, 300.0)
BOUNDS = (-200.0, -200.0, 700.0, 700.0)
rng = np.random.default_rng(3)
PTS = rng.uniform(-150, 650, (400, 2))


def plane(x, y):
    return 300.0 + 0.10 * x - 0.03 * y


@pytest.mark.parametrize("crs", [None, "EPSG:4326", "EPSG:3035"])
def test_plane_is_exact_in_any_crs(tmp_path, crs):
    """A plane sampled bilinearly is the plane: UTM (default), geographic and LAEA Europe rasters."""
    p = local_dem(tmp_path / "plane.tif", FRAME, plane, BOUNDS, pixel=10.0, crs=crs)
    dem = open_dem(p, FRAME)
    err = np.abs(dem.height(PTS) - plane(*PTS.T))
    # exact up to the projection's non-linearity over a 10 m cell (and float32 storage: ~3e-5 m at 300 m)
    assert err.max() < 2e-3


def test_hill_and_bilinear_reference(tmp_path):
    def hill(x, y):
        return 200.0 + 15.0 * np.exp(-((x - 250) ** 2 + (y - 250) ** 2) / (2 * 60.0 ** 2))

    p = local_dem(tmp_path / "hill.tif", FRAME, hill, BOUNDS, pixel=5.0)
    dem = open_dem(p, FRAME)
    z = dem.height(PTS)
    X, Y = dem.raster_xy(PTS)
    ref = [bilinear_reference(dem.data, dem.transform, a, b) for a, b in zip(X, Y)]
    np.testing.assert_allclose(z, ref, rtol=0, atol=1e-9)
    assert np.abs(z - hill(*PTS.T)).max() < 0.05  # curvature of a 60 m hill over 5 m cells
    assert 214.95 < dem.height(np.array([250.0, 250.0])) <= 215.0  # bilinear never overshoots a peak


def test_cliff_is_interpolated_within_its_cells(tmp_path):
    """A 20 m cliff at x = 100: bilinear across one cell, exact on both sides beyond it."""
    p = local_dem(tmp_path / "cliff.tif", FRAME, lambda x, y: np.where(x < 100, 250.0, 270.0), BOUNDS, pixel=4.0)
    dem = open_dem(p, FRAME)
    z = dem.height(np.array([[80.0, 10.0], [120.0, 10.0], [100.0, 10.0]]))
    assert z[0] == pytest.approx(250.0) and z[1] == pytest.approx(270.0)
    assert 250.0 <= z[2] <= 270.0


def test_nodata_hole_refused_with_the_numbers(tmp_path):
    def holed(x, y):
        return np.where(np.hypot(x - 300, y - 300) < 30, -9999.0, 100.0)

    p = local_dem(tmp_path / "hole.tif", FRAME, holed, BOUNDS, pixel=5.0, nodata=-9999.0)
    dem = open_dem(p, FRAME)
    assert dem.height(np.array([[0.0, 0.0]]))[0] == pytest.approx(100.0)
    with pytest.raises(InputFileError, match=r"no valid height at 1 of 2 points .*x = 300.0 m, y = 300.0 m"):
        dem.height(np.array([[0.0, 0.0], [300.0, 300.0]]))


def test_outside_the_raster_refused(tmp_path):
    p = local_dem(tmp_path / "small.tif", FRAME, plane, (0, 0, 100, 100), pixel=5.0)
    dem = open_dem(p, FRAME)
    with pytest.raises(InputFileError, match="nodata or outside the raster"):
        dem.height(np.array([[900.0, 0.0]]))
    with pytest.raises(InputFileError, match="does not cover the field"):
        open_dem(p, FRAME, bounds=(5000, 5000, 6000, 6000))


def test_accuracy_from_metadata_default_or_user(tmp_path):
    p = local_dem(tmp_path / "a.tif", FRAME, plane, BOUNDS, tags={"VERTICAL_ACCURACY": "0.15 m"})
    assert open_dem(p, FRAME).accuracy == 0.15
    q = local_dem(tmp_path / "b.tif", FRAME, plane, BOUNDS)
    d = open_dem(q, FRAME)
    assert d.accuracy == DEFAULT_DEM_ACCURACY and "Copernicus" in d.accuracy_source
    assert open_dem(q, FRAME, accuracy=0.3).accuracy == 0.3
    with pytest.raises(ParameterError):
        open_dem(q, FRAME, accuracy=-1)


def test_window_read_matches_full_read(tmp_path):
    p = local_dem(tmp_path / "w.tif", FRAME, plane, BOUNDS, pixel=10.0)
    full, part = open_dem(p, FRAME), open_dem(p, FRAME, bounds=(0, 0, 300, 300))
    assert part.data.size < full.data.size
    q = rng.uniform(0, 300, (50, 2))
    np.testing.assert_allclose(part.height(q), full.height(q), atol=1e-9)


def test_unreadable_and_unreferenced(tmp_path):
    bad = tmp_path / "x.tif"
    bad.write_text("not a raster")
    with pytest.raises(InputFileError, match="Cannot read the DEM"):
        open_dem(bad, FRAME)
    p = write_dem(tmp_path / "nocrs.tif", np.zeros((4, 4)), from_origin(0, 4, 1, 1), None)
    with pytest.raises(InputFileError, match="no coordinate reference system"):
        open_dem(p, FRAME)


def test_bilinear_nan_neighbourhood():
    data = np.arange(16.0).reshape(4, 4)
    data[1, 1] = np.nan
    t = from_origin(0, 4, 1, 1)
    out = bilinear(data, t, np.array([0.6, 3.0, 3.5]), np.array([3.4, 1.0, 0.5]))
    assert math.isnan(out[0]) and np.isfinite(out[1:]).all()
    assert out[2] == pytest.approx(15.0)


def test_flat_ground():
    g = FlatGround(123.0)
    assert g.height(PTS).shape == (400,) and (g.height(PTS) == 123.0).all()
    assert g.statement == FLAT_STATEMENT == "assumes flat ground at the take-off altitude"
