"""Waveform units: every trace becomes ground acceleration in m s-2, or is refused.

The only unit conversion of waveforms in seisliq. A trace's units are established, in this order:

1. **K-NET / KiK-net ASCII**: the header's ``Scale Factor`` must read ``(gal)/...``; ObsPy's
   ``stats.calib`` (scale factor × 0.01) then converts counts to m s-2. A record shorter than
   the header's ``Duration Time`` is refused as truncated.
2. **StationXML** (any format): a response for the trace's SEED id at its start time. Input
   units of acceleration (``M/S**2``): the overall sensitivity is removed (the flat pass band of
   a strong-motion accelerometer; ``full_response=True`` removes the full response instead).
   Velocity or displacement sensors (``M/S``, ``M``): ``remove_response(output="ACC")`` with a
   pre-filter matched to the processing band and water level 60 dB.
3. **User-given units**: ``units`` ("m/s2", "cm/s2", "gal", "mm/s2", "nm/s2", "g") and ``gain``,
   meaning data × gain is in ``units``. Used only where 1–2 do not apply (never overriding
   metadata that fix the units).
4. **SAC**: ``idep = 8`` (IACC) says the data are acceleration but writers use different scales
   (the SAC manual's nm s-2, m s-2, cm s-2, g). The scale is established from gravity when the
   same station's vertical SAC channel still carries it (a MEMS sensor: its mean is 1 g within
   2 % in exactly one of those scales); otherwise the trace is refused. SAC ``idep`` 6 or 7
   (displacement, velocity) is refused even with user-given units.

Anything else is refused with a reason: units are never guessed. The unit "g" is standard gravity,
9.80665 m s-2 (CGPM 1901); Γ = PGA/g elsewhere uses the paper's g (:data:`seisliq.constants.G`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "STANDARD_GRAVITY",
    "UNIT_FACTORS",
    "UnitError",
    "UserUnits",
    "gravity_scale",
    "knet_units_check",
    "response_units",
    "to_acceleration",
    "trace_from_response",
]

#: Standard gravity [m s-2], the unit "g" of accelerometers (CGPM 1901).
STANDARD_GRAVITY = 9.80665
#: Acceleration units accepted from a user or a gravity calibration, as factors to m s-2.
UNIT_FACTORS = {
    "m/s2": 1.0,
    "cm/s2": 1e-2,
    "gal": 1e-2,
    "mm/s2": 1e-3,
    "nm/s2": 1e-9,
    "g": STANDARD_GRAVITY,
}
#: Relative tolerance on 1 g for a gravity calibration of a SAC vertical channel.
GRAVITY_RTOL = 0.02
#: SAC ``idep`` code of acceleration (IACC).
SAC_IACC = 8
#: SAC ``idep`` codes of displacement (6, IDISP) and velocity (7, IVEL)
SAC_NOT_ACCELERATION = frozenset({6, 7})
#: StationXML input units of acceleration, velocity and displacement (upper case).
ACC_UNITS = {"M/S**2", "M/S2", "M/S/S", "M/SEC**2", "M/S^2"}
#: Acceleration units with an SI prefix on the metre, and the factor to m s-2 (SL.KOGS's
#: StationXML states NM/S**2: counts per nm s-2)
PREFIXED_ACC_UNITS = {
    f"{prefix}{suffix}": factor
    for prefix, factor in (("NM", 1e-9), ("UM", 1e-6), ("MM", 1e-3), ("CM", 1e-2))
    for suffix in ("/S**2", "/S2", "/S/S", "/SEC**2", "/S^2")
}
VEL_UNITS = {"M/S", "M/SEC"}
DISP_UNITS = {"M"}
#: Water level [dB] of ``remove_response`` for velocity or displacement sensors.
WATER_LEVEL_DB = 60.0


class UnitError(ValueError):
    """The units of a trace cannot be established (the reason is the message)."""


@dataclass(frozen=True)
class UserUnits:
    """A user-given conversion: data × ``gain`` is acceleration in ``units``.

    Attributes
    ----------
    units : str   one of :data:`UNIT_FACTORS`
    gain : float  multiplier from the file's data to ``units`` [-], > 0
    """

    units: str = "m/s2"
    gain: float = 1.0

    def __post_init__(self) -> None:
        if self.units not in UNIT_FACTORS:
            raise ValueError(f"units must be one of {sorted(UNIT_FACTORS)}, got {self.units!r}")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain out of domain: allowed > 0, got {self.gain}")

    @property
    def factor(self) -> float:
        """Multiplier from the file's data to m s-2."""
        return self.gain * UNIT_FACTORS[self.units]


