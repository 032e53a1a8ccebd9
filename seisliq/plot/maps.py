"""Figures of hazard maps: a map with its epicentre, colour bar and liquefiable contour, and two
maps side by side (e.g. ours against the USGS Zhu et al. 2017 probability).

Plain lon/lat axes (aspect 1/cos(latitude)). Coastlines are the land/sea boundary of the offline
land mask (:mod:`seisliq.maps.land`: the map's ``land`` variable, or the mask computed on the
map's grid): cartopy's coastlines need a Natural Earth download at run time, which a fresh or
offline machine cannot do.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from seisliq._io import savefig_atomic
from seisliq.fields.land import land_mask
from seisliq.grids.geo import Grid

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = [
    "decorate_map",
    "map_figure",
    "plot_comparison",
    "plot_map",
    "plot_routes",
    "save_figure",
]

_DEFAULT_VARIABLE = (
    "p_liquefaction",
    "magnitude_margin",
    "gamma_ratio",
    "gamma_implied",
    "gamma",
    "liquefiable",
    "domain_flag",
)


def map_figure(ncols: int = 1, width: float = 6.4) -> Figure:
    """An empty figure for ``ncols`` map panels side by side."""
    from matplotlib.figure import Figure  # optional heavy dependency: only when plotting

    return Figure(figsize=(width * ncols, 5.2), layout="constrained")


def _label(da) -> str:
    units = da.attrs.get("units", "")
    name = da.attrs.get("long_name", da.name)
    return f"{name} [{units}]" if units and units != "1" else str(name)


def _coastline(ax, ds) -> None:
    """The land/sea boundary of the offline land mask on the map's grid."""
    if "land" in ds:
        land = np.asarray(ds["land"].values, dtype=float)
    else:
        if ds["lon"].size < 2 or ds["lat"].size < 2:
            return
        land = land_mask(Grid(ds["lon"].values, ds["lat"].values)).astype(float)
    if 0 < land.sum() < land.size:
        ax.contour(ds["lon"].values, ds["lat"].values, land, levels=[0.5], colors="0.3",
                   linewidths=0.6)  # fmt: skip
        ax.plot([], [], color="0.3", lw=0.6, label="coastline (GLOBE land mask)")


def decorate_map(ax, ds, lat0: float) -> None:
    """Coastline, axis labels, the aspect of latitude ``lat0`` and the epicentre of a map."""
    _coastline(ax, ds)
    ax.set_xlabel("longitude [degrees east]")
    ax.set_ylabel("latitude [degrees north]")
    ax.set_aspect(1.0 / max(np.cos(np.radians(lat0)), 0.05))
    lon, lat = ds.attrs.get("event_longitude"), ds.attrs.get("event_latitude")
    if lon is not None and lat is not None:
        ax.plot(
            [lon],
            [lat],
            marker="*",
            ms=16,
            mfc="yellow",
            mec="black",
            ls="none",
            label="epicentre",
        )


def map_panel(fig, ax, ds, variable, cmap, vmin=None, vmax=None, norm=None) -> None:
    da = ds[variable]
    ax.set_facecolor("0.85")  # cells not evaluated (NaN: beyond reach, no data) show grey
    lat = ds["lat"].values
    mesh = ax.pcolormesh(
        ds["lon"].values,
        lat,
        np.asarray(da.values, dtype=float),
        shading="nearest",
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        norm=norm,
    )
    fig.colorbar(mesh, ax=ax, label=_label(da), shrink=0.85)
    if "liquefiable" in ds:
        liq = (np.asarray(ds["liquefiable"].values) == 1).astype(float)
        if 0 < liq.sum() < liq.size:
            ax.contour(ds["lon"].values, lat, liq, levels=[0.5], colors="black", linewidths=1.2)
            ax.plot([], [], color="black", lw=1.2, label="liquefiable (contour)")
    if np.isnan(np.asarray(da.values, dtype=float)).any():
        ax.fill([], [], color="0.85", label="not evaluated (beyond reach) / no data")
    decorate_map(ax, ds, float(np.mean(lat)))


