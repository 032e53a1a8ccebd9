"""COSMOS strong-motion data format, version 1.20 (V0 counts, V1 uncorrected, V2 corrected).

Reference: COSMOS Strong Motion Programs Board, "COSMOS Strong Motion Data Format", ver. 1.20,
15 August 2001 (Consortium of Organizations for Strong-Motion Observation Systems).

Layout of one channel (a file may hold several, one after the other):

* text header: line 1 names the data ("Raw acceleration counts", "Uncorrected acceleration",
  "Corrected acceleration", ...) and says ``(Format v01.20 with N text lines)``;
* ``n Integer-header values follow on m lines, Format= (10I8)``: 1-based values used here --
  1 processing stage (0 V0, 1 V1, 2 V2, 3 V3), 2 physical parameter (1 acceleration,
  2 velocity, 3 displacement), 3 units code, 21 structure reference azimuth, 40 year,
  42 month, 43 day, 44 hour, 45 minute of the record start, 54 channel azimuth (1-360, or 400
  up, 401 down, 402 vertical, 500/501 radial/transverse, 600/601 longitudinal/tangential,
  700/701 horizontal of unknown azimuth), 55 azimuth relative to the structure;
* ``n Real-header values follow on m lines, Format= (5F15.6)``: 1-3 station latitude,
  longitude, elevation [m]; 10-13 epicentre latitude, longitude, depth [km], magnitude;
  22 recorder LSB [µV/count]; 30 seconds of the record start; 42 sensor sensitivity [V/g];
  47 gain; 62 sampling interval [ms]; 63 record length [s]; 64 peak value and 65 its time;
* ``n Comment line(s) follow``: ``|`` lines; ``<SCNL>station.channel.network.location`` names
  the SEED channel when present;
* ``npts <quantity> pts, approx T secs, units=<name>(<code>),Format=(<fortran>)`` then the
  samples and an optional ``/&`` end-of-channel line.

The "unknown" markers are stated on text line 13 (``-999, -999.00``). Units are taken from the
data line (the field next to the samples); when the integer header's code disagrees, a note
says so. V0 counts are converted to m s-2 with the recorder LSB, the sensor sensitivity and the
gain of the real header; without them the file is refused (counts of unknown scale).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._common import (
    STANDARD_GRAVITY,
    FormatError,
    NotATimeSeries,
    channel_code,
    event_dict,
    fixed_width,
    fortran_format,
    half_unit,
    make_trace,
    parse_block,
    read_lines,
)

if TYPE_CHECKING:
    from obspy import Stream

NAME = "COSMOS"
AGENCY = "COSMOS format (NSMP, CESMD, ANSS networks)"

_FIRST_LINE = re.compile(r"\(Format v\s*0?1\.\d+ with\s+(\d+) text lines\)", re.IGNORECASE)
_HEADER_COUNT = re.compile(
    r"^\s*(\d+)\s+(Integer|Real)-header values follow on\s+(\d+)\s+lines,\s*Format\s*=\s*(\(.*\))",
    re.IGNORECASE,
)
_COMMENTS = re.compile(r"^\s*(\d+)\s+Comment line\(s\) follow", re.IGNORECASE)
_DATA_LINE = re.compile(
    r"^\s*(\d+)\s+(.*?)\s*pts,.*?units\s*=\s*([^(,]*)\((\d+)\)\s*,\s*Format\s*=\s*(\(.*\))",
    re.IGNORECASE,
)
#: units codes of the COSMOS table (acceleration, velocity) as factors to SI
_UNITS = {
    2: ("g", STANDARD_GRAVITY),
    4: ("cm/s2", 1e-2),
    5: ("cm/s", 1e-2),
    10: ("gal", 1e-2),
    11: ("mg", 1e-3 * STANDARD_GRAVITY),
    50: ("counts", math.nan),
}
_END = re.compile(r"^\s*(/&|End[- ]of[- ]data)", re.IGNORECASE)
_STAGES = {0: "raw", 1: "uncorrected", 2: "corrected"}
_VERTICAL_CODES = {400, 401, 402}
_HORIZONTAL_UNKNOWN = {500: 0.0, 501: 90.0, 600: 0.0, 601: 90.0, 700: 0.0, 701: 90.0}


def sniff(head: bytes) -> bool:
    """COSMOS v1.x: the first line says ``(Format v01.xx with N text lines)``."""
    first = head.split(b"\n", 1)[0].decode("latin-1")
    return _FIRST_LINE.search(first) is not None


def read(path: str | Path) -> Stream:
    """Stream of a COSMOS file: one acceleration trace per channel, in m s-2 (module docstring).

    Velocity and displacement channels of a V2 file are skipped (acceleration is what records
    use); a file with no acceleration channel raises :class:`NotATimeSeries`.
    """
    from obspy import Stream

    lines = read_lines(path, NAME)
    traces, skipped = [], []
    i = 0
    while i < len(lines):
        if not lines[i].strip() or _END.match(lines[i]):
            i += 1
            continue
        tr, i, quantity = _read_channel(lines, i)
        if tr is None:
            skipped.append(quantity)
        else:
            traces.append(tr)
    if not traces:
        what = ", ".join(sorted(set(skipped))) or "nothing"
        raise NotATimeSeries(f"COSMOS file without an acceleration channel (holds {what})")
    return Stream(traces)


def _read_channel(lines: list[str], start: int):
    first = lines[start]
    m = _FIRST_LINE.search(first)
    if m is None:
        raise FormatError(
            f"COSMOS channel header expected at line {start + 1}, found {first[:40].strip()!r}"
        )
    n_text = int(m.group(1))
    if n_text < 13 or start + n_text >= len(lines):
        raise FormatError(f"COSMOS text header of {n_text} lines is cut short or invalid")
    text = lines[start : start + n_text]
    unknown_int, unknown_flt = _unknowns(text[12])
    i = start + n_text
    ints, i = _numeric_header(lines, i, "Integer")
    reals, i = _numeric_header(lines, i, "Real")
    if ints.size < 56 or reals.size < 65:
        raise FormatError(
            f"COSMOS header holds {ints.size} integers and {reals.size} reals; the format "
            "needs at least 56 and 65"
        )
    ints = np.where(ints == unknown_int, np.nan, ints)
    reals = np.where(np.isclose(reals, unknown_flt), np.nan, reals)
    mc = _COMMENTS.match(lines[i]) if i < len(lines) else None
    if mc is None:
        raise FormatError(f"COSMOS comment count line expected at line {i + 1}")
    n_comments = int(mc.group(1))
    comments = lines[i + 1 : i + 1 + n_comments]
    i += 1 + n_comments
    md = _DATA_LINE.match(lines[i]) if i < len(lines) else None
    if md is None:
        raise FormatError(
            f"COSMOS data line ('N ... pts, ... units=..., Format=...') expected at line {i + 1}"
        )
    npts = int(md.group(1))
    quantity_text = md.group(2).lower()
    unit_name, unit_code, fmt = md.group(3).strip(), int(md.group(4)), md.group(5)
    fortran_format(fmt)
    values, used = parse_block(lines[i + 1 :], npts, fmt, f"COSMOS samples at line {i + 2}")
    end = i + 1 + used
    if end < len(lines) and _END.match(lines[end]):
        end += 1
    quantity = _quantity(quantity_text, ints)
    if quantity != "acceleration":
        return None, end, quantity
    return _trace(values, text, ints, reals, comments, unit_name, unit_code), end, quantity


def _unknowns(line: str) -> tuple[float, float]:
    """The integer and real 'unknown' markers stated on text line 13 (default -999)."""
    found = re.findall(r"-?\d+(?:\.\d+)?", line.split(":", 1)[-1])
    unknown_int = float(found[0]) if found else -999.0
    unknown_flt = float(found[1]) if len(found) > 1 else -999.0
    return unknown_int, unknown_flt


def _numeric_header(lines: list[str], i: int, kind: str):
    m = _HEADER_COUNT.match(lines[i]) if i < len(lines) else None
    if m is None or m.group(2).lower() != kind.lower():
        raise FormatError(f"COSMOS '{kind}-header values follow' line expected at line {i + 1}")
    count, n_lines, fmt = int(m.group(1)), int(m.group(3)), m.group(4)
    per_line, _, width, _ = fortran_format(fmt)
    if count > per_line * n_lines or count > 10_000:
        raise FormatError(f"COSMOS {kind.lower()} header: {count} values do not fit its lines")
    values, _ = fixed_width(
        lines[i + 1 : i + 1 + n_lines], count, width, per_line, f"COSMOS {kind.lower()} header"
    )
    return values, i + 1 + n_lines


def _quantity(text: str, ints: np.ndarray) -> str:
    if "accel" in text:
        return "acceleration"
    if "veloc" in text:
        return "velocity"
    if "displ" in text:
        return "displacement"
    code = ints[1]
    return {1: "acceleration", 2: "velocity", 3: "displacement"}.get(
        int(code) if np.isfinite(code) else -1, text.strip() or "unknown data"
    )


def _ok(x: float) -> bool:
    return x is not None and math.isfinite(x)


def _stage(text, ints, notes: list[str]) -> str:
    """The processing stage: integer header 1, else line 1 (noted)."""
    stage_code = ints[0]
    stage = _STAGES.get(int(stage_code)) if _ok(stage_code) else None
    first = text[0].lower()
    stated = (
        "raw"
        if "raw" in first or "count" in first
        else "uncorrected"
        if "uncorrected" in first
        else "corrected"
        if "corrected" in first
        else None
    )
    if stage is None:
        if stated is None:
            raise FormatError("COSMOS processing stage unknown (integer header 1 and line 1)")
        notes.append(f"processing stage from line 1 ({stated}): integer header 1 is unknown")
        return stated
    if stated is not None and stated != stage:
        notes.append(
            f"integer header 1 says {stage}, line 1 says {stated}: the integer header is used"
        )
    return stage


def _scale(ints, reals, unit_name, unit_code, notes: list[str]) -> tuple[float, str]:
    """(factor to m s-2, how) from the data line's units; counts by LSB, sensitivity, gain."""
    code_units = _UNITS.get(int(ints[2])) if _ok(ints[2]) else None
    if unit_code not in _UNITS:
        raise FormatError(f"COSMOS units code ({unit_code}) {unit_name!r} is not acceleration")
    name, factor = _UNITS[unit_code]
    if code_units is not None and code_units[0] != name:
        notes.append(
            f"integer header units code {int(ints[2])} disagrees with the data line "
            f"({unit_name}({unit_code:02d})): the data line is used"
        )
    elif code_units is None and _ok(ints[2]):
        notes.append(
            f"integer header units code {int(ints[2])} is not an acceleration unit; "
            f"the data line ({unit_name}({unit_code:02d})) is used"
        )
    if name != "counts":
        return factor, f"{name} x {factor:g}"
    lsb, sens = reals[21], reals[41]
    gain = reals[46] if _ok(reals[46]) else 1.0
    if not (_ok(lsb) and _ok(sens) and lsb > 0 and sens > 0 and gain > 0):
        raise FormatError(
            "COSMOS V0 counts without recorder LSB (real 22) and sensor sensitivity "
            "(real 42): acceleration scale unknown"
        )
    factor = lsb * 1e-6 / (sens * gain) * STANDARD_GRAVITY
    return factor, f"counts x LSB {lsb:g} uV / ({sens:g} V/g x gain {gain:g}) x g"


