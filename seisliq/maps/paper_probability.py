"""The paper route's probability of liquefaction and land mask, on the arrays of its chain
(NumPy or dask): P(Γ > Γ_L) with ln Γ normal about the Γ eqs 5-7 imply, with the scatter
measured on records for the frequency law."""

from __future__ import annotations

import numpy as np

from ..fields.land import land_mask as compute_land
from ..grids.cf import FLAG, is_dask
from ..grids.geo import Grid
from ..probability import exceedance

__all__ = ["paper_post"]


#: The distance variables: kept at sea (the distances are known everywhere).
_DISTANCES = ("epicentral_distance", "hypocentral_distance")


def _paper_post_block(gamma_implied, gamma_l, flag, land, sigma):
    """p_liquefaction of a block (NumPy): computed cells Φ((ln Γ - ln Γ_L)/σ); a dry column
    0; unknown NaN."""
    p = np.full(np.shape(gamma_implied), np.nan)
    done = (flag == FLAG["computed"]) & land & (gamma_implied > 0) & (gamma_l > 0)
    if done.any():
        with np.errstate(divide="ignore"):
            p[done] = exceedance(np.log(gamma_implied[done]), sigma, np.log(gamma_l[done]))
    p[(flag == FLAG["dry_column"]) & land] = 0.0
    return p


def paper_post(
    arrays: dict, grid: Grid, extras, mu_sigma_ln: float, land_mask: bool, implied_sigma: float
) -> dict:
    """The paper route's p_liquefaction and land mask on its chain's arrays (NumPy or dask)."""
    out = dict(arrays)
    dask_backed = is_dask(arrays["domain_flag"])
    land = compute_land(grid) if land_mask else np.ones(grid.shape, dtype=bool)
    if dask_backed:
        import dask.array as da  # optional heavy dependency: only for a chunked map

        land = da.from_array(land, chunks=arrays["domain_flag"].chunks)
    flag = arrays["domain_flag"]
    sigma = float(np.hypot(implied_sigma, mu_sigma_ln))
    if "p_liquefaction" in extras:
        if dask_backed:
            out["p_liquefaction"] = da.map_blocks(
                _paper_post_block,
                arrays["gamma_implied"],
                arrays["gamma_l"],
                flag,
                land,
                sigma,
                dtype=np.float64,
            )
        else:
            out["p_liquefaction"] = _paper_post_block(
                arrays["gamma_implied"], arrays["gamma_l"], flag, land, sigma
            )
    if land_mask:
        sea = ~land
        where = da.where if dask_backed else np.where
        for name, value in list(out.items()):
            if name in _DISTANCES or name == "p_liquefaction":
                continue
            if name == "domain_flag":
                out[name] = where(sea, np.int8(FLAG["at_sea"]), value).astype(np.int8)
            elif name == "liquefiable":
                out[name] = where(sea, np.int8(0), value).astype(np.int8)
            else:
                out[name] = where(sea, np.nan, value)
        out["land"] = land.astype(np.int8)
    return out
