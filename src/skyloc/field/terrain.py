"""Ground elevation under the field: a DEM read with rasterio, or flat ground (issue 26).

Everything else asks one object, a :class:`Ground`, for the ground height (m AMSL) at local-metre
points of a :class:`~skyloc.field.geodesy.LocalFrame`:

* :class:`DEM` -- a raster rasterio reads (GeoTIFF, ...) in any CRS. Local metres -> WGS84
  (the frame) -> the raster's CRS (pyproj), then **bilinear** interpolation between the four
  pixel centres around the point. A point whose four cells are not all valid (nodata, NaN,
  outside the raster) is refused with the numbers (:class:`~skyloc.exceptions.InputFileError`).
* :class:`FlatGround` -- the thesis's flat field (Sec. 7.2) at the take-off altitude, the same
  interface; ``statement`` is the one shared phrase :data:`FLAT_STATEMENT`.

**Vertical accuracy** (``accuracy``, the ``dem_accuracy`` of the outputs): a bound on the DEM's
error *relative to its value at the take-off point* over the field (the drone's altitude is
referenced to the take-off, so a constant bias cancels). It is taken from the file's metadata
(a tag ``DEM_ACCURACY``, ``VERTICAL_ACCURACY`` or ``VERTICAL_ACCURACY_M``, metres) if present, else
:data:`DEFAULT_DEM_ACCURACY` = 2 m: the *relative* vertical accuracy specified for the Copernicus
DEM GLO-30 (< 2 m point-to-point, 90 % linear error, slopes <= 20 %; Copernicus DEM Product
Handbook, AIRBUS, 2020, Table "Accuracy requirements"); its absolute accuracy is < 4 m LE90 and
SRTM's 16 m LE90 (Rodriguez et al., "A global assessment of the SRTM performance", PE&RS 72(3),
2006, measured 6-9 m). An LE90 figure is not a worst-case bound: a user with a survey DEM (lidar,
RMSE_z ~ 0.1 m) states ``--dem-accuracy``; the design treats the value as a bound (like gamma_h).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..exceptions import InputFileError, ParameterError

if TYPE_CHECKING:  # an annotation only: pyproj is not loaded by the flat plan commands (issue 27)
    import rasterio.crs
    from affine import Affine
    from numpy.typing import ArrayLike
    from pyproj import Transformer

    from .geodesy import LocalFrame

__all__ = ["Ground", "DEM", "FlatGround", "FLAT_STATEMENT", "DEFAULT_DEM_ACCURACY", "open_dem", "write_dem",
           "local_dem", "bilinear", "bilinear_reference"]

#: The one phrase every output that claims a guarantee without terrain data carries (JSON key ``terrain``).
FLAT_STATEMENT = "assumes flat ground at the take-off altitude"

#: Default vertical accuracy (m) when the file states none: Copernicus GLO-30's relative LE90 (module doc).
DEFAULT_DEM_ACCURACY = 2.0

_ACCURACY_TAGS = ("dem_accuracy", "vertical_accuracy", "vertical_accuracy_m")
_FEET = {"ft", "foot", "feet", "us survey foot", "ftus", "us_survey_foot"}


class Ground(Protocol):
    """What planning, simulation, export and localization ask of the terrain."""

    @property
    def accuracy(self) -> float:
        """Vertical accuracy (m) of the heights."""

    @property
    def flat(self) -> bool:
        """Whether this is the thesis's flat ground (no terrain data)."""

    def height(self, xy: ArrayLike) -> np.ndarray:
        """Ground height (m AMSL) at local-metre points ``xy`` (..., 2)."""

    @property
    def statement(self) -> str:
        """What a guarantee made on this ground assumes (``terrain`` in the JSON)."""

    @property
    def pixel_m(self) -> float:
        """Spacing (m) of the ground's information (a DEM's pixel; infinite for flat ground)."""


@dataclass(frozen=True)
class FlatGround:
    """Flat ground at ``altitude`` m AMSL (the thesis's field, Sec. 7.2): the same interface as :class:`DEM`."""

    altitude: float = 0.0
    accuracy: float = 0.0
    flat: bool = True

    def height(self, xy: ArrayLike) -> np.ndarray:
        """``altitude`` everywhere."""
        p = np.asarray(xy, float)
        return np.full(p.shape[:-1], float(self.altitude))

    @property
    def statement(self) -> str:
        """:data:`FLAT_STATEMENT`."""
        return FLAT_STATEMENT

    @property
    def pixel_m(self) -> float:
        """No grid: infinite."""
        return math.inf