def _channel(text, ints, comments, delta: float, notes: list[str]):
    """(station, network, location, channel, azimuth) from the <SCNL> comment and header."""
    station, network, location, scnl_channel = _names(text, comments)
    azimuth, vertical = _azimuth(ints, text, notes)
    if len(scnl_channel) == 3 and scnl_channel[2] in "NEZ123":
        # the network's own SEED channel: it names the orientation when the header is unclear
        if vertical is not None and (scnl_channel[2] in "Z3") != vertical:
            notes.append(
                f"<SCNL> channel {scnl_channel} and the header's orientation disagree: "
                "the SCNL channel is used"
            )
        if scnl_channel[2] in "Z3":
            azimuth = None
        return station, network, location, scnl_channel, azimuth
    if vertical is None:
        raise FormatError("COSMOS channel orientation unknown (integer header 54/55, line 9)")
    return station, network, location, channel_code(1.0 / delta, azimuth, vertical), azimuth


def _start(ints, reals, notes: list[str]):
    """The record start (integers 40-45, real 30), or None (noted)."""
    from obspy import UTCDateTime

    date = [ints[39], ints[41], ints[42], ints[43], ints[44]]
    if not (all(_ok(x) for x in date) and _ok(reals[29])):
        notes.append("no record start time in the header (integers 40-45, real 30)")
        return None
    try:
        y, mo, d, h, mi = (int(x) for x in date)
        return UTCDateTime(y, mo, d, h, mi) + float(reals[29])
    except (ValueError, TypeError) as exc:
        notes.append(f"record start time in the header is invalid: {exc}")
        return None


