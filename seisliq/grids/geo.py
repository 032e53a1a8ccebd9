r"""Geometry of map grids: regular lon/lat grids, cell areas, bilinear regridding.

Distances and the Earth radius are those of :mod:`seisliq.geo` (the one great-circle distance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geo import EARTH_RADIUS_KM

__all__ = ["MAX_AXIS_CELLS", "MAX_RES", "Grid", "bbox_shape", "bilinear", "check_lon_range",
           "fractional_index"]  # fmt: skip

#: Relative slack [-] allowed when a bbox span is compared with a whole number of cells.
_SPAN_RTOL = 1e-9
#: Most cells along one axis of a bbox grid: 80 MB of float64 centres (a 360 degree span at
#: 3.6e-5 degrees, ~4 m); checked before any coordinate is allocated.
MAX_AXIS_CELLS = 10_000_000
#: Largest cell size [degrees]: a cell spans at most the 180 degrees from pole to pole.
MAX_RES = 180.0


def _check_lat(name: str, lat: NDArray[np.float64]) -> None:
    if not np.all(np.abs(lat) <= 90):
        raise ValueError(
            f"{name} out of domain: allowed finite and -90 <= lat <= 90 degrees, got "
            f"{np.nanmin(lat) if np.isfinite(lat).any() else lat[0]:g}.."
            f"{np.nanmax(lat) if np.isfinite(lat).any() else lat[-1]:g}"
        )


def check_lon_range(name: str, west: float, east: float) -> None:
    """Longitudes of a box or a grid's input: -180 <= west < east <= 360 (as events and
    bboxes), spanning at most 360 degrees (a box around the globe would count cells twice)."""
    if not (np.isfinite(west) and np.isfinite(east) and -180 <= west <= east <= 360):
        raise ValueError(
            f"{name} longitudes out of domain: allowed finite and -180 <= lon <= 360 degrees, "
            f"got {west:g}..{east:g}"
        )
    if east - west > 360:
        raise ValueError(
            f"{name} spans {east - west:g} degrees of longitude: allowed <= 360 (a grid around "
            "the globe would count cells twice)"
        )


def _centres(low: float, high: float, n: int, res: float) -> NDArray[np.float64]:
    """``n`` cell centres ``res`` apart inside [low, high]: from ``low`` when the span is ``n``
    cells (to :data:`_SPAN_RTOL`), else centred on the span."""
    if n == 1:  # one cell at the centre (low - excess/2 + res/2 cancels for a huge res)
        return np.array([0.5 * (low + high)])
    excess = n * res - (high - low)
    start = low if excess <= _SPAN_RTOL * n * res else low - 0.5 * excess
    return start + (np.arange(n) + 0.5) * res


@dataclass(frozen=True)
class Grid:
    """A regular lon/lat grid of cell centres (1-D, strictly increasing coordinates).

    Attributes
    ----------
    lon : ndarray  cell-centre longitudes [degrees east], increasing, evenly spaced
    lat : ndarray  cell-centre latitudes [degrees north], increasing, evenly spaced
    """

    lon: NDArray[np.float64]
    lat: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("lon", "lat"):
            v = np.asarray(getattr(self, name), dtype=np.float64)
            if v.ndim != 1 or v.size < 1:
                raise ValueError(f"{name} must be a non-empty 1-D array")
            if v.size > 1 and not np.all(np.diff(v) > 0):
                raise ValueError(f"{name} must be strictly increasing")
            object.__setattr__(self, name, v)
        _check_lat("lat", self.lat)
        if not np.all(np.isfinite(self.lon)):
            raise ValueError("lon out of domain: allowed finite degrees")

    @classmethod
    def from_bbox(cls, west: float, south: float, east: float, north: float, res: float) -> Grid:
        """Cells of ``res`` degrees tiling the box [west, east] × [south, north]; every cell
        centre lies inside the box. A span that is a whole number of cells is tiled from the
        south-west corner; any other span gets the next whole number of cells, centred on the
        box (the grid's edges pass the box's by less than ``res``/2 on each side, so the
        centres stay inside it; a ``res`` wider than the box gives one cell at its centre).

        Parameters
        ----------
        west, south, east, north : float  bbox [degrees]; west < east, -90 <= south < north <= 90
        res : float                       cell size [degrees], 0 < res <= :data:`MAX_RES`

        The axis counts are checked (:func:`bbox_shape`) before any coordinate is allocated.
        """
        ny, nx = bbox_shape(west, south, east, north, res)
        lon = _centres(west, east, nx, res)
        lat = _centres(south, north, ny, res)
        if lat[-1] > 90:
            raise ValueError("bbox out of domain: the last cell row would pass the pole")
        return cls(lon, lat)

    @property
    def shape(self) -> tuple[int, int]:
        """(nlat, nlon)."""
        return (self.lat.size, self.lon.size)

    @property
    def size(self) -> int:
        return self.lat.size * self.lon.size

    @staticmethod
    def _bounds(v: NDArray[np.float64]) -> NDArray[np.float64]:
        step = v[1] - v[0] if v.size > 1 else 1.0
        return np.stack([v - 0.5 * step, v + 0.5 * step], axis=-1)

    @property
    def lon_bounds(self) -> NDArray[np.float64]:
        """(nlon, 2) cell edges [degrees east]."""
        return self._bounds(self.lon)

    @property
    def lat_bounds(self) -> NDArray[np.float64]:
        """(nlat, 2) cell edges [degrees north]."""
        return self._bounds(self.lat)

    def cell_area_km2(self) -> NDArray[np.float64]:
        """(nlat, 1) area of one cell of each row on the sphere [km2]."""
        lb = np.radians(self.lat_bounds)
        dlon = np.radians(self.lon_bounds[0, 1] - self.lon_bounds[0, 0])
        band = np.sin(np.clip(lb[:, 1], -np.pi / 2, np.pi / 2)) - np.sin(
            np.clip(lb[:, 0], -np.pi / 2, np.pi / 2)
        )
        return (EARTH_RADIUS_KM**2 * dlon * band)[:, None]


def bbox_shape(
    west: float, south: float, east: float, north: float, res: float
) -> tuple[int, int]:
    """(nlat, nlon) of :meth:`Grid.from_bbox` without allocating anything: the bbox and ``res``
    checked, and each axis at most :data:`MAX_AXIS_CELLS` cells (ValueError naming the axis)."""
    if not (np.isfinite(res) and 0 < res <= MAX_RES):
        raise ValueError(f"res out of domain: allowed 0 < res <= {MAX_RES:g} degrees, got {res:g}")
    if not (np.isfinite(west) and np.isfinite(east) and west < east):
        raise ValueError(f"bbox out of domain: allowed west < east, got {west}, {east}")
    check_lon_range("bbox", west, east)
    if not (-90 <= south < north <= 90):
        raise ValueError(
            f"bbox out of domain: allowed -90 <= south < north <= 90, got {south}, {north}"
        )
    counts = []
    for axis, span in (("latitude", north - south), ("longitude", east - west)):
        n = np.ceil(span / res * (1 - _SPAN_RTOL))  # float: inf for a res of 5e-324
        if not n <= MAX_AXIS_CELLS:
            raise ValueError(
                f"res {res:g} degrees gives {n:.3g} cells along {axis} ({span:g} degrees): "
                f"allowed at most {MAX_AXIS_CELLS:,} per axis: use a coarser --res or a "
                "smaller --bbox"
            )
        counts.append(max(1, int(n)))
    return counts[0], counts[1]


def fractional_index(src: NDArray[np.float64], dst: NDArray[np.float64]) -> NDArray[np.float64]:
    """Position of each ``dst`` value in the evenly spaced increasing ``src`` (NaN outside)."""
    if src.size == 1:
        return np.where(dst == src[0], 0.0, np.nan)
    step = (src[-1] - src[0]) / (src.size - 1)
    x = (dst - src[0]) / step
    tol = 1e-9 * (src.size - 1)  # a node on the edge of the source grid is inside
    x = np.where((x >= -tol) & (x <= src.size - 1 + tol), np.clip(x, 0, src.size - 1), np.nan)
    return x


def bilinear(
    src_lon: ArrayLike,
    src_lat: ArrayLike,
    values: ArrayLike,
    dst_lon: ArrayLike,
    dst_lat: ArrayLike,
) -> NDArray[np.float64]:
    """Bilinear interpolation of a field on a regular lon/lat grid onto another regular grid.

    Parameters
    ----------
    src_lon, src_lat : array_like  1-D, increasing, evenly spaced node coordinates [degrees]
    values : array_like            (nlat, nlon) field on the source nodes; NaN is missing data
    dst_lon, dst_lat : array_like  1-D target coordinates [degrees]

    Returns
    -------
    ndarray (len(dst_lat), len(dst_lon)): NaN outside the source grid and wherever one of the
    four surrounding nodes with non-zero weight is NaN (missing data is never invented).
    """
    sx, sy = np.asarray(src_lon, float), np.asarray(src_lat, float)
    v = np.asarray(values, dtype=np.float64)
    if v.shape != (sy.size, sx.size):
        raise ValueError(f"values must have shape (nlat, nlon) = {(sy.size, sx.size)}")
    x = fractional_index(sx, np.asarray(dst_lon, float))
    y = fractional_index(sy, np.asarray(dst_lat, float))
    okx, oky = np.isfinite(x), np.isfinite(y)
    x0 = np.where(okx, np.floor(x), 0).astype(np.intp)
    y0 = np.where(oky, np.floor(y), 0).astype(np.intp)
    x0 = np.minimum(x0, max(sx.size - 2, 0))
    y0 = np.minimum(y0, max(sy.size - 2, 0))
    x1 = np.minimum(x0 + 1, sx.size - 1)
    y1 = np.minimum(y0 + 1, sy.size - 1)
    wx = np.where(okx, x - x0, 0.0)[None, :]
    wy = np.where(oky, y - y0, 0.0)[:, None]

    def corner(yi, xi, w):
        c = v[np.ix_(yi, xi)]
        # a corner with zero weight never poisons the result with its NaN
        return np.where(w > 0, c, 0.0) * w, (w > 0) & np.isnan(c)

    parts = [
        corner(y0, x0, (1 - wy) * (1 - wx)),
        corner(y0, x1, (1 - wy) * wx),
        corner(y1, x0, wy * (1 - wx)),
        corner(y1, x1, wy * wx),
    ]
    with np.errstate(invalid="ignore"):
        out = sum(p[0] for p in parts)
    missing = parts[0][1] | parts[1][1] | parts[2][1] | parts[3][1]
    outside = ~(oky[:, None] & okx[None, :])
    return np.where(missing | outside, np.nan, out)
