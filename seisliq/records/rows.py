"""One record's rows of the tables: its metrics and provenance (records), one per component.

The record's shaking is that of its horizontals: the largest PGA, PGV, significant duration
and Arias intensity, and their geometric means; the dominant frequency is the peak of the
quadratic mean of the horizontals' smoothed spectra, T_m the Rathje mean period of their pooled
spectra (:mod:`seisliq.records.metrics`). The columns come in groups: identity, shaking,
station and event, provenance.
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import G
from .metrics import Processing, component_metrics, peak_frequency
from .reading import Record, hypocentral_km

__all__ = ["HEADER_PGA_RTOL", "record_metrics"]

#: Relative difference of PGA and the header's stated peak beyond which a note says so (the
#: baseline removal moves a peak by up to a few 0.1 %; V0 counts keep their offset).
HEADER_PGA_RTOL = 0.01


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
