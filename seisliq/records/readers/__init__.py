"""Readers of the strong-motion text formats ObsPy does not read, one module per format.

Each module has ``sniff(head: bytes) -> bool`` (a strict test on the file's first
:data:`SNIFF_BYTES` bytes) and ``read(path) -> obspy.Stream`` (traces in SI units with their
provenance in ``stats.seisliq`` and the station in ``stats.coordinates``; see
:mod:`seisliq.records.readers._common`). :data:`READERS` lists them in detection order;
:func:`detect` gives the reader that claims a file, :func:`read` reads it. The records
module tries these readers before ObsPy's plugins (``seisliq.records.formats``).

Formats (agency; what a file holds):

=========  ======================================  =============================================
name       agency                                  files
=========  ======================================  =============================================
COSMOS     COSMOS v1.20 (NSMP, CESMD, ANSS)        V0 counts, V1 uncorrected, V2 corrected
DMG        California Strong Motion Instrumen-     V1 / RAW uncorrected, V2 corrected; V3
           tation Program (CSMIP, formerly CDMG)   (spectra) is reported, not read
USC        University of Southern California       Volume I uncorrected, corrected (V2)
GEONET     GeoNet / GNS Science, New Zealand       V1A uncorrected, V2A corrected
ESM        Engineering Strong Motion database      ASCII, one component a file
BHRC       Building and Housing Research Center    V1 uncorrected
CWB        Central Weather Bureau, Taiwan          ASCII, three components a file
UNAM       Instituto de Ingenieria, UNAM, Mexico   ASCII (format 2.0)
RENADIC    RENADIC, Universidad de Chile           V1 uncorrected
SMC        USGS National Strong-Motion Project     V1 uncorrected, V2 corrected (one component)
AFAD       AFAD, Turkey (TR-NSMN, network TK)      ASCII, three components a file
=========  ======================================  =============================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from . import afad, bhrc, cosmos, cwb, dmg, esm, geonet, renadic, smc, unam, usc
from ._common import FormatError, NotATimeSeries

if TYPE_CHECKING:
    from obspy import Stream

__all__ = ["READERS", "SNIFF_BYTES", "FormatError", "NotATimeSeries", "Reader", "detect", "read"]

#: Bytes of a file's beginning the sniffers look at.
SNIFF_BYTES = 4096


@dataclass(frozen=True)
class Reader:
    """A format: its name, the agency, a sniffer of the file's first bytes, a reader."""

    name: str
    agency: str
    sniff: Callable[[bytes], bool]
    read: Callable[[Path], object]


def _reader(module) -> Reader:
    return Reader(module.NAME, module.AGENCY, module.sniff, module.read)


#: Detection order: the sniffers are mutually exclusive on the shared corpus (tested), and the
#: specific ones (RENADIC, USC, BHRC: CSMIP-like headers with their own marks) come before DMG.
READERS: tuple[Reader, ...] = tuple(
    _reader(m) for m in (cosmos, renadic, usc, bhrc, dmg, geonet, esm, cwb, unam, smc, afad)
)


def detect(path: str | Path, head: bytes | None = None) -> Reader | None:
    """The reader that claims ``path`` (from its first SNIFF_BYTES bytes), or None."""
    if head is None:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    for reader in READERS:
        try:
            if reader.sniff(head):
                return reader
        except Exception:  # a sniffer never decides on a crash: not its format
            continue
    return None


def read(path: str | Path) -> Stream:
    """Stream of ``path`` by the reader that claims it; FormatError when none does."""
    reader = detect(path)
    if reader is None:
        raise FormatError(f"{path}: no strong-motion text reader claims it")
    return reader.read(Path(path))
