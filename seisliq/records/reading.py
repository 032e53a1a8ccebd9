"""Reading strong-motion files with ObsPy into records of acceleration components [m s-2].

A *record* is one sensor of one station during one earthquake: the components that share
network, station, location and sensor code (the first two letters of a SEED channel, or the
K-NET/KiK-net suffix: ``1`` borehole, ``2`` surface) and overlap in time, all in one folder.
Every file given is accounted for: its traces go into records, or the file (or trace) is
listed in the report with the reason (unreadable, truncated, units unknown, gaps, no horizontal
component, duplicate component); StationXML and catalog files are listed as used metadata.
"""

from __future__ import annotations

import math
import os
import stat
import warnings
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._xml import check_xml
from ..events import Event, read_catalog
from .event_check import EventCheck, assign_event
from .formats import (
    SAMPLING_RATE_RANGE_HZ,
    TRUNCATION_NOTE,
    check_sampling_rate,
    read_waveforms,
)
from .memory import RecordMemoryError, check_metadata, check_samples, default_budget
from .metrics import Processing
from .readers import FormatError, NotATimeSeries
from .readers._common import CUT_NOTE
from .units import (
    SAC_IACC,
    STANDARD_GRAVITY,
    UnitError,
    UserUnits,
    gravity_scale,
    knet_units_check,
    response_units,
    trace_from_response,
)

__all__ = [
    "Component",
    "Problem",
    "Record",
    "expand_paths",
    "path_text",
    "read_folder",
    "read_metadata",
    "scan_paths",
]

HORIZONTAL = frozenset({"E", "N", "1", "2", "EW", "NS"})
VERTICAL = frozenset({"Z", "3", "UD"})
#: suffixes tried as metadata (StationXML, QuakeML, catalogs) before waveforms
META_SUFFIXES = frozenset({".xml", ".quakeml", ".qml", ".json", ".geojson", ".csv"})
#: SAC ``idep`` codes of displacement (6, IDISP) and velocity (7, IVEL)
SAC_NOT_ACCELERATION = frozenset({6, 7})
#: SAC depths at or above this are taken as metres (SAC changed EVDP from km to m) [-]
SAC_DEPTH_METRES_ABOVE = 1000.0
#: Largest plausible peak ground acceleration [g]: the largest recorded is about 4.4 g
#: (IWTH25, 2008 Iwate-Miyagi Nairiku; Aoi et al. 2008, Science 322, 727-730,
#: doi:10.1126/science.1163113); 10 g leaves room for a larger one, not for a corrupt sample
#: (a K-NET spike gave Γ 5e28) or a unit error. As ``seisliq.fields.shakemap_grid``.
MAX_PGA_G = 10.0
#: Start of the note of a header station position that is not on the Earth (not used).
POSITION_NOTE = "station position not used"
#: Start of the flag of a channel whose samples are all equal (dead, or a constant).
DEAD_NOTE = "dead channel"
#: A component whose time span falls short of its record's longest by more than this many
#: seconds and this fraction of the longest span is flagged as cut short [s], [-]
SPAN_SHORTFALL_S = 2.0
SPAN_SHORTFALL_FRACTION = 0.05


@dataclass
class Problem:
    """A file (or one of its traces) that gives no record, or metadata used: ``status`` is
    "error" (not read), "refused" (read, but not usable), "skipped" (not opened: a link, a FIFO,
    a device, a second path to a file already read), "flagged" (used, with a doubt stated in
    the reason: e.g. truncated), or "metadata"."""

    path: str
    status: str
    reason: str
    trace_id: str = ""


