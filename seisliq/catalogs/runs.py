"""What ``seisliq catalog check`` and ``seisliq catalog cases`` compute, as library calls.

:func:`check_catalogs` runs the Fig 5 check of catalog files and returns the rows, the
per-catalog summary and the settings (:class:`CatalogCheck`); :func:`scan_cases` scans μ over a
case-history table (confusion matrices, AUC, the best μ; Boulanger & Idriss 2014 beside it when
the table has their inputs) and returns :class:`CaseScan`. The command prints these; both
objects give the command's ``--json`` output with :meth:`to_json`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import G
from ..materials import Soil
from ..seismic import PAPER_EQ6, WANG2007
from .cases import CASE_KINDS, CaseTable, bi2014_predict, confusion, read_cases, roc_auc
from .fig5 import fig5_check, fig5_summary
from .observations import load_catalog
from .validation import bootstrap_interval, case_score

__all__ = [
    "THRESHOLD_NAMES",
    "CaseScan",
    "CatalogCheck",
    "bi2014_comparison",
    "check_catalogs",
    "json_value",
    "scan_cases",
]

#: The threshold options, as the output names them.
THRESHOLD_NAMES = {"paper": "eq 3a", "effective_stress": "mu sigma'_v/sigma_v", "box": "mu"}
#: Eq 6's constants by the name of the option.
LAWS = {"paper": PAPER_EQ6, "wang2007": WANG2007}


def json_value(value):
    """``value`` as JSON can hold it: NaN and ±inf become None, NumPy scalars Python ones."""
    if isinstance(value, float | np.floating) and not np.isfinite(value):
        return None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _clean(d: dict) -> dict:
    return {k: json_value(v) for k, v in d.items()}


@dataclass
class CatalogCheck:
    """The Fig 5 check of some catalogs: rows per catalog, the summaries and the settings."""

    checked: dict[str, pd.DataFrame]
    per_catalog: pd.DataFrame
    overall: dict
    settings: dict

    def to_json(self) -> dict:
        """The ``seisliq catalog check --json`` document."""
        out = {**_clean(self.overall), **self.settings}
        records = self.per_catalog.to_dict(orient="records")
        out["catalogs"] = {
            name: _clean(r) for name, r in zip(self.per_catalog.index, records, strict=True)
        }
        return out


def check_catalogs(
    paths: list[str | os.PathLike],
    soil: Soil,
    *,
    depth_km: float = 0.0,
    use_catalog_depth: bool = False,
    g: float | None = None,
    law: str = "paper",
    frequency_law: str = "paper",
    threshold: str = "paper",
) -> CatalogCheck:
    """The Fig 5 check (:func:`~seisliq.catalogs.fig5.fig5_check`) of each catalog file."""
    g = G if g is None else g
    if not g > 0:
        raise ValueError(f"g out of domain: allowed > 0 m s-2, got {g}")
    if law not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    checked = {}
    for path in paths:
        cat = load_catalog(path)
        checked[cat["catalog"].iloc[0] if len(cat) else Path(path).stem] = fig5_check(
            cat,
            soil,
            depth_km=depth_km,
            use_catalog_depth=use_catalog_depth,
            g=g,
            law=LAWS[law],
            frequency_law=frequency_law,
            threshold=threshold,
        )
    rows = pd.concat(checked.values(), ignore_index=True)
    settings = {
        "soil": soil.name,
        "mu": soil.mu,
        "rho_g": soil.rho_g,
        "gamma_l": soil.gamma_l if threshold == "paper" else soil.threshold(threshold),
        "depth_km": depth_km,
        "catalog_depth": use_catalog_depth,
        "g": g,
        "law": law,
        "frequency_law": frequency_law,
        "threshold": threshold,
    }
    overall = fig5_summary(rows, by=None).to_dict(orient="records")[0]
    return CatalogCheck(checked, fig5_summary(rows), overall, settings)


@dataclass
class CaseScan:
    """The μ scan of a case-history table: one confusion matrix per μ, and the summary."""

    table: CaseTable
    scan: pd.DataFrame
    summary: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The ``seisliq catalog cases --json`` document."""
        return _clean(self.summary)


