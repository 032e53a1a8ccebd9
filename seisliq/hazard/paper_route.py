r"""The paper route's shaking: eq 8 with the records' scatter, for rupture-site pairs.

ln Γ_implied − ln Γ_L = κ (M − M_lim(r)), κ = ln 10 / (2·0.7), M_lim from
:func:`seisliq.seismic.magnitude_limit` at the rupture's hypocentral distance r (eqs 5-7), σ of
ln Γ from :data:`seisliq.groundmotion.paper.IMPLIED_RESIDUALS` (the bias kept unless
``paper_bias="remove"``); :func:`paper_reach` is the distance beyond which no pair can reach a
threshold (the pruning of :mod:`seisliq.hazard.reach`).
"""

from __future__ import annotations

import math

import numpy as np

from ..groundmotion.paper import IMPLIED_RESIDUALS
from ..seismic import PAPER_EQ6, magnitude_limit, max_distance, records_frequency_law
from .settings import HazardSettings
from .sites import Sites

__all__ = ["paper_kappa", "paper_reach", "paper_shaking"]


def paper_kappa(settings: HazardSettings) -> tuple[float, float, float]:
    """(κ, log10 bias, σ_ln) of the paper route: ln(Γ_implied/Γ_L) = κ (M - M_lim(r)).

    With eq 7, κ = ln 10 / (2 b6); with the records' law f depends on M, M_lim is eq 8's fixed
    point and κ gains the factor 1 + 2 b6 c (:func:`seisliq.seismic.magnitude_limit`)."""
    kappa = math.log(10.0) / (2.0 * PAPER_EQ6.energy_slope)
    if settings.frequency_law == "records":
        kappa *= 1.0 + 2.0 * PAPER_EQ6.energy_slope * records_frequency_law().magnitude_slope
    bias, sigma = IMPLIED_RESIDUALS[settings.frequency_law]
    return kappa, bias, sigma


def paper_reach(grid_m, sites: Sites, c_min: float, settings: HazardSettings, z: float):
    """Reach [km] per magnitude of ``grid_m``: eq 8's distance of M + z σ / κ at the smallest
    ln threshold ``c_min`` (:func:`seisliq.seismic.max_distance`), 5 % + 10 km beyond."""
    kappa, bias, sigma = paper_kappa(settings)
    shift = z * sigma / kappa
    if settings.paper_bias == "remove":
        shift -= bias * math.log(10.0) / kappa
    gl = math.exp(c_min)
    reach = np.zeros(grid_m.size)
    for rho in np.unique(sites.rho_g):
        r = np.asarray(
            max_distance(grid_m + shift, 1.0, float(rho), gamma_l=gl, g=settings.g,
                         frequency_law=settings.frequency_law, errors="nan")
        )  # fmt: skip
        reach = np.maximum(reach, np.nan_to_num(r, nan=0.0))
    return np.where(reach > 0, reach * 1.05 + 10.0, 0.0)


def paper_shaking(ctx, sites: Sites, settings: HazardSettings):
    """(ln Γ_implied, σ) per pair from eq 8 (module docstring), Γ_L reference 1."""
    kappa, bias, sigma = paper_kappa(settings)
    sid = np.asarray(ctx.sids, dtype=np.int64)
    rho = sites.rho_g[sid]
    depth = np.maximum(np.asarray(ctx.hypo_depth, dtype=float), 0.0)
    epi = np.asarray(ctx.repi, dtype=float)
    # eq 6 needs r > 0: a site at the hypocentre is taken 1 km from it
    r = np.sqrt(epi * epi + depth * depth)
    epi = np.where(r < 1.0, 1.0, epi)
    mlim = np.asarray(
        magnitude_limit(epi, 1.0, rho, sites.rho_w, depth_km=depth, gamma_l=1.0, g=settings.g,
                        frequency_law=settings.frequency_law, errors="nan")
    )  # fmt: skip
    x = kappa * (np.asarray(ctx.mag, dtype=float) - mlim)  # ln(Γ_implied / 1)
    if settings.paper_bias == "remove":
        x = x - bias * math.log(10.0)
    # beyond eq 7's domain (r >= 1000 km) eq 7 gives no frequency: no shaking, P = 0
    x = np.where(np.isfinite(mlim), x, -np.inf)
    return x, np.full(x.size, sigma)
