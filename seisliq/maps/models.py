r"""Liquefaction models side by side on a map: buoyancy and OpenQuake's models, by name.

A map request names its models (``liquefaction_model="buoyancy,HazusLiquefaction"``, the CLI's
``--liquefaction-model``); each becomes one variable of the map:

* ``buoyancy`` (the default, today's product): ``p_liquefaction``, with the soil's μ, L, H
  uncertainty of :mod:`seisliq.maps.probabilistic`, unchanged;
* every other model of :data:`seisliq.liquefaction.MODELS`: ``p_liquefaction_<Name>`` (e.g.
  ``p_liquefaction_HazusLiquefaction``) computed by
  :func:`seisliq.liquefaction.probability_given_shaking` -- OpenQuake's own function -- on the
  map's shaking (the median PGA [g] and PGV [m s-1] and their σ of ln), the event's magnitude
  and the site inputs; its attributes give the model's name, reference and shaking mode.

The shaking's σ (``shaking_sigma``): ``"integrate"`` (P over the lognormal shaking) or
``"median"`` (P at the median); None gives each model its ``default_shaking_sigma``
(buoyancy integrates, the geospatial models and HAZUS take the median they were fitted on).

Site inputs (OpenQuake's site-model column names):

* on a grid, only ``vs30`` (the gmm route's Vs30, a number or a raster; on the shakemap route
  the ``vs30`` option) and ``gwd`` (the soil's water-table depth, a number or a raster) exist:
  a model that needs another column (``cti``, ``liq_susc_cat``, ``dw``, ``precip``...) is
  refused with one line naming the model and the column;
* on sites (``sites``: a site CSV with ``lon``, ``lat`` and the models' columns), every column
  of the file: the map is then on those points (dimension ``site``), not a grid.

Every model's inputs are checked before any shaking is computed (a missing column, an unknown
name, a NaN or out-of-domain value: one line), so nothing is written half.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..liquefaction import (
    DEFAULT_MODEL,
    LiquefactionInputError,
    LiquefactionModel,
    get_model,
    parse_models,
    probability_given_shaking,
    site_inputs,
)
from ..liquefaction.shaking import MODES

__all__ = [
    "GRID_COLUMNS",
    "MODEL_PREFIX",
    "RASTER_COLUMNS",
    "SiteTableError",
    "check_grid_columns",
    "check_site_rasters",
    "model_attrs",
    "model_probabilities",
    "read_sites",
    "resolve_models",
    "shaking_modes",
    "variable_name",
]

#: The variable of a model other than buoyancy is this prefix and the model's name.
MODEL_PREFIX = "p_liquefaction_"
#: The site-model columns a map on a grid has (the Vs30 and the water-table depth).
GRID_COLUMNS = ("vs30", "gwd")
#: The numeric site columns a raster may give a grid map (``site_rasters``; Vs30 and the water
#: table have their own options, and a category is not a raster).
RASTER_COLUMNS = ("cti", "dw", "dr", "dc", "precip")
#: Largest site CSV read [bytes] (a site model of a million sites is ~60 MB).
MAX_SITES_BYTES = 512 * 1024**2


class SiteTableError(ValueError):
    """A site CSV that cannot be mapped (one line naming the file)."""


def variable_name(model: LiquefactionModel | str) -> str:
    """``p_liquefaction`` for buoyancy, ``p_liquefaction_<Name>`` for another model."""
    name = model if isinstance(model, str) else model.name
    return "p_liquefaction" if name == DEFAULT_MODEL else MODEL_PREFIX + name


def resolve_models(
    models: str | Sequence[str | LiquefactionModel] | None,
) -> tuple[LiquefactionModel, ...]:
    """The models of a request: None is buoyancy alone; a comma list or a sequence of names
    (or models) is checked by :func:`seisliq.liquefaction.parse_models`."""
    if models is None:
        return (get_model(DEFAULT_MODEL),)
    if isinstance(models, str):
        return parse_models(models, option="liquefaction_model")
    names = [m if isinstance(m, str) else m.name for m in models]
    out = parse_models(",".join(names), option="liquefaction_model") if names else ()
    if not out:
        raise LiquefactionInputError("liquefaction_model: give one or more model names")
    # a model object given (e.g. with_params) is kept as given
    return tuple(m if not isinstance(m, str) else o for m, o in zip(models, out, strict=True))


def shaking_modes(
    models: Sequence[LiquefactionModel], shaking_sigma: str | None
) -> dict[str, str]:
    """Model name -> "integrate" or "median": ``shaking_sigma`` for every model, or each
    model's ``default_shaking_sigma`` when None."""
    if shaking_sigma is not None and shaking_sigma not in MODES:
        raise LiquefactionInputError(
            f"shaking_sigma must be one of {', '.join(MODES)}, got {shaking_sigma!r}"
        )
    return {m.name: shaking_sigma or m.default_shaking_sigma for m in models}


