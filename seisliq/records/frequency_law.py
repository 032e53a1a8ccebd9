r"""A frequency–distance law fitted on strong-motion records, in place of the paper's eq 7.

Eq 7 (after Souriau 2006) is the *maximal* dominant frequency, an upper envelope: the records'
dominant frequencies sit about a decade below it (docs/records.md). This module fits

.. math:: \log_{10} f = a + b \log_{10} r + c\, M

on every usable record of a records table (:func:`seisliq.records.process_records`), with
r the hypocentral distance [km], M the event's magnitude and f the record's dominant frequency:
the peak of the Konno–Ohmachi-smoothed Fourier spectrum of the horizontals' quadratic mean
(``dominant_frequency_hz``; ``estimator="mean"`` uses 1/T_m of Rathje et al. 1998 instead).

Records are not independent within an event (one source spectrum), so the coefficients'
uncertainty comes from a bootstrap over events, and the law's error from leave-one-event-out
cross-validation (each event predicted by the law fitted on the others), beside eq 7's error on
the same records. An upper-quantile fit (the paper's "maximal" reading, ``quantile=0.9``) is a
linear programme (Koenker & Bassett 1978).

Which records are used (:func:`select_records`): a finite hypocentral distance, magnitude and
frequency; surface sensors only (KiK-net borehole sensor 1 is dropped: a borehole record is not
the ground surface's shaking); the same station and start time once (a record in two folders);
one record per station and event (an agency's corrected file before its uncorrected one, an
accelerometer, channel band H/E/G, before a broadband).

``python -m seisliq.records.frequency_law DIR [DIR ...] -o FILE`` refits and writes the
coefficients that ``frequency_law="records"`` uses
(:func:`seisliq.seismic.records_frequency_law`).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import linprog

from .._io import atomic_write
from ..materials import get_soil
from ..seismic import dominant_frequency
from .batch import process_records

__all__ = [
    "FrequencyLawFit",
    "fit_frequency_law",
    "leave_one_event_out",
    "select_records",
    "write_law",
]

_ESTIMATORS = {"peak": "dominant_frequency_hz", "mean": "mean_frequency_hz"}
#: accelerometer band codes first (SEED: H/E/G/N high- to low-rate strong motion; B broadband)
_BAND_PREFERENCE = {"H": 0, "E": 1, "G": 2, "N": 3, "L": 4, "B": 5}
#: an agency's corrected record before its uncorrected one, before raw counts
_STAGE_PREFERENCE = {"corrected": 0, "uncorrected": 1, "raw": 2, "": 3}


def _event_key(table: pd.DataFrame) -> pd.Series:
    """One key per earthquake: its id, else its origin time and magnitude (header events)."""
    eid = table["event_id"].fillna("").astype(str)
    alt = table["event_time"].astype(str).str[:16] + " M" + table["magnitude"].round(1).astype(str)
    return eid.where(eid != "", alt)


def select_records(table: pd.DataFrame, estimator: str = "peak") -> pd.DataFrame:
    """The records a frequency law is fitted on (module docstring), with columns ``event``,
    ``log10_r``, ``magnitude`` and ``log10_f``."""
    col = _ESTIMATORS.get(estimator)
    if col is None:
        raise ValueError(f"estimator must be one of {sorted(_ESTIMATORS)}, got {estimator!r}")
    t = table.copy()
    ok = (
        np.isfinite(t["hypocentral_distance_km"])
        & (t["hypocentral_distance_km"] > 0)
        & np.isfinite(t["magnitude"])
        & np.isfinite(t[col])
        & (t[col] > 0)
    )
    if "status" in t:
        ok &= t["status"].astype(str).isin(["ok", "flagged", ""])
    t = t[ok]
    borehole = t["sensor"].astype(str).eq("1") & t["channels"].astype(str).str.contains("1")
    t = t[~borehole]
    t = t.drop_duplicates(["network", "station", "starttime"])
    t = t.assign(event=_event_key(t))
    band = t["channels"].astype(str).str[:1].map(_BAND_PREFERENCE).fillna(9)
    stage = (
        t["processing"].astype(str).map(_STAGE_PREFERENCE).fillna(3) if "processing" in t else 0
    )
    t = t.assign(_band=band, _stage=stage).sort_values(["event", "station", "_stage", "_band"])
    # one row per station and event (an agency's corrected and uncorrected files of one record
    # carry the same station code, not always the same network code)
    t = t.drop_duplicates(["event", "station"]).drop(columns=["_band", "_stage"])
    return t.assign(
        log10_r=np.log10(t["hypocentral_distance_km"].to_numpy(float)),
        log10_f=np.log10(t[col].to_numpy(float)),
    ).reset_index(drop=True)


def _design(d: pd.DataFrame, magnitude: bool) -> np.ndarray:
    cols = [np.ones(len(d)), d["log10_r"].to_numpy(float)]
    if magnitude:
        cols.append(d["magnitude"].to_numpy(float))
    return np.column_stack(cols)


def _solve(x: np.ndarray, y: np.ndarray, quantile: float | None) -> np.ndarray:
    if quantile is None:
        return np.linalg.lstsq(x, y, rcond=None)[0]
    # min sum(q u+ + (1-q) u-) s.t. X beta + u+ - u- = y, u >= 0 (beta free)
    n, k = x.shape
    cost = np.concatenate([np.zeros(k), np.full(n, quantile), np.full(n, 1.0 - quantile)])
    a_eq = np.hstack([x, np.eye(n), -np.eye(n)])
    bounds = [(None, None)] * k + [(0, None)] * (2 * n)
    res = linprog(cost, A_eq=a_eq, b_eq=y, bounds=bounds, method="highs")
    if not res.success:
        raise RuntimeError(f"quantile regression failed: {res.message}")
    return res.x[:k]


def _eq7_log10(d: pd.DataFrame) -> np.ndarray:
    r = d["hypocentral_distance_km"].to_numpy(float)
    return np.log10(dominant_frequency(np.minimum(r, 999.0)))


@dataclass(frozen=True)
class FrequencyLawFit:
    """A fitted law log10 f = a + b log10 r + c M and its evidence (module docstring)."""

    intercept: float
    distance_slope: float
    magnitude_slope: float
    sigma_log10: float  # residual standard deviation of log10 f (in-sample)
    estimator: str
    quantile: float | None
    n_records: int
    n_events: int
    loeo_rmse_log10: float  # leave-one-event-out RMS error of log10 f
    eq7_rmse_log10: float  # eq 7's RMS error of log10 f on the same records (no fitted term)
    eq7_mean_log10: float  # mean of log10(f_record / f_eq7)
    ci95: dict = field(default_factory=dict)  # coefficient -> (2.5 %, 97.5 %), event bootstrap
    r_range_km: tuple[float, float] = (math.nan, math.nan)
    magnitude_range: tuple[float, float] = (math.nan, math.nan)
    events: tuple[str, ...] = ()

    def predict(self, hypocentral_km, magnitude) -> np.ndarray:
        """The law's frequency [Hz] at r [km] and magnitude."""
        return 10.0 ** (
            self.intercept
            + self.distance_slope * np.log10(np.asarray(hypocentral_km, float))
            + self.magnitude_slope * np.asarray(magnitude, float)
        )


