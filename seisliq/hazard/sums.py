"""The sums of the hazard integral over sites, per TRT and ground-motion branch.

:func:`empty_totals` gives the zeroed sums of every site, :func:`empty_accumulators` those of
the computed sites that the kernel (:func:`seisliq.hazard.kernel.accumulate`) adds into;
:func:`add_computed` puts the computed sites back in place, and :func:`rate_sums` returns them
as :class:`RateSums`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .kernel import Accumulators, Thresholds

__all__ = ["RateSums", "add_computed", "empty_accumulators", "empty_totals", "rate_sums"]


@dataclass
class RateSums:
    """The sums of one hazard run over a set of sites (one per TRT and GMM branch)."""

    rates: dict  #: (trt, gmm) -> (S, B) rates per friction branch (or PGA level) [yr-1]
    gmm_weights: dict  #: trt -> {gmm: weight}
    branch_weights: np.ndarray  #: (B,)
    curve: np.ndarray  #: (S, C) mean rate of Γ/Γ_L > level
    far: np.ndarray  #: (S,) mean rate from beyond far_field_km
    mag_sum: np.ndarray  #: (S,) Σ rate × M
    dist_sum: np.ndarray  #: (S,) Σ rate × distance
    disagg: np.ndarray  #: (D, nm, nr, ne) mean rate per bin
    disagg_sites: np.ndarray  #: (D,) site indices of the disaggregation
    bad_pairs: np.ndarray  #: (S,) pairs skipped for non-finite shaking
    stats: dict  #: counts and times

    def mean_rate(self) -> np.ndarray:
        """Mean rate over the branches (GMM weights × friction weights) [yr-1]."""
        total = 0.0
        for (trt, g), r in self.rates.items():
            total = total + self.gmm_weights[trt][g] * (r @ self.branch_weights)
        return np.asarray(total)


def empty_totals(
    n: int, keys: list, n_branches: int, n_levels: int, disagg_shape: tuple
) -> tuple[dict, dict]:
    """(rates, the other sums) of ``n`` sites, zeros: rates (key -> (n, B)); curve (n, C),
    far, mag_sum, dist_sum and bad (n,), disagg ``disagg_shape``."""
    totals = {
        "curve": np.zeros((n, n_levels)),
        "far": np.zeros(n),
        "mag_sum": np.zeros(n),
        "dist_sum": np.zeros(n),
        "disagg": np.zeros(disagg_shape),
        "bad": np.zeros(n),
    }
    return {key: np.zeros((n, n_branches)) for key in keys}, totals


def empty_accumulators(
    m: int, n_branches: int, n_levels: int, disagg_shape: tuple
) -> Accumulators:
    """The kernel's zeroed sums of ``m`` computed sites."""
    return Accumulators(
        np.zeros((m, n_branches)),
        np.zeros((m, n_levels)),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
        np.zeros(disagg_shape),
        np.zeros(m),
    )


def add_computed(rates: dict, totals: dict, acc: dict, idx: np.ndarray) -> None:
    """Add the accumulators of the computed sites (key -> :class:`Accumulators`) at their
    indices ``idx`` among all sites."""
    for key, a in acc.items():
        rates[key][idx] = a.rate
        totals["curve"][idx] += a.curve
        totals["far"][idx] += a.far
        totals["mag_sum"][idx] += a.mag_sum
        totals["dist_sum"][idx] += a.dist_sum
        totals["disagg"] += a.disagg
        totals["bad"][idx] += a.bad_pairs


def rate_sums(
    rates: dict,
    gmms: dict,
    thr: Thresholds,
    totals: dict,
    disagg_sites: np.ndarray,
    stats: dict,
    t0: float,
) -> RateSums:
    """The :class:`RateSums` of a run begun at ``t0`` (``stats["seconds"]`` set)."""
    stats["seconds"] = time.perf_counter() - t0
    return RateSums(
        rates=rates,
        gmm_weights=gmms,
        branch_weights=np.asarray(thr.w_branch),
        curve=totals["curve"],
        far=totals["far"],
        mag_sum=totals["mag_sum"],
        dist_sum=totals["dist_sum"],
        disagg=totals["disagg"],
        disagg_sites=disagg_sites,
        bad_pairs=totals["bad"],
        stats=stats,
    )
