"""The Caltech/CDMG "blue book" layout shared by DMG/CSMIP, USC, RENADIC and BHRC files.

A file is a sequence of channels, each ending with a line that starts with ``/&``. A channel
is a text header, an integer header (16I5), a real header (8F10.x, or 6E13.6 for BHRC) and
the samples (one value or (time, value) pairs per sample). The helpers here cut a file into
channels and read the numeric headers by column, as Fortran does (fields may touch).

References: Brady, Trifunac & Hudson (1973), "Analyses of strong motion earthquake
accelerograms", EERL 73-xx (Caltech "blue book" Volume I/II format); CSMIP/CDMG, "Processed
data format", Shakal & Huang (1985), California Division of Mines and Geology OSMS 85-xx.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ._common import CUT_NOTE, PART_NOTE, FormatError, fixed_width

#: Two-digit years at or above this are 19xx, below 20xx (no accelerogram predates 1930,
#: and the format's two-digit years end before 2070).
PIVOT_YEAR = 30
#: Hours to add to a local time zone of a CSMIP header to get UTC.
ZONE_HOURS = {"UTC": 0, "GMT": 0, "UT": 0, "PST": 8, "PDT": 7}

_INT_LINE = re.compile(r"^[\s\d-]+$")


def split_channels(lines: list[str], what: str) -> tuple[list[list[str]], bool]:
    """The channels of a file (the lines before each ``/&`` end-of-channel line), and whether
    the last one has its ``/&`` line.

    A last channel without its ``/&`` line is kept: the reader checks its sample count, and
    :func:`read_channels` says the file is cut short.
    """
    blocks, cur = [], []
    for line in lines:
        if line.startswith("/&"):
            blocks.append(cur)
            cur = []
        else:
            cur.append(line)
    if any(line.strip() for line in cur):
        blocks.append(cur)
    complete = not any(line.strip() for line in cur)
    blocks = [b for b in blocks if any(line.strip() for line in b)]
    if not blocks:
        raise FormatError(f"{what}: no channel in the file")
    return blocks, complete


def read_channels(lines: list[str], what: str, read_one, *, keep_readable: bool = False) -> list:
    """``read_one(block, number)`` for each channel of the file; a FormatError in a last
    channel without its ``/&`` line says the file is cut short, and a last channel read
    without it gets a :data:`CUT_NOTE` note (its record is flagged).

    With ``keep_readable``, a channel that cannot be read does not stop the file: the others
    are returned, each with a :data:`PART_NOTE` note naming the channel and the reason (a
    :data:`CUT_NOTE` one when it is the cut last channel); FormatError only when no channel
    can be read (its reason that of the first channel).
    """
    blocks, complete = split_channels(lines, what)
    traces, failed = [], []
    for number, block in enumerate(blocks, start=1):
        last = number == len(blocks)
        try:
            tr = read_one(block, number)
        except FormatError as exc:
            reason = str(exc)
            if last and not complete:
                reason = f"{reason}; the file ends without this channel's '/&' end line: cut short"
            if not keep_readable:
                raise FormatError(reason) from None
            failed.append((number, last and not complete, reason))
            continue
        if last and not complete:
            tr.stats.seisliq.notes.append(
                f"{CUT_NOTE}: no '/&' end line after channel {number} (the samples of this "
                "channel are complete, what followed them is lost)"
            )
        traces.append(tr)
    if failed and not traces:
        raise FormatError(
            failed[0][2] + (f" (and {len(failed) - 1} more channels)" if len(failed) > 1 else "")
        )
    for number, cut, reason in failed:
        note = f"{CUT_NOTE if cut else PART_NOTE}: channel {number} of {len(blocks)}: {reason}"
        for tr in traces:
            tr.stats.seisliq.notes.append(note)
    return traces


def first_int_line(block: list[str], start: int, what: str) -> int:
    """Index of the first line at or after ``start`` made of integers only (the int header)."""
    for k in range(start, len(block)):
        line = block[k]
        if line.strip() and _INT_LINE.match(line) and len(line.split()) >= 8:
            return k
    raise FormatError(f"{what}: no integer header after the text header (cut short?)")


def numeric_headers(
    block: list[str],
    start: int,
    n_ints: int,
    n_reals: int,
    what: str,
    *,
    int_width: int = 5,
    ints_per_line: int = 16,
    real_width: int = 10,
    reals_per_line: int = 8,
):
    """(ints, reals, index of the line after them, the reals' fields as written) read by column
    from ``block[start:]``."""
    ints, used_i = fixed_width(block[start:], n_ints, int_width, ints_per_line, f"{what} integers")
    k = start + used_i
    reals, used_r = fixed_width(block[k:], n_reals, real_width, reals_per_line, f"{what} reals")
    row = real_width * reals_per_line
    text = "".join(line[:row].ljust(row) for line in block[k : k + used_r])
    fields = [text[i : i + real_width] for i in range(0, n_reals * real_width, real_width)]
    return ints, reals, k + used_r, fields


def year4(yy: int) -> int:
    """Four-digit year of a header year (two digits: :data:`PIVOT_YEAR` rule)."""
    if yy >= 100:
        return yy
    return 1900 + yy if yy >= PIVOT_YEAR else 2000 + yy


_TIME = re.compile(
    r"(\d{1,2})/(\d{1,2})/(\d{2,4}),?\s+(\d{1,2}):(\d{2}):(\d{1,2}(?:\.\d*)?)\s*(UTC|GMT|UT|PST|PDT)?",
    re.IGNORECASE,
)


def header_time(text: str):
    """UTCDateTime of ``mm/dd/yy, hh:mm:ss.s ZONE`` in ``text`` (local zones to UTC), or None."""
    from obspy import UTCDateTime

    m = _TIME.search(text)
    if m is None:
        return None
    mo, d, y, h, mi, s, zone = m.groups()
    try:
        t = UTCDateTime(year4(int(y)), int(mo), int(d), int(h), int(mi)) + float(s)
    except (ValueError, TypeError):
        return None
    return t + 3600.0 * ZONE_HOURS.get((zone or "UTC").upper(), 0)


_LATLON = re.compile(r"(\d+(?:\.\d+)?)\s*([NS])\s*,?\s*(\d+(?:\.\d+)?)\s*([EW])", re.IGNORECASE)


def lat_lon(text: str) -> tuple[float, float, str, str] | None:
    """(latitude, longitude, latitude as written, longitude as written) of ``34.009N,
    117.951W`` in ``text``, or None."""
    m = _LATLON.search(text)
    if m is None:
        return None
    lat = float(m.group(1)) * (-1.0 if m.group(2).upper() == "S" else 1.0)
    lon = float(m.group(3)) * (-1.0 if m.group(4).upper() == "W" else 1.0)
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        return None
    return lat, lon, m.group(1) + m.group(2), m.group(3) + m.group(4)


def usable_position(lat: float, lon: float) -> bool:
    """False for the 0N 0E that recorders write when the station position is not set."""
    return math.isfinite(lat) and math.isfinite(lon) and not (lat == 0.0 and lon == 0.0)


def number_after(pattern: str, text: str) -> str | None:
    """The number written after ``pattern`` (a regular expression) in ``text``, as written."""
    m = re.search(pattern + r"\s*([-+]?\d*\.?\d+(?:[eE][-+]?\d+)?)", text, re.IGNORECASE)
    return m.group(1) if m else None


def finite(values: np.ndarray, what: str) -> np.ndarray:
    if values.size and not np.all(np.isfinite(values)):
        raise FormatError(f"{what}: non-finite values")
    return values