@dataclass
class Component:
    """One acceleration component [m s-2] with its provenance."""

    path: str
    trace_id: str
    network: str
    station: str
    location: str
    channel: str
    orientation: str
    sensor: str
    acceleration: np.ndarray
    dt: float
    starttime: object
    endtime: object
    units_source: str
    file_format: str
    station_coords: tuple[float, float] | None = None
    header_event: Event | None = None
    header_pga: float | None = None  #: the header's peak [m s-2]: K-NET "Max. Acc.", ...
    notes: list[str] = field(default_factory=list)
    #: the agency's processing stage: raw, uncorrected, corrected ("" when the format says not)
    processing: str = ""
    #: False when the file gives no usable start time (``starttime`` is then 1970-01-01)
    start_time_known: bool = True
    #: the origin time the header states, and its resolution [s] (None: not stated)
    header_origin: object = None
    header_origin_precision_s: float = 1.0
    #: half a unit of the header peak's last digit [m s-2]
    header_pga_atol: float = 0.0

    @property
    def horizontal(self) -> bool:
        return self.orientation in HORIZONTAL


@dataclass
class Record:
    """The components of one sensor during one event, with station and event."""

    components: list[Component]
    station_coords: tuple[float, float] | None
    event: Event | None = None
    event_source: str = ""
    epicentral_km: float | None = None
    #: doubts about the record, each naming its component (truncated file, short span)
    flags: list[str] = field(default_factory=list)
    #: the start time against the event used (or rejected); None without any event
    event_check: EventCheck | None = None
    #: events rejected for this record, each with the reason
    rejected_events: list[str] = field(default_factory=list)

    @property
    def first(self) -> Component:
        return self.components[0]

    @property
    def horizontals(self) -> list[Component]:
        return [c for c in self.components if c.horizontal]


def path_text(path: str | os.PathLike) -> str:
    """A path as text for tables and reports: bytes of a file name that are not UTF-8 appear as
    backslash escapes (``\\xff``) instead of breaking the CSV writer."""
    raw = os.fsencode(path)
    return raw.decode("utf-8", errors="backslashreplace")


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _classify(path: Path) -> str | None:
    """None for a regular file (or a link to one); else why the path is not read."""
    try:
        st = os.lstat(path)
    except OSError as exc:
        return f"cannot be examined: {exc.strerror}"
    if stat.S_ISREG(st.st_mode):
        return None
    if stat.S_ISLNK(st.st_mode):
        try:
            target = os.stat(path)
        except OSError:
            return "broken symbolic link (its target does not exist)"
        if stat.S_ISREG(target.st_mode):
            return None
        if stat.S_ISDIR(target.st_mode):
            return "symbolic link to a folder: not followed (give the folder itself)"
        return f"symbolic link to {_kind(target.st_mode)}: not read"
    return f"{_kind(st.st_mode)}: not read"


def scan_paths(paths) -> tuple[list[Path], list[Problem]]:
    """Files named by ``paths`` (files, or folders searched recursively), sorted and unique,
    and every other entry met with the reason it is not read.

    Nothing is dropped without a word: broken links, links to folders (not followed: no
    loops), FIFOs, sockets and devices (never opened: a FIFO would block) each get a report
    line. File names that are not UTF-8 are kept as the file system gives them.
    """
    files: list[Path] = []
    skipped: list[Problem] = []

    def visit(p: Path) -> None:
        why = _classify(p)
        if why is None:
            files.append(p)
        else:
            skipped.append(Problem(path_text(p), "skipped", why))

    for given in paths:
        given = Path(given)
        if given.is_dir() and not given.is_symlink():
            for root, dirs, names in os.walk(given, followlinks=False):
                dirs.sort()
                base = Path(root)
                for d in dirs:
                    if (base / d).is_symlink():
                        why = _classify(base / d) or "symbolic link: not followed"
                        skipped.append(Problem(path_text(base / d), "skipped", why))
                for name in sorted(names):
                    visit(base / name)
        elif given.is_dir():  # a link to a folder given by name: the user asked for it
            for root, dirs, names in os.walk(given, followlinks=False):
                dirs.sort()
                for name in sorted(names):
                    visit(Path(root) / name)
        elif os.path.lexists(given):
            visit(given)
        else:
            raise ValueError(f"paths: {given} is neither a file nor a folder")
    seen: dict[Path, Path] = {}
    unique = []
    for p in sorted(files):
        key = p.resolve()
        if key in seen:
            skipped.append(
                Problem(path_text(p), "skipped", f"the same file as {seen[key]}: read once")
            )
        else:
            seen[key] = p
            unique.append(p)
    return unique, skipped


