"""The scenario chain on blocks of grid rows: cache-sized blocks in threads (in memory) or one
dask task per chunk, each block through the fused kernel of :mod:`seisliq.maps.kernel` with
the reach pruning (whole block, gathered runs of near cells, or a masked rectangle) and the
flag-only shortcut of :mod:`seisliq.maps.shortcut`. Elementwise, so every blocking gives the
same bits (tested). Split from :mod:`seisliq.maps.scenario` (issue 23)."""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import NDArray

from .. import seismic
from .._checks import Scratch
from ..events import Event
from ..grids.cf import FLAG, LIQUEFIABLE_FILL
from ..grids.geo import Grid
from ..seismic import MagnitudeEnergyLaw
from .building import Building
from .kernel import SoilTerms, chain_into, distance_into, frequency_kw, great_circle_terms
from .shortcut import REACH_RTOL, Shortcut, flag_shortcut, flags_by_reach
from .variables import FLOAT_VARIABLES, SCENARIO_VARIABLES

__all__ = ["BLOCK_CELLS", "MAX_THREADS", "dask_arrays", "in_memory_arrays"]

#: Cells per block of the in-memory path: the temporaries of a block stay in the CPU caches.
BLOCK_CELLS = 1 << 15
#: Most threads the in-memory path uses by default.
MAX_THREADS = 8


#: The distance variables (every other variable needs them: scratch when not selected).
_DISTANCES = ("epicentral_distance", "hypocentral_distance")


def _empty(shape, variables: tuple[str, ...] = SCENARIO_VARIABLES) -> dict[str, NDArray]:
    return {
        v: np.empty(shape, dtype=np.int8 if v in ("liquefiable", "domain_flag") else float)
        for v in variables
    }


def _chain(
    rows: slice,
    geo: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    soil: dict[str, float | NDArray[np.float64]],
    uniform_terms: SoilTerms | None,
    out: dict[str, NDArray],
    scratch: Scratch,
    *,
    event: Event,
    building: Building,
    reach: float,
    prune: bool,
    g: float,
    law: MagnitudeEnergyLaw,
    frequency_law: str,
    shortcut: Shortcut | None = None,
) -> None:
    """The whole per-cell chain on one block of grid rows, written into ``out`` (views of the
    block, shape (rows, nlon)), by the fused kernel of :mod:`seisliq.maps.kernel`.

    With a ``shortcut`` (only ``liquefiable``/``domain_flag`` selected, see
    :func:`flag_shortcut`), the flags of the cells certainly within or beyond the reach come
    from the haversine alone, and the chain runs on the thin band between them.

    ``geo`` holds the separable haversine terms of the whole grid ((nlat, 1), (nlat, 1),
    (1, nlon)); ``soil`` the block's soil (scalars or (rows, nlon) arrays); ``uniform_terms``
    the soil terms when the soil is uniform (computed once per map), else None.

    With ``prune``, the chain runs only on the smallest rectangle of the block that holds every
    cell within the reach (along a row the distance grows with |Δlon|, so the near cells of a
    row are contiguous); cells beyond the reach are NaN/``beyond_reach`` whatever the
    rectangle, so the result does not depend on the blocking.
    """
    along, across, wide = geo
    shape = (along[rows].shape[0], wide.shape[1])
    size = shape[0] * shape[1]
    if shortcut is not None and flags_by_reach(
        out,
        (along[rows], across[rows], wide),
        shortcut,
        scratch,
        uniform_terms,
        event,
        reach,
        dict(mw=event.magnitude, g=g, law=law, **frequency_kw(frequency_law)),
    ):
        return
    # the distances are needed by every variable (and the reach): scratch when not selected
    epi, hyp = (
        out[v] if v in out else scratch.get(slot, size).reshape(shape)
        for v, slot in zip(_DISTANCES, _DISTANCE_SLOTS, strict=True)
    )
    distance_into(epi, hyp, along[rows], across[rows], wide, event.depth_km)
    kw = dict(mw=event.magnitude, g=g, law=law, **frequency_kw(frequency_law))
    if not prune:
        terms = uniform_terms or SoilTerms.of(soil, building, g, law)
        chain_into(_physics_views(out), hyp, terms, None, scratch, **kw)
        return
    far = scratch.get(7, epi.size, np.bool_).reshape(shape)
    np.greater(epi, reach * (1 + REACH_RTOL), out=far)
    if np.isnan(reach):  # the event liquefies nothing: every cell is beyond reach
        far.fill(True)
    near = scratch.get(8, epi.size, np.bool_).reshape(shape)
    np.logical_not(far, out=near)
    count = near.sum(axis=1)
    total = int(count.sum())
    if total == 0:
        _beyond_reach(out, hyp, None)
        return
    if total >= _GATHER_BELOW * epi.size:
        # mostly near: the whole block, then the far cells masked (cheaper than gathering)
        terms = uniform_terms or SoilTerms.of(soil, building, g, law)
        chain_into(_physics_views(out), hyp, terms, None, scratch, **kw)
        if total < epi.size:
            _beyond_reach(out, hyp, far)
        return
    j0 = near.argmax(axis=1)
    j1 = j0 + count
    # one run per row: the last near cell of each row (found from the right) is at j1 - 1
    j_end = shape[1] - near[:, ::-1].argmax(axis=1)
    ragged = bool(np.all((j_end == j1) | (count == 0)))
    _beyond_reach(out, hyp, far)

    def terms_of(pick):  # the soil terms of the cells ``pick`` takes out of a block's arrays
        if uniform_terms is not None:
            return uniform_terms
        sub = {k: v if np.ndim(v) == 0 else pick(v) for k, v in soil.items()}
        return SoilTerms.of(sub, building, g, law)

    if ragged:  # each row's near cells are one run [j0, j1): gather, compute, scatter
        runs = [(i, int(j0[i]), int(j1[i])) for i in np.flatnonzero(count)]
        _gathered(out, hyp, runs, total, terms_of, scratch, kw)
    else:
        _masked_rectangle(out, hyp, (near, far, count), terms_of, scratch, kw)


