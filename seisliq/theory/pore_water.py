r"""Liquefaction threshold of a laterally unbounded bed whose pore water has mass and drag
(issue 15); see :mod:`seisliq.theory`.

A horizontally shaken, laterally unbounded saturated bed: no wall pushes the water and
nothing depends on x, so there is no mean horizontal pressure gradient. With the skeleton
moving rigidly with the base at velocity V (below the onset), the pore water of a layer
obeys :math:`\Phi\rho_w\dot U = \beta(V - U)` with Darcy's :math:`\beta = \Phi^2\eta/k`:

.. math::
    \frac{U}{V} = H(f) = \frac{1}{1 + i f/f_c},\qquad
    f_c = \frac{\Phi\,\eta}{2\pi\rho_w k}

(Biot 1956, J. Acoust. Soc. Am. 28, 168, eq 7.15 for Biot's characteristic frequency). The
skeleton's contacts at the base carry the inertia of the grains and of the water the drag
drags along; with the effective normal stress of the buoyant grains (eq 1a's argument):

.. math::
    \Gamma_L = \mu\,\frac{(1-\Phi)(\rho_g-\rho_w)}
                          {\left|(1-\Phi)\rho_g + \Phi\rho_w H(f)\right|}

* :math:`f \gg f_c` (H → 0, water left at rest): the paper's eq 1a, μ(ρ_g − ρ_w)/ρ_g;
* :math:`f \ll f_c` (H → 1, water dragged along): μ σ'_v/σ_v = μ(1−Φ)(ρ_g − ρ_w)/ρ_sat with
  ρ_sat = (1−Φ)ρ_g + Φρ_w (the total-stress argument behind the Seed–Idriss stress ratio);
* a closed box whose walls force the water along (a pressure gradient ρ_w a): Γ_L = μ, as dry.
"""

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
from ..constants import RHO_W, WATER_VISCOSITY

__all__ = [
    "biot_frequency",
    "fluid_transfer",
    "gamma_l_drag",
    "gamma_l_dragged",
    "kozeny_carman",
]

#: Kozeny--Carman constant (Carman 1937, Trans. Inst. Chem. Eng. 15, 150) [-]
KOZENY_CARMAN = 180.0


def _porosity_check(phi, closed: bool = False):
    if closed:
        return {"porosity": ((phi <= 0) | (phi > 1), "in (0, 1]")}
    return {"porosity": ((phi <= 0) | (phi >= 1), "in (0, 1)")}


def kozeny_carman(diameter: ArrayLike, porosity: ArrayLike, *, errors: Errors = "raise") -> Float:
    r"""Permeability k [m2] of a bed of spheres of diameter d (Kozeny--Carman).

    .. math:: k = \frac{d^2\,\Phi^3}{180\,(1-\Phi)^2}

    Parameters
    ----------
    diameter : array_like  d, grain diameter [m], > 0
    porosity : array_like  Φ [-], in (0, 1)

    References
    ----------
    Carman, P. C. (1937), Fluid flow through granular beds, Trans. Inst. Chem. Eng. 15, 150.
    """
    d, phi = as_float64(diameter=diameter, porosity=porosity)
    bad = domain(errors, diameter=(d <= 0, "> 0 m"), **_porosity_check(phi))
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(d * d * phi**3 / (KOZENY_CARMAN * (1 - phi) ** 2), bad)