def model_attrs(model: LiquefactionModel, mode: str) -> dict[str, str]:
    """The attributes of a model's probability variable."""
    attrs = {
        "units": "1",
        "long_name": f"probability of liquefaction, {model.name} "
        f"({'integrated over the shaking' if mode == 'integrate' else 'at the median shaking'})",
        "liquefaction_model": model.name,
        "reference": model.reference,
        "shaking_sigma": mode,
        "site_inputs": ", ".join(model.site_inputs),
        "model_returns": model.returns,
    }
    function = getattr(model, "function", None)
    if function:
        attrs["computed_by"] = f"openquake.sep.liquefaction.liquefaction.{function}"
    return attrs


def check_grid_columns(models: Sequence[LiquefactionModel], columns: Sequence[str]) -> None:
    """Refuse, before any work, a model that needs a site column a grid map does not have
    (``columns``: those it has), naming the model and the column."""
    for m in models:
        if m.name == DEFAULT_MODEL:
            continue
        missing = [c for c in m.columns if c.name not in columns]
        if missing:
            c = missing[0]
            more = f" (and {', '.join(x.name for x in missing[1:])})" if len(missing) > 1 else ""
            raise LiquefactionInputError(
                f"{m.name} needs site column {c.name!r} ({c.description}){more}; this grid "
                f"map has {', '.join(columns)}: give it as a site raster"
                f"{'' if c.name in RASTER_COLUMNS else ' (it cannot be one)'} or map on sites "
                "(a site CSV with the column)"
            )


def check_site_rasters(
    rasters: Mapping[str, str | os.PathLike] | None, models: Sequence[LiquefactionModel]
) -> dict[str, str | os.PathLike]:
    """``site_rasters`` (column name -> raster path) checked: names of
    :data:`RASTER_COLUMNS`, each used by a named model, each file present."""
    if not rasters:
        return {}
    used = {c for m in models if m.name != DEFAULT_MODEL for c in m.site_inputs}
    out = {}
    for name, path in rasters.items():
        if name in ("vs30", "gwd"):
            option = "vs30" if name == "vs30" else "water_table_depth"
            raise LiquefactionInputError(
                f"site_rasters: {name}: give the {name} raster as {option} (its own option)"
            )
        if name not in RASTER_COLUMNS:
            raise LiquefactionInputError(
                f"site_rasters: {name}: not a raster column; allowed {', '.join(RASTER_COLUMNS)}"
                + (" (a category: give it in a site CSV)" if name == "liq_susc_cat" else "")
            )
        if name not in used:
            raise LiquefactionInputError(
                f"site_rasters: {name}: no named model uses it (the models: "
                f"{', '.join(m.name for m in models)})"
            )
        if not os.path.isfile(path):
            raise LiquefactionInputError(f"site_rasters: {name}: {path}: no such file")
        out[name] = path
    return out


# ------------------------------------------------------------------------------ site CSV
def read_sites(path: str | os.PathLike | pd.DataFrame) -> pd.DataFrame:
    """A site CSV (OpenQuake's site-model columns: ``lon``, ``lat``, ``vs30``, ``gwd``,
    ``cti``, ``liq_susc_cat``...) as a DataFrame, checked: ``lon`` and ``lat`` present, finite
    and on the globe; at least one site; no duplicated column. The models' own columns are
    checked by :func:`check_sites`. A DataFrame is checked as a file is."""
    if isinstance(path, pd.DataFrame):
        name, table = "sites", path.copy()
    else:
        name = str(path)
        if not os.path.isfile(path):
            raise SiteTableError(f"sites {name}: no such file (or not a file)")
        size = os.path.getsize(path)
        if size > MAX_SITES_BYTES:
            raise SiteTableError(
                f"sites {name}: {size / 1024**2:.0f} MiB, larger than the "
                f"{MAX_SITES_BYTES / 1024**2:.0f} MiB a site CSV may have"
            )
        try:
            table = pd.read_csv(path, skipinitialspace=True)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise SiteTableError(f"sites {name}: not a CSV table ({_first_line(exc)})") from None
        with open(path, encoding="utf-8", errors="replace") as fh:
            header = [h.strip() for h in fh.readline().strip().split(",")]
        dup = sorted({h for h in header if header.count(h) > 1})
        if dup:
            raise SiteTableError(f"sites {name}: duplicated column(s) {', '.join(dup)}")
    table.columns = [str(c).strip() for c in table.columns]
    missing = [c for c in ("lon", "lat") if c not in table.columns]
    if missing:
        raise SiteTableError(
            f"sites {name}: no column {' and '.join(missing)} (a site CSV has lon, lat [degrees] "
            f"and the models' columns); it has: {', '.join(table.columns) or 'no columns'}"
        )
    if len(table) == 0:
        raise SiteTableError(f"sites {name}: no site (a header and no row)")
    for col, lo, hi in (("lon", -180.0, 360.0), ("lat", -90.0, 90.0)):
        v = pd.to_numeric(table[col], errors="coerce").to_numpy(dtype=np.float64)
        bad = ~(np.isfinite(v) & (v >= lo) & (v <= hi))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raw = table[col].iloc[i]
            shown = f"{float(raw):g}" if isinstance(raw, int | float | np.number) else repr(raw)
            raise SiteTableError(
                f"sites {name}: column {col!r} row {i + 1} (1 = the first site): "
                f"{shown} out of domain (allowed finite, {lo:g} to {hi:g} "
                f"degrees; {int(bad.sum())} bad value(s))"
            )
        table[col] = v
    _refuse_repeated_positions(name, table)
    return table


