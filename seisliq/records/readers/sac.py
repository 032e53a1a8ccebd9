"""SAC binary files (Seismic Analysis Code), through ObsPy's plugin.

The header's ``idep`` says the quantity (8, IACC: acceleration) but not its scale: the units
come from StationXML, the user, or gravity on the station's vertical channel
(:mod:`seisliq.records.units`). The station and the event of the header (``stla``, ``stlo``;
``evla``, ``evlo``, ``evdp``, ``o``) are read by :mod:`seisliq.records.headers`.

Memory: the header's ``npts`` is checked before any sample is read
(:func:`seisliq.records.memory.check_header`).
"""

from __future__ import annotations

from pathlib import Path

from obspy import Stream

from ..memory import check_header
from . import obspy_plugins

__all__ = ["AGENCY", "NAME", "OBSPY", "check_memory", "claims", "read"]

NAME = "SAC"
AGENCY = "SAC binary (IRIS/LLNL; any network)"
#: ObsPy parses the file: its exceptions are reported as ObsPy's.
OBSPY = True


def claims(path: Path, head: bytes) -> bool:
    """ObsPy's SAC detector (header sanity against the file's size)."""
    return obspy_plugins.claims(NAME, str(path))


def check_memory(path: Path, budget: int, held: int) -> None:
    """Refuse a file whose header states more samples than ``budget`` lets process."""
    check_header(str(path), NAME, budget, held)


def read(path: Path) -> Stream:
    """The trace of ``path``, as ObsPy reads it (``stats.sac`` holds the header)."""
    return obspy_plugins.plugin(NAME).read_format(str(path))