@dataclass(frozen=True, eq=False)
class DEM:
    """A raster DEM sampled bilinearly at local-metre points of ``frame`` (module docstring).

    Build with :func:`open_dem`. ``data`` is the (rows, cols) float grid (NaN = nodata) of the window
    read, ``transform`` its affine (pixel corner -> raster CRS), ``crs`` the raster's CRS.
    """

    data: np.ndarray
    transform: Affine
    crs: rasterio.crs.CRS  # Any to mypy: rasterio ships no type information
    frame: LocalFrame
    accuracy: float
    source: str = ""
    accuracy_source: str = ""
    flat: bool = False
    _to_raster: Transformer = field(init=False, repr=False)  # set by __post_init__ from ``crs``

    def __post_init__(self) -> None:
        from pyproj import Transformer

        object.__setattr__(self, "_to_raster", Transformer.from_crs("EPSG:4326", self.crs, always_xy=True))

    @property
    def statement(self) -> str:
        """Which DEM and how accurate (the ``terrain`` of the JSON)."""
        return (f"ground from the DEM {Path(self.source).name or '(in memory)'} "
                f"(vertical accuracy {self.accuracy:g} m, {self.accuracy_source})")

    @property
    def pixel_m(self) -> float:
        """Largest pixel side in metres near the origin (the spacing of the grid's information)."""
        a, e = abs(self.transform.a), abs(self.transform.e)
        if self.crs.is_geographic:
            lat = math.radians(self.frame.origin_lat)
            return max(a * 111_320.0 * math.cos(lat), e * 110_574.0)
        return max(a, e)

    def raster_xy(self, xy: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Local metres -> coordinates in the raster's CRS (through WGS84)."""
        lat, lon = self.frame.to_wgs84(np.asarray(xy, float).reshape(-1, 2))
        return self._to_raster.transform(np.asarray(lon, float), np.asarray(lat, float))

    def height(self, xy: ArrayLike) -> np.ndarray:
        """Bilinear ground height (m AMSL) at ``xy`` (..., 2) local metres; refuses nodata with the numbers."""
        p = np.asarray(xy, float)
        shape = p.shape[:-1]
        X, Y = self.raster_xy(p)
        out = bilinear(self.data, self.transform, X, Y)
        bad = ~np.isfinite(out)
        if bad.any():
            q = p.reshape(-1, 2)[np.flatnonzero(bad)[0]]
            raise InputFileError(
                f"The DEM {Path(self.source).name} has no valid height at {int(bad.sum())} of {bad.size} points "
                f"needed (first at x = {q[0]:.1f} m, y = {q[1]:.1f} m of the local frame: nodata or outside the "
                "raster): use a DEM that covers the field and the route with no holes, or fill them (gdal_fillnodata).")
        return out.reshape(shape)


def _affine(t, x, y):
    """``t * (x, y)`` for arrays (the affine's coefficients, without the deprecated ``*`` operator)."""
    return t.a * x + t.b * y + t.c, t.d * x + t.e * y + t.f


def bilinear(data: np.ndarray, transform: Affine, X: ArrayLike, Y: ArrayLike) -> np.ndarray:
    """Bilinear interpolation of ``data`` between pixel centres at raster-CRS points (X, Y).

    NaN where any of the four cells is NaN or outside the grid. Hand-written (a few numpy lines)
    because rasterio's ``sample`` is nearest-neighbour and scipy's ``map_coordinates`` would
    spread NaN holes by its spline prefilter; tested against :func:`bilinear_reference`.
    """
    inv = ~transform
    col, row = _affine(inv, np.asarray(X, float), np.asarray(Y, float))
    fc, fr = np.asarray(col) - 0.5, np.asarray(row) - 0.5  # pixel-centre coordinates
    n_r, n_c = data.shape
    ok = (fc >= 0) & (fr >= 0) & (fc <= n_c - 1) & (fr <= n_r - 1)
    # the cell whose lower corner is floor(fc), the last cell for a point on the last centre line
    c0 = np.clip(np.floor(np.where(ok, fc, 0)), 0, n_c - 2).astype(np.int64)
    r0 = np.clip(np.floor(np.where(ok, fr, 0)), 0, n_r - 2).astype(np.int64)
    tc, tr = fc - c0, fr - r0
    cc, rr = c0, r0
    z00, z01 = data[rr, cc], data[rr, cc + 1]
    z10, z11 = data[rr + 1, cc], data[rr + 1, cc + 1]
    out = (z00 * (1 - tc) * (1 - tr) + z01 * tc * (1 - tr) + z10 * (1 - tc) * tr + z11 * tc * tr)
    return np.where(ok, out, np.nan)


def bilinear_reference(data: np.ndarray, transform: Affine, x: float, y: float) -> float:
    """One point, literally: the four pixel centres around (x, y) and the bilinear formula."""
    col, row = _affine(~transform, x, y)
    fc, fr = col - 0.5, row - 0.5
    c0 = min(max(int(math.floor(fc)), 0), data.shape[1] - 2)
    r0 = min(max(int(math.floor(fr)), 0), data.shape[0] - 2)
    if not (0 <= fc <= data.shape[1] - 1 and 0 <= fr <= data.shape[0] - 1):
        return math.nan
    u, v = fc - c0, fr - r0
    q = data[r0:r0 + 2, c0:c0 + 2]
    return float(q[0, 0] * (1 - u) * (1 - v) + q[0, 1] * u * (1 - v) + q[1, 0] * (1 - u) * v + q[1, 1] * u * v)


def _metadata_accuracy(tags: dict) -> float | None:
    for k, v in tags.items():
        if k.lower() in _ACCURACY_TAGS:
            try:
                a = float(str(v).split()[0])
            except ValueError:
                continue
            if math.isfinite(a) and a >= 0:
                return a
    return None


def open_dem(path: str | Path, frame: LocalFrame, accuracy: float | None = None,
             bounds: tuple[float, float, float, float] | None = None, band: int = 1) -> DEM:
    """Read a DEM for ``frame``: the window covering ``bounds`` (local xmin, ymin, xmax, ymax, m) or all.

    Parameters
    ----------
    path : a raster rasterio reads (GeoTIFF, ...), any CRS, heights in metres (feet are converted
        when the band's unit says so); the band's scale/offset are applied, nodata becomes NaN.
    frame : the local frame the plan is in (its origin lat/lon; heights are AMSL).
    accuracy : vertical accuracy (m); default the file's metadata, else :data:`DEFAULT_DEM_ACCURACY`.
    bounds : the local-metre box the caller will sample (read with a 2-pixel margin).

    Raises
    ------
    InputFileError
        unreadable file, no CRS, or ``bounds`` outside the raster.
    ParameterError
        negative ``accuracy``.
    """
    import rasterio
    from rasterio.windows import Window, from_bounds

    p = Path(path)
    try:
        ds = rasterio.open(p)
    except (rasterio.errors.RasterioIOError, OSError) as e:
        raise InputFileError(f"Cannot read the DEM {p}: {e}. Give a GeoTIFF (or a raster GDAL reads).") from e
    with ds:
        if ds.crs is None:
            raise InputFileError(f"The DEM {p.name} has no coordinate reference system: georeference it "
                                 "(gdal_edit.py -a_srs EPSG:...).")
        win = Window(0, 0, ds.width, ds.height)
        if bounds is not None:
            probe = DEM(np.zeros((2, 2)), ds.transform, ds.crs, frame, 0.0, str(p))
            xs, ys = np.meshgrid(np.linspace(bounds[0], bounds[2], 9), np.linspace(bounds[1], bounds[3], 9))
            X, Y = probe.raster_xy(np.column_stack([xs.ravel(), ys.ravel()]))
            w = from_bounds(X.min(), Y.min(), X.max(), Y.max(), ds.transform)
            c0, r0 = int(math.floor(w.col_off)) - 2, int(math.floor(w.row_off)) - 2
            c1 = int(math.ceil(w.col_off + w.width)) + 2
            r1 = int(math.ceil(w.row_off + w.height)) + 2
            c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, ds.width), min(r1, ds.height)
            if c1 - c0 < 2 or r1 - r0 < 2:
                raise InputFileError(f"The DEM {p.name} does not cover the field: use a DEM of the field's area.")
            win = Window(c0, r0, c1 - c0, r1 - r0)
        arr = ds.read(band, window=win, masked=True).astype(float)
        scale = ds.scales[band - 1] if ds.scales else 1.0
        offset = ds.offsets[band - 1] if ds.offsets else 0.0
        data = np.ma.filled(arr * scale + offset, np.nan)
        unit = (ds.units[band - 1] if ds.units else None) or ""
        if unit.strip().lower() in _FEET:
            data = data * (1200.0 / 3937.0 if "us" in unit.lower() else 0.3048)
        tags = {**ds.tags(), **ds.tags(band)}
        transform = ds.window_transform(win)
        crs = ds.crs
    if accuracy is None:
        meta = _metadata_accuracy(tags)
        if meta is None:
            accuracy, src = DEFAULT_DEM_ACCURACY, "default: Copernicus GLO-30 relative LE90"
        else:
            accuracy, src = meta, "from the file's metadata"
    else:
        if not (math.isfinite(float(accuracy)) and float(accuracy) >= 0):
            raise ParameterError(f"--dem-accuracy must be a non-negative number of metres, got {accuracy!r}.")
        accuracy, src = float(accuracy), "stated by the user"
    return DEM(data, transform, crs, frame, float(accuracy), str(p), src)