def _event(text, reals) -> dict | None:
    if not (_ok(reals[9]) and _ok(reals[10])):
        return None
    return event_dict(
        time=_origin(text),
        latitude=float(reals[9]),
        longitude=float(reals[10]),
        depth_km=float(reals[11]) if _ok(reals[11]) else None,
        magnitude=float(reals[12]) if _ok(reals[12]) else None,
    )


def _trace(values, text, ints, reals, comments, unit_name, unit_code):
    notes: list[str] = []
    stage = _stage(text, ints, notes)
    factor, scale = _scale(ints, reals, unit_name, unit_code, notes)
    delta = reals[61] * 1e-3 if _ok(reals[61]) else math.nan
    if not (_ok(delta) and delta > 0):
        raise FormatError("COSMOS sampling interval (real 62, ms) missing or not positive")
    if values.size < 2:
        raise FormatError(f"COSMOS channel of {values.size} samples")
    station, network, location, channel, azimuth = _channel(text, ints, comments, delta, notes)
    start = _start(ints, reals, notes)
    coords = None
    if _ok(reals[0]) and _ok(reals[1]):
        coords = (reals[0], reals[1], reals[2] if _ok(reals[2]) else math.nan)
    peak = reals[63]
    peak_text = _stated_peak_text(text)
    return make_trace(
        values * factor,
        network=network,
        station=station,
        location=location,
        channel=channel,
        delta=delta,
        starttime=start,
        fmt=NAME,
        agency=AGENCY,
        processing=stage,
        scale=scale,
        header_peak=abs(peak) * factor if _ok(peak) else None,
        header_peak_atol=half_unit(peak_text) * factor if peak_text else 0.0,
        header_peak_source="real header 64 (peak of the channel)",
        coordinates=coords,
        header_event=_event(text, reals),
        start_time_known=start is not None,
        start_time_source="integer header 40-45 and real header 30" if start is not None else "",
        azimuth=azimuth,
        notes=notes,
        extra={"stated_npts": int(values.size), "record_length_s": _f(reals[62])},
    )


