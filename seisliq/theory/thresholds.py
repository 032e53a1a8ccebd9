"""Liquefaction thresholds Γ_L (eqs 1a, 3a and their alternatives), the onset depth (§4.4), pore
pressure (eq 3c), Γ_GE (eq 2) and the regime of eqs 1a-1c; see :mod:`seisliq.theory`."""

from __future__ import annotations

from enum import IntEnum
from functools import partial

import numpy as np
from numpy.typing import ArrayLike

from .._checks import (
    Errors,
    Float,
    as_float64,
    blockwise,
    density_checks,
    domain,
    finish,
    grain_density_checks,
    renamed_keywords,
)
from ..constants import (
    RHO_W,
    G,
)

__all__ = [
    "THRESHOLDS",
    "Regime",
    "classify",
    "gamma_ge",
    "gamma_l",
    "gamma_l_dry_layer",
    "gamma_l_effective_stress",
    "gamma_l_pore_pressure",
    "gamma_l_threshold",
    "liquefaction_onset_depth",
    "onset_in_profile",
]


#: The soil thresholds every product takes as ``threshold=`` (:func:`gamma_l_threshold`).
THRESHOLDS = ("paper", "effective_stress", "box")


#: Rounding slack, in ulp, accepted at exact limits given as products (P = ρ_g g H).
_LIMIT_ULPS = 8


class Regime(IntEnum):
    """Behaviour of the shaken bed (paper eqs 1a–1c and section 6).

    ``UNDEFINED`` (-1) marks a classification that cannot be made (NaN input); it is the only
    value that is not one of the paper's three regimes.
    """

    UNDEFINED = -1
    RIGID = 0  #: eq 1a: no contact slides
    HL = 1  #: eq 1b: heterogeneous liquefaction, grain contacts slide but not under the intruder
    GEL = 2  #: eq 1c: globally excited liquefaction, the intruder's contacts slide too


def _mu_check(mu):
    return {"mu": ((mu < 0) | (mu == np.inf), "finite and >= 0")}


def gamma_l(
    mu: ArrayLike, rho_g: ArrayLike, rho_w: ArrayLike = RHO_W, *, errors: Errors = "raise"
) -> Float:
    r"""Liquefaction threshold :math:`\Gamma_L` [-] of a soil saturated to (or above) the surface.

    .. math:: \Gamma_L = \mu\,\frac{\rho_g-\rho_w}{\rho_g}   \qquad \text{(eq 1a, eq 3b)}

    Parameters
    ----------
    mu : array_like      friction coefficient of the grains [-], >= 0
    rho_g : array_like   grain density [kg m-3], >= rho_w
    rho_w : array_like   pore-fluid density [kg m-3], >= 50
    errors : {"raise", "nan"}

    Returns
    -------
    float or ndarray: Γ_L; exactly 0 for neutrally buoyant grains (ρ_g = ρ_w).

    References
    ----------
    The paper, section 4.1, eq (1a); section 4.4, eq (3b) for a clear-water layer above the bed.
    """
    mu, rho_g, rho_w = as_float64(mu=mu, rho_g=rho_g, rho_w=rho_w)
    bad = domain(errors, **_mu_check(mu), **grain_density_checks(rho_g, rho_w))
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(mu * (rho_g - rho_w) / rho_g, bad)


