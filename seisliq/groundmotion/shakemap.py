r"""Shaking from a USGS ShakeMap: its PGA/PGV grid and its uncertainty grid.

ShakeMap publishes, beside ``grid.xml`` (PGA in %g, PGV in cm s-1: read into SI by
:func:`seisliq.fields.shakemap_grid.read_shakemap`), an ``uncertainty.xml`` with the standard
deviation of the natural logarithm of each ground-motion parameter at each node (``STDPGA``,
``STDPGV``), conditioned on the stations (small near them, the GMPE's σ far from them).
ShakeMap 3.5 grids also carry ``STDPGA`` themselves. The GMPE's between- and within-event parts
that the file also holds (``GMPE_INTER_STDPGA``...) are the unconditioned model's, not parts of
the conditional ``STDPGA``: they are not used. The median is ShakeMap's value (ShakeMap grids
hold the conditional median of ln PGA).

On another grid the fields are interpolated bilinearly (medians and standard deviations alike,
as :func:`seisliq.maps.shakemap_map` interpolates Γ, so that the two agree); cells outside the
ShakeMap's nodes get NaN.
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import ArrayLike

from ..fields.shakemap_grid import ShakeMapGrid, check_values, read_shakemap
from ..grids.geo import bilinear
from . import ShakingField

__all__ = ["shakemap_shaking"]

#: ShakeMap's g for %g (standard gravity) [m s-2].
STANDARD_GRAVITY = 9.80665


def shakemap_shaking(
    grid_xml,
    uncertainty_xml: str | os.PathLike | None = None,
    lon: ArrayLike | None = None,
    lat: ArrayLike | None = None,
    *,
    memory: int | None = None,
) -> ShakingField:
    """Median PGA and PGV and their ln standard deviations from a ShakeMap.

    Parameters
    ----------
    grid_xml : path or ShakeMapGrid     the ShakeMap ``grid.xml`` (read with
                                        :func:`seisliq.fields.shakemap_grid.read_shakemap`)
    uncertainty_xml : path or ShakeMapGrid, optional
        the ``uncertainty.xml`` of the same event; without it, the grid's own ``STDPGA`` (v3.5)
        is used, and a grid with neither is refused
    lon, lat : array_like, optional     1-D cell centres of a target grid [degrees]; default the
                                        ShakeMap's nodes
    memory : int, optional              memory budget [bytes] of reading the files (default
                                        :func:`seisliq.grids.budget.default_budget`)

    Returns
    -------
    ShakingField with route "shakemap", of shape (nlat, nlon) raveled (row-major: lat, then lon).
    """
    sm = grid_xml if isinstance(grid_xml, ShakeMapGrid) else read_shakemap(grid_xml, memory=memory)
    unc = None
    if uncertainty_xml is not None:
        unc = (
            uncertainty_xml
            if isinstance(uncertainty_xml, ShakeMapGrid)
            else read_shakemap(uncertainty_xml, memory=memory)
        )
        if unc.event.get("event_id") != sm.event.get("event_id"):
            raise ValueError(
                f"{unc.name}: uncertainty_xml is of event {unc.event.get('event_id')!r}, the "
                f"grid {sm.name} of {sm.event.get('event_id')!r}"
            )
    if "PGA" not in sm.fields:
        raise ValueError(f"{sm.name}: the ShakeMap has no PGA field")
    source_sigma = unc if unc is not None and "STDPGA" in unc.fields else sm
    if "STDPGA" not in source_sigma.fields:
        where = f"{unc.name} nor {sm.name} has" if unc is not None else f"{sm.name} has"
        raise ValueError(
            "the shakemap route needs the uncertainty of ln PGA: give the event's "
            f"uncertainty.xml ({where} no STDPGA field)"
        )
    for grid, name in ((sm, "PGA"), (sm, "PGV"), (source_sigma, "STDPGA"), (unc, "STDPGV")):
        if grid is not None and name in grid.fields:  # grids built in memory skip the reader
            check_values(grid.name, name, grid.fields[name], grid.lon, grid.lat)
    tx = sm.lon if lon is None else np.asarray(lon, dtype=float)
    ty = sm.lat if lat is None else np.asarray(lat, dtype=float)

    def on_target(grid, name):
        if name not in grid.fields:
            return np.full((ty.size, tx.size), np.nan)
        if lon is None and grid is sm:
            return grid.fields[name]
        return bilinear(grid.lon, grid.lat, grid.fields[name], tx, ty)

    pga = on_target(sm, "PGA") * STANDARD_GRAVITY
    pgv = on_target(sm, "PGV")
    sig_pga = on_target(source_sigma, "STDPGA")
    sig_pgv = on_target(unc, "STDPGV") if unc is not None else np.full_like(pga, np.nan)
    version = sm.attrs.get("shakemap_version", "?")
    attrs = {
        "shaking_route": "shakemap",
        "shakemap_event_id": sm.attrs.get("event_id", ""),
        "shakemap_version": version,
        "shakemap_code_version": sm.attrs.get("code_version", ""),
        "shakemap_uncertainty": "uncertainty.xml" if unc is not None else "grid.xml STDPGA",
    }
    return ShakingField(
        route="shakemap",
        model=f"USGS ShakeMap {sm.attrs.get('event_id', '')} v{version}",
        pga_median=pga.ravel(),
        pga_sigma_ln=sig_pga.ravel(),
        pgv_median=pgv.ravel(),
        pgv_sigma_ln=sig_pgv.ravel(),
        attrs=attrs,
    )
