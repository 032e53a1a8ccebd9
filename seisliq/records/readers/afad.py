"""AFAD (Disaster and Emergency Management Presidency, Turkey) strong-motion ASCII files of the
National Strong-Motion Network (TR-NSMN, FDSN network TK).

Description followed: no format document by AFAD could be found; the layout is the one of the
files AFAD's strong-motion database served (kyhdata.deprem.gov.tr, "STRONG GROUND MOTION
RECORDS OF TURKIYE"), as published with USGS gmprocess (``tests/data/nsmn/us20009ynd/
20170720223109_0921.txt``, github.com/usgs/groundmotion-processing) and with
github.com/dertuncay/AFAD-Mass-Data-Downloader (``sac_creator/20180307050823_1210.txt``):

* a title line ``STRONG GROUND MOTION RECORDS OF TURKIYE``;
* ``KEY : value`` lines, in any order and with any spacing (tabs too): ``STATION ID``,
  ``STATION COORDINATES : 37.87470N-27.59223E``, ``STATION ALTITUDE (m)``, ``RECORD TIME :
  20/07/2017 22:30:58.000000 (GMT)`` (the first sample), ``NUMBER OF DATA``, ``SAMPLING
  INTERVAL (sec)``, ``RAW PGA VALUES (gal) : (N-S) 13.2 (E-W) 12.1 (U-D) 9.8``, the
  earthquake (``EARTHQUAKE DATE``, ``EPICENTER COORDINATES``, ``EARTHQUAKE DEPTH (km)``,
  ``EARTHQUAKE MAGNITUDE : 6.5 Mw``); other lines (copyright) are skipped;
* the column heading ``N-S  E-W  U-D`` (its order gives the columns'), then one row of three
  accelerations a sample.

Assumptions: the samples are in the unit the ``RAW PGA VALUES (<unit>)`` key (or a ``UNITS``
key) names -- gal in the files seen; without either the file is refused. Dates are read
``dd/mm/yyyy`` or ``yyyy/mm/dd`` (both occur); a time zone other than GMT/UTC is refused, none
is taken as UTC with a note. The files are raw (uncorrected) records. AFAD's newer TADAS
``.asc`` files use the ESM ``KEY: value`` layout and are read by the ESM reader.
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
    channel_code,
    check_sampling_rate,
    event_dict,
    half_unit,
    make_trace,
    read_lines,
)

if TYPE_CHECKING:
    from obspy import Stream

NAME = "AFAD"
AGENCY = "AFAD, National Strong-Motion Network of Turkey (TR-NSMN)"
NETWORK = "TK"  # FDSN code of the National Strong-Motion Network of Turkey (AFAD)
#: Largest number of samples a header may state (10 million: 28 h at 100 Hz).
MAX_SAMPLES = 10_000_000
#: The components of a file: (column name, azimuth [degrees E of N] or None for vertical).
COMPONENTS = {"N-S": 0.0, "E-W": 90.0, "U-D": None}

_TITLE = re.compile(r"STRONG GROUND MOTION RECORDS OF T\S{0,3}RK", re.I)
_KEY = re.compile(r"^\s*([A-Za-z][A-Za-z0-9 ./_-]*?)\s*(?:\(([^)]*)\))?\s*:\s*(.*?)\s*$")
_HEADING = re.compile(r"^\s*(N-S|E-W|U-D)\s+(N-S|E-W|U-D)\s+(N-S|E-W|U-D)\s*$", re.I)
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TIME = re.compile(
    r"^(\d{1,4})[/.-](\d{1,2})[/.-](\d{1,4})[ T]+(\d{1,2}):(\d{2}):(\d{2}(?:\.\d*)?)"
    r"\s*(?:\((\w+)\))?$"
)
_POSITION = re.compile(rf"^({_NUMBER})\s*([NS])\s*[-,;/ ]?\s*({_NUMBER})\s*([EW])$", re.I)
_INTERVAL_UNITS = {"sec": 1.0, "s": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3}
_UNITS = {"gal": "gal", "cm/s2": "cm/s2", "cm/s/s": "cm/s2", "cm/sec2": "cm/s2", "m/s2": "m/s2"}


def sniff(head: bytes) -> bool:
    """AFAD: the title line, then ``NUMBER OF DATA`` and ``SAMPLING INTERVAL`` keys."""
    text = head.decode("latin-1")
    first = next((ln for ln in text.splitlines() if ln.strip()), "")
    upper = text.upper()
    return (
        _TITLE.search(first) is not None
        and "NUMBER OF DATA" in upper
        and "SAMPLING INTERVAL" in upper
    )


def _header(lines: list[str]) -> tuple[dict[str, tuple[str, str]], int, list[str]]:
    """({KEY: (unit, value)}, index of the column heading, the columns' names)."""
    header: dict[str, tuple[str, str]] = {}
    for i, line in enumerate(lines):
        heading = _HEADING.match(line)
        if heading:
            columns = [c.upper() for c in heading.groups()]
            if sorted(columns) != sorted(COMPONENTS):
                raise FormatError(f"AFAD column heading {line.strip()!r} is not N-S, E-W, U-D")
            return header, i, columns
        m = _KEY.match(line)
        if m is None:
            continue
        key = " ".join(m.group(1).upper().split())
        if key in header:
            raise FormatError(f"AFAD header key {key!r} appears twice (line {i + 1})")
        header[key] = ((m.group(2) or "").strip().lower(), m.group(3))
    raise FormatError("AFAD file without its 'N-S E-W U-D' column heading (cut short?)")


def _required(header: dict, key: str) -> tuple[str, str]:
    if key not in header or not header[key][1]:
        raise FormatError(f"AFAD header lacks {key!r} (cut short or not AFAD)")
    return header[key]


def _float(header: dict, key: str, required: bool = False) -> float:
    if not required and (key not in header or not header[key][1]):
        return math.nan
    text = _required(header, key)[1]
    if re.fullmatch(_NUMBER, text) is None:
        raise FormatError(f"AFAD header {key}: {text!r} is not a number")
    return float(text)


def _time(text: str, key: str, notes: list[str]):
    """UTCDateTime of a header date (dd/mm/yyyy or yyyy/mm/dd, hh:mm:ss[.s] (GMT)) and its
    resolution [s]."""
    from obspy import UTCDateTime

    m = _TIME.match(text.strip())
    if m is None:
        raise FormatError(f"AFAD {key} {text!r} is not 'dd/mm/yyyy hh:mm:ss (GMT)'")
    a, mo, c, h, mi, s, zone = m.groups()
    if len(a) == 4:
        y, d = int(a), int(c)
    elif len(c) == 4:
        y, d = int(c), int(a)
    else:
        raise FormatError(f"AFAD {key} {text!r} has no four-digit year")
    if zone is None:
        notes.append(f"{key} states no time zone: taken as UTC")
    elif zone.upper() not in ("GMT", "UTC", "UT"):
        raise FormatError(f"AFAD {key} is in time zone {zone!r}, not GMT/UTC")
    try:
        t = UTCDateTime(y, int(mo), d, int(h), int(mi)) + float(s)
    except ValueError as exc:
        raise FormatError(f"AFAD {key} {text!r} is not a valid time: {exc}") from None
    decimals = len(s.split(".", 1)[1]) if "." in s else 0
    return t, 10.0**-decimals


def _position(text: str, key: str) -> tuple[float, float]:
    m = _POSITION.match(text.strip())
    if m is None:
        raise FormatError(f"AFAD {key} {text!r} is not 'dd.dddddN-ddd.dddddE'")
    lat = float(m.group(1)) * (-1.0 if m.group(2).upper() == "S" else 1.0)
    lon = float(m.group(3)) * (-1.0 if m.group(4).upper() == "W" else 1.0)
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise FormatError(f"AFAD {key} {text!r} is outside latitude -90..90, longitude -180..180")
    return lat, lon


def _decimals(token: str) -> int:
    mantissa = re.split(r"[eE]", token)[0]
    return len(mantissa.split(".", 1)[1]) if "." in mantissa else -1


def _sampling(header: dict, path) -> tuple[int, float]:
    """(NUMBER OF DATA, SAMPLING INTERVAL [s]), checked."""
    npts_text = _required(header, "NUMBER OF DATA")[1]
    if not re.fullmatch(r"\d+", npts_text) or not 2 <= int(npts_text) <= MAX_SAMPLES:
        raise FormatError(
            f"AFAD NUMBER OF DATA {npts_text!r} is not a sample count of 2 to {MAX_SAMPLES}"
        )
    unit, _ = _required(header, "SAMPLING INTERVAL")
    if unit not in _INTERVAL_UNITS and unit:
        raise FormatError(f"AFAD SAMPLING INTERVAL unit {unit!r} is not sec or ms")
    delta = _float(header, "SAMPLING INTERVAL", True) * _INTERVAL_UNITS.get(unit or "sec")
    if not delta > 0:
        raise FormatError(f"AFAD SAMPLING INTERVAL {delta!r} s is not positive")
    try:
        check_sampling_rate(1.0 / delta, f"AFAD SAMPLING INTERVAL of {Path(path).name}")
    except ValueError as exc:
        raise FormatError(str(exc)) from None
    return int(npts_text), delta


def _units(header: dict) -> tuple[str, float]:
    pga_unit = header.get("RAW PGA VALUES", ("", ""))[0]
    stated_unit = header.get("UNITS", ("", ""))[1].strip().lower() or pga_unit
    units = _UNITS.get(stated_unit.replace(" ", "").replace("^", ""))
    if units is None:
        raise FormatError(
            f"AFAD units {stated_unit!r} unknown: the header needs 'RAW PGA VALUES (gal)' or "
            "a UNITS key naming an acceleration unit"
        )
    return units, ACCELERATION_UNITS[units]


def _table(body: list[str], npts: int) -> np.ndarray:
    """The ``npts`` rows of three samples; a count that disagrees or a cut number refused."""
    tokens = " ".join(body).split()
    try:
        table = np.array(tokens, dtype=np.float64)
    except ValueError:
        bad = next(t for t in tokens if re.fullmatch(_NUMBER, t) is None)
        raise FormatError(f"AFAD samples: {bad[:20]!r} is not a number") from None
    if table.size % 3 or table.size // 3 < npts:
        raise FormatError(
            f"AFAD file holds {table.size} values after its column heading; NUMBER OF DATA "
            f"{npts} needs {3 * npts} (cut short?)"
        )
    if table.size // 3 > npts:
        raise FormatError(
            f"AFAD file holds {table.size // 3} rows, NUMBER OF DATA says {npts}: a wrong count?"
        )
    if len({_decimals(t) for t in tokens[:3]}) == 1 and _decimals(tokens[-1]) != _decimals(
        tokens[0]
    ):
        raise FormatError(
            f"AFAD samples: the last value {tokens[-1]!r} is written with fewer digits than "
            "the others: the file ends inside a number (cut short?)"
        )
    if not np.all(np.isfinite(table)):
        raise FormatError("AFAD samples: non-finite values")
    return table.reshape(npts, 3)


def read(path: str | Path) -> Stream:
    """Stream of an AFAD file: its three acceleration components, in column order [m s-2]."""
    from obspy import Stream

    lines = read_lines(path, NAME)
    if not lines or _TITLE.search(next((ln for ln in lines if ln.strip()), "")) is None:
        raise FormatError("AFAD title 'STRONG GROUND MOTION RECORDS OF TURKIYE' not found")
    header, k, columns = _header(lines)
    notes: list[str] = []
    station = _required(header, "STATION ID")[1]
    if not re.fullmatch(r"[A-Za-z0-9]{1,5}", station):
        raise FormatError(f"AFAD STATION ID {station!r} is not a station code (1-5 characters)")
    lat, lon = _position(_required(header, "STATION COORDINATES")[1], "STATION COORDINATES")
    elevation = _float(header, "STATION ALTITUDE")
    start, _ = _time(_required(header, "RECORD TIME")[1], "RECORD TIME", notes)
    npts, delta = _sampling(header, path)
    units, factor = _units(header)
    table = _table(lines[k + 1 :], npts)
    pga_text = header.get("RAW PGA VALUES", ("", ""))[1]
    peaks = dict(re.findall(rf"\((N-S|E-W|U-D)\)\s*({_NUMBER})", pga_text, re.I))
    event = _event(header)
    traces = []
    for col, name in enumerate(columns):
        azimuth = COMPONENTS[name]
        peak = next((v for c, v in peaks.items() if c.upper() == name), None)
        traces.append(
            make_trace(
                table[:, col] * factor,
                network=NETWORK,
                station=station,
                location="",
                channel=channel_code(1.0 / delta, azimuth, azimuth is None),
                delta=delta,
                starttime=start,
                fmt=NAME,
                agency=AGENCY,
                processing="uncorrected",
                scale=f"{units} x {factor:g}",
                header_peak=None if peak is None else abs(float(peak)) * factor,
                header_peak_atol=0.0 if peak is None else half_unit(peak) * factor,
                header_peak_source=f"RAW PGA VALUES ({name})",
                coordinates=(lat, lon, elevation),
                header_event=event,
                start_time_known=True,
                start_time_source="RECORD TIME",
                azimuth=azimuth,
                notes=notes,
                extra={"stated_npts": npts},
            )
        )
    return Stream(traces)


def _event(header: dict) -> dict | None:
    """The header's earthquake (None when it gives no epicentre)."""
    if not header.get("EPICENTER COORDINATES", ("", ""))[1]:
        return None
    try:
        lat, lon = _position(header["EPICENTER COORDINATES"][1], "EPICENTER COORDINATES")
    except FormatError:
        return None
    origin, precision = None, 1.0
    if header.get("EARTHQUAKE DATE", ("", ""))[1]:
        try:
            origin, precision = _time(header["EARTHQUAKE DATE"][1], "EARTHQUAKE DATE", [])
        except FormatError:
            origin = None
    mag = re.fullmatch(rf"({_NUMBER})\s*(\w+)?", header.get("EARTHQUAKE MAGNITUDE", ("", ""))[1])
    try:
        depth = _float(header, "EARTHQUAKE DEPTH")
    except FormatError:
        depth = math.nan
    return event_dict(
        time=origin,
        latitude=lat,
        longitude=lon,
        depth_km=depth if math.isfinite(depth) else None,
        magnitude=float(mag.group(1)) if mag else None,
        magnitude_type=(mag.group(2) if mag else None),
        time_precision_s=precision,
    )
