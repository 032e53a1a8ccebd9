"""The Cali hazard of docs/models.md (issue 24, item 4b): the annual rate of liquefaction of
buoyancy and of OpenQuake's models on the engine's own Cali job, and the far-field share (the
part of each model's rate from ruptures beyond 100 km, the question of the paper's Fig 5).

    python docs/make_models_hazard.py        # prints the table, writes docs/models_cali_hazard.png

The job is ``openquake/qa_tests_data/event_based/case_26/job_liq.ini`` (72 sites, its source
model and settings) read by :func:`seisliq.hazard.secondary.from_engine_job`, its GMM logic tree
reduced to ZhaoEtAl2006SInterNSHMP2008 (its other two GMMs need the site parameter ``backarc``,
which seisliq's GMM loader does not give), integrated classically by
:func:`seisliq.hazard.secondary.secondary_hazard` for every model whose site columns the job's
site model has, each at its own shaking mode (``median`` for the geospatial models, fitted on
median shaking; ``integrate`` for buoyancy), and once more all at ``integrate``.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from seisliq.hazard.secondary import from_engine_job, secondary_hazard
from seisliq.hazard.secondary_check import cali_job
from seisliq.liquefaction import get_model

DOCS = Path(__file__).resolve().parent
MODELS = ("buoyancy", "HazusLiquefaction", "ZhuEtAl2015LiquefactionGeneral",
          "Bozzoni2021LiquefactionEurope")  # fmt: skip
ZHAO = {"Subduction Interface": {"ZhaoEtAl2006SInterNSHMP2008": 1.0}}


def run() -> dict:
    job = from_engine_job(cali_job())
    settings = dataclasses.replace(job.settings, gmm=ZHAO, truncation_level=3.0)
    out = {}
    for mode in ("own", "integrate"):
        t0 = time.perf_counter()
        parts = []
        for name in MODELS:
            m = get_model(name)
            sigma = m.default_shaking_sigma if mode == "own" else "integrate"
            parts.append(
                secondary_hazard(
                    job.model, job.sites, job.site_table, name, settings, shaking_sigma=sigma
                )
            )
        out[mode] = (parts, time.perf_counter() - t0)
    return out


def table(out: dict) -> str:
    lines = [
        "| model | shaking | mean rate [1/yr] | median rate | max rate | far-field share "
        "(> 100 km), rate-weighted |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for mode, (parts, _) in out.items():
        for ds in parts:
            name = str(ds["model"].values[0])
            rate = ds["rate"].values[0]
            share = ds["far_field_share"].values[0]
            w = np.nansum(rate * share) / np.nansum(rate) if np.nansum(rate) > 0 else np.nan
            sigma = get_model(name).default_shaking_sigma if mode == "own" else "integrate"
            lines.append(
                f"| {name} | {sigma} | {np.mean(rate):.3g} | {np.median(rate):.3g} | "
                f"{np.max(rate):.3g} | {w:.2f} |"
            )
    return "\n".join(lines)


def figure(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parts, _ = out["own"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    for ds in parts:
        name = str(ds["model"].values[0])
        rate = ds["rate"].values[0]
        order = np.argsort(rate)
        ax1.semilogy(np.arange(rate.size), np.maximum(rate[order], 1e-9), label=name)
        ax2.plot(ds["far_field_share"].values[0][order], ".", label=name)
    ax1.set_xlabel("site (sorted by rate)")
    ax1.set_ylabel("annual rate of liquefaction [1/yr]")
    ax1.legend(fontsize=7)
    ax2.set_xlabel("site (sorted by its model's rate)")
    ax2.set_ylabel("share of the rate from ruptures > 100 km")
    fig.suptitle("Cali (engine job case_26): classical liquefaction hazard per model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    out = run()
    print(table(out))
    for mode, (_, seconds) in out.items():
        print(f"{mode}: {seconds:.1f} s for {len(MODELS)} models on 72 sites")
    figure(out, DOCS / "models_cali_hazard.png")
    print(f"wrote {DOCS / 'models_cali_hazard.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