def expand_paths(paths) -> list[Path]:
    """The readable files of :func:`scan_paths` (what it skips is not returned)."""
    return scan_paths(paths)[0]


def _split_channel(channel: str) -> tuple[str, str]:
    """(orientation, sensor code) of a channel: 'HNE' -> ('E', 'HN'), 'EW2' -> ('EW', '2')."""
    c = channel.upper()
    if c[:2] in ("EW", "NS", "UD"):
        return c[:2], c[2:]
    if len(c) == 3:
        return c[2], c[:2]
    return c, ""


def read_metadata(path: Path, memory: int | None = None) -> tuple[str, object]:
    """Read a metadata file: ("inventory", Inventory) or ("events", [Event]); ValueError else.

    Every XML document goes through :func:`seisliq._xml.check_xml` first, and a file whose
    parsing would pass the memory budget (``memory`` [bytes], default
    :func:`seisliq.records.memory.default_budget`) is refused from its size."""
    from obspy import read_inventory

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
    events = read_catalog(path, memory=memory)
    if not events:
        raise ValueError("no earthquake in it (not an event catalog)")
    return "events", events


def _header_coords(trace, notes: list[str] | None = None) -> tuple[float, float] | None:
    """The station position the header gives, or None; a position off the Earth is not used
    and ``notes`` gets the reason."""
    coords = trace.stats.get("coordinates")
    found = []
    if coords and "latitude" in coords and "longitude" in coords:
        found.append((float(coords["latitude"]), float(coords["longitude"])))
    for key in ("knet", "sac"):
        hdr = trace.stats.get(key)
        if hdr and "stla" in hdr and "stlo" in hdr:
            found.append((float(hdr["stla"]), float(hdr["stlo"])))
    for lat, lon in found:
        if _station_position_ok(lat, lon):
            return lat, lon
        if notes is not None and math.isfinite(lat) and math.isfinite(lon):
            notes.append(
                f"{POSITION_NOTE}: the header's station latitude {lat:g}, longitude {lon:g} "
                "is outside -90..90, -180..360 degrees"
            )
    return None


def _station_position_ok(lat: float, lon: float) -> bool:
    """A station position on the Earth: latitude in [-90, 90], longitude in [-180, 360] (as
    :class:`seisliq.events.Event`); else the header's position is not used (a record without
    a position gets no distance, rather than a wrong one)."""
    return math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 360


def _header_event(trace, path: str, notes: list[str] | None = None) -> Event | None:
    """The earthquake the header states, or None; one whose values are out of their domains
    (e.g. latitude 141.5) is not used and ``notes`` gets the reason."""
    st = trace.stats
    try:
        stated = st.get("seisliq", {}).get("header_event")
        if stated:
            if stated.get("time") is None or None in (stated["latitude"], stated["longitude"]):
                return None
            if not (math.isfinite(stated["latitude"]) and math.isfinite(stated["longitude"])):
                return None
            depth = stated.get("depth_km")
            return Event(
                time=stated["time"],
                latitude=float(stated["latitude"]),
                longitude=float(stated["longitude"]),
                depth_km=float(depth) if depth is not None and math.isfinite(depth) else 0.0,
                magnitude=stated.get("magnitude"),
                magnitude_type=(stated.get("magnitude_type") or "?")
                + f" ({st.seisliq.format} header)",
                source=f"header {path}",
            )
        if "knet" in st and "evot" in st.knet:
            k = st.knet
            return Event(
                time=k.evot,
                latitude=float(k.evla),
                longitude=float(k.evlo),
                depth_km=float(k.evdp),
                magnitude=float(k.mag) if "mag" in k else None,
                magnitude_type="Mj (JMA, K-NET header)",
                source=f"header {path}",
            )
        if "sac" in st and all(x in st.sac for x in ("evla", "evlo", "o")):
            s = st.sac
            depth = float(s.get("evdp", 0.0))
            if depth >= SAC_DEPTH_METRES_ABOVE:
                depth /= 1000.0
            return Event(
                time=st.starttime - float(s.get("b", 0.0)) + float(s.o),
                latitude=float(s.evla),
                longitude=float(s.evlo),
                depth_km=depth,
                magnitude=float(s.mag) if "mag" in s else None,
                magnitude_type="SAC header",
                source=f"header {path}",
            )
    except (ValueError, TypeError, AttributeError) as exc:
        if notes is not None:
            notes.append(f"header event not used: {exc}")
        return None
    return None


