r"""The engine's event-based liquefaction beside seisliq's classical integral (the check of
:mod:`seisliq.hazard.secondary`).

:func:`engine_event_based` runs the installed OpenQuake engine's ``event_based`` calculator in
this process (:func:`seisliq.groundmotion.engine_check.engine_session`: a temporary data
folder and job database, tasks in this process) on a copy of a job with secondary perils, with
the number of stochastic event sets, the perils and the GMM logic tree changed as asked, and
returns its ground-motion fields with the perils' ``LiqProb`` per event and site.

:func:`event_rates` turns them into the Monte-Carlo estimates of the classical quantities, with
their standard errors: with ``E`` effective years (``ses_per_logic_tree_path`` x investigation
time), the count N(p) of events whose LiqProb at the site exceeds p is a sum over ruptures of
their Poisson numbers of occurrences (at ``truncation_level = 0`` each occurrence gives the
same field), so N is Poisson: λ̂(p) = N / E with standard error √N / E (relative 1/√N: 5 %
needs N ≥ 400). The rate of liquefaction λ̂ = Σ_events LiqProb / E has the standard error
√(Σ LiqProb²) / E (a compound Poisson sum).
"""

from __future__ import annotations

import configparser
import logging
import os
import shutil
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..groundmotion.engine_check import engine_session, run_job
from ..groundmotion.gmm import import_hazardlib
from .settings import MAX_TRUNCATION_LEVEL

__all__ = ["cali_job", "engine_event_based", "event_rates"]


def cali_job() -> Path:
    """The engine's Cali liquefaction job shipped in its wheel
    (``openquake/qa_tests_data/event_based/case_26/job_liq.ini``)."""
    import openquake.qa_tests_data.event_based as qa

    return Path(qa.__file__).resolve().parent / "case_26" / "job_liq.ini"


def _gmm_logic_tree(gmm: Mapping[str, str]) -> str:
    sets = "\n".join(
        f"""  <logicTreeBranchingLevel branchingLevelID="bl{i}">
   <logicTreeBranchSet branchSetID="bs{i}" uncertaintyType="gmpeModel"
       applyToTectonicRegionType="{trt}">
    <logicTreeBranch branchID="b{i}">
     <uncertaintyModel>{name}</uncertaintyModel>
     <uncertaintyWeight>1.0</uncertaintyWeight>
    </logicTreeBranch>
   </logicTreeBranchSet>
  </logicTreeBranchingLevel>"""
        for i, (trt, name) in enumerate(gmm.items())
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<nrml xmlns:gml="http://www.opengis.net/gml" '
        'xmlns="http://openquake.org/xmlns/nrml/0.4">\n'
        f' <logicTree logicTreeID="lt1">\n{sets}\n </logicTree>\n</nrml>\n'
    )


def write_job(
    job_ini: str | os.PathLike,
    folder: str | os.PathLike,
    *,
    ses: int | None = None,
    perils: Sequence[str] | None = None,
    gmm: Mapping[str, str] | None = None,
    seed: int | None = None,
    truncation: float | None = None,
) -> Path:
    """A copy of the job's folder in ``folder`` with the job changed: ``ses`` stochastic event
    sets, secondary ``perils`` (names; their parameters the engine's defaults but HAZUS's
    ``map_proportion_flag`` = 1, as the Cali job), one GMM per TRT (``gmm``: TRT -> name),
    ``seed`` the random seed, ``truncation`` the ``truncation_level``. Returns the new job
    file."""
    src = Path(job_ini).resolve()
    dest = Path(folder) / src.parent.name
    shutil.copytree(
        src.parent, dest, ignore=shutil.ignore_patterns("expected", "__pycache__", "*.pyc")
    )
    cp = configparser.ConfigParser(interpolation=None)
    cp.optionxform = str
    cp.read(src, encoding="utf-8")

    def put(key, value):
        for section in cp.sections():
            if cp.has_option(section, key):
                cp.set(section, key, value)
                return
        cp.set(cp.sections()[0], key, value)

    if ses is not None:
        if not (isinstance(ses, int) and 1 <= ses < 2**32):
            raise ValueError(f"ses out of domain: allowed a whole number 1 to 2^32, got {ses!r}")
        put("ses_per_logic_tree_path", str(ses))
    if seed is not None:
        put("random_seed", str(int(seed)))
        put("ses_seed", str(int(seed)))
    if truncation is not None:
        if not (isinstance(truncation, int | float) and 0 <= truncation <= MAX_TRUNCATION_LEVEL):
            raise ValueError(
                f"truncation out of domain: allowed 0 to {MAX_TRUNCATION_LEVEL:g}, got "
                f"{truncation!r}"
            )
        put("truncation_level", repr(float(truncation)))
    if perils is not None:
        put("secondary_perils", ", ".join(perils))
        params = [
            '{"map_proportion_flag": 1}' if p == "HazusLiquefaction" else "{}" for p in perils
        ]
        put("sec_peril_params", "[" + ", ".join(params) + "]")
    if gmm is not None:
        (dest / "seisliq_gmm_lt.xml").write_text(_gmm_logic_tree(gmm))
        put("gsim_logic_tree_file", "seisliq_gmm_lt.xml")
    put("export_dir", str(dest))
    out = dest / "job_seisliq.ini"
    with open(out, "w", encoding="utf-8") as fh:
        cp.write(fh)
    return out