def _gathered(out, hyp, runs, total: int, terms_of, scratch: Scratch, kw: dict) -> None:
    """The chain on the near cells of a block gathered row run by row run (``runs``: (row,
    first, end) of each row's one run of near cells), scattered back into ``out``."""

    def gather(a: NDArray) -> NDArray:
        return np.concatenate([a[i, lo:hi] for i, lo, hi in runs])

    r = scratch.get(_GATHER_SLOT, total)
    np.concatenate([hyp[i, lo:hi] for i, lo, hi in runs], out=r)
    terms = terms_of(gather)
    packed = {
        v: scratch.get(_GATHER_SLOT + 1 + k, total, a.dtype)
        for k, (v, a) in enumerate(_physics_views(out).items())
    }
    chain_into(packed, r, terms, None, scratch, **kw)
    for v, src in packed.items():
        dst, k0 = out[v], 0
        for i, lo, hi in runs:
            dst[i, lo:hi] = src[k0 : k0 + hi - lo]
            k0 += hi - lo


def _masked_rectangle(out, hyp, masks, terms_of, scratch: Scratch, kw: dict) -> None:
    """Not one run per row (a grid wider than the reach's geometry expects): the chain on the
    smallest rectangle holding every near cell, with the far cells inside it masked.
    ``masks``: (near, far, near cells per row) of the block."""
    near, far, count = masks
    near_rows = np.flatnonzero(count)
    near_cols = np.flatnonzero(near.any(axis=0))
    rs = slice(near_rows[0], near_rows[-1] + 1)
    cs = slice(near_cols[0], near_cols[-1] + 1)
    sub_far = far[rs, cs]
    terms = terms_of(lambda v: v[rs, cs])
    views = {k: v[rs, cs] for k, v in _physics_views(out).items()}
    chain_into(views, hyp[rs, cs], terms, sub_far if sub_far.any() else None, scratch, **kw)


#: Share of near cells below which a block gathers them rather than computing every cell.
_GATHER_BELOW = 0.5
#: First scratch slot of the gathered (packed) near cells (the kernel's are below 16, and
#: this module's 7 and 8 are not among them).
_GATHER_SLOT = 16
#: Scratch slots of the distances when they are not selected (above the gathered ones).
_DISTANCE_SLOTS = (40, 41)


def _physics_views(out: dict[str, NDArray]) -> dict[str, NDArray]:
    return {v: a for v, a in out.items() if v not in _DISTANCES}


def _beyond_reach(out: dict[str, NDArray], hyp: NDArray, far: NDArray | None) -> None:
    """Mark a whole block beyond the reach: NaN physics, liquefiable 0, ``beyond_reach``, or
    unknown and ``beyond_frequency_law_domain`` past the 1000 km where eq 7 ends (as in the full
    computation). ``far`` (when given) limits the eq-7 test to the cells beyond reach."""
    floats = [out[v] for v in FLOAT_VARIABLES[2:] if v in out]
    liq = out.get("liquefiable")
    if far is None:
        for a in floats:
            a.fill(np.nan)
        if liq is not None:
            liq.fill(0)
        out["domain_flag"].fill(FLAG["beyond_reach"])
    else:
        for a in floats:
            np.copyto(a, np.nan, where=far)
        if liq is not None:
            np.copyto(liq, np.int8(0), where=far)
        np.copyto(out["domain_flag"], np.int8(FLAG["beyond_reach"]), where=far)
    if hyp.max() >= seismic.MAX_DISTANCE_KM:
        lawless = hyp >= seismic.MAX_DISTANCE_KM
        if far is not None:
            lawless &= far
        if liq is not None:
            np.copyto(liq, np.int8(LIQUEFIABLE_FILL), where=lawless)
        np.copyto(out["domain_flag"], np.int8(FLAG["beyond_frequency_law_domain"]), where=lawless)


