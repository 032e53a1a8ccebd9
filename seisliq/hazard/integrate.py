r"""The hazard integral: the annual rate of buoyancy-controlled liquefaction at sites.

.. math:: \lambda_s = \sum_{\text{ruptures } r} \nu_r\, P(\text{liquefaction} \mid r, s),
   \qquad P = P\!\left(\Gamma > \Gamma_L(\mu, L, H)\right), \qquad
   p_T = 1 - e^{-\lambda T}

with Γ = PGA/g. Two routes give the shaking of a rupture at a site:

``"gmm"``    a ground-motion model of ``openquake.hazardlib``: ln Γ normal with the model's
             median and total σ, truncated at ±t σ (``truncation_level``, OpenQuake's
             convention; None: not truncated).
``"paper"``  the paper's eq 8 with the records' scatter: ln Γ_implied − ln Γ_L =
             (ln 10 / (2·0.7)) (M − M_lim(r)), M_lim from :func:`seisliq.seismic.magnitude_limit`
             at the rupture's hypocentral distance r (eqs 5-7), σ of ln Γ = 0.89 measured on
             the shared records (:data:`seisliq.groundmotion.paper.PAPER_SIGMA_LN`; 0.54 in
             magnitude units). Its bias (the implied Γ is ~11× the recorded PGA,
             :data:`~seisliq.groundmotion.paper.PAPER_LOG10_BIAS`) is kept by default, as the
             paper's route is; ``paper_bias="remove"`` subtracts it. With
             ``frequency_law="records"`` eq 7 is replaced by the law fitted on records, and the
             bias and σ are that law's (``IMPLIED_RESIDUALS``).

The threshold: Γ_L = μ A(L, H) (eq 3a, :func:`seisliq.theory.gamma_l_dry_layer`; or the
``threshold`` of :data:`seisliq.theory.THRESHOLDS`); L and H with
their uncertainty enter per site by quadrature (:func:`seisliq.probability.threshold_nodes`); μ
is lognormal (median the site's μ, σ of ln μ ``mu_sigma_ln``) and is integrated on
``mu_branches`` Gauss-Hermite nodes of ln μ, which are also the friction branches of the
epistemic fractiles
(:mod:`seisliq.hazard.epistemic`).

Ruptures and their contexts are hazardlib's: sources are split as the engine's preclassical
splits them, and ``ContextMaker.get_ctxs`` builds the rupture-site contexts (distances, the
point-source collapse beyond ``pointsource_distance``), filtered at the integration distance
(``maximum_distance_km``, on Rrup); ``ContextMaker.get_mean_stds`` gives the medians and σ. With
``pga_levels_g`` the liquefaction probability is replaced by P(PGA > a*): the rate of
exceedance of OpenQuake's classical calculator, the verification of this module.

Pruning (:func:`prune_distances`): a pair whose probability cannot exceed
ε = ``prune_tolerance`` / Λ (Λ the total annual rate of the model's ruptures) is skipped, by a
magnitude-dependent integration distance. The skipped pairs then change no site's rate by more
than Σ ν P < ε Λ = ``prune_tolerance`` (tested against unpruned runs).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..constants import G
from ..probability import DEFAULT_MU_SIGMA_LN, DEFAULT_NODES
from .sites import Sites
from .sources import SourceModel

__all__ = [
    "DEFAULT_CURVE_LEVELS",
    "DEFAULT_DIST_EDGES_KM",
    "DEFAULT_EPS_EDGES",
    "DEFAULT_MAG_EDGES",
    "HazardSettings",
    "RateSums",
    "default_gmms",
    "integrate",
    "integration_distances",
    "prune_distances",
]

#: Magnitude bin edges of the disaggregation (outer bins open).
DEFAULT_MAG_EDGES = (5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0)
#: Distance bin edges [km] (outer bins open): finer near, coarser far (the far field matters).
DEFAULT_DIST_EDGES_KM = (0.0, 10.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0, 200.0, 300.0, 500.0)
#: ε bin edges (outer bins open; with truncation at t = 3 the outer edges are ±3).
DEFAULT_EPS_EDGES = (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
#: Levels of Γ/Γ_L (at the site's median soil) of the hazard curve.
DEFAULT_CURVE_LEVELS = (0.5, 0.7, 1.0, 1.4, 2.0, 3.0, 5.0, 10.0)
#: Default far-field distance [km]: the share of the rate from ruptures farther than this.
FAR_FIELD_KM = 100.0
#: Largest magnitude hazardlib's integration distances allow (openquake MAXMAG).
_MAXMAG = 10.2
_MINMAG = 2.5


def default_gmms() -> dict[str, dict[str, float]]:
    """TRT -> {GMM: weight}: the default model of each seisliq tectonic setting
    (:data:`seisliq.groundmotion.gmm.TECTONIC_DEFAULTS`), by hazardlib TRT name."""
    from ..groundmotion.gmm import TECTONIC_DEFAULTS

    out = {s.trt: {s.gmm: 1.0} for s in TECTONIC_DEFAULTS.values()}
    out["Stable Continental Region"] = {TECTONIC_DEFAULTS["stable"].gmm: 1.0}
    return out


@dataclass(frozen=True)
class HazardSettings:
    """What the hazard integral does (module docstring).

    Attributes
    ----------
    route : {"gmm", "paper"}         the shaking
    gmm : None, str or dict          None: :func:`default_gmms`; a name: that model for every
                                     TRT; a dict TRT -> name or {name: weight} (weights of a
                                     TRT are normalised to 1)
    truncation_level : float or None  t of the truncated lognormal shaking (3; None: none)
    maximum_distance_km : float      integration distance on Rrup [km] (gmm 300, paper 1000)
    pointsource_distance_km : float  beyond it, point sources' nodal planes and depths are
                                     collapsed to their mean (OpenQuake's option, 100 km in
                                     its engine); None (default): never -- the collapse at 100
                                     km moved rates by 4 % for 14 % less time
                                     (docs/hazard.md, speed against error)
    investigation_time : float       T of p_T = 1 - exp(-λT) [yr] (50)
    mu_sigma_ln : float              σ of ln μ (0.25)
    mu_branches : int                Gauss-Hermite nodes of ln μ (7)
    nodes : int                      quadrature nodes of an uncertain L or H (7)
    prune : bool                     skip pairs that cannot reach ε (module docstring)
    prune_tolerance : float          the largest change of a rate by pruning [yr-1] (1e-6)
    pga_levels_g : tuple or None     verification: rates of PGA > a* [g] instead of P(liq)
    mag_edges, dist_edges_km, eps_edges : disaggregation bin edges (outer bins open)
    far_field_km : float             the far field of the headline share [km] (100)
    curve_levels : tuple             levels of Γ/Γ_L of the hazard curve
    paper_bias : {"keep", "remove"}  the paper route's bias (module docstring)
    frequency_law : str              the paper route's frequency law: eq 7 (``paper``,
                                     ``capped``) or the one fitted on records (``records``);
                                     its bias and σ against records follow it
                                     (:data:`seisliq.groundmotion.paper.IMPLIED_RESIDUALS`)
    threshold : str                  Γ_L's mechanism (:data:`seisliq.theory.THRESHOLDS`)
    block : int                      pairs per ground-motion call
    fewsites : int                   hazardlib's ``max_sites_disagg``: 0 keeps every site's
                                     contexts independent of the others (tiles, resume); the
                                     engine's 10 is used to reproduce its runs
    minimum_magnitude : float or None  ruptures below it are left out (OpenQuake's option)
    g : float                        gravity of Γ = PGA/g [m s-2]
    """

    route: str = "gmm"
    gmm: object = None
    truncation_level: float | None = 3.0
    maximum_distance_km: float | None = None
    pointsource_distance_km: float | None = None
    investigation_time: float = 50.0
    mu_sigma_ln: float = DEFAULT_MU_SIGMA_LN
    mu_branches: int = 7
    nodes: int = DEFAULT_NODES
    prune: bool = True
    prune_tolerance: float = 1e-6
    pga_levels_g: tuple | None = None
    mag_edges: tuple = DEFAULT_MAG_EDGES
    dist_edges_km: tuple = DEFAULT_DIST_EDGES_KM
    eps_edges: tuple = DEFAULT_EPS_EDGES
    far_field_km: float = FAR_FIELD_KM
    curve_levels: tuple = DEFAULT_CURVE_LEVELS
    paper_bias: str = "keep"
    frequency_law: str = "paper"
    threshold: str = "paper"
    block: int = 1 << 17
    fewsites: int = 0
    minimum_magnitude: float | None = None
    g: float = G
    extra: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if self.route not in ("gmm", "paper"):
            raise ValueError(f"route must be 'gmm' or 'paper', got {self.route!r}")
        from ..seismic import _law_split
        from ..theory import THRESHOLDS

        _law_split(self.frequency_law)  # a clear error for an unknown law
        if self.threshold not in THRESHOLDS:
            raise ValueError(
                f"threshold must be one of {', '.join(THRESHOLDS)}, got {self.threshold!r}"
            )
        if self.route == "paper" and self.pga_levels_g is not None:
            raise ValueError("pga_levels_g: the PGA reduction is a check of the gmm route")
        t = self.truncation_level
        if t is not None and not (math.isfinite(t) and t >= 0):
            raise ValueError(f"truncation_level out of domain: allowed >= 0 or None, got {t}")
        for name in ("investigation_time", "g", "far_field_km", "prune_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} out of domain: allowed a finite number > 0, got {v!r}")
        for name in ("maximum_distance_km", "pointsource_distance_km"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} out of domain: allowed > 0 km or None, got {v!r}")
        if not (math.isfinite(self.mu_sigma_ln) and self.mu_sigma_ln >= 0):
            raise ValueError(f"mu_sigma_ln out of domain: allowed >= 0, got {self.mu_sigma_ln}")
        for name in ("mu_branches", "nodes", "block"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"{name} out of domain: allowed a whole number >= 1, got {v!r}")
        for name in ("mag_edges", "dist_edges_km", "eps_edges"):
            e = np.asarray(getattr(self, name), dtype=float)
            if e.ndim != 1 or e.size < 1 or not np.all(np.diff(e) > 0):
                raise ValueError(f"{name} must be increasing numbers, got {getattr(self, name)}")
        c = np.asarray(self.curve_levels, dtype=float)
        if c.ndim != 1 or np.any(~(c > 0)):
            raise ValueError(f"curve_levels must be numbers > 0, got {self.curve_levels}")
        if self.pga_levels_g is not None:
            a = np.asarray(self.pga_levels_g, dtype=float)
            if a.ndim != 1 or a.size < 1 or np.any(~(a > 0)):
                raise ValueError(f"pga_levels_g must be levels > 0 g, got {self.pga_levels_g}")
        if self.paper_bias not in ("keep", "remove"):
            raise ValueError(f"paper_bias must be 'keep' or 'remove', got {self.paper_bias!r}")

    @property
    def max_distance(self) -> float:
        if self.maximum_distance_km is not None:
            return float(self.maximum_distance_km)
        from ..seismic import MAX_DISTANCE_KM

        return 300.0 if self.route == "gmm" else float(MAX_DISTANCE_KM)

    @property
    def phi_t(self) -> float:
        if self.truncation_level is None:
            return 1.0
        from scipy.special import ndtr

        return float(ndtr(self.truncation_level))

    def attrs(self) -> dict:
        return {
            "hazard_route": self.route,
            "truncation_level": "none" if self.truncation_level is None
            else self.truncation_level,
            "maximum_distance_km": self.max_distance,
            "pointsource_distance_km": "none" if self.pointsource_distance_km is None
            else self.pointsource_distance_km,
            "investigation_time_yr": self.investigation_time,
            "mu_sigma_ln": self.mu_sigma_ln,
            "mu_branches": self.mu_branches,
            "quadrature_nodes": self.nodes,
            "prune": int(self.prune),
            "prune_tolerance_per_yr": self.prune_tolerance,
            "far_field_km": self.far_field_km,
            "gravity": self.g,
        }  # fmt: skip


def resolve_gmms(settings: HazardSettings, model: SourceModel) -> dict[str, dict[str, float]]:
    """TRT -> {GMM name: normalised weight} for the model's TRTs; errors name the TRT."""
    spec = settings.gmm
    defaults = default_gmms()
    out = {}
    for trt in model.trts:
        if spec is None:
            choice = _lookup(defaults, trt)
            if choice is None:
                raise ValueError(
                    f"source model {model.name}: tectonic region type {trt!r} has no default "
                    f"ground-motion model (defaults: {', '.join(defaults)}); give gmm= for it"
                )
        elif isinstance(spec, str):
            choice = {spec: 1.0}
        elif isinstance(spec, dict):
            choice = _lookup(spec, trt)
            if choice is None:
                raise ValueError(
                    f"gmm: no model for tectonic region type {trt!r} of {model.name} "
                    f"(given for: {', '.join(spec)})"
                )
            if isinstance(choice, str):
                choice = {choice: 1.0}
        else:
            raise ValueError(f"gmm must be None, a model name or a dict, got {spec!r}")
        total = sum(choice.values())
        if not (total > 0 and all(w >= 0 and math.isfinite(w) for w in choice.values())):
            raise ValueError(f"gmm weights of {trt!r} must be >= 0 with a positive sum")
        out[trt] = {k: v / total for k, v in choice.items() if v > 0}
    return out


def _lookup(table: dict, trt: str):
    for key, value in table.items():
        if key.strip().lower() == trt.strip().lower():
            return value
    return table.get("*")


def check_magnitudes(model: SourceModel, gmms: dict[str, dict[str, float]]) -> None:
    """Every source's magnitudes within each of its TRT's models' ranges, or ValueError naming
    the source and the model (:data:`seisliq.groundmotion.gmm.MAGNITUDE_RANGES`)."""
    from ..groundmotion.gmm import MAGNITUDE_RANGES
    from .sources import _source_magnitudes

    for trt, src in model.sources():
        lo, hi = _source_magnitudes(src)
        for name in gmms.get(trt, {}):
            a, b = MAGNITUDE_RANGES.get(name, (-math.inf, math.inf))
            if lo < a - 1e-9 or hi > b + 1e-9:
                raise ValueError(
                    f"source {src.source_id!r} ({trt}) of {model.name}: magnitudes "
                    f"{lo:g}-{hi:g} outside the range of its ground-motion model {name}: "
                    f"{a:g}-{b:g} (seisliq.groundmotion.gmm.MAGNITUDE_RANGES)"
                )


# ------------------------------------------------------------------------------ thresholds
def branch_nodes(settings: HazardSettings) -> tuple[np.ndarray, np.ndarray]:
    """(ln μ_b − ln μ̂, weights): Gauss-Hermite nodes of the normal ln μ, σ_μ z_b with the
    probabilists' weights normalised to 1 (or, with ``pga_levels_g``, the PGA levels). The mean
    over 7 nodes is within 2.5e-5 (relative) of the closed-form lognormal convolution for every
    pair with P > 1e-6 (docs/hazard.md); quantile nodes are 10^4 times worse in the tails."""
    if settings.pga_levels_g is not None:
        a = np.asarray(settings.pga_levels_g, dtype=np.float64)
        return np.log(a), np.ones(a.size)
    if settings.mu_sigma_ln == 0 or settings.mu_branches == 1:
        return np.zeros(1), np.ones(1)
    z, w = np.polynomial.hermite_e.hermegauss(settings.mu_branches)
    return settings.mu_sigma_ln * z, w / w.sum()


def site_thresholds(sites: Sites, settings: HazardSettings):
    """The per-site threshold arrays of the kernel and the sites' flags."""
    from ..probability import threshold_nodes
    from ..theory import gamma_l_threshold
    from .kernel import Thresholds

    ln_b, w_b = branch_nodes(settings)
    n = len(sites)
    if settings.pga_levels_g is not None:
        ln_factor, w_factor = np.zeros((n, 1)), np.ones((n, 1))
        ln_ref = np.zeros(n)
    else:
        L = sites.water_table_depth
        H = sites.layer_depth
        if np.any(sites.water_table_depth_sd > 0) or np.any(sites.layer_depth_sd > 0):
            # one distribution per distinct sd (TruncatedNormal takes one sd, per-site means)
            ln_factor, w_factor = _nodes_by_sd(sites, settings.nodes, settings.threshold)
        else:
            ln_factor, w_factor = threshold_nodes(
                sites.rho_g, L, H, sites.rho_w, settings.nodes, threshold=settings.threshold,
                porosity=sites.porosity,
            )  # fmt: skip
        ln_factor = ln_factor + np.log(sites.mu)[:, None]
        ln_factor = np.where(w_factor > 0, ln_factor, 0.0)
        gl = np.asarray(
            gamma_l_threshold(
                sites.mu, sites.rho_g, threshold=settings.threshold, porosity=sites.porosity,
                water_table_depth=L, layer_depth=H, rho_w=sites.rho_w, errors="nan",
            )
        )  # fmt: skip
        ln_ref = np.log(gl)
    ln_levels = np.log(np.asarray(settings.curve_levels, dtype=np.float64))
    thr = Thresholds(
        np.ascontiguousarray(ln_b),
        np.ascontiguousarray(w_b),
        np.ascontiguousarray(ln_factor, dtype=np.float64),
        np.ascontiguousarray(w_factor, dtype=np.float64),
        np.ascontiguousarray(ln_ref, dtype=np.float64),
        np.ascontiguousarray(ln_levels),
        settings.phi_t,
    )
    return thr


def _nodes_by_sd(sites: Sites, nodes: int, threshold: str = "paper"):
    from ..probability import TruncatedNormal, threshold_nodes

    n = len(sites)
    keys = np.stack([sites.water_table_depth_sd, sites.layer_depth_sd], axis=1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.ravel()
    parts = []
    kmax = 1
    for u, (sl, sh) in enumerate(uniq):
        idx = np.flatnonzero(inv == u)
        L = sites.water_table_depth[idx]
        H = sites.layer_depth[idx]
        Lq = TruncatedNormal(L, float(sl)) if sl > 0 else L
        Hq = TruncatedNormal(H, float(sh)) if sh > 0 else H
        lf, wf = threshold_nodes(
            sites.rho_g[idx], Lq, Hq, sites.rho_w, nodes, threshold=threshold,
            porosity=sites.porosity[idx],
        )  # fmt: skip
        lf, wf = np.broadcast_arrays(lf, wf)
        lf = np.broadcast_to(lf, (idx.size, lf.shape[1]))
        wf = np.broadcast_to(wf, (idx.size, wf.shape[1]))
        parts.append((idx, lf, wf))
        kmax = max(kmax, lf.shape[1])
    ln_factor = np.zeros((n, kmax))
    w_factor = np.zeros((n, kmax))
    for idx, lf, wf in parts:
        ln_factor[idx, : lf.shape[1]] = lf
        w_factor[idx, : wf.shape[1]] = wf
    return ln_factor, w_factor


# ----------------------------------------------------------------------------- hazardlib glue
def _sitecol(sites: Sites, idx: np.ndarray, requires):
    from openquake.hazardlib.site import SiteCollection, calculate_z1pt0, calculate_z2pt5

    params = tuple(sorted(set(requires) | {"vs30"}))
    sc = SiteCollection.from_points(
        sites.lon[idx], sites.lat[idx], sites.depth_km[idx], req_site_params=params
    )
    sc.array["vs30"] = sites.vs30[idx]
    if "vs30measured" in sc.array.dtype.names:
        sc.array["vs30measured"] = bool(sites.vs30measured)
    if "z1pt0" in params:
        sc.array["z1pt0"] = (
            sites.z1pt0[idx]
            if sites.z1pt0 is not None
            else calculate_z1pt0(sites.vs30[idx], np.full(idx.size, "global"))
        )
    if "z2pt5" in params:
        sc.array["z2pt5"] = (
            sites.z2pt5[idx]
            if sites.z2pt5 is not None
            else calculate_z2pt5(sites.vs30[idx], np.full(idx.size, "global"))
        )
    return sc


def _context_maker(trt: str, gsims: list, settings: HazardSettings, magdist, paper: bool):
    from openquake.hazardlib.contexts import ContextMaker

    param = {
        "imtls": {"PGA": [0.1]},
        "maximum_distance": {"default": magdist},
        "truncation_level": 99.0
        if settings.truncation_level is None
        else float(settings.truncation_level),
        "investigation_time": 1.0,
        "pointsource_distance": {"default": 1e5}
        if settings.pointsource_distance_km is None
        else {"default": float(settings.pointsource_distance_km)},
        "max_sites_disagg": settings.fewsites,
    }
    cls = _PaperContextMaker() if paper else ContextMaker
    return cls(trt, gsims, param)


_PAPER_CM = None


def _PaperContextMaker():
    """A ContextMaker that also computes repi, rhypo and the hypocentre depth (eq 6's r)."""
    global _PAPER_CM
    if _PAPER_CM is None:
        from openquake.hazardlib.contexts import ContextMaker

        class PaperContextMaker(ContextMaker):
            def _init2(self, param, extraparams):
                super()._init2(param, extraparams)
                self.REQUIRES_DISTANCES = self.REQUIRES_DISTANCES | {"repi", "rhypo"}
                self.REQUIRES_RUPTURE_PARAMETERS = self.REQUIRES_RUPTURE_PARAMETERS | {
                    "hypo_depth"
                }
                for k in ("repi", "rhypo", "hypo_depth"):
                    self.defaultdict.setdefault(k, 0.0)

        _PAPER_CM = PaperContextMaker
    return _PAPER_CM


def split_sources(model: SourceModel):
    """TRT -> hazardlib sources split as the engine's preclassical splits them, with ids and
    rupture offsets set."""
    from openquake.hazardlib.calc.filters import split_source

    out = {}
    sid = 0
    offset = 0
    for trt, srcs in model.groups.items():
        lst = []
        for src in srcs:
            src.id = sid
            src.offset = offset
            try:
                parts = list(split_source(src))
            except ValueError as exc:  # e.g. an area no point of its mesh falls in
                raise ValueError(f"source {src.source_id!r} of {model.name}: {exc}") from None
            for s in parts:
                s.id = sid
                lst.append(s)
            sid += 1
            offset += src.count_ruptures()
        out[trt] = lst
    return out


def total_rate(model: SourceModel) -> float:
    """Σ of the annual rates of every rupture of the model [yr-1] (a non-parametric rupture
    counts its expected occurrences per year)."""
    total = 0.0
    for _, src in model.sources():
        if hasattr(src, "get_annual_occurrence_rates"):
            total += sum(r for _, r in src.get_annual_occurrence_rates())
        else:
            for rup in src.iter_ruptures():
                r = getattr(rup, "occurrence_rate", math.nan)
                if math.isfinite(r):
                    total += r
                else:
                    p = np.asarray(rup.probs_occur)
                    total += float(np.sum(np.arange(p.size) * p)) / model.investigation_time
    return total


# ----------------------------------------------------------------------------- pruning
def _envelope_epsilon(settings: HazardSettings, eps_pair: float) -> float:
    """ε of the shaking beyond which the truncated survival is below ``eps_pair``."""
    from scipy.special import ndtri

    phi_t = settings.phi_t
    zt = 2.0 * phi_t - 1.0
    if zt == 0.0:
        return 0.0
    return float(ndtri(min(max(phi_t - eps_pair * zt, 1e-300), 1.0 - 1e-16)))


def prune_distances(
    trt: str,
    gsims: list,
    mags: np.ndarray,
    sites: Sites,
    ln_threshold_min: float,
    settings: HazardSettings,
    eps_pair: float,
    lower_depth_km: float,
) -> list[tuple[float, float]]:
    """Magnitude-dependent integration distance [(M, Rrup km)] beyond which no pair of this TRT
    can have P > ``eps_pair``.

    GMM route: the envelope ln Γ̂ + z σ (z: the truncated normal's ε of survival ``eps_pair``)
    over the site terms (the sites' Vs30 range), mechanisms (rake -90/0/90, dip 90/45), top
    depths 0 and ``lower_depth_km``/2, hanging and foot wall, is evaluated on a distance grid
    (ratio 1.1); with Rjb and Repi set to the smallest value a rupture reaching
    ``lower_depth_km`` allows at that Rrup. The distance is the grid step beyond the last
    distance where the envelope reaches the smallest threshold, plus 10 km, and each
    magnitude node takes the next node's distance (safe for hazardlib's linear interpolation).
    Paper route: eq 8's reach (:func:`seisliq.seismic.max_distance`) of M + z σ / κ.
    """
    from openquake.hazardlib.contexts import ContextMaker

    maxd = settings.max_distance
    z = _envelope_epsilon(settings, eps_pair)
    mags = np.unique(np.round(np.asarray(mags, dtype=float), 3))
    grid_m = np.unique(np.concatenate([mags, [mags.min() - 0.05, mags.max() + 0.05]]))
    if settings.route == "paper":
        reach = _paper_reach(grid_m, sites, ln_threshold_min, settings, z)
    else:
        reach = _gmm_reach(trt, gsims, grid_m, sites, ln_threshold_min, settings, z,
                           lower_depth_km, ContextMaker)  # fmt: skip
    reach = np.minimum(np.maximum.accumulate(reach), maxd)  # never shrinks as M grows
    nxt = np.concatenate([reach[1:], reach[-1:]])
    lowest = _MINMAG if settings.minimum_magnitude is None else settings.minimum_magnitude
    pairs = [(lowest, float(nxt[0]))]
    pairs += [(float(m), float(d)) for m, d in zip(grid_m, nxt, strict=True) if m > lowest]
    pairs.append((_MAXMAG, float(nxt[-1])))
    # hazardlib drops a magnitude whose interpolated distance is 0: keep a tiny positive one
    return [(m, max(d, 1e-3)) for m, d in pairs]


def _distance_grid(maxd: float) -> np.ndarray:
    n = math.ceil(math.log(maxd / 1.0) / math.log(1.1)) + 1
    return np.concatenate([[0.5], 1.0 * 1.1 ** np.arange(n)])


def _gmm_reach(trt, gsims, grid_m, sites, c_min, settings, z, lsd, ContextMaker):
    """Reach per magnitude of the envelope (see :func:`prune_distances`), one hazardlib call."""
    from openquake.hazardlib.site import calculate_z1pt0, calculate_z2pt5

    d = _distance_grid(settings.max_distance)
    vs = np.unique(np.round([sites.vs30.min(), np.median(sites.vs30), sites.vs30.max()], 1))
    cm = ContextMaker(trt, gsims, {"imtls": {"PGA": [0.1]}, "truncation_level": 99.0})
    combos = np.array(
        [(m, rake, dip, ztor, v, sign)
         for m in grid_m for rake in (-90.0, 0.0, 90.0) for dip in (90.0, 45.0)
         for ztor in (0.0, lsd / 2.0) for v in vs for sign in (-1.0, 1.0)]
    )  # fmt: skip
    nc, nd = combos.shape[0], d.size
    ctx = cm.new_ctx(nc * nd)
    col = {name: np.repeat(combos[:, j], nd) for j, name in
           enumerate(("mag", "rake", "dip", "ztor", "vs30", "sign"))}  # fmt: skip
    dd = np.tile(d, nc)
    horiz = np.sqrt(np.maximum(dd * dd - lsd * lsd, 0.0))
    values = {
        "mag": col["mag"],
        "rrup": dd,
        "rjb": horiz,
        "repi": horiz,
        "rhypo": dd,
        "rx": col["sign"] * horiz,
        "ry0": 0.0,
        "rvolc": 0.0,
        "rake": col["rake"],
        "dip": col["dip"],
        "ztor": col["ztor"],
        "hypo_depth": np.maximum(col["ztor"], np.minimum(lsd, 10.0 + col["ztor"])),
        "width": np.maximum(1.0, 10.0 ** (col["mag"] / 2 - 2.15)),
        "zbot": lsd,
        "vs30": col["vs30"],
        "vs30measured": False,
    }
    for name, value in values.items():
        if name in ctx.dtype.names:
            ctx[name] = value
    if "z1pt0" in ctx.dtype.names:
        ctx["z1pt0"] = calculate_z1pt0(col["vs30"], np.full(col["vs30"].size, "global"))
    if "z2pt5" in ctx.dtype.names:
        ctx["z2pt5"] = calculate_z2pt5(col["vs30"], np.full(col["vs30"].size, "global"))
    order = np.argsort(np.round(ctx.mag * 100).astype(np.uint32), kind="stable")
    ctx = ctx[order]
    ms = cm.get_mean_stds([ctx])  # (4, G, 1, n)
    offset = math.log(9.80665 / settings.g)
    env = np.empty(nc * nd)
    env[order] = np.max(ms[0, :, 0] + offset + z * ms[1, :, 0], axis=0)
    env = env.reshape(nc, nd)
    per_mag = np.searchsorted(grid_m, combos[:, 0])
    reach = np.zeros(grid_m.size)
    for im in range(grid_m.size):
        best = env[per_mag == im].max(axis=0)
        above = np.flatnonzero(best >= c_min)
        if above.size:
            j = min(above[-1] + 1, nd - 1)
            reach[im] = d[j] * 1.1 + 10.0
    return reach


def _paper_kappa(settings) -> tuple[float, float, float]:
    """(κ, log10 bias, σ_ln) of the paper route: ln(Γ_implied/Γ_L) = κ (M - M_lim(r)).

    With eq 7, κ = ln 10 / (2 b6); with the records' law f depends on M, M_lim is eq 8's fixed
    point and κ gains the factor 1 + 2 b6 c (:func:`seisliq.seismic.magnitude_limit`)."""
    from ..groundmotion.paper import IMPLIED_RESIDUALS
    from ..seismic import PAPER_EQ6, records_frequency_law

    kappa = math.log(10.0) / (2.0 * PAPER_EQ6.energy_slope)
    if settings.frequency_law == "records":
        kappa *= 1.0 + 2.0 * PAPER_EQ6.energy_slope * records_frequency_law().magnitude_slope
    bias, sigma = IMPLIED_RESIDUALS[settings.frequency_law]
    return kappa, bias, sigma


def _paper_reach(grid_m, sites, c_min, settings, z):
    from ..seismic import max_distance

    kappa, bias, sigma = _paper_kappa(settings)
    shift = z * sigma / kappa
    if settings.paper_bias == "remove":
        shift -= bias * math.log(10.0) / kappa
    gl = math.exp(c_min)
    reach = np.zeros(grid_m.size)
    for rho in np.unique(sites.rho_g):
        r = np.asarray(
            max_distance(grid_m + shift, 1.0, float(rho), gamma_l=gl, g=settings.g,
                         frequency_law=settings.frequency_law, errors="nan")
        )  # fmt: skip
        reach = np.maximum(reach, np.nan_to_num(r, nan=0.0))
    return np.where(reach > 0, reach * 1.05 + 10.0, 0.0)


# ----------------------------------------------------------------------------- the integral
@dataclass
class RateSums:
    """The sums of one hazard run over a set of sites (one per TRT and GMM branch)."""

    rates: dict  #: (trt, gmm) -> (S, B) rates per friction branch (or PGA level) [yr-1]
    gmm_weights: dict  #: trt -> {gmm: weight}
    branch_weights: np.ndarray  #: (B,)
    curve: np.ndarray  #: (S, C) mean rate of Γ/Γ_L > level
    far: np.ndarray  #: (S,) mean rate from beyond far_field_km
    mag_sum: np.ndarray  #: (S,) Σ rate × M
    dist_sum: np.ndarray  #: (S,) Σ rate × distance
    disagg: np.ndarray  #: (D, nm, nr, ne) mean rate per bin
    disagg_sites: np.ndarray  #: (D,) site indices of the disaggregation
    bad_pairs: np.ndarray  #: (S,) pairs skipped for non-finite shaking
    stats: dict  #: counts and times

    def mean_rate(self) -> np.ndarray:
        """Mean rate over the branches (GMM weights × friction weights) [yr-1]."""
        total = 0.0
        for (trt, g), r in self.rates.items():
            total = total + self.gmm_weights[trt][g] * (r @ self.branch_weights)
        return np.asarray(total)


def integrate(
    model: SourceModel,
    sites: Sites,
    settings: HazardSettings | None = None,
    *,
    disagg_sites=(),
    distances: dict | None = None,
) -> RateSums:
    """The hazard integral over the computed sites (module docstring).

    Parameters
    ----------
    model : SourceModel     seismic sources (:mod:`seisliq.hazard.sources`)
    sites : Sites           the sites and their soil
    settings : HazardSettings
    disagg_sites : sequence of int  site indices that get the M × r × ε disaggregation
    distances : dict, optional  TRT -> [(M, km)] integration distances, from
                              :func:`integration_distances` for a larger set of sites (tiles
                              of one run share them); default: computed for these sites

    Returns
    -------
    RateSums; sites that are not computed (``sites.computed`` False) have zeros.
    """
    from ..groundmotion.vectorized import vectorized_gmm_helpers
    from .contexts import point_source_contexts
    from .kernel import Accumulators, Bins, Pairs, accumulate

    settings = settings or HazardSettings()
    t0 = time.perf_counter()
    n = len(sites)
    paper = settings.route == "paper"
    gmms = resolve_gmms(settings, model) if not paper else {t: {"paper": 1.0} for t in model.trts}
    if not paper:
        check_magnitudes(model, gmms)
    thr = site_thresholds(sites, settings)
    nb = thr.ln_branch.size
    ok = sites.computed & np.isfinite(thr.ln_ref) & (np.sum(thr.w_factor, axis=1) >= 0)
    idx = np.flatnonzero(ok)
    disagg_sites = np.asarray(sorted(set(int(i) for i in disagg_sites)), dtype=np.int64)
    if disagg_sites.size and (disagg_sites.min() < 0 or disagg_sites.max() >= n):
        raise ValueError(f"disagg_sites: site indices must be in 0..{n - 1}")
    me = np.asarray(settings.mag_edges, dtype=float)
    de = np.asarray(settings.dist_edges_km, dtype=float)
    ee = np.asarray(settings.eps_edges, dtype=float)
    shape = (disagg_sites.size, me.size + 1, de.size + 1, ee.size + 1)
    acc_all = {
        "curve": np.zeros((n, len(settings.curve_levels))),
        "far": np.zeros(n),
        "mag_sum": np.zeros(n),
        "dist_sum": np.zeros(n),
        "disagg": np.zeros(shape),
        "bad": np.zeros(n),
    }
    rates = {(trt, g): np.zeros((n, nb)) for trt in gmms for g in gmms[trt]}
    stats = {"ruptures": 0, "pairs": 0, "sources": 0, "seconds_contexts": 0.0,
             "seconds_gmm": 0.0, "seconds_kernel": 0.0}  # fmt: skip
    if idx.size == 0:
        return _sums(rates, gmms, thr, acc_all, disagg_sites, stats, t0)
    # the kernel works on the computed sites only (sids 0..m-1)
    sub = sites.take(idx)
    thr_sub = thr._replace(
        ln_factor=np.ascontiguousarray(thr.ln_factor[idx]),
        w_factor=np.ascontiguousarray(thr.w_factor[idx]),
        ln_ref=np.ascontiguousarray(thr.ln_ref[idx]),
    )
    slot = np.full(idx.size, -1, dtype=np.int64)
    pos = {int(s): k for k, s in enumerate(idx)}
    for d, s in enumerate(disagg_sites):
        if int(s) in pos:
            slot[pos[int(s)]] = d
    bins = Bins(me, de, ee, float(settings.far_field_km), slot)
    m = idx.size
    acc_sub = {
        key: Accumulators(
            np.zeros((m, nb)),
            np.zeros((m, len(settings.curve_levels))),
            np.zeros(m),
            np.zeros(m),
            np.zeros(m),
            np.zeros(shape),
            np.zeros(m),
        )
        for key in rates
    }
    split = split_sources(model)
    if distances is None:
        distances = integration_distances(model, sub, settings, split=split, thr=thr_sub)
    offset = math.log(9.80665 / settings.g) if settings.pga_levels_g is None else 0.0
    for trt, srcs in split.items():
        names = list(gmms[trt])
        gsims = [_gsim(name) for name in names] if not paper else [_gsim("BooreEtAl2014")]
        cm = _context_maker(trt, gsims, settings, distances[trt], paper)
        sitecol = _sitecol(sub, np.arange(m), cm.REQUIRES_SITES_PARAMETERS)
        cm.fewsites = len(sitecol.complete) <= cm.max_sites_disagg  # as get_ctxs sets it
        # a point-source distance beyond every site's reach (+ 1000 km of rupture radius)
        # collapses nothing: hazardlib's plain path, which point_source_contexts repeats
        psd = settings.pointsource_distance_km
        collapse = psd is not None and psd < settings.max_distance + 1000.0
        buffer: dict = {}
        count = 0

        def flush(key, blocks, trt=trt, cm=cm, names=names):
            ctx = np.concatenate(blocks).view(np.recarray)
            order = np.argsort(np.round(ctx.mag * 100).astype(np.uint32), kind="stable")
            ctx = ctx[order]
            tg = time.perf_counter()
            if paper:
                means = [_paper_shaking(ctx, sub, settings)]
            else:
                with vectorized_gmm_helpers():
                    ms = cm.get_mean_stds([ctx])  # (4, G, 1, n)
                means = [(ms[0, g, 0] + offset, ms[1, g, 0]) for g in range(len(names))]
            stats["seconds_gmm"] += time.perf_counter() - tg
            tk = time.perf_counter()
            nu, rate_nb = _pair_rates(ctx, model.investigation_time)
            dist = ctx.rhypo if paper else ctx.rrup
            sid = np.ascontiguousarray(ctx.sids, dtype=np.int64)
            for g, name in enumerate(names):
                x, s = means[g]
                pairs = Pairs(
                    nu.reshape(-1, 1) if rate_nb is None else rate_nb(x, s, thr_sub),
                    nu,
                    np.ascontiguousarray(x, dtype=np.float64),
                    np.ascontiguousarray(s, dtype=np.float64),
                    sid,
                    np.ascontiguousarray(ctx.mag, dtype=np.float64),
                    np.ascontiguousarray(dist, dtype=np.float64),
                )
                accumulate(pairs, thr_sub, bins, acc_sub[(trt, name)], gmms[trt][name])
            stats["pairs"] += len(ctx)
            stats["seconds_kernel"] += time.perf_counter() - tk

        lowest = _MINMAG if settings.minimum_magnitude is None else settings.minimum_magnitude
        for src in srcs:
            if _trt_magnitudes([src]).max() < lowest:
                continue  # every rupture below the minimum magnitude
            tc = time.perf_counter()
            stats["sources"] += 1
            stats["ruptures"] += src.count_ruptures()
            fast = point_source_contexts(cm, src, sitecol, collapse=collapse)
            for ctx in cm.get_ctxs(src, sitecol) if fast is None else [fast]:
                if len(ctx) == 0:
                    continue
                key = ctx.dtype
                buffer.setdefault(key, []).append(ctx)
                count += len(ctx)
                if count >= settings.block:
                    stats["seconds_contexts"] += time.perf_counter() - tc
                    for k, blocks in buffer.items():
                        flush(k, blocks)
                    buffer, count = {}, 0
                    tc = time.perf_counter()
            stats["seconds_contexts"] += time.perf_counter() - tc
        for k, blocks in buffer.items():
            flush(k, blocks)
    for (trt, name), acc in acc_sub.items():
        rates[(trt, name)][idx] = acc.rate
        acc_all["curve"][idx] += acc.curve
        acc_all["far"][idx] += acc.far
        acc_all["mag_sum"][idx] += acc.mag_sum
        acc_all["dist_sum"][idx] += acc.dist_sum
        acc_all["disagg"] += acc.disagg
        acc_all["bad"][idx] += acc.bad_pairs
    return _sums(rates, gmms, thr, acc_all, disagg_sites, stats, t0)


def integration_distances(
    model: SourceModel, sites: Sites, settings: HazardSettings, *, split=None, thr=None
) -> dict[str, list[tuple[float, float]]]:
    """TRT -> [(M, Rrup km)]: the pruned integration distances of the model for these sites
    (:func:`prune_distances`), or the plain ``maximum_distance_km`` when pruning is off."""
    paper = settings.route == "paper"
    split = split if split is not None else split_sources(model)
    lowest = _MINMAG if settings.minimum_magnitude is None else settings.minimum_magnitude
    if not settings.prune:
        flat = [(lowest, settings.max_distance), (_MAXMAG, settings.max_distance)]
        return {trt: flat for trt in split}
    if thr is None:
        thr = site_thresholds(sites, settings)
        ok = sites.computed & np.isfinite(thr.ln_ref)
        thr = thr._replace(ln_factor=thr.ln_factor[ok], w_factor=thr.w_factor[ok],
                           ln_ref=thr.ln_ref[ok])  # fmt: skip
        sites = sites.take(np.flatnonzero(ok)) if ok.any() else sites
    c_min = _min_threshold(thr)
    eps_pair = settings.prune_tolerance / max(total_rate(model), 1e-300)
    gmms = resolve_gmms(settings, model) if not paper else {t: {"paper": 1.0} for t in split}
    out = {}
    for trt, srcs in split.items():
        gsims = [_gsim(n) for n in gmms[trt]] if not paper else [_gsim("BooreEtAl2014")]
        out[trt] = prune_distances(
            trt, gsims, _trt_magnitudes(srcs), sites, c_min, settings, eps_pair,
            _lower_depth(srcs),
        )  # fmt: skip
    return out


def _sums(rates, gmms, thr, acc, disagg_sites, stats, t0) -> RateSums:
    stats["seconds"] = time.perf_counter() - t0
    return RateSums(
        rates=rates,
        gmm_weights=gmms,
        branch_weights=np.asarray(thr.w_branch),
        curve=acc["curve"],
        far=acc["far"],
        mag_sum=acc["mag_sum"],
        dist_sum=acc["dist_sum"],
        disagg=acc["disagg"],
        disagg_sites=disagg_sites,
        bad_pairs=acc["bad"],
        stats=stats,
    )


def _min_threshold(thr) -> float:
    """Smallest ln threshold any pair can meet (over branches, nodes and curve levels)."""
    w = thr.w_factor > 0
    if not w.any():
        return math.inf
    node_min = float(np.min(np.where(w, thr.ln_factor, np.inf)))
    c = node_min + float(np.min(thr.ln_branch))
    if thr.ln_levels.size:
        c = min(c, float(np.nanmin(thr.ln_ref)) + float(np.min(thr.ln_levels)))
    return c


_GSIMS: dict = {}


def _gsim(name: str):
    if name not in _GSIMS:
        from ..groundmotion.gmm import load_gmm

        _GSIMS[name] = load_gmm(name)
    return _GSIMS[name]


def _trt_magnitudes(srcs) -> np.ndarray:
    mags = set()
    for s in srcs:
        if hasattr(s, "get_annual_occurrence_rates"):
            mags.update(round(m, 3) for m, _ in s.get_annual_occurrence_rates())
        else:
            mags.update(round(r.mag, 3) for r in s.iter_ruptures())
    return np.array(sorted(mags))


def _lower_depth(srcs) -> float:
    depth = 0.0
    for s in srcs:
        v = getattr(s, "lower_seismogenic_depth", None)
        if v is None:
            try:
                v = max(float(np.max(r.surface.mesh.depths)) for r in s.iter_ruptures())
            except (AttributeError, ValueError):
                v = 0.0
        depth = max(depth, float(v))
    return depth


def _pair_rates(ctx, investigation_time: float):
    """(ν per pair for the curve, None) for Poissonian pairs; for pairs with an occurrence PMF
    (non-parametric sources) ν = E[k]/T and a function giving the exact per-branch effective
    rates, -ln(Σ_k p_k (1 - P)^k) / T divided by P, so that rate × P is exact."""
    rate = np.asarray(ctx.occurrence_rate, dtype=np.float64)
    if np.all(np.isfinite(rate)):
        return np.ascontiguousarray(rate), None
    po = np.asarray(ctx.probs_occur, dtype=np.float64)
    if po.ndim == 1:
        po = po.reshape(len(ctx), -1)
    k = np.arange(po.shape[1])
    nu = np.where(np.isfinite(rate), rate, (po @ k) / investigation_time)
    poisson = np.isfinite(rate)

    def rate_nb(x, s, thr):
        from .kernel import Thresholds, accumulate_reference  # noqa: F401

        p = _pair_probabilities(x, s, np.asarray(ctx.sids, dtype=np.int64), thr)  # (n, B)
        out = np.empty_like(p)
        with np.errstate(divide="ignore", invalid="ignore"):
            pne = np.einsum("nk,nbk->nb", po, (1.0 - p[:, :, None]) ** k[None, None, :])
            lam = -np.log(np.clip(pne, 1e-300, 1.0)) / investigation_time
            out[:] = np.where(p > 0, lam / p, 0.0)
        out[poisson] = rate[poisson, None]
        return np.ascontiguousarray(out)

    return np.ascontiguousarray(nu), rate_nb


def _pair_probabilities(x, s, sid, thr) -> np.ndarray:
    """P per pair and branch (NumPy; used for the few pairs of non-parametric sources)."""
    from scipy.special import ndtr

    zt = 2.0 * thr.phi_t - 1.0
    u = (thr.ln_branch[None, :, None] + thr.ln_factor[sid][:, None, :] - x[:, None, None]) / s[
        :, None, None
    ]
    if zt == 0:
        sf = np.where(u < 0, 1.0, np.where(u == 0, 0.5, 0.0))
    else:
        sf = np.clip((thr.phi_t - ndtr(u)) / zt, 0.0, 1.0)
    return np.sum(thr.w_factor[sid][:, None, :] * sf, axis=2)


def _paper_shaking(ctx, sites: Sites, settings: HazardSettings):
    """(ln Γ_implied, σ) per pair from eq 8 (module docstring), Γ_L reference 1."""
    from ..seismic import magnitude_limit

    kappa, bias, sigma = _paper_kappa(settings)
    sid = np.asarray(ctx.sids, dtype=np.int64)
    rho = sites.rho_g[sid]
    depth = np.maximum(np.asarray(ctx.hypo_depth, dtype=float), 0.0)
    epi = np.asarray(ctx.repi, dtype=float)
    # eq 6 needs r > 0: a site at the hypocentre is taken 1 km from it
    r = np.sqrt(epi * epi + depth * depth)
    epi = np.where(r < 1.0, 1.0, epi)
    mlim = np.asarray(
        magnitude_limit(epi, 1.0, rho, sites.rho_w, depth_km=depth, gamma_l=1.0, g=settings.g,
                        frequency_law=settings.frequency_law, errors="nan")
    )  # fmt: skip
    x = kappa * (np.asarray(ctx.mag, dtype=float) - mlim)  # ln(Γ_implied / 1)
    if settings.paper_bias == "remove":
        x = x - bias * math.log(10.0)
    # beyond eq 7's domain (r >= 1000 km) eq 7 gives no frequency: no shaking, P = 0
    x = np.where(np.isfinite(mlim), x, -np.inf)
    return x, np.full(x.size, sigma)