def _f(x) -> float:
    return float(x) if _ok(x) else math.nan


def _stated_peak_text(text: list[str]) -> str:
    """The peak as line 11 writes it (``Max =  -161.962 cm/sec2``), for its precision."""
    m = re.search(r"Max\s*=\s*([-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)", text[10])
    return m.group(1) if m else ""


def _origin(text: list[str]):
    from obspy import UTCDateTime

    m = re.search(
        r"Origin:\s*(\d+)/(\d+)/(\d+),?\s+(\d+):(\d+):(\d+(?:\.\d*)?)\s*UTC", text[3], re.I
    )
    if m is None:
        return None
    a, b, c, h, mi, s = m.groups()
    try:
        if len(a) == 4:  # 2018/11/30
            y, mo, d = int(a), int(b), int(c)
        else:  # 06/16/2005
            mo, d, y = int(a), int(b), int(c)
        return UTCDateTime(y, mo, d, int(h), int(mi)) + float(s)
    except (ValueError, TypeError):
        return None


def _names(text: list[str], comments: list[str]) -> tuple[str, str, str, str]:
    """(station, network, location, channel or '') from the <SCNL> comment or line 5."""
    for line in comments:
        m = re.search(r"<SCNL>\s*([^.\s]*)\.([^.\s]*)\.([^.\s]*)\.([^.\s]*)", line)
        if m:
            sta, cha, net, loc = m.groups()
            return sta, net, "" if loc in ("--", "") else loc, cha.upper()
    m = re.search(r"Code:\s*([A-Za-z0-9_]{0,2}|--)-?\s*([A-Za-z0-9]+)", text[4])
    if m is None:
        raise FormatError("COSMOS line 5 gives no station 'Code:'")
    net = m.group(1).strip("-_")
    return m.group(2), net, "", ""


def _azimuth(ints, text, notes) -> tuple[float | None, bool | None]:
    """(azimuth [degrees] or None, vertical?) from integer header 54/55 or text line 9;
    (None, None) when none of them says."""
    code = ints[53]
    text_az = re.search(r"Cha(?:n)?\s*\S*:\s*(\d+(?:\.\d+)?)\s*deg", text[8], re.I)
    text_up = re.search(r"Cha(?:n)?\s*\S*:\s*(Up|Down|Vert)", text[8], re.I)
    if _ok(code):
        c = int(code)
        if c in _VERTICAL_CODES:
            if text_az:
                notes.append(
                    f"integer header 54 says vertical ({c}), line 9 says "
                    f"{text_az.group(1)} deg: the integer header is used"
                )
            return None, True
        if 1 <= c <= 360:
            return float(c % 360), False
        if c in _HORIZONTAL_UNKNOWN:
            notes.append(f"channel azimuth code {c}: horizontal of unstated azimuth")
            return _HORIZONTAL_UNKNOWN[c], False
    rel, ref = ints[54], ints[20]
    if _ok(rel) and _ok(ref) and 0 <= rel <= 360 and 0 <= ref <= 360:
        return float((rel + ref) % 360), False
    if text_up:
        return None, True
    if text_az:
        notes.append("azimuth from text line 9: integer header 54 is unknown")
        return float(text_az.group(1)) % 360, False
    return None, None
