"""Engineering Strong Motion database (ESM, INGV/ORFEUS) ASCII files.

Reference: Luzi et al. (2016), "The Engineering Strong-Motion Database: a platform to access
pan-European accelerometric data", Seismol. Res. Lett. 87(4), 987-997,
doi:10.1785/0220150278; the header is the ITACA/ESM ``DYNA 1.2`` ``KEY: value`` format.

One component a file: 64 ``KEY: value`` lines (``NETWORK``, ``STATION_CODE``,
``STATION_LATITUDE_DEGREE``, ``LOCATION``, ``STREAM`` -- the SEED channel --,
``DATE_TIME_FIRST_SAMPLE_YYYYMMDD_HHMMSS``, ``SAMPLING_INTERVAL_S``, ``NDATA``, ``UNITS``,
``DATA_TYPE``, ``PGA_CM/S^2``, the event, the processing: ``BASELINE_CORRECTION``,
``FILTER_TYPE``, ``LOW_CUT_FREQUENCY_HZ``), then one sample a line. A file with a filter or a
baseline correction (the database's ``C`` files, "processed") is ``corrected``; one without
(``U``, "unprocessed") is ``uncorrected``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._common import (
    ACCELERATION_UNITS,
    LAST_NUMBER_PEERS,
    FormatError,
    NotATimeSeries,
    check_last_number,
    event_dict,
    half_unit,
    make_trace,
    read_lines,
)

if TYPE_CHECKING:
    from obspy import Stream

NAME = "ESM"
AGENCY = "Engineering Strong Motion database (INGV/ORFEUS)"
_KEY = re.compile(r"^\s*([A-Za-z0-9_/^.\-]+)\s*:\s*(.*?)\s*$")
_REQUIRED = (
    "NETWORK",
    "STATION_CODE",
    "STREAM",
    "DATE_TIME_FIRST_SAMPLE_YYYYMMDD_HHMMSS",
    "SAMPLING_INTERVAL_S",
    "NDATA",
    "UNITS",
)


def sniff(head: bytes) -> bool:
    """ESM: the file starts with ``EVENT_NAME:`` and has ``HEADER_FORMAT: DYNA`` or the
    ESM station keys in its first lines."""
    text = head.decode("latin-1")
    return text.startswith("EVENT_NAME:") and "STATION_CODE:" in text and "NDATA:" in text


def _number(header: dict, key: str, required: bool = False) -> float:
    value = header.get(key, "").strip()
    if not value:
        if required:
            raise FormatError(f"ESM header {key} is empty")
        return math.nan
    try:
        return float(value)
    except ValueError:
        raise FormatError(f"ESM header {key}: {value!r} is not a number") from None


def read(path: str | Path) -> Stream:
    """Stream of one ESM component in m s-2 (module docstring)."""
    from obspy import Stream

    lines = read_lines(path, NAME)
    header, k = _header(lines)
    units, factor = _units(header)
    npts = int(_number(header, "NDATA", True))
    delta = _number(header, "SAMPLING_INTERVAL_S", True)
    values = _samples(lines[k:], npts)
    start = _time(header, "DATE_TIME_FIRST_SAMPLE_YYYYMMDD_HHMMSS")
    lat = _number(header, "STATION_LATITUDE_DEGREE")
    lon = _number(header, "STATION_LONGITUDE_DEGREE")
    coords = (lat, lon, _number(header, "STATION_ELEVATION_M")) if math.isfinite(lat) else None
    channel = header["STREAM"].strip().upper()
    if not re.fullmatch(r"[A-Z]{2}[A-Z0-9]", channel):
        raise FormatError(f"ESM STREAM {channel!r} is not a SEED channel code")
    filtered = bool(header.get("FILTER_TYPE", "").strip()) or (
        "REMOVED" in header.get("BASELINE_CORRECTION", "").upper()
    )
    pga_text = header.get("PGA_CM/S^2", "").strip()
    pga = _number(header, "PGA_CM/S^2")  # FormatError naming the key when not a number
    return Stream(
        [
            make_trace(
                values * factor,
                network=header["NETWORK"].strip(),
                station=header["STATION_CODE"].strip(),
                location=header.get("LOCATION", "").strip(),
                channel=channel,
                delta=delta,
                starttime=start,
                fmt=NAME,
                agency=AGENCY,
                processing="corrected" if filtered else "uncorrected",
                scale=f"{units} x {factor:g}",
                header_peak=abs(pga) * factor if pga_text else None,
                header_peak_atol=half_unit(pga_text) * factor if pga_text else 0.0,
                header_peak_source="PGA_CM/S^2",
                coordinates=coords,
                header_event=_event(header),
                start_time_known=True,
                start_time_source="DATE_TIME_FIRST_SAMPLE_YYYYMMDD_HHMMSS",
                notes=[],
                extra={"stated_npts": npts},
            )
        ]
    )


def _header(lines: list[str]) -> tuple[dict[str, str], int]:
    """The ``KEY: value`` lines (keys upper case) and the index of the first sample line."""
    k = next((i for i, line in enumerate(lines) if _KEY.match(line) is None), len(lines))
    header = {m.group(1).upper(): m.group(2) for m in map(_KEY.match, lines[:k])}
    missing = [key for key in _REQUIRED if key not in header]
    if missing:
        raise FormatError(f"ESM header lacks {', '.join(missing)} (cut short or not ESM)")
    kind = header.get("DATA_TYPE", "ACCELERATION").strip().upper()
    if kind != "ACCELERATION":
        raise NotATimeSeries(f"ESM file of {kind.lower()}, not acceleration")
    return header, k


def _units(header: dict[str, str]) -> tuple[str, float]:
    units = header["UNITS"].strip().lower().replace("^", "").replace(" ", "")
    units = {"cm/s/s": "cm/s2", "m/s/s": "m/s2", "cm/sec2": "cm/s2"}.get(units, units)
    if units not in ("cm/s2", "m/s2", "gal"):
        raise FormatError(f"ESM UNITS {header['UNITS']!r} is not an acceleration unit")
    return units, ACCELERATION_UNITS[units]


def _samples(body: list[str], npts: int) -> np.ndarray:
    """The ``npts`` samples (one or more a line); a file cut inside its last one is refused."""
    tokens = " ".join(body).split()
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError as exc:
        raise FormatError(f"ESM samples: {exc}") from None
    if values.size != npts:
        raise FormatError(f"ESM file holds {values.size} samples, NDATA says {npts} (cut short?)")
    if not np.all(np.isfinite(values)):
        raise FormatError("ESM samples: non-finite values")
    check_last_number(tokens[-1], tokens[-1 - LAST_NUMBER_PEERS : -1], "ESM samples")
    return values


def _time(header: dict[str, str], key: str):
    """UTCDateTime of a ``YYYYMMDD_HHMMSS[.s]`` key; FormatError naming it when impossible."""
    from obspy import UTCDateTime

    stamp = header[key].strip()
    m = re.fullmatch(r"(\d{4})(\d{2})(\d{2})_(\d{2})(\d{2})(\d{2}(?:\.\d*)?)", stamp)
    if m is None:
        raise FormatError(f"ESM {key} {stamp!r} is not YYYYMMDD_HHMMSS")
    try:
        return UTCDateTime(*(int(x) for x in m.groups()[:5])) + float(m.group(6))
    except ValueError as exc:
        raise FormatError(f"ESM {key} {stamp!r} is not a time: {exc}") from None


def _event(header: dict[str, str]) -> dict:
    """The header's earthquake; an origin date or time that is not one is left unknown."""
    from obspy import UTCDateTime

    ev_date = header.get("EVENT_DATE_YYYYMMDD", "").strip()
    ev_time = header.get("EVENT_TIME_HHMMSS", "").strip()
    origin = None
    if re.fullmatch(r"\d{8}", ev_date) and re.fullmatch(r"\d{6}(?:\.\d*)?", ev_time):
        try:
            origin = UTCDateTime(f"{ev_date}T{ev_time}")
        except ValueError:
            origin = None
    mw, ml = _number(header, "MAGNITUDE_W"), _number(header, "MAGNITUDE_L")
    return event_dict(
        time=origin,
        latitude=_number(header, "EVENT_LATITUDE_DEGREE"),
        longitude=_number(header, "EVENT_LONGITUDE_DEGREE"),
        depth_km=_number(header, "EVENT_DEPTH_KM"),
        magnitude=mw if math.isfinite(mw) else ml if math.isfinite(ml) else None,
        magnitude_type="Mw" if math.isfinite(mw) else "ML" if math.isfinite(ml) else None,
    )