def _mu_grid(mu_min: float, mu_max: float, mu_step: float) -> np.ndarray:
    if not (0 <= mu_min < mu_max) or not mu_step > 0:
        raise ValueError("need 0 <= mu_min < mu_max and mu_step > 0")
    return np.round(np.arange(mu_min, mu_max + 0.5 * mu_step, mu_step), 10)


def scan_cases(
    path: str | os.PathLike,
    kind: str,
    *,
    mu_min: float = 0.02,
    mu_max: float = 1.5,
    mu_step: float = 0.01,
    threshold: str = "paper",
    rd: bool = False,
    msf: bool = False,
    rho_g: float = 2650.0,
) -> CaseScan:
    """Γ against Γ_L over μ on a case-history table (``kind`` one of
    :data:`~seisliq.catalogs.cases.CASE_KINDS`): the confusion matrix at each μ, the AUC of
    the buoyancy score, the best μ (balanced accuracy), and Boulanger & Idriss (2014) on the
    same cases when ``kind`` is ``"bi2014"``."""
    if kind not in CASE_KINDS:
        raise ValueError(f"kind must be one of {', '.join(CASE_KINDS)}, got {kind!r}")
    if threshold not in THRESHOLD_NAMES:
        raise ValueError(f"threshold must be one of {', '.join(THRESHOLD_NAMES)}")
    mus = _mu_grid(mu_min, mu_max, mu_step)
    table = read_cases(path, kind)
    cases = table.cases
    score = case_score(cases, threshold=threshold, rd=rd, msf=msf, rho_g=rho_g)
    obs = cases["liquefied"].to_numpy(bool)
    scan = pd.DataFrame([confusion(obs, score > m) for m in mus], index=pd.Index(mus, name="mu"))
    best = scan["balanced_accuracy"].idxmax()
    summary = {
        "table": str(path),
        "kind": kind,
        "threshold": threshold,
        "demand": "a_max" + (" r_d" if rd else "") + (" / MSF" if msf else ""),
        "n_cases": len(cases),
        "n_rejected": len(table.rejected),
        "n_liquefied": int(obs.sum()),
        "auc_buoyancy_score": roc_auc(obs, score),
        "best_mu": float(best),
        "buoyancy_at_best_mu": _clean(scan.loc[[best]].to_dict(orient="records")[0]),
        "buoyancy_at_mu_0.2_clay": _clean(confusion(obs, score > 0.2)),
    }
    if kind == "bi2014":
        bi = bi2014_predict(cases)
        summary["bi2014"] = _clean(confusion(obs, bi["predicted"].to_numpy(bool)))
        summary["auc_bi2014_score"] = roc_auc(obs, -bi["fs"].to_numpy(float))
    return CaseScan(table, scan, summary)


def bi2014_comparison(cases: pd.DataFrame, *, bootstrap: int = 2000, seed: int = 0) -> dict:
    """Boulanger & Idriss (2014), computed with liquepy, on the cases of a ``bi2014`` table:
    the AUC of −FS and the balanced accuracy of FS < 1, each with its bootstrap 95 % interval
    (no fitted parameter). Raises ``ValueError`` when liquepy is absent."""
    bi = bi2014_predict(cases)
    obs = cases["liquefied"].to_numpy(bool)
    score = -bi["fs"].to_numpy(float)
    ci = bootstrap_interval(obs, score, -1.0, n=bootstrap, seed=seed)
    cm = confusion(obs, bi["predicted"].to_numpy(bool))
    return {
        "auc": roc_auc(obs, score),
        "auc_interval": tuple(ci["auc"]),
        "balanced_accuracy": cm["balanced_accuracy"],
        "balanced_accuracy_interval": tuple(ci["balanced_accuracy"]),
    }