def engine_event_based(
    job_ini: str | os.PathLike,
    *,
    ses: int | None = None,
    perils: Sequence[str] | None = None,
    gmm: Mapping[str, str] | None = None,
    seed: int | None = None,
    truncation: float | None = None,
) -> dict:
    """The engine's event-based run of the job (module docstring; arguments of
    :func:`write_job`).

    Returns
    -------
    dict: ``lon``, ``lat`` (the engine's sites, its site order), ``gmf`` (a DataFrame: sid,
    eid, rlz, year (1 to the effective years), PGA [g] and ``<peril>_LiqProb`` per event and
    site, the rows the engine keeps),
    ``effective_years`` (ses x investigation time per realization), ``events`` (number),
    ``ruptures``, ``weights`` (per realization), ``hcurves`` ({column: (levels, PoEs (S, R,
    L))} of the engine's own ``hcurves-stats`` mean, when it built them) and ``seconds`` (the
    calculation alone).
    """
    import_hazardlib()  # hazardlib's models imported once, their import-time file leaks absorbed

    with tempfile.TemporaryDirectory(prefix="seisliq-eb-") as tmp:
        job = write_job(
            job_ini, tmp, ses=ses, perils=perils, gmm=gmm, seed=seed, truncation=truncation
        )
        with engine_session():
            level = logging.root.manager.disable
            logging.disable(logging.WARNING)
            try:
                t0 = time.perf_counter()
                ds = run_job(job)
                seconds = time.perf_counter() - t0
            finally:
                logging.disable(level)
            try:
                oq = ds["oqparam"]
                sitecol = ds["sitecol"]
                events = ds["events"][:]
                gmf = ds.read_df("gmf_data")
                gmf["rlz"] = events["rlz_id"][gmf["eid"].to_numpy()]
                gmf["year"] = events["year"][gmf["eid"].to_numpy()]
                hcurves = {}
                if "hcurves-stats" in ds:
                    hc = ds["hcurves-stats"][:, 0]  # (S, C, L): the mean
                    names = list(oq.imtls) + list(oq.sec_imts)
                    for c, name in enumerate(names):
                        if name in oq.sec_imts:
                            col = gmf[name].to_numpy()
                            lo = col.min() + 1e-10
                            hi = col.max() + 2e-10
                            from openquake.hazardlib import valid

                            levels = np.asarray(valid.logscale(lo, hi, hc.shape[2]))
                            hcurves[name] = (levels, np.asarray(hc[:, c]))
                out = {
                    "lon": np.asarray(sitecol.lons),
                    "lat": np.asarray(sitecol.lats),
                    "gmf": gmf,
                    "effective_years": float(oq.investigation_time * oq.ses_per_logic_tree_path),
                    "events": len(events),
                    "ruptures": len(ds["ruptures"]),
                    "weights": np.asarray(ds["weights"][:], dtype=float),
                    "hcurves": hcurves,
                    "seconds": seconds,
                }
            finally:
                ds.close()
    return out


def event_rates(
    run: Mapping,
    column: str,
    levels: Sequence[float],
    *,
    rlz: int | None = None,
    batches: int = 20,
) -> dict[str, np.ndarray]:
    """The Monte-Carlo rates of an :func:`engine_event_based` run per site (module docstring).

    ``column`` the peril's output (``HazusLiquefaction_LiqProb``), ``levels`` p of the
    exceedance (LiqProb > p), ``rlz`` one realization (None: every event, a run with one),
    ``batches`` the number of batches of years of the second error estimate.

    Returns
    -------
    dict: ``rate`` (S,) Σ LiqProb / E and ``rate_se`` its standard error; ``count`` (S, L) the
    events with LiqProb > p, ``rate_exceedance`` N / E and ``rate_exceedance_se`` √N / E;
    ``rate_exceedance_se_batches`` the standard error from the scatter of the rates of
    ``batches`` equal spans of years (events fall in uniformly drawn years, so the batches are
    independent), a check of the Poisson error.
    """
    gmf = run["gmf"]
    if rlz is not None:
        gmf = gmf[gmf["rlz"] == rlz]
    elif len(run["weights"]) > 1:
        raise ValueError("event_rates: the run has several realizations; give rlz")
    n = len(run["lon"])
    years = float(run["effective_years"])
    sid = gmf["sid"].to_numpy()
    p = gmf[column].to_numpy(dtype=np.float64)
    lv = np.asarray(levels, dtype=np.float64)
    count = np.stack([np.bincount(sid, weights=(p > q), minlength=n) for q in lv], axis=1)
    if not (isinstance(batches, int) and batches >= 2):
        raise ValueError(f"batches out of domain: allowed a whole number >= 2, got {batches!r}")
    span = max(int(years), 1)  # realization r's events fall in years r span + 1 .. (r + 1) span
    year = (gmf["year"].to_numpy().astype(np.int64) - 1) % span
    b = np.minimum(year * batches // span, batches - 1)
    per = np.zeros((batches, n, lv.size))
    for j, q in enumerate(lv):
        hit = p > q
        per[:, :, j] = np.bincount(b[hit] * n + sid[hit], minlength=batches * n).reshape(
            batches, n
        )
    per /= years / batches
    se_batches = per.std(axis=0, ddof=1) / np.sqrt(batches)
    total = np.bincount(sid, weights=p, minlength=n)
    square = np.bincount(sid, weights=p * p, minlength=n)
    return {
        "rate": total / years,
        "rate_se": np.sqrt(square) / years,
        "count": count,
        "rate_exceedance": count / years,
        "rate_exceedance_se": np.sqrt(count) / years,
        "rate_exceedance_se_batches": se_batches,
    }
