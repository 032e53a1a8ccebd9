r"""Does an earthquake fit a record? The record's start time against the origin time.

A record is an event window: a triggered accelerograph starts a little before the first
shaking it detects (its pre-event memory), and an event request to a data centre starts a
chosen time before the origin. Either way the lag of the record's start after the origin,

.. math:: \Delta = t_\mathrm{start} - t_0,

lies in a window bounded by the physics of the first arrival and by those buffers:

* :math:`\Delta \ge -B_\mathrm{pre}`: a record holds at most :data:`PRE_EVENT_S` of signal
  before the origin. The corpus's longest lead is 90 s (FDSN event windows); triggered
  recorders keep 10-30 s (UNAM CUP5: 20 s). :data:`PRE_EVENT_S` is twice the longest lead met.
* :math:`\Delta \le r/v_P + B_\mathrm{trig}`: a record starts before the P wave reaches the
  station at hypocentral distance :math:`r`, or at the latest :data:`TRIGGER_DELAY_S` after it
  (a trigger on the S wave or on the strong shaking). :math:`v_P` is
  :data:`P_SLOW_KMS`, slower than any crustal P wave, so that the bound is generous. The
  corpus's largest lag is +120 s (UNAM CUP5 at 308 km: P at 62 s, trigger 58 s later).
  Without station coordinates :math:`r` is :data:`UNKNOWN_DISTANCE_KM`.

Records on both mismatched folders of the shared corpus lag their ``event.json`` by 39 and 80
days; every correct pair is within -90...+120 s (PROVENANCE of ``strong_motion_world``).

A record without a start time (BHRC, USC, some film records, a recorder whose clock was not
set) cannot be checked this way. The event is then accepted only when the file's own header
states an origin time within :data:`HEADER_ORIGIN_TOLERANCE_S` of the catalog's
(``header-origin``); otherwise it is ``unverifiable`` and no distance is computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..events import match_event
from ..geo import epicentral_km

__all__ = [
    "HEADER_ORIGIN_TOLERANCE_S",
    "PRE_EVENT_S",
    "P_SLOW_KMS",
    "TRIGGER_DELAY_S",
    "UNKNOWN_DISTANCE_KM",
    "EventCheck",
    "assign_event",
    "check_event",
    "lag_window",
]

#: Longest a record may start before the origin [s] (twice the corpus's 90 s).
PRE_EVENT_S = 180.0
#: P-wave speed of the first-arrival bound [km s-1], slower than crustal P (5.5-6.5).
P_SLOW_KMS = 5.0
#: Longest a trigger may come after the P arrival [s] (the corpus: 58 s).
TRIGGER_DELAY_S = 120.0
#: Hypocentral distance of the bound when the station position is unknown [km] (eq 7's end).
UNKNOWN_DISTANCE_KM = 1000.0
#: Largest difference between a header's origin time and the catalog's [s] for a record
#: without a start time (USC headers give the origin to the minute).
HEADER_ORIGIN_TOLERANCE_S = 120.0

#: Statuses of a check.
STATUSES = ("fits", "header-origin", "mismatch", "unverifiable")


@dataclass(frozen=True)
class EventCheck:
    """The verdict on one (record, event) pair.

    Attributes
    ----------
    status : str     ``fits`` (the start lags the origin within the window), ``header-origin``
                     (no start time; the header's own origin agrees), ``mismatch`` or
                     ``unverifiable``; the event is used for ``fits`` and ``header-origin``
    reason : str     one sentence with the numbers
    lag_s : float    record start minus origin [s]; NaN without a start time
    window_s : tuple the allowed lag (low, high) [s]
    """

    status: str
    reason: str
    lag_s: float
    window_s: tuple[float, float]

    @property
    def usable(self) -> bool:
        return self.status in ("fits", "header-origin")


def lag_window(hypocentral_km: float | None) -> tuple[float, float]:
    """The allowed lag of a record's start after the origin [s] at a hypocentral distance [km]
    (None: unknown, :data:`UNKNOWN_DISTANCE_KM`)."""
    r = UNKNOWN_DISTANCE_KM if hypocentral_km is None else float(hypocentral_km)
    return (-PRE_EVENT_S, r / P_SLOW_KMS + TRIGGER_DELAY_S)


def _describe(event) -> str:
    ident = event.id or ("the file header's event" if "header" in event.source else "event")
    return f"{ident} ({event.time}, M{event.magnitude if event.magnitude is not None else '?'})"


def _span(seconds: float) -> str:
    a = abs(seconds)
    if a >= 2 * 86400:
        return f"{a / 86400:.1f} days"
    if a >= 2 * 3600:
        return f"{a / 3600:.1f} h"
    return f"{a:.1f} s"


def check_event(
    event,
    start,
    station: tuple[float, float] | None,
    *,
    start_known: bool = True,
    header_origin=None,
    header_origin_precision_s: float = 1.0,
) -> EventCheck:
    """Check ``event`` (a :class:`seisliq.events.Event` with a time) against a record.

    Parameters
    ----------
    event : Event                   the candidate earthquake (its ``time`` must be set)
    start : UTCDateTime             the record's first sample
    station : (lat, lon) or None    the station [degrees]
    start_known : bool              False when the file gives no start time
    header_origin : UTCDateTime     the origin time the file's header states, or None
    header_origin_precision_s : float  its resolution [s] (60 for a time to the minute)

    Returns
    -------
    EventCheck
    """
    r = None
    if station is not None:
        repi = epicentral_km(event.latitude, event.longitude, *station)
        r = math.hypot(repi, max(event.depth_km, 0.0))
    window = lag_window(r)
    where = f"at {r:.0f} km" if r is not None else "station position unknown"
    if event.time is None:
        return EventCheck(
            "unverifiable", f"{_describe(event)} has no origin time", math.nan, window
        )
    if not start_known:
        if header_origin is None:
            return EventCheck(
                "unverifiable",
                f"the file gives no record start time and no origin time to compare with "
                f"{_describe(event)}: not used",
                math.nan,
                window,
            )
        diff = float(header_origin - event.time)
        tol = max(HEADER_ORIGIN_TOLERANCE_S, header_origin_precision_s)
        if abs(diff) <= tol:
            return EventCheck(
                "header-origin",
                f"no record start time; the header's origin {header_origin} is "
                f"{diff:+.1f} s from {_describe(event)} (within {tol:g} s): used",
                math.nan,
                window,
            )
        return EventCheck(
            "mismatch",
            f"no record start time; the header's origin {header_origin} is {_span(diff)} "
            f"{'after' if diff > 0 else 'before'} {_describe(event)} (more than {tol:g} s): "
            "not this record's earthquake",
            math.nan,
            window,
        )
    lag = float(start - event.time)
    low, high = window
    if low <= lag <= high:
        return EventCheck(
            "fits",
            f"record starts {lag:+.1f} s after the origin of {_describe(event)} "
            f"(allowed {low:+.0f} to {high:+.0f} s, {where})",
            lag,
            window,
        )
    side = "after" if lag > 0 else "before"
    return EventCheck(
        "mismatch",
        f"record starts {_span(lag)} {side} the origin of {_describe(event)}; allowed "
        f"{low:+.0f} to {high:+.0f} s ({where}): not this record's earthquake",
        lag,
        window,
    )


def _epicentral(event, station) -> float | None:
    return None if station is None else epicentral_km(event.latitude, event.longitude, *station)


class _Assignment:
    """One record's earthquake being assigned: what the record says (start, end, station,
    start known, the header's origin) and the steps of :func:`assign_event`."""

    def __init__(self, record) -> None:
        comps = record.components
        self.record = record
        self.coords = record.station_coords
        self.start = min(c.starttime for c in comps)
        self.end = max(c.endtime for c in comps)
        self.start_known = all(getattr(c, "start_time_known", True) for c in comps)
        stated = next((c for c in comps if getattr(c, "header_origin", None) is not None), None)
        self.origin = stated.header_origin if stated else None
        self.precision = stated.header_origin_precision_s if stated else 1.0

    def strict(self, event) -> EventCheck:
        return check_event(
            event,
            self.start,
            self.coords,
            start_known=self.start_known,
            header_origin=self.origin,
            header_origin_precision_s=self.precision,
        )

    def reject(self, event, check: EventCheck) -> None:
        record = self.record
        record.rejected_events.append(f"{event.id or event.source}: {check.reason}")
        if record.event_check is None or record.event_check.usable:
            record.event_check = check

    def use(self, found: tuple, check: EventCheck, source: str) -> None:
        """Give the record ``found`` = (event, epicentral distance [km] or None)."""
        self.record.event, self.record.epicentral_km = found
        self.record.event_source = source
        self.record.event_check = check

    @staticmethod
    def missed(event, check: EventCheck) -> EventCheck:
        """The wide rule rejected ``event`` though its origin time fits: say why."""
        if not check.usable:
            return check
        return EventCheck(
            "mismatch",
            f"{_describe(event)}: its waves cannot be in the record (P at <= 8.5 km/s after "
            "the record ends, or the shaking over before it starts): not this record's "
            "earthquake",
            check.lag_s,
            check.window_s,
        )

    def from_catalog(self, events: list) -> bool:
        """Step 1: the catalog event whose waves are in the record and that fits its start
        (without a start time: the one nearest to the header's origin); True when used."""
        timed = [e for e in events if e.time is not None]
        if not self.start_known:
            if not timed:
                return False
            if self.origin is not None:
                pick = min(timed, key=lambda e: abs(e.time - self.origin))
            else:
                pick = timed[0]
            check = self.strict(pick)
            if check.usable:
                self.use((pick, _epicentral(pick, self.coords)), check, pick.source)
                return True
            self.reject(pick, check)
            return False
        notes = self.record.components[0].notes
        try:
            found = match_event(events, self.start, self.end, self.coords)
        except ValueError as exc:  # coordinates out of range in a header or catalog
            notes.append(f"event match failed: {exc}")
            found = None
        if events and found is None:
            notes.append(
                f"none of {len(events)} catalog event(s) can have shaken this record "
                "(origin time, P arrival and record window disagree)"
            )
            if timed:
                nearest = min(timed, key=lambda e: abs(e.time - self.start))
                self.reject(nearest, self.missed(nearest, self.strict(nearest)))
        if found is None:
            return False
        check = self.strict(found[0])
        if check.usable:
            self.use(found, check, found[0].source)
            return True
        self.reject(found[0], check)
        return False

    def from_header(self) -> None:
        """Step 2: the file header's own event, checked as a catalog's (without a start time
        it cannot be: unverifiable)."""
        record = self.record
        comps = record.components
        header = next((c.header_event for c in comps if c.header_event is not None), None)
        if header is None:
            return
        if not self.start_known:
            if record.event_check is None:
                record.event_check = EventCheck(
                    "unverifiable",
                    f"no record start time; only the file's own header names the earthquake "
                    f"({header.time}): give its catalog event to check it: not used",
                    math.nan,
                    lag_window(None),
                )
            return
        try:
            found = match_event([header], self.start, self.end, self.coords)
        except ValueError:
            found = None
        check = self.strict(header)
        if found is not None and check.usable:
            self.use(found, check, "file header")
            return
        check = self.missed(header, check)
        record.rejected_events.append(f"file header: {check.reason}")
        if record.event_check is None:
            record.event_check = check


def assign_event(record, events: list, header_event=None) -> None:
    """Give ``record`` its earthquake, checked (sets ``event``, ``epicentral_km``,
    ``event_source``, ``event_check`` and ``rejected_events``).

    Catalog events first: the candidate of :func:`seisliq.events.match_event` (waves in the
    record, largest eq-6 energy) must also pass :func:`check_event`; a record without a start
    time takes the catalog event nearest to its header's origin, accepted only when the two
    origins agree. Then the file header's own event (K-NET, SAC, the text formats), which must
    pass the same check; ``header_event`` None leaves it out. An event that fails is listed in
    ``rejected_events`` with the reason, and nothing is computed against it.
    """
    assignment = _Assignment(record)
    if assignment.from_catalog(events) or header_event is None:
        return
    assignment.from_header()
