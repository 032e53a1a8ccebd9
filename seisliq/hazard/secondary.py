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

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from ..liquefaction import (
    DEFAULT_SHAKING_NODES,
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
from .epistemic import realizations, statistics
from .secondary_job import EngineJob, from_engine_job
from .secondary_shaking import (
    ShakingBlock,
    exceedance_given_shaking,
    shaking_blocks,
    with_minimum,
)
from .settings import HazardSettings, resolve_gmms
from .sites import Sites
from .sources import SourceModel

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
    run = _Run(mods, checked, {m.name: with_minimum(m, minimum_intensity_g) for m in mods},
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