def knet_units_check(path: str | Path, trace) -> None:
    """Check a K-NET/KiK-net trace's header: gal scale factor, complete record; else UnitError.

    ObsPy drops the unit of the ``Scale Factor`` line; it is read again here from the file.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096).decode("ascii", errors="replace").splitlines()[:17]
    except OSError as exc:  # pragma: no cover - the file was just read by ObsPy
        raise UnitError(f"cannot re-read the K-NET header: {exc}") from exc
    scale = [line for line in head if line.startswith("Scale Factor")]
    if not scale or "(gal)" not in scale[0]:
        raise UnitError(
            "K-NET header 'Scale Factor' does not give (gal): units of the counts unknown"
        )
    if not trace.stats.calib > 0:
        raise UnitError(f"K-NET scale factor is not positive (calib {trace.stats.calib})")
    duration = trace.stats.knet.get("duration")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise UnitError(f"K-NET header 'Duration Time(s)' is {duration:g}: allowed finite, > 0 s")
    if duration is not None:
        expected = round(duration * trace.stats.sampling_rate)
        # the header duration counts the samples (npts = duration * rate), allow one sample
        if trace.stats.npts < expected - 1:
            raise UnitError(
                f"truncated K-NET record: {trace.stats.npts} samples, the header's Duration "
                f"Time {duration:g} s at {trace.stats.sampling_rate:g} Hz needs {expected}"
            )


def gravity_scale(vertical_mean: float) -> tuple[str, float] | None:
    """The unit in which a vertical channel's mean equals 1 g (within 2 %), or None.

    Parameters
    ----------
    vertical_mean : float  mean of the raw vertical data (file units)

    Returns
    -------
    (unit name, factor to m s-2), or None when no unit, or more than one, matches.
    """
    hits = [
        (name, factor)
        for name, factor in UNIT_FACTORS.items()
        if name != "gal" and abs(vertical_mean * factor / STANDARD_GRAVITY - 1.0) <= GRAVITY_RTOL
    ]
    return hits[0] if len(hits) == 1 else None


def response_units(inventory, seed_id: str, time) -> tuple[object, str] | None:
    """The response of ``seed_id`` at ``time`` in ``inventory`` and its input units, or None."""
    if inventory is None:
        return None
    try:
        response = inventory.get_response(seed_id, time)
    except Exception:  # ObsPy raises a bare Exception when the channel is absent
        return None
    sens = response.instrument_sensitivity
    if sens is None or not sens.value:
        raise UnitError(f"StationXML response of {seed_id} has no instrument sensitivity")
    return response, str(sens.input_units or "").strip().upper()


def trace_from_response(trace, inventory, band: tuple[float, float], full: bool) -> str:
    """Convert ``trace`` in place to m s-2 with its StationXML response; return the source text.

    Raises UnitError when the response's input units are not acceleration, velocity or
    displacement. ``band`` is the processing pass band [Hz] used for the pre-filter.
    """
    found = response_units(inventory, trace.id, trace.stats.starttime)
    assert found is not None
    response, units = found
    if units in PREFIXED_ACC_UNITS:  # the sensitivity, then the prefix (ObsPy's response
        # removal takes the input unit as SI: its result would be off by the prefix)
        value = response.instrument_sensitivity.value
        factor = PREFIXED_ACC_UNITS[units]
        trace.data = trace.data.astype(np.float64) / value * factor
        return f"StationXML sensitivity {value:.6g} counts/({units.lower()}) x {factor:g}"
    if units in ACC_UNITS and not full:
        value = response.instrument_sensitivity.value
        trace.data = trace.data.astype(np.float64) / value
        return f"StationXML sensitivity {value:.6g} counts/(m/s2)"
    if units in ACC_UNITS | VEL_UNITS | DISP_UNITS:
        f_hp, f_lp = band
        nyq = 0.5 * trace.stats.sampling_rate
        pre = (0.5 * f_hp, f_hp, min(f_lp, 0.9 * nyq), min(1.2 * f_lp, 0.95 * nyq))
        trace.data = trace.data.astype(np.float64)
        trace.remove_response(
            inventory=inventory, output="ACC", pre_filt=pre, water_level=WATER_LEVEL_DB
        )
        return f"StationXML remove_response ({units} -> ACC)"
    raise UnitError(
        f"StationXML input units of {trace.id} are {units or 'empty'}: "
        "not acceleration, velocity or displacement"
    )


def to_acceleration(
    trace,
    path: str,
    fmt: str,
    *,
    inventory=None,
    user_units: UserUnits | None = None,
    processing=None,
    full_response: bool = False,
    gravity: tuple[str, float] | None = None,
) -> tuple[np.ndarray, str]:
    """Acceleration [m s-2] of ``trace`` (of file ``path``, format ``fmt``) and the source of
    its units, in the order of the module docstring; UnitError when they are unknown.

    ``processing`` (a :class:`seisliq.records.metrics.Processing`) gives the pass band of a
    StationXML response removal; ``gravity`` is the scale of the station's SAC channels found
    from gravity on its vertical (:func:`gravity_scale`), or None."""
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
