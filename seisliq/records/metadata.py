"""The metadata of a records batch: StationXML and event catalogs, given or among the inputs.

StationXML gives the units (responses) and the station positions of every record; a catalog
given for the batch serves every record, one found among the inputs serves its own folder.
A file with a metadata suffix (:data:`META_SUFFIXES`) that is not metadata is tried as a
waveform file, and reported when it is neither. Every XML document goes through
:func:`seisliq._xml.check_xml`, and every file is sized against the memory budget first.
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from pathlib import Path

from obspy import read_inventory

from .._xml import check_xml
from ..events import Event, read_events
from .formats import read_waveforms
from .memory import check_metadata
from .paths import Problem, path_text

__all__ = [
    "META_SUFFIXES",
    "given_events",
    "given_inventory",
    "one_event_per_id",
    "read_metadata",
    "sort_inputs",
]

#: suffixes tried as metadata (StationXML, QuakeML, catalogs) before waveforms
META_SUFFIXES = frozenset({".xml", ".quakeml", ".qml", ".json", ".geojson", ".csv"})


def read_metadata(path: Path, memory: int | None = None) -> tuple[str, object]:
    """Read a metadata file: ("inventory", Inventory) or ("events", [Event]); ValueError else.

    Every XML document goes through :func:`seisliq._xml.check_xml` first, and a file whose
    parsing would pass the memory budget (``memory`` [bytes], default
    :func:`seisliq.records.memory.default_budget`) is refused from its size."""
    check_metadata(path, memory, f"metadata {path_text(path)}")
    suffix = path.suffix.lower()
    if suffix in (".xml", ".quakeml", ".qml"):
        check_xml(path, f"metadata {path_text(path)}")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return "inventory", read_inventory(str(path))
        except Exception:  # not StationXML: try QuakeML below
            pass
    events = read_events(path, memory=memory)
    if not events:
        raise ValueError("no earthquake in it (not an event catalog)")
    return "events", events


def one_event_per_id(events: list[Event]) -> list[Event]:
    """``events`` with repeats of one event (the same id, time, place and magnitude, e.g. in
    two catalogs given) kept once; ValueError when one id names two different events."""
    seen: dict[str, Event] = {}
    out = []
    for ev in events:
        if not ev.id:
            out.append(ev)
            continue
        first = seen.get(ev.id)
        if first is None:
            seen[ev.id] = ev
            out.append(ev)
        elif first.replace(source=ev.source) != ev:
            raise ValueError(
                f"events: id {ev.id!r} names two different events ({first.source or 'given'}: "
                f"{first.time}, M {first.magnitude}; {ev.source or 'given'}: {ev.time}, "
                f"M {ev.magnitude}): duplicate ids refused"
            )
    return out


def given_events(events, catalogs, budget: int) -> list[Event]:
    """The events given for every record (in code and in catalog files), once per id."""
    found = list(events or [])
    for cat in catalogs:
        found += read_events(cat, memory=budget)  # one that fails is an error
    return one_event_per_id(found)


def given_inventory(inventories, budget: int):
    """The StationXML inventories given for every record, merged (None without any)."""
    inventory = None
    for inv_path in inventories:
        kind, obj = read_metadata(Path(inv_path), budget)
        if kind != "inventory":
            raise ValueError(f"inventories: {inv_path} is not StationXML")
        inventory = obj if inventory is None else inventory + obj
    return inventory


def sort_inputs(files: list[Path], inventory, budget: int, problems: list[Problem]):
    """Pass 1: the metadata among the inputs (StationXML for all records, catalogs for their
    folder's) and the waveform files by folder: (inventory, folder events, folder files).
    A file with a metadata suffix that is not metadata is tried as a waveform file."""
    folder_events: dict[Path, list[Event]] = defaultdict(list)
    waveform_files: dict[Path, list[Path]] = defaultdict(list)
    for f in files:
        if f.suffix.lower() not in META_SUFFIXES:
            waveform_files[f.parent].append(f)
            continue
        try:
            kind, obj = read_metadata(f, budget)
        except Exception as meta_exc:  # not metadata: maybe a waveform after all
            try:
                read_waveforms(f, budget)
            except ValueError:
                why = f"neither a waveform file nor metadata: {meta_exc}"
                problems.append(Problem(path_text(f), "error", why))
                continue
            waveform_files[f.parent].append(f)
            continue
        if kind == "inventory":
            inventory = obj if inventory is None else inventory + obj
            n = len(obj.get_contents()["channels"])
            problems.append(Problem(path_text(f), "metadata", f"StationXML, {n} channel(s)"))
        else:
            folder_events[f.parent] += obj
            problems.append(
                Problem(path_text(f), "metadata", f"event catalog, {len(obj)} event(s)")
            )
    return inventory, folder_events, waveform_files
