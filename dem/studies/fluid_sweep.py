"""Issue 15, item 5: the bed-slip onset of the periodic immersed bed against f/f_c.

Packings (``--seeds``, default seed 1 of dem/periodic_immersed.toml; water standing for
Φ' = 0.4); the onset
(:func:`seisliq.dem.threshold.find_onset`, criterion "slip", rtol 0.15) at the frequencies
:data:`FREQUENCIES` for

* the dry bed (μ_eff at that frequency) and the immersed bed without drag (f/f_c → ∞);
* Darcy drag with the permeability that puts f/f_c at each of :data:`RATIOS` (k from
  f_c = Φ'η/(2πρ_w k) at Φ' = 0.4; the f_c measured on the layers is written beside it).

Results: dem/results/fluid/sweep_<f>Hz_<condition>.csv (the runs of each onset, resumable)
and dem/results/fluid/sweep.csv (one row per onset). Run:
``python dem/studies/fluid_sweep.py`` (about 25 s per onset for 210 grains on one core).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fluid_limits import DEST, OUT, base_scene

FREQUENCIES = (2.5, 5.0, 10.0)
RATIOS = (0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0)
PHI = 0.4
ETA, RHO_W = 1.0e-3, 1000.0
DURATION = 1.2
COLUMNS = (
    "frequency",
    "condition",
    "target_f_over_fc",
    "permeability",
    "f_c",
    "f_over_fc",
    "gamma",
    "lo",
    "hi",
    "half_width",
    "runs",
    "wall_s",
    "fluid_grain_ratio",
    "seed",
)


def permeability_for(f_over_fc: float, frequency: float) -> float:
    """k [m2] with f/f_c = ``f_over_fc`` at ``frequency`` for Φ' = 0.4."""
    return f_over_fc * PHI * ETA / (2 * math.pi * RHO_W * frequency)


def onset(frequency: float, condition: str, seed: int = 1, log=None) -> dict:
    from seisliq.dem.threshold import find_onset

    base = base_scene(seed)
    if condition == "dry":
        water, changes, bracket = "dry", {"drag": "none"}, (0.1, 0.9)
        x, k = math.inf, ""
    elif condition == "none":
        water, changes, bracket = "immersed", {"drag": "none"}, (0.004, 0.04)
        x, k = math.inf, ""
    else:
        x = float(condition)
        k = permeability_for(x, frequency)
        water, changes, bracket = "immersed", {"drag": "darcy", "permeability": k}, (0.002, 0.03)
    base = base.replace(water=changes)
    name = condition if condition in ("dry", "none") else f"x{x:g}"
    res = find_onset(
        base,
        water,
        frequency,
        *bracket,
        DEST["out"] / f"sweep_{frequency:g}Hz_{name}{'' if seed == 1 else f'_seed{seed}'}.csv",
        criterion="slip",
        duration=DURATION,
        states_dir=DEST["out"] / "states",
        log=log,
    )

    def mean(col):
        v = [r.get(col) for r in res.rows]
        v = [float(a) for a in v if isinstance(a, float) and math.isfinite(a)]
        return sum(v) / len(v) if v else ""

    fc = mean("f_c")
    return {
        "frequency": frequency,
        "condition": name,
        "target_f_over_fc": x,
        "permeability": k,
        "f_c": fc,
        "f_over_fc": frequency / fc if fc else x,
        "gamma": res.gamma,
        "lo": res.lo,
        "hi": res.hi,
        "half_width": res.half_width,
        "runs": res.runs,
        "wall_s": res.wall_s,
        "fluid_grain_ratio": mean("fluid_grain_ratio"),
        "seed": seed,
    }


def write(row: dict) -> None:
    path = DEST["out"] / "sweep.csv"
    old = []
    if path.exists():
        with open(path, newline="") as fh:
            old = list(csv.DictReader(fh))

    def key(r):  # rows of before the seed column are packing 1's
        return f"{float(r['frequency']):g}", r["condition"], int(r.get("seed") or 1)

    kept = [r for r in old if key(r) != key(row)]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS)
        w.writeheader()
        for r in [*kept, row]:
            w.writerow(r)


def _seeds(text: str) -> list[int]:
    """``--seeds``: a comma-separated list of packing seeds (integers >= 0)."""
    try:
        seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"want integers >= 0 like 1,2,3, got {text!r}") from None
    if any(v < 0 for v in seeds):
        raise argparse.ArgumentTypeError(f"seeds must be >= 0, got {text!r}")
    return seeds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frequencies", default=",".join(f"{f:g}" for f in FREQUENCIES))
    ap.add_argument("--conditions", default="dry,none," + ",".join(f"{x:g}" for x in RATIOS))
    ap.add_argument("--settled", action="store_true", help="packing settled to 5e-8")
    ap.add_argument("--seeds", type=_seeds, default=[1], help="packings, e.g. 1,2,3,4")
    a = ap.parse_args(argv)
    if a.settled:
        DEST["out"] = OUT / "settled"
    DEST["out"].mkdir(parents=True, exist_ok=True)
    for f in (float(v) for v in a.frequencies.split(",")):
        for seed in a.seeds:
            for c in a.conditions.split(","):
                row = onset(f, c, seed, log=lambda m: print(m, file=sys.stderr))
                print(row, flush=True)
                write(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
