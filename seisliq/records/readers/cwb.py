"""Central Weather Bureau (Taiwan) strong-motion ASCII files (TSMIP free-field stations).

Reference: Central Weather Bureau, Seismological Center, the header of its ASCII
accelerogram files (``#Earthquake Information`` / ``#Station Information`` blocks); Shin &
Teng (2001), "An overview of the 1999 Chi-Chi, Taiwan, earthquake", BSSA 91(5), 895-913, for
the TSMIP network.

One station a file: ``#Key: value`` lines -- ``#Origin Time(GMT+08)``, the epicentre, depth,
``#Magnitude(Ml)``, ``#StationCode``, ``#StationLongitude(E)``, ``#StationLatitude(N)``,
``#StartTime(GMT+08): 2018/02/06-23:50:29.000``, ``#SampleRate(Hz)``, ``#AmplitudeUnit: gal``,
``#AmplitudeMAX. U|N|E: max~ min`` and ``#DataSequence: Time U(+); N(+); E(+)`` -- then four
columns: time [s] and the U, N, E accelerations in gal. Times are Taiwan time (UTC+8).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._common import (
    ACCELERATION_UNITS,
    LAST_NUMBER_PEERS,
    FormatError,
    channel_code,
    check_last_number,
    event_dict,
    half_unit,
    make_trace,
    read_lines,
)

if TYPE_CHECKING:
    from obspy import Stream

NAME = "CWB"
AGENCY = "Central Weather Bureau, Taiwan"
#: Hours of the headers' time zone ahead of UTC (``GMT+08``)
ZONE_HOURS = 8.0
_KEY = re.compile(r"^#\s*([^:]+?)\s*:\s*(.*)$")
_TIME = re.compile(r"(\d{4})/(\d{2})/(\d{2})-(\d{2}):(\d{2}):(\d{2}(?:\.\d*)?)")
#: Largest relative departure of the time column's step from 1 / SampleRate
TIME_STEP_RTOL = 1e-3


def sniff(head: bytes) -> bool:
    """CWB: ``#Earthquake Information`` then ``#StationCode`` among the first lines."""
    text = head.decode("latin-1")
    return bool(
        re.match(r"#\s*Earthquake\s+Information", text, re.I)
        and re.search(r"^#\s*Station\s*Code\s*:", text, re.I | re.M)
    )


def _norm(key: str) -> str:
    """A header key as compared: lower case, without blanks (``#Start Time (GMT+08)``)."""
    return re.sub(r"\s+", "", key).lower()


def _field(header: dict[str, tuple[str, str]], prefix: str) -> tuple[str, str] | None:
    """(key as written, value) of the first key that starts with ``prefix`` (normalised)."""
    want = _norm(prefix)
    return next((kv for k, kv in header.items() if k.startswith(want)), None)


def _zone_hours(key: str) -> float:
    """Hours the time zone of a key (``StartTime(GMT+08)``, ``(UTC)``) is ahead of UTC."""
    m = re.search(r"\((?:GMT|UTC)\s*([-+]\d{1,2})?(?::?(\d{2}))?\)", key, re.I)
    if m is None:
        return ZONE_HOURS
    sign = -1.0 if (m.group(1) or "+").startswith("-") else 1.0
    return float(m.group(1) or 0) + sign * float(m.group(2) or 0) / 60.0


def _time(item: tuple[str, str]):
    """UTC of a ``yyyy/mm/dd-hh:mm:ss[.s]`` value; FormatError naming the key."""
    from obspy import UTCDateTime

    key, text = item
    m = _TIME.search(text)
    if m is None:
        raise FormatError(f"CWB #{key} {text.strip()!r} is not yyyy/mm/dd-hh:mm:ss")
    try:
        t = UTCDateTime(*(int(x) for x in m.groups()[:5])) + float(m.group(6))
    except ValueError as exc:
        raise FormatError(f"CWB #{key} {text.strip()!r} is not a time: {exc}") from None
    return t - _zone_hours(key) * 3600.0


