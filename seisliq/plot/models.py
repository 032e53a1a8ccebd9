"""Figures of liquefaction models side by side: one panel per model on a map (grid or sites),
and the probability against epicentral distance per model.

The map's probability variables are ``p_liquefaction`` (buoyancy) and
``p_liquefaction_<Model>`` (:mod:`seisliq.maps.models`); every panel shares the colour scale
0-1.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from .maps import map_figure, map_panel

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["model_variables", "plot_models", "plot_probability_vs_distance", "plot_sites"]


def model_variables(ds: xr.Dataset) -> list[str]:
    """The map's probability variables, one per model, in the map's order."""
    return [str(v) for v in ds.data_vars if str(v).startswith("p_liquefaction")]


def _model(ds, name: str) -> str:
    return ds[name].attrs.get("liquefaction_model", "buoyancy")


def _decorate_points(ax, ds, lat0: float) -> None:
    """Axis labels, aspect and epicentre of a map on sites (no coastline: no grid)."""
    ax.set_xlabel("longitude [degrees east]")
    ax.set_ylabel("latitude [degrees north]")
    ax.set_aspect(1.0 / max(np.cos(np.radians(lat0)), 0.05))
    lon, lat = ds.attrs.get("event_longitude"), ds.attrs.get("event_latitude")
    if lon is not None and lat is not None:
        ax.plot([lon], [lat], marker="*", ms=14, mfc="yellow", mec="black", ls="none",
                label="epicentre")  # fmt: skip


def plot_sites(ds: xr.Dataset) -> Figure:
    """A map on sites: one scatter panel per model, coloured by P (0-1), epicentre marked."""
    names = model_variables(ds)
    if not names:
        raise ValueError("the site map has no probability variable (p_liquefaction...)")
    fig = map_figure(len(names), width=4.6)
    axes = np.atleast_1d(fig.subplots(1, len(names), sharex=True, sharey=True))
    lon, lat = ds["lon"].values, ds["lat"].values
    for ax, name in zip(axes, names, strict=True):
        p = np.asarray(ds[name].values, dtype=float)
        ax.set_facecolor("0.95")
        sc = ax.scatter(lon, lat, c=p, vmin=0.0, vmax=1.0, cmap="viridis", s=18, ec="0.3",
                        lw=0.3, plotnonfinite=True)  # fmt: skip
        _decorate_points(ax, ds, float(np.mean(lat)))
        ax.set_title(_model(ds, name), fontsize=9)
    fig.colorbar(sc, ax=list(axes), label="P(liquefaction)", shrink=0.85)
    axes[0].legend(loc="lower left", fontsize=7)
    return fig


def plot_models(ds: xr.Dataset) -> Figure:
    """A grid map: one panel per model (P on 0-1), with buoyancy's liquefiable contour where
    the map has it."""
    names = model_variables(ds)
    if not names:
        raise ValueError("the map has no probability variable (p_liquefaction...)")
    fig = map_figure(len(names), width=5.0)
    axes = np.atleast_1d(fig.subplots(1, len(names), sharex=True, sharey=True))
    for ax, name in zip(axes, names, strict=True):
        map_panel(fig, ax, ds, name, "viridis", vmin=0.0, vmax=1.0)
        ax.set_title(_model(ds, name), fontsize=9)
    axes[0].legend(loc="lower left", fontsize=7)
    return fig


def plot_probability_vs_distance(
    maps: dict[str, xr.Dataset], *, log: bool = True, extra: dict | None = None
) -> Figure:
    """P against epicentral distance [km] per model: ``maps`` is ``{panel title: map}``
    (grid or sites), one panel each; ``extra`` adds ``{label: (distance, P)}`` series to the
    last panel (e.g. a published probability grid). Grid maps show the median and the 10-90 %
    band of P in distance bins; site maps every site."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.6 * len(maps), 4.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(maps)))
    for ax, (title, ds) in zip(axes, maps.items(), strict=True):
        d = np.asarray(ds["epicentral_distance"].values, dtype=float)
        if d.ndim == 1 and d.size != ds["lon"].size * ds["lat"].size and "site" not in ds.dims:
            d = np.broadcast_to(d, ds["p_liquefaction"].shape)
        series = {
            _model(ds, n): np.asarray(ds[n].values, dtype=float) for n in model_variables(ds)
        }
        if ax is axes[-1] and extra:
            series.update({k: v for k, v in extra.items()})
        for label, p in series.items():
            if isinstance(p, tuple):
                dist, p = (np.asarray(a, dtype=float).ravel() for a in p)
            else:
                dist, p = np.broadcast_to(d, p.shape).ravel(), p.ravel()
            ok = np.isfinite(dist) & np.isfinite(p)
            if "site" in ds.dims and not (ax is axes[-1] and extra and label in extra):
                ax.plot(dist[ok], p[ok], "o", ms=3.5, label=label)
                continue
            edges = np.linspace(0.0, float(np.nanmax(dist[ok])) if ok.any() else 1.0, 25)
            mid, med, lo, hi = [], [], [], []
            for a, b in itertools.pairwise(edges):
                sel = ok & (dist >= a) & (dist < b)
                if sel.sum() >= 3:
                    mid.append(0.5 * (a + b))
                    q = np.quantile(p[sel], [0.1, 0.5, 0.9])
                    lo.append(q[0])
                    med.append(q[1])
                    hi.append(q[2])
            (line,) = ax.plot(mid, med, label=label)
            ax.fill_between(mid, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        ax.set_xlabel("epicentral distance [km]")
        ax.set_ylabel("P(liquefaction)")
        if log:
            ax.set_yscale("log")
            ax.set_ylim(1e-4, 1.2)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig
