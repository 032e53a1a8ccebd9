"""Waveform files through the reader registry, safely.

Safety: the PICKLE plugin (and any format in :data:`UNSAFE_FORMATS`) is never used, and no file
falls back to ``obspy.read`` (which would try every plugin, PICKLE included): a crafted file
cannot run code through this reader, whatever its name.

Every file goes through :data:`seisliq.records.readers.FORMATS` (the text formats ObsPy does not
know -- COSMOS, CSMIP/DMG, USC, GeoNet, ESM, BHRC, CWB, UNAM, RENADIC, SMC, AFAD -- sniffed from
their first lines, so no binary file is claimed by them; then MiniSEED, SAC and K-NET, by
ObsPy's detectors); a file none claims is offered to ObsPy's other plugins
(:mod:`seisliq.records.readers.obspy_plugins`), and one that no plugin claims either is reported
with the reason. Compressed files (gzip, bzip2, xz) are opened first.
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .memory import check_header
from .readers import FORMATS, SNIFF_BYTES, FormatError, Reader, detect
from .readers._common import SAMPLING_RATE_RANGE_HZ, check_sampling_rate
from .readers.mseed import TRUNCATION_NOTE, mseed_truncation
from .readers.obspy_plugins import UNSAFE_FORMATS, Plugin, plugins

__all__ = [
    "SAMPLING_RATE_RANGE_HZ",
    "TRUNCATION_NOTE",
    "UNSAFE_FORMATS",
    "check_sampling_rate",
    "mseed_truncation",
    "read_waveforms",
]

#: Largest decompressed size of a gzip/bzip2/xz waveform file [bytes]; a larger one (e.g. a
#: decompression bomb) is refused.
MAX_DECOMPRESSED_BYTES = 512 << 20

#: Magic bytes of the compressions ``read_waveforms`` opens (one file inside, no archives).
_COMPRESSIONS = {b"\x1f\x8b": "gzip", b"BZh": "bz2", b"\xfd7zXZ\x00": "lzma"}


def _waveform_plugins() -> tuple[Plugin, ...]:
    """ObsPy's safe waveform plugins as (name, isFormat, readFormat), in detection order."""
    return plugins()


def _decompressed(path: Path) -> bytes | None:
    """The content of a gzip/bzip2/xz file (at most MAX_DECOMPRESSED_BYTES), or None when the
    file is not compressed; ValueError when it is broken or too large."""
    with open(path, "rb") as fh:
        head = fh.read(6)
    kind = next((k for magic, k in _COMPRESSIONS.items() if head.startswith(magic)), None)
    if kind is None:
        return None
    opener = {"gzip": gzip.open, "bz2": bz2.open, "lzma": lzma.open}[kind]
    try:
        with opener(path, "rb") as fh:
            data = fh.read(MAX_DECOMPRESSED_BYTES + 1)
    except (OSError, EOFError, lzma.LZMAError) as exc:
        raise ValueError(f"broken {kind} file: {exc}") from None
    if len(data) > MAX_DECOMPRESSED_BYTES:
        raise ValueError(
            f"{kind} file decompresses to more than {MAX_DECOMPRESSED_BYTES >> 20} MiB: refused"
        )
    return data


def _read_registered(reader: Reader, path: str, memory: tuple[int, int] | None):
    """Stream of ``path`` by the registered ``reader`` that claims it, its memory checked first.

    A seisliq reader's FormatError keeps its message and gains the format's name
    (``.format``); any other exception of a seisliq reader is turned into a FormatError naming
    it, so that one file never stops a batch. The exceptions of a reader through ObsPy
    (``reader.obspy``) are ObsPy's: :func:`read_waveforms` reports them as such.
    """
    if memory is not None:
        reader.check_memory(Path(path), *memory)
    if reader.obspy:
        return reader.read(Path(path))
    try:
        return reader.read(Path(path))
    except FormatError as exc:
        exc.format = reader.name
        raise
    except Exception as exc:  # a reader fault on odd bytes: reported, never a crash
        err = FormatError(f"the {reader.name} reader failed: {type(exc).__name__}: {exc}")
        err.format = reader.name
        raise err from exc


def _other_plugin(path: str) -> Plugin | None:
    """The first of ObsPy's plugins not registered in FORMATS that claims ``path``."""
    registered = {r.name for r in FORMATS}
    for found in _waveform_plugins():
        if found.name in registered:
            continue
        try:
            claimed = found.is_format(path)
        except Exception:  # a detector that chokes on foreign bytes: not its format
            claimed = False
        if claimed:
            return found
    return None


def _detect_and_read(path: str, memory: tuple[int, int] | None = None):
    """Stream of ``path`` (each trace's ``stats._format`` the format's name); ValueError
    naming why when no reader claims it."""
    with open(path, "rb") as fh:
        head = fh.read(SNIFF_BYTES)
    reader = detect(path, head)
    if reader is not None:
        name, stream = reader.name, _read_registered(reader, path, memory)
    else:
        found = _other_plugin(path)
        if found is None:
            raise ValueError(_unclaimed_reason(Path(path)))
        if memory is not None:
            check_header(path, found.name, *memory)
        name, stream = found.name, found.read_format(path)
    for tr in stream:
        tr.stats._format = name
    return stream


#: Formats a file name suggests, to say why a file of that name was not recognised.
_SUFFIX_FORMATS = {
    ".sac": "SAC",
    ".mseed": "MSEED",
    ".miniseed": "MSEED",
    ".ms": "MSEED",
    **{f".{c}{s}": "KNET" for c in ("ew", "ns", "ud") for s in ("", "1", "2")},
}


#: Marks of the strong-motion text formats (on a file's first line, or anywhere in its first
#: 4 KiB), to say why a file that carries one was not read: its header fails the format's
#: check (garbled, cut short, or a variant the reader does not know).
_FIRST_LINE_MARKS = (
    (re.compile(rb"^\s*(Raw|Uncorrected|Corrected) acceleration.*\(Format v", re.I), "COSMOS"),
    (re.compile(rb"^\s*(UNCORRECTED|CORRECTED) ACCELEROGRAM", re.I), "DMG/USC/RENADIC/GeoNet"),
    (re.compile(rb"^\s*FILE\s+\d+\s+OF UNCORRECTED", re.I), "USC"),
    (re.compile(rb"^\*\s*VOL1DS", re.I), "BHRC"),
    (re.compile(rb"^EVENT_NAME:"), "ESM"),
    (re.compile(rb"^#\s*Earthquake Information"), "CWB"),
    (re.compile(rb"^\*{20}"), "UNAM"),
)
_ANYWHERE_MARKS = ((b"ARCHIVO ESTANDAR DE ACELERACION", "UNAM"), (b"STATION_CODE:", "ESM"))


def _unclaimed_reason(path: Path) -> str:
    """Why no reader claims a file: when its name says a format, what that reader finds."""
    fmt = _SUFFIX_FORMATS.get(path.suffix.lower())
    plugin = next((p for p in _waveform_plugins() if p[0] == fmt), None)
    if plugin is None:
        try:
            with open(path, "rb") as fh:
                head = fh.read(4096)
        except OSError:
            head = b""
        first = head.split(b"\n", 1)[0]
        hit = next((f for m, f in _FIRST_LINE_MARKS if m.search(first)), None)
        hit = hit or next((f for m, f in _ANYWHERE_MARKS if m in head), None)
        if hit is not None:
            return (
                f"its first lines look like {hit}, but its header fails that format's check "
                "(garbled, cut short or a variant not known): not read"
            )
        return "no waveform reader claims it (format unknown)"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            stream = plugin[2](str(path))
    except Exception as exc:
        return f"named as {fmt} but not valid {fmt}: {type(exc).__name__}: {exc}"
    for tr in stream:
        rate = float(tr.stats.sampling_rate)
        if not (np.isfinite(rate) and rate > 0):
            return f"{fmt} header of {tr.id}: sampling rate {rate:g} Hz (not usable)"
    return f"named as {fmt}, and its {fmt} header fails the format's own consistency check"


def read_waveforms(path: Path, budget: int | None = None, held: int = 0):
    """ObsPy stream of ``path`` and the warnings ObsPy gave; raises ValueError when unreadable.

    With a memory ``budget`` [bytes] (and ``held``, the samples of its folder read before), a
    file whose header states more samples than the budget lets process (MiniSEED, SAC; the
    size of a text file) is refused before its samples are read:
    :class:`seisliq.records.memory.RecordMemoryError` with the estimate.

    Detection is the registry's (:data:`seisliq.records.readers.FORMATS`), then ObsPy's other
    plugins, without the formats of :data:`UNSAFE_FORMATS`: a file is never unpickled. Files
    compressed with gzip, bzip2 or xz are decompressed (up to :data:`MAX_DECOMPRESSED_BYTES`)
    and detected the same way; there is no other fallback, so a file no reader claims is
    reported, not handed to ``obspy.read``. A MiniSEED file cut inside a record is read, with a
    warning naming the cut (:func:`seisliq.records.readers.mseed.mseed_truncation`).
    """
    path = Path(path)
    memory = None if budget is None else (int(budget), int(held))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            data = _decompressed(path)
            if data is None:
                stream = _detect_and_read(str(path), memory)
            else:
                with tempfile.TemporaryDirectory(prefix="seisliq-") as tmp:
                    inner = Path(tmp) / path.stem
                    inner.write_bytes(data)
                    stream = _detect_and_read(str(inner), memory)
        except ValueError:
            raise
        except Exception as exc:  # ObsPy raises many types (TypeError, ValueError, struct...)
            raise ValueError(f"{type(exc).__name__}: {exc}") from exc
    return stream, [str(w.message).strip().splitlines()[0] for w in caught]
