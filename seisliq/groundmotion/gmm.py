r"""Shaking from a ground-motion model of OpenQuake's ``openquake.hazardlib``.

seisliq does not implement ground-motion models: it builds hazardlib's own objects (a rupture,
a site collection, a ``ContextMaker``) and asks hazardlib for the median and the standard
deviations of ln PGA and ln PGV, once per block of sites on vectorised contexts
(``ContextMaker.genctxs`` + ``get_mean_stds``): the contexts, and so the medians, are those
OpenQuake's own calculators build (tested against its scenario calculator).

The rupture
-----------
* a ShakeMap ``rupture.json`` (GeoJSON quadrilaterals, as USGS publishes them), or
* a planar rupture centred on the event's hypocentre: area from the Wells & Coppersmith (1994)
  magnitude-scaling relation (hazardlib ``WC1994``), aspect ratio 1 unless ``length_km`` is
  given, with strike/dip/rake given or, when not, the mechanism of the tectonic setting's
  default below (an assumption; say the real one when it is known). A rupture that would rise
  above the ground is moved down until its top is at the surface.

Default model per tectonic setting (:data:`TECTONIC_DEFAULTS`): each has PGA and PGV and
separate between- and within-event standard deviations.

=============  ======================  ============================================  ==========
setting        model (hazardlib)       reference                                     mechanism
=============  ======================  ============================================  ==========
``active``     ``BooreEtAl2014``       Boore, Stewart, Seyhan & Atkinson (2014),     dip 90,
                                       Earthquake Spectra 30(3) 1057 (NGA-West2)     rake 0
``interface``  ``ParkerEtAl2020SInter``  Parker, Stewart, Boore, Atkinson & Hassani   dip 20,
                                       (2022), Earthquake Spectra 38(1) (NGA-Sub)    rake 90
``inslab``     ``ParkerEtAl2020SSlab``   the same                                    dip 45,
                                                                                     rake -90
``stable``     ``Atkinson2008prime``   Atkinson (2008) with Atkinson & Boore (2011)  dip 45,
                                       adjustments (eastern North America)           rake 90
=============  ======================  ============================================  ==========

Magnitude domain (:data:`MAGNITUDE_RANGES`): an event outside the range seisliq accepts for a
model is refused. For BooreEtAl2014 it is the authors' stated range (M 3-8.5 for strike-slip
and reverse faulting); for the other defaults it is the magnitude span of the model's data,
rounded outward (NGA-Sub interface 4.5-9.5 with the M 9 events of its data set, intraslab
4.5-8.0; Atkinson 2008 / BA11 4.0-8.0). A model seisliq has no range for is used as asked, with
a note in the attributes.

Site term: Vs30 per site [m s-1]. Models that need depth to the 1.0 or 2.5 km s-1 horizons get
them from Vs30 by hazardlib's own relations (``calculate_z1pt0``, ``calculate_z2pt5``, the
"global" branch), ``vs30measured`` is False (inferred Vs30). A model that needs another site
parameter is refused with its name.

Units: hazardlib gives ln PGA in g (standard gravity 9.80665 m s-2) and ln PGV in cm s-1; both
are converted to SI here.
"""

from __future__ import annotations

import difflib
import gc
import json
import math
import os
import warnings
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..events import Event
from . import ShakingField as Shaking
from .vectorized import vectorized_gmm_helpers

__all__ = [
    "MAGNITUDE_RANGES",
    "MAX_DISTANCE_KM",
    "STANDARD_GRAVITY",
    "TECTONIC_DEFAULTS",
    "TectonicDefault",
    "gmm_shaking",
    "import_hazardlib",
    "load_gmm",
    "planar_rupture",
    "rupture_from_geojson",
    "site_arrays",
    "vs30_site_collection",
]

#: Standard gravity [m s-2]: hazardlib's PGA unit g.
STANDARD_GRAVITY = 9.80665
#: Sites farther from the rupture (Rrup) than this get no shaking (NaN, flagged) [km]:
#: OpenQuake's customary integration distance for crustal hazard; beyond it no default model is
#: calibrated and PGA medians are below 1e-3 g for M <= 8 (checked in the tests).
MAX_DISTANCE_KM = 300.0
#: Sites per hazardlib call (memory: about 1 kB per site in hazardlib's contexts).
BLOCK_SITES = 1 << 16


