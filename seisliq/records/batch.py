"""Batch processing: files and folders in, a table per record (and per component) out.

Every input file is accounted for: it feeds a record (its path is in the record's ``path``
column, components joined by ";") or it is listed in the report with a reason; StationXML and
catalogs are listed as ``metadata``. One file never stops the batch.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from tqdm import tqdm

from .. import theory
from .._checks import renamed_keywords
from .._io import atomic_write
from ..constants import G
from ..events import Event, read_events
from ..materials import Soil
from .compare import compare_with_theory, sinking_columns
from .formats import read_waveforms
from .memory import BASE_BYTES, default_budget, format_bytes
from .metrics import Processing, component_metrics, peak_frequency
from .reading import (
    META_SUFFIXES,
    Problem,
    Record,
    hypocentral_km,
    path_text,
    read_folder,
    read_metadata,
    scan_paths,
)
from .units import UserUnits

__all__ = ["BatchResult", "process_records", "record_metrics", "write_csv"]

#: Relative difference of PGA and the header's stated peak beyond which a note says so (the
#: baseline removal moves a peak by up to a few 0.1 %; V0 counts keep their offset).
HEADER_PGA_RTOL = 0.01
#: Columns of the event check and the agency's processing, after all others (issue 14).
EVIDENCE_COLUMNS = [
    "format",
    "processing",
    "event_check",
    "record_start_lag_s",
    "event_check_reason",
    "events_rejected",
]

#: Columns of the report: the file, what became of it, why, and the trace concerned.
REPORT_COLUMNS = ["path", "status", "reason", "trace_id"]
#: Columns the records table always has, in order (more follow).
RECORD_COLUMNS = [
    "path",
    "network",
    "station",
    "location",
    "sensor",
    "channels",
    "pga_m_s2",
    "gamma",
    "pgv_m_s",
    "energy_density_j_m3",
    "dominant_frequency_hz",
    "hypocentral_distance_km",
    "gamma_l",
    "regime",
]


@dataclass
class BatchResult:
    """Tables of a batch: ``records`` (one row per record), ``components`` (one row per
    component), ``report`` (files or traces that gave no record, and metadata used), and the
    number of input files."""

    records: object  # pandas.DataFrame
    components: object
    report: object
    files_in: int

    def accounted(self) -> bool:
        """True when every input file is in a record or in the report."""
        used = (
            {p for cell in self.records["path"] for p in cell.split(";")}
            if len(self.records)
            else set()
        )
        return len(used | set(self.report["path"])) == self.files_in


def _geomean(values: list[float]) -> float:
    vals = [v for v in values if np.isfinite(v)]
    if not vals:
        return math.nan
    if any(v == 0 for v in vals):
        return 0.0
    return float(np.exp(np.mean(np.log(vals))))


def record_metrics(
    record: Record, processing: Processing | None = None, g: float = G
) -> tuple[dict, list[dict]]:
    """Metrics of one record: a row dict for the record, and one per component.

    Largest-horizontal PGA, PGV, significant duration and Arias intensity, their geometric
    means over the horizontals; the dominant frequency is the peak of the quadratic mean of the
    horizontals' smoothed spectra, T_m the Rathje mean period of their pooled spectra.
    """
    processing = processing or Processing()
    metrics = {}
    comp_rows = []
    for c in record.components:
        metrics[c.trace_id] = m = component_metrics(c.acceleration, c.dt, processing)
        comp_rows.append(_component_row(c, m, g))
    hor = [metrics[c.trace_id] for c in record.horizontals]
    row = {
        **_identity_columns(record),
        **_shaking_columns(hor),
        **_station_event_columns(record),
        **_provenance_columns(record, comp_rows),
    }
    return row, comp_rows


def _component_row(c, m, g: float) -> dict:
    """The components table's row of component ``c`` with its metrics ``m``."""
    notes = list(c.notes)
    if c.header_pga and abs(m.pga - c.header_pga) > max(
        HEADER_PGA_RTOL * c.header_pga, c.header_pga_atol
    ):
        name = "Max. Acc." if c.file_format == "KNET" else "peak"
        notes.append(f"PGA differs from the header {name} {c.header_pga:.6g} m/s2")
    return {
        "path": c.path,
        "trace_id": c.trace_id,
        "network": c.network,
        "station": c.station,
        "location": c.location,
        "channel": c.channel,
        "orientation": c.orientation,
        "horizontal": c.horizontal,
        "format": c.file_format,
        "units_source": c.units_source,
        "processing": c.processing,
        "sampling_hz": 1.0 / c.dt,
        "npts": m.npts,
        "starttime": str(c.starttime),
        "pga_m_s2": m.pga,
        "gamma": m.pga / g,
        "header_pga_m_s2": c.header_pga if c.header_pga is not None else math.nan,
        "pgv_m_s": m.pgv,
        "dominant_frequency_hz": m.dominant_frequency,
        "mean_period_s": m.mean_period,
        "significant_duration_s": m.significant_duration,
        "arias_intensity_m_s": m.arias_intensity,
        "notes": "; ".join(notes),
    }


