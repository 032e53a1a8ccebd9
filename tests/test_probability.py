"""P(Γ > Γ_L) (seisliq.probability): the kernel against scipy's Φ, the closed form against
Monte Carlo, the quadrature's convergence, limits and monotonicity."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.special import ndtr

from seisliq.probability import (
    DEFAULT_NODES,
    LogNormal,
    TruncatedNormal,
    exceedance,
    exceedance_reference,
    liquefaction_probability,
    quantile_nodes,
)

CLAY_GL = 0.2 * 1650 / 2650  # eq 1a, the paper's 0.12


def test_kernel_equals_scipy_phi_to_1e_10():
    # the cubic-Hermite table of Φ: |error| < 1e-10 everywhere, exact 0/1 limits beyond |z| = 9
    z = np.concatenate([np.linspace(-12, 12, 200_001), [-9.0, 9.0, 0.0]])
    p = exceedance(z, 1.0, 0.0)
    assert np.abs(p - ndtr(z)).max() < 1e-10
    assert p.min() >= 0.0
    assert p.max() <= 1.0
    assert exceedance(np.array([0.0]), 1.0, 0.0)[0] == pytest.approx(0.5, abs=1e-11)


def test_nan_in_nan_out_and_domain():
    out = exceedance(np.array([np.nan, 0.0, 0.0]), np.array([1.0, np.nan, 1.0]), 0.0)
    assert np.isnan(out[:2]).all()
    assert out[2] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="sigma_ln out of domain"):
        exceedance(np.zeros(3), np.array([1.0, 0.0, 1.0]), 0.0)
    with pytest.raises(ValueError, match="mu out of domain"):
        liquefaction_probability(0.1, 0.6, mu=0.0, rho_g=2650.0)
    with pytest.raises(ValueError, match="nodes out of domain"):
        quantile_nodes(0)


def test_lognormal_mu_closed_form_against_monte_carlo():
    # Γ lognormal (σ 0.6), μ lognormal (median 0.2, σ 0.25): P(Γ > μ A) by 10^6 samples
    rng = np.random.default_rng(3)
    n = 1_000_000
    gam = np.array([0.05, 0.12, 0.3])
    p = liquefaction_probability(gam, 0.6, mu=LogNormal(0.2, 0.25), rho_g=2650.0)
    for g, pk in zip(gam, p, strict=True):
        draws = g * np.exp(0.6 * rng.standard_normal(n))
        mus = 0.2 * np.exp(0.25 * rng.standard_normal(n))
        mc = np.mean(draws > mus * 1650 / 2650)
        assert pk == pytest.approx(mc, abs=4 * np.sqrt(mc * (1 - mc) / n) + 1e-4)


def test_median_shaking_at_the_threshold_is_one_half():
    # Γ̂ = Γ_L and no extra uncertainty: P = 1/2 exactly (the definition of `liquefiable`)
    assert liquefaction_probability(CLAY_GL, 0.6, mu=0.2, rho_g=2650.0)[0] == pytest.approx(0.5)


@pytest.mark.parametrize("dist", [TruncatedNormal(2.0, 1.5), TruncatedNormal(0.5, 2.0)])
def test_quadrature_converges(dist):
    # water-table depth uncertain (truncated at 0), integrated over its wet part L < H: within
    # 3e-4 of 64 nodes at the default (docs/maps.md: nodes against |Δp|)
    gam = np.geomspace(0.02, 1.0, 200)
    ref = liquefaction_probability(
        gam, 0.6, mu=0.2, rho_g=2650.0, water_table_depth=dist, layer_depth=6.0, nodes=64
    )
    for n, tol in ((3, 3e-3), (DEFAULT_NODES, 3e-4), (21, 2e-5)):
        p = liquefaction_probability(
            gam, 0.6, mu=0.2, rho_g=2650.0, water_table_depth=dist, layer_depth=6.0, nodes=n
        )
        assert np.abs(p - ref).max() < tol, n


def test_truncated_water_table_against_monte_carlo():
    rng = np.random.default_rng(5)
    n = 400_000
    L = 2.0 + 1.5 * rng.standard_normal(4 * n)
    L = L[L >= 0][:n]  # truncated at 0 by rejection
    gam = 0.3
    draws = gam * np.exp(0.6 * rng.standard_normal(L.size))
    H = 6.0
    gl = 0.2 * (1650 + 1000 * L / H) / 2650
    mc = np.mean((draws > gl) & (L < H))  # a dry contact (above the water table) cannot
    p = liquefaction_probability(
        gam, 0.6, mu=0.2, rho_g=2650.0, water_table_depth=TruncatedNormal(2.0, 1.5), layer_depth=H
    )[0]
    assert p == pytest.approx(mc, abs=4 * np.sqrt(mc * (1 - mc) / L.size) + 2e-4)


def test_per_cell_nodes_equal_one_cell_at_a_time():
    means = np.array([0.0, 1.0, 3.0, 8.0])
    gam = np.array([0.2, 0.2, 0.2, 0.2])
    many = liquefaction_probability(
        gam,
        0.6,
        mu=0.2,
        rho_g=2650.0,
        water_table_depth=TruncatedNormal(means, 1.0),
        layer_depth=10.0,
    )
    one = [
        liquefaction_probability(
            0.2,
            0.6,
            mu=0.2,
            rho_g=2650.0,
            water_table_depth=TruncatedNormal(m, 1.0),
            layer_depth=10.0,
        )[0]
        for m in means
    ]
    assert_allclose(many, one, rtol=1e-12)


def test_quantile_nodes():
    for n in (1, 2, 5, 30):
        u, w = quantile_nodes(n)
        assert w.sum() == pytest.approx(1.0)
        assert ((u > 0) & (u < 1)).all()
        # exact for polynomials of degree 2n - 1: the mean of u^3 on (0, 1) is 1/4
        if n >= 2:
            assert np.sum(w * u**3) == pytest.approx(0.25, rel=1e-13)


@settings(max_examples=60, deadline=None)
@given(
    g1=st.floats(0.01, 2.0),
    g2=st.floats(0.01, 2.0),
    l1=st.floats(0.0, 20.0),
    l2=st.floats(0.0, 20.0),
    sigma=st.floats(0.2, 1.2),
)
def test_monotone_in_shaking_and_water_table(g1, g2, l1, l2, sigma):
    # stronger shaking never lowers p; a shallower water table never lowers p (eq 3a)
    lo, hi = sorted((g1, g2))
    shallow, deep = sorted((l1, l2))
    kw = dict(mu=LogNormal(0.3, 0.25), rho_g=2650.0, layer_depth=10.0)
    p_lo = liquefaction_probability(lo, sigma, water_table_depth=shallow, **kw)[0]
    p_hi = liquefaction_probability(hi, sigma, water_table_depth=shallow, **kw)[0]
    p_deep = liquefaction_probability(lo, sigma, water_table_depth=deep, **kw)[0]
    assert 0.0 <= p_lo <= p_hi + 1e-12 <= 1.0 + 1e-12
    assert p_deep <= p_lo + 1e-12


def test_reference_implementation_agrees_with_nodes():
    rng = np.random.default_rng(0)
    x = rng.normal(-2, 1, 1000)
    c = rng.normal(-2, 0.3, (1000, 5))
    w = np.full(5, 0.2)
    assert np.abs(exceedance(x, 0.7, c, w) - exceedance_reference(x, 0.7, c, w)).max() < 1e-10


def test_dry_columns_cannot_liquefy():
    # H <= L (L > 0): the contact is above the water table, no buoyancy: p = 0 exactly
    p = liquefaction_probability(
        np.array([0.5, 5.0]), 0.6, mu=0.2, rho_g=2650.0, water_table_depth=12.0, layer_depth=10.0
    )
    assert (p == 0).all()
    # an uncertain water table: only its wet part counts, P(L < H) bounds p
    from scipy.special import ndtr

    dist = TruncatedNormal(9.0, 2.0)
    p = liquefaction_probability(
        20.0, 0.6, mu=0.2, rho_g=2650.0, water_table_depth=dist, layer_depth=10.0, nodes=30
    )[0]
    wet = (ndtr(0.5) - ndtr(-4.5)) / (1 - ndtr(-4.5))
    assert p == pytest.approx(wet, rel=1e-6)  # Γ̂ = 20: every wet contact slides


# ----------------------------------------------------------- issue 22: the API's edges
def test_unknown_depths_give_nan_whatever_their_distribution():
    # a NaN water-table or layer depth is unknown, not a dry column (p was 0 before)
    for L in (np.array([np.nan, 1.0]), TruncatedNormal(np.array([np.nan, 1.0]), 0.5)):
        p = liquefaction_probability(0.3, 0.5, mu=0.5, rho_g=2650.0, water_table_depth=L)
        assert np.isnan(p[0])
        assert 0.0 < p[1] < 1.0
    p = liquefaction_probability(
        0.3, 0.5, mu=0.5, rho_g=2650.0, water_table_depth=2.0, layer_depth=np.array([np.nan, 5])
    )
    assert np.isnan(p[0])
    # saturated to the surface (L = 0) with an unknown H: still unknown, not 0
    wet = liquefaction_probability(0.3, 0.5, mu=0.2, rho_g=2650.0, layer_depth=np.nan)
    assert np.isnan(wet[0])


def test_shape_is_kept_and_equals_the_flat_cells():
    gamma = np.linspace(0.05, 0.5, 6).reshape(2, 3)
    rho = np.array([2650.0, 2000.0, 1500.0])  # per column, broadcast over the rows
    p = liquefaction_probability(gamma, 0.5, mu=LogNormal(0.5, 0.25), rho_g=rho)
    assert p.shape == (2, 3)
    flat = liquefaction_probability(
        gamma.ravel(), 0.5, mu=LogNormal(0.5, 0.25), rho_g=np.tile(rho, 2)
    )
    assert_allclose(p.ravel(), flat, rtol=0, atol=0)


def test_sigma_and_weights_are_refused_consistently():
    with pytest.raises(ValueError, match="gamma_sigma_ln out of domain"):
        liquefaction_probability(0.3, -0.5, mu=0.5, rho_g=2650.0)
    with pytest.raises(ValueError, match="sigma_ln out of domain"):
        exceedance(0.0, -0.5, 0.0)
    # sigma 0 with an uncertain mu is a shaking known exactly: p = P(mu < Γ/A)
    p = liquefaction_probability(0.3, 0.0, mu=LogNormal(0.2, 0.25), rho_g=2650.0)
    assert_allclose(p, ndtr((np.log(0.3) - np.log(CLAY_GL)) / 0.25), rtol=1e-9)
    with pytest.raises(ValueError, match="gamma_sigma_ln"):  # nothing uncertain at all
        liquefaction_probability(0.3, 0.0, mu=0.5, rho_g=2650.0)
    with pytest.raises(ValueError, match="sum to <= 1"):
        exceedance(0.0, 0.5, [0.0, 0.0], [0.6, 0.6])  # was clipped to 1