@dataclass(frozen=True)
class TectonicDefault:
    """The default model and rupture mechanism of a tectonic setting."""

    gmm: str
    trt: str  #: hazardlib tectonic region type
    dip: float  #: [degrees]
    rake: float  #: [degrees]
    strike: float = 0.0  #: [degrees]


TECTONIC_DEFAULTS: dict[str, TectonicDefault] = {
    "active": TectonicDefault("BooreEtAl2014", "Active Shallow Crust", 90.0, 0.0),
    "interface": TectonicDefault("ParkerEtAl2020SInter", "Subduction Interface", 20.0, 90.0),
    "inslab": TectonicDefault("ParkerEtAl2020SSlab", "Subduction IntraSlab", 45.0, -90.0),
    "stable": TectonicDefault("Atkinson2008prime", "Stable Shallow Crust", 45.0, 90.0),
}

#: Magnitudes seisliq accepts per model (see the module docstring for their origin).
MAGNITUDE_RANGES: dict[str, tuple[float, float]] = {
    "BooreEtAl2014": (3.0, 8.5),
    "ParkerEtAl2020SInter": (4.5, 9.5),
    "ParkerEtAl2020SSlab": (4.5, 8.0),
    "Atkinson2008prime": (4.0, 8.0),
}

_SITE_PARAMETERS = {"vs30", "vs30measured", "z1pt0", "z2pt5"}


def import_hazardlib():
    """hazardlib's ``valid`` module, imported once. Some of its model modules open their
    coefficient files at import without closing them (bora_2019, kotha_2016): the warnings
    their garbage collection raises are absorbed here, once, instead of surfacing later."""
    global _VALID
    if _VALID is not None:
        return _VALID
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        try:
            # hazardlib: an optional heavy dependency, imported when used
            from openquake.hazardlib import valid
        except ImportError as exc:  # pragma: no cover - a dependency of seisliq
            raise ImportError(
                "openquake.hazardlib is needed for the 'gmm' shaking route; install it as the "
                "README says (pip install --no-deps openquake-engine, then seisliq)"
            ) from exc
        gc.collect()
    _VALID = valid
    return valid


_VALID = None  # hazardlib's ``valid`` once imported (the collection above runs once)
_hazardlib = import_hazardlib  # its name before issue 23, for one release


def load_gmm(name: str, what: str = "gmm"):
    """A hazardlib ground-motion model instance by its class name; ValueError naming close
    names when it does not exist, when it is not a bare class name (hazardlib's TOML specs,
    which can open table files by name, are refused), when it cannot be built without
    arguments, or when it has no PGA (PGV is optional). ``what`` names the input in the
    messages (the CLIs: ``--gmm``)."""
    valid = import_hazardlib()
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.gsim.base import registry

    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"{what}: a model name is needed, got {name!r}")
    name = name.strip()
    if not (name.isidentifier() and name.isascii()):
        raise ValueError(
            f"{what}: {name!r} is not a ground-motion model name: allowed a hazardlib class name "
            "(e.g. BooreEtAl2014), no parameters or table files"
        )
    if name not in registry:
        close = difflib.get_close_matches(name, list(registry), n=5, cutoff=0.6)
        hint = f"; close names: {', '.join(close)}" if close else ""
        raise ValueError(f"{what}: unknown ground-motion model {name!r}{hint}")
    try:
        gsim = valid.gsim(name)
    except Exception as exc:  # a model that needs arguments (tables, branches) or files
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(
            f"{what}: {name} needs arguments seisliq does not give it ({type(exc).__name__}: "
            f"{text}); choose a model that takes none"
        ) from None
    imts = {i.__name__ for i in gsim.DEFINED_FOR_INTENSITY_MEASURE_TYPES}
    if "PGA" not in imts:
        raise ValueError(f"{what}: {name} does not predict PGA; choose a model that does")
    missing = set(gsim.REQUIRES_SITES_PARAMETERS) - _SITE_PARAMETERS
    if missing:
        raise ValueError(
            f"{what}: {name} needs site parameter(s) {sorted(missing)}, which seisliq does not "
            f"provide (it provides {sorted(_SITE_PARAMETERS)})"
        )
    return gsim


def _check_magnitude(name: str, magnitude: float) -> str:
    lo, hi = MAGNITUDE_RANGES.get(name, (-math.inf, math.inf))
    if not lo <= magnitude <= hi:
        raise ValueError(
            f"event magnitude {magnitude:g} out of domain for the ground-motion model {name}: "
            f"allowed {lo:g}..{hi:g} (seisliq.groundmotion.gmm.MAGNITUDE_RANGES)"
        )
    return "" if name in MAGNITUDE_RANGES else f"no magnitude range known to seisliq for {name}"


