"""OpenQuake job files as seisliq hazard inputs: the verification against the classical calculator.

:func:`from_job_ini` reads an engine ``job.ini`` (OpenQuake's own parser, ``readinput.
get_oqparam``) and returns the same source model, sites, ground-motion model, truncation
level, integration distance, point-source distance, minimum magnitude and rupture
discretisation as seisliq inputs, with P replaced by 1{PGA > a*} at the job's PGA levels: the
rates seisliq integrates are then the engine's, λ = -ln(1 - PoE)/T. Jobs with one source-model
branch and one ground-motion model per TRT are supported (the QA cases used); others are
refused with the reason.

:func:`expected_curves` reads the ``expected/hazard_curve*-PGA.csv`` the OpenQuake wheel ships
with each QA case.
"""

from __future__ import annotations

import configparser
import contextlib
import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._xml import check_xml
from .settings import HazardSettings
from .sites import Sites
from .sources import SourceModel, read_nrml

__all__ = [
    "JobInputs",
    "check_job_xml",
    "expected_curves",
    "from_job_ini",
    "qa_case_dir",
    "quiet_engine",
]


def qa_case_dir(case: str) -> Path:
    """Folder of an OpenQuake classical QA case (``case_01`` ...) inside the installed wheel."""
    # the engine: an optional heavy dependency, imported when used
    import openquake.qa_tests_data.classical as qa

    return Path(qa.__file__).resolve().parent / case


@dataclass
class JobInputs:
    """A job's inputs for :func:`seisliq.hazard.integrate.integrate`."""

    model: SourceModel
    sites: Sites
    settings: HazardSettings
    levels_g: np.ndarray
    investigation_time: float
    job: Path


@contextlib.contextmanager
def quiet_engine():
    """Within it, the engine's log messages below ERROR are not shown."""
    level = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        yield
    finally:
        logging.disable(level)


def check_job_xml(job_ini: Path) -> None:
    """Every XML file a job names (logic trees, source models, site models) through
    :func:`seisliq._xml.check_xml` before the engine parses any of them."""
    cp = configparser.ConfigParser(interpolation=None)
    try:
        cp.read(job_ini, encoding="utf-8")
    except (configparser.Error, UnicodeError) as exc:
        raise ValueError(f"{job_ini}: not a job file ({exc})") from None
    for section in cp.sections():
        for key, value in cp.items(section):
            if not (key.endswith("_file") or key.endswith("_logic_tree")):
                continue
            for name in value.split():
                p = job_ini.parent / name
                if p.suffix.lower() == ".xml" and p.is_file():
                    check_xml(p, f"{job_ini}: {key} {name}")
                    if key == "source_model_logic_tree_file":
                        text = p.read_text(encoding="utf-8", errors="replace")
                        for f in re.findall(r"<uncertaintyModel>\s*([^<]+?)\s*</", text):
                            for g in f.split():
                                q = p.parent / g
                                if q.suffix.lower() == ".xml" and q.is_file():
                                    check_xml(q, f"{job_ini}: source model {g}")


