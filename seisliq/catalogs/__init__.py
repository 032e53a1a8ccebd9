"""Liquefaction catalogs and case histories checked against the theory (the paper's Fig 5).

* :mod:`~seisliq.catalogs.observations`: the catalog schema, :func:`load_catalog` (validated
  pandas DataFrame), readers that map the published tables of ``../shared/data`` onto it;
* :mod:`~seisliq.catalogs.fig5`: which observations the buoyancy mechanism (eq 8) and the
  conventional one (e > 30 J m-3 by eq 6) explain, with counts and fractions;
* :mod:`~seisliq.catalogs.cases`: case histories (a_max, water table, layer depth, liquefied
  yes/no) against Γ_L of eq 3a, confusion matrices over μ, and Boulanger & Idriss (2014) via
  liquepy on the same cases;
* :mod:`~seisliq.catalogs.events`: QuakeML / ComCat CSV / event.json event lists, attached to
  observations and records by id or by time and place.

The shipped catalogs live in the repository's top-level ``catalogs/`` folder
(:func:`shipped_catalog_path`); :func:`build_shipped_catalogs` regenerates them from the shared
tables.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from .fig5 import fig5_check, fig5_summary
from .observations import (
    DISTANCE_TYPES,
    REQUIRED_COLUMNS,
    Imported,
    load_catalog,
    read_hu2021_sites,
    read_max_distance_compilation,
    validate_catalog,
    write_catalog,
)
from .runs import CaseScan, CatalogCheck, check_catalogs, json_value, scan_cases

__all__ = [
    "DISTANCE_TYPES",
    "REQUIRED_COLUMNS",
    "SHIPPED",
    "CaseScan",
    "CatalogCheck",
    "Imported",
    "build_shipped_catalogs",
    "check_catalogs",
    "farthest_per_event",
    "fig5_check",
    "fig5_summary",
    "json_value",
    "load_catalog",
    "read_hu2021_sites",
    "read_max_distance_compilation",
    "scan_cases",
    "shipped_catalog_path",
    "validate_catalog",
    "write_catalog",
]

#: shipped catalog name -> (shared file it is built from, relative to shared/data)
SHIPPED = {
    "farthest_liquefaction_sites": "catalogs/liquefaction_max_distance.csv",
    "hu2021_farthest_gravelly_sites": "case_histories/hu2021_gravelly_liquefaction_cases.csv",
}


def shipped_catalog_path(name: str, root: str | os.PathLike | None = None) -> Path:
    """Path of a shipped catalog: ``catalogs/<name>.csv`` of the repository (or of ``root``)."""
    if name not in SHIPPED:
        raise ValueError(f"name must be one of {sorted(SHIPPED)}, got {name!r}")
    base = Path(root) if root is not None else Path(__file__).resolve().parents[2] / "catalogs"
    return base / f"{name}.csv"


def farthest_per_event(sites: pd.DataFrame) -> pd.DataFrame:
    """The farthest liquefied site of every event (Wang 2007's Fig 1 plots such sites).

    Events are grouped by name and magnitude; sources of the selected rows are kept, and the
    note records how many liquefied sites of the event the table holds.
    """
    liq = sites[sites["liquefied"]]
    rows = []
    for (_, _), grp in liq.groupby(["event", "magnitude"], sort=False):
        far = grp.loc[grp["distance_km"].idxmax()].copy()
        dates = sorted(grp["date"].dropna().dt.strftime("%Y-%m-%d").unique())
        far["note"] = (
            f"farthest of {len(grp)} liquefied cases of this event in the table; "
            f"{far['note']}"
            + (f"; the table lists dates {', '.join(dates)}" if len(dates) > 1 else "")
        )
        rows.append(far)
    out = pd.DataFrame(rows).drop(columns=["catalog"]).reset_index(drop=True)
    return out


def build_shipped_catalogs(
    shared_data: str | os.PathLike, out_dir: str | os.PathLike | None = None
) -> dict[str, Imported]:
    """Regenerate the shipped catalogs from ``shared/data`` (atomic writes).

    * ``farthest_liquefaction_sites``: the epicentral, Mw rows of the hand compilation
      ``catalogs/liquefaction_max_distance.csv`` (:func:`read_max_distance_compilation`);
    * ``hu2021_farthest_gravelly_sites``: the farthest liquefied case per earthquake of Hu et al.
      (2021) (:func:`read_hu2021_sites`, :func:`farthest_per_event`).

    Returns the imported tables (with the rejected rows) by name.
    """
    shared = Path(shared_data)
    done = {}
    comp = read_max_distance_compilation(shared / SHIPPED["farthest_liquefaction_sites"])
    write_catalog(comp.catalog, shipped_catalog_path("farthest_liquefaction_sites", out_dir))
    done["farthest_liquefaction_sites"] = comp
    hu = read_hu2021_sites(shared / SHIPPED["hu2021_farthest_gravelly_sites"])
    far = validate_catalog(farthest_per_event(hu.catalog), "hu2021_farthest_gravelly_sites")
    write_catalog(far, shipped_catalog_path("hu2021_farthest_gravelly_sites", out_dir))
    done["hu2021_farthest_gravelly_sites"] = Imported(far, hu.rejected)
    return done
