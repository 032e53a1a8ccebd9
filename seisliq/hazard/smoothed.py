r"""A Gutenberg-Richter smoothed-seismicity model from a ComCat CSV catalogue.

The steps, each with its reference and its number written into the model file's header:

1. **Events**: ComCat CSV rows of ``type == "earthquake"`` with a magnitude, a depth and a
   location. Magnitudes are taken as moment magnitudes whatever their ``magType`` (ComCat's
   preferred magnitude; M >= 5.5 are mostly Mww, smaller ones often mb): a stated assumption.
2. **Declustering**: Gardner & Knopoff (1974) windows, as tabulated by them and fitted by
   van Stiphout et al. (2012, CORSSA): distance L(M) = 10^(0.1238 M + 0.983) km, time
   T(M) = 10^(0.032 M + 2.7389) days for M >= 6.5, 10^(0.5409 M - 0.547) days below. Events
   are visited from the largest down; every smaller event within L and ±T of a kept one is a
   dependent (fore- or aftershock) and is removed.
3. **Completeness**: the maximum-curvature magnitude (the modal 0.1 bin) plus 0.2 (Woessner &
   Wiemer 2005); Mmin of the model is that Mc.
4. **b-value**: Aki (1965) maximum likelihood with Utsu's bin correction,
   b = log10(e) / (mean(M) - (Mc - ΔM/2)), ΔM = 0.1, its standard error by Shi & Bolt (1982).
5. **Depth classes**: hypocentres at most :data:`SHALLOW_MAX_KM` deep are "Active Shallow
   Crust"; deeper ones down to :data:`DEEP_MAX_KM` "Subduction IntraSlab"; deep-focus events
   below are left out (no default ground-motion model covers them; their surface shaking is
   weak).
6. **Smoothing**: each event is spread over the grid cells within 3c by a Gaussian kernel
   exp(-d²/c²) normalised to 1 per event (Frankel 1995, correlation distance
   c = :data:`KERNEL_C_KM` km), so the smoothed rates sum to the declustered rate exactly.
7. **Rates**: a cell's annual rate of M >= Mmin is its smoothed count over the catalogue span;
   its depth is the kernel-weighted mean depth of its class's events.

Run as a script to rebuild the shipped model::

    python -m seisliq.hazard.smoothed ../shared/data/catalogs/comcat_world_m5_2013_2023.csv \
        -o seisliq/data/hazard_smoothed_gr.csv.gz

References
----------
Gardner, J. K. & Knopoff, L. (1974), BSSA 64(5), 1363-1367. Frankel, A. (1995), SRL 66(4), 8-21.
Aki, K. (1965), Bull. Earthq. Res. Inst. 43, 237-239. Shi, Y. & Bolt, B. A. (1982), BSSA 72(5),
1677-1687. Woessner, J. & Wiemer, S. (2005), BSSA 95(2), 684-698.
"""

from __future__ import annotations

import argparse
import gzip
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._io import atomic_write
from ..geo import epicentral_km

__all__ = [
    "DEEP_MAX_KM",
    "KERNEL_C_KM",
    "SHALLOW_MAX_KM",
    "CatalogueFit",
    "b_value",
    "build_gridded",
    "completeness_maxc",
    "decluster_gardner_knopoff",
    "main",
    "read_comcat",
    "write_gridded",
]

#: Deepest hypocentre of the shallow (crustal) class [km].
SHALLOW_MAX_KM = 40.0
#: Deepest hypocentre of the intermediate-depth (intraslab) class [km].
DEEP_MAX_KM = 300.0
#: Correlation distance of the Gaussian smoothing kernel [km] (Frankel 1995 used 50-75).
KERNEL_C_KM = 50.0
#: Grid spacing of the model [degrees].
GRID_SPACING_DEG = 0.5
#: Magnitude bin of the catalogue [-] (ComCat reports one decimal).
MAGNITUDE_BIN = 0.1
#: Largest magnitude per class: the shallow class to 8.5, the upper end of BooreEtAl2014's
#: range; the intraslab class to 8.0, the upper end seisliq accepts for ParkerEtAl2020SSlab
#: (seisliq.groundmotion.gmm.MAGNITUDE_RANGES). Megathrust events above 8.5 are not in a
#: smoothed-seismicity model; they need fault sources.
MMAX = {"Active Shallow Crust": 8.5, "Subduction IntraSlab": 8.0}
_TRT = {0: "Active Shallow Crust", 1: "Subduction IntraSlab"}


