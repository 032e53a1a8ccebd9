r"""The grid of a sweep: points Γ × f × water, the water conditions' mini-language and the
scene of each condition.

Water conditions are written ``"dry,saturated,immersed,L=0.02"``: ``L=<m>`` is a water table
``L`` metres below the grain surface (``water.mode = "table"``, ``water.water_table_depth =
L``); ``immersed`` keeps the base scene's clear-water height (or one intruder diameter).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..scene import Scene, scene_from_dict

__all__ = [
    "Point",
    "grid",
    "parse_floats",
    "parse_water",
    "point_key",
    "run_duration",
    "scene_for_water",
]

#: most runs a sweep (Γ × f × water) or one axis of it may ask for: each run takes seconds to
#: minutes, and the points, tasks and rows are held in memory
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Point:
    """One run of a sweep: Γ [-], f [Hz] and a water condition (see :func:`parse_water`)."""

    gamma: float
    frequency: float
    water: str

    @property
    def key(self) -> str:
        """See :func:`point_key`."""
        return point_key(self.water, self.gamma, self.frequency)


def point_key(water: str, gamma: float, frequency: float) -> str:
    """The key of a run in a results table: water, Γ and f to 6 digits."""
    return f"{water}|{float(gamma):.6g}|{float(frequency):.6g}"


def parse_water(spec: str | Sequence[str]) -> list[str]:
    """Water conditions from ``"dry,saturated,immersed,L=0.02"`` (L: water-table depth [m]).

    Returns the normalised names (``"L=0.02"`` stays as is, its depth validated > 0).
    """
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    out = []
    for raw in items:
        w = raw.strip()
        if not w:
            continue
        if w in ("dry", "saturated", "immersed"):
            out.append(w)
        elif w.startswith("L="):
            try:
                depth = float(w[2:])
            except ValueError:
                raise ValueError(f"water: {w!r} must be L=<depth in m>, e.g. L=0.02") from None
            if not (math.isfinite(depth) and depth > 0):
                raise ValueError(f"water: the depth L in {w!r} must be finite and > 0 m")
            out.append(f"L={depth:g}")
        else:
            raise ValueError(
                f"water: unknown condition {w!r}; allowed: dry, saturated, immersed, L=<m>"
            )
    if not out:
        raise ValueError("water: give at least one condition (dry, saturated, immersed, L=<m>)")
    return list(dict.fromkeys(out))


def parse_floats(spec: str | Iterable[float], name: str) -> list[float]:
    """``"0.01,0.02"`` or ``"log:0.005:0.5:9"`` / ``"lin:a:b:n"`` → list of positive floats."""
    if not isinstance(spec, str):
        vals = [float(v) for v in spec]
    elif spec.startswith(("log:", "lin:")):
        try:
            kind, a, b, n = spec.split(":")
            a, b, n = float(a), float(b), int(n)
        except ValueError:
            raise ValueError(
                f"{name}: {spec!r} must be log:START:STOP:N or lin:START:STOP:N"
            ) from None
        if n < 1 or a <= 0 or b <= 0:
            raise ValueError(f"{name}: {spec!r} needs START, STOP > 0 and N >= 1")
        if n > MAX_RUNS:
            raise ValueError(
                f"{name}: {spec!r} asks {n:,} values; allowed N <= {MAX_RUNS:,} (each value "
                "is a run of seconds to minutes)"
            )
        vals = list(np.geomspace(a, b, n) if kind == "log" else np.linspace(a, b, n))
    else:
        try:
            vals = [float(v) for v in spec.split(",") if v.strip()]
        except ValueError:
            raise ValueError(
                f"{name}: {spec!r} is not a comma-separated list of numbers"
            ) from None
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"{name}: values must be finite and > 0, got {spec!r}")
    return [float(f"{v:.6g}") for v in vals]


def grid(gammas: Iterable[float], freqs: Iterable[float], waters: Iterable[str]) -> list[Point]:
    """All points Γ × f × water (f outermost, then water, then Γ: a sweep cut short has
    every water condition at the frequencies it reached); more than :data:`MAX_RUNS` is
    refused before they are made."""
    waters = list(waters)
    gammas = list(gammas)
    freqs = list(freqs)
    n = len(gammas) * len(freqs) * len(waters)
    if n > MAX_RUNS:
        raise ValueError(
            f"--gamma × --freq × --water: {len(gammas):,} × {len(freqs):,} × {len(waters):,} = "
            f"{n:,} runs; allowed at most {MAX_RUNS:,} (each a run of seconds to minutes)"
        )
    return [Point(g, f, w) for f in freqs for w in waters for g in gammas]


def scene_for_water(base: Scene, water: str) -> Scene:
    """``base`` with the water condition ``water`` (dry, saturated, immersed, L=<m>).

    ``immersed`` keeps the base scene's clear-water height when it has one, else puts the
    water one intruder diameter (or 5 grain diameters without intruder) above the grains.
    """
    if water in ("dry", "saturated"):
        w = {"mode": water, "water_table_depth": 0.0, "above": 0.0}
    elif water == "immersed":
        above = base.water.above
        if not above > 0:
            above = base.intruder.diameter if base.intruder else 5 * base.grains.diameter
        w = {"mode": "immersed", "water_table_depth": 0.0, "above": above}
    else:
        (depth,) = [float(water[2:])]
        w = {"mode": "table", "water_table_depth": depth, "above": 0.0}
    d = base.as_dict()
    d["water"].update(w)
    return scene_from_dict(d, source=base.source)


def run_duration(base_duration: float, frequency: float, min_periods: float) -> float:
    """Shaking time: ``base_duration``, extended to ``min_periods`` periods at low f."""
    return float(max(base_duration, min_periods / frequency))
