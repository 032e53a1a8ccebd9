r"""ShakeMap-driven maps: observed/estimated shaking (USGS ``grid.xml``) against Γ_L.

The grid itself is read by :mod:`seisliq.maps.readers.shakemap_grid`.

:func:`shakemap_map` maps, per cell (paper eqs 1–3a, 5, §4.4, §7.2):

* Γ and e = ρ_g v² (section 7.1), the shaking's own angular frequency ω = gΓ/v (a sinusoid's
  peak acceleration over peak velocity) and e_L at that ω (eq 5), so that
  e/e_L = (Γ/Γ_L)² exactly;
* Γ_L at the layer depth under the cell's water table (eq 3a), Γ_GE (eq 2; a building
  standing on the surface has V_im(0) = 0, so Γ_GE = μ, eq 1c) and the regime (eqs 1a–1c);
* the margin Γ/Γ_L and ``liquefiable`` (Γ > Γ_L in a saturated column), the onset depth and
  the reference building's sinking.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .. import seismic, theory
from .._checks import renamed_keywords
from ..constants import G
from ..fields.land import land_mask as compute_land
from ..fields.land import land_source
from ..fields.rasters import field_on_grid
from ..fields.shakemap_grid import ShakeMapGrid, check_values, read_shakemap
from ..fields.soil import SoilFields, field_attrs
from ..geo import epicentral_km
from ..grids.cf import FLAG, LIQUEFIABLE_FILL, add_variable, base_dataset, reflag_uncovered
from ..grids.geo import Grid, bilinear
from ..groundmotion.shakemap import STANDARD_GRAVITY, shakemap_shaking
from .building import REFERENCE_BUILDING, Building
from .probabilistic import SoilUncertainty, probability_chain

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["SHAKEMAP_VARIABLES", "ShakeMapGrid", "read_shakemap", "shakemap_map"]

SHAKEMAP_VARIABLES = (
    "gamma",
    "pgv",
    "energy_density",
    "dominant_frequency",
    "gamma_l",
    "gamma_ge",
    "threshold_energy_density",
    "gamma_ratio",
    "regime",
    "liquefiable",
    "liquefaction_onset_depth",
    "building_sinking",
    "epicentral_distance",
    "hypocentral_distance",
    "domain_flag",
)


def _shaking_flag(gamma, pgv, inside):
    """Per cell: 0 where the shaking is usable (finite, PGA >= 0, PGV > 0), else
    ``outside_shakemap`` (not covered) or ``shaking_unusable`` (NaN, infinite or negative)."""
    with np.errstate(invalid="ignore"):
        usable = np.isfinite(gamma) & np.isfinite(pgv) & (gamma >= 0) & (pgv > 0)
    return np.where(
        ~inside, FLAG["outside_shakemap"], np.where(usable, 0, FLAG["shaking_unusable"])
    ).astype(np.int8)


def _chain(gamma, pgv, lat, lon, soil, event, building, immersed_fraction, g, shake_flag=None):
    epi = epicentral_km(event.latitude, event.longitude, lat, lon)
    hyp = np.asarray(seismic.hypocentral_distance(epi, event.depth_km, errors="nan"))
    mu, rho_g, rho_w = soil["mu"], soil["rho_g"], soil["rho_w"]
    dry, depth = soil["water_table_depth"], soil["layer_depth"]
    gl = np.asarray(
        theory.gamma_l_threshold(
            mu, rho_g, threshold=soil.get("threshold", "paper"), porosity=soil["porosity"],
            water_table_depth=dry, layer_depth=depth, rho_w=rho_w, errors="nan",
        )
    )  # fmt: skip
    ge = np.asarray(theory.gamma_ge(mu, immersed_fraction, building.rho_b, rho_w, errors="nan"))
    if shake_flag is None:
        shake_flag = _shaking_flag(gamma, pgv, True)
    bad_shake = shake_flag != 0
    gamma = np.where(bad_shake, np.nan, gamma)
    pgv = np.where(bad_shake, np.nan, pgv)
    e = np.asarray(seismic.energy_density(pgv, rho_g, errors="nan"))
    with np.errstate(invalid="ignore", divide="ignore"):
        freq = g * gamma / (2.0 * np.pi * pgv)
        ratio = gamma / gl
    el = np.asarray(seismic.threshold_energy_density(gl, freq, rho_g, g, errors="nan"))
    regime = np.asarray(theory.classify(gamma, gl, ge), dtype=np.int8)
    rho_eff = np.asarray(theory.effective_density(rho_g, soil["porosity"], rho_w, errors="nan"))
    saturated = (np.asarray(dry) == 0) | (np.asarray(depth) > np.asarray(dry))
    shape = np.broadcast_shapes(np.shape(gamma), np.shape(gl), np.shape(rho_eff))
    flag = np.select(
        [bad_shake, np.isnan(gl) | np.isnan(rho_eff), ~saturated],
        [shake_flag, FLAG["soil_out_of_domain"], FLAG["dry_column"]],
        FLAG["computed"],
    ).astype(np.int8)
    flag = np.broadcast_to(flag, shape)
    with np.errstate(invalid="ignore"):
        yes = (flag == FLAG["computed"]) & (gamma > gl)  # eq 1a/3a, whatever Γ_GE (eq 2)
    liq = np.where(
        flag == FLAG["computed"], yes, np.where(flag == FLAG["dry_column"], 0, LIQUEFIABLE_FILL)
    ).astype(np.int8)
    onset = np.where(yes, theory.liquefaction_onset_depth(dry, depth, errors="nan"), np.nan)
    sink = theory.building_sinking(
        building.height, building.rho_b, rho_eff, building.foundation_depth, errors="nan"
    )
    out = {
        "gamma": gamma,
        "pgv": pgv,
        "energy_density": e,
        "dominant_frequency": freq,
        "gamma_l": gl,
        "gamma_ge": ge,
        "threshold_energy_density": el,
        "gamma_ratio": ratio,
        "regime": regime,
        "liquefiable": liq,
        "liquefaction_onset_depth": onset,
        "building_sinking": np.where(yes, sink, np.nan),
        "epicentral_distance": epi,
        "hypocentral_distance": hyp,
        "domain_flag": flag,
    }
    return {k: np.broadcast_to(v, shape) for k, v in out.items()}


@renamed_keywords(water_table="water_table_depth", uncertainty="uncertainty_xml")
def shakemap_map(
    shakemap: ShakeMapGrid | str | os.PathLike,
    soil: SoilFields | str = "sand",
    *,
    grid: Grid | None = None,
    water_table_depth=None,
    layer_depth=None,
    immersed_fraction: float = 0.0,
    building: Building = REFERENCE_BUILDING,
    g: float = G,
    uncertainty_xml: ShakeMapGrid | str | os.PathLike | None = None,
    soil_uncertainty: SoilUncertainty | None = None,
    land_mask: bool = False,
    p_cut: float = 0.5,
    memory: int | None = None,
    shaking_sigma: str = "integrate",
) -> xr.Dataset:
    """Hazard map from a ShakeMap: Γ, e, regime and Γ/Γ_L per cell (eqs 1–3a, 5), and the
    probability of liquefaction where the ShakeMap's uncertainty is known.

    Parameters
    ----------
    shakemap : ShakeMapGrid or path   the shaking (:func:`read_shakemap`)
    soil : SoilFields or str          soil (a preset name, or fields on ``grid``)
    grid : Grid, optional             target grid; default the ShakeMap's own nodes. Shaking is
                                      interpolated bilinearly onto it (NaN outside the ShakeMap)
    water_table_depth : float, path or (lon, lat, values), optional
        L [m]: a number, or a raster (GeoTIFF/netCDF) regridded onto the grid; replaces the
        soil's water table
    layer_depth : float or array, optional   H [m]; replaces the soil's layer depth
    immersed_fraction : float         V_im(0)/V_TOT of the building in eq 2 (0: on the surface)
    building : Building               section-7.2 building (its density enters eq 2)
    g : float                         gravitational acceleration [m s-2]; Γ = PGA/g in the file
    uncertainty_xml : path or ShakeMapGrid, optional
        the event's ``uncertainty.xml`` (keyword ``uncertainty`` until seisliq 0.3): with it
        (or with a grid that carries ``STDPGA``) the map adds ``pga_median``,
        ``pga_sigma_ln`` and ``p_liquefaction`` (see :mod:`seisliq.maps.probabilistic`),
        and ``liquefiable`` becomes p >= ``p_cut``
    soil_uncertainty : SoilUncertainty, optional   μ, L and H uncertainty of p
    land_mask : bool                  cells at sea are not mapped (flag ``at_sea``)
    p_cut : float                     the probability above which a cell is ``liquefiable``
    memory : int, optional            memory budget [bytes] of reading the grids (default
                                      :func:`seisliq.maps.budget.default_budget`)
    shaking_sigma : str               "integrate" (default: p over the lognormal PGA) or
                                      "median" (p at the median PGA)

    Inputs with no usable value are refused (ValueError naming the file): shaking NaN,
    infinite or negative at every cell, σ of ln PGA NaN at every cell with usable shaking, a
    water-table raster that covers no cell. Where they are partly usable, the cells without a
    usable value are NaN and ``domain_flag`` says why (``outside_shakemap``,
    ``shaking_unusable``, ``sigma_unusable``, ``outside_raster``).
    """
    sm = _shaking_grid(shakemap, memory)
    target = grid or sm.grid
    soil, water_missing = _soil_on(soil, target, water_table_depth, layer_depth)
    event = sm.to_event()
    gamma, pgv, inside = _shaking_on(sm, grid, target)
    shake_flag = _shaking_flag(gamma, pgv, inside)
    _refuse_unusable(sm, shake_flag, inside, target)
    values = soil.values()
    out = _chain(
        gamma,
        pgv,
        target.lat[:, None],
        target.lon[None, :],
        values,
        event,
        building,
        immersed_fraction,
        g,
        shake_flag,
    )
    if water_missing is not None:
        out["domain_flag"] = reflag_uncovered(out["domain_flag"], water_missing)
    attrs = {
        **event.attrs(),
        **soil.attrs(),
        **building.attrs(),
        **_shakemap_attrs(sm),
        "gravity": g,
        "immersed_fraction": immersed_fraction,
    }
    ds = base_dataset(
        target, f"Buoyancy-controlled liquefaction from ShakeMap: {event.name}", attrs
    )
    names = list(SHAKEMAP_VARIABLES)
    sigma_known = uncertainty_xml is not None or "STDPGA" in sm.fields
    if sigma_known:
        out.update(
            _probability(
                sm,
                uncertainty_xml,
                target if grid is not None else None,
                out,
                values,
                soil_uncertainty,
                p_cut,
                memory,
                shaking_sigma,
            )
        )
        names[names.index("liquefiable") : names.index("liquefiable")] = [
            "pga_median",
            "pga_sigma_ln",
            "p_liquefaction",
        ]
    if land_mask:
        _mask_sea(out, names, target)
        ds.attrs["land_mask"] = land_source()
    if sigma_known:
        ds.attrs["liquefiable_definition"] = f"p_liquefaction >= {p_cut:g}"
        ds.attrs["shaking_route"] = "shakemap"
    _add_variables(ds, out, names, soil)
    return ds


def _shaking_grid(shakemap: ShakeMapGrid | str | os.PathLike, memory: int | None) -> ShakeMapGrid:
    """The ShakeMap (read under the ``memory`` budget), its PGA and PGV checked."""
    if isinstance(shakemap, ShakeMapGrid):
        sm = shakemap
    else:
        sm = read_shakemap(
            shakemap, fields=("PGA", "PGV"), optional_fields=("STDPGA",), memory=memory
        )
    missing = [f for f in ("PGA", "PGV") if f not in sm.fields]
    if missing:
        raise ValueError(f"{sm.name}: no {' and '.join(missing)} field: not a shaking grid")
    for name in ("PGA", "PGV"):  # a grid built in memory has not been through the reader
        check_values(sm.name, name, sm.fields[name], sm.lon, sm.lat)
    return sm


def _soil_on(soil: SoilFields | str, target: Grid, water_table_depth, layer_depth):
    """(the soil on ``target`` with the water table and layer depth given, the cells a
    water-table raster leaves without a value or None)."""
    if isinstance(soil, str):
        soil = SoilFields.from_soil(soil)
    extra: dict = {}
    water_missing = None
    if water_table_depth is not None:
        if np.ndim(water_table_depth) == 0 and not isinstance(
            water_table_depth, (str, os.PathLike)
        ):
            extra["water_table_depth"] = float(water_table_depth)
        else:
            extra["water_table_depth"] = field_on_grid(
                water_table_depth, target, argument="water_table_depth"
            )
            water_missing = np.isnan(extra["water_table_depth"])
    if layer_depth is not None:
        extra["layer_depth"] = layer_depth
    if extra:
        soil = soil.replace(**extra)
    soil.check_shape(target.shape)
    return soil, water_missing


def _shaking_on(sm: ShakeMapGrid, grid: Grid | None, target: Grid):
    """(Γ, PGV, the cells inside the ShakeMap) on ``target``: the ShakeMap's own values on
    its nodes, bilinear interpolation (NaN outside) on another grid."""
    gamma, pgv = sm.fields["PGA"], sm.fields["PGV"]
    inside = np.ones(target.shape, dtype=bool)
    if grid is not None:
        gamma = bilinear(sm.lon, sm.lat, gamma, target.lon, target.lat)
        pgv = bilinear(sm.lon, sm.lat, pgv, target.lon, target.lat)
        inside = np.isfinite(bilinear(sm.lon, sm.lat, np.zeros(sm.fields["PGA"].shape),
                                      target.lon, target.lat))  # fmt: skip
    return gamma, pgv, inside


def _shakemap_attrs(sm: ShakeMapGrid) -> dict:
    """The ShakeMap's provenance, as global attributes."""
    return {
        "shakemap_id": sm.attrs.get("shakemap_id", ""),
        "shakemap_version": sm.attrs.get("shakemap_version", ""),
        "shakemap_code_version": sm.attrs.get("code_version", ""),
        "shakemap_process_timestamp": sm.attrs.get("process_timestamp", ""),
        "shakemap_units": ", ".join(f"{k}={v or '(empty)'}" for k, v in sm.units.items()),
    }


