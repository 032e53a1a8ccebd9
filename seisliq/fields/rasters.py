"""Soil rasters as users have them: GeoTIFF or netCDF, regridded onto a map grid.

GeoTIFF is read with ``tifffile`` (pure Python, no GDAL). The georeferencing comes from the
GeoTIFF ``ModelPixelScale`` and ``ModelTiepoint`` tags (north-up rasters; a rotated
``ModelTransformation`` is refused), the raster type (``GTRasterTypeGeoKey``: pixel-is-area, the
default, or pixel-is-point) from the GeoKey directory, and the no-data value from the
``GDAL_NODATA`` tag. Pixels compressed with a codec that tifffile decodes only through
``imagecodecs`` (LZW, JPEG, ...) are read with rasterio when imagecodecs is absent. netCDF (and
GMT ``.grd``, which is netCDF) is read with xarray; its coordinates may be called lon/lat,
longitude/latitude or x/y.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import tifffile
import xarray as xr
from numpy.typing import NDArray

from ..grids.geo import Grid, bilinear, check_lon_range
from .soil import SOIL_FIELDS, SoilFields

__all__ = ["field_on_grid", "grid_from_file", "read_field", "read_geotiff", "soil_from_netcdf"]

_TAG_PIXEL_SCALE = 33550
_TAG_TIEPOINT = 33922
_TAG_TRANSFORMATION = 34264
_TAG_GEOKEYS = 34735
_TAG_GDAL_NODATA = 42113
_GEOKEY_MODEL_TYPE = 1024
_GEOKEY_RASTER_TYPE = 1025
_GEOKEY_PROJECTED_CS = 3072
_MODEL_PROJECTED = 1
_PIXEL_IS_POINT = 2
_LON_NAMES = ("lon", "longitude", "x")
_LAT_NAMES = ("lat", "latitude", "y")

Field = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def read_geotiff(path: str | os.PathLike) -> Field:
    """(lon, lat, values) of a single-band north-up GeoTIFF; lat increasing, no-data as NaN.

    Coordinates are the pixel centres [degrees]; values are float64 (nlat, nlon).
    """
    with tifffile.TiffFile(path) as tif:
        page = tif.pages[0]
        tags = page.tags
        if _TAG_TRANSFORMATION in tags:
            raise ValueError(f"{path}: rotated GeoTIFF (ModelTransformationTag) not supported")
        if _TAG_PIXEL_SCALE not in tags or _TAG_TIEPOINT not in tags:
            raise ValueError(f"{path}: not a GeoTIFF (no ModelPixelScale/ModelTiepoint tags)")
        sx, sy = tags[_TAG_PIXEL_SCALE].value[:2]
        i, j, _, x, y, _ = tags[_TAG_TIEPOINT].value[:6]
        point = False
        if _TAG_GEOKEYS in tags:
            keys = tags[_TAG_GEOKEYS].value
            for k in range(4, len(keys), 4):
                if keys[k] == _GEOKEY_RASTER_TYPE and keys[k + 1] == 0:
                    point = keys[k + 3] == _PIXEL_IS_POINT
                if keys[k] == _GEOKEY_MODEL_TYPE and keys[k + 3] == _MODEL_PROJECTED:
                    code = next(
                        (
                            keys[q + 3]
                            for q in range(4, len(keys), 4)
                            if keys[q] == _GEOKEY_PROJECTED_CS
                        ),
                        "unknown",
                    )
                    raise ValueError(
                        f"{path}: a projected CRS (EPSG {code}); seisliq needs geographic "
                        "lon/lat (EPSG:4326): reproject the raster (e.g. gdalwarp -t_srs "
                        "EPSG:4326)"
                    )
        nodata = None
        if _TAG_GDAL_NODATA in tags:
            text = str(tags[_TAG_GDAL_NODATA].value).strip("\x00 ")
            nodata = float(text) if text else None
        try:
            values = np.asarray(page.asarray(), dtype=np.float64)
        except ValueError as exc:  # a compression tifffile decodes only with imagecodecs
            values = _decode_with_rasterio(path, exc)
    if values.ndim != 2:
        raise ValueError(f"{path}: expected a single-band raster, got shape {values.shape}")
    ny, nx = values.shape
    half = 0.0 if point else 0.5  # pixel-is-area: the tie point is a pixel corner
    lon = x + (np.arange(nx) - i + half) * sx
    lat = y - (np.arange(ny) - j + half) * sy
    _check_geographic(path, lon, lat)
    if nodata is not None and not np.isnan(nodata):
        values = np.where(values == nodata, np.nan, values)
    return lon, lat[::-1].copy(), values[::-1].copy()


def _check_geographic(path, lon, lat) -> None:
    """Refuse coordinates that cannot be lon/lat degrees (a projected raster, metres)."""
    lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
    if (
        lon.size
        and lat.size
        and (
            np.nanmax(np.abs(lat)) > 90.0 + 1e-6
            or np.nanmin(lon) < -180.0 - 1e-6
            or np.nanmax(lon) > 360.0 + 1e-6
        )
    ):
        raise ValueError(
            f"{path}: coordinates outside lon/lat degrees (x {np.nanmin(lon):.6g}..."
            f"{np.nanmax(lon):.6g}, y {np.nanmin(lat):.6g}...{np.nanmax(lat):.6g}): a projected "
            "CRS? seisliq needs geographic lon/lat (EPSG:4326)"
        )


def _decode_with_rasterio(path, exc: Exception) -> NDArray[np.float64]:
    """Pixels of a GeoTIFF whose compression (e.g. LZW) tifffile decodes only with the
    ``imagecodecs`` package: read them with rasterio when it is installed."""
    try:
        import rasterio  # optional: only for compressions tifffile cannot decode
    except ImportError:
        raise ValueError(
            f"{path}: {exc}; install imagecodecs (or rasterio) to read this GeoTIFF"
        ) from None
    with rasterio.open(path) as src:
        return np.asarray(src.read(1), dtype=np.float64)


def _coord(ds, names):
    for n in names:
        if n in ds.coords or n in ds.variables:
            return n
    raise ValueError(f"no coordinate among {names} in the file")


def read_field(path: str | os.PathLike, variable: str | None = None) -> Field:
    """(lon, lat, values) of a raster: GeoTIFF (``.tif``/``.tiff``) or netCDF/GMT grid.

    Parameters
    ----------
    path : path-like     the raster
    variable : str       netCDF variable (default: the only 2-D data variable)
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"raster not found: {path}")
    if path.suffix.lower() in (".tif", ".tiff"):
        return read_geotiff(path)
    with xr.open_dataset(path) as ds:
        lon_name, lat_name = _coord(ds, _LON_NAMES), _coord(ds, _LAT_NAMES)
        if variable is None:
            candidates = [n for n, v in ds.data_vars.items() if v.ndim == 2]
            if len(candidates) != 1:
                raise ValueError(f"{path}: choose the variable among {candidates}")
            variable = candidates[0]
        if variable not in ds:
            raise ValueError(f"{path}: no variable {variable!r}")
        mapping = ds[variable].attrs.get("grid_mapping")
        if mapping and mapping in ds.variables:
            name = ds[mapping].attrs.get("grid_mapping_name", "")
            if name and name != "latitude_longitude":
                raise ValueError(
                    f"{path}: grid mapping {name!r}; seisliq needs geographic lon/lat "
                    "(latitude_longitude): reproject the raster"
                )
        da = ds[variable].transpose(lat_name, lon_name).sortby(lat_name).sortby(lon_name)
        _check_geographic(path, da[lon_name].values, da[lat_name].values)
        return (
            np.asarray(da[lon_name].values, dtype=np.float64),
            np.asarray(da[lat_name].values, dtype=np.float64),
            np.asarray(da.values, dtype=np.float64),
        )


