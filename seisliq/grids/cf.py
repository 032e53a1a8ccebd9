"""CF-1.8 metadata of the map products and their atomic, compressed, chunked netCDF writer.

Every variable carries ``units`` (UDUNITS strings, "1" for dimensionless) and ``long_name``;
``standard_name`` only where the CF standard-name table has one (latitude, longitude: none of the
liquefaction quantities has a CF standard name). Flags use ``flag_values``/``flag_meanings``.
The grid is a regular lon/lat grid on a sphere, described by a ``crs`` grid-mapping variable
(``latitude_longitude``, earth_radius = R1) and by cell bounds ``lat_bnds``/``lon_bnds``.
"""

from __future__ import annotations

import datetime as _dt
import os
import sys
from collections.abc import Mapping
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np
import xarray as xr

from .. import __version__
from .._io import atomic_write
from ..geo import EARTH_RADIUS_KM
from .geo import Grid

__all__ = [
    "DOMAIN_FLAGS",
    "PAPER_REFERENCE",
    "VARIABLE_ATTRS",
    "base_dataset",
    "is_dask",
    "write_netcdf",
]

PAPER_REFERENCE = (
    "C. Clement, R. Toussaint, E. Aharonov, 'Shake and sink: liquefaction without "
    "pressurization', manuscript submitted to J. Geophys. Res. Solid Earth (eqs 1-8, sec. 7)"
)

#: Why a cell was not computed (the ``domain_flag`` variable): value -> meaning.
DOMAIN_FLAGS: dict[int, str] = {
    0: "computed",
    1: "beyond_frequency_law_domain",  # hypocentral r >= 1000 km: eq 7 gives f <= 0
    2: "at_hypocentre",  # r = 0: eq 6 needs r > 0
    3: "soil_out_of_domain",  # a soil input is NaN or outside its domain (or shaking missing)
    4: "dry_column",  # the susceptible layer lies above the water table: no buoyancy
    5: "beyond_reach",  # farther than this event can liquefy the grid's most susceptible soil
    6: "at_sea",  # the cell centre is at sea (land mask): not mapped
    7: "beyond_gmm_distance",  # farther from the rupture than the ground-motion model's reach
    8: "outside_shakemap",  # not covered by the ShakeMap grid
    9: "shaking_unusable",  # the ShakeMap's PGA or PGV at the cell is NaN, infinite or < 0
    10: "sigma_unusable",  # the σ of ln PGA at the cell is NaN or infinite: no probability
    11: "outside_raster",  # a soil raster (water table, soil file, Vs30) has no value there
}
FLAG = {v: k for k, v in DOMAIN_FLAGS.items()}
#: Flags of cells whose inputs have no usable value (the map says which input, per cell).
UNUSABLE_INPUT_FLAGS = (
    FLAG["soil_out_of_domain"],
    FLAG["shaking_unusable"],
    FLAG["sigma_unusable"],
    FLAG["outside_raster"],
)


def reflag_uncovered(flag, missing, *, among: tuple[int, ...] = (3,)):
    """``flag`` with ``outside_raster`` where a raster has no value (``missing``, True there)
    and the cell is flagged as one of ``among`` (default ``soil_out_of_domain``: the NaN the
    raster left). Works on NumPy and dask arrays alike (elementwise)."""
    flagged = flag == among[0]
    for value in among[1:]:
        flagged = flagged | (flag == value)
    return np.where(flagged & missing, np.int8(FLAG["outside_raster"]), flag).astype(np.int8)


#: Value of ``liquefiable`` where it is unknown (the cell's inputs are out of domain).
LIQUEFIABLE_FILL = -1

_REGIME_FLAGS = {
    "flag_values": np.array([-1, 0, 1, 2], dtype=np.int8),
    "flag_meanings": "undefined rigid heterogeneous_liquefaction globally_excited_liquefaction",
}

