"""The side-by-side of docs/models.md (issue 24, items 4a and 4c): buoyancy beside OpenQuake's
liquefaction models on the same sites and the same shaking, against distance; and each model's
AUC on the case histories of ../shared/data/case_histories.

    python docs/make_models_figures.py            # prints the tables, writes docs/models_*.png

Everything goes through the map's public API (``MapRequest(..., sites=..., liquefaction_model=
...)``, :mod:`seisliq.maps.models`) and OpenQuake's own functions
(:func:`seisliq.liquefaction.probability_given_shaking`). Inputs that a scenario does not have are
stated where they are assumed (the transects' representative site).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from seisliq.events import Event
from seisliq.geo import EARTH_RADIUS_KM
from seisliq.liquefaction import MODELS, get_model
from seisliq.maps import MapRequest, build_map
from seisliq.plot.maps import save_figure
from seisliq.plot.models import model_variables, plot_probability_vs_distance, plot_sites

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
SHARED = Path(os.environ.get("SEISLIQ_SHARED", REPO.parent / "shared")) / "data"
LOMA = SHARED / "shakemap" / "loma_prieta_19891018000415"
GF = SHARED / "groundfailure_loma_prieta"
CASES = SHARED / "case_histories"
#: the models the site inputs below can feed (PGA-based, site columns cti, vs30, liq_susc_cat)
RUN = "buoyancy,HazusLiquefaction,ZhuEtAl2015LiquefactionGeneral,Bozzoni2021LiquefactionEurope"
#: the representative site of the transects (assumed: the scenarios give only Vs30 and L)
SITE = {"liq_susc_cat": "h", "vs30": 255.0, "cti": 8.0}


def cali_csv() -> Path:
    import openquake.qa_tests_data as qa

    return Path(qa.__file__).parent / "event_based/case_26/liquefaction_sites.csv"


def could_not_run(columns: set[str], pgv: bool) -> list[str]:
    """'Model (needs ...)' for every registry model whose inputs are not in ``columns``."""
    out = []
    for name, m in MODELS.items():
        if name == "buoyancy":
            continue
        if not m.available:
            out.append(f"{name} ({m.unavailable_reason})")
            continue
        missing = [c for c in m.site_inputs if c not in columns]
        if "PGV" in m.intensity and not pgv:
            missing.append("PGV")
        if missing:
            out.append(f"{name} (no {', '.join(missing)})")
    return out


def _east(lon0: float, lat0: float, km: np.ndarray) -> np.ndarray:
    return lon0 + np.degrees(km / (EARTH_RADIUS_KM * np.cos(np.radians(lat0))))


def transect(path: Path, lon0: float, lat0: float, km: np.ndarray, gwd: float) -> Path:
    table = pd.DataFrame({"lon": _east(lon0, lat0, km), "lat": np.full(km.size, lat0),
                          "gwd": gwd, **SITE})  # fmt: skip
    table.to_csv(path, index=False)
    return path


def reach(ds, var: str, level: float) -> float:
    """Largest epicentral distance [km] of a site with P >= level (NaN: none)."""
    p = np.asarray(ds[var].values, dtype=float)
    d = np.asarray(ds["epicentral_distance"].values, dtype=float)
    sel = np.isfinite(p) & (p >= level)
    return float(d[sel].max()) if sel.any() else float("nan")


def table_of(title: str, ds) -> list[str]:
    head = (
        "| model | shaking σ | mean P | P ≥ 0.5 at | farthest P ≥ 0.5 [km] | "
        "farthest P ≥ 0.1 [km] | farthest P ≥ 0.01 [km] |"
    )
    lines = [f"\n**{title}**\n", head, "|---|---|---|---|---|---|---|"]
    for v in model_variables(ds):
        p = np.asarray(ds[v].values, dtype=float)
        ok = np.isfinite(p)
        a = ds[v].attrs
        lines.append(
            f"| {a.get('liquefaction_model', 'buoyancy')} | {a.get('shaking_sigma', '')} | "
            f"{p[ok].mean():.3f} | {int((p[ok] >= 0.5).sum())} of {int(ok.sum())} | "
            f"{reach(ds, v, 0.5):.0f} | {reach(ds, v, 0.1):.0f} | {reach(ds, v, 0.01):.0f} |"
        )
    return lines


def side_by_side(tmp: Path) -> list[str]:
    """4a: the Niigata default scenario, the Loma Prieta ShakeMap, the Cali site model."""
    out = []
    km = np.linspace(2.0, 300.0, 150)
    # Niigata: the default event and soil (clay, L = 0, H = 10 m), the gmm route, on a transect
    niigata, _, soil, _ = __import__("seisliq.maps", fromlist=["x"]).default_scenario()
    csv = transect(tmp / "niigata.csv", niigata.longitude, niigata.latitude, km,
                   float(soil.water_table_depth))  # fmt: skip
    ds_n = build_map(MapRequest(event=niigata, sites=csv, soil=soil, liquefaction_model=RUN))[0]
    out += table_of(
        f"Niigata 1964 (the default scenario: Mw {niigata.magnitude:g}, "
        f"{ds_n.attrs.get('gmm', '')}), {km.size} sites 2-300 km east of the epicentre",
        ds_n,
    )
    # Loma Prieta: the ShakeMap and its uncertainty, on every node of the ShakeMap
    from seisliq.fields.shakemap_grid import read_shakemap

    sm = read_shakemap(f"{LOMA}_grid.xml")
    from seisliq.fields.land import land_mask
    from seisliq.grids.geo import Grid

    lon2, lat2 = np.meshgrid(sm.lon, sm.lat)
    land = land_mask(Grid(sm.lon, sm.lat)).ravel()  # a site map has no land mask: drop the sea
    nodes = pd.DataFrame({"lon": lon2.ravel()[land], "lat": lat2.ravel()[land], "gwd": 1.0,
                          **SITE})  # fmt: skip
    nodes.to_csv(tmp / "loma.csv", index=False)
    req = MapRequest(shaking="shakemap", shakemap=f"{LOMA}_grid.xml",
                     uncertainty_xml=f"{LOMA}_uncertainty.xml", sites=tmp / "loma.csv",
                     soil="clay", liquefaction_model=RUN)  # fmt: skip
    ds_l = build_map(req)[0]
    out += table_of(
        f"Loma Prieta 1989 (ShakeMap v{sm.attrs.get('shakemap_version', '?')} with its "
        f"uncertainty.xml), the {len(nodes)} ShakeMap nodes on land, clay",
        ds_l,
    )
    # the grid map with the rasters (Vs30 and L): only buoyancy has its inputs; beside it the
    # USGS ground-failure Zhu et al. (2017) grid of the same event (docs/maps.md)
    from seisliq.fields.rasters import read_field
    from seisliq.geo import epicentral_km

    req = MapRequest(shaking="shakemap", shakemap=f"{LOMA}_grid.xml",
                     uncertainty_xml=f"{LOMA}_uncertainty.xml", soil="clay",
                     water_table_depth=str(GF / "water_table_depth_m.tif"),
                     liquefaction_model="buoyancy")  # fmt: skip
    grid_l = build_map(req)[0]
    zlon, zlat, zhu = read_field(GF / "zhu2017_general_probability.grd")
    zd = epicentral_km(sm.to_event().latitude, sm.to_event().longitude,
                       *np.meshgrid(zlat, zlon, indexing="ij"))  # fmt: skip
    out.append(
        f"\nLoma Prieta grid map ({grid_l.sizes['lat']} x {grid_l.sizes['lon']} ShakeMap "
        "nodes, L from water_table_depth_m.tif): buoyancy (clay) mean P "
        f"{np.nanmean(grid_l['p_liquefaction'].values):.3f}, farthest P ≥ 0.1 at "
        f"{_far(grid_l['epicentral_distance'].values, grid_l['p_liquefaction'].values, 0.1):.0f} "
        f"km; USGS Zhu et al. 2017 grid mean P {np.nanmean(zhu):.3f}, farthest P ≥ 0.1 at "
        f"{_far(zd, zhu, 0.1):.0f} km"
    )
    # Cali: the engine's site model, Mw 7, the epicentre moved west from 0 to 300 km
    table = pd.read_csv(cali_csv())
    lon_c, lat_c = table["lon"].mean(), table["lat"].mean()
    rows, near = [], None
    for d in np.linspace(0.0, 280.0, 29):
        lon_e = _east(lon_c, lat_c, np.array([-d]))[0]
        ev = Event.parse(f"Mw=7 lon={lon_e:.5f} lat={lat_c:.5f} depth=20")
        ds = build_map(MapRequest(event=ev, sites=cali_csv(), liquefaction_model=RUN))[0]
        near = ds if near is None else near
        rows.append(
            {
                "distance": float(np.median(ds["epicentral_distance"].values)),
                **{
                    ds[v].attrs.get("liquefaction_model", "buoyancy"): float(np.mean(ds[v].values))
                    for v in model_variables(ds)
                },
            }
        )
    cali = pd.DataFrame(rows)
    out.append(
        "\n**Cali (the engine's case_26 site model, 72 sites), Mw 7 at 20 km depth, the "
        "epicentre moved west of the sites**: mean P over the sites\n"
    )
    models = [c for c in cali.columns if c != "distance"]
    out.append("| epicentral distance [km] | " + " | ".join(models) + " |")
    out.append("|---|" + "---|" * len(models))
    for _, r in cali.iloc[[0, 1, 2, 3, 5, 10, 15, 20, 28]].iterrows():
        out.append(f"| {r['distance']:.0f} | " + " | ".join(f"{r[m]:.3g}" for m in models) + " |")
    out += table_of("Cali, epicentre under the city (-76.5, 3.4 from the CSV's mean)", near)
    unavailable = could_not_run({"vs30", "gwd"}, pgv=True)
    out.append("\nCould not run on the Niigata and Loma Prieta grids (inputs: vs30, gwd): "
               + "; ".join(unavailable))  # fmt: skip
    cali_cols = {"liq_susc_cat", "gwd", "vs30", "cti"}
    out.append(
        "Could not run on the Cali site model (columns liq_susc_cat, gwd, vs30, cti): "
        + "; ".join(could_not_run(cali_cols, True))
    )
    # figures: P vs distance (three panels), the Cali site map, the Loma Prieta nodes
    curves = {"Niigata 1964 (GMM), transect east": ds_n,
              "Loma Prieta 1989 (ShakeMap), its nodes": ds_l}  # fmt: skip
    fig = plot_probability_vs_distance(
        curves, extra={"USGS Zhu et al. 2017 grid (published)": (zd, zhu)}
    )
    save_figure(fig, DOCS / "models_distance.png")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 4.4), layout="constrained")
    ax = fig.subplots()
    for m in models:
        ax.semilogy(cali["distance"], np.maximum(cali[m], 1e-5), "o-", ms=3, label=m)
    ax.set_xlabel("epicentral distance [km] (epicentre moved west)")
    ax.set_ylabel("mean P(liquefaction) over the 72 Cali sites")
    ax.set_ylim(1e-4, 1.2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Cali site model, Mw 7, BooreEtAl2014", fontsize=9)
    save_figure(fig, DOCS / "models_cali_distance.png")
    save_figure(plot_sites(near), DOCS / "models_cali_map.png")
    save_figure(plot_sites(ds_l), DOCS / "models_loma_prieta.png")
    return out


def _far(d, p, level) -> float:
    d, p = np.asarray(d, float), np.asarray(p, float)
    sel = np.isfinite(p) & (p >= level)
    return float(d[sel].max()) if sel.any() else float("nan")


def cases_auc() -> list[str]:
    """4c: each model's AUC on the case histories (only PGA, Mw, L and H are given)."""
    from seisliq.catalogs.cases import read_cases, roc_auc
    from seisliq.catalogs.runs import scan_cases

    files = {
        "bi2014": "boulanger_idriss_2014_cpt_cases.csv",
        "kayen2013": "kayen2013_vs_cases.csv",
        "hu2021": "hu2021_gravelly_liquefaction_cases.csv",
    }
    out = ["\n| case table | cases (liquefied) | buoyancy score | B&I 2014 (−FS) | "
           "HAZUS, uniform category (min–max over vh..vl) | Zhu 2015, uniform CTI and Vs30 | "
           "Bozzoni 2021, uniform CTI and Vs30 | Zhu 2015, Vs30 := Vs1 |",
           "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for kind, name in files.items():
        scan = scan_cases(CASES / name, kind)
        s = scan.summary
        cases = read_cases(CASES / name, kind).cases
        obs = cases["liquefied"].to_numpy(bool)
        pga, mw = cases["gamma"].to_numpy(float), cases["mw"].to_numpy(float)
        gwd = cases["water_table_depth_m"].to_numpy(float)
        n = len(cases)
        hz = []
        for cat in ("vh", "h", "m", "l", "vl"):
            p = get_model("HazusLiquefaction").probability(
                {"liq_susc_cat": [cat] * n, "gwd": gwd}, pga, mw
            )
            hz.append(roc_auc(obs, p))
        uni = {"cti": np.full(n, 6.0), "vs30": np.full(n, 250.0)}
        z15 = roc_auc(obs, get_model("ZhuEtAl2015LiquefactionGeneral").probability(uni, pga, mw))
        boz = roc_auc(obs, get_model("Bozzoni2021LiquefactionEurope").probability(uni, pga, mw))
        raw = pd.read_csv(CASES / name)
        vs1 = {"kayen2013": "VS1", "hu2021": "vs1_mps"}.get(kind)
        zv = "—"
        if vs1 is not None:
            v = pd.to_numeric(raw[vs1], errors="coerce").to_numpy(float)[cases["row"].to_numpy()]
            ok = np.isfinite(v) & (v > 0)
            pz = get_model("ZhuEtAl2015LiquefactionGeneral").probability(
                {"cti": np.full(ok.sum(), 6.0), "vs30": v[ok]}, pga[ok], mw[ok]
            )
            zv = f"{roc_auc(obs[ok], pz):.3f} ({int(ok.sum())} cases)"
        bi = s.get("auc_bi2014_score")
        out.append(
            f"| {name} | {n} ({int(obs.sum())}) | {s['auc_buoyancy_score']:.3f} | "
            f"{'—' if bi is None else f'{bi:.3f}'} | {min(hz):.3f}–{max(hz):.3f} | {z15:.3f} | "
            f"{boz:.3f} | {zv} |"
        )
        # the shaking alone: PGA's own AUC, what a model that ranks by PGA x MSF(M) gets
        out.append(f"|   PGA alone | | {roc_auc(obs, pga):.3f} | | | | | |")
    return out


def main() -> int:
    import tempfile

    if not SHARED.is_dir():
        print(f"shared data absent at {SHARED}", file=sys.stderr)
        return 1
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        lines = side_by_side(Path(tmp))
    lines += cases_auc()
    print("\n".join(lines))
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
