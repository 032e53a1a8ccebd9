"""Issue 15: the tables of docs/dem.md and the figure docs/dem_fluid_sweep.png from the
committed results (dem/results/fluid/limits.csv, sweep.csv, coupling.csv).

Run: ``python dem/studies/fluid_report.py`` (seconds; prints markdown).
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "dem" / "results" / "fluid"
RHO_G, RHO_W, PHI = 1050.0, 1000.0, 0.4


def read(name: str) -> list[dict]:
    path = OUT / name
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def mean_se(v) -> tuple[float, float]:
    v = np.asarray(v, dtype=float)
    se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), se


def limits_table(name: str = "limits.csv") -> dict:
    from seisliq import theory

    rows = read(name)
    if not rows:
        return {}
    print(f"### {name}")
    print()
    by = {}
    for r in rows:
        if math.isfinite(float(r["gamma"])):
            by.setdefault(r["condition"], {})[int(r["seed"])] = float(r["gamma"])
        else:
            print(f"- {r['condition']}, seed {r['seed']}: no onset ({r.get('note', '')})")
    print("| condition | packings | Γ_L per packing | mean ± s.e. |")
    print("|---|---|---|---|")
    for c, d in by.items():
        m, se = mean_se(list(d.values()))
        vals = ", ".join(f"{d[s]:.4g}" for s in sorted(d))
        print(f"| {c} | {len(d)} | {vals} | {m:.4g} ± {se:.2g} |")
    print()
    out = {}
    pairs = (
        ("none", "dry", theory.gamma_l(1, RHO_G)),
        ("dragged", "dry", theory.gamma_l_dragged(1, RHO_G, PHI)),
        ("dragged", "none", theory.gamma_l_dragged(1, RHO_G, PHI) / theory.gamma_l(1, RHO_G)),
        ("walled_none", "walled_dry", theory.gamma_l(1, RHO_G)),
        ("walled_gradient", "walled_dry", 1.0),
        ("walled_none", "walled_gradient", theory.gamma_l(1, RHO_G)),
    )
    print("| ratio (paired by packing) | packings | measured mean ± s.e. | theory |")
    print("|---|---|---|---|")
    for a, b, th in pairs:
        if a not in by or b not in by:
            continue
        seeds = sorted(set(by[a]) & set(by[b]))
        if not seeds:
            continue
        r = [by[a][s] / by[b][s] for s in seeds]
        m, se = mean_se(r)
        out[(a, b)] = (m, se, len(seeds))
        print(f"| {a} / {b} | {len(seeds)} | {m:.3g} ± {se:.2g} | {th:.3g} |")
    print()
    return out


def sweep_table():
    from seisliq import theory

    rows = read("sweep.csv")
    if not rows:
        return
    print(
        "| f [Hz] | condition | k [m2] | f/f_c (measured f_c) | Γ_L [lo, hi] | Γ_L/Γ_L,dry | "
        "Γ_L/Γ_L,none | theory Γ_L/Γ_L,none | water/grain ratio |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    fig = {}
    for f in sorted({float(r["frequency"]) for r in rows}):
        sub = [r for r in rows if float(r["frequency"]) == f]
        dry = next((float(r["gamma"]) for r in sub if r["condition"] == "dry"), math.nan)
        none = next((float(r["gamma"]) for r in sub if r["condition"] == "none"), math.nan)
        for r in sorted(sub, key=lambda r: float(r["f_over_fc"])):
            x = float(r["f_over_fc"])
            g = float(r["gamma"])
            th = float(theory.gamma_l_drag(1, RHO_G, PHI, x) / theory.gamma_l(1, RHO_G))
            k = f"{float(r['permeability']):.3g}" if r["permeability"] else "—"
            ratio = r["fluid_grain_ratio"]
            ratio = f"{float(ratio):.3f}" if ratio else "—"
            print(
                f"| {f:g} | {r['condition']} | {k} | {x:.3g} | {g:.4g} [{float(r['lo']):.4g}, "
                f"{float(r['hi']):.4g}] | {g / dry:.4g} | {g / none:.3g} | "
                f"{th if r['condition'] != 'dry' else float('nan'):.3g} | {ratio} |"
            )
            fig.setdefault(f, []).append(
                (r["condition"], x, g, float(r["lo"]), float(r["hi"]), dry, none)
            )
    print()
    _figure(fig)


def _figure(fig):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seisliq import theory

    rows = read("sweep.csv")
    fgr, (a, b) = plt.subplots(1, 2, figsize=(10, 4.0))
    marks = {2.5: "o", 5.0: "s", 10.0: "^"}
    for f, pts in fig.items():
        pts = [p for p in pts if p[0] not in ("dry", "none")]
        xs = np.array([p[1] for p in pts])
        none = pts[0][6]
        g = np.array([p[2] for p in pts]) / none
        lo = g - np.array([p[3] for p in pts]) / none
        hi = np.array([p[4] for p in pts]) / none - g
        a.errorbar(xs, g, yerr=[lo, hi], fmt=marks.get(f, "o"), capsize=2, label=f"{f:g} Hz")
        sub = [r for r in rows if float(r["frequency"]) == f and r["condition"].startswith("x")]
        b.plot(
            [float(r["f_over_fc"]) for r in sub],
            [float(r["fluid_grain_ratio"]) for r in sub],
            marks.get(f, "o"),
            label=f"{f:g} Hz",
        )
    x = np.geomspace(1e-3, 1e3, 200)
    paper = theory.gamma_l(1, RHO_G)
    a.plot(
        x,
        theory.gamma_l_drag(1, RHO_G, PHI, x) / paper,
        "k-",
        label="gamma_l_drag / gamma_l (Φ = 0.4)",
    )
    a.axhline(1.0, color="C3", ls="--", lw=1, label="water at rest (the paper, eq 1a)")
    a.axhline(
        theory.gamma_l_dragged(1, RHO_G, PHI) / paper,
        color="C2",
        ls="--",
        lw=1,
        label="water dragged: σ'_v/σ_v (×0.61)",
    )
    a.set_xscale("log")
    a.set_xlabel("f / f_c")
    a.set_ylabel("Γ_L / Γ_L(no drag, same f)")
    a.set_title("onset (bed slip), 1 packing; closed box: ×21")
    a.legend(fontsize=7)
    b.plot(x, np.abs(theory.fluid_transfer(x)), "k-", label="|1/(1 + i f/f_c)|")
    b.set_xscale("log")
    b.set_xlabel("f / f_c")
    b.set_ylabel("rms water / grain lab velocity in the bed")
    b.set_title("the water's motion in the shaken bed")
    b.legend(fontsize=7)
    fgr.suptitle(
        "periodic immersed bed, 210 grains, pore water with mass and Darcy drag", fontsize=9
    )
    fgr.tight_layout()
    fgr.savefig(ROOT / "docs" / "dem_fluid_sweep.png", dpi=110)


def coupling_table():
    rows = read("coupling.csv")
    if not rows:
        return
    print(
        "| Γ | drag | h [d] | interval | water/grain ratio | bed slip [d/cycle] | wall [s] | "
        "note |"
    )
    print("|---|---|---|---|---|---|---|---|")

    def num(r, k, fmt):
        return format(float(r[k]), fmt) if r.get(k) not in ("", None) else "—"

    for r in rows:
        print(
            f"| {r['gamma']} | {r['drag']} | {r['layer_d']} | {r['interval']} | "
            f"{num(r, 'fluid_grain_ratio', '.4f')} | {num(r, 'bed_slip', '.4f')} | "
            f"{num(r, 'wall_s', '.1f')} | {r['error'] or ''} |"
        )
    print()


def settled_sweep_table():
    """Onset against f/f_c at 5 Hz on the packings settled to 5e-8 (``--settled --seeds``):
    each packing's onsets over its own no-drag onset, then the mean over packings."""
    from seisliq import theory

    rows = [r for r in read("settled/sweep.csv") if float(r["frequency"]) == 5.0]
    if not rows:
        return
    for r in rows:
        r["seed"] = int(r.get("seed") or 1)
    seeds = sorted({r["seed"] for r in rows})
    none = {r["seed"]: float(r["gamma"]) for r in rows if r["condition"] == "none"}
    dry = {r["seed"]: float(r["gamma"]) for r in rows if r["condition"] == "dry"}
    targets = sorted(
        {float(r["target_f_over_fc"]) for r in rows if r["condition"] not in ("dry", "none")}
    )
    print(f"### onset against f/f_c, 5 Hz, settled packings {seeds}")
    print()
    b = [dry[s] and none[s] / dry[s] for s in seeds if s in dry and s in none]
    m, se = mean_se(b)
    print(f"Γ_L,none/Γ_L,dry over {len(b)} packings: {m:.3g} ± {se:.2g} (eq 1a 0.0476)")
    print()
    print(
        "| f/f_c (target) | packings | Γ_L/Γ_L,none per packing | mean ± s.e. | measured f/f_c "
        "(mean) | `gamma_l_drag`/`gamma_l` | water/grain ratio (mean) | \\|H\\| |"
    )
    print("|---|---|---|---|---|---|---|---|")
    dev = {"closed form": [], "no effect": [], "dragged limit": []}
    lim = float(theory.gamma_l_dragged(1, RHO_G, PHI) / theory.gamma_l(1, RHO_G))
    points = []
    for x in targets:
        sub = [
            r for r in rows
            if r["condition"] not in ("dry", "none") and float(r["target_f_over_fc"]) == x
            and r["seed"] in none
        ]  # fmt: skip
        ratios = [float(r["gamma"]) / none[r["seed"]] for r in sub]
        fx = float(np.mean([float(r["f_over_fc"]) for r in sub]))
        th = float(theory.gamma_l_drag(1, RHO_G, PHI, fx) / theory.gamma_l(1, RHO_G))
        wg = float(np.mean([float(r["fluid_grain_ratio"]) for r in sub]))
        m, se = mean_se(ratios)
        for v in ratios:
            dev["closed form"].append(v - th)
            dev["no effect"].append(v - 1.0)
            dev["dragged limit"].append(v - lim)
        points.append((fx, m, se, ratios, th))
        vals = ", ".join(f"{v:.3g}" for v in ratios)
        print(
            f"| {x:g} | {len(ratios)} | {vals} | {m:.3f} ± {se:.2g} | {fx:.3g} | {th:.3f} | "
            f"{wg:.3f} | {abs(theory.fluid_transfer(fx)):.3f} |"
        )
    print()
    rms = {k: float(np.sqrt(np.mean(np.square(v)))) for k, v in dev.items()}
    print(
        "rms deviation of the packings' ratios from: "
        + ", ".join(f"{k} {v:.3f}" for k, v in rms.items())
    )
    print()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2), layout="constrained")
    xs = np.logspace(-2.3, 2.3, 200)
    ax.plot(
        xs, [theory.gamma_l_drag(1, RHO_G, PHI, x) / theory.gamma_l(1, RHO_G) for x in xs],
        "k-", label="gamma_l_drag / gamma_l (closed form)",
    )  # fmt: skip
    ax.axhline(1.0, color="tab:red", ls="--", label="no drag: the paper (eq 1a)")
    ax.axhline(lim, color="tab:blue", ls=":", label="dragged limit μσ'_v/σ_v")
    for fx, m, se, ratios, _ in points:
        ax.plot([fx] * len(ratios), ratios, ".", color="0.6")
        ax.errorbar(fx, m, yerr=se, fmt="o", color="k", capsize=3)
    ax.set_xscale("log")
    ax.set_xlabel("f / f_c (measured on the layers)")
    ax.set_ylabel("Γ_L / Γ_L,no drag (same packing)")
    ax.set_title(f"periodic immersed bed, 5 Hz, {len(seeds)} settled packings (grey: each)")
    ax.legend(fontsize=8)
    fig.savefig(ROOT / "docs" / "dem_fluid_sweep_settled.png", dpi=100)


def main() -> int:
    limits_table()
    limits_table("settled/limits.csv")
    sweep_table()
    settled_sweep_table()
    coupling_table()
    return 0


if __name__ == "__main__":
    sys.exit(main())
