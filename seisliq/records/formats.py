"""Waveform files through ObsPy's format plugins, safely, with two shortcuts for speed.

Safety: the PICKLE plugin (and any format in :data:`UNSAFE_FORMATS`) is never used, and no file
falls back to ``obspy.read`` (which would try every plugin, PICKLE included): a crafted file
cannot run code through this reader, whatever its name.

``obspy.read`` looks every format plugin up again through ``importlib.metadata`` on each call,
and its K-NET reader parses samples one Python ``float()`` at a time: both cost more than the
whole processing of a record. Here the plugins are resolved once, and K-NET/KiK-net samples are
parsed by NumPy after ObsPy's own header parser (the same Stream, tested on every shared file).

Strong-motion text formats ObsPy does not know (COSMOS, CSMIP/DMG, USC, GeoNet, ESM, BHRC, CWB,
UNAM, RENADIC) are read by :mod:`seisliq.records.readers`, tried before ObsPy's plugins: their
sniffers need text marks in a file's first lines, so no binary file is claimed by them.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np

from .memory import MSEED_HEAD_BYTES, check_header, check_text, mseed_head
from .readers._common import SAMPLING_RATE_RANGE_HZ, FormatError, check_sampling_rate

__all__ = [
    "SAMPLING_RATE_RANGE_HZ",
    "TRUNCATION_NOTE",
    "UNSAFE_FORMATS",
    "check_sampling_rate",
    "mseed_truncation",
    "read_waveforms",
]

#: ObsPy waveform formats never used on user data: reading them can run code (PICKLE is a
#: Python pickle: unpickling a crafted file executes arbitrary code). Excluded from detection
#: and from every fallback.
UNSAFE_FORMATS = frozenset({"PICKLE"})

#: Largest decompressed size of a gzip/bzip2/xz waveform file [bytes]; a larger one (e.g. a
#: decompression bomb) is refused.
MAX_DECOMPRESSED_BYTES = 512 << 20

#: Magic bytes of the compressions ``read_waveforms`` opens (one file inside, no archives).
_COMPRESSIONS = {b"\x1f\x8b": "gzip", b"BZh": "bz2", b"\xfd7zXZ\x00": "lzma"}

#: Start of the warning (and component note) of a MiniSEED file cut inside a record.
TRUNCATION_NOTE = "MiniSEED file cut short"

_WAVEFORM_PLUGINS: list | None = None


def _waveform_plugins() -> list:
    """ObsPy's waveform plugins as (name, isFormat, readFormat), in detection order.

    Resolved once: ``obspy.read`` looks every plugin up again through ``importlib.metadata`` on
    each call, which costs more than reading a K-NET file.
    """
    global _WAVEFORM_PLUGINS
    if _WAVEFORM_PLUGINS is None:
        from obspy.core.util.base import ENTRY_POINTS, buffered_load_entry_point

        table = []
        for name, ep in ENTRY_POINTS["waveform"].items():
            if name.upper() in UNSAFE_FORMATS:
                continue
            key = f"obspy.plugin.waveform.{name}"
            try:
                dist = ep.dist.name
                table.append(
                    (
                        name,
                        buffered_load_entry_point(dist, key, "isFormat"),
                        buffered_load_entry_point(dist, key, "readFormat"),
                    )
                )
            except (ImportError, AttributeError):
                continue
        # the strong-motion formats first (their detectors are strict: MiniSEED record
        # structure, SAC header sanity, the K-NET 'Origin Time' line), then ObsPy's order
        first = {name: i for i, name in enumerate(("MSEED", "SAC", "KNET"))}
        table.sort(key=lambda row: first.get(row[0], len(first)))
        _WAVEFORM_PLUGINS = table
    return _WAVEFORM_PLUGINS


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_KNET_RATE = re.compile(rf"^\s*({_NUMBER})\s*Hz\s*$", re.IGNORECASE)
#: ``3920(gal)/6170801``: the unit is checked by :func:`seisliq.records.units.knet_units_check`
_KNET_SCALE = re.compile(rf"^\s*({_NUMBER})\s*\(([^)]*)\)\s*/\s*({_NUMBER})\s*$")


def _knet_field(header: list[str], name: str, pattern: re.Pattern, path: Path):
    """The values of the K-NET header line ``name`` parsed whole (ObsPy keeps only the leading
    digits: '1e9Hz' became 1 Hz, '2.94e3(gal)' 2 gal); FormatError when it does not parse."""
    line = next((ln for ln in header if ln.startswith(name)), None)
    text = "" if line is None else line[len(name) :].strip()
    m = pattern.match(text)
    if m is None:
        err = FormatError(f"K-NET header '{name}' of {path.name} is {text!r}: not readable")
        err.format = "KNET"
        raise err
    return [float(g) for k, g in enumerate(m.groups()) if pattern is not _KNET_SCALE or k != 1]


def _read_knet(path: Path):
    """K-NET/KiK-net ASCII with ObsPy's header parser and a vectorised sample parser.

    The same Stream as ObsPy's reader (tested on every shared file), whose per-sample Python
    float() loop costs more than the whole processing of a record. The sampling rate and the
    scale factor are parsed whole (ObsPy keeps their leading digits only) and checked: a rate
    outside :data:`SAMPLING_RATE_RANGE_HZ`, a scale that is not finite and positive, are
    refused (FormatError naming the field). At most ``MAX_TEXT_BYTES`` are read.
    """
    from obspy import Stream, Trace
    from obspy.core import Stats
    from obspy.io.nied.knet import _read_knet_hdr

    from .readers._common import MAX_TEXT_BYTES

    size = Path(path).stat().st_size
    if size > MAX_TEXT_BYTES:
        err = FormatError(
            f"K-NET file of {size >> 20} MiB is larger than the {MAX_TEXT_BYTES >> 20} MiB a "
            "strong-motion text file may be: refused"
        )
        err.format = "KNET"
        raise err
    raw = Path(path).read_bytes()
    lines = raw.split(b"\n")
    i = next((k for k, line in enumerate(lines) if line.startswith(b"Memo")), None)
    if i is None:
        raise ValueError("K-NET header without its 'Memo.' line")
    header = [ln.decode() + "\n" for ln in lines[: i + 1]]
    (rate,) = _knet_field(header, "Sampling Freq(Hz)", _KNET_RATE, path)
    try:
        check_sampling_rate(rate, f"K-NET header 'Sampling Freq(Hz)' of {Path(path).name}")
    except ValueError as exc:
        err = FormatError(str(exc))
        err.format = "KNET"
        raise err from None
    num, denom = _knet_field(header, "Scale Factor", _KNET_SCALE, path)
    if not (math.isfinite(num) and math.isfinite(denom) and num > 0 and denom > 0):
        err = FormatError(
            f"K-NET header 'Scale Factor' of {Path(path).name} is {num:g}(gal)/{denom:g}: "
            "allowed finite and positive"
        )
        err.format = "KNET"
        raise err
    # ObsPy's parser sees the two fields in a form it reads (their values are set below)
    safe = {"Sampling Freq(Hz)": "1Hz", "Scale Factor": "1(gal)/1"}
    hdr = _read_knet_hdr(
        [next((f"{k} {v}\n" for k, v in safe.items() if ln.startswith(k)), ln) for ln in header]
    )
    hdr["sampling_rate"] = rate
    hdr["calib"] = 0.01 * num / denom
    body = b" ".join(lines[i + 1 :])
    try:  # K-NET samples are integer counts: NumPy's C integer parser, whole string or error
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)  # "could not be read to its end"
            ints = np.fromstring(body.decode("ascii", errors="replace"), dtype=np.int64, sep=" ")
        data = ints.astype(np.float64)
    except (DeprecationWarning, ValueError):  # not all integers: token by token, as ObsPy
        data = np.array([float(t) for t in body.split()], dtype=np.float64)
    hdr["npts"] = data.size
    hdr["network"] = "BO"  # as ObsPy: the FDSN code of NIED
    return Stream([Trace(data, header=Stats(hdr))])


def _decompressed(path: Path) -> bytes | None:
    """The content of a gzip/bzip2/xz file (at most MAX_DECOMPRESSED_BYTES), or None when the
    file is not compressed; ValueError when it is broken or too large."""
    import bz2
    import gzip
    import lzma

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


def mseed_truncation(path: Path) -> str | None:
    """Why a MiniSEED file is truncated (its last record is cut short), or None.

    ObsPy reads such a file without a word when the cut falls inside a record's data (the
    partial record is dropped): the trace is silently shorter. A MiniSEED file is a sequence of
    records whose lengths the records' headers state, so a file that does not end on a record
    boundary was cut.
    """
    from obspy.io.mseed.util import get_record_information

    size = path.stat().st_size
    offset = 0
    with open(path, "rb") as fh:  # fast path: each record's head read directly
        while offset < size:
            fh.seek(offset)
            length, _ = mseed_head(fh.read(MSEED_HEAD_BYTES))
            if length is None or offset + length > size:
                break  # ObsPy's parser below says why
            offset += length
    while offset < size:
        try:
            info = get_record_information(str(path), offset=offset)
        except Exception:  # not a record header where one must start
            return f"no record header at byte {offset} of {size} (cut or corrupt)"
        length = int(info.get("record_length") or 0)
        if length <= 0:
            return f"record at byte {offset} states no length"
        if offset + length > size:
            return (
                f"its last {length}-byte record starts at byte {offset} but the file ends at "
                f"{size} (the samples of that record are lost)"
            )
        offset += length
    return None


def _read_strong_motion_text(path: str, memory: tuple[int, int] | None = None):
    """Stream of a file one of seisliq's own text readers claims, or None when none does.

    A reader's FormatError keeps its message and gains the format's name (``.format``); any
    other exception of a reader is turned into a FormatError naming the reader, so that one
    file never stops a batch. ``memory`` is (budget, samples held) of :func:`read_waveforms`.
    """
    from . import readers

    with open(path, "rb") as fh:
        head = fh.read(readers.SNIFF_BYTES)
    reader = readers.detect(path, head)
    if reader is None:
        return None
    if memory is not None:
        check_text(Path(path).stat().st_size, *memory, source=f"{reader.name} text")
    try:
        stream = reader.read(Path(path))
    except readers.FormatError as exc:
        exc.format = reader.name
        raise
    except Exception as exc:  # a reader fault on odd bytes: reported, never a crash
        err = readers.FormatError(f"the {reader.name} reader failed: {type(exc).__name__}: {exc}")
        err.format = reader.name
        raise err from exc
    for tr in stream:
        tr.stats._format = reader.name
    return stream


def _detect_and_read(path: str, memory: tuple[int, int] | None = None):
    stream = _read_strong_motion_text(path, memory)
    if stream is not None:
        return stream
    for name, is_format, read_format in _waveform_plugins():
        try:
            claimed = is_format(path)
        except Exception:  # a detector that chokes on foreign bytes: not its format
            claimed = False
        if claimed:
            if memory is not None and name == "KNET":
                check_text(Path(path).stat().st_size, *memory, source="K-NET text")
            elif memory is not None:
                check_header(path, name, *memory)
            stream = _read_knet(Path(path)) if name == "KNET" else read_format(path)
            for tr in stream:
                tr.stats._format = name
            return stream
    raise ValueError(_unclaimed_reason(Path(path)))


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

    Format detection is ObsPy's (its plugins' ``isFormat``; MiniSEED, SAC and K-NET tried
    first), without the formats of :data:`UNSAFE_FORMATS`: a file is never unpickled. Files
    compressed with gzip, bzip2 or xz are decompressed (up to
    :data:`MAX_DECOMPRESSED_BYTES`) and detected the same way; there is no other fallback, so a
    file no reader claims is reported, not handed to ``obspy.read``. A MiniSEED file cut inside
    a record is read, with a warning naming the cut (see :func:`mseed_truncation`).
    """
    import tempfile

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
                    if stream and stream[0].stats._format == "MSEED":
                        cut = mseed_truncation(inner)
                        if cut:
                            warnings.warn(f"{TRUNCATION_NOTE}: {cut}", stacklevel=1)
            if data is None and stream and stream[0].stats._format == "MSEED":
                cut = mseed_truncation(path)
                if cut:
                    warnings.warn(f"{TRUNCATION_NOTE}: {cut}", stacklevel=1)
        except ValueError:
            raise
        except Exception as exc:  # ObsPy raises many types (TypeError, ValueError, struct...)
            raise ValueError(f"{type(exc).__name__}: {exc}") from exc
    return stream, [str(w.message).strip().splitlines()[0] for w in caught]
