"""Summaries of map products: the extent to map for an event, the footprint of a written map,
and the agreement of a liquefiable footprint with another hazard map."""

from __future__ import annotations

import os

import numpy as np
import xarray as xr

from ..events import Event
from ..geo import EARTH_RADIUS_KM
from ..grids.geo import Grid

__all__ = ["auto_bbox", "compare_footprints", "summarize"]

#: Margin added around the event's reach when no bbox is given [-] (fraction of the reach).
BBOX_MARGIN = 0.15
#: Smallest half-width of an automatic bbox [degrees].
MIN_HALF_WIDTH_DEG = 0.5


def auto_bbox(event: Event, reach: float) -> tuple[float, float, float, float]:
    """(west, south, east, north) [degrees] covering ``reach`` km around the epicentre plus
    15 %; a 0.5-degree half-width when the event liquefies nothing (NaN reach)."""
    if np.isfinite(reach):
        half_lat = max(np.degrees(reach * (1 + BBOX_MARGIN) / EARTH_RADIUS_KM), MIN_HALF_WIDTH_DEG)
    else:
        half_lat = MIN_HALF_WIDTH_DEG
    half_lat = min(half_lat, 89.0)
    coslat = max(np.cos(np.radians(min(abs(event.latitude) + half_lat, 89.0))), 0.01)
    half_lon = min(half_lat / coslat, 179.0)
    south, north = max(event.latitude - half_lat, -90.0), min(event.latitude + half_lat, 90.0)
    return (event.longitude - half_lon, south, event.longitude + half_lon, north)


def _summarize_sites(ds: xr.Dataset) -> str:
    """A map on sites: per model, the mean P and the sites with P >= the map's p_cut."""
    n = ds.sizes["site"]
    cut = float(ds.attrs.get("p_cut", 0.5))
    lines = [f"{ds.attrs.get('title', '')}\n  {n} sites"]
    for name in ds.data_vars:
        if not str(name).startswith("p_liquefaction"):
            continue
        p = np.asarray(ds[name].values, dtype=np.float64)
        known = np.isfinite(p)
        mean = float(p[known].mean()) if known.any() else float("nan")
        model = ds[name].attrs.get("liquefaction_model", "buoyancy")
        lines.append(
            f"  {model}: mean P {mean:.3g} over {int(known.sum())} sites, "
            f"P >= {cut:g} at {int((p[known] >= cut).sum())}"
        )
    return "\n".join(lines)


#: Rows of a written map read at a time by :func:`summarize` (memory stays bounded by a band).
SUMMARY_ROWS = 256


def summarize(path: str | os.PathLike) -> str:
    """Lines describing a written map: grid, liquefiable cells and area, farthest distance.

    The file is read a band of :data:`SUMMARY_ROWS` rows at a time, so a map larger than
    memory is summarized in bounded memory.
    """
    with xr.open_dataset(path) as ds:
        if "site" in ds.dims:
            return _summarize_sites(ds)
        grid = Grid(ds["lon"].values, ds["lat"].values)
        title = ds.attrs.get("title", "")
        head = f"{title}\n  grid {grid.shape[0]} x {grid.shape[1]} cells"
        if "liquefiable" not in ds:  # a selection of variables without the flag
            names = [v for v in ds.data_vars if ds[v].dims == ("lat", "lon")]
            return f"{head}; variables: {', '.join(names)}"
        row_area = grid.cell_area_km2()[:, 0]
        has_distance = "epicentral_distance" in ds
        cells, area, far = 0, 0.0, -np.inf
        for i0 in range(0, grid.shape[0], SUMMARY_ROWS):
            band = slice(i0, i0 + SUMMARY_ROWS)
            liq = np.asarray(ds["liquefiable"][band].values) == 1
            per_row = liq.sum(axis=1)
            cells += int(per_row.sum())
            area += float(per_row @ row_area[band])
            if has_distance and per_row.any():
                dist = np.asarray(ds["epicentral_distance"][band].values)
                far = max(far, float(np.max(dist[liq])))
        line = f"{head}; liquefiable: {cells} cells, {area:.4g} km2"
        if has_distance:
            line += f", farthest {far:.4g} km from the epicentre" if cells else ", farthest: none"
    return line


def _ranks(x):
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(x.size)
    ranks[order] = np.arange(x.size)
    # average ranks of ties
    _, inv, counts = np.unique(x, return_inverse=True, return_counts=True)
    sums = np.bincount(inv, weights=ranks)
    return (sums / counts)[inv]


def compare_footprints(
    ds: xr.Dataset, other: tuple, threshold: float, score: str = "gamma_ratio"
) -> dict[str, float]:
    """Agreement of the map's liquefiable cells with another map ``other`` = (lon, lat, values)
    on the same grid, thresholded at ``threshold`` (e.g. a probability of liquefaction).

    Returns counts over the cells where both are defined, the overlap (Jaccard index), the
    share of the other map's footprint that we cover (recall) and of ours that it covers
    (precision), and Pearson and Spearman correlations between ``score`` and the other values.
    """
    _lon, _lat, values = other
    if values.shape != ds["liquefiable"].shape:
        raise ValueError(f"other map shape {values.shape} differs from {ds['liquefiable'].shape}")
    ours = np.asarray(ds["liquefiable"].values)
    s = np.asarray(ds[score].values, dtype=float)
    valid = (ours >= 0) & np.isfinite(values) & np.isfinite(s)
    a = ours[valid] == 1
    b = values[valid] >= threshold
    both, either = int(np.sum(a & b)), int(np.sum(a | b))
    x, y = s[valid], values[valid]
    pearson = float(np.corrcoef(x, y)[0, 1]) if x.size > 2 else float("nan")
    spearman = float(np.corrcoef(_ranks(x), _ranks(y))[0, 1]) if x.size > 2 else float("nan")
    return {
        "cells": int(valid.sum()),
        "ours": int(a.sum()),
        "theirs": int(b.sum()),
        "both": both,
        "ours_only": int(np.sum(a & ~b)),
        "theirs_only": int(np.sum(~a & b)),
        "jaccard": both / either if either else float("nan"),
        "recall": both / int(b.sum()) if b.any() else float("nan"),
        "precision": both / int(a.sum()) if a.any() else float("nan"),
        "pearson": pearson,
        "spearman": spearman,
    }