def grid_from_file(path: str | os.PathLike) -> Grid:
    """The lon/lat grid of a template netCDF (its coordinates, sorted)."""
    with xr.open_dataset(path) as ds:
        lon = np.sort(np.asarray(ds[_coord(ds, _LON_NAMES)].values, dtype=np.float64))
        lat = np.sort(np.asarray(ds[_coord(ds, _LAT_NAMES)].values, dtype=np.float64))
    if lon.size == 0 or lat.size == 0:
        raise ValueError(f"template {path}: no lon/lat coordinate values")
    try:
        check_lon_range(f"template {path}", float(lon[0]), float(lon[-1]))
        return Grid(lon, lat)
    except ValueError as exc:
        text = str(exc)
        raise ValueError(
            text if text.startswith("template") else f"template {path}: {text}"
        ) from None


def _same_axis(a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
    step = abs(b[1] - b[0]) if b.size > 1 else 1.0
    return a.size == b.size and bool(np.all(np.abs(a - b) <= 1e-6 * step))


def field_on_grid(
    field: Field | str | os.PathLike,
    grid: Grid,
    variable: str | None = None,
    *,
    argument: str | None = None,
) -> NDArray[np.float64]:
    """A raster's values on ``grid``: copied when the raster is on the same nodes, else
    bilinear interpolation (NaN outside the raster and next to its no-data cells).

    ``field`` is a path (see :func:`read_field`) or a (lon, lat, values) tuple. ``argument``
    names the input in error messages (e.g. ``"vs30"``: a projected raster given as Vs30).

    A raster with no value on any cell of ``grid`` (it does not overlap the grid, or is
    no-data wherever it does) is refused: ValueError naming the input and both extents. Where
    it covers only part of the grid the other cells are NaN (a map flags them
    ``outside_raster``).
    """
    try:
        lon, lat, values = read_field(field, variable) if not isinstance(field, tuple) else field
    except ValueError as exc:
        if argument is None:
            raise
        raise ValueError(f"{argument}: {exc}") from None
    if _same_axis(lon, grid.lon) and _same_axis(lat, grid.lat):
        out = np.array(values, dtype=np.float64)
    else:
        out = bilinear(lon, lat, values, grid.lon, grid.lat)
    if not np.isfinite(out).any():
        name = argument or "raster"
        where = "" if isinstance(field, tuple) else f" {field}"
        if variable is not None:
            where += f" ({variable})"
        lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
        raise ValueError(
            f"{name}:{where} has no value on any of the grid's {grid.size} cells (raster lon "
            f"{lon.min():g}..{lon.max():g}, lat {lat.min():g}..{lat.max():g}; grid lon "
            f"{grid.lon[0]:g}..{grid.lon[-1]:g}, lat {grid.lat[0]:g}..{grid.lat[-1]:g}): "
            "no map from nothing"
        )
    return out


def soil_from_netcdf(path: str | os.PathLike, base: SoilFields, grid: Grid) -> SoilFields:
    """``base`` with the per-cell soil fields found in a netCDF file (variables named as in
    :data:`~seisliq.maps.soil.SOIL_FIELDS`), regridded onto ``grid``."""
    with xr.open_dataset(path) as ds:
        present = [n for n in SOIL_FIELDS if n in ds.data_vars]
    if not present:
        raise ValueError(f"{path}: no soil field among {SOIL_FIELDS}")
    fields = {n: field_on_grid(path, grid, n, argument="soil_file") for n in present}
    return base.replace(
        name=f"{base.name} + fields from {Path(path).name}",
        source=f"{base.source}; per-cell {', '.join(present)} from {Path(path).name}",
        **fields,
    )