def _mask_sea(out: dict, names: list[str], target: Grid) -> None:
    """Cells at sea are not mapped: NaN, ``liquefiable`` 0, ``regime`` -1, flag ``at_sea``;
    adds the ``land`` variable (in place)."""
    sea = ~compute_land(target)
    for name in list(out):
        if name in ("epicentral_distance", "hypocentral_distance"):
            continue
        if name == "domain_flag":
            out[name] = np.where(sea, np.int8(FLAG["at_sea"]), out[name]).astype(np.int8)
        elif name in ("liquefiable", "regime"):
            out[name] = np.where(sea, np.int8(0 if name == "liquefiable" else -1), out[name])
            out[name] = out[name].astype(np.int8)
        else:
            out[name] = np.where(sea, np.nan, out[name])
    out["land"] = (~sea).astype(np.int8)
    names.insert(names.index("domain_flag"), "land")


def _add_variables(ds, out: dict, names: list[str], soil: SoilFields) -> None:
    """The map's variables in ``names`` order with their attributes, then the per-cell soil."""
    for name in names:
        add_variable(ds, name, out[name])
    ds["gamma"].attrs["comment"] = "PGA of the ShakeMap over g"
    ds["dominant_frequency"].attrs["long_name"] = (
        "angular frequency of the shaking over 2 pi, g Gamma / (2 pi PGV)"
    )
    ds["energy_density"].attrs["long_name"] = "seismic energy density e = rho_g PGV^2"
    for name in soil.varying():
        add_variable(ds, name, getattr(soil, name), field_attrs(name))


