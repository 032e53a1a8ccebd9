"""Issue 15, item 1: the closed box with the walls' water gradient, at the calibration's size.

The calibration scene (dem/saturated.toml: 1 878 grains, 24 cm box, 24 mm intruder) and its
twin with ``water.horizontal_gradient = true`` (dem/saturated_gradient.toml: the walls push
the water along, -ρ_w a(t) on every immersed area), on the same six settled packings
(seeds 1-6, dem/results/states/). Onsets by the calibration's bed-slip rule (f = 5 Hz, 2 s,
rtol 0.2) for dry, saturated (water at the grain surface) and immersed beds, with and without
the gradient; each packing's wet onset divided by its own dry onset. Then Fig 4 (the 939-grain
dem/phase.toml of docs/dem_fig4.png, Γ × f) with the gradient, saturated and immersed, beside
the runs without it, as two panels.

Reproduce (the runs are resumable; about 100 min on one core of the project machine), then
this report::

    C="--seeds 1,2,3,4,5,6 --jobs 2 --states dem/results/states --rtol 0.2 --duration 2 \
       --dry-criterion slip --wet-criterion slip --dry-bracket 0.1,0.3"
    seisliq dem calibrate dem/saturated_gradient.toml -o dem/calibration_gradient.csv \
        --runs dem/results/calgrad_runs.csv $C --sat-bracket 0.1,0.3 --wet immersed
    seisliq dem calibrate dem/saturated_gradient.toml -o dem/calibration_gradient.csv \
        --runs dem/results/calgrad_runs.csv $C --sat-bracket 0.1,0.3 --wet saturated
    seisliq dem calibrate dem/saturated.toml -o dem/calibration.csv \
        --runs dem/results/cal24satslip_runs.csv $C --sat-bracket 0.005,0.03 --wet saturated
    seisliq dem calibrate dem/saturated_settled.toml -o dem/calibration_settled.csv \
        --runs dem/results/calsettled_runs.csv $C --sat-bracket 0.005,0.03 --wet immersed
    seisliq dem sweep dem/phase_gradient.toml --water saturated,immersed \
        --gamma 0.01,0.03,0.1,0.3,0.6,1.0 --freq 0.5,1.58,5,15.8,50 \
        -o dem/results/phase_gradient.csv --jobs 2 --states dem/results/states
    seisliq dem sweep dem/phase.toml --water immersed --gamma 0.01,0.03,0.1,0.3 \
        --freq 0.5,1.58,5,15.8,50 -o dem/results/phase_immersed.csv --jobs 2 \
        --states dem/results/states
    python dem/studies/closed_box.py

(the immersed runs without the gradient are the calibration's ``cal24imm`` runs; the
no-gradient saturated runs by the same rule start from their dry rows.) Writes
dem/results/closed_box.csv, docs/dem_fig4_closed_box.png (two panels) and prints the tables of
docs/dem.md.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
RES = ROOT / "dem" / "results"
SEEDS = (1, 2, 3, 4, 5, 6)
RHO_G, RHO_W = 1050.0, 1000.0
#: condition → (scene file, runs table stem, water, bracket)
CONDITIONS = {
    "dry": ("saturated.toml", "cal24imm_runs", "dry", (0.1, 0.3)),
    "saturated": ("saturated.toml", "cal24satslip_runs", "saturated", (0.005, 0.03)),
    "immersed": ("saturated.toml", "cal24imm_runs", "immersed", (0.005, 0.03)),
    "dry+gradient": ("saturated_gradient.toml", "calgrad_runs", "dry", (0.1, 0.3)),
    "saturated+gradient": ("saturated_gradient.toml", "calgrad_runs", "saturated", (0.1, 0.3)),
    "immersed+gradient": ("saturated_gradient.toml", "calgrad_runs", "immersed", (0.1, 0.3)),
    # the same packings' seeds settled to 5e-8 (dem/saturated_settled.toml): is the walled
    # immersed ratio's shortfall the immersed beds' loose settling?
    "dry settled": ("saturated_settled.toml", "calsettled_runs", "dry", (0.1, 0.3)),
    "immersed settled": ("saturated_settled.toml", "calsettled_runs", "immersed", (0.005, 0.03)),
}


def onsets() -> dict[str, list]:
    """Each condition's bed-slip onset per packing (from the committed runs; runs what is
    missing)."""
    from seisliq.dem.scene import load_scene
    from seisliq.dem.threshold import find_onset

    out: dict[str, list] = {}
    for name, (scene_file, stem, water, (lo, hi)) in CONDITIONS.items():
        base = load_scene(ROOT / "dem" / scene_file)
        out[name] = []
        for seed in SEEDS:
            sc = base.replace(numerics={"seed": seed})
            runs = RES / f"{stem}_mu0.6_p0.05_seed{seed}.csv"
            o = find_onset(
                sc, water, 5.0, lo, hi, runs, criterion="slip", rtol=0.2, duration=2.0, jobs=2,
                states_dir=RES / "states",
            )  # fmt: skip
            out[name].append(o)
    return out


def mean_se(v) -> tuple[float, float]:
    v = np.asarray([x for x in v if math.isfinite(x)], dtype=float)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))


def fig4() -> None:
    """Two panels: without and with the walls' gradient (dry runs in both: no water)."""
    from seisliq.dem.calibrate import soil_from_calibration
    from seisliq.dem.phase import phase_lines
    from seisliq.dem.sweep import read_results
    from seisliq.plot.dem_phase import plot_phase

    mu = soil_from_calibration(ROOT / "dem" / "calibration_w12.csv").mu
    base = read_results(RES / "phase.csv")
    dry = [r for r in base if r["water"] == "dry"]
    from matplotlib.figure import Figure

    combined = Figure(figsize=(15, 5.4), layout="constrained")
    axes = dict(zip(("off", "on"), combined.subplots(1, 2, sharex=True, sharey=True), strict=True))
    panels = {
        "off": [r for r in base if r["water"] == "saturated"]
        + read_results(RES / "phase_immersed.csv")
        + dry,
        "on": read_results(RES / "phase_gradient.csv") + dry,
    }
    for tag, rows in panels.items():
        lines = phase_lines(rows, rho_g=RHO_G, rho_b=1030.0)
        if tag == "on":  # the walls push the water: the closed box's Γ_L = μ
            lines = {
                w: {
                    **ln,
                    "gamma_l_over_mu": 1.0,
                    "gamma_l_built_over_mu": math.nan,
                    "gamma_ge_over_mu": math.nan,
                }  # eq 2 is the paper's model's
                for w, ln in lines.items()
            }
        title = (
            f"Fig 4, 939 grains (dem/phase.toml), {'with' if tag == 'on' else 'without'} the "
            f"walls' water gradient; μ_eff = {mu:.3f}; small filled: immersed"
        )
        plot_phase(rows, lines, mu, title=title, ax=axes[tag])
        print(f"\nFig 4, gradient {tag} (Γ/μ_eff: regime per frequency)")
        freqs = sorted({r["frequency"] for r in rows})
        for w in dict.fromkeys(r["water"] for r in rows):
            for f in freqs:
                sub = sorted(
                    (r for r in rows if r["water"] == w and r["frequency"] == f),
                    key=lambda r: r["gamma"],
                )
                cells = " ".join(f"{r['gamma'] / mu:.2g}:{r['regime']}" for r in sub)
                print(f"  {w:9s} f={f:<5g} {cells}")
    combined.savefig(ROOT / "docs" / "dem_fig4_closed_box.png", dpi=90)