def _inventory_coords(inventory, trace) -> tuple[float, float] | None:
    if inventory is None:
        return None
    try:
        c = inventory.get_coordinates(trace.id, trace.stats.starttime)
        lat, lon = float(c["latitude"]), float(c["longitude"])
    except Exception:  # ObsPy raises a bare Exception when absent
        return None
    return (lat, lon) if _station_position_ok(lat, lon) else None


def _convert(trace, path, fmt, inventory, user_units, processing, full_response, gravity):
    """Acceleration [m s-2] of ``trace`` and the source of its units (UnitError if unknown)."""
    dt = trace.stats.delta
    own = trace.stats.get("seisliq")
    if own is not None:  # seisliq's own readers: SI already, from the file's header
        if own.get("quantity") != "acceleration":
            raise UnitError(f"{fmt} trace of {own.get('quantity')}, not acceleration")
        return np.asarray(trace.data, dtype=np.float64), f"{fmt} header: {own['scale']}"
    if fmt == "KNET":
        knet_units_check(path, trace)
        acc = trace.data.astype(np.float64)
        acc *= trace.stats.calib
        return acc, "K-NET scale factor (gal)"
    if response_units(inventory, trace.id, trace.stats.starttime) is not None:
        tr = trace.copy()
        source = trace_from_response(tr, inventory, processing.band(dt), full_response)
        return np.asarray(tr.data, dtype=np.float64), source
    if fmt == "SAC" and trace.stats.sac.get("idep") in SAC_NOT_ACCELERATION:
        raise UnitError(
            f"SAC idep={trace.stats.sac.get('idep')} says displacement or velocity, "
            "not acceleration (8, IACC)"
        )
    if user_units is not None:
        acc = trace.data.astype(np.float64)
        acc *= user_units.factor
        return acc, f"user: data x {user_units.gain:g} in {user_units.units}"
    if fmt == "SAC":
        idep = trace.stats.sac.get("idep")
        if idep != SAC_IACC:
            raise UnitError(
                f"SAC idep={idep} is not acceleration (8, IACC) and no units were given"
            )
        if gravity is None:
            raise UnitError(
                "SAC idep=8 (acceleration) without a scale: no vertical SAC channel of this "
                "station carries gravity; give the units (e.g. --units g)"
            )
        name, factor = gravity
        return (
            trace.data.astype(np.float64) * trace.stats.calib * factor,
            f"SAC idep=8, scale {name} from gravity on the vertical channel",
        )
    raise UnitError(
        f"no StationXML response for {trace.id} at {trace.stats.starttime} and no units "
        f"given ({fmt} data are counts or of unknown scale)"
    )