def leave_one_event_out(
    records: pd.DataFrame, *, magnitude: bool = True, quantile: float | None = None
) -> np.ndarray:
    """Residuals log10(f / law) of each record, predicted by the law fitted without its event
    (records as given by :func:`select_records`)."""
    res = np.full(len(records), np.nan)
    y = records["log10_f"].to_numpy(float)
    x = _design(records, magnitude)
    for ev in records["event"].unique():
        out = (records["event"] == ev).to_numpy()
        if (~out).sum() <= x.shape[1] or records.loc[~out, "event"].nunique() < 2:
            continue
        beta = _solve(x[~out], y[~out], quantile)
        res[out] = y[out] - x[out] @ beta
    return res


def fit_frequency_law(
    table: pd.DataFrame,
    *,
    estimator: str = "peak",
    magnitude: bool = True,
    quantile: float | None = None,
    bootstrap: int = 1000,
    seed: int = 0,
) -> FrequencyLawFit:
    """Fit log10 f = a + b log10 r (+ c M) on the records of ``table`` (module docstring).

    Parameters
    ----------
    table : DataFrame     a records table (``process_records(...).records``)
    estimator : {"peak", "mean"}  the dominant frequency, or 1/T_m
    magnitude : bool      include the magnitude term c (False: c = 0)
    quantile : float, optional  fit this quantile of log10 f (0.9: an upper envelope) instead of
                          the mean
    bootstrap : int       resamples of whole events for the 95 % intervals (0: none)
    """
    d = select_records(table, estimator)
    if quantile is not None and not 0 < quantile < 1:
        raise ValueError(f"quantile out of domain: allowed 0 < quantile < 1, got {quantile}")
    n_events = d["event"].nunique()
    k = 3 if magnitude else 2
    if len(d) <= k + 1 or n_events < 3:
        raise ValueError(
            f"table: {len(d)} usable records of {n_events} events; a frequency law needs more "
            "than 4 records of at least 3 events"
        )
    x, y = _design(d, magnitude), d["log10_f"].to_numpy(float)
    beta = _solve(x, y, quantile)
    resid = y - x @ beta
    loeo = leave_one_event_out(d, magnitude=magnitude, quantile=quantile)
    eq7 = y - _eq7_log10(d)
    ci: dict = {}
    if bootstrap:
        rng = np.random.default_rng(seed)
        events = d["event"].unique()
        groups = {ev: np.flatnonzero((d["event"] == ev).to_numpy()) for ev in events}
        draws = []
        for _ in range(bootstrap):
            pick = rng.choice(events, size=events.size, replace=True)
            idx = np.concatenate([groups[e] for e in pick])
            if np.unique(pick).size < 3:
                continue
            draws.append(_solve(x[idx], y[idx], quantile))
        q = np.percentile(np.array(draws), [2.5, 97.5], axis=0)
        names = ["intercept", "distance_slope", "magnitude_slope"][:k]
        ci = {n: (float(q[0, i]), float(q[1, i])) for i, n in enumerate(names)}
    finite = np.isfinite(loeo)
    r = d["hypocentral_distance_km"].to_numpy(float)
    m = d["magnitude"].to_numpy(float)
    return FrequencyLawFit(
        intercept=float(beta[0]),
        distance_slope=float(beta[1]),
        magnitude_slope=float(beta[2]) if magnitude else 0.0,
        sigma_log10=float(np.sqrt(np.sum(resid**2) / (len(d) - k))),
        estimator=estimator,
        quantile=quantile,
        n_records=len(d),
        n_events=int(n_events),
        loeo_rmse_log10=float(np.sqrt(np.mean(loeo[finite] ** 2))),
        eq7_rmse_log10=float(np.sqrt(np.mean(eq7**2))),
        eq7_mean_log10=float(np.mean(eq7)),
        ci95=ci,
        r_range_km=(float(r.min()), float(r.max())),
        magnitude_range=(float(m.min()), float(m.max())),
        events=tuple(sorted(map(str, d["event"].unique()))),
    )