def _refuse_repeated_positions(name: str, table: pd.DataFrame) -> None:
    """Two sites at one position: refused naming both rows (hazardlib refuses them with its
    own message, later and without the file)."""
    first: dict[tuple[float, float], int] = {}
    for i, key in enumerate(zip(table["lon"].to_numpy(), table["lat"].to_numpy(), strict=True)):
        if key in first:
            raise SiteTableError(
                f"sites {name}: row {i + 1} (1 = the first site) is at the position of row "
                f"{first[key] + 1} (lon {key[0]:g}, lat {key[1]:g}): one site per position"
            )
        first[key] = i


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def check_sites(models: Sequence[LiquefactionModel], table: pd.DataFrame) -> dict:
    """Model name -> its checked :class:`~seisliq.liquefaction.SiteInputs` for every model
    but buoyancy (whose inputs are the map's soil), all before any computing."""
    return {m.name: site_inputs(m, table) for m in models if m.name != DEFAULT_MODEL}


# ------------------------------------------------------------------------------ the models
def model_probabilities(
    models: Sequence[LiquefactionModel],
    modes: Mapping[str, str],
    table: Mapping[str, NDArray],
    pga: NDArray[np.float64],
    pga_sigma_ln: NDArray[np.float64],
    pgv: NDArray[np.float64],
    pgv_sigma_ln: NDArray[np.float64],
    magnitude: float,
    g: float,
    usable: NDArray[np.bool_],
) -> dict[str, tuple[NDArray[np.float64], dict]]:
    """Variable name -> (P per cell or site, attributes) of every model but buoyancy.

    ``pga`` [m s-2] and ``pgv`` [m s-1] are the shaking's medians on flat cells, with their σ
    of ln; ``g`` the gravity that makes PGA/g the model's PGA [g]; ``table`` the site columns
    on the same cells (a cell where a column is NaN -- a raster's gap -- is not computed);
    ``usable`` the cells to compute (land, shaking known). P is NaN elsewhere, and where an
    integrated model's σ is unknown.
    """
    out: dict[str, tuple[NDArray[np.float64], dict]] = {}
    n = pga.size
    for m in models:
        if m.name == DEFAULT_MODEL:
            continue
        mode = modes[m.name]
        cols = [c for c in (*m.columns, *m.optional_columns) if c.name in table]
        ok = usable.copy()
        for c in cols:
            if not c.categories:
                with np.errstate(invalid="ignore"):
                    ok &= np.isfinite(np.asarray(table[c.name], dtype=np.float64))
        if "PGA" in m.intensity:
            ok &= np.isfinite(pga)
        if "PGV" in m.intensity:
            ok &= np.isfinite(pgv)
        p = np.full(n, np.nan)
        idx = np.flatnonzero(ok)
        if idx.size:
            s = site_inputs(m, {c.name: np.asarray(table[c.name])[idx] for c in cols})
            with np.errstate(divide="ignore"):
                ln_pga = np.log(pga[idx] / g)
                ln_pgv = np.log(pgv[idx])
            p[idx] = probability_given_shaking(
                m,
                s,
                ln_pga,
                pga_sigma_ln[idx],
                magnitude,
                mode,
                ln_pgv_median=ln_pgv,
                sigma_ln_pgv=pgv_sigma_ln[idx],
            )
        if mode == "integrate" and idx.size and not np.isfinite(p[idx]).any():
            need = " and ".join(f"sigma of ln {im}" for im in m.intensity if im != "magnitude")
            raise LiquefactionInputError(
                f"{m.name} with shaking_sigma 'integrate' needs the {need}, unknown at every "
                "cell of this shaking (give the ShakeMap's uncertainty.xml, or shaking_sigma "
                "'median')"
            )
        out[variable_name(m)] = (p, model_attrs(m, mode))
    return out
