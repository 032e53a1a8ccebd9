r"""Threshold search: the rigid→liquefied onset Γ_L and the HL→GEL transition at a given f.

Instead of a dense grid in Γ, the transition is bracketed and then narrowed by *k-section in
log Γ* (k - 1 = ``jobs`` runs per round, run in parallel; bisection for one job) until
hi/lo < 1 + ``rtol``. Runs go through :func:`seisliq.dem.sweep.run_sweep`, so every run is a
row of a results table (a killed search resumes from it) and runs whose Σ2 has clearly settled
stop early (:class:`seisliq.dem.probes.EarlyStop`).

The saving is reported against the grid that reaches the same resolution over the initial
bracket: ⌈ln(hi₀/lo₀)/ln(1+rtol)⌉ + 1 full-length runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..constants import GEL_ACCEL_STD_G
from .probes import SLIP_ONSET, EarlyStop
from .scene import Scene
from .sweep import Point, run_sweep

__all__ = ["Onset", "find_onset", "is_above"]

CRITERIA = ("liquefied", "gel", "accel", "slip", "slip_deep")
#: the finest bracket a search may ask for: its runs' Γ are rounded to 6 significant digits
MIN_RTOL = 1e-4
#: early stop used by default (module-level so the default is one shared frozen object)
DEFAULT_EARLY_STOP = EarlyStop()


def is_above(row: dict[str, Any], criterion: str) -> bool:
    """Whether a run is past the transition (section 6 thresholds).

    ``liquefied``: Σ2_final < 0.9 (HL or GEL); ``gel``: regime GEL (liquefied and the
    relative acceleration std > 0.06 g); ``accel``: the relative acceleration std > 0.06 g
    alone (the intruder slides on the grains, Γ > Γ_GE; used for dry beds, where Σ2 is not
    monotonic in Γ); ``slip``: the bed's median permanent displacement exceeds
    :data:`~seisliq.dem.probes.SLIP_ONSET` grain diameters per cycle (the grains slide, eq 1a;
    a property of the bed alone, the same rule with or without water); ``slip_deep``: the
    same for the grains that start in the bottom half of the bed (under a dry layer sliding
    starts at depth, eq 3a / section 4.4).
    """
    if row["regime"] == "guard":
        raise ValueError(f"run at Γ = {row['gamma']:g} stopped by the guard: {row['error']}")
    if criterion == "liquefied":
        return row["regime"] in ("HL", "GEL")
    if criterion == "gel":
        return row["regime"] == "GEL"
    if criterion == "accel":
        return bool(row["accel_std_g"] > GEL_ACCEL_STD_G)
    if criterion in ("slip", "slip_deep"):
        col = "bed_slip" if criterion == "slip" else "bed_slip_deep"
        slip = row.get(col, float("nan"))
        if row.get("stopped_early") in (True, 1, "1", "True", "true"):
            raise ValueError(
                f"run at Γ = {row['gamma']:g} was stopped early (a search with another "
                f"criterion wrote it): the {criterion} rule reads the whole run; use another "
                "results table"
            )
        if not math.isfinite(slip):
            raise ValueError(
                f"run at Γ = {row['gamma']:g} has no {col}: a table of an older version (use "
                "another results table), a run shorter than two cycles after the ramp, fewer "
                "than 4 samples per cycle (lower numerics.output_interval) or no grains there"
            )
        return bool(slip > SLIP_ONSET)
    raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")


@dataclass
class Onset:
    """Result of :func:`find_onset` (Γ values are Γ = Aω²/g)."""

    water: str
    frequency: float
    criterion: str
    lo: float  #: largest Γ found below the transition
    hi: float  #: smallest Γ found above it
    runs: int  #: runs made (or read back from the table)
    wall_s: float  #: their wall time [s]
    grid_runs: int  #: runs of the equivalent dense grid
    grid_wall_s: float  #: its estimated wall time (full-length runs) [s]
    rows: list[dict[str, Any]] = field(default_factory=list, repr=False)

    @property
    def gamma(self) -> float:
        """Γ at the transition: geometric mean of the bracket."""
        return math.sqrt(self.lo * self.hi)

    @property
    def half_width(self) -> float:
        """Half the bracket width, an uncertainty of :attr:`gamma` [-]."""
        return 0.5 * (self.hi - self.lo)

    def as_dict(self) -> dict[str, Any]:
        return {
            "water": self.water,
            "frequency": self.frequency,
            "criterion": self.criterion,
            "gamma": self.gamma,
            "lo": self.lo,
            "hi": self.hi,
            "half_width": self.half_width,
            "runs": self.runs,
            "wall_s": self.wall_s,
            "grid_runs": self.grid_runs,
            "grid_wall_s": self.grid_wall_s,
        }


def find_onset(
    base: Scene,
    water: str,
    frequency: float,
    lo: float,
    hi: float,
    results: str | Path,
    *,
    criterion: str = "liquefied",
    rtol: float = 0.15,
    jobs: int = 1,
    duration: float | None = None,
    min_periods: float = 2.0,
    early_stop: EarlyStop | None = DEFAULT_EARLY_STOP,
    max_expand: int = 3,
    states_dir: str | Path | None = None,
    progress: bool = False,
    log=None,
) -> Onset:
    """Locate the transition in Γ between ``lo`` and ``hi`` at frequency f.

    Parameters
    ----------
    base : Scene         the scene (water replaced by ``water``)
    water : str          dry, saturated, immersed or L=<m>
    frequency : float    f [Hz], > 0
    lo, hi : float       initial bracket, 0 < lo < hi; widened by ×/÷ 3 up to ``max_expand``
                         times when it does not contain the transition
    results : path       results table of the runs (resumable)
    criterion : str      "liquefied" (rigid→HL/GEL, Γ_L), "gel" (→GEL, Γ_GE), "accel" or
                         "slip" (see :func:`is_above`; "slip" runs without early stop)
    rtol : float         stop when hi/lo < 1 + rtol, finite and >= :data:`MIN_RTOL`

    Returns
    -------
    Onset
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"bracket: need 0 < lo < hi, got lo={lo!r}, hi={hi!r}")
    if not (MIN_RTOL <= rtol and math.isfinite(rtol)):
        raise ValueError(
            f"rtol must be finite and >= {MIN_RTOL:g} (the runs' Γ are rounded to 6 digits), "
            f"got {rtol!r}"
        )
    if not frequency > 0:
        raise ValueError(f"frequency must be > 0 Hz, got {frequency!r}")
    if criterion in ("slip", "slip_deep"):
        # the creep rate is read over the whole run: an early stop on Σ2 would shorten it
        early_stop = None
    lo0, hi0 = float(lo), float(hi)
    seen: dict[float, dict[str, Any]] = {}

    sweep_kw = dict(
        jobs=jobs,
        duration=duration,
        min_periods=min_periods,
        early_stop=early_stop,
        states_dir=states_dir,
        progress=progress,
        log=log,
    )

    def evaluate(gammas):
        pts = [Point(float(f"{g:.6g}"), float(frequency), water) for g in gammas]
        for r in run_sweep(base, pts, results, **sweep_kw):
            seen[r["gamma"]] = r
        return [is_above(seen[p.gamma], criterion) for p in pts]

    what = f"{criterion} transition found for {water} at f = {frequency:g} Hz"
    lo, hi = _bracket(evaluate, lo, hi, max_expand, what)
    lo, hi = _narrow(evaluate, lo, hi, max(1, int(jobs)), rtol)
    rows = list(seen.values())
    full = [r["wall_s"] * r["duration"] / r["t_end"] for r in rows if r["t_end"] > 0]
    n_grid = math.ceil(math.log(hi0 / lo0) / math.log(1 + rtol)) + 1
    return Onset(
        water=water,
        frequency=float(frequency),
        criterion=criterion,
        lo=float(lo),
        hi=float(hi),
        runs=len(rows),
        wall_s=float(sum(r["wall_s"] for r in rows)),
        grid_runs=n_grid,
        grid_wall_s=n_grid * (float(np.mean(full)) if full else float("nan")),
        rows=rows,
    )


