r"""The fused per-cell kernel of scenario maps: the selected output variables in one cache-blocked
pass (all of them by default).

A block of cells (a few grid rows, ~32 768 cells) goes through the whole chain of
:mod:`seisliq.maps.scenario` with in-place ufuncs writing into the output arrays and into
preallocated scratch buffers (:class:`seisliq._checks.Scratch`), so no temporary larger than a
block is ever allocated and the block's working set stays in the CPU caches:

- great-circle distance, separable on a regular grid: sin²(Δφ/2) and cosφ₁cosφ₂ per row,
  sin²(Δλ/2) per column, then one multiply-add, square root and arcsine per cell (haversine);
- r = sqrt(d² + p²) (not ``np.hypot``, 4x slower);
- eq 7, f = -20 log10(r/1000) beyond the branch point, 26 Hz within it;
- eq 6 inverted as e = exp(y), y = ln10 (Mw - a - c log10 r)/b (``exp``, not ``10**x``), and
  Γ = 2πf sqrt(e/ρ_g)/g with sqrt(e) = exp(y/2) (no square root, no division);
- eq 5 as e_L = ρ_g (gΓ_L/2π)² / f², and eq 8 (eq 6 at e = e_L) as
  Mw_lim = a + b log10(ρ_g (gΓ_L/2π)²) + c log10 r - 2b log10 f, the form of
  :func:`seisliq.seismic.magnitude_limit`;
- the soil terms (Γ_L of eq 3a and the constants above, the §4.4 onset depth, the §7.2
  sinking, the soil flags) computed once per map for a uniform soil and filled, per block for
  per-cell fields.

The distances, f, Γ_L, the onset depth and the sinking are evaluated in the same order as the
:mod:`seisliq.seismic`/:mod:`seisliq.theory` functions and are bit-identical to them; e, Γ,
e_L and Mw_lim differ from the function chain by a few ulp of the rewritten forms (at most
~5e-15 relative, tested at 1e-13/1e-14), and the flags and ``liquefiable`` are equal
(tested against the chain of foundation calls, cell by cell). Argument checks are hoisted:
the domain cases (r >= 1000 km, r = 0, invalid soil, beyond the reach) are handled per block,
and only in the blocks that hold them. Float64 throughout; every operation is elementwise,
so any blocking or dask chunking gives the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import seismic, theory
from .._checks import Scratch
from ..geo import EARTH_RADIUS_KM
from ..grids.cf import FLAG, LIQUEFIABLE_FILL
from ..seismic import BRANCH_DISTANCE_KM, MAX_DISTANCE_KM, NEAR_FIELD_FREQUENCY

__all__ = ["SoilTerms", "arc_into", "chain_into", "great_circle_terms", "haversine_into"]

_LN10 = float(np.log(10.0))
_TWO_PI = 2.0 * np.pi
#: Scratch slots the kernel uses (the caller's blocks may use the others).
KERNEL_SLOTS = (0, 1, 2, 3, 4, 5, 6, 9, 10, 11, 12, 13, 14)


@dataclass(frozen=True)
class SoilTerms:
    """Distance-free terms of the chain for a soil (scalars for a uniform soil, else arrays of
    the block's shape)."""

    gamma_l: float | NDArray[np.float64]  # eq 3a at H under L
    el_coef: float | NDArray[np.float64]  # ρ_g (g Γ_L / 2π)²: e_L = el_coef / f² (eq 5)
    mlim_const: float | NDArray[np.float64]  # a + b log10(el_coef), NaN where e_L = 0 (eq 8)
    gamma_coef: float | NDArray[np.float64]  # (2π/g) / sqrt(ρ_g): Γ = gamma_coef f sqrt(e)
    base_flag: int | NDArray[np.int8]  # 3 soil out of domain, 4 dry column, else 0
    onset: float | NDArray[np.float64]  # §4.4 onset depth
    sink: float | NDArray[np.float64]  # §7.2 building sinking

    @property
    def uniform(self) -> bool:
        return np.ndim(self.gamma_l) == 0

    @classmethod
    def of(cls, soil: dict, building, g: float, law) -> SoilTerms:
        """The terms for ``soil`` (a dict of scalars or equal-shape arrays: mu, rho_g, rho_w,
        porosity, water_table_depth, layer_depth) and the §7.2 ``building``."""
        mu, rho_g, rho_w = soil["mu"], soil["rho_g"], soil["rho_w"]
        dry, depth = soil["water_table_depth"], soil["layer_depth"]
        gl = np.asarray(
            theory.gamma_l_threshold(
                mu, rho_g, threshold=soil.get("threshold", "paper"), porosity=soil["porosity"],
                water_table_depth=dry, layer_depth=depth, rho_w=rho_w, errors="nan",
            )
        )  # fmt: skip
        rho_eff = theory.effective_density(rho_g, soil["porosity"], rho_w, errors="nan")
        saturated = (np.asarray(dry) == 0) | (np.asarray(depth) > np.asarray(dry))
        soil_bad = np.isnan(gl) | np.isnan(rho_eff)
        base = np.where(
            soil_bad, FLAG["soil_out_of_domain"], np.where(saturated, 0, FLAG["dry_column"])
        ).astype(np.int8)
        onset = np.asarray(theory.liquefaction_onset_depth(dry, depth, errors="nan"))
        sink = np.asarray(
            theory.building_sinking(
                building.height, building.rho_b, rho_eff, building.foundation_depth, errors="nan"
            )
        )
        rho = np.asarray(rho_g, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            el_coef = rho * (g * gl / _TWO_PI) ** 2
            # log10 e_L + 2 log10 f as a sum of logs (no overflow), as seismic.magnitude_limit;
            # e_L = 0 (Γ_L = 0) is outside eq 6's domain (e > 0): NaN
            log_el = np.log10(rho) + 2.0 * (np.log10(g) + np.log10(gl) - np.log10(_TWO_PI))
            mlim_const = np.where(gl > 0, law.intercept + law.energy_slope * log_el, np.nan)
            gamma_coef = (_TWO_PI / g) / np.sqrt(rho)
        parts = (gl, el_coef, mlim_const, gamma_coef, base, onset, sink)
        if np.broadcast_shapes(*(np.shape(a) for a in parts)) == ():
            return cls(*(float(a) for a in parts[:4]), int(base), float(onset), float(sink))
        return cls(*(np.ascontiguousarray(a) for a in np.broadcast_arrays(*parts)))


def great_circle_terms(lat0: float, lon0: float, lat, lon):
    """Separable haversine terms from (lat0, lon0): sin²(Δφ/2) and cosφ₀cosφ (shaped like
    ``lat``), sin²(Δλ/2) (shaped like ``lon``), as in :func:`seisliq.geo.epicentral_km`."""
    p1, l1 = np.radians(float(lat0)), np.radians(float(lon0))
    p2, l2 = np.radians(np.asarray(lat, float)), np.radians(np.asarray(lon, float))
    along = np.sin(0.5 * (p2 - p1)) ** 2
    across = np.cos(p1) * np.cos(p2)
    wide = np.sin(0.5 * (l2 - l1)) ** 2
    return along, across, wide


def distance_into(epi, hyp, along, across, wide, depth_km: float) -> None:
    """Epicentral (haversine, as :func:`~seisliq.geo.epicentral_km`) and hypocentral
    (as :func:`seisliq.seismic.hypocentral_distance`) distances [km] written into ``epi`` and
    ``hyp``; ``along``/``across`` are (rows, 1), ``wide`` (1, cols)."""
    haversine_into(epi, along, across, wide)
    arc_into(epi, hyp, depth_km)


def haversine_into(h, along, across, wide) -> None:
    """The haversine of the central angle, h = sin²(Δφ/2) + cosφ₀cosφ sin²(Δλ/2), into ``h``
    (the first step of :func:`distance_into`)."""
    np.multiply(across, wide, out=h)
    h += along


def arc_into(epi, hyp, depth_km: float) -> None:
    """Epicentral and hypocentral distances [km] from the haversine h held in ``epi``
    (the rest of :func:`distance_into`, elementwise)."""
    if epi.max() > 1.0:  # rounding near the antipodes: clip the arcsine's argument
        np.minimum(epi, 1.0, out=epi)
    np.sqrt(epi, out=epi)
    np.arcsin(epi, out=epi)
    epi *= 2.0 * EARTH_RADIUS_KM
    np.multiply(epi, epi, out=hyp)
    hyp += depth_km * depth_km
    np.sqrt(hyp, out=hyp)


def _fill_masked(dst, value, mask) -> None:
    """dst = value where mask else NaN (value scalar or array of dst's shape)."""
    if mask.all():
        np.copyto(dst, value)
        return
    dst.fill(np.nan)
    if mask.any():
        np.copyto(dst, value, where=mask)


def chain_into(
    out: dict[str, NDArray],
    r: NDArray[np.float64],
    terms: SoilTerms,
    far: NDArray[np.bool_] | None,
    scratch: Scratch,
    *,
    mw: float,
    g: float,
    law,
    r_split: float,
    records: tuple[float, float, float] | None = None,
) -> None:
    """Eqs 3a and 5–8, §4.4 and §7.2 at hypocentral distances ``r`` [km] into ``out`` (views of
    r's shape: the selected scenario variables but the two distances).

    ``records`` = (a, b, c): the frequency law fitted on records, log10 f = a + b log10 r + c Mw,
    in place of eq 7 (then ``r_split`` is -inf: one branch).

    Only what the variables of ``out`` need is computed: f, log10 r, Mw_lim and the margin
    always (``domain_flag`` needs the margin), in scratch buffers when not selected; e, Γ,
    e_L and Γ_L only when selected; ``liquefiable`` when it or the onset depth or sinking
    (which need it) is. The operations are those of the full chain in the same order, so every
    selected variable is bit-identical to the full map's. ``far`` marks the cells of the block
    beyond the reach (NaN, ``beyond_reach``, liquefiable 0, as in the full chain's result for
    them), or None. ``terms`` holds scalars, or arrays of r's shape.
    """
    shape, n = r.shape, r.size

    def buf(slot: int, dtype: type = np.float64) -> np.ndarray:
        return scratch.get(slot, n, dtype).reshape(shape)

    def dest(name: str, slot: int, dtype: type = np.float64) -> np.ndarray:
        return out[name] if name in out else buf(slot, dtype)

    rmin, rmax = float(r.min()), float(r.max())
    lawless = rmax >= MAX_DISTANCE_KM  # eq 7 gives f <= 0: NaN (seismic.dominant_frequency)
    at_zero = rmin == 0.0  # eq 6 needs r > 0: NaN (seismic.energy_from_magnitude)
    rp = r
    if far is not None:
        rp = buf(0)
        np.copyto(rp, r)
        np.copyto(rp, np.nan, where=far)
    rf = rp
    if lawless:
        rf = buf(1)
        np.copyto(rf, rp)
        np.copyto(rf, np.nan, where=r >= MAX_DISTANCE_KM)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # eq 7: 60 - 20 log10 r written as -20 log10(r / 1000) (seismic._frequency)
        f = dest("dominant_frequency", 9)
        if records is None:
            np.divide(rf, MAX_DISTANCE_KM, out=f)
            np.log10(f, out=f)
            f *= -20.0
            if rmin <= r_split:
                np.copyto(f, NEAR_FIELD_FREQUENCY, where=rf <= r_split)
        else:  # the records law (seismic.dominant_frequency, frequency_law="records")
            np.log10(rf, out=f)
            f *= records[1]
            f += records[0] + records[2] * mw
            np.power(10.0, f, out=f)
        # log10 r, NaN at r = 0 (the domain of eq 6)
        lr = buf(2)
        np.log10(rp, out=lr)
        if at_zero:
            np.copyto(lr, np.nan, where=r == 0.0)
        y = buf(3)
        if "energy_density" in out or "gamma_implied" in out:
            # eq 6 inverted: e = 10**((Mw - a - c log10 r)/b) = exp(y), y = A - B log10 r
            np.multiply(lr, -law.distance_slope * _LN10 / law.energy_slope, out=y)
            y += (mw - law.intercept) * _LN10 / law.energy_slope
            if "energy_density" in out:
                np.exp(y, out=out["energy_density"])
            if "gamma_implied" in out:
                # Γ = 2π f sqrt(e/ρ_g)/g, with sqrt(e) = exp(y/2)
                gamma = out["gamma_implied"]
                y *= 0.5
                np.exp(y, out=gamma)
                gamma *= f
                gamma *= terms.gamma_coef
        if "threshold_energy_density" in out:
            # eq 5: e_L = ρ_g (g Γ_L / 2π f)² = el_coef / f²
            el = out["threshold_energy_density"]
            np.multiply(f, f, out=el)
            np.divide(terms.el_coef, el, out=el)
        # eq 8 (eq 6 at e = e_L): Mw_lim = a + b log10 el_coef + c log10 r - 2b log10 f
        mlim = dest("magnitude_limit", 10)
        np.log10(f, out=mlim)
        mlim *= -2.0 * law.energy_slope
        np.multiply(lr, law.distance_slope, out=y)
        mlim += y
        mlim += terms.mlim_const
        if records is not None:
            # f depends on Mw: the limit is eq 8's fixed point (seismic.magnitude_limit),
            # (K + c log10 r - 2b(a + b' log10 r)) / (1 + 2b c'), from the value at the event's Mw
            k2 = 2.0 * law.energy_slope * records[2]
            mlim += k2 * mw
            mlim /= 1.0 + k2
        margin = dest("magnitude_margin", 11)
        np.subtract(mw, mlim, out=margin)
    if "gamma_l" in out:
        # Γ_L: the soil's, NaN beyond the reach
        gl = out["gamma_l"]
        np.copyto(gl, terms.gamma_l)
        if far is not None:
            np.copyto(gl, np.nan, where=far)
    # domain flags, in the priority order of the full chain
    flag = dest("domain_flag", 12, np.int8)
    np.copyto(flag, terms.base_flag)
    nan_margin = buf(4, np.bool_)
    np.isnan(margin, out=nan_margin)
    if nan_margin.any():
        np.logical_and(nan_margin, flag == 0, out=nan_margin)
        np.copyto(flag, np.int8(FLAG["soil_out_of_domain"]), where=nan_margin)
    if at_zero:
        np.copyto(flag, np.int8(FLAG["at_hypocentre"]), where=r == 0.0)
    if far is not None:
        np.copyto(flag, np.int8(FLAG["beyond_reach"]), where=far)
    if lawless:
        np.copyto(flag, np.int8(FLAG["beyond_frequency_law_domain"]), where=r >= MAX_DISTANCE_KM)
    onset_or_sink = [v for v in ("liquefaction_onset_depth", "building_sinking") if v in out]
    if "liquefiable" not in out and not onset_or_sink:
        return
    # liquefiable: margin > 0 where computed; 0 in dry columns and beyond reach; -1 unknown
    # by flag: 0 computed (margin > 0), 1-3 unknown (-1), 4 dry column and 5 beyond reach (0)
    liq = dest("liquefiable", 13, np.int8)
    yes = liq.view(np.bool_)
    np.greater(margin, 0.0, out=yes)
    if flag.any():
        flagged = buf(5, np.bool_)
        np.equal(flag, 0, out=flagged)
        yes &= flagged  # flags 4 and 5 (dry column, beyond reach): 0
        unknown = buf(6, np.uint8)  # flags 1-3 (outside eqs 6-7 or the soil's domain): -1
        np.subtract(flag.view(np.uint8), 1, out=unknown)
        np.less(unknown, 3, out=flagged)
        if flagged.any():
            np.copyto(liq, np.int8(LIQUEFIABLE_FILL), where=flagged)
    if not onset_or_sink:
        return
    yes = buf(14, np.bool_)
    np.equal(liq, 1, out=yes)
    # §4.4 onset depth and §7.2 sinking where liquefiable, NaN elsewhere
    if "liquefaction_onset_depth" in out:
        _fill_masked(out["liquefaction_onset_depth"], terms.onset, yes)
    if "building_sinking" in out:
        _fill_masked(out["building_sinking"], terms.sink, yes)


def r_split_of(frequency_law: str) -> float:
    """Hypocentral distance [km] up to which eq 7 is on its near branch (as seismic); 0 for the
    records law (no near branch)."""
    split = seismic.frequency_law_split(frequency_law)
    return BRANCH_DISTANCE_KM if split == 1.5 else 10.0**split


def frequency_kw(frequency_law: str) -> dict:
    """The keywords of :func:`chain_into` that select the frequency law."""
    if frequency_law == "records":
        rl = seismic.records_frequency_law()
        return {
            "r_split": 0.0,
            "records": (rl.intercept, rl.distance_slope, rl.magnitude_slope),
        }
    return {"r_split": r_split_of(frequency_law)}