def from_job_ini(job_ini: str | os.PathLike) -> JobInputs:
    """The seisliq inputs of an engine job (module docstring)."""
    os.environ.setdefault("OQ_DISTRIBUTE", "no")
    # the engine: an optional heavy dependency, imported when used
    from openquake.commonlib import readinput

    job_ini = Path(job_ini)
    check_job_xml(job_ini)
    with quiet_engine():
        oq = readinput.get_oqparam(str(job_ini))
        gsim_lt = readinput.get_gsim_lt(oq)
    gmms = {}
    for trt, gsims in gsim_lt.values.items():
        if len(gsims) != 1:
            raise ValueError(f"{job_ini}: {len(gsims)} ground-motion models for {trt}; one only")
        gmms[trt] = {gsims[0].__class__.__name__: 1.0}
        if gsims[0].kwargs:
            raise ValueError(f"{job_ini}: {gsims[0]} takes arguments; seisliq loads by name")
    text = Path(oq.inputs["source_model_logic_tree"]).read_text()
    branches = re.findall(r"<uncertaintyModel>\s*([^<]+?)\s*</uncertaintyModel>", text)
    if len(branches) != 1:
        raise ValueError(f"{job_ini}: {len(branches)} source-model branches; one only")
    groups: dict = {}
    name = []
    for f in branches[0].split():
        m = read_nrml(
            job_ini.parent / f,
            rupture_mesh_spacing=oq.rupture_mesh_spacing,
            complex_fault_mesh_spacing=oq.complex_fault_mesh_spacing,
            width_of_mfd_bin=oq.width_of_mfd_bin,
            area_source_discretization=oq.area_source_discretization,
            investigation_time=oq.investigation_time,
        )
        for trt, srcs in m.groups.items():
            groups.setdefault(trt, []).extend(srcs)
        name.append(f)
    model = SourceModel(" + ".join(name), groups, oq.investigation_time, {})
    with quiet_engine():
        sitecol = readinput.get_site_collection(oq)
    arr = sitecol.array
    n = len(sitecol)
    sites = Sites(
        np.asarray(sitecol.lons, dtype=float),
        np.asarray(sitecol.lats, dtype=float),
        mu=1.0,
        rho_g=2650.0,
        water_table_depth=0.0,
        layer_depth=10.0,
        vs30=arr["vs30"],
        depth_km=np.asarray(sitecol.depths, dtype=float),
        z1pt0=arr["z1pt0"] if "z1pt0" in arr.dtype.names else None,
        z2pt5=arr["z2pt5"] if "z2pt5" in arr.dtype.names else None,
        vs30measured=bool(arr["vs30measured"][0]) if "vs30measured" in arr.dtype.names else False,
        names=tuple(f"{a:.5f},{b:.5f}" for a, b in zip(sitecol.lons, sitecol.lats, strict=True)),
    )
    maxd = {trt: d[-1][1] for trt, d in oq.maximum_distance.items()}
    if len(set(maxd.values())) != 1 or any(
        len({dist for _, dist in d}) != 1 for d in oq.maximum_distance.values()
    ):
        raise ValueError(f"{job_ini}: magnitude- or TRT-dependent maximum_distance")
    psd = oq.pointsource_distance
    psd = psd.get("default") if isinstance(psd, dict) else psd
    minmag = oq.minimum_magnitude
    minmag = minmag.get("default", 0) if isinstance(minmag, dict) else minmag
    levels = np.asarray(oq.imtls["PGA"], dtype=float)
    settings = HazardSettings(
        gmm=gmms,
        truncation_level=float(oq.truncation_level),
        maximum_distance_km=float(next(iter(maxd.values()))),
        pointsource_distance_km=float(psd) if psd else None,
        investigation_time=float(oq.investigation_time),
        prune=False,
        pga_levels_g=tuple(levels),
        fewsites=int(oq.max_sites_disagg),
        minimum_magnitude=float(minmag) if minmag else None,
        g=9.80665,
        mag_edges=(5.0,),
        dist_edges_km=(100.0,),
        eps_edges=(0.0,),
        curve_levels=(1.0,),
    )
    del n
    return JobInputs(model, sites, settings, levels, float(oq.investigation_time), job_ini)


def expected_curves(case_dir: str | os.PathLike, name: str | None = None):
    """(lon, lat, levels, PoEs (sites, levels)) of a QA case's expected PGA curve file."""
    case_dir = Path(case_dir)
    if name is None:
        files = sorted((case_dir / "expected").glob("hazard_curve*PGA*.csv"))
        files = [f for f in files if "shift" not in f.name and "fixed" not in f.name]
        if not files:
            raise ValueError(f"{case_dir}: no expected PGA hazard curve")
        path = files[0]
    else:
        path = case_dir / "expected" / name
    df = pd.read_csv(path, skiprows=1)
    cols = [c for c in df.columns if c.startswith("poe-")]
    levels = np.array([float(c[4:]) for c in cols])
    return df["lon"].to_numpy(), df["lat"].to_numpy(), levels, df[cols].to_numpy(dtype=float)


# their names before issue 23, for one release (seisliq.hazard.secondary)
_quiet, _check_job_xml = quiet_engine, check_job_xml
