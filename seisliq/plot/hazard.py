"""Figures of hazard products (:mod:`seisliq.hazard.output` datasets): return-period map,
hazard curves of Γ/Γ_L, and the magnitude-distance(-ε) disaggregation bars."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .maps import decorate_map, map_figure, save_figure

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = [
    "plot_curves",
    "plot_disaggregation",
    "plot_hazard",
    "plot_return_period",
    "save_figure",
]


def plot_return_period(ds: xr.Dataset, ax=None, fig=None) -> Figure:
    """Map of the mean return period [yr] (log colours), with the disaggregation site."""
    # matplotlib: an optional heavy dependency, imported when used
    from matplotlib.colors import LogNorm

    if fig is None:
        fig = map_figure()
        ax = fig.add_subplot()
    rp = np.asarray(ds["return_period"].values, dtype=float)
    finite = rp[np.isfinite(rp) & (rp > 0)]
    ax.set_facecolor("0.85")
    if finite.size:
        norm = LogNorm(vmin=max(finite.min(), 1e-3), vmax=max(finite.max(), finite.min() * 10))
        mesh = ax.pcolormesh(
            ds["lon"].values, ds["lat"].values, np.where(rp > 0, rp, np.nan), shading="nearest",
            cmap="viridis", norm=norm,
        )  # fmt: skip
        T = ds.attrs.get("investigation_time_yr", 50)
        fig.colorbar(mesh, ax=ax, label="mean return period of liquefaction [yr]", shrink=0.85)
        ax.set_title(f"buoyancy liquefaction: return period (p in {T:g} yr in the file)")
    if "disagg_lon" in ds:
        ax.plot(ds["disagg_lon"].values, ds["disagg_lat"].values, marker="^", ms=10, mfc="w",
                mec="k", ls="none", label="disaggregation site")  # fmt: skip
    ax.fill([], [], color="0.85", label="not computed (sea, or no rate)")
    decorate_map(ax, ds, float(np.mean(ds["lat"].values)))
    ax.legend(loc="lower left", fontsize=7)
    return fig


def plot_curves(ds: xr.Dataset, sites=None, ax=None, fig=None) -> Figure:
    """Hazard curves: mean annual rate of Γ/Γ_L > level at some sites (default: the
    disaggregation sites, or the first five)."""
    if fig is None:
        fig = map_figure()
        ax = fig.add_subplot()
    hc = ds["hazard_curve"]
    levels = ds["curve_level"].values
    if "site" in hc.dims:
        flat = hc.transpose("curve_level", "site").values
        lon, lat = ds["lon"].values, ds["lat"].values
    else:
        flat = hc.values.reshape(hc.shape[0], -1)  # (levels, cells), cells row-major
        lon2, lat2 = np.meshgrid(ds["lon"].values, ds["lat"].values)
        lon, lat = lon2.ravel(), lat2.ravel()
    if sites is None:
        if "disagg_site_index" in ds:
            sites = [int(i) for i in ds["disagg_site_index"].values]
        else:
            sites = list(range(min(5, flat.shape[1])))
    for i in sites:
        y = flat[:, i]
        if np.all(~np.isfinite(y)):
            continue
        ax.loglog(levels, np.where(y > 0, y, np.nan), marker="o",
                  label=f"{lon[i]:.2f}, {lat[i]:.2f}")  # fmt: skip
    ax.axvline(1.0, color="k", lw=0.8, ls="--", label="Gamma = Gamma_L (median soil)")
    ax.set_xlabel("Gamma / Gamma_L at the median soil [-]")
    ax.set_ylabel("mean annual rate of exceedance [1/yr]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def plot_disaggregation(ds: xr.Dataset, index: int = 0, ax=None, fig=None) -> Figure:
    """The usual M-r-ε bars: the rate per magnitude and distance bin, stacked by ε, at one
    disaggregation site; its far-field share in the title."""
    if fig is None:
        fig = map_figure(width=7.0)
        ax = fig.add_subplot(projection="3d")
    d = np.asarray(ds["disaggregation"].values[index])  # (nm, nr, ne)
    me = ds["mag_bin_edges"].values
    de = ds["dist_bin_edges"].values
    total = d.sum()
    share = d / total if total > 0 else d
    mags = _centres(me, 0.25)
    dists = _centres(de, 25.0)
    im, ir = np.nonzero(share.sum(axis=2) > 1e-4)
    # matplotlib: an optional heavy dependency, imported when used
    import matplotlib as mpl

    cmap = mpl.colormaps["coolwarm"]
    ne = d.shape[2]
    dm = np.min(np.diff(mags)) * 0.8 if mags.size > 1 else 0.2
    dr = np.min(np.diff(dists)) * 0.8 if dists.size > 1 else 8.0
    for a, b in zip(im, ir, strict=True):
        bottom = 0.0
        for e in range(ne):
            h = share[a, b, e]
            if h <= 0:
                continue
            ax.bar3d(dists[b], mags[a], bottom, dr, dm, h, color=cmap(e / max(ne - 1, 1)),
                     shade=True)  # fmt: skip
            bottom += h
    far_km = float(ds.attrs.get("far_field_km", 100.0))
    site = int(ds["disagg_site_index"].values[index])
    far = float(np.asarray(ds["far_field_share"].values).ravel()[site])
    ax.set_xlabel(f"distance [km] ({ds['disaggregation'].attrs.get('distance_measure', '')})")
    ax.set_ylabel("magnitude")
    ax.set_zlabel("share of the rate")
    lon = float(ds["disagg_lon"].values[index])
    lat = float(ds["disagg_lat"].values[index])
    ax.set_title(
        f"disaggregation at {lon:.2f}, {lat:.2f}: rate {total:.3g}/yr, far field "
        f"(> {far_km:g} km) {far:.1%}\n(colour: epsilon bins, blue low to red high)",
        fontsize=9,
    )
    return fig


def _centres(edges: np.ndarray, outer: float) -> np.ndarray:
    """Bin centres with open outer bins drawn ``outer`` wide."""
    e = np.asarray(edges, dtype=float).copy()
    if not np.isfinite(e[0]):
        e[0] = e[1] - outer
    if not np.isfinite(e[-1]):
        e[-1] = e[-2] + outer
    return 0.5 * (e[:-1] + e[1:])


def plot_hazard(ds: xr.Dataset) -> Figure:
    """The run's figure: return-period map (grids) or curves (site lists), the hazard curves,
    and the disaggregation bars of the first disaggregation site."""
    grid = "site" not in ds["rate"].dims
    has_d = "disaggregation" in ds and ds["disaggregation"].shape[0] > 0
    fig = map_figure(ncols=2 + int(has_d) - int(not grid), width=5.6)
    k = 1
    ncols = 2 + int(has_d) - int(not grid)
    if grid:
        ax = fig.add_subplot(1, ncols, k)
        plot_return_period(ds, ax=ax, fig=fig)
        k += 1
    ax = fig.add_subplot(1, ncols, k)
    plot_curves(ds, ax=ax, fig=fig)
    k += 1
    if has_d:
        ax = fig.add_subplot(1, ncols, k, projection="3d")
        plot_disaggregation(ds, 0, ax=ax, fig=fig)
    return fig


def save(fig: Figure, path: str | os.PathLike) -> Path:
    return save_figure(fig, path)