def biot_frequency(
    permeability: ArrayLike,
    porosity: ArrayLike,
    viscosity: ArrayLike = WATER_VISCOSITY,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Biot's characteristic frequency :math:`f_c` [Hz]: above it the pore water's inertia,
    below it Darcy's drag, rules its motion relative to the skeleton.

    .. math:: f_c = \frac{\Phi\,\eta}{2\pi\,\rho_w\,k}

    Parameters
    ----------
    permeability : array_like  k [m2], > 0
    porosity : array_like      Φ [-], in (0, 1]
    viscosity : array_like     η [Pa s], > 0
    rho_w : array_like         pore-fluid density [kg m-3], >= 50

    References
    ----------
    Biot, M. A. (1956), Theory of propagation of elastic waves in a fluid-saturated porous
    solid. I. Low-frequency range, J. Acoust. Soc. Am. 28, 168, doi:10.1121/1.1908239.
    Sands (k ~ 1e-11 m2, Φ 0.4): f_c ~ 6 kHz; 4 mm beads (k ~ 1.6e-8 m2): f_c ~ 4 Hz.
    """
    k, phi, eta, rho_w = as_float64(
        permeability=permeability, porosity=porosity, viscosity=viscosity, rho_w=rho_w
    )
    checks = density_checks(rho_w=rho_w)
    bad = domain(
        errors,
        permeability=(k <= 0, "> 0 m2"),
        **_porosity_check(phi, closed=True),
        viscosity=(eta <= 0, "> 0 Pa s"),
        rho_w=(checks["rho_w"][0] | (rho_w == 0), "finite and >= 50 kg m-3"),
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(phi * eta / (2 * np.pi * rho_w * k), bad)


def fluid_transfer(frequency_ratio: ArrayLike, *, errors: Errors = "raise"):
    r"""Complex ratio U/V of the pore water's velocity to a rigid skeleton's, shaken
    horizontally in a laterally unbounded bed (drag--inertia balance).

    .. math:: H = \frac{1}{1 + i\,f/f_c},\qquad |H| = \frac{1}{\sqrt{1+(f/f_c)^2}},\quad
              \arg H = -\arctan(f/f_c)

    Parameters
    ----------
    frequency_ratio : array_like  f/f_c [-], >= 0 (see :func:`biot_frequency`)

    Returns
    -------
    complex or complex ndarray; NaN where the ratio is NaN (or out of domain, errors="nan").
    """
    (x,) = as_float64(frequency_ratio=frequency_ratio)
    bad = domain(errors, frequency_ratio=((x < 0) | (x == np.inf), "finite and >= 0"))
    out = np.where(bad, np.nan, 1.0 / (1.0 + 1j * x))
    return complex(out) if out.ndim == 0 else out


def gamma_l_drag(
    mu: ArrayLike,
    rho_g: ArrayLike,
    porosity: ArrayLike,
    frequency_ratio: ArrayLike,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Liquefaction threshold :math:`\Gamma_L` [-] of a laterally unbounded bed whose pore
    water has mass and Darcy drag, at the shaking frequency f (module docstring).

    .. math::
        \Gamma_L = \mu\,\frac{(1-\Phi)(\rho_g-\rho_w)}
                              {\left|(1-\Phi)\rho_g + \Phi\rho_w/(1 + i f/f_c)\right|}

    Parameters
    ----------
    mu : array_like               friction coefficient [-], >= 0
    rho_g : array_like            grain density [kg m-3], >= rho_w
    porosity : array_like         Φ [-], in (0, 1)
    frequency_ratio : array_like  f/f_c [-], >= 0 (:func:`biot_frequency`); ∞ gives eq 1a
    rho_w : array_like            pore-fluid density [kg m-3], >= 50

    Returns
    -------
    float or ndarray: Γ_L, from μ(1−Φ)(ρ_g−ρ_w)/ρ_sat (f ≪ f_c) to μ(ρ_g−ρ_w)/ρ_g (f ≫ f_c).

    References
    ----------
    The paper, eq (1a) (the limit f ≫ f_c); Biot (1956) for f_c; the limit f ≪ f_c is the
    total-stress ratio σ'_v/σ_v of Seed & Idriss (1971), J. Soil Mech. Found. Div. 97, 1249.
    """
    mu, rho_g, phi, x, rho_w = as_float64(
        mu=mu, rho_g=rho_g, porosity=porosity, frequency_ratio=frequency_ratio, rho_w=rho_w
    )
    bad = domain(
        errors,
        mu=((mu < 0) | (mu == np.inf), "finite and >= 0"),
        **grain_density_checks(rho_g, rho_w),
        **_porosity_check(phi),
        frequency_ratio=(x < 0, ">= 0 (inf: the water stays at rest)"),
    )
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        h = np.where(np.isinf(x), 0.0, 1.0 / (1.0 + 1j * np.where(np.isinf(x), 0.0, x)))
        inertia = np.abs((1 - phi) * rho_g + phi * rho_w * h)
        return finish(mu * (1 - phi) * (rho_g - rho_w) / inertia, bad)


def gamma_l_dragged(
    mu: ArrayLike,
    rho_g: ArrayLike,
    porosity: ArrayLike,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r""":math:`\Gamma_L` [-] of a laterally unbounded bed whose pore water is dragged along by
    the skeleton (f ≪ f_c, low permeability): :func:`gamma_l_drag` at f/f_c = 0.

    .. math:: \Gamma_L = \mu\,\frac{\sigma'_v}{\sigma_v}
              = \mu\,\frac{(1-\Phi)(\rho_g-\rho_w)}{(1-\Phi)\rho_g + \Phi\rho_w}

    Parameters: see :func:`gamma_l_drag`. For the paper's grains (ρ_g = 1050) and Φ = 0.4:
    0.0291 μ instead of eq 1a's 0.0476 μ; for 2650 kg m-3 grains and Φ = 0.4: 0.497 μ
    instead of 0.623 μ.
    """
    return gamma_l_drag(mu, rho_g, porosity, 0.0, rho_w, errors=errors)
