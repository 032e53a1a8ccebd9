"""K-NET / KiK-net ASCII (NIED, Japan): ObsPy's header parser and a vectorised sample parser.

The same Stream as ObsPy's reader (tested on every shared file), whose per-sample Python
``float()`` loop costs more than the whole processing of a record. The sampling rate and the
scale factor are parsed whole (ObsPy keeps their leading digits only: '1e9Hz' became 1 Hz,
'2.94e3(gal)' 2 gal) and checked: a rate outside
:data:`~seisliq.records.readers._common.SAMPLING_RATE_RANGE_HZ`, a scale that is not finite
and positive, are refused (FormatError naming the field). The scale's unit ``(gal)`` and the
record's length against the header's duration are checked with the units
(:func:`seisliq.records.units.knet_units_check`).

Memory: a file is a text of at most ``MAX_TEXT_BYTES``, checked from its size before reading.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
from obspy import Stream, Trace
from obspy.core import Stats
from obspy.io.nied.knet import _read_knet_hdr

from ..memory import check_text
from . import obspy_plugins
from ._common import MAX_TEXT_BYTES, FormatError, check_sampling_rate

__all__ = ["AGENCY", "NAME", "OBSPY", "check_memory", "claims", "read"]

NAME = "KNET"
AGENCY = "NIED K-NET / KiK-net, Japan (network BO)"
#: ObsPy parses the header: the reader's exceptions are reported as ObsPy's.
OBSPY = True

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RATE = re.compile(rf"^\s*({_NUMBER})\s*Hz\s*$", re.IGNORECASE)
#: ``3920(gal)/6170801``: the unit is checked by :func:`seisliq.records.units.knet_units_check`
_SCALE = re.compile(rf"^\s*({_NUMBER})\s*\(([^)]*)\)\s*/\s*({_NUMBER})\s*$")
#: ObsPy's header parser sees the two fields in a form it reads (their values are set after)
_PARSEABLE = {"Sampling Freq(Hz)": "1Hz", "Scale Factor": "1(gal)/1"}


def claims(path: Path, head: bytes) -> bool:
    """ObsPy's K-NET detector (the 'Origin Time' line)."""
    return obspy_plugins.claims(NAME, str(path))


def check_memory(path: Path, budget: int, held: int) -> None:
    """Refuse a file whose parsing (from its size) would pass ``budget``."""
    check_text(Path(path).stat().st_size, budget, held, source="K-NET text")


def _error(message: str) -> FormatError:
    err = FormatError(message)
    err.format = NAME
    return err


def _field(header: list[str], name: str, pattern: re.Pattern, path: Path) -> list[float]:
    """The values of the header line ``name`` parsed whole; FormatError when it does not
    parse."""
    line = next((ln for ln in header if ln.startswith(name)), None)
    text = "" if line is None else line[len(name) :].strip()
    m = pattern.match(text)
    if m is None:
        raise _error(f"K-NET header '{name}' of {path.name} is {text!r}: not readable")
    return [float(g) for k, g in enumerate(m.groups()) if pattern is not _SCALE or k != 1]


def _header_lines(path: Path) -> tuple[list[str], list[bytes]]:
    """The header lines (to 'Memo.', decoded) and the lines of samples, of at most
    ``MAX_TEXT_BYTES``."""
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise _error(
            f"K-NET file of {size >> 20} MiB is larger than the {MAX_TEXT_BYTES >> 20} MiB a "
            "strong-motion text file may be: refused"
        )
    lines = path.read_bytes().split(b"\n")
    i = next((k for k, line in enumerate(lines) if line.startswith(b"Memo")), None)
    if i is None:
        raise ValueError("K-NET header without its 'Memo.' line")
    return [ln.decode() + "\n" for ln in lines[: i + 1]], lines[i + 1 :]


def _rate_and_calib(header: list[str], path: Path) -> tuple[float, float]:
    """The sampling rate [Hz] and the scale [m s-2 per count] of the header, checked."""
    (rate,) = _field(header, "Sampling Freq(Hz)", _RATE, path)
    try:
        check_sampling_rate(rate, f"K-NET header 'Sampling Freq(Hz)' of {path.name}")
    except ValueError as exc:
        raise _error(str(exc)) from None
    num, denom = _field(header, "Scale Factor", _SCALE, path)
    if not (math.isfinite(num) and math.isfinite(denom) and num > 0 and denom > 0):
        raise _error(
            f"K-NET header 'Scale Factor' of {path.name} is {num:g}(gal)/{denom:g}: "
            "allowed finite and positive"
        )
    return rate, 0.01 * num / denom


def _samples(lines: list[bytes]) -> np.ndarray:
    """The samples (integer counts) as float64: NumPy's C integer parser on the whole text, or
    token by token as ObsPy where they are not all integers."""
    body = b" ".join(lines)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)  # "could not be read to its end"
            ints = np.fromstring(body.decode("ascii", errors="replace"), dtype=np.int64, sep=" ")
        return ints.astype(np.float64)
    except (DeprecationWarning, ValueError):
        return np.array([float(t) for t in body.split()], dtype=np.float64)


def read(path: Path) -> Stream:
    """The one trace of a K-NET/KiK-net file (counts; ``stats.calib`` converts to m s-2 and
    ``stats.knet`` holds the header)."""
    path = Path(path)
    header, body = _header_lines(path)
    rate, calib = _rate_and_calib(header, path)
    parseable = [
        next((f"{k} {v}\n" for k, v in _PARSEABLE.items() if ln.startswith(k)), ln)
        for ln in header
    ]
    hdr = _read_knet_hdr(parseable)
    hdr["sampling_rate"] = rate
    hdr["calib"] = calib
    data = _samples(body)
    hdr["npts"] = data.size
    hdr["network"] = "BO"  # as ObsPy: the FDSN code of NIED
    return Stream([Trace(data, header=Stats(hdr))])