def _identity_columns(record: Record) -> dict:
    """Which sensor: files, station, channels, start, rate."""
    first = record.first
    return {
        "path": ";".join(c.path for c in record.components),
        "network": first.network,
        "station": first.station,
        "location": first.location,
        "sensor": first.sensor,
        "channels": ",".join(c.channel for c in record.components),
        "horizontal_channels": ",".join(c.channel for c in record.horizontals),
        "starttime": str(min(c.starttime for c in record.components)),
        "sampling_hz": 1.0 / first.dt,
    }


def _shaking_columns(hor: list) -> dict:
    """The shaking of the horizontals ``hor`` (their ComponentMetrics): peaks, geometric
    means, the dominant frequency of their quadratic-mean spectrum, the pooled mean period."""
    spectra = np.array([m.spectrum for m in hor])
    # quadratic mean over the horizontals where each is defined (NaN outside its pass band)
    ok = np.isfinite(spectra)
    n_ok = ok.sum(axis=0)
    power = np.where(ok, spectra, 0.0) ** 2
    quad = np.where(n_ok > 0, np.sqrt(power.sum(axis=0) / np.maximum(n_ok, 1)), np.nan)
    den = sum(m.tm_den for m in hor)
    t_m = sum(m.tm_num for m in hor) / den if den > 0 else math.nan
    return {
        "pga_m_s2": max(m.pga for m in hor),
        "pga_geomean_m_s2": _geomean([m.pga for m in hor]),
        "pgv_m_s": max(m.pgv for m in hor),
        "pgv_geomean_m_s": _geomean([m.pgv for m in hor]),
        "dominant_frequency_hz": _combined_peak(quad),
        "mean_period_s": t_m,
        "mean_frequency_hz": 1.0 / t_m if t_m > 0 else math.nan,
        "significant_duration_s": max(m.significant_duration for m in hor),
        "arias_intensity_m_s": max(m.arias_intensity for m in hor),
    }


def _station_event_columns(record: Record) -> dict:
    """The station's position, the earthquake assigned, and the distances."""
    ev = record.event
    r_hyp = hypocentral_km(record)
    return {
        "station_latitude": record.station_coords[0] if record.station_coords else math.nan,
        "station_longitude": record.station_coords[1] if record.station_coords else math.nan,
        "event_id": ev.id if ev else "",
        "event_time": str(ev.time) if ev else "",
        "event_latitude": ev.latitude if ev else math.nan,
        "event_longitude": ev.longitude if ev else math.nan,
        "event_depth_km": ev.depth_km if ev else math.nan,
        "magnitude": ev.magnitude if ev and ev.magnitude is not None else math.nan,
        "magnitude_type": (ev.magnitude_type or "") if ev else "",
        "event_source": record.event_source,
        "epicentral_distance_km": (
            record.epicentral_km if record.epicentral_km is not None else math.nan
        ),
        "hypocentral_distance_km": r_hyp if r_hyp is not None else math.nan,
    }


