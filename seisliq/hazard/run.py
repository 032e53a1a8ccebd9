"""One hazard request, from sources and sites to rates, fractiles and disaggregation.

:func:`run_hazard` is what ``seisliq hazard`` calls: it reads the source model (an NRML file,
or the embedded smoothed-seismicity model near the sites), builds the sites (a grid of land
cells with a soil preset, or a CSV site list), integrates the rate in tiles of sites
(:func:`seisliq.hazard.integrate.integrate`; each finished tile checkpointed when an output is
given, so a killed run resumes), and combines the logic tree (:mod:`seisliq.hazard.epistemic`).
Tiles run one after the other, or on a ``dask.distributed`` client at most ``window`` at a
time (memory: a tile's contexts, about ``block`` pairs, per worker).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .epistemic import DEFAULT_QUANTILES, realizations, statistics
from .integrate import HazardSettings, integrate, integration_distances, split_sources
from .sites import Sites
from .sources import SourceModel, embedded_model, read_nrml

__all__ = [
    "DEFAULT_BBOX",
    "DEFAULT_RES",
    "HazardRequest",
    "HazardResult",
    "build_model",
    "build_sites",
    "run_hazard",
]

#: The default run's box (W, S, E, N) [degrees]: central Honshu around the 1964 Niigata
#: earthquake of the default map (seisliq/data/default_scenario.toml).
DEFAULT_BBOX = (137.0, 36.0, 141.0, 40.0)
#: The default run's cell size [degrees].
DEFAULT_RES = 0.2
#: Sites per tile of a run.
DEFAULT_TILE_SITES = 4096
#: A run estimated to take longer than this says so before it starts [s].
LONG_RUN_SECONDS = 600.0


@dataclass(frozen=True)
class HazardRequest:
    """Everything a hazard run needs (the CLI builds one).

    Attributes
    ----------
    source_model : path or None   NRML file; None: the embedded model within the
                                  integration distance of the sites
    rupture_mesh_spacing, width_of_mfd_bin, area_source_discretization : NRML discretisation
    sites : path or None          CSV site list (see :mod:`seisliq.hazard.sites`)
    bbox, res                     grid of cells [degrees] when no site list is given
    soil : str                    soil preset of a grid (and of missing CSV soil columns)
    water_table_depth, layer_depth : float or None  override the preset's L, H [m]
    water_table_depth_sd, layer_depth_sd : float    their standard deviations [m]
    vs30 : float or None          Vs30 of a grid [m s-1]
    land_mask : bool              grid cells at sea are not computed
    settings : HazardSettings
    quantiles : tuple             fractiles of the logic tree
    disagg : "max", "all", sequence of int or None  disaggregation sites: the site of
                                  largest rate, every site (lists up to 1000 sites), indices
    tile_sites : int              sites per tile
    memory : int or None          memory budget [bytes] (default: half the RAM, at most 4 GiB,
                                  :func:`seisliq.grids.budget.default_budget`): site lists,
                                  grids and NRML models estimated past it are refused before
                                  they are built (:mod:`seisliq.hazard.budget`)
    """

    source_model: str | None = None
    rupture_mesh_spacing: float = 5.0
    width_of_mfd_bin: float = 0.1
    area_source_discretization: float | None = 10.0
    sites: str | None = None
    bbox: tuple | None = None
    res: float | None = None
    soil: str | None = None
    water_table_depth: float | None = None
    layer_depth: float | None = None
    water_table_depth_sd: float = 0.0
    layer_depth_sd: float = 0.0
    vs30: float | None = None
    land_mask: bool = True
    settings: HazardSettings = field(default_factory=HazardSettings)
    quantiles: tuple = DEFAULT_QUANTILES
    disagg: object = "max"
    tile_sites: int = DEFAULT_TILE_SITES
    memory: int | None = None

    def key(self) -> dict:
        """What makes two runs the same (the checkpoint's identity; the memory budget does
        not change a result)."""
        d = dataclasses.asdict(self)
        d.pop("memory")
        d["settings"] = {
            k: v for k, v in dataclasses.asdict(self.settings).items() if k != "extra"
        }
        for name in ("source_model", "sites"):
            p = getattr(self, name)
            if p is not None and Path(p).is_file():
                st = Path(p).stat()
                d[name + "_stamp"] = (str(Path(p).resolve()), st.st_size, st.st_mtime_ns)
        from .. import __version__

        d["version"] = __version__
        return d


@dataclass
class HazardResult:
    """The products of a run (see :mod:`seisliq.hazard.output` for their meaning)."""

    sites: Sites
    settings: HazardSettings
    rate: np.ndarray
    return_period: np.ndarray
    p_t: np.ndarray
    quantiles: tuple
    rate_fractiles: np.ndarray
    p_t_fractiles: np.ndarray
    far_field_share: np.ndarray
    mean_magnitude: np.ndarray
    mean_distance: np.ndarray
    curve: np.ndarray
    flags: np.ndarray
    disagg: np.ndarray
    disagg_sites: np.ndarray
    distance_measure: str
    attrs: dict
    stats: dict
    realizations: tuple = ()

    def to_dataset(self):
        from .output import hazard_dataset

        return hazard_dataset(self)


def build_sites(req: HazardRequest) -> Sites:
    """The request's sites (a CSV list, or the grid's cells)."""
    if req.sites is not None:
        if req.bbox is not None or req.res is not None:
            raise ValueError("give a site list or --bbox/--res, not both")
        sites = Sites.from_csv(req.sites, soil=req.soil, memory=req.memory)
        return sites
    from ..grids.budget import default_budget, format_bytes
    from ..maps.geo import Grid
    from .budget import BASE_BYTES, SITE_BYTES

    bbox = DEFAULT_BBOX if req.bbox is None else req.bbox
    res = DEFAULT_RES if req.res is None else req.res
    grid = Grid.from_bbox(*bbox, res)
    if grid.size > 4_000_000:
        raise ValueError(
            f"--bbox/--res: {grid.size} cells; at most 4e6 per run (split the box or coarsen "
            "--res)"
        )
    budget = default_budget() if req.memory is None else int(req.memory)
    need = BASE_BYTES + SITE_BYTES * grid.size
    if need > budget:
        raise ValueError(
            f"--bbox/--res: {grid.size:,} sites need about {format_bytes(need)} of memory, "
            f"more than the budget of {format_bytes(budget)}: split the box, coarsen --res "
            "or give a larger --memory"
        )
    return Sites.from_grid(
        grid,
        req.soil or "clay",
        water_table_depth=req.water_table_depth,
        layer_depth=req.layer_depth,
        vs30=req.vs30,
        land_mask=req.land_mask,
        water_table_depth_sd=req.water_table_depth_sd,
        layer_depth_sd=req.layer_depth_sd,
    )


def build_model(req: HazardRequest, sites: Sites) -> SourceModel:
    """The request's source model (the embedded one restricted to the sites' reach)."""
    if req.source_model is not None:
        from .budget import Budget

        n = int(np.count_nonzero(sites.computed)) or len(sites)
        return read_nrml(
            req.source_model,
            rupture_mesh_spacing=req.rupture_mesh_spacing,
            width_of_mfd_bin=req.width_of_mfd_bin,
            area_source_discretization=req.area_source_discretization,
            budget=Budget(req.memory, n, req.tile_sites, req.settings.block),
        )
    lon = sites.lon[sites.computed] if sites.computed.any() else sites.lon
    lat = sites.lat[sites.computed] if sites.computed.any() else sites.lat
    bbox = (float(lon.min()), float(lat.min()), float(lon.max()), float(lat.max()))
    return embedded_model(
        bbox, margin_km=req.settings.max_distance, width_of_mfd_bin=req.width_of_mfd_bin
    )


def _disagg_indices(spec, n: int) -> list[int] | str:
    if spec is None:
        return []
    if isinstance(spec, str):
        if spec == "all":
            if n > 1000:
                raise ValueError(f"disagg 'all': {n} sites; at most 1000 (give indices)")
            return list(range(n))
        if spec == "max":
            return "max"
        raise ValueError(f"disagg must be 'max', 'all', None or site indices, got {spec!r}")
    out = [int(i) for i in spec]
    if any(i < 0 or i >= n for i in out):
        raise ValueError(f"disagg: site indices must be in 0..{n - 1}, got {out}")
    return out


def _tile_arrays(sums, keys) -> dict:
    out = {f"rate_{i}": sums.rates[k] for i, k in enumerate(keys)}
    out.update(
        curve=sums.curve,
        far=sums.far,
        mag_sum=sums.mag_sum,
        dist_sum=sums.dist_sum,
        disagg=sums.disagg,
        disagg_sites=sums.disagg_sites,
        bad=sums.bad_pairs,
        pairs=np.array([sums.stats["pairs"]]),
        ruptures=np.array([sums.stats["ruptures"]]),
        seconds=np.array([sums.stats["seconds"]]),
    )
    return out


def run_hazard(
    req: HazardRequest,
    *,
    checkpoint_for: str | os.PathLike | None = None,
    client=None,
    window: int = 4,
    progress=None,
    notice=None,
) -> HazardResult:
    """Run a hazard request (module docstring).

    Parameters
    ----------
    req : HazardRequest
    checkpoint_for : path, optional   the output file: finished tiles are kept in
                                      ``<path>.partial/`` and reused by a rerun
    client : dask.distributed.Client, optional  compute tiles on its workers
    window : int                      tiles in flight on the client
    progress : callable, optional     called with (tiles done, tiles) after each tile
    notice : callable, optional       called with a sentence when the run is estimated to
                                      take longer than :data:`LONG_RUN_SECONDS`
    """
    from .integrate import resolve_gmms, site_thresholds

    t0 = time.perf_counter()
    settings = req.settings
    sites = build_sites(req)
    model = build_model(req, sites)
    est = model.estimate
    if notice is not None and est is not None and est.seconds > LONG_RUN_SECONDS:
        notice(
            f"{est.ruptures:,} ruptures on {est.sites:,} sites: up to about "
            f"{est.seconds / 60:.3g} min (before the integration distance cuts pairs; a "
            "coarser --rupture-mesh-spacing or --area-source-discretization is faster)"
        )
    if settings.route == "gmm":
        gmms = resolve_gmms(settings, model)
        from .integrate import check_magnitudes

        check_magnitudes(model, gmms)
    thr = site_thresholds(sites, settings)
    soil_ok = np.isfinite(thr.ln_ref)
    flags = np.where(~sites.computed, 6, np.where(soil_ok, 0, 3)).astype(np.int8)
    computed = sites.computed & soil_ok
    sites_c = dataclasses.replace(sites, computed=computed) if not np.all(
        computed == sites.computed
    ) else sites  # fmt: skip
    n = len(sites)
    idx = np.flatnonzero(computed)
    split = split_sources(model)
    distances = integration_distances(model, sites_c.take(idx) if idx.size else sites_c,
                                      settings, split=split)  # fmt: skip
    disagg_spec = _disagg_indices(req.disagg, n)
    tiles = [idx[i : i + req.tile_sites] for i in range(0, idx.size, req.tile_sites)]
    ckpt = None
    if checkpoint_for is not None:
        from .output import Checkpoint

        ckpt = Checkpoint(checkpoint_for, req.key())
    fixed_disagg = [] if disagg_spec == "max" else list(disagg_spec)
    results: dict[int, dict] = {}
    keys: list = []
    gmm_weights = None
    todo = []
    for t in range(len(tiles)):
        arrays = ckpt.load(t) if ckpt is not None else None
        if arrays is not None:
            results[t] = arrays
        else:
            todo.append(t)
    loaded = len(results)

    def compute(t: int) -> tuple[int, dict, object]:
        tile = tiles[t]
        if disagg_spec == "max":  # the tile's rates, then the largest one's site disaggregated
            local = []
        else:
            members = set(tile.tolist())
            local = [int(np.searchsorted(tile, i)) for i in fixed_disagg if i in members]
        sums = integrate(model, sites_c.take(tile), settings, disagg_sites=local,
                         distances=distances)  # fmt: skip
        if disagg_spec == "max":
            # a second pass over that one site: its pairs are the same as in the tile's run
            # (contexts are per site), and it costs 1/len(tile) of disaggregating them all
            best = int(np.argmax(sums.mean_rate()))
            one = integrate(model, sites_c.take(tile[best : best + 1]), settings,
                            disagg_sites=[0], distances=distances)  # fmt: skip
            sums.disagg = one.disagg
            sums.disagg_sites = np.array([best], dtype=np.int64)
        ks = sorted(sums.rates)
        return t, _tile_arrays(sums, ks), (ks, sums.gmm_weights, sums.branch_weights)

    meta = None
    if client is None:
        for t in todo:
            t_, arrays, meta = compute(t)
            results[t_] = arrays
            if ckpt is not None:
                ckpt.save(t_, arrays)
            if progress is not None:
                progress(len(results), len(tiles))
    else:
        from distributed import as_completed

        pending = []
        it = iter(todo)
        for t in it:
            pending.append(client.submit(compute, t, pure=False))
            if len(pending) >= window:
                break
        ac = as_completed(pending)
        for fut in ac:
            t_, arrays, meta = fut.result()
            results[t_] = arrays
            if ckpt is not None:
                ckpt.save(t_, arrays)
            if progress is not None:
                progress(len(results), len(tiles))
            nxt = next(it, None)
            if nxt is not None:
                ac.add(client.submit(compute, nxt, pure=False))
    if meta is None:  # every tile came from the checkpoint (or there is none)
        gm = resolve_gmms(settings, model) if settings.route == "gmm" else {
            t: {"paper": 1.0} for t in model.trts
        }  # fmt: skip
        keys = sorted((trt, g) for trt in gm for g in gm[trt])
        gmm_weights = gm
        branch_w = thr.w_branch
    else:
        keys, gmm_weights, branch_w = meta
    nb = thr.ln_branch.size
    rates = {k: np.zeros((n, nb)) for k in keys}
    curve = np.zeros((n, len(settings.curve_levels)))
    far = np.zeros(n)
    mag_sum = np.zeros(n)
    dist_sum = np.zeros(n)
    bad = np.zeros(n)
    pairs = ruptures = 0
    seconds = 0.0
    disagg_parts = []
    for t, tile in enumerate(tiles):
        a = results[t]
        for i, k in enumerate(keys):
            rates[k][tile] = a[f"rate_{i}"]
        curve[tile] = a["curve"]
        far[tile] = a["far"]
        mag_sum[tile] = a["mag_sum"]
        dist_sum[tile] = a["dist_sum"]
        bad[tile] = a["bad"]
        pairs += int(a["pairs"][0])
        ruptures = max(ruptures, int(a["ruptures"][0]))
        seconds += float(a["seconds"][0])
        if a["disagg_sites"].size:
            disagg_parts.append((tile[a["disagg_sites"]], a["disagg"]))
    values, weights, labels = realizations(rates, gmm_weights, np.asarray(branch_w))
    st = statistics(values, weights, settings.investigation_time, req.quantiles)
    rate = st["rate"]
    if disagg_spec == "max" and disagg_parts:  # the largest of the tiles' largest
        k = int(np.argmax([rate[p[0][0]] for p in disagg_parts]))
        disagg_parts = [disagg_parts[k]]
    if disagg_parts:
        d_sites = np.concatenate([p[0] for p in disagg_parts]).astype(np.int64)
        d_arr = np.concatenate([p[1] for p in disagg_parts], axis=0)
        order = np.argsort(d_sites)
        d_sites, d_arr = d_sites[order], d_arr[order]
    else:
        shape = (0, len(settings.mag_edges) + 1, len(settings.dist_edges_km) + 1,
                 len(settings.eps_edges) + 1)  # fmt: skip
        d_sites, d_arr = np.zeros(0, dtype=np.int64), np.zeros(shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        rp = np.where(rate > 0, 1.0 / rate, np.inf)
        # far <= rate term by term; the ratio is clipped at 1 against the last ulp
        share = np.where(rate > 0, np.minimum(far / rate, 1.0), np.nan)
        mmean = np.where(rate > 0, mag_sum / rate, np.nan)
        dmean = np.where(rate > 0, dist_sum / rate, np.nan)
    frac = st["rate_fractiles"]
    p_frac = -np.expm1(-frac * settings.investigation_time)
    out_nan = ~computed
    for a in (rate, rp, st["p_t"], share, mmean, dmean):
        a[out_nan] = np.nan
    frac[out_nan] = np.nan
    p_frac[out_nan] = np.nan
    curve[out_nan] = np.nan
    seconds_total = time.perf_counter() - t0
    stats = {
        "tiles": len(tiles),
        "tiles_from_checkpoint": loaded,
        "sites_computed": int(idx.size),
        "ruptures": ruptures,
        "pairs": pairs,
        "seconds_integral": seconds,
        "seconds": seconds_total,
        "bad_pairs": int(bad.sum()),
        "realizations": len(labels),
    }
    if ckpt is not None:
        stats["checkpoint"] = str(ckpt.folder)
    attrs = {
        **model.attrs,
        **sites.attrs,
        **settings.attrs(),
        "ground_motion_models": "; ".join(
            f"{trt}: " + ", ".join(f"{g} ({w:g})" for g, w in gw.items())
            for trt, gw in gmm_weights.items()
        ),
        "mu_distribution": f"lognormal, median = site mu, sigma_ln = {settings.mu_sigma_ln:g}"
        f", {thr.ln_branch.size} quantile branches",
        "logic_tree_realizations": len(labels),
        "integration_distances_km": "; ".join(
            f"{trt}: " + ", ".join(f"M{m:.2f}:{d:.0f}" for m, d in pairs_[1:-1:4])
            for trt, pairs_ in distances.items()
        ),
    }
    if settings.route == "paper":
        from ..groundmotion.paper import IMPLIED_RESIDUALS

        bias, sigma = IMPLIED_RESIDUALS[settings.frequency_law]
        attrs["paper_route"] = (
            f"eq 8 with frequency law {settings.frequency_law}, sigma_ln Gamma = {sigma:g} "
            f"(records), bias {'kept' if settings.paper_bias == 'keep' else 'removed'} "
            f"(log10 {bias:+.2f})"
        )
    attrs["threshold"] = settings.threshold
    attrs["frequency_law"] = settings.frequency_law
    if bad.sum():
        attrs["note_bad_pairs"] = (
            f"{int(bad.sum())} rupture-site pairs had a non-finite shaking and were skipped"
        )
    if math.isfinite(seconds_total):
        attrs["run_seconds"] = round(seconds_total, 2)
    return HazardResult(
        sites=sites,
        settings=settings,
        rate=rate,
        return_period=rp,
        p_t=st["p_t"],
        quantiles=tuple(req.quantiles),
        rate_fractiles=frac,
        p_t_fractiles=p_frac,
        far_field_share=share,
        mean_magnitude=mmean,
        mean_distance=dmean,
        curve=curve,
        flags=flags,
        disagg=d_arr,
        disagg_sites=d_sites,
        distance_measure="rupture distance Rrup"
        if settings.route == "gmm"
        else "hypocentral distance (eq 6)",
        attrs=attrs,
        stats=stats,
        realizations=(values, weights, labels),
    )
