"""hazardlib's side of the integral: sources split as the engine splits them, their magnitudes
and rates, the site collection and the ``ContextMaker`` of a tectonic region type.

hazardlib is imported inside the functions (an optional heavy dependency: importing
:mod:`seisliq.hazard` does not load it).
"""

from __future__ import annotations

import math
from contextlib import nullcontext

import numpy as np

from ..groundmotion.gmm import load_gmm
from .settings import HazardSettings
from .sites import Sites
from .sources import SourceModel

__all__ = [
    "context_maker",
    "gsim",
    "lower_depth",
    "site_collection",
    "split_sources",
    "total_rate",
    "trt_magnitudes",
]


def site_collection(sites: Sites, idx: np.ndarray, requires):
    """hazardlib's SiteCollection of the sites at ``idx`` with the parameters a model
    requires (z1pt0, z2pt5 from Vs30 by hazardlib's global relations when not given)."""
    # hazardlib: an optional heavy dependency, imported when used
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


def context_maker(trt: str, gsims: list, settings: HazardSettings, magdist, paper: bool):
    """The ``ContextMaker`` of a TRT at the integration distances ``magdist`` [(M, km)] (the
    paper route's also computes repi, rhypo and the hypocentre depth)."""
    # hazardlib: an optional heavy dependency, imported when used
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
        # hazardlib: an optional heavy dependency, imported when used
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
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.calc.filters import split_source

    out = {}
    sid = 0
    offset = 0
    for trt, srcs in model.groups.items():
        lst = []
        for src in srcs:
            src.id = sid
            src.offset = offset
            kite = type(src).__name__ == "KiteFaultSource"
            try:
                # hazardlib sizes a kite's ruptures dividing by a width that can be 0: the
                # case refused below, without its RuntimeWarning
                with np.errstate(divide="ignore", invalid="ignore") if kite else nullcontext():
                    parts = list(split_source(src))
            except ValueError as exc:  # e.g. an area no point of its mesh falls in
                raise ValueError(f"source {src.source_id!r} of {model.name}: {exc}") from None
            except TypeError:
                if not kite:
                    raise
                raise ValueError(_kite_unmeshed(src, model.name)) from None
            for s in parts:
                s.id = sid
                lst.append(s)
            sid += 1
            with np.errstate(divide="ignore", invalid="ignore") if kite else nullcontext():
                offset += src.count_ruptures()
        out[trt] = lst
    return out


def _kite_unmeshed(src, model_name: str) -> str:
    """Why a kite fault source has no ruptures: hazardlib 3.26 sizes each rupture on the mesh
    (``get_discrete_dimensions``) and, when a rupture would be one mesh cell long or wide with
    an area more than 30 % off, gives no size, on which ``KiteFaultSource.count_ruptures``
    fails (TypeError). A finer mesh gives ruptures of several cells."""
    spacing = getattr(src, "rupture_mesh_spacing", float("nan"))
    return (
        f"source {src.source_id!r} of {model_name}: a kite fault source whose ruptures "
        f"hazardlib cannot fit on its mesh of {spacing:g} km (a rupture of one mesh cell, its "
        "area more than 30 % off: hazardlib's KiteFaultSource.count_ruptures fails): give a "
        "finer --rupture-mesh-spacing"
    )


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


_GSIMS: dict = {}


def gsim(name: str):
    """The hazardlib model of that name, built once (:func:`seisliq.groundmotion.gmm.load_gmm`)."""
    if name not in _GSIMS:
        _GSIMS[name] = load_gmm(name)
    return _GSIMS[name]


def trt_magnitudes(srcs) -> np.ndarray:
    """The distinct magnitudes of the sources' ruptures (rounded to 0.001), increasing."""
    mags = set()
    for s in srcs:
        if hasattr(s, "get_annual_occurrence_rates"):
            mags.update(round(m, 3) for m, _ in s.get_annual_occurrence_rates())
        else:
            mags.update(round(r.mag, 3) for r in s.iter_ruptures())
    return np.array(sorted(mags))


def lower_depth(srcs) -> float:
    """The deepest lower seismogenic depth (or rupture mesh depth) of the sources [km]."""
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