VARIABLE_ATTRS: dict[str, dict[str, Any]] = {
    "epicentral_distance": {
        "units": "km",
        "long_name": "great-circle distance to the epicentre (sphere of radius R1)",
    },
    "hypocentral_distance": {
        "units": "km",
        "long_name": "distance to the hypocentre, r = sqrt(epicentral^2 + depth^2)",
    },
    "dominant_frequency": {
        "units": "Hz",
        "long_name": "maximal dominant frequency of the shaking (paper eq 7)",
    },
    "energy_density": {
        "units": "J m-3",
        "long_name": "seismic energy density e at the cell",
    },
    "gamma": {
        "units": "1",
        "long_name": "peak ground acceleration over g, Gamma",
    },
    "pgv": {"units": "m s-1", "long_name": "peak ground velocity"},
    "gamma_l": {
        "units": "1",
        "long_name": "liquefaction threshold Gamma_L at the layer depth (paper eq 3a)",
    },
    "gamma_ge": {
        "units": "1",
        "long_name": "threshold of globally excited liquefaction Gamma_GE (paper eq 2)",
    },
    "gamma_ratio": {
        "units": "1",
        "long_name": "shaking over liquefaction threshold, Gamma / Gamma_L",
    },
    "threshold_energy_density": {
        "units": "J m-3",
        "long_name": "energy density at the liquefaction onset e_L (paper eq 5)",
    },
    "magnitude_limit": {
        "units": "1",
        "long_name": "smallest moment magnitude that liquefies the cell (paper eq 8)",
    },
    "magnitude_margin": {
        "units": "1",
        "long_name": "event magnitude minus the magnitude limit, Mw - Mw_limit",
    },
    "liquefaction_onset_depth": {
        "units": "m",
        "long_name": "depth at which liquefaction starts under the dry layer (paper sec. 4.4)",
    },
    "building_sinking": {
        "units": "m",
        "long_name": "isostatic sinking of the reference building on liquefied soil (sec. 7.2)",
    },
    "liquefiable": {
        "long_name": "buoyancy-controlled liquefaction predicted",
        "flag_values": np.array([-1, 0, 1], dtype=np.int8),
        "flag_meanings": "unknown not_liquefiable liquefiable",
    },
    "regime": {"long_name": "regime of the shaken soil (paper eqs 1a-1c)", **_REGIME_FLAGS},
    "domain_flag": {
        "long_name": "why a cell was not computed",
        "flag_values": np.array(sorted(DOMAIN_FLAGS), dtype=np.int8),
        "flag_meanings": " ".join(DOMAIN_FLAGS[k] for k in sorted(DOMAIN_FLAGS)),
    },
}

VARIABLE_ATTRS.update(
    {
        "gamma_implied": {
            "units": "1",
            "long_name": "peak acceleration over g implied by the paper's eqs 5-7",
        },
        "pga_median": {"units": "m s-2", "long_name": "median peak ground acceleration"},
        "pga_sigma_ln": {
            "units": "1",
            "long_name": "standard deviation of ln PGA (total: between- and within-event)",
        },
        "pgv_median": {"units": "m s-1", "long_name": "median peak ground velocity"},
        "pgv_sigma_ln": {"units": "1", "long_name": "standard deviation of ln PGV"},
        "vs30": {
            "units": "m s-1",
            "long_name": "time-averaged shear-wave velocity of the top 30 m",
        },
        "p_liquefaction": {
            "units": "1",
            "long_name": "probability of buoyancy-controlled liquefaction, P(Gamma > Gamma_L)",
        },
        "land": {
            "long_name": "cell centre on land",
            "flag_values": np.array([0, 1], dtype=np.int8),
            "flag_meanings": "sea land",
        },
    }
)

_BYTE_VARS = {"liquefiable", "regime", "domain_flag", "land"}


def base_dataset(
    grid: Grid,
    title: str,
    attrs: Mapping[str, Any],
    variables: Mapping[str, tuple[Any, Mapping[str, Any] | None]] | None = None,
) -> xr.Dataset:
    """A CF dataset on ``grid``: lat/lon with bounds, the ``crs`` grid mapping, globals, and
    the (lat, lon) ``variables`` (name -> (data, extra attributes), as :func:`add_variable`),
    built in one constructor call (one alignment)."""
    ds = xr.Dataset(
        data_vars={
            "lat_bnds": (("lat", "nv"), grid.lat_bounds),
            "lon_bnds": (("lon", "nv"), grid.lon_bounds),
            "crs": (
                (),
                np.int32(0),
                {
                    "grid_mapping_name": "latitude_longitude",
                    "earth_radius": EARTH_RADIUS_KM * 1000.0,
                    "long_name": "sphere of the IUGG mean radius R1 (distances are great circles)",
                },
            ),
            **_variables(variables or {}),
        },
        coords={
            "lat": (
                "lat",
                grid.lat,
                {
                    "units": "degrees_north",
                    "standard_name": "latitude",
                    "long_name": "latitude",
                    "axis": "Y",
                    "bounds": "lat_bnds",
                },
            ),
            "lon": (
                "lon",
                grid.lon,
                {
                    "units": "degrees_east",
                    "standard_name": "longitude",
                    "long_name": "longitude",
                    "axis": "X",
                    "bounds": "lon_bnds",
                },
            ),
        },
    )
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    command = " ".join(Path(sys.argv[0]).name.split() + sys.argv[1:]) if sys.argv else ""
    ds.attrs = {
        "Conventions": "CF-1.8",
        "title": title,
        "institution": "seisliq",
        "source": f"seisliq {__version__} (seisliq.maps)",
        "history": f"{now} created by seisliq {__version__}: {command}".rstrip(": "),
        "references": PAPER_REFERENCE,
        **{k: v for k, v in attrs.items() if v is not None},
    }
    return ds