def _implausible_peak(acc: np.ndarray) -> str:
    """Why a component's peak acceleration about its mean is not physical ("" when it is):
    above :data:`MAX_PGA_G` g (computed without a temporary array)."""
    mean = float(acc.mean())
    peak = max(float(acc.max()) - mean, mean - float(acc.min()))
    if peak > MAX_PGA_G * STANDARD_GRAVITY:
        return (
            f"peak acceleration {peak:.4g} m/s2 ({peak / STANDARD_GRAVITY:.4g} g) about the mean: "
            f"not physical, allowed up to {MAX_PGA_G:g} g (the largest recorded is about 4.4 g): "
            "a corrupt sample or a unit error"
        )
    return ""


def _flags(comps: list[Component]) -> list[str]:
    """Doubts about a record's data: a component read from a truncated file, or one whose span
    falls well short of its partners' (a cut file, a lost end): its peak may be missed."""
    flags = []
    spans = {c.channel: float(c.endtime - c.starttime) for c in comps}
    longest = max(spans.values())
    for c in comps:
        flags += [
            f"{c.channel}: {n}"
            for n in c.notes
            if n.startswith((TRUNCATION_NOTE, CUT_NOTE, POSITION_NOTE))
        ]
        lo, hi = float(c.acceleration.min()), float(c.acceleration.max())
        if lo == hi:
            flags.append(
                f"{c.channel}: {DEAD_NOTE} (all {c.acceleration.size} samples equal "
                f"{lo:g} m/s2): no shaking measured, its PGA of 0 is no evidence of the "
                "rigid regime"
            )
        short = longest - spans[c.channel]
        if short > max(SPAN_SHORTFALL_S, SPAN_SHORTFALL_FRACTION * longest):
            flags.append(
                f"{c.channel}: spans {spans[c.channel]:.1f} s, its partners up to {longest:.1f} s "
                "(cut short: its peak may be missing)"
            )
    return flags


def _without_duplicates(candidates: list, problems: list) -> list:
    """One component per orientation, in the order read: of a component read twice (two
    copies of a file) the one whose file raised the fewest doubts is kept -- the first on a
    tie -- and the other is reported as a duplicate."""
    best: dict[str, tuple[int, int]] = {}
    for k, (doubts, c) in enumerate(candidates):
        if c.orientation not in best or doubts < best[c.orientation][0]:
            best[c.orientation] = (doubts, k)
    keep = {k for _, k in best.values()}
    for k, (_, c) in enumerate(candidates):
        if k not in keep:
            problems.append(
                Problem(c.path, "refused", f"duplicate {c.orientation} component", c.trace_id)
            )
    return [c for k, (_, c) in enumerate(candidates) if k in keep]


def _cluster(items):
    """Split (start, end, item) triples into groups overlapping in time."""
    items = sorted(items, key=lambda x: x[0])
    groups, end = [], None
    for start, stop, item in items:
        if groups and start <= end:
            groups[-1].append(item)
            end = max(end, stop)
        else:
            groups.append([item])
            end = stop
    return groups