def _provenance_columns(record: Record, comp_rows: list[dict]) -> dict:
    """Where the numbers come from: units, flags, format, processing, the event check and
    the components' notes."""
    check = record.event_check
    return {
        "units_source": "; ".join(dict.fromkeys(c.units_source for c in record.components)),
        "flags": "; ".join(record.flags),
        "format": ",".join(dict.fromkeys(c.file_format for c in record.components)),
        "processing": ",".join(dict.fromkeys(c.processing for c in record.components)),
        "event_check": check.status if check else "",
        "record_start_lag_s": check.lag_s if check else math.nan,
        "event_check_reason": "; ".join(
            [*record.rejected_events] + ([check.reason] if check and check.usable else [])
        ),
        "events_rejected": ",".join(r.split(":", 1)[0] for r in record.rejected_events),
        "notes": "; ".join(
            dict.fromkeys(n for r in comp_rows if r["notes"] for n in [r["notes"]])
        ),
    }


def _combined_peak(quad: np.ndarray | None) -> float:
    if quad is None or not np.isfinite(quad).any() or not np.nanmax(quad) > 0:
        return math.nan
    return peak_frequency(quad)


def _usable_as_mw(magnitude_type: str) -> bool:
    """Eq 6 is written for Mw: a magnitude counts when its type is a moment magnitude, or when
    the catalog does not say (gmprocess event.json; flagged in ``magnitude_assumed_mw``).
    Known other types (the JMA Mj of K-NET headers, ML, mb, ...) do not."""
    t = magnitude_type.strip().lower()
    return t == "" or t.startswith("mw") or t == "m_w"


def _one_event_per_id(events: list[Event]) -> list[Event]:
    """``events`` with repeats of one event (the same id, time, place and magnitude, e.g. in
    two catalogs given) kept once; ValueError when one id names two different events."""
    seen: dict[str, Event] = {}
    out = []
    for ev in events:
        if not ev.id:
            out.append(ev)
            continue
        first = seen.get(ev.id)
        if first is None:
            seen[ev.id] = ev
            out.append(ev)
        elif first.replace(source=ev.source) != ev:
            raise ValueError(
                f"events: id {ev.id!r} names two different events ({first.source or 'given'}: "
                f"{first.time}, M {first.magnitude}; {ev.source or 'given'}: {ev.time}, "
                f"M {ev.magnitude}): duplicate ids refused"
            )
    return out


@renamed_keywords(depth="layer_depth")
def process_records(
    paths,
    soil: Soil,
    *,
    events: list[Event] | None = None,
    catalogs=(),
    inventories=(),
    user_units: UserUnits | None = None,
    processing: Processing | None = None,
    full_response: bool = False,
    frequency: str = "peak",
    layer_depth: float | None = None,
    immersed_fraction: float = 0.0,
    rho_b: float = 1030.0,
    progress: bool = False,
    threshold: str = "paper",
    memory: int | None = None,
) -> BatchResult:
    """Process files and folders of strong-motion records (see the package docstring).

    Parameters
    ----------
    paths : iterable of str or Path   files, or folders searched recursively
    soil : Soil                       the soil of the theory columns
    events : list of Event            events known in advance (e.g. built in code)
    catalogs : iterable of paths      catalog files (QuakeML, CSV, event JSON) for all records
    inventories : iterable of paths   StationXML files for all records (those found among
                                      ``paths`` are used too)
    user_units : UserUnits            units of data whose metadata do not fix them
    processing : Processing           processing parameters
    full_response : bool              remove the full StationXML response of accelerometers
    frequency : {"peak", "mean"}      the frequency of the theory checks (peak of the smoothed
                                      spectrum, or 1/T_m)
    layer_depth, immersed_fraction, rho_b
                                      see :func:`seisliq.records.compare.compare_with_theory`
    progress : bool                   show a tqdm progress bar on stderr
    threshold : str                   Γ_L's mechanism of the theory columns
                                      (:data:`seisliq.theory.THRESHOLDS`)
    memory : int                      memory budget [bytes] (default: half the RAM, at most
                                      4 GiB): a file or trace whose processing would pass it
                                      is refused in the report with the estimate
                                      (:mod:`seisliq.records.memory`)

    Returns
    -------
    BatchResult
    """
    if frequency not in ("peak", "mean"):
        raise ValueError(f"frequency must be 'peak' or 'mean', got {frequency!r}")
    processing = processing or Processing()
    budget = _checked_budget(memory)
    files, skipped = scan_paths(paths)
    if not files and not skipped:
        raise ValueError("paths: no file found")
    problems: list[Problem] = list(skipped)
    given_events = _given_events(events, catalogs, budget)
    inventory = _given_inventory(inventories, budget)
    inventory, folder_events, waveform_files = _sort_inputs(files, inventory, budget, problems)
    read = _Reading(inventory, user_units, processing, full_response, budget)
    rows, comp_rows = _process_folders(
        waveform_files, given_events, folder_events, read, progress, problems
    )
    theory_options = _Theory(soil, frequency, layer_depth, immersed_fraction, rho_b, threshold)
    return BatchResult(
        _records_table(rows, theory_options),
        pd.DataFrame(comp_rows),
        pd.DataFrame([vars(p) for p in problems], columns=REPORT_COLUMNS),
        len(files) + len(skipped),
    )


