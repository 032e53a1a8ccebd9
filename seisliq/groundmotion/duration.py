r"""Significant duration D5-95 of a scenario from a duration model of ``openquake.hazardlib``.

The sinking law of :mod:`seisliq.theory.sinking_time` needs how long the ground shakes. For a
record it is measured (:mod:`seisliq.records.metrics`, Trifunac & Brady 1975: the time between
5 % and 95 % of the Arias intensity). For a scenario it comes from a duration model asked
through hazardlib's own objects (the rupture of :func:`seisliq.groundmotion.gmm.planar_rupture`,
a site collection, a ``ContextMaker``), as the PGA and PGV of the gmm route:

=====================  ================================================  =====================
model (hazardlib)      reference                                         IMT
=====================  ================================================  =====================
``AfshariStewart2016``  Afshari & Stewart (2016), Earthquake Spectra      ``RSD595`` [s]
                       32(4), 2273-2298, doi:10.1193/063015EQS106M
                       (NGA-West2, active shallow crust, M 3-7.9)
=====================  ================================================  =====================
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..events import Event
from .gmm import (
    TECTONIC_DEFAULTS,
    import_hazardlib,
    planar_rupture,
    site_arrays,
    vs30_site_collection,
)

__all__ = ["DEFAULT_DURATION_MODEL", "DURATION_MAGNITUDE_RANGE", "gmm_duration"]

DEFAULT_DURATION_MODEL = "AfshariStewart2016"
#: Afshari & Stewart (2016), abstract: "magnitudes ... from 3.0 to 7.9" (their data's span)
DURATION_MAGNITUDE_RANGE = (3.0, 7.9)


def gmm_duration(
    event: Event,
    lon: ArrayLike,
    lat: ArrayLike,
    vs30: ArrayLike,
    *,
    model: str = DEFAULT_DURATION_MODEL,
    tectonic: str = "active",
    strike: float | None = None,
    dip: float | None = None,
    rake: float | None = None,
    max_distance_km: float = 1000.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], dict[str, str]]:
    """Median D5-95 [s] and its ln standard deviation at sites, from a hazardlib model.

    Parameters
    ----------
    event : Event            magnitude (Mw) in :data:`DURATION_MAGNITUDE_RANGE`, hypocentre
    lon, lat : array_like    sites [degrees]
    vs30 : array_like        [m s-1], > 0 (NaN: no duration computed); z1.0 from hazardlib's
                             global Vs30 correlation
    model : str              a hazardlib model of RSD595
    tectonic, strike, dip, rake  the planar rupture of :func:`seisliq.groundmotion.gmm`

    Returns
    -------
    (median D5-95 [s], sigma_ln [-], attrs) with NaN beyond ``max_distance_km``.
    """
    valid = import_hazardlib()
    from openquake.hazardlib.contexts import ContextMaker

    if event.magnitude is None:
        raise ValueError("event: the duration model needs the event's magnitude (Mw)")
    lo, hi = DURATION_MAGNITUDE_RANGE
    if not lo <= event.magnitude <= hi:
        raise ValueError(
            f"event magnitude {event.magnitude:g} out of domain for {model}: allowed "
            f"{lo:g}..{hi:g}"
        )
    if tectonic not in TECTONIC_DEFAULTS:
        raise ValueError(f"tectonic must be one of {', '.join(TECTONIC_DEFAULTS)}")
    try:
        gsim = valid.gsim(model)
    except Exception as exc:
        raise ValueError(f"model: unknown hazardlib model {model!r} ({exc})") from None
    if "RSD595" not in {i.__name__ for i in gsim.DEFINED_FOR_INTENSITY_MEASURE_TYPES}:
        raise ValueError(f"model: {model} does not predict RSD595 (D5-95)")
    setting = TECTONIC_DEFAULTS[tectonic]
    lon, lat, vs30 = site_arrays(lon, lat, vs30)
    if not (math.isfinite(max_distance_km) and max_distance_km > 0):
        raise ValueError(f"max_distance_km out of domain: allowed > 0, got {max_distance_km}")
    mech = {
        "strike": setting.strike if strike is None else strike,
        "dip": setting.dip if dip is None else dip,
        "rake": setting.rake if rake is None else rake,
    }
    rup = planar_rupture(event, setting.trt, **mech)
    cmaker = ContextMaker(
        setting.trt,
        [gsim],
        {
            "imtls": {"RSD595": [0.0]},
            "maximum_distance": {"default": [(1.0, max_distance_km), (10.0, max_distance_km)]},
            "truncation_level": 99.0,
        },
    )
    med = np.full(lon.size, np.nan)
    sig = np.full(lon.size, np.nan)
    ok = np.flatnonzero(np.isfinite(vs30))
    if ok.size:
        sites = vs30_site_collection(lon[ok], lat[ok], vs30[ok], gsim.REQUIRES_SITES_PARAMETERS)
        ctxs = list(cmaker.genctxs([rup], sites, 0))
        if ctxs:
            mean, s, _, _ = cmaker.get_mean_stds(ctxs)[:, 0]
            idx = ok[np.concatenate([c.sids for c in ctxs])]
            med[idx] = np.exp(mean[0])
            sig[idx] = s[0]
    attrs = {
        "duration_model": model,
        "duration_definition": "D5-95 significant duration (5-95 % of the Arias intensity)",
        "duration_rupture": (
            f"planar, WC1994 area, strike {mech['strike']:g} dip {mech['dip']:g} "
            f"rake {mech['rake']:g}"
        ),
    }
    return med, sig, attrs
