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
chain runs (:func:`flag_shortcut`: the margin falls with r, so the flag is certain off it).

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

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from .. import seismic, theory
from ..constants import G
from ..events import Event
from ..fields.soil import SoilFields, field_attrs
from ..grids.cf import base_dataset, is_dask
from ..grids.geo import Grid
from ..groundmotion.paper import IMPLIED_RESIDUALS, paper_comment
from ..probability import DEFAULT_MU_SIGMA_LN
from ..seismic import PAPER_EQ6, MagnitudeEnergyLaw
from . import scenario_blocks
from .building import REFERENCE_BUILDING, Building
from .paper_probability import paper_post
from .variables import FLOAT_VARIABLES, SCENARIO_VARIABLES, plan_variables, select_variables

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "FLOAT_VARIABLES",
    "REFERENCE_BUILDING",
    "SCENARIO_VARIABLES",
    "Building",
    "Event",
    "check_map_event",
    "footprint",
    "reach_km",
    "scenario_map",
    "select_variables",
]

#: Density standing for the grid's most susceptible soil in the reach (only ρ_g Γ_L² matters).
_REACH_RHO = 2650.0
#: Default dask chunk (lat, lon): 2**20 cells, ~120 MB of float64 outputs per chunk in flight.
DEFAULT_CHUNKS = (1024, 1024)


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
    if any(is_dask(a) for a in args):
        import dask.array as da  # optional heavy dependency: only for a chunked soil

        shape = next(a.shape for a in args if np.ndim(a) > 0)
        chunks = next(a.chunks for a in args if is_dask(a))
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
    wanted, selected, extras = plan_variables(variables, probability, land_mask)
    if "p_liquefaction" in extras:
        prune = False  # p is not 0 beyond the reach: every cell is computed
    soil = _checked_inputs(event, grid, soil, g, frequency_law)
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
    chunks = _normalise_chunks(chunks, grid.shape)
    if chunks is None:
        arrays = scenario_blocks.in_memory_arrays(grid, soil_values, kwargs, threads, selected)
    else:
        arrays = scenario_blocks.dask_arrays(
            grid, soil_values, soil.varying(), kwargs, selected, chunks
        )
    attrs = _global_attrs(event, soil, building, kwargs)
    if extras:
        implied_sigma = IMPLIED_RESIDUALS[frequency_law][1]
        arrays = paper_post(arrays, grid, extras, mu_sigma_ln, land_mask, implied_sigma)
        attrs["p_liquefaction_definition"] = (
            f"P(Gamma > Gamma_L), ln Gamma normal about the implied Gamma of eqs 5-7 with "
            f"sigma_ln {implied_sigma:g} (its scatter against records), mu lognormal with "
            f"sigma_ln {mu_sigma_ln:g}"
        )
    keep = (
        selected if wanted is None else [v for v in selected if v in wanted or v == "domain_flag"]
    )
    items = _items(arrays, (*keep, *extras), frequency_law)
    items.update({name: (soil_values[name], field_attrs(name)) for name in soil.varying()})
    title = (
        f"Buoyancy-controlled liquefaction scenario: Mw {event.magnitude:g} {event.name}".rstrip()
    )
    return base_dataset(grid, title, attrs, items)


def _checked_inputs(event: Event, grid: Grid, soil, g: float, frequency_law: str) -> SoilFields:
    """The soil of the map (a preset name made uniform fields) once the event, the soil's
    shape, the frequency law and g are checked (ValueError naming the input otherwise)."""
    check_map_event(event)
    if isinstance(soil, str):
        soil = SoilFields.from_soil(soil)
    soil.check_shape(grid.shape)
    if not any(frequency_law == law for law in seismic.FREQUENCY_LAWS):  # fail early
        raise ValueError(
            f"frequency_law must be one of {', '.join(seismic.FREQUENCY_LAWS)}, "
            f"got {frequency_law!r}"
        )
    if not (np.isfinite(g) and g > 0):
        raise ValueError(f"g out of domain: allowed finite and > 0 m s-2, got {g}")
    return soil


def _global_attrs(event: Event, soil: SoilFields, building: Building, kwargs: dict) -> dict:
    """The global attributes of a scenario map: event, soil, building, reach and laws."""
    law = kwargs["law"]
    return {
        **event.attrs(),
        **soil.attrs(),
        **building.attrs(),
        "reach_km": kwargs["reach"],
        "pruned": np.int8(kwargs["prune"]),
        "gravity": kwargs["g"],
        "eq6_coefficients": f"Mw = {law.intercept:.6g} + {law.energy_slope:.6g} log10(e) + "
        f"{law.distance_slope:.6g} log10(r)",
        "frequency_law": kwargs["frequency_law"],
    }


def _items(arrays: dict, names, frequency_law: str) -> dict:
    """The map's variables (name -> (data, extra attributes)) in ``names`` order."""
    items = {name: (arrays[name], None) for name in names}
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
    return items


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