def write_law(fit: FrequencyLawFit, path: str | Path, command: str = "") -> Path:
    """Write a fit as the TOML file :func:`seisliq.seismic.records_frequency_law` reads
    (atomically)."""

    def num(v: float) -> str:
        return repr(float(v))

    lines = [
        "# A frequency-distance law fitted on strong-motion records",
        "# (seisliq.records.frequency_law)",
        "# log10 f [Hz] = intercept + distance_slope * log10 r [km] + magnitude_slope * M",
        f"# regenerate: {command}" if command else "",
        "",
        "[law]",
        f"intercept = {num(fit.intercept)}",
        f"distance_slope = {num(fit.distance_slope)}",
        f"magnitude_slope = {num(fit.magnitude_slope)}",
        f"sigma_log10 = {num(fit.sigma_log10)}",
        "",
        "[fit]",
        f'estimator = "{fit.estimator}"',
        f"n_records = {fit.n_records}",
        f"n_events = {fit.n_events}",
        f"loeo_rmse_log10 = {num(fit.loeo_rmse_log10)}",
        f"eq7_rmse_log10 = {num(fit.eq7_rmse_log10)}",
        f"eq7_mean_log10 = {num(fit.eq7_mean_log10)}",
        f"r_range_km = [{num(fit.r_range_km[0])}, {num(fit.r_range_km[1])}]",
        f"magnitude_range = [{num(fit.magnitude_range[0])}, {num(fit.magnitude_range[1])}]",
        "events = [" + ", ".join(f'"{e}"' for e in fit.events) + "]",
        "",
        "[fit.ci95]",
        *(f"{k} = [{num(lo)}, {num(hi)}]" for k, (lo, hi) in fit.ci95.items()),
        "",
    ]
    text = "\n".join(line for i, line in enumerate(lines) if line or i > 3)
    path = Path(path)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    return path


def main(argv: list[str] | None = None) -> int:
    """Refit the records law on record folders and write its TOML file."""
    p = argparse.ArgumentParser(prog="python -m seisliq.records.frequency_law")
    p.add_argument("folders", nargs="+")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--estimator", choices=sorted(_ESTIMATORS), default="peak")
    args = p.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = process_records(args.folders, get_soil("clay")).records
    fit = fit_frequency_law(table, estimator=args.estimator)
    shown = " ".join(Path(f).as_posix() for f in args.folders)
    command = f"python -m seisliq.records.frequency_law {shown} -o {args.output}"
    write_law(fit, args.output, command)
    print(
        f"{fit.n_records} records of {fit.n_events} events: log10 f = {fit.intercept:.3f} "
        f"{fit.distance_slope:+.3f} log10 r {fit.magnitude_slope:+.3f} M; sigma "
        f"{fit.sigma_log10:.3f}; leave-one-event-out RMSE {fit.loeo_rmse_log10:.3f} "
        f"(eq 7: {fit.eq7_rmse_log10:.3f}) -> {args.output}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
