r"""Seismic source models for the hazard integral: OpenQuake NRML files, and the embedded model.

seisliq does not enumerate ruptures itself: sources are ``openquake.hazardlib`` source objects
(read from NRML by hazardlib's own ``nrml.to_python`` and ``SourceConverter``), split as the
engine's preclassical step splits them (an area or multi-point source into its point sources,
:func:`openquake.hazardlib.calc.filters.split_source`), and their ruptures come from hazardlib
(``iter_ruptures``, or the planar point-source contexts of ``ContextMaker``). The rupture
discretisation is hazardlib's and is set as in an engine job file: ``rupture_mesh_spacing``
and ``complex_fault_mesh_spacing`` [km], ``width_of_mfd_bin`` [magnitude units] and
``area_source_discretization`` [km].

Supported source types (:data:`SUPPORTED_SOURCES`): point, area, multi-point, simple fault,
complex fault, characteristic fault, kite fault and non-parametric sources. Multi-fault sources
(which need a separate geometry model) are refused with their id.

The embedded model (:func:`embedded_model`) is a Gutenberg-Richter smoothed-seismicity model of
the whole world derived from the ComCat M >= 5 catalogue of 2013-2023 by
:mod:`seisliq.hazard.smoothed`; ``seisliq/data/hazard_smoothed_gr.md`` states its provenance, a,
b, Mmin, Mmax, completeness and kernel.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._xml import check_xml
from ..geo import epicentral_km
from ..groundmotion.gmm import import_hazardlib
from .budget import Budget, SpacingError, nrml_sizes
from .plausible import EARTH_A_VALUE, MAGNITUDE_LIMITS, MAX_DEPTH_KM, check_plausible

__all__ = [
    "EARTH_A_VALUE",
    "EMBEDDED_MODEL_FILE",
    "MAGNITUDE_LIMITS",
    "MAX_DEPTH_KM",
    "SUPPORTED_SOURCES",
    "SourceModel",
    "check_plausible",
    "embedded_model",
    "read_nrml",
    "source_magnitudes",
]

#: hazardlib source classes seisliq integrates, and what the error message calls them.
SUPPORTED_SOURCES = {
    "PointSource": "point",
    "CollapsedPointSource": "point",
    "AreaSource": "area",
    "MultiPointSource": "multi-point",
    "SimpleFaultSource": "simple fault",
    "ComplexFaultSource": "complex fault",
    "CharacteristicFaultSource": "characteristic fault",
    "KiteFaultSource": "kite fault",
    "NonParametricSeismicSource": "non-parametric",
}

#: The embedded smoothed-seismicity model (gzip CSV; its description sits beside it).
EMBEDDED_MODEL_FILE = Path(__file__).resolve().parent.parent / "data" / "hazard_smoothed_gr.csv.gz"


@dataclass
class SourceModel:
    """Seismic sources grouped by tectonic region type (TRT), with where they come from.

    Attributes
    ----------
    name : str                       what the model is (a file name, "embedded ...")
    groups : dict[str, list]         TRT -> hazardlib sources (as read, not yet split)
    investigation_time : float       time span [yr] of the occurrence PMFs of non-parametric
                                     sources (their ``SourceConverter`` time); Poissonian
                                     sources carry annual rates and do not depend on it
    attrs : dict                     provenance, written to netCDF attributes
    estimate : Estimate or None      memory and time estimated before it was built
                                     (:mod:`seisliq.hazard.budget`; NRML models)
    """

    name: str
    groups: dict[str, list]
    investigation_time: float = 1.0
    attrs: dict = field(default_factory=dict)
    estimate: object = field(default=None, compare=False, repr=False)

    @property
    def trts(self) -> list[str]:
        return list(self.groups)

    def sources(self):
        """(trt, source) for every source, in the order read."""
        for trt, srcs in self.groups.items():
            for src in srcs:
                yield trt, src

    def __len__(self) -> int:
        return sum(len(s) for s in self.groups.values())

    def num_ruptures(self) -> int:
        return int(sum(src.count_ruptures() for _, src in self.sources()))

    def subset(self, source_ids) -> SourceModel:
        """The model restricted to the sources of the given ids (in the same groups)."""
        ids = set(source_ids)
        groups = {
            trt: [s for s in srcs if s.source_id in ids] for trt, srcs in self.groups.items()
        }
        missing = ids - {s.source_id for _, s in self.sources()}
        if missing:
            raise ValueError(f"source ids not in {self.name}: {sorted(missing)}")
        return SourceModel(
            f"{self.name} [{', '.join(sorted(ids))}]",
            {t: s for t, s in groups.items() if s},
            self.investigation_time,
            dict(self.attrs),
        )

    def magnitude_range(self, trt: str) -> tuple[float, float]:
        """Smallest and largest rupture magnitude of the TRT's sources."""
        lo, hi = math.inf, -math.inf
        for src in self.groups[trt]:
            a, b = source_magnitudes(src)
            lo, hi = min(lo, a), max(hi, b)
        return lo, hi


