"""Plausibility of a seismic source: physical bounds on its rates, a- and b-values,
magnitudes, depths and coordinates (:func:`check_plausible`; the bounds and their reasons are
the constants below). A value beyond them is a unit or exponent error in the file, refused
with the source's id and the value.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "EARTH_A_VALUE",
    "MAGNITUDE_LIMITS",
    "MAX_DEPTH_KM",
    "RATE_MARGIN",
    "check_plausible",
    "source_rates",
]

#: Gutenberg-Richter a-value of the whole Earth: log10 of its annual number of M >= 0 events,
#: with b = 1 from the 1660 M >= 5 events a year of ComCat 2013-2023 (18 275 in 11 yr, the
#: catalogue of the embedded model): log10(1660) + 5 = 8.2. No source has more events of
#: M >= m than the Earth, 10^(8.2 - m) a year.
EARTH_A_VALUE = 8.2
#: A source may claim at most this many times the Earth's rate of M >= its smallest
#: magnitude (room for b-values up to ~1.5 extrapolated a few units down, and for
#: catalogues richer than ComCat's); more is a unit or exponent error in the file.
RATE_MARGIN = 100.0
#: Magnitudes of a source's ruptures: 0 (hazardlib refuses less) to 10 (the largest known
#: earthquake is Mw 9.5, Valdivia 1960; M 10 would need a rupture longer than any
#: subduction zone).
MAGNITUDE_LIMITS = (0.0, 10.0)
#: Deepest hypocentre or seismogenic depth [km]: earthquakes stop at the base of the mantle
#: transition zone (the deepest well located, Bonin 2015, at ~680 km).
MAX_DEPTH_KM = 700.0


def source_rates(src, investigation_time: float) -> list[tuple[float, float]]:
    """(magnitude, annual rate) of a source's ruptures (a non-parametric rupture: its
    expected number of occurrences a year)."""
    if hasattr(src, "get_annual_occurrence_rates"):
        return [(float(m), float(r)) for m, r in src.get_annual_occurrence_rates()]
    out = []
    for rup in src.iter_ruptures():
        r = getattr(rup, "occurrence_rate", math.nan)
        if not math.isfinite(r):
            p = np.asarray(getattr(rup, "probs_occur", []), dtype=float)
            r = float(np.sum(np.arange(p.size) * p)) / investigation_time if p.size else r
        out.append((float(rup.mag), float(r)))
    return out


def _source_points(src):
    """(lon, lat, depth or None) arrays of a source's geometry, where it has them."""
    pts = []
    loc = getattr(src, "location", None)
    if loc is not None and hasattr(loc, "longitude"):
        pts.append(([loc.longitude], [loc.latitude], None))
    mesh = getattr(src, "mesh", None)
    if mesh is not None and hasattr(mesh, "lons"):
        pts.append((np.ravel(mesh.lons), np.ravel(mesh.lats), None))
    poly = getattr(src, "polygon", None) if type(src).__name__ == "AreaSource" else None
    if poly is not None:
        pts.append((poly.lons, poly.lats, None))
    trace = getattr(src, "fault_trace", None)
    if trace is not None:
        pts.append(([p.longitude for p in trace], [p.latitude for p in trace], None))
    for line in list(getattr(src, "edges", None) or []) + list(
        getattr(src, "profiles", None) or []
    ):
        pl = list(line)
        pts.append(([p.longitude for p in pl], [p.latitude for p in pl],
                    [p.depth for p in pl]))  # fmt: skip
    return pts


def check_plausible(src, what: str, investigation_time: float = 1.0) -> None:
    """ValueError naming ``what``, the source's id and the value when a hazardlib source has
    an implausible rate, a-value, b-value, magnitude, depth or coordinate (bounds:
    :data:`EARTH_A_VALUE`, :data:`RATE_MARGIN`, :data:`MAGNITUDE_LIMITS`,
    :data:`MAX_DEPTH_KM`)."""
    sid = src.source_id
    head = f"{what}: source {sid!r}"
    mfd = getattr(src, "mfd", None)
    for name in ("a_val", "b_val"):
        v = getattr(mfd, name, None)
        if v is not None and not math.isfinite(float(v)):
            raise ValueError(f"{head}: {name[0]}-value {v}: allowed a finite number")
    b = getattr(mfd, "b_val", None)
    if b is not None and not float(b) > 0:
        raise ValueError(f"{head}: b-value {b}: allowed > 0")
    try:
        rates = source_rates(src, investigation_time)
    except (OverflowError, ValueError, ZeroDivisionError) as exc:
        a = getattr(mfd, "a_val", None)
        value = f"a-value {a}" if a is not None else "its magnitude-frequency distribution"
        raise ValueError(
            f"{head}: {value} gives rates beyond floating point ({type(exc).__name__}): "
            "implausible "
            f"(the whole Earth's a-value is about {EARTH_A_VALUE:g})"
        ) from None
    lo_m, hi_m = MAGNITUDE_LIMITS
    for m, r in rates:
        if not (math.isfinite(r) and r >= 0):
            raise ValueError(
                f"{head}: occurrence rate {r} at M {m:g}: allowed a finite rate >= 0 per year"
            )
        if r > 0 and not lo_m <= m <= hi_m:
            raise ValueError(
                f"{head}: magnitude {m:g} out of domain: allowed {lo_m:g}..{hi_m:g} (the "
                "largest known earthquake is Mw 9.5)"
            )
    positive = [(m, r) for m, r in rates if r > 0]
    if positive:
        m_min = min(m for m, _ in positive)
        total = sum(r for _, r in positive)
        earth = 10.0 ** (EARTH_A_VALUE - m_min)
        if total > RATE_MARGIN * earth:
            a = getattr(mfd, "a_val", None)
            value = f"a-value {a:g} gives" if a is not None else "its occurrence rates give"
            raise ValueError(
                f"{head}: {value} {total:.3g} events a year of M >= {m_min:g}, more "
                f"than {RATE_MARGIN:g} times the whole Earth's {earth:.3g} (10^({EARTH_A_VALUE:g}"
                f" - M)): implausible (a unit or exponent error?)"
            )
    depths = [
        ("upper seismogenic depth", getattr(src, "upper_seismogenic_depth", None)),
        ("lower seismogenic depth", getattr(src, "lower_seismogenic_depth", None)),
    ]
    hd = getattr(src, "hypocenter_distribution", None)
    for _, d in getattr(hd, "data", None) or []:
        depths.append(("hypocentral depth", d))
    for lon, lat, dep in _source_points(src):
        lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
        bad = ~((lon >= -180) & (lon <= 180) & (lat >= -90) & (lat <= 90))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{head}: coordinate ({lon[i]:g}, {lat[i]:g}) out of domain: allowed longitude "
                "-180..180, latitude -90..90 degrees"
            )
        if dep is not None:
            depths += [("geometry depth", float(np.max(dep))), ("geometry depth",
                       float(np.min(dep)))]  # fmt: skip
    for name, d in depths:
        if d is not None and not 0.0 <= float(d) <= MAX_DEPTH_KM:
            raise ValueError(
                f"{head}: {name} {float(d):g} km out of domain: allowed 0..{MAX_DEPTH_KM:g} "
                "km (no earthquake is deeper)"
            )