def _narrow(evaluate, lo: float, hi: float, k: int, rtol: float) -> tuple[float, float]:
    """k-section of [lo, hi] in log Γ (k runs per round) until hi/lo < 1 + rtol."""
    while hi / lo > 1 + rtol:
        inner = np.geomspace(lo, hi, k + 2)[1:-1]
        above = evaluate(inner)
        edges = [lo, *inner, hi]
        flags = [False, *above, True]
        j = flags.index(True)  # first run above: the transition is between j-1 and j
        lo, hi = edges[j - 1], edges[j]
    return lo, hi


def _bracket(evaluate, lo: float, hi: float, max_expand: int, what: str) -> tuple[float, float]:
    """Widen [lo, hi] by ×/÷ 3 (up to ``max_expand`` times each way) until lo is below the
    transition and hi above it; ``evaluate(gammas)`` says which runs are above."""
    a_lo, a_hi = evaluate([lo, hi])
    for _ in range(max_expand):
        if not a_lo:
            break
        hi, lo = lo, lo / 3
        (a_lo,) = evaluate([lo])
    for _ in range(max_expand):
        if a_hi:
            break
        lo, hi = hi, hi * 3
        (a_hi,) = evaluate([hi])
    if a_lo or not a_hi:
        raise ValueError(
            f"no {what} in Γ [{lo:g}, {hi:g}] (lo is {'above' if a_lo else 'below'}, "
            f"hi is {'above' if a_hi else 'below'})"
        )
    return lo, hi
