"""GeoTIFF output of a map: one georeferenced single-band file per (lat, lon) variable.

For GIS users: each file is north-up, pixel-is-area, in geographic lon/lat (EPSG:4326, WGS84
coordinates; seisliq's distances are computed on a sphere, see :mod:`seisliq.geo`), with the
``ModelPixelScale`` / ``ModelTiepoint`` tags and a GeoKey directory (GTModelType geographic,
GeographicType 4326, angular unit degree), the no-data value in ``GDAL_NODATA`` (NaN for floats,
-128 for the byte flags) and the variable's units and long name in the image description.
Written with ``tifffile`` (no GDAL), each file atomically; the tests read them back with
rasterio (GDAL) and check the transform and the CRS.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import tifffile

from .._io import atomic_write

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["write_geotiffs"]

_GEOKEYS = (
    1, 1, 0, 4,  # directory version 1.1.0, 4 keys
    1024, 0, 1, 2,  # GTModelTypeGeoKey: geographic lat/lon
    1025, 0, 1, 1,  # GTRasterTypeGeoKey: pixel is area
    2048, 0, 1, 4326,  # GeographicTypeGeoKey: WGS 84
    2054, 0, 1, 9102,  # GeogAngularUnitsGeoKey: degree
)  # fmt: skip
_BYTE_NODATA = -128


def write_geotiffs(ds: xr.Dataset, folder: str | os.PathLike) -> list[Path]:
    """Write every (lat, lon) variable of a map to ``folder/<name>.tif``; returns the paths.

    The folder is created when missing; an existing file of the same name is replaced
    atomically (the map's netCDF beside it is not touched).
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--geotiff {folder}: exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    lat = np.asarray(ds["lat"].values, dtype=np.float64)
    lon = np.asarray(ds["lon"].values, dtype=np.float64)
    if lat.size > 1 and lon.size > 1:
        dy, dx = float(np.diff(lat).mean()), float(np.diff(lon).mean())
    else:  # one row or column: the cell size from the bounds
        dy = float(np.diff(ds["lat_bnds"].values[0])[0])
        dx = float(np.diff(ds["lon_bnds"].values[0])[0])
    west, north = lon[0] - dx / 2, lat[-1] + dy / 2
    written = []
    for name, var in ds.data_vars.items():
        if var.dims != ("lat", "lon"):
            continue
        values = np.asarray(var.values)
        if values.dtype.kind == "f":
            data, nodata = values.astype(np.float32)[::-1], "nan"
        else:
            data = values.astype(np.int8)[::-1]
            nodata = str(_BYTE_NODATA)
        description = json.dumps(
            {
                "name": name,
                "units": var.attrs.get("units", ""),
                "long_name": var.attrs.get("long_name", ""),
                "source": ds.attrs.get("title", ""),
            }
        )
        extratags = [
            (33550, "d", 3, (dx, dy, 0.0), True),  # ModelPixelScale
            (33922, "d", 6, (0.0, 0.0, 0.0, west, north, 0.0), True),  # ModelTiepoint
            (34735, "H", len(_GEOKEYS), _GEOKEYS, True),  # GeoKeyDirectory
            (42113, "s", 0, nodata, True),  # GDAL_NODATA
        ]
        path = folder / f"{name}.tif"

        def write(tmp, data=data, description=description, extratags=extratags):
            tifffile.imwrite(
                tmp,
                np.ascontiguousarray(data),
                description=description,
                extratags=extratags,
                compression="zlib",
                photometric="minisblack",
                metadata=None,
            )

        atomic_write(path, write)
        written.append(path)
    return written
