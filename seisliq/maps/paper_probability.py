"""The paper route's probability of liquefaction and land mask, on the arrays of its chain
(NumPy or dask): P(Γ > Γ_L) with ln Γ normal about the Γ eqs 5-7 imply, with the scatter
measured on records for the frequency law."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..grids.cf import FLAG
from ..grids.geo import Grid

if TYPE_CHECKING:
    pass


#: Variables the paper route adds after its fused chain (not kernel outputs).
_DISTANCES = ("epicentral_distance", "hypocentral_distance")


def _is_dask(v) -> bool:
    return hasattr(v, "dask")


EXTRA_VARIABLES = ("p_liquefaction", "land")


def _plan_variables(variables, probability: bool, land_mask: bool):
    """(the names asked or None, the chain's variables, the variables added after it)."""
    if variables is None:
        wanted = None
    elif isinstance(variables, str):
        wanted = [variables]
    else:
        try:
            wanted = list(variables)
        except TypeError:
            wanted = [variables]
    from .scenario import select_variables

    if wanted is not None and not wanted:
        select_variables(wanted)  # raises: an empty selection
    extras = [v for v in EXTRA_VARIABLES if wanted is None or v in wanted]
    if wanted is not None:
        if "p_liquefaction" in wanted and not probability:
            raise ValueError("variables: p_liquefaction needs probability=True")
        if "land" in wanted and not land_mask:
            raise ValueError("variables: land needs land_mask=True")
    if not probability and "p_liquefaction" in extras:
        extras.remove("p_liquefaction")
    if not land_mask and "land" in extras:
        extras.remove("land")
    if wanted is None:
        return None, select_variables(None), extras
    names = [v for v in wanted if v not in EXTRA_VARIABLES]
    if "p_liquefaction" in extras:
        names += ["gamma_implied", "gamma_l"]
    return wanted, select_variables(names or ["domain_flag"]), extras


def _paper_post_block(gamma_implied, gamma_l, flag, land, sigma):
    """p_liquefaction of a block (NumPy): computed cells Φ((ln Γ - ln Γ_L)/σ); a dry column
    0; unknown NaN."""
    from ..probability import exceedance

    p = np.full(np.shape(gamma_implied), np.nan)
    done = (flag == FLAG["computed"]) & land & (gamma_implied > 0) & (gamma_l > 0)
    if done.any():
        with np.errstate(divide="ignore"):
            p[done] = exceedance(np.log(gamma_implied[done]), sigma, np.log(gamma_l[done]))
    p[(flag == FLAG["dry_column"]) & land] = 0.0
    return p


def _paper_post(
    arrays: dict, grid: Grid, extras, mu_sigma_ln: float, land_mask: bool, implied_sigma: float
) -> dict:
    """The paper route's p_liquefaction and land mask on its chain's arrays (NumPy or dask)."""
    from ..fields.land import land_mask as compute_land

    out = dict(arrays)
    dask_backed = _is_dask(arrays["domain_flag"])
    land = compute_land(grid) if land_mask else np.ones(grid.shape, dtype=bool)
    if dask_backed:
        import dask.array as da

        land = da.from_array(land, chunks=arrays["domain_flag"].chunks)
    flag = arrays["domain_flag"]
    sigma = float(np.hypot(implied_sigma, mu_sigma_ln))
    if "p_liquefaction" in extras:
        if dask_backed:
            import dask.array as da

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
        if dask_backed:
            import dask.array as da

            where = da.where
        else:
            where = np.where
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
