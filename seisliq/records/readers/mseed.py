"""MiniSEED (FDSN SEED data records), through ObsPy's plugin, with a check for a cut file.

ObsPy reads a MiniSEED file cut inside a record without a word (the partial record is dropped:
the trace is silently shorter). A MiniSEED file is a sequence of records whose lengths the
records' headers state, so a file that does not end on a record boundary was cut: the trace is
read, with a warning that starts with :data:`TRUNCATION_NOTE` (a flag of its record).

Memory: the samples that the records' headers state are counted before any is read
(:func:`seisliq.records.memory.check_header`).
"""

from __future__ import annotations

import warnings
from pathlib import Path

from obspy import Stream
from obspy.io.mseed.util import get_record_information

from ..memory import MSEED_HEAD_BYTES, check_header, mseed_head
from . import obspy_plugins

__all__ = ["AGENCY", "NAME", "OBSPY", "TRUNCATION_NOTE", "check_memory", "claims", "read"]

NAME = "MSEED"
AGENCY = "FDSN MiniSEED (any network; units from StationXML or given)"
#: ObsPy parses the file: its exceptions are reported as ObsPy's.
OBSPY = True
#: Start of the warning (and component note) of a MiniSEED file cut inside a record.
TRUNCATION_NOTE = "MiniSEED file cut short"


def claims(path: Path, head: bytes) -> bool:
    """ObsPy's MiniSEED detector (it checks the record structure of the file itself)."""
    return obspy_plugins.claims(NAME, str(path))


def check_memory(path: Path, budget: int, held: int) -> None:
    """Refuse a file whose records state more samples than ``budget`` lets process."""
    check_header(str(path), NAME, budget, held)


def read(path: Path) -> Stream:
    """The traces of ``path`` (counts: the units come from StationXML or the user); a file cut
    inside a record is read with a warning naming the cut (:func:`mseed_truncation`)."""
    stream = obspy_plugins.plugin(NAME).read_format(str(path))
    if stream:
        cut = mseed_truncation(Path(path))
        if cut:
            warnings.warn(f"{TRUNCATION_NOTE}: {cut}", stacklevel=2)
    return stream


def mseed_truncation(path: Path) -> str | None:
    """Why a MiniSEED file is truncated (its last record is cut short), or None."""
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
