"""Strong-motion records: from accelerograms to Γ, PGV, energy density and a verdict.

The reader registry (:mod:`~seisliq.records.readers`: one module per format) reads the files;
:mod:`~seisliq.records.units` turns each trace into acceleration [m s-2] or refuses it;
:mod:`~seisliq.records.metrics` computes PGA, PGV, dominant frequency, mean period, significant
duration; :mod:`~seisliq.records.compare` checks them against the paper's eqs 1, 5, 6 and 7;
:func:`process_records` runs a batch into tables; :func:`run_records` runs a
:class:`RecordsRequest` (what ``seisliq records`` asks) and writes them.
"""

from ..events import Event, match_event, read_catalog, read_events
from . import _obspy  # noqa: F401  (first: ObsPy with its import-time warning filtered)
from .batch import BatchResult, process_records, write_csv
from .compare import compare_with_theory
from .metrics import ComponentMetrics, Processing, component_metrics, konno_ohmachi
from .reading import Component, Problem, Record, read_folder
from .request import RecordsRequest, RecordsRun, run_records
from .rows import record_metrics
from .units import UnitError, UserUnits

__all__ = [
    "BatchResult",
    "Component",
    "ComponentMetrics",
    "Event",
    "Problem",
    "Processing",
    "Record",
    "RecordsRequest",
    "RecordsRun",
    "UnitError",
    "UserUnits",
    "compare_with_theory",
    "component_metrics",
    "konno_ohmachi",
    "match_event",
    "process_records",
    "read_catalog",
    "read_events",
    "read_folder",
    "record_metrics",
    "run_records",
    "write_csv",
]