def main() -> int:
    on = onsets()
    rows = []
    print("| condition | packings | Γ_L per packing (seeds 1-6) | mean ± s.e. |")
    print("|---|---|---|---|")
    for name, os_ in on.items():
        g = [o.gamma for o in os_]
        m, se = mean_se(g)
        print(f"| {name} | {len(g)} | {', '.join(f'{x:.4g}' for x in g)} | {m:.4g} ± {se:.2g} |")
        for seed, o in zip(SEEDS, os_, strict=True):
            rows.append(
                {"condition": name, "seed": seed, "gamma": o.gamma, "lo": o.lo, "hi": o.hi,
                 "runs": o.runs}
            )  # fmt: skip
    buoy = (RHO_G - RHO_W) / RHO_G
    ratios = {
        "saturated / dry": ("saturated", "dry", buoy),
        "immersed / dry": ("immersed", "dry", buoy),
        "saturated+gradient / dry+gradient": ("saturated+gradient", "dry+gradient", 1.0),
        "immersed+gradient / dry+gradient": ("immersed+gradient", "dry+gradient", 1.0),
        "immersed+gradient / immersed": ("immersed+gradient", "immersed", 1 / buoy),
        "saturated+gradient / saturated": ("saturated+gradient", "saturated", 1 / buoy),
        "dry+gradient / dry": ("dry+gradient", "dry", 1.0),
        "immersed settled / dry settled": ("immersed settled", "dry settled", buoy),
    }
    print("\n| ratio (paired by packing) | packings | measured mean ± s.e. | theory |")
    print("|---|---|---|---|")
    for label, (a, b, th) in ratios.items():
        r = [x.gamma / y.gamma for x, y in zip(on[a], on[b], strict=True)]
        m, se = mean_se(r)
        print(f"| {label} | {len(r)} | {m:.3g} ± {se:.2g} | {th:.3g} |")
    with open(RES / "closed_box.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    if (RES / "phase_gradient.csv").is_file() and (RES / "phase_immersed.csv").is_file():
        fig4()
    return 0


if __name__ == "__main__":
    sys.exit(main())