def planar_rupture(
    event: Event,
    trt: str,
    *,
    strike: float,
    dip: float,
    rake: float,
    length_km: float | None = None,
):
    """A hazardlib planar rupture centred on the hypocentre (WC1994 area; aspect ratio 1, or
    the one that gives ``length_km``)."""
    import_hazardlib()
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.geo import PlanarSurface, Point
    from openquake.hazardlib.scalerel import WC1994
    from openquake.hazardlib.source.rupture import BaseRupture

    for name, value, lo, hi in (
        ("strike", strike, 0.0, 360.0),
        ("dip", dip, 0.0, 90.0),
        ("rake", rake, -180.0, 180.0),
    ):
        if not (math.isfinite(value) and lo <= value <= hi) or (name == "dip" and value == 0):
            raise ValueError(f"{name} out of domain: allowed {lo:g}..{hi:g} degrees, got {value}")
    msr = WC1994()
    area = msr.get_median_area(event.magnitude, rake)
    aratio = 1.0
    if length_km is not None:
        if not (math.isfinite(length_km) and length_km > 0):
            raise ValueError(f"length_km out of domain: allowed > 0 km, got {length_km}")
        aratio = length_km**2 / area
    hypo = Point(event.longitude, event.latitude, max(event.depth_km, 0.0))
    # a rupture centred on a shallow hypocentre would rise above the ground: its top is then
    # put at the surface (hazardlib's ztor), the hypocentre kept
    height = math.sqrt(area / aratio) * math.sin(math.radians(dip))
    ztor = 0.0 if hypo.depth < height / 2 else None
    surface = PlanarSurface.from_hypocenter(
        hypo, msr, event.magnitude, aratio, strike, dip, rake, ztor
    )
    surface = _as_stored(surface)
    rupture = BaseRupture(event.magnitude, rake, trt, hypo, surface)
    rupture.rup_id = 0
    return rupture


def _as_stored(surface):
    """The planar surface rebuilt from its corners rounded to float32, as the OpenQuake engine
    stores rupture geometries (``rupgeoms``): seisliq and the engine then compute the same
    distances (the rounding moves a corner by at most ~1 m)."""
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.geo import PlanarSurface, Point

    corners = (surface.top_left, surface.top_right, surface.bottom_right, surface.bottom_left)
    rounded = [
        Point(*(float(np.float32(v)) for v in (c.longitude, c.latitude, c.depth))) for c in corners
    ]
    return PlanarSurface.from_corner_points(*rounded)


def rupture_from_geojson(path: str | os.PathLike, event: Event, trt: str, rake: float | None):
    """A hazardlib rupture from a ShakeMap ``rupture.json``: each polygon is a chain of
    quadrilaterals, its top edge points (depth [km]) followed by its bottom edge in reverse."""
    import_hazardlib()
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.geo import PlanarSurface, Point
    from openquake.hazardlib.geo.surface.multi import MultiSurface
    from openquake.hazardlib.source.rupture import BaseRupture

    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        polygons = []
        for feature in doc["features"]:
            geom = feature["geometry"]
            if geom["type"] == "MultiPolygon":
                polygons += [poly[0] for poly in geom["coordinates"]]
            elif geom["type"] == "Polygon":
                polygons.append(geom["coordinates"][0])
            else:
                raise ValueError(f"geometry {geom['type']} is not a (Multi)Polygon")
        meta = doc.get("metadata", {})
    except (OSError, json.JSONDecodeError, KeyError, TypeError, IndexError) as exc:
        raise ValueError(f"rupture {path}: not a ShakeMap rupture GeoJSON ({exc})") from None
    quads = []
    for ring in polygons:
        pts = [tuple(map(float, p[:3])) for p in ring]
        if pts[0] == pts[-1]:
            pts = pts[:-1]
        if len(pts) < 4 or len(pts) % 2:
            raise ValueError(
                f"rupture {path}: a polygon of {len(pts)} points is not top + bottom edges"
            )
        n = len(pts) // 2
        top, bottom = pts[:n], pts[n:][::-1]
        for i in range(n - 1):
            corners = [
                Point(*top[i]),
                Point(*top[i + 1]),
                Point(*bottom[i + 1]),
                Point(*bottom[i]),
            ]
            try:
                quads.append(PlanarSurface.from_corner_points(*corners))
            except ValueError as exc:
                raise ValueError(f"rupture {path}: quadrilateral {i}: {exc}") from None
    if not quads:
        raise ValueError(f"rupture {path}: no quadrilateral in it")
    if rake is None:
        rake = float(meta.get("rake", 0.0) or 0.0)
    hypo = Point(event.longitude, event.latitude, max(event.depth_km, 0.0))
    surface = quads[0] if len(quads) == 1 else MultiSurface(quads)
    rupture = BaseRupture(event.magnitude, rake, trt, hypo, surface)
    rupture.rup_id = 0
    return rupture