def _refuse_unusable(sm: ShakeMapGrid, shake_flag, inside, target: Grid) -> None:
    """No map from nothing: ValueError naming the ShakeMap when no cell of the map has usable
    shaking (the grid lies outside it, or its PGA/PGV are NaN, infinite or negative there)."""
    if (shake_flag == 0).any():
        return
    if not inside.any():
        raise ValueError(
            f"{sm.name}: the map's grid (lon {target.lon[0]:g}..{target.lon[-1]:g}, lat "
            f"{target.lat[0]:g}..{target.lat[-1]:g}) lies outside the ShakeMap (lon "
            f"{sm.lon[0]:g}..{sm.lon[-1]:g}, lat {sm.lat[0]:g}..{sm.lat[-1]:g})"
        )
    raise ValueError(
        f"{sm.name}: PGA/PGV have no usable value (finite, PGA >= 0, PGV > 0) at any of the "
        f"{int(inside.sum())} cells of the map it covers: no map from nothing"
    )


def _probability(
    shakemap,
    uncertainty_xml,
    target,
    out,
    soil_values,
    soil_uncertainty,
    p_cut,
    memory=None,
    shaking_sigma="integrate",
):
    """pga_median, pga_sigma_ln, p_liquefaction, the p-based liquefiable and the domain flag
    (``sigma_unusable`` where σ is NaN) of a ShakeMap map; ValueError naming the σ's file when
    no cell with usable shaking has a usable σ."""
    lon = None if target is None else target.lon
    lat = None if target is None else target.lat
    shaking = shakemap_shaking(shakemap, uncertainty_xml, lon=lon, lat=lat, memory=memory)
    shape = out["gamma"].shape
    n = int(np.prod(shape))
    flag = out["domain_flag"]
    sigma_ok = np.isfinite(shaking.pga_sigma_ln).reshape(shape)
    shaken = (flag != FLAG["outside_shakemap"]) & (flag != FLAG["shaking_unusable"])
    if not (sigma_ok & shaken).any():
        if uncertainty_xml is None:
            source = shakemap.name
        else:
            xml = uncertainty_xml
            source = xml.name if isinstance(xml, ShakeMapGrid) else xml
        raise ValueError(
            f"{source}: STDPGA has no usable value (finite, >= 0) at any of the "
            f"{int(shaken.sum())} cells with usable shaking: no probability map from nothing"
        )
    soil = {
        k: (np.asarray(v, dtype=float).ravel() if np.ndim(v) else v)
        for k, v in soil_values.items()
    }
    # Γ is the ShakeMap's PGA in %g (standard gravity), as the deterministic chain reads it
    chain = probability_chain(
        shaking,
        soil,
        np.ones(n, dtype=bool),
        soil_uncertainty or SoilUncertainty(),
        g=STANDARD_GRAVITY,
        p_cut=p_cut,
        outside_flag="outside_shakemap",
        shaking_sigma=shaking_sigma,
    )
    liq = np.where(
        out["domain_flag"] == FLAG["computed"],
        chain["liquefiable"].reshape(shape),
        out["liquefiable"],
    ).astype(np.int8)
    return {
        "pga_median": chain["pga_median"].reshape(shape),
        "pga_sigma_ln": chain["pga_sigma_ln"].reshape(shape),
        # a cell whose PGA or PGV is unusable is not mapped, whichever of the two failed
        "p_liquefaction": np.where(shaken, chain["p_liquefaction"].reshape(shape), np.nan),
        "liquefiable": liq,
        "domain_flag": np.where(
            (flag == FLAG["computed"]) & ~sigma_ok, np.int8(FLAG["sigma_unusable"]), flag
        ).astype(np.int8),
    }