def write_dem(path: str | Path, heights: np.ndarray, transform: Affine, crs: str | rasterio.crs.CRS,
              nodata: float | None = None,
              tags: dict | None = None) -> Path:
    """Write a single-band float32 GeoTIFF (rows north to south as ``transform`` says): tests and demos."""
    import rasterio

    z = np.asarray(heights, np.float32)
    profile = dict(driver="GTiff", height=z.shape[0], width=z.shape[1], count=1, dtype="float32", crs=crs,
                   transform=transform, nodata=nodata)
    with rasterio.open(Path(path), "w", **profile) as ds:
        ds.write(z, 1)
        if tags:
            ds.update_tags(**tags)
    return Path(path)


def local_dem(path: str | Path, frame: LocalFrame, fn: Callable[[np.ndarray, np.ndarray], ArrayLike],
              bounds: tuple[float, float, float, float], pixel: float = 5.0,
              crs: str | None = None, nodata: float | None = None, tags: dict | None = None) -> Path:
    """Write a DEM of ``fn(x, y)`` (local metres -> m AMSL) over ``bounds`` in a UTM or given CRS.

    The raster is a north-up grid of ``pixel`` m in ``crs`` (default the UTM zone of the origin);
    ``fn`` is evaluated at each pixel centre's local coordinates, so the bilinear DEM reproduces
    ``fn`` exactly where ``fn`` is bilinear in the raster's coordinates (planes, when the CRS is
    conformal and the field small) and to within its curvature otherwise.
    """
    from pyproj import CRS, Transformer
    from rasterio.transform import from_origin

    if crs is None:
        zone = int((frame.origin_lon + 180) // 6) + 1
        crs = f"EPSG:{32600 + zone if frame.origin_lat >= 0 else 32700 + zone}"
    to = Transformer.from_crs("EPSG:4326", CRS.from_user_input(crs), always_xy=True)
    back = Transformer.from_crs(CRS.from_user_input(crs), "EPSG:4326", always_xy=True)
    xs, ys = np.meshgrid(np.linspace(bounds[0], bounds[2], 5), np.linspace(bounds[1], bounds[3], 5))
    lat, lon = frame.to_wgs84(np.column_stack([xs.ravel(), ys.ravel()]))
    X, Y = to.transform(np.asarray(lon), np.asarray(lat))
    if CRS.from_user_input(crs).is_geographic:
        px = (pixel / 111_320.0 / math.cos(math.radians(frame.origin_lat)), pixel / 110_574.0)
    else:
        px = (pixel, pixel)
    x0, y1 = X.min() - 2 * px[0], Y.max() + 2 * px[1]
    nc = int(math.ceil((X.max() + 2 * px[0] - x0) / px[0])) + 1
    nr = int(math.ceil((y1 - Y.min() + 2 * px[1]) / px[1])) + 1
    transform = from_origin(x0, y1, px[0], px[1])
    cc, rr = np.meshgrid(np.arange(nc) + 0.5, np.arange(nr) + 0.5)
    CX, CY = _affine(transform, cc, rr)
    lon_c, lat_c = back.transform(CX.ravel(), CY.ravel())
    loc = frame.from_wgs84(np.asarray(lat_c), np.asarray(lon_c))
    z = np.asarray(fn(loc[:, 0], loc[:, 1]), float).reshape(nr, nc)
    return write_dem(path, z, transform, crs, nodata, tags)
