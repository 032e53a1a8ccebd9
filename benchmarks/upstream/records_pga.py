"""Station PGA of seisliq against the upstream reference processing, on strong_motion_world.

The upstream software is USGS gmprocess (the readers the corpus's files come with, see
../shared/data/strong_motion_world/PROVENANCE.md). Two steps, because gmprocess lives in its own
virtual environment (it pins an older NumPy):

1. ``<gmprocess python> benchmarks/upstream/records_pga.py reference OUT.csv`` -- every waveform
   file read by gmprocess 2.8.0's ``read_data`` (its units: cm/s2 -> m/s2; MiniSEED with the
   folder's StationXML read by ObsPy, the response removed to acceleration, water level 60),
   then the chain of ``records_bench.py``'s lean gmprocess configuration, applied with ObsPy to
   every trace: linear detrend, demean, 5 % Hann taper, 4-pole zero-phase Butterworth band-pass
   0.1-40 Hz (0.45 x the sampling rate when that is lower). Per channel: max |a| [m/s2].
2. ``python benchmarks/upstream/records_pga.py compare OUT.csv`` -- seisliq's batch on the same
   folders; a station's PGA is the largest horizontal channel (seisliq: its records' pga_m_s2,
   baseline-corrected, not band-passed); prints each record and the count within 5 %.

A channel is vertical when its code ends in Z/U or its StationXML dip is beyond 45 degrees.
It lives in a folder of its own: it needs gmprocess, so it has no ``--smoke`` run in the
suite (``tests/test_benchmarks_smoke.py`` runs the scripts of ``benchmarks/`` itself).
"""

from __future__ import annotations

import csv
import glob
import logging
import sys
import warnings
from pathlib import Path

WORLD = Path(__file__).resolve().parents[3] / "shared" / "data" / "strong_motion_world"
#: relative departure counted as agreement
RTOL = 0.05


def _band(tr) -> None:
    tr.detrend("linear")
    tr.detrend("demean")
    tr.taper(0.05, type="hann")
    f_lp = min(40.0, 0.45 * tr.stats.sampling_rate)
    tr.filter("bandpass", freqmin=0.1, freqmax=f_lp, corners=4, zerophase=True)


def _read_upstream(path: Path):
    """gmprocess's streams of a file; its RENADIC reader directly, as its detector also
    claims RENADIC files as DMG (and refuses to choose)."""
    from gmprocess.io.read import read_data

    try:
        return read_data(str(path))
    except ValueError as exc:
        if "renadic" not in str(exc):
            raise
        from gmprocess.io.renadic.core import read_renadic

        return read_renadic(str(path))


def reference(out: str) -> None:
    """Per-channel PGA by the upstream readers and the lean chain (module docstring)."""
    import numpy as np
    from obspy import read, read_inventory

    warnings.filterwarnings("ignore")
    logging.disable(logging.CRITICAL)
    rows = []
    for folder in sorted(p for p in WORLD.iterdir() if p.is_dir()):
        xml = sorted(folder.glob("*.xml"))
        inv = None
        for x in xml:
            inv = read_inventory(str(x)) if inv is None else inv + read_inventory(str(x))
        for f in sorted(folder.iterdir()):
            if f.suffix in (".json", ".xml", ".yml") or not f.is_file():
                continue
            try:
                if f.suffix == ".mseed":
                    traces = list(read(str(f)))
                else:
                    traces = [tr for st in _read_upstream(f) for tr in st]
            except BaseException as exc:  # gmprocess raises BaseException on some headers
                rows.append([folder.name, f.name, "", "", f"unread: {type(exc).__name__}: {exc}"])
                continue
            for tr in traces:
                t, vertical = tr.copy(), tr.stats.channel[-1] in "ZU"
                try:
                    if f.suffix == ".mseed":
                        t.detrend("linear")
                        t.remove_response(inventory=inv, output="ACC", water_level=60)
                        dip = inv.get_orientation(tr.id, tr.stats.starttime)["dip"]
                        vertical = abs(dip) > 45
                    elif tr.stats.standard.units_type != "acc":
                        raise ValueError(f"units {tr.stats.standard.units_type}")
                    else:
                        t.data = t.data / 100.0  # gmprocess readers give cm/s2
                    _band(t)
                except Exception as exc:
                    rows.append([folder.name, f.name, tr.id, "", f"unprocessed: {exc}"])
                    continue
                pga = float(np.max(np.abs(t.data)))
                rows.append([folder.name, f.name, tr.id, "Z" if vertical else "H", f"{pga!r}"])
    with open(out, "w", newline="") as fh:
        csv.writer(fh).writerows([["folder", "file", "id", "orientation", "pga_m_s2"], *rows])


def compare(ref_csv: str) -> int:
    """Stations within RTOL of the reference (printed), from seisliq's batch."""
    import math

    from seisliq.materials import get_soil
    from seisliq.records import process_records

    with open(ref_csv, newline="") as fh:
        ref = [r for r in csv.DictReader(fh) if r["orientation"] == "H"]
    batch = process_records(sorted(glob.glob(str(WORLD / "*/"))), get_soil("clay"))
    stations: dict[tuple[str, str], list[float]] = {}
    for _, rec in batch.records.iterrows():
        files = {p.rsplit("/", 1)[-1] for p in rec["path"].split(";")}
        folder = rec["path"].split(";")[0].split("/")[-2]
        peaks = [float(r["pga_m_s2"]) for r in ref if r["folder"] == folder and r["file"] in files]
        up = max(peaks) if peaks else math.nan
        rel = rec["pga_m_s2"] / up - 1.0 if peaks else math.nan
        print(f"{folder:24s} {rec['station']:>8s} {rec['pga_m_s2']:.6g} {up:.6g} {rel:+.4f}")
        stations.setdefault((folder, rec["station"]), []).append(abs(rel))
    # a station agrees when every record of it with a reference does
    ok = sum(
        1
        for v in stations.values()
        if any(x == x for x in v) and all(x <= RTOL for x in v if x == x)
    )
    none = sum(1 for v in stations.values() if all(math.isnan(x) for x in v))
    print(f"{ok} of {len(stations)} stations within {RTOL:.0%}; {none} without a reference")
    return ok


if __name__ == "__main__":
    mode, path = sys.argv[1], sys.argv[2]
    reference(path) if mode == "reference" else compare(path)