def source_magnitudes(src) -> tuple[float, float]:
    """(min, max) magnitude of a hazardlib source's ruptures."""
    if hasattr(src, "get_annual_occurrence_rates"):
        mags = [m for m, r in src.get_annual_occurrence_rates() if r > 0]
        if mags:
            return float(min(mags)), float(max(mags))
    if hasattr(src, "get_min_max_mag"):
        lo, hi = src.get_min_max_mag()
        return float(lo), float(hi)
    mags = [r.mag for r in src.iter_ruptures()]
    return float(min(mags)), float(max(mags))


_source_magnitudes = source_magnitudes  # its name before issue 23, for one release


def _hazardlib_nrml():
    import_hazardlib()  # import-time warnings absorbed once
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib import nrml
    from openquake.hazardlib.sourceconverter import SourceConverter

    return nrml, SourceConverter


def _invalid(path, exc):
    text = " ".join(str(exc).split()) or type(exc).__name__
    raise ValueError(f"source model {path}: not a valid NRML source model: {text}") from None


def _check_spacing(name: str, value: float | None, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} out of domain: allowed a finite number > 0, got {value!r}")


def read_nrml(
    path: str | os.PathLike,
    *,
    rupture_mesh_spacing: float = 5.0,
    complex_fault_mesh_spacing: float | None = None,
    width_of_mfd_bin: float = 0.1,
    area_source_discretization: float | None = 10.0,
    investigation_time: float = 1.0,
    budget=None,
) -> SourceModel:
    """Read an OpenQuake NRML source model (0.4 or 0.5) with hazardlib.

    Parameters
    ----------
    path : path-like                   the NRML file
    rupture_mesh_spacing : float       fault-surface mesh spacing [km] (engine default 5)
    complex_fault_mesh_spacing : float  mesh spacing of complex faults [km] (default: the
                                       rupture mesh spacing)
    width_of_mfd_bin : float           magnitude bin of incremental MFDs [-] (0.1)
    area_source_discretization : float  spacing of the point sources of area sources [km] (10)
    investigation_time : float         time span of non-parametric PMFs [yr]
    budget : seisliq.hazard.budget.Budget, optional  memory budget and sites of the run
                                       (default: the default budget, one site); a model
                                       whose estimate exceeds it is refused before it is built

    Raises
    ------
    ValueError naming the file and, from hazardlib's message, the offending node and line:
    malformed XML, an unknown or invalid source, or a source type seisliq does not integrate;
    an XML file with entity declarations (:func:`seisliq._xml.check_xml`); a duplicate source
    id; an implausible value (:func:`check_plausible`); a model past the memory budget.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"source model {path}: no such file")
    spacing = {
        "rupture_mesh_spacing": rupture_mesh_spacing,
        "complex_fault_mesh_spacing": complex_fault_mesh_spacing,
        "width_of_mfd_bin": width_of_mfd_bin,
        "area_source_discretization": area_source_discretization,
    }
    _check_spacing("rupture_mesh_spacing", rupture_mesh_spacing)
    _check_spacing("complex_fault_mesh_spacing", complex_fault_mesh_spacing, allow_none=True)
    _check_spacing("width_of_mfd_bin", width_of_mfd_bin)
    _check_spacing("area_source_discretization", area_source_discretization, allow_none=True)
    _check_spacing("investigation_time", investigation_time)
    check_xml(path, f"source model {path}")
    nrml, SourceConverter = _hazardlib_nrml()
    conv = SourceConverter(
        investigation_time,
        rupture_mesh_spacing,
        complex_fault_mesh_spacing or rupture_mesh_spacing,
        width_of_mfd_bin,
        area_source_discretization,
    )
    try:
        [root] = nrml.read(str(path))
    except Exception as exc:  # hazardlib raises many types; each names node and line
        _invalid(path, exc)
    estimate = _estimate(root, path, spacing, budget)
    try:
        model = nrml.node_to_obj(root, str(path), conv)
    except Exception as exc:  # hazardlib raises many types; each names node and line
        _invalid(path, exc)
    groups = _source_groups(model, path, investigation_time)
    attrs = {
        "source_model": str(path.name),
        "rupture_mesh_spacing_km": rupture_mesh_spacing,
        "width_of_mfd_bin": width_of_mfd_bin,
        "area_source_discretization_km": area_source_discretization
        if area_source_discretization is not None
        else "none",
    }
    return SourceModel(path.name, groups, investigation_time, attrs, estimate)


def _estimate(root, path: Path, spacing: dict, budget):
    """The model's memory and time, estimated from the NRML nodes before hazardlib builds
    anything (kite and characteristic surfaces are meshed at conversion, area sources split
    and fault ruptures enumerated later); ValueError past the budget."""
    try:
        sizes = nrml_sizes(root, **spacing)
    except SpacingError as exc:
        raise ValueError(f"source model {path}: {exc}") from None
    except (ValueError, TypeError, IndexError, KeyError) as exc:  # malformed geometry
        _invalid(path, exc)
    return (budget or Budget()).check(sizes, f"source model {path}")


def _source_groups(model, path: Path, investigation_time: float) -> dict[str, list]:
    """TRT -> sources of a converted model, each checked: its own id, a supported type,
    independent sources and ruptures, plausible values (:func:`check_plausible`)."""
    groups: dict[str, list] = {}
    src_groups = getattr(model, "src_groups", None)
    if src_groups is None:
        raise ValueError(
            f"source model {path}: the file holds a {type(model).__name__}, not a sourceModel"
        )
    seen: set[str] = set()
    for grp in src_groups:
        for src in grp:
            if src.source_id in seen:
                raise ValueError(
                    f"source model {path}: source id {src.source_id!r} appears more than once "
                    "(its rates would be counted twice): give every source its own id"
                )
            seen.add(src.source_id)
            kind = type(src).__name__
            if kind not in SUPPORTED_SOURCES:
                kinds = ", ".join(sorted(set(SUPPORTED_SOURCES.values())))
                raise ValueError(
                    f"source model {path}: source {src.source_id!r} is a {kind}, which seisliq "
                    f"does not integrate (supported: {kinds})"
                )
            if (
                getattr(grp, "src_interdep", "indep") != "indep"
                or getattr(grp, "rup_interdep", "indep") != "indep"
            ):
                raise ValueError(
                    f"source model {path}: source group of {src.source_id!r} has mutually "
                    "exclusive sources or ruptures, which seisliq does not integrate"
                )
            check_plausible(src, f"source model {path}", investigation_time)
            groups.setdefault(src.tectonic_region_type, []).append(src)
    if not groups:
        raise ValueError(f"source model {path}: no sources")
    return groups


# ----------------------------------------------------------------------- the embedded model
@dataclass(frozen=True)
class GriddedModel:
    """The embedded gridded Gutenberg-Richter model as arrays (one row per cell and class).

    Attributes
    ----------
    lon, lat : (n,) ndarray   cell centres [degrees]
    rate : (n,) ndarray       annual rate of M >= mmin in the cell [yr-1]
    depth_km : (n,) ndarray   hypocentral depth of the cell's class [km]
    trt : (n,) ndarray        tectonic region type of each row (str)
    b, mmin, mmax, spacing    the model's constants (header of the file)
    header : dict             every header field of the file
    """

    lon: np.ndarray
    lat: np.ndarray
    rate: np.ndarray
    depth_km: np.ndarray
    trt: np.ndarray
    b: float
    mmin: float
    mmax: dict
    spacing: float
    header: dict


def read_gridded(path: str | os.PathLike = EMBEDDED_MODEL_FILE) -> GriddedModel:
    """Read a gridded GR model written by :func:`seisliq.hazard.smoothed.write_gridded`."""
    path = Path(path)
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="utf-8") as fh:
        text = fh.read()
    header = {}
    body = []
    for line in text.splitlines():
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            header[key.strip()] = value.strip()
        elif line.strip():
            body.append(line)
    rows = list(csv.DictReader(io.StringIO("\n".join(body))))
    try:
        lon = np.array([float(r["lon"]) for r in rows])
        lat = np.array([float(r["lat"]) for r in rows])
        rate = np.array([float(r["rate_m_ge_mmin"]) for r in rows])
        depth = np.array([float(r["depth_km"]) for r in rows])
        trt = np.array([r["trt"] for r in rows])
        b = float(header["b"])
        mmin = float(header["mmin"])
        spacing = float(header["spacing_deg"])
        mmax = {k.strip(): float(v) for k, v in _pairs(header["mmax"])}
    except (KeyError, ValueError) as exc:
        raise ValueError(f"gridded model {path}: malformed ({exc})") from None
    return GriddedModel(lon, lat, rate, depth, trt, b, mmin, mmax, spacing, header)


def _pairs(text: str):
    for item in text.split(";"):
        if item.strip():
            k, _, v = item.partition("=")
            yield k, v


#: Mechanism of the embedded model's point sources per TRT: nodal planes (probability,
#: strike, dip, rake) -- no mechanism is known per cell, so each class gets the two planes of
#: its most common faulting, with strikes 90 degrees apart (a stated assumption).
EMBEDDED_MECHANISMS = {
    "Active Shallow Crust": ((0.5, 0.0, 90.0, 0.0), (0.5, 90.0, 90.0, 0.0)),
    "Subduction IntraSlab": ((0.5, 0.0, 45.0, -90.0), (0.5, 90.0, 45.0, -90.0)),
}
#: Rupture aspect ratio (length / width) of the embedded point sources.
EMBEDDED_ASPECT_RATIO = 1.5


def embedded_model(
    bbox: tuple[float, float, float, float] | None = None,
    *,
    margin_km: float = 300.0,
    width_of_mfd_bin: float = 0.1,
    path: str | os.PathLike = EMBEDDED_MODEL_FILE,
) -> SourceModel:
    """The embedded smoothed-seismicity model as hazardlib point sources.

    Each cell of the gridded model becomes a ``PointSource`` with a truncated Gutenberg-Richter
    MFD (the model's b, Mmin-Mmax of its class, bins of ``width_of_mfd_bin``, the a-value that
    gives the cell's catalogue rate of M >= Mmin between Mmin and Mmax), WC1994 areas, aspect
    ratio :data:`EMBEDDED_ASPECT_RATIO`, the nodal planes of :data:`EMBEDDED_MECHANISMS` and
    one hypocentral depth (the cell's).

    Parameters
    ----------
    bbox : (west, south, east, north), optional  keep the cells within ``margin_km`` of it
    margin_km : float       the integration distance around the box [km]
    width_of_mfd_bin : float  magnitude bin [-]
    path : path-like        a gridded model file (default: the embedded one)
    """
    _check_spacing("width_of_mfd_bin", width_of_mfd_bin)
    grid = read_gridded(path)
    keep = np.ones(grid.lon.size, dtype=bool)
    if bbox is not None:
        keep = _near_box(grid.lon, grid.lat, bbox, margin_km)
    import_hazardlib()
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.geo import NodalPlane, Point
    from openquake.hazardlib.mfd import TruncatedGRMFD
    from openquake.hazardlib.pmf import PMF
    from openquake.hazardlib.scalerel import WC1994
    from openquake.hazardlib.source import PointSource
    from openquake.hazardlib.tom import PoissonTOM

    groups: dict[str, list] = {}
    msr = WC1994()
    tom = PoissonTOM(1.0)
    for i in np.flatnonzero(keep):
        trt = str(grid.trt[i])
        if trt not in EMBEDDED_MECHANISMS:
            raise ValueError(f"gridded model {path}: row {i + 1} has unknown trt {trt!r}")
        mmax = grid.mmax[trt]
        # the truncated GR of the cell carries the catalogue's rate of M >= Mmin in full:
        # 10^(a - b Mmin) - 10^(a - b Mmax) = rate
        a_value = (
            math.log10(grid.rate[i] / -math.expm1(-grid.b * (mmax - grid.mmin) * math.log(10)))
            + grid.b * grid.mmin
        )
        mfd = TruncatedGRMFD(grid.mmin, mmax, width_of_mfd_bin, a_value, grid.b)
        depth = float(grid.depth_km[i])
        usd, lsd = _seismogenic_depths(trt, depth)
        npd = PMF([(p, NodalPlane(s, d, r)) for p, s, d, r in EMBEDDED_MECHANISMS[trt]])
        src = PointSource(
            source_id=f"cell_{i}",
            name=f"{grid.lon[i]:.2f}_{grid.lat[i]:.2f}",
            tectonic_region_type=trt,
            mfd=mfd,
            rupture_mesh_spacing=5.0,
            magnitude_scaling_relationship=msr,
            rupture_aspect_ratio=EMBEDDED_ASPECT_RATIO,
            temporal_occurrence_model=tom,
            upper_seismogenic_depth=usd,
            lower_seismogenic_depth=lsd,
            location=Point(float(grid.lon[i]), float(grid.lat[i])),
            nodal_plane_distribution=npd,
            hypocenter_distribution=PMF([(1.0, depth)]),
        )
        groups.setdefault(trt, []).append(src)
    if not groups:
        raise ValueError(f"embedded model: no source within {margin_km:g} km of the box {bbox}")
    attrs = {
        "source_model": "embedded smoothed seismicity (seisliq/data/hazard_smoothed_gr.md)",
        "source_model_b": grid.b,
        "source_model_mmin": grid.mmin,
        "source_model_mmax": "; ".join(f"{k}={v:g}" for k, v in grid.mmax.items()),
        "source_model_catalogue": grid.header.get("catalogue", ""),
        "source_model_kernel": grid.header.get("kernel", ""),
        "width_of_mfd_bin": width_of_mfd_bin,
    }
    return SourceModel("embedded smoothed seismicity", groups, 1.0, attrs)


def _seismogenic_depths(trt: str, depth: float) -> tuple[float, float]:
    """Upper and lower seismogenic depth [km] around a hypocentral depth: crust 0-max(25,
    depth + 10); slab depth ± 30 (clipped at 0)."""
    if trt == "Active Shallow Crust":
        return 0.0, max(25.0, depth + 10.0)
    return max(0.0, depth - 30.0), depth + 30.0


def _near_box(lon, lat, bbox, margin_km: float) -> np.ndarray:
    """True for points within ``margin_km`` of the box (great circle to the nearest box point,
    from the clamped coordinates: exact for points beside the box, an upper bound at corners)."""
    w, s, e, n = bbox
    lon = np.asarray(lon, dtype=np.float64)
    # longitudes of the box may run past 180: compare on the box's own branch
    lon_b = np.where(lon < w - 180.0, lon + 360.0, np.where(lon > e + 180.0, lon - 360.0, lon))
    clon = np.clip(lon_b, w, e)
    clat = np.clip(lat, s, n)
    return np.asarray(epicentral_km(lat, lon_b, clat, clon)) <= margin_km
