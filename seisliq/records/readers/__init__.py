"""The registry of record formats: one module per format, one line in :data:`FORMATS`.

A format module has ``NAME``, ``AGENCY``, ``read(path) -> obspy.Stream`` and one detector:

- ``sniff(head: bytes) -> bool``: a strict test on the file's first :data:`SNIFF_BYTES` bytes
  (the text formats; their traces are in SI units with their provenance in ``stats.seisliq``
  and the station in ``stats.coordinates``, see :mod:`seisliq.records.readers._common`); or
- ``claims(path, head) -> bool``: a test that reads the file itself (the binary formats,
  whose ObsPy detectors check the file's structure: MiniSEED, SAC, K-NET).

and may have ``check_memory(path, budget, held)`` (refuse a file before its samples are read;
default: a text's size, :func:`seisliq.records.memory.check_text`) and ``OBSPY = True`` (ObsPy
parses the file: its exceptions are reported as ObsPy's, not as a fault of the reader).
:data:`FORMATS` lists them in detection order (:data:`READERS`: the text formats among them);
:func:`detect` gives the reader that claims a file, :func:`read` reads it;
:func:`seisliq.records.formats.read_waveforms` reads every file through them, and tries
ObsPy's other plugins only on a file no registered reader claims. The recipe of a new format
is in docs/architecture.md ("Adding a record format").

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
MSEED      FDSN MiniSEED (any network)             counts; units from StationXML or given
SAC        SAC binary (any network)                idep 8; scale from StationXML, the user or g
KNET       NIED K-NET / KiK-net, Japan             ASCII counts and the scale factor (gal)
=========  ======================================  =============================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from obspy import Stream

from ..memory import check_text
from . import afad, bhrc, cosmos, cwb, dmg, esm, geonet, knet, mseed, renadic, sac, smc, unam, usc
from ._common import FormatError, NotATimeSeries

__all__ = [
    "FORMATS",
    "READERS",
    "SNIFF_BYTES",
    "FormatError",
    "NotATimeSeries",
    "Reader",
    "detect",
    "read",
]

#: Bytes of a file's beginning the sniffers look at.
SNIFF_BYTES = 4096


@dataclass(frozen=True)
class Reader:
    """A format: its name, the agency, its detector, a reader, and its memory check.

    ``sniff`` is the test on the first bytes of a text format (None for a binary format);
    ``claims(path, head)`` is the test :func:`detect` uses (the sniffer, or the binary
    format's own); ``check_memory(path, budget, held)`` refuses a file before its samples are
    read; ``obspy``: ObsPy parses the file (its exceptions are reported as ObsPy's)."""

    name: str
    agency: str
    sniff: Callable[[bytes], bool] | None
    read: Callable[[Path], Stream]
    claims: Callable[[Path, bytes], bool]
    check_memory: Callable[[Path, int, int], None]
    obspy: bool = False


def _reader(module) -> Reader:
    sniff = getattr(module, "sniff", None)

    def by_head(path: Path, head: bytes) -> bool:
        return sniff(head)

    def by_size(path: Path, budget: int, held: int) -> None:
        check_text(Path(path).stat().st_size, budget, held, source=f"{module.NAME} text")

    return Reader(
        module.NAME,
        module.AGENCY,
        sniff,
        module.read,
        getattr(module, "claims", by_head),
        getattr(module, "check_memory", by_size),
        getattr(module, "OBSPY", False),
    )


#: Every record format, in detection order: one line per format module. The sniffers are
#: mutually exclusive on the shared corpus (tested), and the specific ones (RENADIC, USC, BHRC:
#: CSMIP-like headers with their own marks) come before DMG; the text formats come before the
#: binary ones (MiniSEED, SAC, K-NET: ObsPy's detectors, which read the file).
FORMATS: tuple[Reader, ...] = tuple(
    _reader(m)
    for m in (cosmos, renadic, usc, bhrc, dmg, geonet, esm, cwb, unam, smc, afad, mseed, sac, knet)
)
#: The text formats of :data:`FORMATS`: those sniffed from a file's first bytes.
READERS: tuple[Reader, ...] = tuple(r for r in FORMATS if r.sniff is not None)


def detect(path: str | Path, head: bytes | None = None) -> Reader | None:
    """The reader that claims ``path`` (the first of :data:`FORMATS`), or None."""
    if head is None:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    for reader in FORMATS:
        try:
            if reader.claims(Path(path), head):
                return reader
        except Exception:  # a detector never decides on a crash: not its format
            continue
    return None


def read(path: str | Path) -> Stream:
    """Stream of ``path`` by the reader that claims it; FormatError when none does."""
    reader = detect(path)
    if reader is None:
        raise FormatError(f"{path}: no registered record reader claims it")
    return reader.read(Path(path))
