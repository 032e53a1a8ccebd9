"""The buoyancy threshold of each site, as the integral's kernel takes it.

Γ_L = μ A(L, H) (eq 3a, or the ``threshold`` of :data:`seisliq.theory.THRESHOLDS`); L and H
with their uncertainty enter per site by quadrature (:func:`seisliq.probability.threshold_nodes`);
μ is lognormal and is integrated on Gauss-Hermite nodes of ln μ (:func:`branch_nodes`), which are
also the friction branches of the epistemic fractiles (:mod:`seisliq.hazard.epistemic`).
"""

from __future__ import annotations

import math

import numpy as np

from ..probability import TruncatedNormal, threshold_nodes
from ..theory import gamma_l_threshold
from .kernel import Thresholds
from .settings import HazardSettings
from .sites import Sites

__all__ = ["branch_nodes", "min_threshold", "site_thresholds"]


def branch_nodes(settings: HazardSettings) -> tuple[np.ndarray, np.ndarray]:
    """(ln μ_b − ln μ̂, weights): Gauss-Hermite nodes of the normal ln μ, σ_μ z_b with the
    probabilists' weights normalised to 1 (or, with ``pga_levels_g``, the PGA levels). The mean
    over 7 nodes is within 2.5e-5 (relative) of the closed-form lognormal convolution for every
    pair with P > 1e-6 (docs/hazard.md); quantile nodes are 10^4 times worse in the tails."""
    if settings.pga_levels_g is not None:
        a = np.asarray(settings.pga_levels_g, dtype=np.float64)
        return np.log(a), np.ones(a.size)
    if settings.mu_sigma_ln == 0 or settings.mu_branches == 1:
        return np.zeros(1), np.ones(1)
    z, w = np.polynomial.hermite_e.hermegauss(settings.mu_branches)
    return settings.mu_sigma_ln * z, w / w.sum()


def site_thresholds(sites: Sites, settings: HazardSettings) -> Thresholds:
    """The per-site threshold arrays of the kernel (ln_ref NaN where the soil is out of domain)."""
    ln_b, w_b = branch_nodes(settings)
    n = len(sites)
    if settings.pga_levels_g is not None:
        ln_factor, w_factor = np.zeros((n, 1)), np.ones((n, 1))
        ln_ref = np.zeros(n)
    else:
        L = sites.water_table_depth
        H = sites.layer_depth
        if np.any(sites.water_table_depth_sd > 0) or np.any(sites.layer_depth_sd > 0):
            # one distribution per distinct sd (TruncatedNormal takes one sd, per-site means)
            ln_factor, w_factor = _nodes_by_sd(sites, settings.nodes, settings.threshold)
        else:
            ln_factor, w_factor = threshold_nodes(
                sites.rho_g, L, H, sites.rho_w, settings.nodes, threshold=settings.threshold,
                porosity=sites.porosity,
            )  # fmt: skip
        ln_factor = ln_factor + np.log(sites.mu)[:, None]
        ln_factor = np.where(w_factor > 0, ln_factor, 0.0)
        gl = np.asarray(
            gamma_l_threshold(
                sites.mu, sites.rho_g, threshold=settings.threshold, porosity=sites.porosity,
                water_table_depth=L, layer_depth=H, rho_w=sites.rho_w, errors="nan",
            )
        )  # fmt: skip
        ln_ref = np.log(gl)
    ln_levels = np.log(np.asarray(settings.curve_levels, dtype=np.float64))
    thr = Thresholds(
        np.ascontiguousarray(ln_b),
        np.ascontiguousarray(w_b),
        np.ascontiguousarray(ln_factor, dtype=np.float64),
        np.ascontiguousarray(w_factor, dtype=np.float64),
        np.ascontiguousarray(ln_ref, dtype=np.float64),
        np.ascontiguousarray(ln_levels),
        settings.phi_t,
    )
    return thr


def _nodes_by_sd(sites: Sites, nodes: int, threshold: str = "paper"):
    n = len(sites)
    keys = np.stack([sites.water_table_depth_sd, sites.layer_depth_sd], axis=1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.ravel()
    parts = []
    kmax = 1
    for u, (sl, sh) in enumerate(uniq):
        idx = np.flatnonzero(inv == u)
        L = sites.water_table_depth[idx]
        H = sites.layer_depth[idx]
        Lq = TruncatedNormal(L, float(sl)) if sl > 0 else L
        Hq = TruncatedNormal(H, float(sh)) if sh > 0 else H
        lf, wf = threshold_nodes(
            sites.rho_g[idx], Lq, Hq, sites.rho_w, nodes, threshold=threshold,
            porosity=sites.porosity[idx],
        )  # fmt: skip
        lf, wf = np.broadcast_arrays(lf, wf)
        lf = np.broadcast_to(lf, (idx.size, lf.shape[1]))
        wf = np.broadcast_to(wf, (idx.size, wf.shape[1]))
        parts.append((idx, lf, wf))
        kmax = max(kmax, lf.shape[1])
    ln_factor = np.zeros((n, kmax))
    w_factor = np.zeros((n, kmax))
    for idx, lf, wf in parts:
        ln_factor[idx, : lf.shape[1]] = lf
        w_factor[idx, : wf.shape[1]] = wf
    return ln_factor, w_factor


def min_threshold(thr: Thresholds) -> float:
    """Smallest ln threshold any pair can meet (over branches, nodes and curve levels)."""
    w = thr.w_factor > 0
    if not w.any():
        return math.inf
    node_min = float(np.min(np.where(w, thr.ln_factor, np.inf)))
    c = node_min + float(np.min(thr.ln_branch))
    if thr.ln_levels.size:
        c = min(c, float(np.nanmin(thr.ln_ref)) + float(np.min(thr.ln_levels)))
    return c