def site_arrays(lon: ArrayLike, lat: ArrayLike, vs30: ArrayLike):
    """Sites as flat float64 arrays: ``lon``, ``lat`` of one shape, ``vs30`` [m s-1]
    broadcast to it (NaN: a missing value, the site is skipped); ValueError naming the
    argument otherwise."""
    lon = np.ascontiguousarray(lon, dtype=np.float64).ravel()
    lat = np.ascontiguousarray(lat, dtype=np.float64).ravel()
    if lon.shape != lat.shape:
        raise ValueError(f"lon has shape {lon.shape}, lat {lat.shape}")
    vs30 = np.broadcast_to(np.asarray(vs30, dtype=np.float64), lon.shape).ravel()
    if np.any(vs30 <= 0):
        raise ValueError("vs30 out of domain: allowed > 0 m s-1 (NaN for a missing value)")
    return lon, lat, vs30


def vs30_site_collection(lon, lat, vs30, requires):
    """hazardlib's SiteCollection of points with their Vs30 and the parameters a model requires
    (z1pt0, z2pt5 from Vs30 by hazardlib's global relations; Vs30 inferred)."""
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.site import SiteCollection, calculate_z1pt0, calculate_z2pt5

    params = tuple(sorted(set(requires) | {"vs30"}))
    sites = SiteCollection.from_points(lon, lat, req_site_params=params)
    sites.array["vs30"] = vs30
    if "vs30measured" in sites.array.dtype.names:
        sites.array["vs30measured"] = False
    if "z1pt0" in params:
        # one region code per site (hazardlib 3.26 rejects a single string)
        sites.array["z1pt0"] = calculate_z1pt0(vs30, np.full(np.size(vs30), "global"))
    if "z2pt5" in params:
        sites.array["z2pt5"] = calculate_z2pt5(vs30, np.full(np.size(vs30), "global"))
    return sites


_site_collection = vs30_site_collection  # its name before issue 23, for one release


def gmm_shaking(
    event: Event,
    lon: ArrayLike,
    lat: ArrayLike,
    vs30: ArrayLike,
    *,
    gmm: str | None = None,
    tectonic: str = "active",
    rupture: str | os.PathLike | None = None,
    strike: float | None = None,
    dip: float | None = None,
    rake: float | None = None,
    length_km: float | None = None,
    max_distance_km: float = MAX_DISTANCE_KM,
    block: int = BLOCK_SITES,
) -> Shaking:
    """Median PGA, PGV and their ln standard deviations at sites, from a hazardlib model.

    Parameters
    ----------
    event : Event                 magnitude (Mw), hypocentre
    lon, lat : array_like         sites [degrees]
    vs30 : array_like             time-averaged shear-wave velocity of the top 30 m [m s-1],
                                  > 0; broadcast to the sites (NaN: no shaking computed)
    gmm : str, optional           hazardlib model class name (default: the setting's)
    tectonic : {"active", "interface", "inslab", "stable"}
    rupture : path, optional      ShakeMap ``rupture.json`` (else a planar rupture)
    strike, dip, rake, length_km : rupture mechanism [degrees] and length [km]
    max_distance_km : float       sites beyond this rupture distance get NaN
    block : int                   sites per hazardlib call

    Returns
    -------
    Shaking with route "gmm"; ``attrs`` name the model, the rupture and the setting.
    """
    if tectonic not in TECTONIC_DEFAULTS:
        raise ValueError(
            f"tectonic must be one of {', '.join(TECTONIC_DEFAULTS)}, got {tectonic!r}"
        )
    if event.magnitude is None:
        raise ValueError("event: the gmm route needs the event's magnitude (Mw)")
    if not (math.isfinite(max_distance_km) and max_distance_km > 0):
        raise ValueError(f"max_distance_km out of domain: allowed > 0, got {max_distance_km}")
    setting = TECTONIC_DEFAULTS[tectonic]
    name = gmm or setting.gmm
    gsim = load_gmm(name, what="--gmm")
    note = _check_magnitude(name, event.magnitude)
    lon, lat, vs30 = site_arrays(lon, lat, vs30)
    rup, rupture_text = _event_rupture(event, setting, rupture, strike, dip, rake, length_km)
    out = _medians(gsim, rup, setting.trt, lon, lat, vs30, max_distance_km, block)
    separate = {"Inter event", "Intra event"} <= {
        str(s) for s in gsim.DEFINED_FOR_STANDARD_DEVIATION_TYPES
    }
    attrs = {
        "shaking_route": "gmm",
        "gmm": name,
        "gmm_tectonic_setting": tectonic,
        "gmm_tectonic_region_type": setting.trt,
        "rupture": rupture_text,
        "gmm_max_distance_km": max_distance_km,
        "gmm_library": "openquake.hazardlib " + _oq_version(),
    }
    if note:
        attrs["gmm_note"] = note
    return Shaking(
        route="gmm",
        model=name,
        pga_median=out["pga"],
        pga_sigma_ln=out["pga_sig"],
        pgv_median=out["pgv"],
        pgv_sigma_ln=out["pgv_sig"],
        pga_tau=out["pga_tau"] if separate else None,
        pga_phi=out["pga_phi"] if separate else None,
        attrs=attrs,
    )