def _in_memory(
    grid: Grid,
    soil_values: dict,
    kwargs: dict,
    block_cells: int,
    threads: int,
    variables: tuple[str, ...] = SCENARIO_VARIABLES,
):
    """The chain on cache-sized blocks of rows, in threads (NumPy releases the GIL), written
    into one array per selected variable. Elementwise, so bit-identical to any other
    blocking."""
    ny, nx = grid.shape
    out = _empty(grid.shape, variables)
    rows = max(1, block_cells // nx)
    event = kwargs["event"]
    geo = great_circle_terms(event.latitude, event.longitude, grid.lat[:, None], grid.lon[None, :])
    uniform = all(np.ndim(v) == 0 for v in soil_values.values())
    terms = (
        SoilTerms.of(soil_values, kwargs["building"], kwargs["g"], kwargs["law"])
        if uniform
        else None
    )
    starts = list(range(0, ny, rows))
    shortcut = flag_shortcut(terms, variables, kwargs)

    def work(part: list[int]) -> None:
        scratch = Scratch(rows * nx)
        for i0 in part:
            sl = slice(i0, min(i0 + rows, ny))
            soil_b = {k: v if np.ndim(v) == 0 else v[sl] for k, v in soil_values.items()}
            views = {v: a[sl] for v, a in out.items()}
            _chain(sl, geo, soil_b, terms, views, scratch, shortcut=shortcut, **kwargs)

    threads = min(threads, len(starts))
    if threads <= 1:
        work(starts)
    else:  # contiguous runs of blocks, one per thread, each with its scratch buffers
        parts = [list(p) for p in np.array_split(starts, threads)]
        futures = [_pool(threads - 1).submit(work, p) for p in parts[1:]]
        work(parts[0])  # the calling thread takes the first run
        for f in futures:
            f.result()
    return out


_POOLS: dict[int, object] = {}
_POOL_LOCK = threading.Lock()


def _forget_pools() -> None:  # a forked child has none of its parent's threads
    global _POOL_LOCK
    _POOLS.clear()
    _POOL_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_forget_pools)


def _pool(workers: int):
    """A process-wide thread pool of ``workers`` threads, started once (starting threads costs
    milliseconds on a loaded machine, as much as a small map)."""
    with _POOL_LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            pool = _POOLS[workers] = ThreadPoolExecutor(workers, thread_name_prefix="seisliq-map")
        return pool


def _stacked_block(lat_b, lon_b, *soil_blocks, names, uniform, kwargs, variables):
    soil = dict(uniform)
    soil.update(zip(names, soil_blocks, strict=True))
    # one dask task: cache-blocked, single-threaded (dask runs the chunks in parallel)
    # lat/lon come as lazily broadcast 2-D blocks (one block per output block)
    grid = Grid(lon_b[0, :], lat_b[:, 0])
    out = _in_memory(grid, soil, kwargs, BLOCK_CELLS, threads=1, variables=variables)
    return np.stack([np.asarray(out[v], dtype=np.float64) for v in variables])


def in_memory_arrays(
    grid: Grid, soil_values: dict, kwargs: dict, threads: int | None, variables: tuple[str, ...]
) -> dict[str, NDArray]:
    """The selected ``variables`` of the whole grid in memory: cache-sized blocks of rows
    (:data:`BLOCK_CELLS`), ``threads`` threads (default: the CPUs, at most
    :data:`MAX_THREADS`)."""
    if threads is None:
        threads = max(1, min(os.cpu_count() or 1, MAX_THREADS))
    return _in_memory(grid, soil_values, kwargs, BLOCK_CELLS, threads, variables)


def dask_arrays(
    grid: Grid,
    soil_values: dict,
    varying: list[str],
    kwargs: dict,
    variables: tuple[str, ...],
    chunks: tuple[int, int],
) -> dict:
    """The selected ``variables`` as dask arrays of (lat, lon) ``chunks``: one task per chunk
    (:func:`_stacked_block`), computed lazily."""
    import dask.array as da  # optional heavy dependency: only for a chunked map

    cy, cx = chunks
    lat_d = da.broadcast_to(
        da.from_array(grid.lat[:, None], chunks=(cy, 1)), grid.shape, chunks=(cy, cx)
    )
    lon_d = da.broadcast_to(
        da.from_array(grid.lon[None, :], chunks=(1, cx)), grid.shape, chunks=(cy, cx)
    )
    fields = [da.asarray(soil_values[n]).rechunk((cy, cx)) for n in varying]
    args = [lat_d, "ij", lon_d, "ij"]
    for fld in fields:
        args += [fld, "ij"]
    stack = da.blockwise(
        _stacked_block,
        "vij",
        *args,
        new_axes={"v": len(variables)},
        dtype=np.float64,
        concatenate=True,
        names=varying,
        uniform={k: v for k, v in soil_values.items() if k not in varying},
        kwargs=kwargs,
        variables=variables,
    )
    arrays = {v: stack[i] for i, v in enumerate(variables)}
    for v in ("liquefiable", "domain_flag"):
        if v in arrays:
            arrays[v] = arrays[v].astype(np.int8)
    return arrays