def plot_map(ds: xr.Dataset, variable: str | None = None, *, cmap: str = "RdBu_r") -> Figure:
    """A map of ``variable`` (default: the margin, Mw − Mw_limit or Γ/Γ_L) with the epicentre,
    a colour bar and the contour of the liquefiable cells. Returns a matplotlib Figure."""
    if variable is None:
        variable = next(v for v in _DEFAULT_VARIABLE if v in ds)
    if variable not in ds:
        raise ValueError(f"variable {variable!r} is not in the map; choose from {list(ds)}")
    fig = map_figure()
    ax = fig.add_subplot()
    values = np.asarray(ds[variable].values, dtype=float)
    finite = values[np.isfinite(values)]
    kwargs = {}
    if variable == "magnitude_margin" and finite.size:
        span = float(np.max(np.abs(finite)))
        kwargs = {"vmin": -span, "vmax": span}
    elif variable == "gamma_ratio" and finite.size:
        from matplotlib.colors import TwoSlopeNorm

        kwargs = {
            "norm": TwoSlopeNorm(
                1.0, vmin=min(float(finite.min()), 0.99), vmax=max(float(finite.max()), 1.01)
            )
        }
    map_panel(fig, ax, ds, variable, cmap, **kwargs)
    ax.set_title(ds.attrs.get("title", ""), fontsize=10)
    ax.legend(loc="lower left", fontsize=8)
    return fig


def plot_comparison(
    ds: xr.Dataset,
    other: tuple,
    *,
    variable: str | None = None,
    other_title: str = "",
    other_label: str = "",
    cmap_other: str = "viridis",
) -> Figure:
    """Two maps side by side: ``ds`` (with its liquefiable contour) and ``other``, a
    (lon, lat, values) field such as the Zhu et al. (2017) probability, with our contour drawn
    over it too. Returns a matplotlib Figure."""
    if variable is None:
        variable = next(v for v in _DEFAULT_VARIABLE if v in ds)
    lon, lat, values = other
    fig = map_figure(2, width=6.0)
    ax1, ax2 = fig.subplots(1, 2, sharex=True, sharey=True)
    from matplotlib.colors import TwoSlopeNorm

    v = np.asarray(ds[variable].values, dtype=float)
    finite = v[np.isfinite(v)]
    norm = None
    if variable == "gamma_ratio" and finite.size:
        norm = TwoSlopeNorm(
            1.0, vmin=min(float(finite.min()), 0.99), vmax=max(float(finite.max()), 1.01)
        )
    map_panel(fig, ax1, ds, variable, "RdBu_r", norm=norm)
    ax1.set_title(ds.attrs.get("title", ""), fontsize=9)
    ax1.legend(loc="lower left", fontsize=7)
    mesh = ax2.pcolormesh(lon, lat, values, shading="nearest", cmap=cmap_other)
    fig.colorbar(mesh, ax=ax2, label=other_label, shrink=0.85)
    if "liquefiable" in ds:
        liq = (np.asarray(ds["liquefiable"].values) == 1).astype(float)
        if 0 < liq.sum() < liq.size:
            ax2.contour(
                ds["lon"].values, ds["lat"].values, liq, levels=[0.5], colors="red", linewidths=1.0
            )
            ax2.plot([], [], color="red", lw=1.0, label="buoyancy model: liquefiable")
    decorate_map(ax2, ds, float(np.mean(lat)))
    ax2.set_title(other_title, fontsize=9)
    ax2.legend(loc="lower left", fontsize=7)
    return fig


def plot_routes(maps: dict, variable: str = "p_liquefaction") -> Figure:
    """Maps of one event through several shaking routes side by side (``{title: Dataset}``),
    on one colour scale. Returns a matplotlib Figure."""
    fig = map_figure(len(maps), width=5.2)
    axes = np.atleast_1d(fig.subplots(1, len(maps), sharex=True, sharey=True))
    for ax, (title, ds) in zip(axes, maps.items(), strict=True):
        map_panel(fig, ax, ds, variable, "viridis", vmin=0.0, vmax=1.0)
        ax.set_title(title, fontsize=9)
    axes[0].legend(loc="lower left", fontsize=7)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save ``fig`` atomically (a temporary file in the same folder, then ``os.replace``)."""
    return savefig_atomic(fig, Path(path).resolve(), dpi=dpi)


# renamed public (issue 23); kept for seisliq.plot.hazard until it imports the new names
_figure = map_figure
_decorate = decorate_map