def _event_rupture(event, setting, rupture, strike, dip, rake, length_km) -> tuple[object, str]:
    """(the hazardlib rupture, what it is): a ShakeMap rupture file, or the planar rupture of
    the given mechanism (the setting's where not given)."""
    if rupture is not None:
        rup = rupture_from_geojson(rupture, event, setting.trt, rake)
        return rup, f"ShakeMap rupture {Path(rupture).name}"
    mech = {
        "strike": setting.strike if strike is None else strike,
        "dip": setting.dip if dip is None else dip,
        "rake": setting.rake if rake is None else rake,
    }
    rup = planar_rupture(event, setting.trt, length_km=length_km, **mech)
    text = (
        f"planar, WC1994 area, strike {mech['strike']:g} dip {mech['dip']:g} rake "
        f"{mech['rake']:g}" + (f", length {length_km:g} km" if length_km else "")
    )
    return rup, text


def _medians(gsim, rup, trt, lon, lat, vs30, max_distance_km, block) -> dict:
    """PGA [m s-2] and PGV [m s-1] medians and ln σ (total, between, within) per site, NaN
    beyond ``max_distance_km`` or without Vs30; hazardlib called per ``block`` sites."""
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.contexts import ContextMaker

    cmaker = ContextMaker(
        trt,
        [gsim],
        {
            "imtls": {"PGA": [0.0], "PGV": [0.0]},
            "maximum_distance": {"default": [(1.0, max_distance_km), (10.0, max_distance_km)]},
            "truncation_level": 99.0,
        },
    )
    has_pgv = "PGV" in {i.__name__ for i in gsim.DEFINED_FOR_INTENSITY_MEASURE_TYPES}
    out = {k: np.full(lon.size, np.nan) for k in ("pga", "pga_sig", "pga_tau", "pga_phi")}
    out.update({k: np.full(lon.size, np.nan) for k in ("pgv", "pgv_sig")})
    for start in range(0, lon.size, block):
        sl = slice(start, min(start + block, lon.size))
        ok = np.flatnonzero(np.isfinite(vs30[sl]))
        if ok.size == 0:
            continue
        sites = vs30_site_collection(
            lon[sl][ok], lat[sl][ok], vs30[sl][ok], gsim.REQUIRES_SITES_PARAMETERS
        )
        ctxs = list(cmaker.genctxs([rup], sites, 0))
        if not ctxs:
            continue
        with vectorized_gmm_helpers():
            mean, sig, tau, phi = cmaker.get_mean_stds(ctxs)[:, 0]  # (M, n) each
        sids = np.concatenate([c.sids for c in ctxs])
        idx = start + ok[sids]
        out["pga"][idx] = np.exp(mean[0]) * STANDARD_GRAVITY
        out["pga_sig"][idx] = sig[0]
        out["pga_tau"][idx] = tau[0]
        out["pga_phi"][idx] = phi[0]
        if has_pgv:
            out["pgv"][idx] = np.exp(mean[1]) / 100.0
            out["pgv_sig"][idx] = sig[1]
    return out


def _oq_version() -> str:
    try:
        return version("openquake-engine")
    except Exception:  # pragma: no cover - metadata missing
        return "(version unknown)"
