"""Memory of records, sized from their headers before samples are read or processed.

Processing one component (:func:`seisliq.records.metrics.component_metrics`) holds its spectra
on a zero-padded grid of at least twice its length: about :data:`PEAK_BYTES_PER_SAMPLE` per
sample at its peak. Every component of a folder is held until the folder's records are
processed (the file's samples and their float64 acceleration, :data:`HELD_BYTES_PER_SAMPLE`).
The estimate of a trace is therefore

    BASE_BYTES + HELD_BYTES_PER_SAMPLE x (samples held before it in its folder)
               + PEAK_BYTES_PER_SAMPLE x (its samples)

and a trace whose estimate passes the budget (``seisliq records --memory``, default
:func:`seisliq.grids.budget.default_budget`) is refused in the report with the estimate, before
its samples are read where the header states their number (MiniSEED records, SAC, K-NET's
duration and rate, the text formats' counts), else right after reading, before processing.

Measured with ``/usr/bin/time -f %M`` on float32 MiniSEED traces of 2e4, 2e6 and 4e6 samples
(``seisliq records``): 141 MB for the shortest, then 68 to 99 bytes per sample; the constants
below are upper bounds of those measurements.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

from ..events import BASE_BYTES, METADATA_BYTES_PER_BYTE
from ..events import check_parse_size as check_metadata
from ..grids.budget import default_budget, format_bytes

__all__ = [
    "BASE_BYTES",
    "HELD_BYTES_PER_SAMPLE",
    "METADATA_BYTES_PER_BYTE",
    "MSEED_HEAD_BYTES",
    "PEAK_BYTES_PER_SAMPLE",
    "TEXT_BYTES_PER_BYTE",
    "RecordMemoryError",
    "check_header",
    "check_metadata",
    "check_samples",
    "check_text",
    "default_budget",
    "format_bytes",
    "header_channels",
    "header_samples",
    "mseed_head",
    "record_bytes",
]

#: Peak bytes per sample of one component being processed (measured 68-99) [bytes].
PEAK_BYTES_PER_SAMPLE = 120
#: Bytes per sample of a component held until its folder is processed (the file's samples,
#: up to 8 bytes, and the float64 acceleration) [bytes].
HELD_BYTES_PER_SAMPLE = 16
#: Peak bytes per byte of a text file while it is parsed (lines, fields, numbers) [bytes]
#: (:data:`seisliq.records.readers._common.MAX_TEXT_BYTES`).
TEXT_BYTES_PER_BYTE = 20
#: SAC binary header: its size, and the word offsets of ``npts`` and ``nvhdr`` [bytes].
_SAC_HEADER_BYTES = 632
_SAC_NPTS, _SAC_NVHDR = 79 * 4, 76 * 4
#: Bytes of a MiniSEED record read to find its length and sample count [bytes].
MSEED_HEAD_BYTES = 64


class RecordMemoryError(ValueError):
    """A record whose processing would pass the memory budget."""


def record_bytes(samples: int, held: int = 0) -> int:
    """Estimated peak memory [bytes] of processing a trace of ``samples`` samples after
    ``held`` samples of its folder were read."""
    return int(BASE_BYTES + HELD_BYTES_PER_SAMPLE * held + PEAK_BYTES_PER_SAMPLE * samples)


def check_samples(samples: int, budget: int, held: int = 0, source: str = "") -> int:
    """Refuse a trace of ``samples`` samples whose estimate passes ``budget``
    (:class:`RecordMemoryError` with the estimate); return the estimate [bytes] otherwise."""
    need = record_bytes(samples, held)
    if need > budget:
        before = f" with {held:,} other samples of its folder held" if held > 0 else ""
        raise RecordMemoryError(
            f"{samples:,} samples{f' ({source})' if source else ''} need about "
            f"{format_bytes(need)} to process{before}, more than the memory budget of "
            f"{format_bytes(budget)}: give a larger --memory"
            + (" or split the folder" if held > 0 else "")
        )
    return need


def check_text(size: int, budget: int, held: int = 0, source: str = "text") -> int:
    """Refuse a text file of ``size`` bytes whose parsing would pass ``budget`` (about
    :data:`TEXT_BYTES_PER_BYTE` per byte); return the estimate [bytes] otherwise."""
    need = int(BASE_BYTES + HELD_BYTES_PER_SAMPLE * held + TEXT_BYTES_PER_BYTE * size)
    if need > budget:
        raise RecordMemoryError(
            f"a {source} file of {format_bytes(size)} needs about {format_bytes(need)} to parse, "
            f"more than the memory budget of {format_bytes(budget)}: give a larger --memory"
        )
    return need


def _mseed_samples(path: Path) -> dict[bytes, int] | None:
    """Samples the MiniSEED record headers of ``path`` state, per channel (station, location,
    channel, network: bytes 8-20), read one 64-byte head a record (SEED 2.4 fixed header:
    ``npts`` at byte 30; record length from blockette 1000); None when the file does not start
    with a MiniSEED record."""
    totals: dict[bytes, int] = {}
    offset = 0
    size = path.stat().st_size
    with open(path, "rb") as fh:
        while offset + MSEED_HEAD_BYTES <= size:
            fh.seek(offset)
            head = fh.read(MSEED_HEAD_BYTES)
            length, npts = mseed_head(head)
            if length is None:
                break  # not a record header here: the reader says what is wrong
            # no encoding packs more than 7 samples in 4 bytes (Steim-2): a head that states
            # more lies, and ObsPy refuses the record; it counts for what it can hold
            key = head[8:20]
            totals[key] = totals.get(key, 0) + min(npts, 2 * length)
            offset += length
    return totals if offset else None


def mseed_head(head: bytes) -> tuple[int | None, int]:
    """(record length [bytes], samples) of one MiniSEED record head, or (None, 0)."""
    if len(head) < MSEED_HEAD_BYTES or head[6:7] not in b"DRQM":
        return None, 0
    for order in "><":
        (year,) = struct.unpack_from(f"{order}H", head, 20)
        if 1900 <= year <= 2500:
            break
    else:
        return None, 0
    (npts,) = struct.unpack_from(f"{order}H", head, 30)
    (blockette,) = struct.unpack_from(f"{order}H", head, 46)
    while 48 <= blockette <= MSEED_HEAD_BYTES - 8:
        kind, following = struct.unpack_from(f"{order}HH", head, blockette)
        if kind == 1000:
            exponent = head[blockette + 6]
            return (1 << exponent if 7 <= exponent <= 20 else None), npts
        if following <= blockette:
            break
        blockette = following
    return None, 0


def _sac_samples(path: Path) -> int | None:
    """``npts`` of a binary SAC header (None: not a SAC header of version 6)."""
    with open(path, "rb") as fh:
        head = fh.read(_SAC_HEADER_BYTES)
    if len(head) < _SAC_HEADER_BYTES:
        return None
    size = path.stat().st_size
    for order in "<>":
        (nvhdr,) = struct.unpack_from(f"{order}i", head, _SAC_NVHDR)
        if nvhdr == 6:
            (npts,) = struct.unpack_from(f"{order}i", head, _SAC_NPTS)
            # a count the file cannot hold (4 bytes a sample) is the reader's to report
            return npts if 0 <= npts <= (size - _SAC_HEADER_BYTES) // 4 else None
    return None


def header_channels(path: str | os.PathLike, fmt: str) -> list[int] | None:
    """Samples of each channel that the header of a waveform file of format ``fmt`` states,
    read before any sample is (None when the format's header does not state them)."""
    path = Path(path)
    if fmt == "MSEED":
        found = _mseed_samples(path)
        return None if found is None else list(found.values())
    if fmt == "SAC":
        npts = _sac_samples(path)
        return None if npts is None else [npts]
    return None


def header_samples(path: str | os.PathLike, fmt: str) -> int | None:
    """Samples that the header of a waveform file of format ``fmt`` states, all channels
    (None when the format's header does not state them)."""
    channels = header_channels(path, fmt)
    return None if channels is None else sum(channels)


def check_header(path: str | os.PathLike, fmt: str, budget: int, held: int = 0) -> None:
    """Refuse a waveform file whose header states more samples than ``budget`` lets process
    (its longest channel processed, its other channels and ``held`` held; see the module
    docstring); nothing when the header states no count."""
    channels = header_channels(path, fmt)
    if channels:
        longest = max(channels)
        check_samples(
            longest, budget, held + sum(channels) - longest, source=f"stated by its {fmt} header"
        )