class _Reading(NamedTuple):
    """How every folder of a batch is read (:func:`seisliq.records.reading.read_folder`)."""

    inventory: object
    user_units: UserUnits | None
    processing: Processing
    full_response: bool
    budget: int


class _Theory(NamedTuple):
    """The options of the theory columns (:func:`compare_with_theory`)."""

    soil: Soil
    frequency: str
    layer_depth: float | None
    immersed_fraction: float
    rho_b: float
    threshold: str


def _checked_budget(memory: int | None) -> int:
    """The memory budget [bytes]: ``memory``, or the default; refused below BASE_BYTES."""
    budget = default_budget() if memory is None else int(memory)
    if budget < BASE_BYTES:
        raise ValueError(
            f"memory out of domain: allowed at least {format_bytes(BASE_BYTES)} (the "
            f"interpreter and its libraries), got {format_bytes(budget)}"
        )
    return budget


def _given_events(events, catalogs, budget: int) -> list[Event]:
    """The events given for every record (in code and in catalog files), once per id."""
    found = list(events or [])
    for cat in catalogs:
        found += read_events(cat, memory=budget)  # one that fails is an error
    return _one_event_per_id(found)


def _given_inventory(inventories, budget: int):
    """The StationXML inventories given for every record, merged (None without any)."""
    inventory = None
    for inv_path in inventories:
        kind, obj = read_metadata(Path(inv_path), budget)
        if kind != "inventory":
            raise ValueError(f"inventories: {inv_path} is not StationXML")
        inventory = obj if inventory is None else inventory + obj
    return inventory


def _sort_inputs(files: list[Path], inventory, budget: int, problems: list[Problem]):
    """Pass 1: the metadata among the inputs (StationXML for all records, catalogs for their
    folder's) and the waveform files by folder: (inventory, folder events, folder files).
    A file with a metadata suffix that is not metadata is tried as a waveform file."""
    folder_events: dict[Path, list[Event]] = defaultdict(list)
    waveform_files: dict[Path, list[Path]] = defaultdict(list)
    for f in files:
        if f.suffix.lower() not in META_SUFFIXES:
            waveform_files[f.parent].append(f)
            continue
        try:
            kind, obj = read_metadata(f, budget)
        except Exception as meta_exc:  # not metadata: maybe a waveform after all
            try:
                read_waveforms(f, budget)
            except ValueError:
                why = f"neither a waveform file nor metadata: {meta_exc}"
                problems.append(Problem(path_text(f), "error", why))
                continue
            waveform_files[f.parent].append(f)
            continue
        if kind == "inventory":
            inventory = obj if inventory is None else inventory + obj
            n = len(obj.get_contents()["channels"])
            problems.append(Problem(path_text(f), "metadata", f"StationXML, {n} channel(s)"))
        else:
            folder_events[f.parent] += obj
            problems.append(
                Problem(path_text(f), "metadata", f"event catalog, {len(obj)} event(s)")
            )
    return inventory, folder_events, waveform_files