@renamed_keywords(dry_layer="water_table_depth", depth="layer_depth")
def gamma_l_dry_layer(
    mu: ArrayLike,
    rho_g: ArrayLike,
    water_table_depth: ArrayLike,
    layer_depth: ArrayLike,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Liquefaction threshold :math:`\Gamma_L` [-] at depth H under a dry layer L (eq 3a).

    .. math:: \Gamma_L = \mu\left(\frac{\rho_g-\rho_w}{\rho_g} + \frac{L\,\rho_w}{H\,\rho_g}\right)

    A contact inside the dry layer (H < L) is dry: Γ_L = μ; at the water table (H = L) both forms
    give μ. L = 0 gives eq 1a at every H, H = 0 included (no 0/0).

    Parameters
    ----------
    mu : array_like                 friction coefficient [-], >= 0
    rho_g : array_like              grain density [kg m-3], >= rho_w
    water_table_depth : array_like  L, depth of the water table below ground (the thickness of
                                    the dry layer) [m], >= 0 (formerly ``dry_layer``)
    layer_depth : array_like        H, depth of the sliding contact below ground [m], >= 0
                                    (formerly ``depth``)
    rho_w : array_like              pore-fluid density [kg m-3], 0 (dry) or >= 50
    errors : {"raise", "nan"}

    References
    ----------
    The paper, section 4.4, eq (3a), from the effective normal stress
    S^n = [H(1-Φ)ρ_g - (H-L)(1-Φ)ρ_w] g against the grains' inertia (1-Φ)Hρ_g Aω².
    """
    mu, rho_g, L, H, rho_w = as_float64(
        mu=mu,
        rho_g=rho_g,
        water_table_depth=water_table_depth,
        layer_depth=layer_depth,
        rho_w=rho_w,
    )
    bad = domain(
        errors,
        **_mu_check(mu),
        **grain_density_checks(rho_g, rho_w),
    )
    # the kernel screens L and H for negative values while their blocks are in cache
    stats = {"L_min": np.inf, "H_min": np.inf}
    with np.errstate(divide="ignore", invalid="ignore"):
        out = blockwise(partial(_dry_layer_kernel, stats=stats), mu, rho_g, L, H, rho_w)
    if stats["L_min"] < 0 or stats["H_min"] < 0:
        bad = bad | domain(
            errors, water_table_depth=(L < 0, ">= 0 m"), layer_depth=(H < 0, ">= 0 m")
        )
    return finish(out, bad)


def gamma_l_effective_stress(
    mu: ArrayLike,
    rho_g: ArrayLike,
    porosity: ArrayLike,
    water_table_depth: ArrayLike = 0.0,
    layer_depth: ArrayLike = 1.0,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Liquefaction threshold [-] when the pore water moves with the skeleton: Γ_L = μ σ'_v/σ_v.

    .. math:: \Gamma_L = \mu\,\frac{(1-\Phi)\left[\rho_g H - \rho_w (H-L)\right]}
              {(1-\Phi)\rho_g H + \Phi\rho_w (H-L)}

    The geometry of eq 3a (a dry layer L over saturated soil, the contact at depth H), but the
    inertia that shakes the contact is the whole column's: grains *and* the pore water dragged
    along with them (low permeability, f far below Biot's characteristic frequency), as in the
    total-stress argument of the Seed–Idriss stress ratio. σ'_v is the effective and σ_v the
    total vertical stress at H. Limits (tested): Φ → 0 gives the paper's eq 3a; L ≥ H (a dry
    contact) gives μ; L = 0 gives μ(1-Φ)(ρ_g-ρ_w)/ρ_sat with ρ_sat = (1-Φ)ρ_g + Φρ_w at every H.

    Parameters
    ----------
    mu : array_like                 friction coefficient [-], >= 0
    rho_g : array_like              grain density [kg m-3], >= rho_w
    porosity : array_like           Φ [-], 0 <= Φ <= 1
    water_table_depth : array_like  L [m], >= 0
    layer_depth : array_like        H [m], >= 0 (unused when L = 0)
    rho_w : array_like              pore-fluid density [kg m-3]

    References
    ----------
    Seed & Idriss (1971), J. Soil Mech. Found. Div. 97(SM9), 1249-1273 (the stress ratio
    τ/σ'_v = a_max/g · σ_v/σ'_v); the paper's eq 3a for the geometry.
    """
    mu, rho_g, phi, L, H, rho_w = as_float64(
        mu=mu,
        rho_g=rho_g,
        porosity=porosity,
        water_table_depth=water_table_depth,
        layer_depth=layer_depth,
        rho_w=rho_w,
    )
    bad = domain(
        errors,
        **_mu_check(mu),
        **grain_density_checks(rho_g, rho_w),
        porosity=((phi < 0) | (phi > 1), "0 <= porosity <= 1"),
        water_table_depth=(L < 0, ">= 0 m"),
        layer_depth=(H < 0, ">= 0 m"),
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        # w = (H - L)/H, the saturated fraction of the column above the contact (1 when L = 0,
        # H = 0 included)
        w = np.where(L == 0, 1.0, np.clip((H - L) / H, 0.0, 1.0))
        solid = (1.0 - phi) * (rho_g - rho_w * w)
        total = (1.0 - phi) * rho_g + phi * rho_w * w
        out = np.where(w <= 0, mu, mu * solid / total)
    return finish(out, bad)


def gamma_l_threshold(
    mu: ArrayLike,
    rho_g: ArrayLike,
    *,
    threshold: str = "paper",
    porosity: ArrayLike = 0.4,
    water_table_depth: ArrayLike = 0.0,
    layer_depth: ArrayLike = 1.0,
    rho_w: ArrayLike = RHO_W,
    errors: Errors = "raise",
) -> Float:
    r"""The liquefaction threshold Γ_L [-] of one of the three mechanisms (:data:`THRESHOLDS`).

    - ``"paper"``: the paper's buoyancy threshold, eq 3a (eq 1a when L = 0): the pore water stays
      at rest horizontally, only the grains' inertia drives the contacts
      (:func:`gamma_l_dry_layer`).
    - ``"effective_stress"``: μ σ'_v/σ_v, the pore water dragged along with the grains
      (:func:`gamma_l_effective_stress`; uses ``porosity``).
    - ``"box"``: μ, the limit of a closed box whose walls force the water along
      (docs/dem.md); the dry threshold.

    ``water_table_depth`` and ``layer_depth`` are L and H of eq 3a [m]; a contact above the water
    table (H <= L) has Γ_L = μ under every threshold.
    """
    if threshold == "paper":
        return gamma_l_dry_layer(mu, rho_g, water_table_depth, layer_depth, rho_w, errors=errors)
    if threshold == "effective_stress":
        return gamma_l_effective_stress(
            mu, rho_g, porosity, water_table_depth, layer_depth, rho_w, errors=errors
        )
    if threshold == "box":
        m, rg, L, H, rw = as_float64(
            mu=mu, rho_g=rho_g, water_table_depth=water_table_depth, layer_depth=layer_depth,
            rho_w=rho_w,
        )  # fmt: skip
        bad = domain(
            errors,
            **_mu_check(m),
            **grain_density_checks(rg, rw),
            water_table_depth=(L < 0, ">= 0 m"),
            layer_depth=(H < 0, ">= 0 m"),
        )
        return finish(
            np.broadcast_to(
                m, np.broadcast_shapes(m.shape, rg.shape, L.shape, H.shape, rw.shape)
            ).copy(),
            bad,
        )
    raise ValueError(f"threshold must be one of {', '.join(THRESHOLDS)}, got {threshold!r}")


def _dry_layer_kernel(out, scratch, mu, rho_g, L, H, rho_w, *, stats):
    """Eq 3a on float64 blocks, in place, no checks; NaN-ignoring minima of L, H into stats."""
    n = len(out)
    stats["L_min"] = min(stats["L_min"], float(np.fmin.reduce(L, axis=None)))
    stats["H_min"] = min(stats["H_min"], float(np.fmin.reduce(H, axis=None)))
    np.divide(L, H, out=out)  # L/H
    mask = scratch.get(0, n, np.bool_)
    np.equal(L, 0.0, out=mask)
    # L = 0: saturated to the surface, even at H = 0 (no 0/0); 0 * H keeps a NaN depth NaN
    zero = scratch.get(1, n)
    np.multiply(H, 0.0, out=zero)
    np.copyto(out, zero, where=mask)
    # μ(ρ_g - ρ_w)/ρ_g + (μ ρ_w/ρ_g)(L/H); (ρ_g - ρ_w) on raw densities stays exact when grains
    # are barely denser than water
    out *= mu * rho_w / rho_g
    out += mu * (rho_g - rho_w) / rho_g
    # inside the dry layer (H < L) the contact is dry: Γ_L = μ. There L/H > 1 makes the wet
    # form exceed μ, and below it L/H <= 1 keeps it <= μ, so min(wet, μ) is both branches at
    # once (branch-free: a masked copy with a data-dependent mask costs 5x more); NaN stays NaN
    np.minimum(out, mu, out=out)


@renamed_keywords(dry_layer="water_table_depth")
def liquefaction_onset_depth(
    water_table_depth: ArrayLike,
    layer_depth: ArrayLike,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Depth [m] at which liquefaction starts under a dry layer, for uniform μ (section 4.4).

    Eq (3a) decreases with H, so in a saturatable layer that reaches down to ``layer_depth`` the
    first contact to slide is the deepest one: the onset depth is ``layer_depth`` when it lies
    below the water table, NaN when the whole layer is dry (H_max < L: nothing liquefies by this
    mechanism). With no dry layer (L = 0) eq 1a is depth independent and the paper says the
    weakest layer goes first; for uniform μ every depth goes at once and 0 is returned.

    Parameters
    ----------
    water_table_depth : array_like  L, water-table depth [m], >= 0 (formerly ``dry_layer``)
    layer_depth : array_like        H_max, depth of the bottom of the susceptible layer [m], >= 0
    """
    L, H = as_float64(water_table_depth=water_table_depth, layer_depth=layer_depth)
    bad = domain(errors, water_table_depth=(L < 0, ">= 0 m"), layer_depth=(H < 0, ">= 0 m"))
    onset = np.where(L == 0, 0.0 * H, np.where(H > L, H, np.nan))  # 0 * H: NaN stays NaN
    return finish(onset, bad)


@renamed_keywords(dry_layer="water_table_depth", depth="layer_depth")
def onset_in_profile(
    mu: ArrayLike,
    rho_g: ArrayLike,
    water_table_depth: ArrayLike,
    layer_depth: ArrayLike,
    rho_w: ArrayLike = RHO_W,
    *,
    axis: int = -1,
    errors: Errors = "raise",
) -> tuple[Float, Float]:
    r"""Where a layered soil starts to liquefy: the depth minimising eq 3a along ``axis`` (§4.4).

    "In the case of a medium with non-homogeneous friction coefficient µ(H), liquefaction will
    first occur at a depth H that minimizes µ(H)((ρ_g - ρ_w)/ρ_g + Lρ_w/(Hρ_g))."

    Parameters
    ----------
    mu, rho_g, water_table_depth, layer_depth, rho_w : array_like
        as in :func:`gamma_l_dry_layer`, broadcast together; ``axis`` runs over the profile
    axis : int
        the depth axis of the broadcast arrays

    Returns
    -------
    (depth, gamma_l) : the onset depth [m] and the smallest Γ_L [-] of each profile; NaN for a
    profile that is all NaN. Ties go to the shallowest sample.
    """
    gl = np.asarray(
        gamma_l_dry_layer(mu, rho_g, water_table_depth, layer_depth, rho_w, errors=errors)
    )
    H = np.broadcast_to(np.asarray(layer_depth, dtype=np.float64), gl.shape)
    filled = np.where(np.isnan(gl), np.inf, gl)
    i = np.expand_dims(np.argmin(filled, axis=axis), axis)
    g_min = np.take_along_axis(gl, i, axis).squeeze(axis)
    h_min = np.where(np.isnan(g_min), np.nan, np.take_along_axis(H, i, axis).squeeze(axis))
    return finish(h_min), finish(g_min)


@renamed_keywords(depth="layer_depth")
def gamma_l_pore_pressure(
    mu: ArrayLike,
    pore_pressure: ArrayLike,
    rho_g: ArrayLike,
    layer_depth: ArrayLike,
    g: ArrayLike = G,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Liquefaction threshold :math:`\Gamma_L` [-] for a given pore pressure (section 7.1).

    .. math:: \Gamma_L = \mu\left(1 - \frac{P}{\rho_g\,g\,H}\right)

    Hydrostatic P = ρ_w g H gives eq 1a; P = ρ_w g (H - L) gives eq 3a; P = 0.8 ρ_g g H gives
    0.2 μ. The paper's "lithostatic" reference is ρ_g g H (grain density, not bulk density): a
    pore pressure above it would make the effective stress negative and is out of domain.

    Parameters
    ----------
    mu : array_like             friction coefficient [-], >= 0
    pore_pressure : array_like  P, pore pressure at the contact [Pa], 0 <= P <= ρ_g g H
    rho_g : array_like          grain density [kg m-3], >= 50
    layer_depth : array_like    H, depth of the contact [m], > 0 (the ratio is 0/0 at H = 0;
                                formerly ``depth``)
    g : array_like              gravitational acceleration [m s-2], > 0
    """
    mu, P, rho_g, H, g = as_float64(
        mu=mu, pore_pressure=pore_pressure, rho_g=rho_g, layer_depth=layer_depth, g=g
    )
    lithostatic = rho_g * g * H
    # P = ρ_g g H is an exact limit (Γ_L = 0), whatever order the caller multiplied in:
    # a few ulp above it count as the limit
    at_limit = (P > lithostatic) & (P <= lithostatic * (1.0 + _LIMIT_ULPS * np.finfo(float).eps))
    bad = domain(
        errors,
        **_mu_check(mu),
        **density_checks(rho_g=rho_g),
        layer_depth=(H <= 0, "> 0 m"),
        g=(g <= 0, "> 0 m s-2"),
        pore_pressure=(
            (P < 0) | ((P > lithostatic) & ~at_limit),
            "0 <= P <= rho_g g H (the paper's lithostatic)",
        ),
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return finish(mu * (1.0 - np.minimum(P / lithostatic, 1.0)), bad)


def gamma_ge(
    mu: ArrayLike,
    immersed_fraction: ArrayLike = 0.0,
    rho_b: ArrayLike = 1030.0,
    rho_w: ArrayLike = RHO_W,
    *,
    errors: Errors = "raise",
) -> Float:
    r"""Threshold :math:`\Gamma_{GE}` [-] of globally excited liquefaction (eq 2).

    .. math:: \Gamma_{GE} = \mu\left(1 - \frac{V_{im}(0)}{V_{TOT}}\,\frac{\rho_w}{\rho_B}\right)

    With no initial immersion Γ_GE = μ (eq 1c). For a fully immersed intruder Γ_GE =
    μ(1 - ρ_w/ρ_B), which equals Γ_L only when ρ_B = ρ_g (the paper writes "= Γ_L"); a fully
    immersed intruder lighter than the grains has Γ_GE < Γ_L and the H.L. window is empty.

    Parameters
    ----------
    mu : array_like                 friction coefficient [-], >= 0
    immersed_fraction : array_like  V_im(0)/V_TOT, initial immersed fraction [-], in [0, 1]
    rho_b : array_like              intruder density [kg m-3] (default 1030, the paper's ABS
                                    intruder, section 2); it must not float: ρ_B >= fraction·ρ_w
    rho_w : array_like              fluid density [kg m-3]
    """
    mu, phi, rho_b, rho_w = as_float64(
        mu=mu, immersed_fraction=immersed_fraction, rho_b=rho_b, rho_w=rho_w
    )
    bad = domain(
        errors,
        **_mu_check(mu),
        **density_checks(rho_b=rho_b, rho_w=rho_w),
        immersed_fraction=((phi < 0) | (phi > 1), "in [0, 1]"),
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        floats = phi * rho_w > rho_b
    bad = bad | domain(
        errors, rho_b=(floats & ~bad, ">= immersed_fraction * rho_w (the intruder would float)")
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        return finish(mu * (rho_b - phi * rho_w) / rho_b, bad)


def classify(
    gamma: ArrayLike, gamma_l: ArrayLike, gamma_ge: ArrayLike, *, errors: Errors = "raise"
) -> Regime | np.ndarray:
    r"""Regime predicted for a shaking Γ (eqs 1a–1c).

    The paper's strict "exceeds" is used at both boundaries: Γ = Γ_L is RIGID, Γ = Γ_GE (> Γ_L)
    is HL. Liquefied means Γ > Γ_L; a liquefied bed is GEL when also Γ > Γ_GE, else HL. When
    Γ_GE <= Γ_L (fully immersed intruder lighter than the grains) HL is empty: RIGID then GEL.

    Returns
    -------
    Regime for scalar input, else an int8 array of Regime values; UNDEFINED (-1) where any input
    is NaN (and, with ``errors="nan"``, where one is negative).
    """
    gamma, gl, ge = np.broadcast_arrays(
        *as_float64(gamma=gamma, gamma_l=gamma_l, gamma_ge=gamma_ge)
    )
    bad = domain(
        errors,
        gamma=(gamma < 0, ">= 0 (an acceleration amplitude)"),
        gamma_l=(gl < 0, ">= 0"),
        gamma_ge=(ge < 0, ">= 0"),
    )
    out = np.full(gamma.shape, Regime.RIGID, dtype=np.int8)
    liquefied = gamma > gl
    out[liquefied] = Regime.HL
    out[liquefied & (gamma > ge)] = Regime.GEL
    out[np.isnan(gamma) | np.isnan(gl) | np.isnan(ge) | bad] = Regime.UNDEFINED
    return Regime(int(out)) if out.ndim == 0 else out
