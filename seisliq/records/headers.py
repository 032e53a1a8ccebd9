"""What a waveform file's header says beyond its samples: the station's position, the earthquake.

K-NET and SAC headers (``stats.knet``, ``stats.sac``) and seisliq's text readers
(``stats.seisliq.header_event``, ``stats.coordinates``) state a station and often an event. A
value out of its domain (a latitude of 141.5, a NaN) is not used, and the component's notes
get the reason: a record without a position gets no distance, rather than a wrong one.
"""

from __future__ import annotations

import math

from ..events import Event

__all__ = [
    "POSITION_NOTE",
    "SAC_DEPTH_METRES_ABOVE",
    "header_coords",
    "header_event",
    "inventory_coords",
    "station_position_ok",
]

#: SAC depths at or above this are taken as metres (SAC changed EVDP from km to m) [-]
SAC_DEPTH_METRES_ABOVE = 1000.0
#: Start of the note of a header station position that is not on the Earth (not used).
POSITION_NOTE = "station position not used"


def header_coords(trace, notes: list[str] | None = None) -> tuple[float, float] | None:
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
        if station_position_ok(lat, lon):
            return lat, lon
        if notes is not None and math.isfinite(lat) and math.isfinite(lon):
            notes.append(
                f"{POSITION_NOTE}: the header's station latitude {lat:g}, longitude {lon:g} "
                "is outside -90..90, -180..360 degrees"
            )
    return None


def station_position_ok(lat: float, lon: float) -> bool:
    """A station position on the Earth: latitude in [-90, 90], longitude in [-180, 360] (as
    :class:`seisliq.events.Event`); else the header's position is not used (a record without
    a position gets no distance, rather than a wrong one)."""
    return math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 360


def header_event(trace, path: str, notes: list[str] | None = None) -> Event | None:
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


def inventory_dip(inventory, trace) -> float | None:
    """The dip [degrees, -90..90] the StationXML ``inventory`` gives for ``trace``'s channel,
    or None (no inventory, channel absent, dip not stated)."""
    if inventory is None:
        return None
    try:
        dip = float(inventory.get_orientation(trace.id, trace.stats.starttime)["dip"])
    except Exception:  # ObsPy raises a bare Exception when absent
        return None
    return dip if math.isfinite(dip) and -90.0 <= dip <= 90.0 else None


def inventory_coords(inventory, trace) -> tuple[float, float] | None:
    """The station position the StationXML ``inventory`` gives for ``trace``, or None."""
    if inventory is None:
        return None
    try:
        c = inventory.get_coordinates(trace.id, trace.stats.starttime)
        lat, lon = float(c["latitude"]), float(c["longitude"])
    except Exception:  # ObsPy raises a bare Exception when absent
        return None
    return (lat, lon) if station_position_ok(lat, lon) else None