def add_variable(
    ds: xr.Dataset, name: str, data: Any, extra: Mapping[str, Any] | None = None
) -> None:
    """Attach a (lat, lon) variable with its CF attributes and grid mapping."""
    attrs = dict(VARIABLE_ATTRS.get(name, {}))
    attrs.update(extra or {})
    attrs["grid_mapping"] = "crs"
    ds[name] = (("lat", "lon"), data, attrs)


def _variables(items: Mapping[str, tuple[Any, Mapping[str, Any] | None]]) -> dict:
    """(lat, lon) variables with their CF attributes and grid mapping, as xarray tuples."""
    new = {}
    for name, (data, extra) in items.items():
        attrs = dict(VARIABLE_ATTRS.get(name, {}))
        attrs.update(extra or {})
        attrs["grid_mapping"] = "crs"
        new[name] = (("lat", "lon"), data, attrs)
    return new


def encoding_for(ds: xr.Dataset, chunks: tuple[int, int] = (256, 256), complevel: int = 1) -> dict:
    """zlib-compressed, shuffled, chunked encoding; NaN fill for floats, no fill for the byte
    flags (``liquefiable`` has a flag value -1 for unknown), so flags read back as int8."""
    enc: dict[str, dict[str, Any]] = {}
    for name, var in ds.data_vars.items():
        if var.dims == ("lat", "lon"):
            cs = tuple(min(c, n) for c, n in zip(chunks, var.shape, strict=True))
            e: dict[str, Any] = {
                "zlib": True,
                "complevel": complevel,
                "shuffle": True,
                "chunksizes": cs,
            }
            if name in _BYTE_VARS:
                e["dtype"] = "i1"
                e["_FillValue"] = None  # every value is a flag, none is missing
            else:
                e["dtype"] = "f8"
                e["_FillValue"] = np.nan
            enc[name] = e
        else:
            enc[name] = {"_FillValue": None}
    for c in ("lat", "lon"):
        if c in ds.variables:  # a map's axes (another Dataset, e.g. a DEM run, has none)
            enc[c] = {"_FillValue": None}
    return enc


def is_dask(data) -> bool:
    """Whether ``data`` is a dask array (computed lazily, chunk by chunk)."""
    return hasattr(data, "dask")


def _default_window() -> int:
    return max(1, min(os.cpu_count() or 1, 8))


def write_netcdf(
    ds: xr.Dataset,
    path: str | os.PathLike,
    *,
    complevel: int = 1,
    window: int | None = None,
    client=None,
) -> Path:
    """Write ``ds`` to netCDF-4 atomically: a temporary file in the same folder, then
    ``os.replace``. A write that fails or is killed never replaces an existing good file (a
    killed process leaves its temporary file, which the next write of ``path`` removes; see
    :mod:`seisliq._io`).

    Dask-backed (lat, lon) variables are streamed: the chunks are computed ``window`` at a time
    (all variables of a chunk together, so a chunk's shared work is done once), each written
    into its region of the file as it completes, so memory is bounded by the window of chunks
    whatever the grid's size (xarray's own dask writer lets computed chunks pile up behind the
    file lock when computing outruns compression: measured 1.1 GiB for 2.5e7 cells in 512²
    chunks, 0.5 GiB streamed). Under a ``dask.distributed`` client (``client``, or the current
    one) the chunks are computed on its workers.

    Parameters
    ----------
    ds : xarray.Dataset   a map from :mod:`seisliq.maps` (any Dataset works)
    path : path-like      destination
    complevel : int       zlib level 1-9 (1: fast, most of the gain on smooth fields)
    window : int          chunks in flight (default: the CPUs, at most 8)
    client : distributed.Client, optional
    """
    path = Path(path)
    folder = path.resolve().parent
    if not folder.is_dir():
        raise ValueError(f"output folder does not exist: {folder}")
    encoding = encoding_for(ds, complevel=complevel)
    streamed = [v for v in ds.data_vars if ds[v].dims == ("lat", "lon") and is_dask(ds[v].data)]
    try:
        if not streamed:
            return atomic_write(
                path,
                lambda tmp: ds.to_netcdf(
                    tmp, engine="netcdf4", format="NETCDF4", encoding=encoding
                ),
            )
        return atomic_write(
            path, lambda tmp: _write_streamed(ds, streamed, encoding, tmp, window, client)
        )
    except RuntimeError as exc:  # the netCDF/HDF5 library reports I/O failures this way
        raise OSError(
            f"writing {path} failed in the netCDF library ({exc}): a full disk, a file-size "
            "limit or an I/O error; the previous file, if any, is untouched"
        ) from exc