def _process_folders(
    waveform_files, given_events, folder_events, read: _Reading, progress, problems
):
    """Pass 2: the records of each folder and their metrics rows (records, components); a
    record whose metrics fail is a report line per component."""
    rows, comp_rows = [], []
    bar = (
        tqdm(total=sum(len(v) for v in waveform_files.values()), unit="file") if progress else None
    )
    for folder in sorted(waveform_files):
        fl = waveform_files[folder]
        records, probs = read_folder(
            fl,
            inventory=read.inventory,
            events=given_events + folder_events.get(folder, []),
            user_units=read.user_units,
            processing=read.processing,
            full_response=read.full_response,
            memory=read.budget,
        )
        problems += probs
        for rec in records:
            try:
                row, crow = record_metrics(rec, read.processing)
            except Exception as exc:  # one record never stops the batch
                why = f"metrics: {type(exc).__name__}: {exc}"
                problems += [Problem(c.path, "refused", why, c.trace_id) for c in rec.components]
                continue
            rows.append(row)
            comp_rows += crow
        if bar is not None:
            bar.update(len(fl))
    if bar is not None:
        bar.close()
    return rows, comp_rows


def _records_table(rows: list[dict], opts: _Theory):
    """The records table: the metrics rows, the theory's columns (eqs 1, 5-8 and the sinking
    after the significant duration), in the order RECORD_COLUMNS, the rest, EVIDENCE_COLUMNS."""
    table = pd.DataFrame(rows)
    if not len(table):
        return pd.DataFrame(columns=RECORD_COLUMNS)
    f_col = "dominant_frequency_hz" if opts.frequency == "peak" else "mean_frequency_hz"
    usable = np.array([_usable_as_mw(t) for t in table["magnitude_type"]], dtype=bool)
    mw = np.where(usable, table["magnitude"], np.nan)
    table["magnitude_assumed_mw"] = (
        usable
        & (table["magnitude_type"] == "").to_numpy()
        & (np.isfinite(table["magnitude"].to_numpy()))
    )
    checks = compare_with_theory(
        table["pga_m_s2"].to_numpy(),
        table["pgv_m_s"].to_numpy(),
        table[f_col].to_numpy(),
        opts.soil,
        mw,
        table["hypocentral_distance_km"].to_numpy(),
        layer_depth=opts.layer_depth,
        immersed_fraction=opts.immersed_fraction,
        rho_b=opts.rho_b,
        threshold=opts.threshold,
    )
    table["gamma_geomean"] = table["pga_geomean_m_s2"] / G
    for k, v in checks.items():
        table[k] = v
    sink = sinking_columns(
        checks["gamma"],
        checks["gamma_l"],
        table[f_col].to_numpy(),
        table["significant_duration_s"].to_numpy(),
        opts.soil,
    )
    for k, v in sink.items():
        table[k] = v
    table["sinking_model"] = theory.DEM_RELAXATION.name
    table["soil"] = opts.soil.name
    table["theory_frequency"] = opts.frequency
    first = [c for c in RECORD_COLUMNS if c in table.columns]
    last = [c for c in EVIDENCE_COLUMNS if c in table.columns]
    middle = [c for c in table.columns if c not in first and c not in last]
    return table[first + middle + last]


def write_csv(frame, path: str | Path) -> Path:
    """Write a DataFrame to CSV atomically (a temporary file in the same folder, then
    ``os.replace``); empty cells for NaN. File names that are not UTF-8 are written with
    backslash escapes (``\\xff``) for their undecodable bytes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(
        path,
        lambda tmp: frame.to_csv(
            tmp, index=False, float_format="%.6g", encoding="utf-8", errors="backslashreplace"
        ),
    )
