"""ObsPy's waveform format plugins, resolved once and never the unsafe ones.

``obspy.read`` looks every format plugin up again through ``importlib.metadata`` on each call
(which costs more than reading a K-NET file) and, for a file no detector claims, tries every
plugin, PICKLE included: unpickling a crafted file runs code. Here the plugins are resolved once,
the formats of :data:`UNSAFE_FORMATS` are left out, and a format is asked for by name: the
registered readers :mod:`~seisliq.records.readers.mseed`, :mod:`~seisliq.records.readers.sac`
and :mod:`~seisliq.records.readers.knet` use their own plugin's detector and reader, and
:func:`seisliq.records.formats.read_waveforms` tries the other plugins, in ObsPy's order, on a
file no registered reader claims.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

from obspy.core.util.base import ENTRY_POINTS, buffered_load_entry_point

__all__ = ["UNSAFE_FORMATS", "Plugin", "claims", "plugin", "plugins"]

#: ObsPy waveform formats never used on user data: reading them can run code (PICKLE is a
#: Python pickle: unpickling a crafted file executes arbitrary code). Excluded from detection
#: and from every fallback.
UNSAFE_FORMATS = frozenset({"PICKLE"})

#: The strong-motion formats, first: their detectors are strict (MiniSEED record structure,
#: SAC header sanity, the K-NET 'Origin Time' line); the other plugins follow in ObsPy's order.
FIRST = ("MSEED", "SAC", "KNET")


class Plugin(NamedTuple):
    """One ObsPy waveform plugin: its format name, detector and reader (both take a path)."""

    name: str
    is_format: Callable[[str], bool]
    read_format: Callable[..., object]


@functools.cache
def plugins() -> tuple[Plugin, ...]:
    """ObsPy's safe waveform plugins, in detection order (:data:`FIRST`, then ObsPy's)."""
    table = []
    for name, ep in ENTRY_POINTS["waveform"].items():
        if name.upper() in UNSAFE_FORMATS:
            continue
        key = f"obspy.plugin.waveform.{name}"
        try:
            dist = ep.dist.name
            table.append(
                Plugin(
                    name,
                    buffered_load_entry_point(dist, key, "isFormat"),
                    buffered_load_entry_point(dist, key, "readFormat"),
                )
            )
        except (ImportError, AttributeError):
            continue
    first = {name: i for i, name in enumerate(FIRST)}
    table.sort(key=lambda row: first.get(row.name, len(first)))
    return tuple(table)


def plugin(name: str) -> Plugin | None:
    """The plugin of format ``name`` (ObsPy's upper-case name), or None when not installed."""
    return next((p for p in plugins() if p.name == name), None)


def claims(name: str, path: str) -> bool:
    """Whether the plugin of format ``name`` claims the file ``path`` (a detector that chokes
    on foreign bytes does not: that is not its format)."""
    found = plugin(name)
    if found is None:
        return False
    try:
        return bool(found.is_format(str(path)))
    except Exception:  # a detector that chokes on foreign bytes: not its format
        return False