@dataclass(frozen=True)
class Catalogue:
    """Events as arrays: time [s since 1970], lon, lat [degrees], depth [km], magnitude."""

    time_s: np.ndarray
    lon: np.ndarray
    lat: np.ndarray
    depth_km: np.ndarray
    magnitude: np.ndarray
    source: str
    years: float

    def __len__(self) -> int:
        return int(self.magnitude.size)

    @property
    def mag(self) -> np.ndarray:
        """Deprecated (issue 23: one name per concept): :attr:`magnitude`."""
        warnings.warn(
            "Catalogue.mag is deprecated (removed in seisliq 0.3): use Catalogue.magnitude",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.magnitude

    def take(self, mask) -> Catalogue:
        return Catalogue(
            self.time_s[mask],
            self.lon[mask],
            self.lat[mask],
            self.depth_km[mask],
            self.magnitude[mask],
            self.source,
            self.years,
        )


def read_comcat(path: str | os.PathLike, years: float | None = None) -> Catalogue:
    """Earthquakes of a ComCat CSV (``time, latitude, longitude, depth, mag, type``).

    ``years`` is the catalogue's span [yr]; by default whole calendar years from the first to
    the last event's year (a query of 2013-2023 spans 11 years).
    """
    path = Path(path)
    try:
        df = pd.read_csv(path, usecols=["time", "latitude", "longitude", "depth", "mag", "type"])
    except (OSError, ValueError) as exc:
        raise ValueError(f"catalogue {path}: not a ComCat CSV ({exc})") from None
    df = df[(df["type"] == "earthquake")].dropna(subset=["latitude", "longitude", "depth", "mag"])
    t = pd.to_datetime(df["time"], utc=True, format="ISO8601")
    if years is None:
        years = float(t.dt.year.max() - t.dt.year.min() + 1)
    return Catalogue(
        # seconds since 1970 whatever the datetime resolution (pandas 3 defaults to µs)
        ((t - pd.Timestamp(0, tz="UTC")).dt.total_seconds()).to_numpy(dtype=np.float64),
        df["longitude"].to_numpy(dtype=np.float64),
        df["latitude"].to_numpy(dtype=np.float64),
        df["depth"].to_numpy(dtype=np.float64),
        np.round(df["mag"].to_numpy(dtype=np.float64), 1),
        path.name,
        years,
    )


def _gk_windows(magnitude: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gardner-Knopoff distance [km] and time [s] windows (module docstring)."""
    m = magnitude
    dist = 10.0 ** (0.1238 * m + 0.983)
    days = np.where(m >= 6.5, 10.0 ** (0.032 * m + 2.7389), 10.0 ** (0.5409 * m - 0.547))
    return dist, days * 86400.0


def decluster_gardner_knopoff(cat: Catalogue) -> np.ndarray:
    """True for the mainshocks of ``cat`` (Gardner & Knopoff 1974, module docstring)."""
    order = np.argsort(cat.time_s, kind="stable")
    t = cat.time_s[order]
    mags = cat.magnitude[order]
    dist, window = _gk_windows(mags)
    dependent = np.zeros(t.size, dtype=bool)
    for i in np.argsort(-mags, kind="stable"):
        if dependent[i]:
            continue
        lo = np.searchsorted(t, t[i] - window[i], side="left")
        hi = np.searchsorted(t, t[i] + window[i], side="right")
        cand = np.arange(lo, hi)
        cand = cand[(cand != i) & ~dependent[cand] & (mags[cand] <= mags[i])]
        if cand.size == 0:
            continue
        d = np.asarray(
            epicentral_km(cat.lat[order][i], cat.lon[order][i], cat.lat[order][cand],
                          cat.lon[order][cand])
        )  # fmt: skip
        dependent[cand[d <= dist[i]]] = True
    keep = np.empty(t.size, dtype=bool)
    keep[order] = ~dependent
    return keep


def completeness_maxc(magnitude: np.ndarray, correction: float = 0.2) -> float:
    """Maximum-curvature completeness: the modal magnitude bin plus ``correction``."""
    bins = np.round(magnitude / MAGNITUDE_BIN).astype(int)
    values, counts = np.unique(bins, return_counts=True)
    return round(float(values[np.argmax(counts)]) * MAGNITUDE_BIN + correction, 6)


def b_value(magnitude: np.ndarray, mc: float) -> tuple[float, float]:
    """Aki-Utsu maximum-likelihood b and its Shi & Bolt (1982) standard error."""
    m = magnitude[magnitude >= mc - 1e-9]
    if m.size < 50:
        raise ValueError(f"b-value: only {m.size} events at M >= {mc:g}; need 50 or more")
    mean = float(np.mean(m))
    b = math.log10(math.e) / (mean - (mc - MAGNITUDE_BIN / 2))
    se = 2.3 * b * b * math.sqrt(float(np.sum((m - mean) ** 2)) / (m.size * (m.size - 1)))
    return b, se


@dataclass(frozen=True)
class CatalogueFit:
    """The fitted model: gridded rates and every number that made them."""

    lon: np.ndarray
    lat: np.ndarray
    rate: np.ndarray  #: annual rate of M >= mmin per row [yr-1]
    depth_km: np.ndarray
    trt: np.ndarray
    mc: float
    b: float
    b_se: float
    a_total: float  #: log10 of the total annual rate of M >= 0 implied (a of the world)
    n_events: int
    n_mainshocks: int
    n_used: int
    n_deep_dropped: int
    years: float
    source: str


def build_gridded(
    cat: Catalogue,
    *,
    spacing: float = GRID_SPACING_DEG,
    kernel_km: float = KERNEL_C_KM,
) -> CatalogueFit:
    """Decluster, fit b at the completeness magnitude, smooth per depth class (module doc)."""
    main = decluster_gardner_knopoff(cat)
    mc = completeness_maxc(cat.magnitude[main])
    b, b_se = b_value(cat.magnitude[main], mc)
    used = main & (cat.magnitude >= mc - 1e-9)
    deep = used & (cat.depth_km > DEEP_MAX_KM)
    used &= ~deep
    cls = np.where(cat.depth_km <= SHALLOW_MAX_KM, 0, 1)
    nlon, nlat = round(360 / spacing), round(180 / spacing)
    counts = np.zeros((2, nlat, nlon))
    depth_sum = np.zeros((2, nlat, nlon))
    reach = 3.0 * kernel_km
    for i in np.flatnonzero(used):
        dlat = reach / 111.19
        lat_idx = np.arange(
            max(0, int((cat.lat[i] - dlat + 90) / spacing)),
            min(nlat, int((cat.lat[i] + dlat + 90) / spacing) + 1),
        )
        clat = -90 + (lat_idx + 0.5) * spacing
        coslat = max(math.cos(math.radians(min(abs(cat.lat[i]) + dlat, 89.9))), 1e-3)
        dlon = min(180.0, reach / (111.19 * coslat))
        j0 = math.floor((cat.lon[i] - dlon + 180) / spacing)
        j1 = math.floor((cat.lon[i] + dlon + 180) / spacing)
        lon_idx = np.arange(j0, j1 + 1) % nlon
        lon_idx = np.unique(lon_idx)
        clon = -180 + (lon_idx + 0.5) * spacing
        glat, glon = np.meshgrid(clat, clon, indexing="ij")
        d = np.asarray(epicentral_km(cat.lat[i], cat.lon[i], glat, glon))
        w = np.where(d <= reach, np.exp(-((d / kernel_km) ** 2)), 0.0)
        total = w.sum()
        if total == 0:  # cannot happen: the event's own cell is within reach
            raise AssertionError("smoothing kernel lost an event")
        w /= total
        k = cls[i]
        counts[k][np.ix_(lat_idx, lon_idx)] += w
        depth_sum[k][np.ix_(lat_idx, lon_idx)] += w * cat.depth_km[i]
    rows_k, rows_i, rows_j = np.nonzero(counts > 0)
    rate = counts[rows_k, rows_i, rows_j] / cat.years
    depth = depth_sum[rows_k, rows_i, rows_j] / counts[rows_k, rows_i, rows_j]
    depth = np.where(rows_k == 0, np.clip(depth, 5.0, SHALLOW_MAX_KM), depth)
    total_rate = rate.sum()
    return CatalogueFit(
        lon=-180 + (rows_j + 0.5) * spacing,
        lat=-90 + (rows_i + 0.5) * spacing,
        rate=rate,
        depth_km=depth,
        trt=np.array([_TRT[k] for k in rows_k]),
        mc=mc,
        b=b,
        b_se=b_se,
        a_total=math.log10(total_rate) + b * mc,
        n_events=len(cat),
        n_mainshocks=int(main.sum()),
        n_used=int(used.sum()),
        n_deep_dropped=int(deep.sum()),
        years=cat.years,
        source=cat.source,
    )


def write_gridded(fit: CatalogueFit, path: str | os.PathLike, *, spacing: float) -> Path:
    """Write the gridded model (gzip CSV with a ``# key: value`` header), atomically."""
    header = {
        "model": "seisliq embedded smoothed seismicity (Gutenberg-Richter)",
        "catalogue": f"{fit.source}: {fit.n_events} events, {fit.years:g} yr",
        "declustering": f"Gardner & Knopoff 1974: {fit.n_mainshocks} mainshocks",
        "completeness": f"maximum curvature + 0.2 (Woessner & Wiemer 2005): Mc = {fit.mc:g}",
        "mmin": f"{fit.mc:g}",
        "b": f"{fit.b:.4f}",
        "b_standard_error": f"{fit.b_se:.4f}",
        "a_total": f"{fit.a_total:.4f}",
        "events_used": f"{fit.n_used} (deep-focus > {DEEP_MAX_KM:g} km left out: "
        f"{fit.n_deep_dropped})",
        "mmax": "; ".join(f"{k}={v:g}" for k, v in MMAX.items()),
        "kernel": f"Gaussian exp(-d^2/c^2), c = {KERNEL_C_KM:g} km, cut at 3c (Frankel 1995)",
        "spacing_deg": f"{spacing:g}",
        "depth_classes": f"<= {SHALLOW_MAX_KM:g} km Active Shallow Crust; "
        f"{SHALLOW_MAX_KM:g}-{DEEP_MAX_KM:g} km Subduction IntraSlab",
        "columns": "lon, lat [deg]; rate_m_ge_mmin [1/yr]; depth_km [km]; trt",
    }
    lines = [f"# {k}: {v}" for k, v in header.items()]
    lines.append("lon,lat,rate_m_ge_mmin,depth_km,trt")
    for lo, la, r, d, t in zip(fit.lon, fit.lat, fit.rate, fit.depth_km, fit.trt, strict=True):
        lines.append(f"{lo:.2f},{la:.2f},{r:.4e},{d:.1f},{t}")
    text = "\n".join(lines) + "\n"

    def write(tmp: str) -> None:
        # no file name, mtime 0: the same model gives the same bytes
        with (
            open(tmp, "wb") as raw,
            gzip.GzipFile(filename="", fileobj=raw, mode="wb", mtime=0) as fh,
        ):
            fh.write(text.encode("utf-8"))

    return atomic_write(path, write)


def main(argv: Sequence[str] | None = None) -> int:
    """Build the gridded model from a ComCat CSV (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("catalogue", help="ComCat CSV")
    p.add_argument("-o", "--output", required=True, help="gridded model (.csv.gz)")
    p.add_argument("--spacing", type=float, default=GRID_SPACING_DEG, help="grid [degrees]")
    args = p.parse_args(argv)
    fit = build_gridded(read_comcat(args.catalogue), spacing=args.spacing)
    write_gridded(fit, args.output, spacing=args.spacing)
    print(
        f"{fit.n_events} events, {fit.n_mainshocks} mainshocks, Mc {fit.mc:g}, "
        f"b {fit.b:.3f} ± {fit.b_se:.3f}, {fit.n_used} used, {fit.rate.size} cells, "
        f"total rate {fit.rate.sum():.1f}/yr -> {args.output}"
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