def _write_streamed(ds, streamed, encoding, tmp, window, client) -> None:
    rest = ds.drop_vars(streamed)
    rest.to_netcdf(
        tmp,
        engine="netcdf4",
        format="NETCDF4",
        encoding={k: v for k, v in encoding.items() if k not in streamed},
    )
    _stream(ds, streamed, encoding, tmp, window or _default_window(), client)


def _stream(ds, names: list[str], encoding: dict, tmp: str, window: int, client) -> None:
    """Define ``names`` in the netCDF file ``tmp`` and fill them chunk by chunk."""
    arrays = [ds[v].data for v in names]
    chunks = arrays[0].chunks
    if any(a.chunks != chunks for a in arrays):
        arrays = [a.rechunk(chunks) for a in arrays]
    offsets = [np.concatenate([[0], np.cumsum(c)]) for c in chunks]
    blocks = [(i, j) for i in range(len(chunks[0])) for j in range(len(chunks[1]))]
    if client is None:
        try:
            from distributed import get_client

            client = get_client()
        except (ImportError, ValueError):
            client = None
    with netCDF4.Dataset(tmp, "a") as nc:
        targets = []
        for name in names:
            enc = encoding[name]
            fill = enc.get("_FillValue")
            var = nc.createVariable(
                name,
                enc["dtype"],
                ("lat", "lon"),
                zlib=enc["zlib"],
                complevel=enc["complevel"],
                shuffle=enc["shuffle"],
                chunksizes=enc["chunksizes"],
                fill_value=False if fill is None else fill,
            )
            var.setncatts({k: v for k, v in ds[name].attrs.items() if k != "_FillValue"})
            # HDF5 keeps up to 64 MiB of chunks per variable by default (13 variables: 0.8 GiB
            # of cache); whole storage chunks are written once, so a block's worth is enough
            block_bytes = max(chunks[0]) * max(chunks[1]) * np.dtype(enc["dtype"]).itemsize
            var.set_var_chunk_cache(size=max(1 << 20, 2 * block_bytes), preemption=1.0)
            targets.append(var)

        def put(block: tuple[int, int], values) -> None:
            i, j = block
            rows = slice(offsets[0][i], offsets[0][i + 1])
            cols = slice(offsets[1][j], offsets[1][j + 1])
            for var, value in zip(targets, values, strict=True):
                var[rows, cols] = np.asarray(value).astype(var.dtype, copy=False)

        sources = {b: [a.blocks[b] for a in arrays] for b in blocks}
        if client is not None:
            _stream_distributed(client, blocks, sources, window, put)
        else:
            _stream_threads(blocks, sources, window, put)


def _stream_threads(blocks, sources, window: int, put) -> None:
    """Compute blocks in a thread pool, ``window`` in flight; write each as it completes."""
    import dask  # optional heavy dependency: only for a dask-backed map

    def compute(block):
        return block, dask.compute(*sources[block], scheduler="synchronous")

    pending = set()
    todo = iter(blocks)
    with ThreadPoolExecutor(max_workers=window, thread_name_prefix="seisliq-write") as pool:
        for block in todo:
            pending.add(pool.submit(compute, block))
            if len(pending) >= window:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    put(*f.result())
        for f in pending:
            put(*f.result())


def _stream_distributed(client, blocks, sources, window: int, put) -> None:
    """Compute blocks on a dask.distributed cluster, at most max(window, 2 × its threads) in
    flight; write each block as all its variables are done."""
    from distributed import wait

    limit = max(window, 2 * sum(client.nthreads().values()))
    pending: dict = {}
    todo = iter(blocks)

    def fill() -> None:
        for block in todo:
            pending[block] = client.compute(sources[block])
            if len(pending) >= limit:
                return

    fill()
    while pending:
        wait([f for fs in pending.values() for f in fs], return_when="FIRST_COMPLETED")
        for block in [b for b, fs in pending.items() if all(f.done() for f in fs)]:
            futures = pending.pop(block)
            put(block, client.gather(futures))
            for f in futures:
                f.release()
        fill()
