"""Figures of strong-motion records against the theory (tables from ``seisliq.records``).

Each function takes the records table (a pandas DataFrame with the columns of
:func:`seisliq.records.process_records`) and returns a matplotlib Figure; nothing is computed
here except the paper's curves drawn for comparison.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .. import seismic, theory
from .._io import savefig_atomic
from ..records.request import FIGURE_NAMES

__all__ = [
    "energy_magnitude_distance",
    "frequency_distance",
    "gamma_distance",
    "save",
    "write_figures",
]

_DIST_KM = np.logspace(0, np.log10(999.0), 400)


def _xy(table, x, y):
    t = table[np.isfinite(table[x]) & np.isfinite(table[y]) & (table[x] > 0) & (table[y] > 0)]
    return t[x].to_numpy(), t[y].to_numpy()


def gamma_distance(table, soils) -> Figure:
    """Γ (largest horizontal) against hypocentral distance, with Γ_L and Γ_GE of each soil."""
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.subplots()
    r, gamma = _xy(table, "hypocentral_distance_km", "gamma")
    ax.loglog(r, gamma, "o", mfc="none", color="k", label="records")
    colors = ["C0", "C1", "C2", "C3", "C4"]
    for soil, c in zip(soils, colors * 4, strict=False):
        ax.axhline(soil.gamma_l, color=c, lw=1.5, label=f"Γ_L {soil.name} = {soil.gamma_l:.3g}")
        ge = float(theory.gamma_ge(soil.mu))
        ax.axhline(ge, color=c, lw=1, ls="--", label=f"Γ_GE {soil.name} = {ge:.3g}")
    top = max([*gamma, *(float(theory.gamma_ge(s.mu)) for s in soils), 1e-3])
    ax.set_ylim(top=1.5 * top)
    ax.set_xlabel("hypocentral distance r [km]")
    ax.set_ylabel("Γ = PGA / g")
    ax.set_title("Records against the buoyancy thresholds (eqs 1a–1c)")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return fig


def frequency_distance(table) -> Figure:
    """Dominant and mean frequency against hypocentral distance, with eq 7 and the law fitted
    on records."""
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.subplots()
    r, f = _xy(table, "hypocentral_distance_km", "dominant_frequency_hz")
    ax.loglog(r, f, "o", mfc="none", color="k", label="spectral peak")
    if "mean_frequency_hz" in table:
        r2, fm = _xy(table, "hypocentral_distance_km", "mean_frequency_hz")
        ax.loglog(r2, fm, "^", mfc="none", color="C1", label="1/T_m (Rathje 1998)")
    f7 = seismic.dominant_frequency(_DIST_KM)
    ax.loglog(_DIST_KM, f7, "-", color="C0", label="eq 7 (paper, after Souriau 2006)")
    for mw, style in ((4.0, ":"), (7.0, "--")):
        fr = seismic.dominant_frequency(_DIST_KM, frequency_law="records", magnitude=mw)
        ax.loglog(_DIST_KM, fr, style, color="C3", label=f"law fitted on records, Mw {mw:g}")
    ax.set_xlabel("hypocentral distance r [km]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title("Dominant frequency of the records against eq 7")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def energy_magnitude_distance(table, soils) -> Figure:
    """Left: observed e against eq 6's e(Mw, r). Right: records in the (r, Mw) plane, coloured
    by log10 e, with eq 8 (buoyancy) and the conventional 30 J m-3 limit."""
    fig = Figure(figsize=(11.0, 4.6))
    ax1, ax2 = fig.subplots(1, 2)
    e6, e = _xy(table, "eq6_energy_j_m3", "energy_density_j_m3")
    ax1.loglog(e6, e, "o", mfc="none", color="k")
    if e.size:
        lo = min(e.min(), e6.min()) / 3
        hi = max(e.max(), e6.max()) * 3
        ax1.loglog([lo, hi], [lo, hi], "-", color="C0", label="1:1")
        ax1.legend(fontsize=8)
    ax1.set_xlabel("e predicted by eq 6 [J m-3]")
    ax1.set_ylabel("e = ρ_g PGV² observed [J m-3]")
    ax1.set_title("Eq 6 on the records")
    ax1.grid(True, which="both", alpha=0.3)

    t = table[np.isfinite(table["hypocentral_distance_km"]) & np.isfinite(table["magnitude"])]
    if len(t):
        sc = ax2.scatter(
            t["hypocentral_distance_km"],
            t["magnitude"],
            c=np.log10(np.maximum(t["energy_density_j_m3"], 1e-12)),
            cmap="viridis",
            edgecolors="k",
        )
        fig.colorbar(sc, ax=ax2, label="log10 e [J m-3]")
    for soil, c in zip(soils, ["C0", "C1", "C2", "C3", "C4"] * 4, strict=False):
        mw = seismic.magnitude_limit(_DIST_KM, soil.mu, soil.rho_g, soil.rho_w, errors="nan")
        ax2.semilogx(_DIST_KM, mw, "-", color=c, label=f"eq 8, {soil.name}")
        mr = seismic.magnitude_limit(
            _DIST_KM, soil.mu, soil.rho_g, soil.rho_w, frequency_law="records", errors="nan"
        )
        ax2.semilogx(_DIST_KM, mr, ":", color=c, label=f"eq 8, records' f law, {soil.name}")
    ax2.semilogx(
        _DIST_KM, seismic.conventional_magnitude_limit(_DIST_KM), "k--", label="e = 30 J m-3"
    )
    ax2.set_xlabel("hypocentral distance r [km]")
    ax2.set_ylabel("magnitude")
    ax2.set_title("Records in the (r, Mw) plane (Fig 5 of the paper)")
    ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    return fig


def save(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Save a figure atomically (temporary file in the same folder, then ``os.replace``)."""
    return savefig_atomic(fig, path, dpi=dpi)


def write_figures(table, soils, folder: str | Path) -> list[Path]:
    """The three figures of a records table in ``folder`` (created): Γ against distance with
    each soil's Γ_L, f_dom against distance with eq 7, the (r, Mw) plane with eq 8; the files
    of ``seisliq records --plots``, named :data:`seisliq.records.request.FIGURE_NAMES`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    figures = (
        gamma_distance(table, soils),
        frequency_distance(table),
        energy_magnitude_distance(table, soils),
    )
    return [save(fig, folder / name) for name, fig in zip(FIGURE_NAMES, figures, strict=True)]
