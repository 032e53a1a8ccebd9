r"""Ground-motion metrics of one acceleration component: pure NumPy, SI in, SI out.

Standard processing (every step is a parameter of :class:`Processing`):

1. **Baseline**: the least-squares line (mean and linear trend) is removed from the acceleration
   [m s-2]. PGA, Arias intensity and the significant duration are taken on this trace. For K-NET
   and KiK-net files the PGA so obtained equals the header "Max. Acc." (which is only demeaned)
   within 0.15 % on every shared file: the linear trend of a triggered 1-2 minute record is
   small, and removing it keeps a drifting baseline out of the peak.
2. **Taper**: a Tukey (cosine) window over ``taper`` of the length at each end (5 %).
3. **Band-pass and integration in the frequency domain**: the tapered trace is zero-padded to
   at least twice its length (no wrap-around of the acausal filter) and to at least 20 s
   (so that Δf <= 0.05 Hz, as Rathje et al. 1998 ask for T_m). Its spectrum A(f) is multiplied by
   the zero-phase Butterworth band-pass

   .. math:: |H(f)|^2 = \frac{1}{1+(f_{hp}/f)^{2n}}\;\frac{1}{1+(f/f_{lp})^{2n}}

   (n = 4 poles, applied forward and backward: the same magnitude as ObsPy's
   ``filter("bandpass", corners=4, zerophase=True)``), with f_hp = 0.1 Hz and
   f_lp = 0.4 f_s (80 % of Nyquist) by default, and divided by iω: V(f) = A(f)|H|²/(iω),
   V(0) = 0. The velocity is the inverse transform. Drift control: the high-pass and the zero
   DC term keep the integral of a residual baseline from growing (a linear acceleration drift
   would otherwise give a parabolic velocity).
4. **Spectrum**: the Fourier amplitude spectrum of the tapered, baseline-corrected acceleration
   |A(f)| Δt [m s-1], smoothed with the Konno & Ohmachi (1998) window (b = 40) at 50
   log-spaced frequencies per decade inside the pass band. The **dominant frequency** is the peak
   of the smoothed spectrum; the **mean period** T_m is that of Rathje, Abrahamson & Bray (1998)
   on the unsmoothed spectrum:

   .. math:: T_m = \frac{\sum_i C_i^2 / f_i}{\sum_i C_i^2}, \qquad 0.25 \le f_i \le 20\ \text{Hz}

5. **Significant duration** D5-95 (Trifunac & Brady 1975): the time between 5 % and 95 % of the
   Husid integral ∫a² dt; Arias intensity I_a = π/(2g) ∫a² dt [m s-1].

References
----------
Rathje, Abrahamson & Bray (1998), J. Geotech. Geoenviron. Eng. 124(2), 150-159,
doi:10.1061/(ASCE)1090-0241(1998)124:2(150). Konno & Ohmachi (1998), BSSA 88(1), 228-241.
Trifunac & Brady (1975), BSSA 65(3), 581-626. Arias (1970), in Seismic Design for Nuclear
Power Plants, MIT Press, 438-483.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from numpy.typing import ArrayLike, NDArray

from ..constants import G

__all__ = [
    "KONNO_OHMACHI_B",
    "LOG_GRID",
    "ComponentMetrics",
    "Processing",
    "component_metrics",
    "konno_ohmachi",
    "konno_ohmachi_binned",
    "peak_frequency",
]

#: Konno & Ohmachi (1998) smoothing bandwidth coefficient [-] (their recommended b = 40).
KONNO_OHMACHI_B = 40.0
#: Frequencies [Hz] at which smoothed spectra are evaluated: 50 per decade, 0.01-1000 Hz.
LOG_GRID = 10.0 ** np.arange(-2.0, 3.0 + 1e-9, 0.02)
#: Rathje et al. (1998) band for the mean period [Hz] and their largest frequency step [Hz].
RATHJE_BAND_HZ = (0.25, 20.0)
RATHJE_MAX_DF_HZ = 0.05
#: Konno-Ohmachi lobes kept on each side of a centre: |b log10(f/fc)| <= KO_CUTOFF (the window
#: is below 1e-4 of its peak there).
_KO_CUTOFF = 3.0 * np.pi
#: Width of the log-frequency bins of :func:`konno_ohmachi_binned` [decades].
KO_BIN_DECADES = 0.002


@dataclass(frozen=True)
class Processing:
    """Processing parameters (module docstring).

    Attributes
    ----------
    highpass_hz : float       high-pass corner f_hp [Hz], > 0 (default 0.1)
    lowpass_fraction : float  low-pass corner as a fraction of the sampling rate, in (0, 0.5)
    lowpass_hz : float or None  low-pass corner [Hz]; overrides ``lowpass_fraction``
    poles : int               Butterworth poles n (applied forward and backward), >= 1
    taper : float             Tukey taper fraction at each end, in [0, 0.5)
    duration_range : tuple    Husid fractions of the significant duration (0.05, 0.95)
    """

    highpass_hz: float = 0.1
    lowpass_fraction: float = 0.4
    lowpass_hz: float | None = None
    poles: int = 4
    taper: float = 0.05
    duration_range: tuple[float, float] = (0.05, 0.95)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.highpass_hz) and self.highpass_hz > 0):
            raise ValueError(f"highpass_hz out of domain: allowed > 0 Hz, got {self.highpass_hz}")
        if not 0 < self.lowpass_fraction < 0.5:
            raise ValueError(
                f"lowpass_fraction out of domain: allowed (0, 0.5), got {self.lowpass_fraction}"
            )
        if self.lowpass_hz is not None and not self.lowpass_hz > self.highpass_hz:
            raise ValueError(
                f"lowpass_hz out of domain: allowed > highpass_hz ({self.highpass_hz} Hz), "
                f"got {self.lowpass_hz}"
            )
        if int(self.poles) != self.poles or self.poles < 1:
            raise ValueError(f"poles out of domain: allowed integer >= 1, got {self.poles}")
        if not 0 <= self.taper < 0.5:
            raise ValueError(f"taper out of domain: allowed [0, 0.5), got {self.taper}")
        lo, hi = self.duration_range
        if not 0 <= lo < hi <= 1:
            raise ValueError(
                f"duration_range out of domain: allowed 0 <= lo < hi <= 1, got {lo, hi}"
            )

    def band(self, dt: float) -> tuple[float, float]:
        """Pass band (f_hp, f_lp) [Hz] for sampling interval ``dt`` [s]; ValueError if empty."""
        nyquist = 0.5 / dt
        f_lp = self.lowpass_hz if self.lowpass_hz is not None else self.lowpass_fraction / dt
        f_lp = min(f_lp, self.lowpass_fraction / dt)  # never above 80 % of Nyquist by default
        if f_lp <= self.highpass_hz:
            raise ValueError(
                f"dt out of domain: the pass band is empty (high-pass {self.highpass_hz} Hz, "
                f"low-pass {f_lp:g} Hz, Nyquist {nyquist:g} Hz)"
            )
        return self.highpass_hz, f_lp


@dataclass(frozen=True)
class ComponentMetrics:
    """Metrics of one component (SI units). ``spectrum`` is the smoothed FAS on :data:`LOG_GRID`
    [m s-1] (NaN outside the pass band); ``tm_num``/``tm_den`` are the Rathje sums, so that
    components can be combined (T_m = Σ num / Σ den)."""

    pga: float
    pgv: float
    dominant_frequency: float
    mean_period: float
    significant_duration: float
    arias_intensity: float
    spectrum: NDArray[np.float64]
    tm_num: float
    tm_den: float
    npts: int
    dt: float


def konno_ohmachi(
    frequency: ArrayLike,
    amplitude: ArrayLike,
    centers: ArrayLike,
    b: float = KONNO_OHMACHI_B,
) -> NDArray[np.float64]:
    r"""Konno & Ohmachi (1998) smoothing of a spectrum, evaluated at ``centers`` [Hz].

    .. math:: W(f, f_c) = \left[\frac{\sin(b\log_{10}(f/f_c))}{b\log_{10}(f/f_c)}\right]^4,
              \qquad S(f_c) = \frac{\sum_f W\,|A(f)|}{\sum_f W}

    Parameters
    ----------
    frequency : array_like  ascending frequencies of the spectrum [Hz], > 0
    amplitude : array_like  spectral amplitudes (any unit), same length
    centers : array_like    frequencies at which to evaluate [Hz], > 0
    b : float               bandwidth coefficient [-], > 0 (40 by default)

    Returns
    -------
    ndarray: smoothed amplitudes at the centres; NaN where no frequency lies within the window.
    """
    f = np.asarray(frequency, dtype=np.float64)
    a = np.asarray(amplitude, dtype=np.float64)
    fc = np.atleast_1d(np.asarray(centers, dtype=np.float64))
    if b <= 0:
        raise ValueError(f"b out of domain: allowed > 0, got {b}")
    if f.shape != a.shape or f.ndim != 1:
        raise ValueError("frequency and amplitude must be 1-D arrays of the same length")
    if np.any(f <= 0) or np.any(fc <= 0):
        raise ValueError("frequency out of domain: allowed > 0 Hz (drop the DC term)")
    half = _KO_CUTOFF / b  # half-width of the kept window in log10 f
    lo = np.searchsorted(f, fc * 10.0**-half, side="left")
    hi = np.searchsorted(f, fc * 10.0**half, side="right")
    out = np.full(fc.shape, np.nan)
    log_f = np.log10(f)
    for k, (i, j) in enumerate(zip(lo, hi, strict=True)):
        if j <= i:
            continue
        x = b * (log_f[i:j] - np.log10(fc[k]))
        w = np.ones_like(x)
        nz = x != 0.0
        w[nz] = (np.sin(x[nz]) / x[nz]) ** 4
        out[k] = np.dot(w, a[i:j]) / w.sum()
    return out


def konno_ohmachi_binned(
    frequency: NDArray[np.float64],
    amplitude: NDArray[np.float64],
    centers: NDArray[np.float64],
    b: float = KONNO_OHMACHI_B,
) -> NDArray[np.float64]:
    """:func:`konno_ohmachi` on a spectrum first summed into log-frequency bins of width
    :data:`KO_BIN_DECADES`, centred on multiples of it (so on :data:`LOG_GRID`): the smoothing
    is then a convolution in log frequency, numerator and normaliser alike, evaluated at the
    centres.

    The window changes by b·0.002 = 0.08 rad across a bin: the result agrees with the exact
    sum within 0.1 % on smooth spectra and 2 % on rough ones (tested), at a cost independent
    of the record length. ``centers`` are rounded to the nearest bin centre.
    """
    k = np.rint(np.log10(frequency) / KO_BIN_DECADES).astype(np.int64)
    kc = np.rint(np.log10(centers) / KO_BIN_DECADES).astype(np.int64)
    half = int(np.floor(_KO_CUTOFF / (b * KO_BIN_DECADES)))
    k0 = min(k.min(), kc.min()) - half
    size = max(k.max(), kc.max()) - k0 + half + 1
    counts = np.bincount(k - k0, minlength=size).astype(np.float64)
    sums = np.bincount(k - k0, weights=amplitude, minlength=size)
    x = b * KO_BIN_DECADES * np.arange(-half, half + 1)
    window = np.ones_like(x)
    nz = x != 0.0
    window[nz] = (np.sin(x[nz]) / x[nz]) ** 4
    # the convolution evaluated at the centres only: a (centres x window) gather
    idx = (kc - k0)[:, None] + np.arange(-half, half + 1)[None, :]
    # (no BLAS call: OpenBLAS threads spinning on a shared machine cost more than the sums)
    num = (sums[idx] * window).sum(axis=1)
    den = (counts[idx] * window).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def peak_frequency(smooth: NDArray[np.float64]) -> float:
    """Frequency [Hz] of the maximum of a spectrum on :data:`LOG_GRID`, refined by the vertex of
    the parabola through the peak and its two neighbours (in log10 f; none at a band edge)."""
    k = int(np.nanargmax(smooth))
    x = np.log10(LOG_GRID[k])
    if 0 < k < smooth.size - 1 and np.isfinite(smooth[k - 1]) and np.isfinite(smooth[k + 1]):
        y0, y1, y2 = smooth[k - 1], smooth[k], smooth[k + 1]
        curv = y0 - 2.0 * y1 + y2
        if curv < 0:
            x += 0.5 * (y0 - y2) / curv * (np.log10(LOG_GRID[1]) - np.log10(LOG_GRID[0]))
    return float(10.0**x)


def _husid_times(husid: NDArray[np.float64], dt: float, lo: float, hi: float) -> float:
    """Time between the fractions ``lo`` and ``hi`` of a normalised Husid curve [s]."""
    t = np.arange(husid.size) * dt
    t_lo, t_hi = np.interp([lo, hi], husid, t)
    return float(t_hi - t_lo)


def _band_pass_gain(fp: NDArray[np.float64], f_hp: float, f_lp: float, poles: int):
    """The causal Butterworth band-pass amplitude 1 / ((1 + (f_hp/f)^2n)(1 + (f/f_lp)^2n)) at
    the frequencies ``fp`` [Hz] (in place on two temporaries)."""
    order2 = 2 * poles
    lo = f_hp / fp
    lo **= order2
    lo += 1.0
    gain = fp / f_lp
    gain **= order2
    gain += 1.0
    gain *= lo
    del lo
    np.divide(1.0, gain, out=gain)
    return gain


def _smoothed_peak(fp, fas, f_hp: float, f_lp: float) -> tuple[NDArray[np.float64], float]:
    """The Konno-Ohmachi smoothed amplitude spectrum on :data:`LOG_GRID` (NaN outside the pass
    band) and the frequency of its peak [Hz] (NaN when it has none)."""
    centers_in = (LOG_GRID >= f_hp) & (LOG_GRID <= f_lp)
    smooth = np.full(LOG_GRID.shape, np.nan)
    reach = 10.0 ** (_KO_CUTOFF / KONNO_OHMACHI_B)
    near = (fp >= f_hp / reach) & (fp <= f_lp * reach)
    if near.any() and centers_in.any():
        smooth[centers_in] = konno_ohmachi_binned(fp[near], fas[near], LOG_GRID[centers_in])
    if np.all(np.isnan(smooth)) or not np.nanmax(smooth) > 0:
        return smooth, np.nan
    return smooth, peak_frequency(smooth)


def _mean_period_sums(fp, fas, dt: float) -> tuple[float, float]:
    """The sums of the Rathje et al. (1998) mean period over its band: (sum C^2/f, sum C^2)."""
    band = (fp >= RATHJE_BAND_HZ[0]) & (fp <= min(RATHJE_BAND_HZ[1], 0.5 / dt))
    c2 = fas[band] ** 2
    return float(np.sum(c2 / fp[band])), float(np.sum(c2))


def component_metrics(
    acceleration: ArrayLike, dt: float, processing: Processing | None = None
) -> ComponentMetrics:
    """Metrics of one acceleration component (module docstring for the processing).

    Parameters
    ----------
    acceleration : array_like  ground acceleration [m s-2], 1-D, finite, >= 16 samples
    dt : float                 sampling interval [s], > 0
    processing : Processing    parameters (defaults: :class:`Processing`)

    Returns
    -------
    ComponentMetrics: PGA [m s-2], PGV [m s-1], dominant frequency [Hz], mean period T_m [s],
    significant duration [s], Arias intensity [m s-1], smoothed spectrum on :data:`LOG_GRID`.
    """
    p = processing or Processing()
    a = np.asarray(acceleration, dtype=np.float64)
    if a.ndim != 1 or a.size < 16:
        raise ValueError(f"acceleration must be 1-D with >= 16 samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("acceleration out of domain: allowed finite values (NaN or inf found)")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt out of domain: allowed > 0 s, got {dt}")
    f_hp, f_lp = p.band(dt)
    n = a.size
    # (temporaries are released as soon as they are used: the peak memory of a long record is
    # that of its spectra, :data:`PEAK_BYTES_PER_SAMPLE`; the arithmetic is unchanged)

    # 1. baseline: least-squares line (closed form, no polyfit conditioning issues)
    tc = np.arange(n) * dt
    tc -= tc.mean()
    slope = (tc * a).sum() / (tc * tc).sum()
    tc *= slope
    a = a - a.mean()
    a -= tc
    del tc
    pga = float(np.max(np.abs(a)))
    husid = np.cumsum(a * a)
    total = float(husid[-1])
    arias = float(np.pi / (2.0 * G) * total * dt)
    if total > 0:
        husid /= total
        duration = _husid_times(husid, dt, *p.duration_range)
    else:
        duration = 0.0
    del husid

    # 2. taper (``a`` is already a copy of the input)
    m = int(np.floor(p.taper * n))
    if m > 0:
        ramp = 0.5 * (1.0 - np.cos(np.pi * np.arange(m) / m))
        a[:m] *= ramp
        a[n - m :] *= ramp[::-1]

    # 3. band-pass + integration in the frequency domain
    nfft = sfft.next_fast_len(max(2 * n, int(np.ceil(1.0 / (RATHJE_MAX_DF_HZ * dt)))), real=True)
    spec = sfft.rfft(a, nfft)
    del a
    fp = sfft.rfftfreq(nfft, dt)[1:]
    fas = np.abs(spec[1:])
    fas *= dt
    gain = _band_pass_gain(fp, f_hp, f_lp, p.poles)
    vspec = spec  # the spectrum becomes the velocity's in place (its amplitudes are in fas)
    del spec
    vspec[0] = 0.0
    vspec[1:] *= gain
    del gain
    vspec[1:] /= 2j * np.pi * fp
    pgv = float(np.max(np.abs(sfft.irfft(vspec, nfft, overwrite_x=True)[:n])))
    del vspec

    # 4. spectrum: smoothed peak and Rathje mean period
    smooth, f_dom = _smoothed_peak(fp, fas, f_hp, f_lp)
    tm_num, tm_den = _mean_period_sums(fp, fas, dt)
    t_m = tm_num / tm_den if tm_den > 0 else np.nan
    return ComponentMetrics(
        pga=pga,
        pgv=pgv,
        dominant_frequency=f_dom,
        mean_period=t_m,
        significant_duration=duration,
        arias_intensity=arias,
        spectrum=smooth,
        tm_num=tm_num,
        tm_den=tm_den,
        npts=n,
        dt=float(dt),
    )
