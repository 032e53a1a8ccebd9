r"""The shaking the paper's eqs 5-7 imply: named for what it is, never a best estimate.

Eq 6 gives the energy density e at hypocentral distance r for a magnitude, eq 7 the (maximal)
dominant frequency f(r); a sinusoid of that frequency and energy density has PGV = sqrt(e/ρ_g)
and PGA = 2π f PGV (eq 5 read the other way). This is the Γ behind eq 8:

.. math:: \Gamma_{implied} = \frac{2\pi f(r)}{g}\sqrt{\frac{e(M_w, r)}{\rho_g}}

Eq 7 is an *upper envelope* of dominant frequencies (Souriau 2006, "maximal"): on the 18 shared
records with a moment magnitude and a hypocentre, Γ_implied / Γ_recorded has a median of
10^1.05 = 11 and the ln ratio a standard deviation of 0.89 (``docs/records.md``; measured with
``tests/regression/records_reference.csv``, clay's ρ_g = 2650 kg m-3). That scatter is the
``pga_sigma_ln`` of this route; its bias is *not* removed (it is the paper's route), and is
stated in the attributes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import seismic
from ..constants import G
from . import ShakingField

__all__ = [
    "IMPLIED_RESIDUALS",
    "PAPER_LOG10_BIAS",
    "PAPER_SIGMA_LN",
    "implied_residuals",
    "paper_comment",
    "paper_shaking",
]

#: Median log10(Γ_implied / Γ_recorded) and σ of ln(Γ_implied / Γ_recorded) on the shared
#: records, per frequency law (module docstring; recomputed from
#: tests/regression/records_reference.csv by :func:`implied_residuals` in the tests).
IMPLIED_RESIDUALS: dict[str, tuple[float, float]] = {
    "paper": (1.05, 0.89),
    "capped": (1.00, 0.87),
    "records": (-0.14, 0.97),  # with the law refitted on 60 records (was -0.15 on 59)
}
#: Median log10(Γ_implied / Γ_recorded) on the shared records with eq 7 [-].
PAPER_LOG10_BIAS = IMPLIED_RESIDUALS["paper"][0]
#: Standard deviation of ln(Γ_implied / Γ_recorded) on the same records [-].
PAPER_SIGMA_LN = IMPLIED_RESIDUALS["paper"][1]


def paper_comment(frequency_law: str) -> str:
    """The sentence that says what the paper route's Γ is (its bias and scatter on records)."""
    bias, sigma = IMPLIED_RESIDUALS[frequency_law]
    law = (
        "eq 7 (an upper envelope of frequencies)"
        if frequency_law != "records"
        else ("eq 7 replaced by the frequency law fitted on records")
    )
    return (
        f"implied by the paper's eqs 5-6 with {law}: on 18 shared records with Mw and a "
        f"hypocentre its median ratio to the recorded PGA is {10**bias:.2g} (log10 {bias:+.2f}, "
        f"sigma_ln {sigma:.2f}); not an expected peak acceleration"
    )


def implied_residuals(
    records, *, frequency_law: str = "paper", rho_g: float = 2650.0
) -> tuple[float, float]:
    """Median log10 and σ of ln(Γ_implied / Γ_recorded) over a records table's rows with a
    moment magnitude (or one assumed to be) and a hypocentre."""
    r = records["hypocentral_distance_km"].to_numpy(float)
    m = records["magnitude"].to_numpy(float)
    mtype = records["magnitude_type"].fillna("").astype(str).str.lower()
    use = np.isfinite(r) & np.isfinite(m)
    use &= (records["magnitude_assumed_mw"].astype(bool) | mtype.str.startswith("mw")).to_numpy()
    if use.sum() < 2:
        raise ValueError("records: fewer than 2 rows with Mw and a hypocentral distance")
    r, m = r[use], m[use]
    f = seismic.dominant_frequency(r, frequency_law=frequency_law, magnitude=m, errors="nan")
    e = seismic.energy_from_magnitude(m, r, errors="nan")
    implied = 2.0 * np.pi * f * np.sqrt(e / rho_g)
    ratio = implied / records["pga_m_s2"].to_numpy(float)[use]
    return float(np.median(np.log10(ratio))), float(np.std(np.log(ratio), ddof=1))


def paper_shaking(
    magnitude: float,
    hypocentral_km: ArrayLike,
    rho_g: ArrayLike,
    *,
    g: float = G,
    frequency_law: str = "paper",
) -> ShakingField:
    """The PGA and PGV eqs 5-7 imply at hypocentral distances (NaN outside eq 7's domain).

    Parameters
    ----------
    magnitude : float            Mw
    hypocentral_km : array_like  r [km], 0 < r < 1000
    rho_g : array_like           grain density of e = ρ_g v² [kg m-3]
    frequency_law : str          eq 7 (``"paper"``, ``"capped"``) or the records law
                                 (``"records"``); σ_ln is that law's residual against records
    """
    seismic.frequency_law_split(frequency_law)  # a clear error for an unknown law
    r = np.asarray(hypocentral_km, dtype=np.float64).ravel()
    rho = np.broadcast_to(np.asarray(rho_g, dtype=np.float64), r.shape)
    f = np.asarray(
        seismic.dominant_frequency(
            r, frequency_law=frequency_law, magnitude=magnitude, errors="nan"
        )
    )
    e = np.asarray(seismic.energy_from_magnitude(magnitude, r, errors="nan"))
    with np.errstate(invalid="ignore", divide="ignore"):
        pgv = np.sqrt(e / rho)
        pga = 2.0 * np.pi * f * pgv
    sigma = np.where(np.isfinite(pga), IMPLIED_RESIDUALS[frequency_law][1], np.nan)
    return ShakingField(
        route="paper",
        model=f"paper eqs 5-7 (implied; frequency law {frequency_law})",
        pga_median=pga,
        pga_sigma_ln=sigma,
        pgv_median=pgv,
        pgv_sigma_ln=sigma.copy(),
        attrs={
            "shaking_route": "paper",
            "shaking_comment": paper_comment(frequency_law),
            "frequency_law": frequency_law,
            "gravity": g,
        },
    )
