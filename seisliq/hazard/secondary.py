r"""Classical hazard of any liquefaction model: annual rates and exceedance curves of P(liq).

For every model of :data:`seisliq.liquefaction.MODELS` (buoyancy and OpenQuake's geospatial
and HAZUS models, computed by OpenQuake's own functions), on the ruptures, contexts and
ground-motion models of the buoyancy hazard (:mod:`seisliq.hazard.integrate`):

.. math:: \lambda_s = \sum_r \nu_r \int P(\mathrm{liq} \mid \mathrm{IM}, s)\,
          f(\mathrm{IM} \mid r, s)\, d\mathrm{IM}, \qquad
          \lambda_s(p) = \sum_r \nu_r\, P\big(P(\mathrm{liq} \mid \mathrm{IM}, s) > p
          \mid r\big), \qquad p_T = 1 - e^{-\lambda T}

λ is the annual rate of liquefaction at the site (each occurrence of rupture r liquefies the
site with probability P, independently: the liquefying occurrences are Poisson with rate ν P);
λ(p) is the exceedance curve of the model's probability, the classical counterpart of the
engine's event-based ``hcurve-<Model>_LiqProb`` (the rate of events whose LiqProb exceeds p).
The shaking f(IM | r, s) is the GMM's lognormal, truncated at ±t σ
(``HazardSettings.truncation_level``; t = 0: the medians, as the engine's Cali job; None:
untruncated, ±8 σ): ``shaking_sigma="integrate"`` (default: what the engine's event-based
calculator does, a model applied to each sampled field) integrates it by
:func:`seisliq.liquefaction.probability_given_shaking`; ``"median"`` takes the median shaking
(how the geospatial models were fitted). PGA and PGV share one ε (ρ = 1, as
``probability_given_shaking``). ``minimum_intensity_g`` is the engine's ``minimum_intensity``
of PGA: shaking below it counts as none (the engine sets such a field to 0 before the secondary
perils see it).

The exceedance curve uses that every model's P(liq | IM) is non-decreasing in the shaking at a
fixed magnitude: P(P_liq > p | r) = S_t(z*) with z* the ε where P crosses p, found by
bisection (on 16 panels of z, then 32 halvings: z* to 2e-10); a model that decreases with ε
is refused. A non-Poisson rupture (occurrence probabilities p_k of k occurrences in T) counts
-ln(Σ_k p_k (1 - P)^k) / T.

Several models in one pass: the contexts and the ground-motion models are computed once per
block of rupture-site pairs and every model is evaluated on them. Each realization of the GMM
logic tree (one model per TRT) gives its rates; the means are weighted
(:mod:`seisliq.hazard.epistemic`: the mean rate, the mean of p_T as OpenQuake's mean curves).

Example::

    from seisliq.hazard.secondary import from_engine_job, secondary_hazard
    job = from_engine_job("case_26/job_liq.ini")
    ds = secondary_hazard(job.model, job.sites, job.site_table,
                          "HazusLiquefaction,ZhuEtAl2015LiquefactionGeneral", job.settings,
                          minimum_intensity_g=job.minimum_intensity_g)
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtr

from ..groundmotion.gmm import import_hazardlib
from ..groundmotion.vectorized import vectorized_gmm_helpers
from ..liquefaction import (
    DEFAULT_SHAKING_NODES,
    MODELS,
    MODES,
    LiquefactionInputError,
    LiquefactionModel,
    SiteInputs,
    get_model,
    parse_models,
    probability_given_shaking,
    site_inputs,
)
from ..liquefaction.shaking import Z_MAX
from .contexts import point_source_contexts
from .epistemic import realizations, statistics
from .oqjob import check_job_xml, quiet_engine
from .reach import integration_distances
from .ruptures import context_maker, gsim, site_collection, split_sources, trt_magnitudes
from .settings import MINMAG, HazardSettings, check_magnitudes, resolve_gmms
from .sites import Sites
from .sources import SourceModel, read_nrml

__all__ = [
    "DEFAULT_P_LEVELS",
    "EngineJob",
    "ShakingBlock",
    "exceedance_given_shaking",
    "from_engine_job",
    "secondary_hazard",
    "shaking_blocks",
]

#: Levels p of the exceedance curve of P(liq) (rate that P(liq) > p).
DEFAULT_P_LEVELS = (1e-4, 1e-3, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
#: Panels of z before the bisection of the exceedance curve.
EXCEEDANCE_PANELS = 16
#: Halvings of the bisection: a panel of width 2 t / 16 (at most 1) down to 2e-10 in z.
BISECTIONS = 32
#: Largest decrease of P(liq) between panel edges that is taken as rounding (not a decrease).
MONOTONE_TOLERANCE = 1e-12


# ------------------------------------------------------------------------------ shaking
@dataclass(frozen=True)
class ShakingBlock:
    """One block of rupture-site pairs of one TRT with the GMMs' shaking (n pairs, G models).

    Attributes
    ----------
    trt : str                      tectonic region type
    gmms : tuple of str            the TRT's ground-motion models (the rows of the arrays)
    sid : (n,) int64               site index into the sites given
    rate : (n,)                    annual occurrence rate of the rupture [yr-1]; NaN for a
                                   non-Poisson rupture (see ``probs_occur``)
    probs_occur : (n, K) or None   probabilities of 0..K-1 occurrences in T (non-Poisson)
    mag : (n,)                     moment magnitude
    rrup : (n,)                    rupture distance [km]
    ln_pga, sigma_pga : (G, n)     ln of the median PGA [ln g] and its total σ
    ln_pgv, sigma_pgv : (G, n)     the same of PGV [ln m s-1], or None when not asked for
    """

    trt: str
    gmms: tuple[str, ...]
    sid: NDArray[np.int64]
    rate: NDArray[np.float64]
    probs_occur: NDArray[np.float64] | None
    mag: NDArray[np.float64]
    rrup: NDArray[np.float64]
    ln_pga: NDArray[np.float64]
    sigma_pga: NDArray[np.float64]
    ln_pgv: NDArray[np.float64] | None = None
    sigma_pgv: NDArray[np.float64] | None = None


def shaking_blocks(
    model: SourceModel,
    sites: Sites,
    settings: HazardSettings,
    *,
    pgv: bool = False,
    stats: dict | None = None,
) -> Iterator[ShakingBlock]:
    """The rupture-site pairs of ``model`` on the computed ``sites`` with their shaking, in
    blocks of about ``settings.block`` pairs: the buoyancy hazard's sources (split as the
    engine's preclassical), contexts (hazardlib's, or :mod:`seisliq.hazard.contexts` for point
    sources) and ground-motion models (``ContextMaker.get_mean_stds``), at the settings'
    integration distance (no pruning: the pruning of :func:`~seisliq.hazard.integrate.integrate`
    is the buoyancy threshold's). ``pgv=True`` adds PGV (every GMM must define it).
    ``stats`` (a dict) gets the counts and seconds of contexts and GMMs added.
    """
    if settings.route != "gmm":
        raise ValueError("secondary hazard: route must be 'gmm' (a ground-motion model's PGA)")
    if settings.pga_levels_g is not None:
        raise ValueError("secondary hazard: pga_levels_g is the PGA verification; leave it None")
    stats = {} if stats is None else stats
    for key in ("pairs", "ruptures", "sources", "seconds_contexts", "seconds_gmm"):
        stats.setdefault(key, 0)
    gmms = resolve_gmms(settings, model)
    check_magnitudes(model, gmms)
    idx = np.flatnonzero(sites.computed)
    if idx.size == 0:
        return
    sub = sites.take(idx)
    flat = dataclasses.replace(settings, prune=False)
    split = split_sources(model)
    distances = integration_distances(model, sub, flat, split=split)
    lowest = MINMAG if settings.minimum_magnitude is None else settings.minimum_magnitude
    psd = settings.pointsource_distance_km
    collapse = psd is not None and psd < settings.max_distance + 1000.0
    for trt, srcs in split.items():
        names = tuple(gmms[trt])
        gsims = [gsim(name) for name in names]
        cm = context_maker(trt, gsims, flat, distances[trt], False)
        cm_pgv = None
        if pgv:
            from openquake.hazardlib.contexts import ContextMaker

            for name, g in zip(names, gsims, strict=True):
                defined = {str(i.__name__) for i in g.DEFINED_FOR_INTENSITY_MEASURE_TYPES}
                if "PGV" not in defined:
                    raise LiquefactionInputError(
                        f"ground-motion model {name} ({trt}) does not give PGV, which the "
                        "liquefaction model needs: choose a GMM with PGV (gmm=)"
                    )
            cm_pgv = ContextMaker(trt, gsims, {"imtls": {"PGV": [1.0]}, "truncation_level": 99.0})
        sitecol = site_collection(sub, np.arange(idx.size), cm.REQUIRES_SITES_PARAMETERS)
        cm.fewsites = len(sitecol.complete) <= cm.max_sites_disagg

        def block(ctxs, trt=trt, cm=cm, cm_pgv=cm_pgv, names=names):
            ctx = np.concatenate(ctxs).view(np.recarray)
            order = np.argsort(np.round(ctx.mag * 100).astype(np.uint32), kind="stable")
            ctx = ctx[order]
            tg = time.perf_counter()
            with vectorized_gmm_helpers():
                ms = cm.get_mean_stds([ctx])  # (4, G, 1, n)
                mv = None if cm_pgv is None else cm_pgv.get_mean_stds([ctx])
            stats["seconds_gmm"] += time.perf_counter() - tg
            stats["pairs"] += len(ctx)
            rate = np.asarray(ctx.occurrence_rate, dtype=np.float64)
            po = None
            if not np.all(np.isfinite(rate)):
                po = np.asarray(ctx.probs_occur, dtype=np.float64).reshape(len(ctx), -1)
            return ShakingBlock(
                trt, names, idx[np.asarray(ctx.sids, dtype=np.int64)], rate, po,
                np.asarray(ctx.mag, dtype=np.float64), np.asarray(ctx.rrup, dtype=np.float64),
                np.asarray(ms[0, :, 0], dtype=np.float64), np.asarray(ms[1, :, 0]),
                None if mv is None else np.asarray(mv[0, :, 0]) - math.log(100.0),
                None if mv is None else np.asarray(mv[1, :, 0]),
            )  # fmt: skip

        buffer: dict = {}
        count = 0
        for src in srcs:
            if trt_magnitudes([src]).max() < lowest:
                continue
            tc = time.perf_counter()
            stats["sources"] += 1
            stats["ruptures"] += src.count_ruptures()
            fast = point_source_contexts(cm, src, sitecol, collapse=collapse)
            ready = []
            for ctx in cm.get_ctxs(src, sitecol) if fast is None else [fast]:
                if len(ctx) == 0:
                    continue
                buffer.setdefault(ctx.dtype, []).append(ctx)
                count += len(ctx)
                if count >= settings.block:
                    ready.extend(buffer.values())
                    buffer, count = {}, 0
            stats["seconds_contexts"] += time.perf_counter() - tc
            for ctxs in ready:
                yield block(ctxs)
        for ctxs in buffer.values():
            yield block(ctxs)


# ------------------------------------------------------------------ the engine's minimum
@dataclass(frozen=True)
class _AboveMinimum:
    """A model whose P(liq) is 0 where PGA < ``minimum_g`` (the engine's minimum_intensity:
    the field is set to 0 there before the secondary perils see it)."""

    inner: LiquefactionModel
    minimum_g: float

    def __getattr__(self, name):
        # no closed form (the cut needs the quadrature); "inner" unset while being copied
        if name in ("probability_lognormal", "inner") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.inner, name)

    def evaluate(self, sites, pga_g, mag, pgv):
        p = self.inner.evaluate(sites, pga_g, mag, pgv)
        return np.where(np.asarray(pga_g) < self.minimum_g, 0.0, p)

    def breakpoints(self, sites):
        out = dict(self.inner.breakpoints(sites))
        cut = np.full((sites.n, 1), self.minimum_g)
        out["PGA"] = np.concatenate([out["PGA"], cut], axis=1) if "PGA" in out else cut
        return out


def _with_minimum(model: LiquefactionModel, minimum_g: float | None) -> LiquefactionModel:
    if minimum_g is None or minimum_g == 0:
        return model
    if "PGA" not in model.intensity:
        raise LiquefactionInputError(
            f"minimum_intensity_g: {model.name} does not use PGA (it takes "
            f"{', '.join(model.intensity)})"
        )
    return _AboveMinimum(model, float(minimum_g))


# ------------------------------------------------------------------ exceedance of P(liq)
def _phi(z):
    return ndtr(z)


def exceedance_given_shaking(
    model: LiquefactionModel,
    sites: SiteInputs,
    ln_pga_median: NDArray[np.float64] | None,
    sigma_ln: NDArray[np.float64] | None,
    mag: NDArray[np.float64] | None,
    levels: Sequence[float],
    *,
    ln_pgv_median: NDArray[np.float64] | None = None,
    sigma_ln_pgv: NDArray[np.float64] | None = None,
    truncation: float | None = None,
    mode: str = "integrate",
) -> NDArray[np.float64]:
    """P(P(liq | IM) > p) for each pair and level p, under the pairs' lognormal shaking.

    Pairs are the ``sites`` (one row per pair, ``(n,)`` arrays); ``truncation`` and ``mode``
    as :func:`~seisliq.liquefaction.probability_given_shaking` (module docstring: the
    bisection). Returns (n, L) in [0, 1]; NaN where the shaking is NaN.
    """
    levels = np.asarray(levels, dtype=np.float64)
    need = model.intensity
    n = sites.n

    def ims(z):  # intensities at the standard normal z, (n, K)
        with np.errstate(over="ignore", invalid="ignore"):
            a = (
                None
                if "PGA" not in need
                else np.exp(ln_pga_median[:, None] + sigma_ln[:, None] * z)
            )
            v = None
            if "PGV" in need:
                v = np.exp(ln_pgv_median[:, None] + sigma_ln_pgv[:, None] * z)
        m = None if mag is None else np.broadcast_to(mag[:, None], np.shape(z)).copy()
        return a, m, v

    def prob(z):
        a, m, v = ims(np.broadcast_to(z, (n, np.shape(z)[-1])))
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return model.evaluate(sites, a, m, v)

    t = Z_MAX if truncation is None else float(min(truncation, Z_MAX))
    sig = [s for s in (sigma_ln, sigma_ln_pgv) if s is not None]
    known = np.ones(n, dtype=bool)
    for x, s in ((ln_pga_median, sigma_ln), (ln_pgv_median, sigma_ln_pgv)):
        if x is not None and s is not None:
            known &= np.isfinite(x) & np.isfinite(s)
    if mode == "median" or t == 0 or all(np.all(s == 0) for s in sig):
        p0 = prob(np.zeros((n, 1)))[:, 0]
        out = (p0[:, None] > levels[None, :]).astype(np.float64)
        return np.where(known[:, None], out, np.nan)
    edges = np.linspace(-t, t, EXCEEDANCE_PANELS + 1)
    grid = prob(np.broadcast_to(edges, (n, edges.size)))
    grid = np.where(known[:, None], grid, 0.0)
    drop = np.diff(grid, axis=1)
    if np.any(drop < -MONOTONE_TOLERANCE):
        i, k = np.argwhere(drop < -MONOTONE_TOLERANCE)[0]
        raise LiquefactionInputError(
            f"{model.name}: P(liq) decreases with the shaking (pair {i}, z {edges[k]:g} to "
            f"{edges[k + 1]:g}): its exceedance curve needs a model non-decreasing in IM"
        )
    phi_t = float(_phi(t))
    zt = 2.0 * phi_t - 1.0
    out = np.empty((n, levels.size))
    for j, p in enumerate(levels):
        above = grid > p
        first = np.where(above.any(axis=1), np.argmax(above, axis=1), -1)
        z_star = np.full(n, np.inf)  # none above: P(exceed) = 0
        z_star[first == 0] = -t  # every z above
        todo = np.flatnonzero(first > 0)
        if todo.size:
            lo = edges[first[todo] - 1].copy()
            hi = edges[first[todo]].copy()
            sub = SiteInputs(sites.model, todo.size, {k: v[todo] for k, v in sites.values.items()})
            pga_used = "PGA" in need and ln_pga_median is not None
            pgv_used = "PGV" in need and ln_pgv_median is not None
            xa = ln_pga_median[todo] if pga_used else None
            sa = sigma_ln[todo] if pga_used else None
            xv = ln_pgv_median[todo] if pgv_used else None
            sv = sigma_ln_pgv[todo] if pgv_used else None
            mm = None if mag is None else mag[todo]
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                    a = None if xa is None else np.exp(xa + sa * mid)
                    v = None if xv is None else np.exp(xv + sv * mid)
                    pm = model.evaluate(sub, a, mm, v)
                up = pm > p
                hi = np.where(up, mid, hi)
                lo = np.where(up, lo, mid)
            z_star[todo] = hi
        sf = np.where(np.isinf(z_star), 0.0, np.clip((phi_t - _phi(z_star)) / zt, 0.0, 1.0))
        out[:, j] = sf
    return np.where(known[:, None], out, np.nan)


# ---------------------------------------------------------------------------- the hazard
def _models(models) -> tuple[LiquefactionModel, ...]:
    if isinstance(models, str):
        return parse_models(models, option="models")
    out = []
    for m in models:
        out.append(get_model(m) if isinstance(m, str) else m)
    names = [m.name for m in out]
    if not out or len(set(names)) != len(names):
        raise LiquefactionInputError(f"models: give one or more distinct models, got {names}")
    for m in out:
        if not m.available:
            raise LiquefactionInputError(f"models: {m.unavailable_reason}")
    return tuple(out)


def _levels(levels) -> NDArray[np.float64]:
    a = np.asarray(levels, dtype=np.float64)
    if a.ndim != 1 or a.size == 0 or np.any(~((a > 0) & (a < 1))) or np.any(np.diff(a) <= 0):
        raise ValueError(f"p_levels must be increasing probabilities in (0, 1), got {levels}")
    return a


def _effective_rate(rate, po, p, investigation_time):
    """ν P for Poisson pairs; -ln(Σ_k p_k (1 - P)^k) / T for pairs with occurrence
    probabilities (module docstring). p is (n,) or (n, L)."""
    if po is None:
        return rate.reshape((-1,) + (1,) * (p.ndim - 1)) * p
    k = np.arange(po.shape[1])
    poisson = np.isfinite(rate)
    out = np.empty_like(p)
    pp = p.reshape(p.shape[0], -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        pne = np.einsum("nk,nlk->nl", po, (1.0 - pp[:, :, None]) ** k[None, None, :])
        lam = -np.log(np.clip(pne, 1e-300, 1.0)) / investigation_time
    lam = lam.reshape(p.shape)
    rr = np.where(poisson, rate, 0.0).reshape((-1,) + (1,) * (p.ndim - 1))
    out[...] = np.where(poisson.reshape(rr.shape), rr * p, lam)
    return out


def secondary_hazard(
    model: SourceModel,
    sites: Sites,
    site_table: pd.DataFrame | Mapping[str, ArrayLike] | np.ndarray,
    models: str | Sequence[str | LiquefactionModel],
    settings: HazardSettings | None = None,
    *,
    p_levels: Sequence[float] = DEFAULT_P_LEVELS,
    shaking_sigma: str = "integrate",
    minimum_intensity_g: float | None = None,
    nodes: int = DEFAULT_SHAKING_NODES,
    keep_realizations: bool = False,
) -> xr.Dataset:
    """The classical liquefaction hazard of each model at the sites (module docstring).

    Parameters
    ----------
    model : SourceModel           the seismic sources
    sites : Sites                 the sites of the ground-motion models (lon, lat, Vs30, ...)
    site_table                    the models' site inputs, one row per site in the order of
                                  ``sites`` (OpenQuake site-model columns: a DataFrame, a
                                  mapping of arrays or a structured array)
    models : "A,B" or sequence    model names of :data:`seisliq.liquefaction.MODELS` (or models)
    settings : HazardSettings     GMMs and weights, truncation_level, maximum_distance_km,
                                  investigation_time, minimum_magnitude, block, far_field_km
    p_levels : increasing p in (0, 1) of the exceedance curve (rate that P(liq) > p)
    shaking_sigma : "integrate" (default) or "median" (module docstring)
    minimum_intensity_g : PGA [g] below which shaking counts as none (the engine's
                          ``minimum_intensity``); None: no minimum
    nodes : Gauss-Legendre nodes per panel of the shaking quadrature
    keep_realizations : also return the rates of every realization of the GMM logic tree

    Returns
    -------
    xarray.Dataset, dims ``model``, ``site``, ``p_level`` (and ``realization``): ``rate``
    (mean annual rate of liquefaction [yr-1]), ``p_t`` (mean probability in the investigation
    time), ``rate_exceedance`` (rate that P(liq) > p [yr-1]), ``poe_exceedance`` (its mean
    probability in T), ``far_field_share`` (share of ``rate`` from ruptures farther than
    ``settings.far_field_km`` on Rrup), ``skipped_pairs``; each model's reference in the
    ``model_reference`` coordinate and the attribute ``reference_<model>``. Sites that are not
    computed (``sites.computed`` False) are NaN.

    Raises
    ------
    ValueError (LiquefactionInputError for the models' inputs), one line, before any
    computation: an unknown or unavailable model, a missing or bad site column (naming the model
    and the column), a site table of another length, bad levels or options.
    """
    t0 = time.perf_counter()
    settings = settings or HazardSettings()
    mods, levels, checked = _checked_inputs(
        sites, site_table, models, p_levels, shaking_sigma, minimum_intensity_g
    )
    run = _Run(mods, checked, {m.name: _with_minimum(m, minimum_intensity_g) for m in mods},
               levels, shaking_sigma, nodes, _truncation(settings),
               float(settings.investigation_time), resolve_gmms(settings, model))  # fmt: skip
    stats: dict = {"seconds_models": 0.0}
    acc, skipped = _accumulate(run, model, sites, settings, stats)
    out = _statistics(run, acc, len(sites), keep_realizations)
    ds = _dataset(run, out, sites, settings, skipped, keep_realizations)
    ds.attrs.update(_attributes(run, model, settings, minimum_intensity_g, stats, t0))
    return ds


@dataclass(frozen=True)
class _Run:
    """What every step of :func:`secondary_hazard` shares: the models and their checked site
    inputs, the levels, the shaking settings, T and the GMM logic tree."""

    mods: tuple[LiquefactionModel, ...]
    checked: dict[str, SiteInputs]
    wrapped: dict[str, LiquefactionModel]  #: with the minimum intensity applied
    levels: NDArray[np.float64]
    shaking_sigma: str
    nodes: int
    truncation: float | None
    investigation_time: float
    gmms: dict


def _truncation(settings: HazardSettings) -> float | None:
    t = settings.truncation_level
    return None if t is None or t >= Z_MAX else float(t)


def _checked_inputs(sites, site_table, models, p_levels, shaking_sigma, minimum_intensity_g):
    """Step 1: (models, levels, each model's checked site inputs), every input refused in one
    line before any computation (nothing half)."""
    mods = _models(models)
    levels = _levels(p_levels)
    if shaking_sigma not in MODES:
        raise ValueError(f"shaking_sigma must be one of {', '.join(MODES)}, got {shaking_sigma!r}")
    if minimum_intensity_g is not None and not (
        isinstance(minimum_intensity_g, int | float)
        and math.isfinite(minimum_intensity_g)
        and 0 <= minimum_intensity_g <= 10
    ):
        raise ValueError(f"minimum_intensity_g out of domain: allowed 0 to 10 g or None, got "
                         f"{minimum_intensity_g!r}")  # fmt: skip
    n = len(sites)
    checked = {}
    for m in mods:
        s = site_inputs(m, site_table)
        if s.n != n:
            raise LiquefactionInputError(f"{m.name}: the site table has {s.n} rows, the sites {n}")
        checked[m.name] = s
    return mods, levels, checked


def _accumulate(run: _Run, model, sites, settings, stats: dict):
    """Step 2: per model and GMM branch, the (S, 2 + L) sums of the rate, its far-field part
    and the exceedance rates over the blocks of rupture-site pairs; and the skipped pairs."""
    n, L = len(sites), run.levels.size
    keys = [(trt, g) for trt in run.gmms for g in run.gmms[trt]]
    acc = {m.name: {k: np.zeros((n, 2 + L)) for k in keys} for m in run.mods}
    skipped = np.zeros((len(run.mods), n))
    need_pgv = any("PGV" in m.intensity for m in run.mods)
    for blk in shaking_blocks(model, sites, settings, pgv=need_pgv, stats=stats):
        tm = time.perf_counter()
        far = blk.rrup > settings.far_field_km
        for im, m in enumerate(run.mods):
            base = run.checked[m.name]
            pairs = SiteInputs(
                m.name, blk.sid.size, {k: v[blk.sid] for k, v in base.values.items()}
            )
            for g, name in enumerate(blk.gmms):
                r, re, ok = _branch_rates(run, run.wrapped[m.name], m, pairs, blk, g)
                a = acc[m.name][(blk.trt, name)]
                a[:, 0] += np.bincount(blk.sid, weights=r, minlength=n)
                a[:, 1] += np.bincount(blk.sid, weights=np.where(far, r, 0.0), minlength=n)
                for j in range(L):
                    a[:, 2 + j] += np.bincount(blk.sid, weights=re[:, j], minlength=n)
                if g == 0:
                    skipped[im] += np.bincount(blk.sid, weights=(~ok).astype(float), minlength=n)
        stats["seconds_models"] += time.perf_counter() - tm
    return acc, skipped


def _branch_rates(run: _Run, wm, m, pairs, blk, g: int):
    """The rate of liquefaction and the exceedance rates of each pair of a block for one GMM
    (index ``g``), and which pairs had a finite shaking (the others count 0)."""
    x, s = blk.ln_pga[g], blk.sigma_pga[g]
    xv = None if blk.ln_pgv is None else blk.ln_pgv[g]
    sv = None if blk.sigma_pgv is None else blk.sigma_pgv[g]
    ok = np.isfinite(x) & np.isfinite(s) & (s >= 0)
    if xv is not None:
        ok &= np.isfinite(xv) & np.isfinite(sv) & (sv >= 0)
    x = np.where(ok, x, 0.0)
    s = np.where(ok, s, 0.0)
    if xv is not None:
        xv, sv = np.where(ok, xv, 0.0), np.where(ok, sv, 0.0)
    p = probability_given_shaking(
        wm, pairs, x if "PGA" in m.intensity else None,
        s if "PGA" in m.intensity else None, blk.mag, run.shaking_sigma, run.nodes,
        ln_pgv_median=xv, sigma_ln_pgv=sv, truncation=run.truncation,
    )  # fmt: skip
    e = exceedance_given_shaking(
        wm, pairs, x, s, blk.mag, run.levels, ln_pgv_median=xv, sigma_ln_pgv=sv,
        truncation=run.truncation, mode=run.shaking_sigma,
    )  # fmt: skip
    p = np.where(ok, p, 0.0)
    e = np.where(ok[:, None], e, 0.0)
    T = run.investigation_time
    r = _effective_rate(blk.rate, blk.probs_occur, p, T)
    re = _effective_rate(blk.rate, blk.probs_occur, e, T)
    return r, re, ok


def _statistics(run: _Run, acc, n: int, keep_realizations: bool) -> dict:
    """Step 3: the logic-tree means (rate, p_T, far-field share, exceedance) per model, and
    the realizations' rates when asked."""
    M, L, T = len(run.mods), run.levels.size, run.investigation_time
    out = {
        "rate": np.full((M, n), np.nan),
        "p_t": np.full((M, n), np.nan),
        "far": np.full((M, n), np.nan),
        "exc": np.full((M, n, L), np.nan),
        "poe": np.full((M, n, L), np.nan),
        "rlz": None,
        "labels": [],
        "weights": None,
    }
    for im, m in enumerate(run.mods):
        # (S * (2 + L), 1) per branch: every quantity through one realization table
        flat = {k: v.reshape(-1, 1) for k, v in acc[m.name].items()}
        values, out["weights"], out["labels"] = realizations(flat, run.gmms, np.ones(1))
        st = statistics(values, out["weights"], T, quantiles=(0.5,))
        mean = st["rate"].reshape(n, 2 + L)
        pt = st["p_t"].reshape(n, 2 + L)
        out["rate"][im] = mean[:, 0]
        out["p_t"][im] = pt[:, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            out["far"][im] = np.where(mean[:, 0] > 0, mean[:, 1] / mean[:, 0], 0.0)
        out["exc"][im] = mean[:, 2:]
        out["poe"][im] = pt[:, 2:]
        if keep_realizations:
            v = values.reshape(n, 2 + L, -1)
            if out["rlz"] is None:
                out["rlz"] = np.full((M, v.shape[2], n, 1 + L), np.nan)
            out["rlz"][im] = np.moveaxis(v[:, [0, *range(2, 2 + L)], :], 2, 0)
    return out


def _dataset(run: _Run, out: dict, sites, settings, skipped, keep_realizations: bool):
    """Step 4: the Dataset (module docstring), sites that are not computed NaN."""
    computed = np.asarray(sites.computed, dtype=bool)
    for key in ("rate", "p_t", "far", "exc", "poe"):
        out[key][:, ~computed] = np.nan
    T, levels, n = run.investigation_time, run.levels, len(sites)
    coords = {
        "model": [m.name for m in run.mods],
        "model_reference": ("model", [m.reference for m in run.mods]),
        "site": np.arange(n),
        "lon": ("site", sites.lon),
        "lat": ("site", sites.lat),
        "p_level": levels,
    }
    data = {
        "rate": (("model", "site"), out["rate"], {
            "long_name": "annual rate of liquefaction (mean over the GMM logic tree)",
            "units": "yr-1"}),
        "p_t": (("model", "site"), out["p_t"], {
            "long_name": f"probability of liquefaction in {T:g} yr (mean over the logic tree)",
            "units": "1"}),
        "rate_exceedance": (("model", "site", "p_level"), out["exc"], {
            "long_name": "annual rate of shaking with P(liq) > p_level", "units": "yr-1"}),
        "poe_exceedance": (("model", "site", "p_level"), out["poe"], {
            "long_name": f"probability in {T:g} yr of shaking with P(liq) > p_level (mean "
            "over the logic tree)", "units": "1"}),
        "far_field_share": (("model", "site"), out["far"], {
            "long_name": f"share of the rate from ruptures beyond {settings.far_field_km:g} km "
            "(Rrup)", "units": "1"}),
        "skipped_pairs": (("model", "site"), skipped.astype(np.int64), {
            "long_name": "rupture-site pairs skipped for a non-finite shaking"}),
    }  # fmt: skip
    if keep_realizations and out["rlz"] is not None:
        coords["realization"] = out["labels"]
        coords["realization_weight"] = ("realization", np.asarray(out["weights"]))
        coords["quantity"] = ["rate", *[f"exceedance_{p:g}" for p in levels]]
        data["rate_realizations"] = (
            ("model", "realization", "site", "quantity"), out["rlz"],
            {"long_name": "rate (quantity 'rate') and exceedance rates per realization",
             "units": "yr-1"},
        )  # fmt: skip
    return xr.Dataset(data, coords=coords)


def _attributes(run: _Run, model, settings, minimum_intensity_g, stats, t0) -> dict:
    """Step 5: the provenance (settings, logic tree, counts, seconds, references)."""
    buoyancy_only = ("mu_sigma_ln", "mu_branches", "quadrature_nodes", "prune",
                     "prune_tolerance_per_yr")  # fmt: skip
    attrs = {k: v for k, v in settings.attrs().items() if k not in buoyancy_only}
    attrs.update(
        title="classical liquefaction hazard by model (seisliq.hazard.secondary)",
        source_model=model.name,
        shaking_sigma=run.shaking_sigma,
        shaking_nodes=int(run.nodes),
        minimum_intensity_g="none" if minimum_intensity_g is None else minimum_intensity_g,
        exceedance="rate that P(liq | IM, site) > p_level (strict)",
        gmm_logic_tree="; ".join(
            f"{trt}: " + ", ".join(f"{g} {w:g}" for g, w in d.items())
            for trt, d in run.gmms.items()
        ),
        pairs=int(stats["pairs"]),
        ruptures=int(stats["ruptures"]),
        seconds=time.perf_counter() - t0,
        seconds_contexts=float(stats["seconds_contexts"]),
        seconds_gmm=float(stats["seconds_gmm"]),
        seconds_models=float(stats["seconds_models"]),
    )
    for m in run.mods:
        attrs[f"reference_{m.name}"] = m.reference
    return attrs


# ---------------------------------------------------------------------------- engine jobs
@dataclass
class EngineJob:
    """An engine event-based job with secondary perils as :func:`secondary_hazard` inputs."""

    model: SourceModel
    sites: Sites
    site_table: pd.DataFrame
    settings: HazardSettings
    models: tuple[LiquefactionModel, ...]  #: its liquefaction perils, with its parameters
    minimum_intensity_g: float | None
    ses_per_logic_tree_path: int
    job: Path


def from_engine_job(job_ini: str | os.PathLike) -> EngineJob:
    """The inputs of an engine job (``event_based`` with ``secondary_perils``, e.g. the Cali
    ``case_26/job_liq.ini``): its source model (one branch; ``discard_trts`` dropped), site model
    (the models' columns, in the engine's site order), GMM logic tree with its weights,
    truncation level, integration distance, minimum magnitude and PGA minimum intensity, and
    the liquefaction models among its secondary perils."""
    os.environ.setdefault("OQ_DISTRIBUTE", "no")
    import_hazardlib()  # hazardlib's models imported once, their import-time file leaks absorbed
    from openquake.commonlib import readinput  # the engine: imported only to read a job

    job_ini = Path(job_ini)
    check_job_xml(job_ini)
    with quiet_engine():
        oq = readinput.get_oqparam(str(job_ini))
        gsim_lt = readinput.get_gsim_lt(oq)
    dt = oq.discard_trts or ""
    discard = {t.strip() for t in (dt.split(",") if isinstance(dt, str) else dt) if t.strip()}
    gmms: dict = {}
    for trt in gsim_lt.values:
        if trt in discard:
            continue
        weights = {}
        for br in gsim_lt.branches:
            if br.trt != trt:
                continue
            if br.gsim.kwargs:
                raise ValueError(f"{job_ini}: {br.gsim} takes arguments; seisliq loads by name")
            weights[br.gsim.__class__.__name__] = float(br.weight["weight"])
        gmms[trt] = weights
    text = Path(oq.inputs["source_model_logic_tree"]).read_text()
    branches = re.findall(r"<uncertaintyModel>\s*([^<]+?)\s*</uncertaintyModel>", text)
    if len(branches) != 1:
        raise ValueError(f"{job_ini}: {len(branches)} source-model branches; one only")
    groups: dict = {}
    for f in branches[0].split():
        m = read_nrml(
            Path(oq.inputs["source_model_logic_tree"]).parent / f,
            rupture_mesh_spacing=oq.rupture_mesh_spacing,
            complex_fault_mesh_spacing=oq.complex_fault_mesh_spacing,
            width_of_mfd_bin=oq.width_of_mfd_bin,
            area_source_discretization=oq.area_source_discretization,
            investigation_time=oq.investigation_time,
        )
        for trt, srcs in m.groups.items():
            if trt not in discard:
                groups.setdefault(trt, []).extend(srcs)
    model = SourceModel(" + ".join(branches[0].split()), groups, oq.investigation_time, {})
    gmms = {trt: w for trt, w in gmms.items() if trt in groups}
    with quiet_engine():
        sitecol = readinput.get_site_collection(oq)
    arr = sitecol.array
    table = pd.concat([pd.read_csv(p) for p in oq.inputs["site_model"]], ignore_index=True)
    key = {(round(a, 5), round(b, 5)): i for i, (a, b) in
           enumerate(zip(table["lon"], table["lat"], strict=True))}  # fmt: skip
    try:
        rows = [key[(round(a, 5), round(b, 5))] for a, b in
                zip(sitecol.lons, sitecol.lats, strict=True)]  # fmt: skip
    except KeyError:
        raise ValueError(f"{job_ini}: the sites are not the site model's points") from None
    table = table.iloc[rows].reset_index(drop=True)
    gwd = table["gwd"].to_numpy(dtype=float) if "gwd" in table else 0.0
    sites = Sites(
        np.asarray(sitecol.lons, dtype=float),
        np.asarray(sitecol.lats, dtype=float),
        mu=1.0,
        rho_g=2650.0,
        water_table_depth=gwd,
        layer_depth=10.0,
        vs30=arr["vs30"],
        depth_km=np.asarray(sitecol.depths, dtype=float),
        z1pt0=arr["z1pt0"] if "z1pt0" in arr.dtype.names else None,
        z2pt5=arr["z2pt5"] if "z2pt5" in arr.dtype.names else None,
        vs30measured=bool(arr["vs30measured"][0]) if "vs30measured" in arr.dtype.names else False,
    )
    maxd = {trt: d[-1][1] for trt, d in oq.maximum_distance.items()}
    if len(set(maxd.values())) != 1:
        raise ValueError(f"{job_ini}: TRT-dependent maximum_distance")
    minmag = oq.minimum_magnitude
    minmag = minmag.get("default", 0) if isinstance(minmag, dict) else minmag
    settings = HazardSettings(
        gmm=gmms,
        # the engine keeps truncation_level = 0 as 1e-9 (its medians): read back as 0
        truncation_level=0.0 if oq.truncation_level <= 1e-9 else float(oq.truncation_level),
        maximum_distance_km=float(next(iter(maxd.values()))),
        investigation_time=float(oq.investigation_time),
        prune=False,
        fewsites=int(oq.max_sites_disagg),
        minimum_magnitude=float(minmag) if minmag else None,
        g=9.80665,
    )
    perils = []
    params = list(oq.sec_peril_params or []) + [{}] * len(oq.secondary_perils)
    for name, kw in zip(oq.secondary_perils, params, strict=False):
        if name in _liquefaction_names():
            m = get_model(name)
            perils.append(m.with_params(**kw) if kw and hasattr(m, "with_params") else m)
    mi = oq.minimum_intensity or {}
    pga_min = mi.get("PGA", mi.get("default"))
    return EngineJob(model, sites, table, settings, tuple(perils),
                     None if not pga_min else float(pga_min),
                     int(oq.ses_per_logic_tree_path), job_ini)  # fmt: skip


def _liquefaction_names() -> tuple[str, ...]:
    return tuple(MODELS)
