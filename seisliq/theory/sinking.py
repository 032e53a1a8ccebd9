"""Isostatic sinking: the liquefied medium's density (§4.2), the immersed fraction of an object
(eq 4 at rest) and a building's sinking (§7.2); see :mod:`seisliq.theory`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._checks import (
    Errors,
    Float,
    as_float64,
    density_checks,
    domain,
    finish,
    grain_density_checks,
)
from ..constants import (
    RHO_W,
)

__all__ = [
    "building_sinking",
    "effective_density",
    "immersed_granular_fraction",
    "isostatic_immersed_fraction",
]


def effective_density(
    rho_g: ArrayLike, porosity: ArrayLike, rho_w: ArrayLike = RHO_W, *, errors: Errors = "raise"
) -> Float:
    r"""Density of the liquefied soil [kg m-3] (section 4.2).

    .. math:: \rho_{eff} = \rho_w\,\Phi + \rho_g\,(1-\Phi)

    Parameters
    ----------
    rho_g : array_like     grain density [kg m-3], >= 50
    porosity : array_like  Φ [-], in [0, 1]; Φ = 1 is pure fluid (ρ_eff = ρ_w, the limit)
    rho_w : array_like     pore-fluid density [kg m-3], 0 (dry) or >= 50
    """
    rho_g, phi, rho_w = as_float64(rho_g=rho_g, porosity=porosity, rho_w=rho_w)
    bad = domain(
        errors,
        **density_checks(rho_g=rho_g, rho_w=rho_w),
        porosity=((phi < 0) | (phi > 1), "in [0, 1]"),
    )
    return finish(rho_w * phi + rho_g * (1.0 - phi), bad)


def isostatic_immersed_fraction(
    rho_b: ArrayLike, rho_eff: ArrayLike, *, errors: Errors = "raise"
) -> Float:
    r"""Immersed fraction V_imISO/V_TOT [-] at isostatic equilibrium (section 4.2), capped at 1.

    .. math:: \frac{V_{imISO}}{V_{TOT}} = \min\left(\frac{\rho_B}{\rho_{eff}},\ 1\right)

    An intruder denser than the liquefied soil sinks completely (the cap, stated by the paper:
    "If ρ_eff < ρ_B, the intruder will become fully immersed").
    """
    rho_b, rho_eff = as_float64(rho_b=rho_b, rho_eff=rho_eff)
    bad = domain(errors, **density_checks(rho_b=rho_b, rho_eff=rho_eff))
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(np.minimum(rho_b / rho_eff, 1.0), bad)


def immersed_granular_fraction(
    rho_b: ArrayLike,
    rho_g: ArrayLike,
    porosity: ArrayLike,
    rho_w: ArrayLike = RHO_W,
    variant: str = "paper",
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Fraction of the intruder inside the granular bed, V_im_granular/V_TOT [-], when the
    intruder is fully immersed in water (section 4.2), capped at 1.

    ``variant="paper"`` -- the printed formula
    :math:`V_{im,gr}/V_{TOT} = (\rho_B-\rho_w)/(\rho_g(1-\Phi))`, from the printed balance
    :math:`V_{im,w}\rho_w + V_{im,gr}\rho_g(1-\Phi) = V_{TOT}\rho_B` with V_im,w = V_TOT.

    ``variant="archimedes"`` -- the balance with the fluid counted once: the part in the bed
    displaces grains *and* pore fluid, so its buoyancy excess over water is
    (ρ_eff - ρ_w) = (1-Φ)(ρ_g - ρ_w):
    :math:`V_{im,gr}/V_{TOT} = (\rho_B-\rho_w)/((1-\Phi)(\rho_g-\rho_w))`.

    The printed balance does not reduce to ρ_B/ρ_eff when the water table is at the top of the
    grains (V_im,w = V_im,gr gives ρ_B/(ρ_w + ρ_g(1-Φ)), not ρ_B/ρ_eff); the Archimedes variant is
    consistent with :func:`isostatic_immersed_fraction`. For the paper's experiment (ρ_B = 1030,
    ρ_g = 1050, Φ = 0.37) the two differ by a factor 21 (0.045 against 0.95).

    Parameters
    ----------
    rho_b : array_like     intruder density [kg m-3], >= rho_w (a lighter intruder floats)
    rho_g : array_like     grain density [kg m-3], > rho_w
    porosity : array_like  Φ [-], in [0, 1)
    rho_w : array_like     fluid density [kg m-3]
    variant : {"paper", "archimedes"}
    """
    if variant not in ("paper", "archimedes"):
        raise ValueError(f"variant must be 'paper' or 'archimedes', got {variant!r}")
    rho_b, rho_g, phi, rho_w = as_float64(rho_b=rho_b, rho_g=rho_g, porosity=porosity, rho_w=rho_w)
    checks = grain_density_checks(rho_g, rho_w)
    if variant == "archimedes":
        checks["rho_g"] = (checks["rho_g"][0] | (rho_g == rho_w), "> rho_w")
    bad = domain(
        errors,
        **checks,
        **density_checks(rho_b=rho_b),
        porosity=((phi < 0) | (phi >= 1), "in [0, 1)"),
    )
    bad = bad | domain(
        errors, rho_b=((rho_b < rho_w) & ~bad, ">= rho_w (a lighter intruder floats)")
    )
    grains = rho_g if variant == "paper" else rho_g - rho_w
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(np.minimum((rho_b - rho_w) / (grains * (1.0 - phi)), 1.0), bad)


def building_sinking(
    height: ArrayLike,
    rho_b: ArrayLike,
    rho_eff: ArrayLike,
    foundation_depth: ArrayLike = 0.0,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Isostatic sinking [m] of a building on liquefied soil (section 7.2).

    .. math:: h_{ISO} = \min\left(h_{TOT}\,\frac{\rho_B}{\rho_{eff}},\ h_{TOT}\right),
              \qquad \text{sinking} = h_{ISO} - d_{foundation}

    A negative result means the foundation already reaches deeper than h_ISO: the building
    would rise (float) in the liquefied soil, as pipelines do.

    Parameters
    ----------
    height : array_like            h_TOT, total height of the building [m], > 0
    rho_b : array_like             bulk density of the building [kg m-3] (six floors: 390)
    rho_eff : array_like           liquefied-soil density [kg m-3], see effective_density
    foundation_depth : array_like  depth of the foundation below ground [m], 0 <= d <= h_TOT
    """
    h, rho_b, rho_eff, d = as_float64(
        height=height, rho_b=rho_b, rho_eff=rho_eff, foundation_depth=foundation_depth
    )
    bad = domain(
        errors,
        height=(h <= 0, "> 0 m"),
        **density_checks(rho_b=rho_b, rho_eff=rho_eff),
        foundation_depth=((d < 0) | (d > h), "0 <= foundation_depth <= height"),
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        h_iso = h * np.minimum(rho_b / rho_eff, 1.0)
    return finish(h_iso - d, bad)