def _header(lines: list[str]) -> tuple[dict[str, tuple[str, str]], int]:
    """The ``#Key: value`` lines ({normalised key: (key, value)}) and the first data line."""
    k = next(
        (i for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")), None
    )
    k = len(lines) if k is None else k
    header = {}
    for m in map(_KEY.match, (ln.lstrip() for ln in lines[:k])):
        if m:
            header.setdefault(_norm(m.group(1)), (m.group(1), m.group(2).strip()))
    need = ("StationCode", "StartTime", "SampleRate(Hz)", "AmplitudeUnit", "DataSequence")
    missing = [key for key in need if _field(header, key) is None]
    if missing:
        raise FormatError(f"CWB header lacks #{', #'.join(missing)} (cut short or not CWB)")
    return header, k


def _number(header, prefix: str, required: bool = False) -> float | None:
    """The number of a key; None when absent or empty; FormatError when not a number."""
    item = _field(header, prefix)
    if item is None or not item[1]:
        if required:
            raise FormatError(f"CWB header #{prefix} is empty")
        return None
    try:
        return float(item[1])
    except ValueError:
        raise FormatError(f"CWB header #{item[0]}: {item[1]!r} is not a number") from None


def _table(lines: list[str], rate: float) -> np.ndarray:
    """The rows (time, three components): evenly timed, finite, the last number whole."""
    tokens = " ".join(lines).split()
    try:
        table = np.array(tokens, dtype=np.float64)
    except ValueError as exc:
        raise FormatError(f"CWB samples: {exc}") from None
    if table.size < 8 or table.size % 4:
        raise FormatError(f"CWB data: {table.size} values is not rows of 4 (cut short?)")
    check_last_number(tokens[-1], tokens[-5::-4][:LAST_NUMBER_PEERS][::-1], "CWB data")
    table = table.reshape(-1, 4)
    if not np.all(np.isfinite(table)):
        raise FormatError("CWB data: non-finite values")
    steps = np.diff(table[:, 0])
    if np.any(np.abs(steps * rate - 1.0) > TIME_STEP_RTOL):
        raise FormatError(f"CWB time column is not evenly spaced at {1 / rate:g} s")
    return table


def read(path: str | Path) -> Stream:
    """Stream of a CWB file: the Z, N and E acceleration components [m s-2]."""
    from obspy import Stream

    lines = read_lines(path, NAME)
    header, k = _header(lines)
    unit = _field(header, "AmplitudeUnit")[1]
    if not unit.lower().startswith("gal"):
        raise FormatError(f"CWB AmplitudeUnit {unit!r} is not gal")
    sequence = _field(header, "DataSequence")[1]
    order = [
        c.strip()[:1].upper()
        for c in re.split("time", sequence, maxsplit=1, flags=re.I)[-1].split(";")
    ]
    if sorted(order) != ["E", "N", "U"]:
        raise FormatError(f"CWB DataSequence {sequence!r} is not Time U; N; E")
    rate = _number(header, "SampleRate(Hz)", True)
    if not rate > 0:
        raise FormatError(f"CWB SampleRate(Hz) {rate:g} is not positive")
    table = _table(lines[k:], rate)
    length = _number(header, "RecordLength")
    stated = table.shape[0] if length is None else round(length * rate)
    if table.shape[0] < stated:
        raise FormatError(
            f"CWB file holds {table.shape[0]} rows, RecordLength {length:g} s at {rate:g} Hz "
            f"needs {stated} (cut short?)"
        )
    notes = []
    if "dcoffset" in unit.lower().replace(" ", ""):
        notes.append("the AmplitudeUnit line says the DC offset is removed")
    start = _time(_field(header, "StartTime")) + float(table[0, 0])
    coords, event = _station(header, notes), _event(header)
    common = {"rate": rate, "start": start, "coords": coords, "event": event, "notes": notes}
    return Stream(
        [
            _trace(header, table[:, col], comp, stated_npts=stated, **common)
            for col, comp in enumerate(order, start=1)
        ]
    )


def _trace(header, data, comp: str, *, rate, start, coords, event, notes, stated_npts):
    """The trace of component ``comp`` (U, N or E) with its header peak."""
    item = _field(header, f"AmplitudeMAX. {comp}")
    peaks = re.findall(r"[-+]?\d*\.\d+|[-+]?\d+", item[1] if item else "")
    factor = ACCELERATION_UNITS["gal"]
    key = _field(header, "StartTime")[0]
    vertical = comp == "U"
    azimuth = None if vertical else {"N": 0.0, "E": 90.0}[comp]
    return make_trace(
        data * factor,
        network="",
        station=_field(header, "StationCode")[1],
        location="",
        channel=channel_code(rate, azimuth, vertical),
        delta=1.0 / rate,
        starttime=start,
        fmt=NAME,
        agency=AGENCY,
        processing="uncorrected",
        scale=f"gal x {factor:g}",
        header_peak=max(abs(float(p)) for p in peaks) * factor if peaks else None,
        header_peak_atol=max(half_unit(p) for p in peaks) * factor if peaks else 0.0,
        header_peak_source=f"#AmplitudeMAX. {comp} (largest of max and |min|)",
        coordinates=coords,
        header_event=event,
        start_time_known=True,
        start_time_source=f"#{key} - {_zone_hours(key):g} h",
        azimuth=azimuth,
        notes=notes,
        extra={"stated_npts": stated_npts},
    )


def _station(header, notes: list[str]):
    try:
        lat, lon = _number(header, "StationLatitude"), _number(header, "StationLongitude")
    except FormatError:
        lat = lon = None
    if lat is None or lon is None:
        notes.append("no usable #StationLatitude(N) / #StationLongitude(E): no coordinates")
        return None
    return (lat, lon, float("nan"))


def _event(header) -> dict:
    origin = None
    item = _field(header, "Origin Time")
    if item is not None:
        try:
            origin = _time(item)
        except FormatError:
            origin = None

    def number(key):
        try:
            return _number(header, key)
        except FormatError:
            return None

    ml = number("Magnitude")
    return event_dict(
        time=origin,
        latitude=number("EpicenterLatitude"),
        longitude=number("EpicenterLongitude"),
        depth_km=number("Depth"),
        magnitude=ml,
        magnitude_type="ML" if ml is not None else None,
    )
