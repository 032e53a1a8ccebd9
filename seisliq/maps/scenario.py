r"""Scenario hazard maps: one earthquake, a lon/lat grid and its soil, through eqs 3a and 5–8.

For each cell (paper section 7.1):

1. epicentral distance (great circle, :mod:`seisliq.maps.geo`) and hypocentral distance r;
2. dominant frequency f(r) (eq 7) and the energy density e the event imparts (eq 6 inverted);
3. Γ_L at the layer depth H under the dry layer L (eq 3a) and e_L (eq 5);
4. the magnitude limit (eq 8 with that Γ_L), the margin Mw − Mw_limit and ``liquefiable``
   (margin > 0 in a column whose susceptible layer reaches below the water table);
5. where liquefiable: the depth at which liquefaction starts (section 4.4) and the isostatic
   sinking of a reference building (section 7.2).

``gamma`` is the peak acceleration that eqs 5–7 imply, Γ = 2π f sqrt(e/ρ_g)/g, so that
Γ > Γ_L exactly when e > e_L and when the margin is positive.

Model only what the scene needs: the event can liquefy no cell farther than
:func:`reach_km`, the largest epicentral distance at which it reaches the limit of eq 8 for the
most susceptible soil of the grid (the smallest ρ_g Γ_L², which sets the limit). With
``prune=True`` (default) only the distances are computed beyond it (per block, the chain runs on
the smallest rectangle holding the cells within reach); beyond it ``domain_flag`` is
``beyond_reach`` and ``liquefiable`` 0 -- or ``beyond_frequency_law_domain`` and -1 past the
1000 km where eq 7 ends, as in the full computation. ``liquefiable`` and the flags equal those
of the full computation, and every value within reach is bit-identical (tested).

Model only what the map needs: ``variables`` selects the outputs; the kernel then computes and
allocates only what they need (the distances, f, log10 r, the limit and the margin in scratch
buffers when not selected, since ``domain_flag`` needs them), and every selected variable is
bit-identical to the full map's (tested, in memory and chunked). ``liquefiable`` alone on a
uniform soil takes the haversine only, except on a band 1e-6 wide around the reach where the
chain runs (:func:`_flag_shortcut`: the margin falls with r, so the flag is certain off it).

The magnitude limit is eq 6 evaluated at e = e_L (the paper's derivation of eq 8, section 7.1),
equal to :func:`seismic.magnitude_limit` to rounding (tested at 1e-13).

The per-cell chain is the fused, cache-blocked kernel of :mod:`seisliq.maps.kernel`: the
foundation's equations (:mod:`seisliq.theory`, :mod:`seisliq.seismic`) written in place on
blocks of rows, equal to the chain of foundation calls to a few ulp (tested cell by cell);
cells outside their domains are NaN and ``domain_flag`` says why. Within reach, a block whose
cells are mostly beyond it gathers each row's run of near cells, computes them and scatters
them back.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import seismic, theory
from .._checks import Scratch
from ..constants import G
from ..events import Event
from ..fields.soil import SoilFields, field_attrs
from ..grids.cf import FLAG, LIQUEFIABLE_FILL, base_dataset
from ..grids.geo import Grid
from ..groundmotion.paper import IMPLIED_RESIDUALS, paper_comment
from ..probability import DEFAULT_MU_SIGMA_LN
from ..seismic import PAPER_EQ6, MagnitudeEnergyLaw
from .building import REFERENCE_BUILDING, Building
from .kernel import (
    SoilTerms,
    chain_into,
    distance_into,
    frequency_kw,
    great_circle_terms,
)

if TYPE_CHECKING:
    import xarray as xr

from .paper_probability import _is_dask, _paper_post, _plan_variables
from .shortcut import REACH_RTOL, _flag_shortcut, _flags_by_reach, _Shortcut

__all__ = [
    "REFERENCE_BUILDING",
    "SCENARIO_VARIABLES",
    "Building",
    "Event",
    "footprint",
    "reach_km",
    "scenario_map",
    "select_variables",
]

#: Density standing for the grid's most susceptible soil in the reach (only ρ_g Γ_L² matters).
_REACH_RHO = 2650.0
#: Cells per block of the in-memory path: the temporaries of a block stay in the CPU caches.
BLOCK_CELLS = 1 << 15
#: Most threads the in-memory path uses by default.
MAX_THREADS = 8
#: Default dask chunk (lat, lon): 2**20 cells, ~120 MB of float64 outputs per chunk in flight.
DEFAULT_CHUNKS = (1024, 1024)

FLOAT_VARIABLES = (
    "epicentral_distance",
    "hypocentral_distance",
    "dominant_frequency",
    "energy_density",
    "gamma_implied",
    "gamma_l",
    "threshold_energy_density",
    "magnitude_limit",
    "magnitude_margin",
    "liquefaction_onset_depth",
    "building_sinking",
)
#: The data variables of a scenario map, in order (``liquefiable`` and ``domain_flag`` are
#: bytes).
SCENARIO_VARIABLES = (*FLOAT_VARIABLES, "liquefiable", "domain_flag")


def check_map_event(event: Event) -> None:
    """A map needs a magnitude and a depth at or below the surface: ValueError otherwise."""
    if event.magnitude is None:
        raise ValueError("event: a map needs the event's magnitude (Mw)")
    if event.depth_km < 0:
        raise ValueError(
            f"event depth_km out of domain for a map: allowed >= 0 km, got {event.depth_km}"
        )


def _susceptibility(mu, rho_g, dry, depth, porosity, rho_w, threshold="paper"):
    """ρ_g Γ_L² of saturatable, valid cells (+inf elsewhere): the smaller, the farther it
    liquefies (eq 8 depends on the soil only through log10(ρ_g Γ_L²))."""
    gl = np.asarray(
        theory.gamma_l_threshold(
            mu, rho_g, threshold=threshold, porosity=porosity, water_table_depth=dry,
            layer_depth=depth, rho_w=rho_w, errors="nan",
        )
    )  # fmt: skip
    dry, depth = np.asarray(dry, float), np.asarray(depth, float)
    saturated = (dry == 0) | (depth > dry)
    s = np.asarray(rho_g, float) * gl * gl
    return np.where(saturated & (s >= 0), s, np.inf)  # NaN (invalid soil) never the minimum


def reach_km(
    event: Event,
    soil: SoilFields,
    *,
    g: float = G,
    law: MagnitudeEnergyLaw = PAPER_EQ6,
    frequency_law: str = "paper",
) -> float:
    """Largest epicentral distance [km] at which ``event`` can liquefy the grid's most
    susceptible soil (eq 8 inverted by :func:`seisliq.seismic.max_distance`); NaN when it can
    liquefy none of it, even at the epicentre; infinite (nothing pruned) when a saturated cell
    has neutrally buoyant grains (Γ_L = 0)."""
    names = ("mu", "rho_g", "water_table_depth", "layer_depth", "porosity")
    args = [getattr(soil, n) for n in names]
    if any(_is_dask(a) for a in args):
        import dask.array as da

        shape = next(a.shape for a in args if np.ndim(a) > 0)
        chunks = next(a.chunks for a in args if _is_dask(a))
        lifted = [da.broadcast_to(da.asarray(a), shape).rechunk(chunks) for a in args]
        strength = da.map_blocks(_susceptibility, *lifted, soil.rho_w, soil.threshold, dtype=float)
        smin = float(strength.min().compute())
    else:
        smin = float(np.min(_susceptibility(*args, soil.rho_w, soil.threshold)))
    if smin == 0:  # neutrally buoyant grains: Γ_L = 0, eq 8 has no finite limit to prune by
        return float("inf")
    if not np.isfinite(smin):
        return float("nan")
    return float(
        seismic.max_distance(
            event.magnitude,
            0.0,
            _REACH_RHO,
            depth_km=event.depth_km,
            gamma_l=np.sqrt(smin / _REACH_RHO),
            g=g,
            law=law,
            frequency_law=frequency_law,
            errors="nan",
        )
    )


def select_variables(variables: Iterable[str] | str | None) -> tuple[str, ...]:
    """The scenario variables to compute, in :data:`SCENARIO_VARIABLES` order: all for None,
    else the named ones (a name or an iterable of names) and ``domain_flag`` (always kept)."""
    if variables is None:
        return SCENARIO_VARIABLES
    try:
        names = [variables] if isinstance(variables, str) else list(variables)
    except TypeError:
        names = [variables]
    bad = [v for v in names if not isinstance(v, str) or v not in SCENARIO_VARIABLES]
    if bad or not names:
        raise ValueError(
            f"variables out of domain: allowed one or more of {', '.join(SCENARIO_VARIABLES)}; "
            f"got {bad if bad else names!r}"
        )
    chosen = {*names, "domain_flag"}
    return tuple(v for v in SCENARIO_VARIABLES if v in chosen)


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
    shortcut: _Shortcut | None = None,
) -> None:
    """The whole per-cell chain on one block of grid rows, written into ``out`` (views of the
    block, shape (rows, nlon)), by the fused kernel of :mod:`seisliq.maps.kernel`.

    With a ``shortcut`` (only ``liquefiable``/``domain_flag`` selected, see
    :func:`_flag_shortcut`), the flags of the cells certainly within or beyond the reach come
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
    if shortcut is not None and _flags_by_reach(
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
    if ragged:  # each row's near cells are one run [j0, j1): gather, compute, scatter
        runs = [(i, int(j0[i]), int(j1[i])) for i in np.flatnonzero(count)]

        def gather(a: NDArray) -> NDArray:
            return np.concatenate([a[i, lo:hi] for i, lo, hi in runs])

        r = scratch.get(_GATHER_SLOT, total)
        np.concatenate([hyp[i, lo:hi] for i, lo, hi in runs], out=r)
        if uniform_terms is not None:
            terms = uniform_terms
        else:
            sub = {k: v if np.ndim(v) == 0 else gather(v) for k, v in soil.items()}
            terms = SoilTerms.of(sub, building, g, law)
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
        return
    # not one run per row (a grid wider than the reach's geometry expects): the smallest
    # rectangle holding every near cell, with the far cells inside it masked
    near_rows = np.flatnonzero(count)
    near_cols = np.flatnonzero(near.any(axis=0))
    rs = slice(near_rows[0], near_rows[-1] + 1)
    cs = slice(near_cols[0], near_cols[-1] + 1)
    sub_far = far[rs, cs]
    if uniform_terms is not None:
        terms = uniform_terms
    else:
        sub = {k: v if np.ndim(v) == 0 else v[rs, cs] for k, v in soil.items()}
        terms = SoilTerms.of(sub, building, g, law)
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


_DISTANCES = ("epicentral_distance", "hypocentral_distance")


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
    shortcut = _flag_shortcut(terms, variables, kwargs)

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
    from concurrent.futures import ThreadPoolExecutor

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


def _normalise_chunks(chunks, shape) -> tuple[int, int] | None:
    if chunks is None or chunks is False:
        return None
    if chunks is True or chunks == "auto":
        chunks = DEFAULT_CHUNKS
    if np.ndim(chunks) == 0:
        chunks = (int(chunks), int(chunks))
    cy, cx = (int(c) for c in chunks)
    if cy < 1 or cx < 1:
        raise ValueError(f"chunks out of domain: allowed >= 1 cells, got {chunks}")
    return (min(cy, shape[0]), min(cx, shape[1]))


def scenario_map(
    event: Event,
    grid: Grid,
    soil: SoilFields | str = "clay",
    *,
    chunks: int | tuple[int, int] | str | None = None,
    prune: bool = True,
    building: Building = REFERENCE_BUILDING,
    g: float = G,
    law: MagnitudeEnergyLaw = PAPER_EQ6,
    frequency_law: str = "paper",
    threads: int | None = None,
    variables: Iterable[str] | str | None = None,
    probability: bool = False,
    mu_sigma_ln: float = DEFAULT_MU_SIGMA_LN,
    land_mask: bool = False,
) -> xr.Dataset:
    """Scenario map of the paper's route: the Γ that eqs 5-7 imply against Γ_L (eqs 3a, 5-8,
    §4.4, §7.2). The implied Γ is an upper envelope (about 10× the recorded Γ on the shared
    records): use :func:`seisliq.maps.hazard_map` with ``shaking="gmm"`` for expected shaking.

    Parameters
    ----------
    event : Event                 magnitude, epicentre and depth
    grid : Grid                   cell centres (:meth:`Grid.from_bbox` or a template file)
    soil : SoilFields or str      uniform or per-cell soil (a preset name: uniform preset soil
                                  with the default layer depth)
    chunks : int, (int, int), "auto" or None
        None computes in memory with NumPy; otherwise a dask-backed Dataset with these
        (lat, lon) chunks, computed lazily chunk by chunk (e.g. by :func:`write_netcdf`, or on a
        ``dask.distributed`` cluster when a client is active)
    prune : bool                  skip the chain beyond :func:`reach_km` (result unchanged)
    building : Building           the section-7.2 building of ``building_sinking``
    g : float                     gravitational acceleration [m s-2] (the paper's Fig 5: 9.8)
    law, frequency_law            eq 6 coefficients and eq 7 variant (:mod:`seisliq.seismic`)
    threads : int, optional       threads of the in-memory path (default: the CPUs, at most 8)
    variables : iterable of str, optional
        the variables to compute (default None: all of :data:`SCENARIO_VARIABLES` and
        ``p_liquefaction``); ``domain_flag`` is always kept. Only what they need is computed
        and allocated, and each equals the same variable of the full map bit for bit.
    probability : bool            add ``p_liquefaction``: P(Γ > Γ_L) with ln Γ normal about
                                  the implied Γ with the scatter measured on records
                                  (``IMPLIED_RESIDUALS`` of the frequency law, in
                                  :mod:`seisliq.groundmotion.paper`) and μ lognormal
                                  (``mu_sigma_ln``); every cell is then computed (no
                                  pruning: p is not 0 beyond the reach)
    land_mask : bool              cells at sea are not mapped (flag ``at_sea``)

    Returns
    -------
    xarray.Dataset with the selected variables on (lat, lon), the per-cell soil fields, CF
    attributes, and the event, soil and reach as global attributes.
    """
    wanted, selected, extras = _plan_variables(variables, probability, land_mask)
    if "p_liquefaction" in extras:
        prune = False  # p is not 0 beyond the reach: every cell is computed
    check_map_event(event)
    if isinstance(soil, str):
        soil = SoilFields.from_soil(soil)
    soil.check_shape(grid.shape)
    seismic._law_split(frequency_law)  # fail early on a bad name
    if not (np.isfinite(g) and g > 0):
        raise ValueError(f"g out of domain: allowed finite and > 0 m s-2, got {g}")
    reach = reach_km(event, soil, g=g, law=law, frequency_law=frequency_law)
    kwargs = dict(
        event=event,
        building=building,
        reach=reach,
        prune=prune,
        g=g,
        law=law,
        frequency_law=frequency_law,
    )
    soil_values = soil.values()
    varying = soil.varying()
    chunks = _normalise_chunks(chunks, grid.shape)
    if chunks is None:
        threads = max(1, min(os.cpu_count() or 1, MAX_THREADS)) if threads is None else threads
        arrays = _in_memory(grid, soil_values, kwargs, BLOCK_CELLS, threads, selected)
    else:
        import dask.array as da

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
            new_axes={"v": len(selected)},
            dtype=np.float64,
            concatenate=True,
            names=varying,
            uniform={k: v for k, v in soil_values.items() if k not in varying},
            kwargs=kwargs,
            variables=selected,
        )
        arrays = {v: stack[i] for i, v in enumerate(selected)}
        for v in ("liquefiable", "domain_flag"):
            if v in arrays:
                arrays[v] = arrays[v].astype(np.int8)
    attrs = {
        **event.attrs(),
        **soil.attrs(),
        **building.attrs(),
        "reach_km": reach,
        "pruned": np.int8(prune),
        "gravity": g,
        "eq6_coefficients": f"Mw = {law.intercept:.6g} + {law.energy_slope:.6g} log10(e) + "
        f"{law.distance_slope:.6g} log10(r)",
        "frequency_law": frequency_law,
    }
    title = (
        f"Buoyancy-controlled liquefaction scenario: Mw {event.magnitude:g} {event.name}".rstrip()
    )
    if extras:
        implied_sigma = IMPLIED_RESIDUALS[frequency_law][1]
        arrays = _paper_post(arrays, grid, extras, mu_sigma_ln, land_mask, implied_sigma)
        attrs["p_liquefaction_definition"] = (
            f"P(Gamma > Gamma_L), ln Gamma normal about the implied Gamma of eqs 5-7 with "
            f"sigma_ln {implied_sigma:g} (its scatter against records), mu lognormal with "
            f"sigma_ln {mu_sigma_ln:g}"
        )
    keep = (
        selected if wanted is None else [v for v in selected if v in wanted or v == "domain_flag"]
    )
    items = {name: (arrays[name], None) for name in (*keep, *extras)}
    if "gamma_implied" in items:
        items["gamma_implied"] = (
            arrays["gamma_implied"],
            {"comment": paper_comment(frequency_law)},
        )
    if "magnitude_margin" in items:
        items["magnitude_margin"] = (
            arrays["magnitude_margin"],
            {"comment": "liquefiable where > 0 in a saturated column"},
        )
    items.update({name: (soil_values[name], field_attrs(name)) for name in varying})
    ds = base_dataset(grid, title, attrs, items)
    return ds


def footprint(ds: xr.Dataset) -> dict[str, float]:
    """Liquefiable area [km2], its number of cells, and the farthest liquefiable epicentral
    distance [km] of a map (cell areas on the sphere)."""
    lat = np.asarray(ds["lat"].values)
    lon = np.asarray(ds["lon"].values)
    grid = Grid(lon, lat)
    liq = np.asarray(ds["liquefiable"].values) == 1
    area = float(np.sum(np.where(liq, grid.cell_area_km2(), 0.0)))
    dist = np.asarray(ds["epicentral_distance"].values)
    far = float(np.max(dist[liq])) if liq.any() else float("nan")
    return {"area_km2": area, "cells": int(liq.sum()), "max_distance_km": far}
