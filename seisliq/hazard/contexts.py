"""Rupture-site contexts of a point source, all its magnitudes in one array.

hazardlib's ``ContextMaker.get_ctxs`` builds a point source's contexts one magnitude at a time
(``genctxs_Pp``): on the embedded model's 28 000 ruptures that is 14 000 calls whose fixed cost
(record arrays, site filters, the distance kernels' dispatch) is most of the hazard run's
time. :func:`point_source_contexts` does the same steps once per source: the same planar
ruptures (``PointSource.get_planar``), the same site pre-filter (centre distance within the
largest magnitude's integration distance plus the rupture radius), the same distance kernels
(``planar.project`` for Rrup, ``get_distances_planar`` for the others), the same rupture and
site parameters, and the same filter ``rrup < maximum_distance(M)`` per magnitude. Only the
order of the rows differs (magnitudes stacked); the integral sorts them by magnitude anyway.
A test compares the rates with and without it (relative 1e-12) and the QA cases compare both
with the engine.

It applies where hazardlib's own path is the plain one: a ``PointSource`` (area sources are
split into them), Poisson occurrence, no point-source collapse (``pointsource_distance`` off,
the seisliq default), no disaggregation-by-rupture mode (``fewsites``) and no closest-point
parameters; anything else returns ``None`` and the caller uses ``get_ctxs``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["point_source_contexts"]

#: switch for the tests (the same rates with hazardlib's per-magnitude path)
ENABLED = True


def _supported(cm, src, collapse: bool) -> bool:
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.source.point import PointSource
    from openquake.hazardlib.tom import PoissonTOM

    if not ENABLED or collapse or type(src) is not PointSource:
        return False
    if cm.fewsites or "clon" in cm.REQUIRES_DISTANCES or "clat" in cm.REQUIRES_DISTANCES:
        return False
    tom = getattr(src, "temporal_occurrence_model", None)
    return tom is None or type(tom) is PoissonTOM


def point_source_contexts(cm, src, sitecol, *, collapse: bool):
    """The contexts of ``src`` on ``sitecol`` as one record array (module docstring), or
    ``None`` where this path does not apply (the caller then uses ``cm.get_ctxs``).

    ``cm.fewsites`` must already be set for this site collection (``get_ctxs`` sets it; the
    caller runs one ``get_ctxs`` first or sets it the same way).
    """
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.baselib.general import RecordBuilder
    from openquake.hazardlib.geo.surface.planar import get_distances_planar, project

    if not _supported(cm, src, collapse):
        return None
    planardict = src.get_planar(cm.shift_hypo)
    magdist = {mag: cm.maximum_distance(mag) for mag in planardict}
    reach = [mag for mag, dist in magdist.items() if dist > 0]
    if not reach:
        return src_empty(cm)
    maxdist = magdist[max(reach)]
    cdist = sitecol.get_cdist(src.location)
    sites = sitecol.filter(cdist <= maxdist + src.max_radius(maxdist))
    if sites is None:
        return src_empty(cm)
    lo, hi = cm.maximum_distance.x[0], cm.maximum_distance.x[-1]
    mrate = dict(src.get_annual_occurrence_rates())
    blocks, mags, rates, dists = [], [], [], []
    for mag, planars in planardict.items():
        if not (lo <= mag <= hi) or not planars:
            continue
        if len(planars) > 1:  # ps_grid_spacing: hazardlib averages the rate
            pla = np.concatenate(planars).view(np.recarray)
            pla.wlr[:, 2] /= len(planars)
        else:
            pla = planars[0]
        blocks.append(pla)
        mags.append(np.full(len(pla), mag))
        rates.append(mrate[mag] * pla.wlr[:, 2])
        dists.append(np.full(len(pla), magdist[mag]))
    if not blocks:
        return src_empty(cm)
    planar = np.concatenate(blocks).view(np.recarray)
    dd = cm.defaultdict.copy()
    dd["probs_occur"] = np.zeros(0)
    builder = RecordBuilder(**dd)
    zeroctx = builder.zeros((len(planar), len(sites)))  # (ruptures, sites)
    rrup, _, _ = project(planar, sites.xyz)
    zeroctx["rrup"] = rrup
    for par in cm.REQUIRES_DISTANCES - {"rrup"}:
        zeroctx[par] = get_distances_planar(planar, sites, par)
    if cm.minimum_distance:
        for par in cm.REQUIRES_DISTANCES:
            dst = zeroctx[par]
            dst[dst < cm.minimum_distance] = cm.minimum_distance
    ctxt = zeroctx.T  # (sites, ruptures): rupture parameters broadcast along the last axis
    ctxt["src_id"] = src.id
    per_rupture = {
        "mag": np.concatenate(mags),
        "occurrence_rate": np.concatenate(rates),
        "width": planar.wlr[:, 0],
        "strike": planar.sdr[:, 0],
        "dip": planar.sdr[:, 1],
        "rake": planar.sdr[:, 2],
        "ztor": planar.corners[:, 2, 0],
        "zbot": planar.corners[:, 2, 3],
        "hypo_lon": planar.hypo[:, 0],
        "hypo_lat": planar.hypo[:, 1],
        "hypo_depth": planar.hypo[:, 2],
    }
    for par in cm.REQUIRES_RUPTURE_PARAMETERS | {"occurrence_rate"}:
        if par in per_rupture:
            ctxt[par] = per_rupture[par]
    for par in (p for p in sitecol.array.dtype.names if p in dd):
        zeroctx[par] = sites.array[par]
    ctx = zeroctx.reshape(-1)  # rupture-major, as hazardlib's flatten
    keep = ctx["rrup"] < np.repeat(np.concatenate(dists), len(sites))
    return ctx[keep].view(np.recarray)


def src_empty(cm):
    """No pair: an empty list (the caller skips it)."""
    return []
