"""USGS SMC strong-motion files (National Strong-Motion Project): V1 uncorrected, V2 corrected.

Description followed: USGS National Strong-Motion Project, "SMC- and BBF-format Data Files"
(https://escweb.wr.usgs.gov/nsmp-data/smcfmt.html, text version
https://escweb.wr.usgs.gov/nsmp-data/docs/smcfmt.txt): one time series a file, as 80-column
text -- 11 text header lines, 48 integers (8I10, 6 lines), 50 reals (5E15.7, 10 lines), the
comment lines, then the samples (8E10.4, 8 a line). The meaning of the header fields below is
the one D. M. Boore's SMC routines (``SMCRead``/``SMCWrite``, USGS) and the published NSMP
files use; only the table of contents and introduction of the description could be read here,
so each field used is listed with its position:

* text line 1: ``<code> <data type>`` -- 0 UNKNOWN, 1 UNCORRECTED ACCELEROGRAM, 2 CORRECTED
  ACCELEROGRAM, 3 VELOCITY, 4 DISPLACEMENT, 5 RESPONSE SPECTRA (and FOURIER AMPLITUDE
  SPECTRA); line 3: the station code (first word);
* integers (1-based): 1 the null value (``-32768``), 2 year, 3 day of the year, 4 hour,
  5 minute, 6 second, 7 millisecond of the first sample (UTC), 13 sensor inclination from the
  vertical (0 up, 180 down, 90 horizontal), 14 horizontal azimuth [degrees E of N], 16 number
  of comment lines, 17 number of samples, 18 problem flag (1: the agency flags the record),
  19 structure type (null: free field), 30 station number, 47 data precision (8: samples in
  5E14.7, 5 a line, else 8E10.4);
* reals (1-based): 1 the null value (``1.7E+38``), 2 samples per second (the null value:
  unevenly sampled, refused), 3-5 epicentre latitude, longitude [degrees], depth [km], 6-8
  moment, surface-wave and local magnitudes, 11-13 station latitude, longitude [degrees],
  elevation [m], 30 and 32 the maximum and minimum of the samples.

Assumptions: samples are in cm s-2 (the SMC time series are in cm and seconds); longitudes are
east-positive as written (no sign is changed); the integer start time is the time of the first
sample. Velocity, displacement and spectra files hold no acceleration: refused as
:class:`NotATimeSeries`.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._common import (
    ACCELERATION_UNITS,
    FormatError,
    NotATimeSeries,
    channel_code,
    check_sampling_rate,
    event_dict,
    fixed_width,
    half_unit,
    make_trace,
    read_lines,
)
from ._csmip import finite

if TYPE_CHECKING:
    from obspy import Stream

NAME = "SMC"
AGENCY = "USGS National Strong-Motion Project (SMC format)"
#: Lines of the text header, and (count, per line, width) of the integer and real headers.
TEXT_LINES = 11
INTEGERS = (48, 8, 10)
REALS = (50, 5, 15)
#: Samples a line and field width of the normal and of the high-precision data blocks.
DATA_FORMAT = (8, 10)
HIGH_PRECISION_FORMAT = (5, 14)
#: Largest number of samples a header may state (10 million: 28 h at 100 Hz).
MAX_SAMPLES = 10_000_000

_TYPES = {
    "UNKNOWN": None,
    "UNCORRECTED ACCELEROGRAM": "uncorrected",
    "CORRECTED ACCELEROGRAM": "corrected",
    "VELOCITY": "velocity",
    "DISPLACEMENT": "displacement",
    "RESPONSE SPECTRA": "response spectra",
    "FOURIER AMPLITUDE SPECTRA": "Fourier amplitude spectra",
}
_FIRST = re.compile(rf"^\s*(\d)\s+({'|'.join(_TYPES)})\s*$")
_INTEGER = re.compile(r"^[-+]?\d+$")
_HEADER_LINES = TEXT_LINES + -(-INTEGERS[0] // INTEGERS[1]) + -(-REALS[0] // REALS[1])


def _integer_line(line: str) -> bool:
    """A line of 8 I10 fields (numbers anywhere in their columns, as Fortran reads them)."""
    _, per_line, width = INTEGERS
    if len(line.rstrip()) > per_line * width:
        return False
    fields = [line[k * width : (k + 1) * width].strip() for k in range(per_line)]
    return all(_INTEGER.match(f) for f in fields)


def sniff(head: bytes) -> bool:
    """SMC: line 1 is ``<digit> <data type>`` and line 12 is a line of 8 I10 integers."""
    lines = head.decode("latin-1").splitlines()
    return (
        len(lines) > TEXT_LINES
        and _FIRST.match(lines[0]) is not None
        and _integer_line(lines[TEXT_LINES])
    )


def _field_text(lines: list[str], first: int, index: int, per_line: int, width: int) -> str:
    """The text of field ``index`` (0-based) of a fixed-width block starting at line ``first``."""
    line = lines[first + index // per_line]
    k = index % per_line
    return line[k * width : (k + 1) * width].strip()


def _kind(lines: list[str]) -> str:
    """The processing stage line 1 names; NotATimeSeries for velocity, spectra..."""
    if len(lines) < _HEADER_LINES:
        raise FormatError(
            f"SMC header of {len(lines)} lines is cut short: the format has {TEXT_LINES} text, "
            f"{_HEADER_LINES - TEXT_LINES} integer and real header lines"
        )
    first = _FIRST.match(lines[0])
    if first is None:
        raise FormatError(f"SMC line 1 {lines[0][:40].strip()!r} is not '<code> <data type>'")
    kind = _TYPES[first.group(2)]
    if kind is None:
        raise FormatError("SMC line 1 says the data type is UNKNOWN: not known to be acceleration")
    if kind not in ("uncorrected", "corrected"):
        raise NotATimeSeries(f"SMC file of {kind}, not an acceleration time series")
    return kind


def _headers(lines: list[str]):
    """(integers, reals, index of the first real line, of the line after them); nulls NaN."""
    count, per_line, width = INTEGERS
    ints, n_int = fixed_width(lines[TEXT_LINES:], count, width, per_line, "SMC integer header")
    if not np.all(ints == np.round(ints)):
        k = int(np.argmax(ints != np.round(ints)))
        raise FormatError(f"SMC integer header {k + 1} is {ints[k]!r}, not an integer")
    first_real = TEXT_LINES + n_int
    count, per_line, width = REALS
    reals, n_real = fixed_width(lines[first_real:], count, width, per_line, "SMC real header")
    int_null, real_null = ints[0], reals[0]
    ints = np.where(ints == int_null, np.nan, ints)
    reals = np.where(np.isclose(reals, real_null, rtol=1e-6, atol=0.0), np.nan, reals)
    reals[0] = real_null
    return ints, reals, first_real, first_real + n_real


def _counts(lines: list[str], ints, reals, body_start: int, path) -> tuple[int, int, float]:
    """(comment lines, samples, samples per second), each checked against the file."""
    n_comments, npts = ints[15], ints[16]
    if not (math.isfinite(n_comments) and 0 <= n_comments <= len(lines) - body_start):
        raise FormatError(
            f"SMC integer header 16 states {n_comments:g} comment lines; the file has "
            f"{len(lines) - body_start} lines after its headers (cut short?)"
        )
    if not (math.isfinite(npts) and 2 <= npts <= MAX_SAMPLES):
        raise FormatError(
            f"SMC integer header 17 states {npts:g} samples; a time series has 2 to "
            f"{MAX_SAMPLES} (corrupt header?)"
        )
    rate = reals[1]
    if not math.isfinite(rate):
        raise FormatError(
            "SMC real header 2 (samples per second) is the null value: unevenly sampled "
            "data, not read"
        )
    try:
        check_sampling_rate(float(rate), f"SMC real header 2 of {Path(path).name}")
    except ValueError as exc:
        raise FormatError(str(exc)) from None
    return int(n_comments), int(npts), float(rate)


def _samples(lines: list[str], data_start: int, npts: int, high_precision: bool):
    """The ``npts`` samples from ``data_start``: the last one whole, nothing after them."""
    per_line, width = HIGH_PRECISION_FORMAT if high_precision else DATA_FORMAT
    what = f"SMC samples at line {data_start + 1}"
    values, used = fixed_width(lines[data_start:], npts, width, per_line, what)
    last = lines[data_start + used - 1]
    on_last = npts - (used - 1) * per_line
    if len(last.rstrip()) < on_last * width:
        raise FormatError(
            f"{what}: the file ends inside sample {npts} (line {data_start + used}): cut short?"
        )
    extra = [k for k, ln in enumerate(lines[data_start + used :]) if ln.strip()]
    if extra:
        raise FormatError(
            f"SMC file goes on after the {npts} samples integer header 17 states (line "
            f"{data_start + used + extra[0] + 1}): a wrong sample count?"
        )
    return finite(values, what)


def _event(reals) -> dict | None:
    mags = [(reals[k], name) for k, name in ((5, "Mw"), (6, "Ms"), (7, "ML"))]
    mag = next(((m, name) for m, name in mags if math.isfinite(m)), (None, None))
    if not (math.isfinite(reals[2]) and math.isfinite(reals[3])):
        return None
    return event_dict(
        latitude=float(reals[2]),
        longitude=float(reals[3]),
        depth_km=float(reals[4]) if math.isfinite(reals[4]) else None,
        magnitude=None if mag[0] is None else float(mag[0]),
        magnitude_type=mag[1],
    )


def read(path: str | Path) -> Stream:
    """Stream of one SMC acceleration time series in m s-2 (module docstring)."""
    from obspy import Stream

    lines = read_lines(path, NAME)
    kind = _kind(lines)
    ints, reals, first_real, body_start = _headers(lines)
    n_comments, npts, rate = _counts(lines, ints, reals, body_start, path)
    block = lines[body_start : body_start + n_comments]
    comments = [ln.strip().lstrip("|").strip() for ln in block]
    values = _samples(lines, body_start + n_comments, npts, ints[46] == 8)

    notes: list[str] = []
    factor = ACCELERATION_UNITS["cm/s2"]
    azimuth, vertical = _orientation(ints, notes)
    start, known = _start(ints, notes)
    if ints[17] == 1:
        notes.append("integer header 18: the agency flags a problem with this record")
    if math.isfinite(ints[18]):
        notes.append(f"integer header 19: sensor in a structure (type {int(ints[18])})")
    station = (lines[2].split() or [""])[0]
    if not re.fullmatch(r"[A-Za-z0-9]{1,5}", station):
        station = str(int(ints[29])) if math.isfinite(ints[29]) else ""
    peaks = [(reals[k], _field_text(lines, first_real, k, *REALS[1:])) for k in (29, 31)]
    peak = max(((abs(v), text) for v, text in peaks if math.isfinite(v)), default=None)
    return Stream(
        [
            make_trace(
                values * factor,
                network="",
                station=station,
                location="",
                channel=channel_code(rate, azimuth, vertical),
                delta=1.0 / rate,
                starttime=start,
                fmt=NAME,
                agency=AGENCY,
                processing=kind,
                scale=f"cm/s2 x {factor:g}",
                header_peak=None if peak is None else float(peak[0]) * factor,
                header_peak_atol=0.0 if peak is None else half_unit(peak[1]) * factor,
                header_peak_source="real header 30 and 32 (maximum and minimum)",
                coordinates=_station(reals),
                header_event=_event(reals),
                start_time_known=known,
                start_time_source="integer header 2-7 (year, day, hour, minute, s, ms)"
                if known
                else "",
                azimuth=azimuth,
                notes=notes,
                extra={"stated_npts": npts, "header_comments": comments},
            )
        ]
    )


def _orientation(ints: np.ndarray, notes: list[str]) -> tuple[float | None, bool]:
    """(azimuth or None, vertical?) from integer headers 13 (inclination) and 14 (azimuth)."""
    tilt, azimuth = ints[12], ints[13]
    if tilt in (0.0, 180.0):
        if tilt == 180.0:
            notes.append("integer header 13: the sensor points down; samples kept as written")
        return None, True
    if math.isfinite(tilt) and tilt != 90.0:
        raise FormatError(
            f"SMC integer header 13: sensor inclination {tilt:g} degrees is neither vertical "
            "(0, 180) nor horizontal (90)"
        )
    if not math.isfinite(azimuth):
        raise FormatError(
            "SMC integer header 14 (horizontal azimuth) is null: orientation unknown"
        )
    if not 0.0 <= azimuth <= 360.0:
        raise FormatError(f"SMC integer header 14: azimuth {azimuth:g} is outside 0-360 degrees")
    return float(azimuth % 360.0), False


def _start(ints: np.ndarray, notes: list[str]):
    """(time of the first sample, known?) from integer headers 2-7."""
    from obspy import UTCDateTime

    year, day, hour, minute, second, ms = ints[1:7]
    if not all(math.isfinite(x) for x in (year, day, hour, minute)) or year == 0:
        notes.append("no record start time in integer headers 2-5")
        return None, False
    second = 0.0 if not math.isfinite(second) else second
    ms = 0.0 if not math.isfinite(ms) else ms
    bounds = ((year, 1900, 2200), (hour, 0, 23), (minute, 0, 59), (second, 0, 60), (ms, 0, 999))
    leap = int(year) % 4 == 0 and (int(year) % 100 != 0 or int(year) % 400 == 0)
    if any(not lo <= v <= hi for v, lo, hi in bounds) or not 1 <= day <= 365 + leap:
        notes.append(
            f"record start time in integer headers 2-7 is invalid ({int(year)} day {int(day)} "
            f"{int(hour)}:{int(minute)}:{int(second)}.{int(ms):03d})"
        )
        return None, False
    start = UTCDateTime(year=int(year), julday=int(day), hour=int(hour), minute=int(minute))
    return start + second + ms / 1000.0, True


def _station(reals: np.ndarray):
    """Station (latitude, longitude, elevation) from real headers 11-13, or None."""
    lat, lon, elev = reals[10], reals[11], reals[12]
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 360.0):
        raise FormatError(
            f"SMC real headers 11-12: station position {lat:g}, {lon:g} is outside latitude "
            "-90..90, longitude -180..360 degrees"
        )
    return (float(lat), float(lon), float(elev) if math.isfinite(elev) else math.nan)