def read_folder(
    files: list[Path],
    *,
    inventory=None,
    events: list[Event] | None = None,
    user_units: UserUnits | None = None,
    processing: Processing | None = None,
    full_response: bool = False,
    memory: int | None = None,
) -> tuple[list[Record], list[Problem]]:
    """Records of waveform ``files`` (one folder), and the problems met.

    ``events`` are the catalog events available to these records (given and found in the
    folder); the match rule is :func:`seisliq.events.match_event`, and the event found must
    fit the record's start time (:func:`seisliq.records.event_check.assign_event`).
    ``memory`` is the budget [bytes] (default :func:`seisliq.records.memory.default_budget`):
    a file or trace whose processing, with the folder's records read before it, would pass it
    is refused with the estimate (:mod:`seisliq.records.memory`), before its samples are read
    where its header states their number.

    Plausibility (refused per trace, with the reason): a sampling rate outside
    :data:`seisliq.records.formats.SAMPLING_RATE_RANGE_HZ`; a peak acceleration about the mean
    above :data:`MAX_PGA_G`. Flagged per record: a dead (constant) channel.
    """
    processing = processing or Processing()
    budget = default_budget() if memory is None else int(memory)
    problems: list[Problem] = []
    raw = []  # (path, trace, format, warnings)
    held = 0  # samples of the traces kept so far
    for path in files:
        try:
            stream, caught = read_waveforms(path, budget, held)
        except RecordMemoryError as exc:
            problems.append(Problem(path_text(path), "refused", f"memory: {exc}"))
            continue
        except NotATimeSeries as exc:
            problems.append(Problem(path_text(path), "refused", f"{exc.format} file: {exc}"))
            continue
        except FormatError as exc:
            fmt = getattr(exc, "format", "")
            why = f"not readable as {fmt}: {exc}" if fmt else f"not readable by ObsPy: {exc}"
            problems.append(Problem(path_text(path), "error", why))
            continue
        except ValueError as exc:
            problems.append(Problem(path_text(path), "error", f"not readable by ObsPy: {exc}"))
            continue
        if len(stream) == 0:
            problems.append(Problem(path_text(path), "error", "no trace in the file"))
            continue
        fmt = stream[0].stats.get("_format", "?")
        with warnings.catch_warnings(record=True) as more:
            warnings.simplefilter("always")
            try:
                stream.merge(method=1)
            except Exception as exc:  # e.g. one id at two sampling rates
                problems.append(
                    Problem(path_text(path), "refused", f"traces cannot be merged: {exc}")
                )
                continue
        caught += [str(w.message).strip().splitlines()[0] for w in more]
        if len(stream) == 0:  # e.g. only empty traces, which merging drops
            problems.append(Problem(path_text(path), "error", "no samples in the file"))
            continue
        for tr in stream:
            rate = float(tr.stats.sampling_rate)
            if not (np.isfinite(rate) and rate > 0):
                problems.append(
                    Problem(
                        path_text(path),
                        "refused",
                        f"sampling rate {rate:g} Hz in the header (delta "
                        f"{float(tr.stats.delta):g} s): allowed "
                        f"{SAMPLING_RATE_RANGE_HZ[0]:g}-{SAMPLING_RATE_RANGE_HZ[1]:g} Hz",
                        tr.id,
                    )
                )
                continue
            try:
                check_sampling_rate(rate, f"{fmt} header of {tr.id}")
                check_samples(tr.stats.npts, budget, held, source=f"{fmt} trace {tr.id}")
            except RecordMemoryError as exc:
                problems.append(Problem(path_text(path), "refused", f"memory: {exc}", tr.id))
                continue
            except ValueError as exc:
                problems.append(Problem(path_text(path), "refused", str(exc), tr.id))
                continue
            if np.ma.isMaskedArray(tr.data) and np.ma.count_masked(tr.data):
                problems.append(
                    Problem(path_text(path), "refused", "data gaps in the trace", trace_id=tr.id)
                )
                continue
            if tr.stats.npts < 16:
                problems.append(
                    Problem(path_text(path), "refused", f"only {tr.stats.npts} samples", tr.id)
                )
                continue
            raw.append((str(path), tr, fmt, caught))
            held += tr.stats.npts

    doubts_of: dict[str, int] = defaultdict(int)  # header notes of each file, all traces
    for path, tr, _, _ in raw:
        doubts_of[path] += len(tr.stats.get("seisliq", {}).get("notes", []))
    groups = defaultdict(list)
    for item in raw:
        tr = item[1]
        orientation, sensor = _split_channel(tr.stats.channel)
        # an agency's uncorrected and corrected versions of one record are two records
        stage = tr.stats.get("seisliq", {}).get("processing", "")
        key = (tr.stats.network, tr.stats.station, tr.stats.location, sensor, stage)
        groups[key].append((tr.stats.starttime, tr.stats.endtime, (item, orientation, sensor)))

    records: list[Record] = []
    for key in sorted(groups):
        for cluster in _cluster(groups[key]):
            gravity = None
            for (_, tr, fmt, _), orientation, _ in cluster:
                if fmt == "SAC" and orientation in VERTICAL and tr.stats.sac.get("idep") == 8:
                    gravity = gravity_scale(float(np.mean(tr.data)) * tr.stats.calib)
                    if gravity is not None:
                        break
            candidates: list[tuple[int, Component]] = []  # (doubts of its file, component)
            for (path, tr, fmt, caught), orientation, sensor in cluster:
                try:
                    acc, source = _convert(
                        tr, path, fmt, inventory, user_units, processing, full_response, gravity
                    )
                except UnitError as exc:
                    problems.append(Problem(path_text(path), "refused", f"units: {exc}", tr.id))
                    continue
                except Exception as exc:  # e.g. ObsPy failing on a response: never stop
                    problems.append(
                        Problem(
                            path_text(path),
                            "refused",
                            f"units: {type(exc).__name__}: {exc}",
                            tr.id,
                        )
                    )
                    continue
                if not np.all(np.isfinite(acc)):
                    problems.append(
                        Problem(path_text(path), "refused", "non-finite samples", tr.id)
                    )
                    continue
                implausible = _implausible_peak(acc)
                if implausible:
                    problems.append(Problem(path_text(path), "refused", implausible, tr.id))
                    continue
                knet = tr.stats.get("knet", {})
                own = tr.stats.get("seisliq", {})
                stated = own.get("header_event") or {}
                if own:
                    header_pga = own.get("header_peak")
                else:
                    header_pga = 0.01 * knet["accmax"] if "accmax" in knet else None
                position_notes: list[str] = []
                coords = _header_coords(tr, position_notes) or _inventory_coords(inventory, tr)
                candidates.append(
                    (
                        len(caught) + doubts_of.get(str(path), 0),
                        Component(
                            path=path_text(path),
                            trace_id=tr.id,
                            network=tr.stats.network,
                            station=tr.stats.station,
                            location=tr.stats.location,
                            channel=tr.stats.channel,
                            orientation=orientation,
                            sensor=sensor,
                            acceleration=acc,
                            dt=float(tr.stats.delta),
                            starttime=tr.stats.starttime,
                            endtime=tr.stats.endtime,
                            units_source=source,
                            file_format=fmt,
                            station_coords=coords,
                            header_event=_header_event(tr, path, position_notes),
                            header_pga=header_pga,
                            notes=list(
                                dict.fromkeys([*caught, *own.get("notes", []), *position_notes])
                            ),
                            processing=own.get(
                                "processing", "raw" if fmt in ("KNET", "MSEED") else ""
                            ),
                            start_time_known=own.get("start_time_known", True),
                            header_origin=stated.get("time"),
                            header_origin_precision_s=stated.get("time_precision_s", 1.0),
                            header_pga_atol=own.get("header_peak_atol", 0.0),
                        ),
                    )
                )
            comps = _without_duplicates(candidates, problems)
            if not comps:
                continue
            if not any(c.horizontal for c in comps):
                for c in comps:
                    problems.append(
                        Problem(
                            c.path, "refused", "record has no horizontal component", c.trace_id
                        )
                    )
                continue
            coords = next((c.station_coords for c in comps if c.station_coords), None)
            rec = Record(components=comps, station_coords=coords, flags=_flags(comps))
            for c in comps:
                for flag in rec.flags:
                    if flag.startswith(f"{c.channel}:"):
                        problems.append(Problem(c.path, "flagged", flag, c.trace_id))
            assign_event(rec, events or [], _header_event)
            records.append(rec)
    return records, problems


def hypocentral_km(record: Record) -> float | None:
    """Hypocentral distance [km], r² = r_epi² + depth² (paper, after eq 6), or None."""
    if record.event is None or record.epicentral_km is None:
        return None
    return math.hypot(record.epicentral_km, max(record.event.depth_km, 0.0))
