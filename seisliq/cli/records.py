"""``seisliq records``: strong-motion files to a table of Γ, PGV, e, f_dom and verdicts."""

from __future__ import annotations

import sys
from pathlib import Path

from ._args import Renamed, nonnegative, positive, size_bytes


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "records",
        help="metrics and verdicts of strong-motion records (ObsPy formats)",
        description="Process accelerograms (every format ObsPy reads; K-NET/KiK-net, MiniSEED "
        "with StationXML, SAC, ...) into one row per record: PGA, Γ, PGV, energy density, "
        "dominant frequency, distance, and the verdict of the buoyancy theory for a soil. "
        "Files that give no record are listed, with the reason, in a report.",
    )
    p.add_argument("paths", nargs="+", help="files, or folders searched recursively")
    p.add_argument(
        "--soil",
        action="append",
        default=None,
        help="soil preset (clay, sand, quicksand, beads, dem) or a TOML file with mu, rho_g "
        "[, porosity, water_table_depth, rho_w, name]; repeat for more soils on the plots "
        "(the first one fills the table). Default: clay",
    )
    p.add_argument(
        "--mu", type=nonnegative, help="custom soil: friction coefficient (with --rho-g)"
    )
    p.add_argument("--rho-g", type=positive, help="custom soil: grain density [kg m-3]")
    p.add_argument(
        "--events",
        action="append",
        default=[],
        help="event catalog for all records: QuakeML, CSV (time, latitude, longitude, depth "
        "[km], mag, magType) or event JSON; repeatable",
    )
    p.add_argument(
        "--inventory", action="append", default=[], help="StationXML file(s); repeatable"
    )
    p.add_argument(
        "--units",
        choices=["m/s2", "cm/s2", "gal", "mm/s2", "nm/s2", "g"],
        help="units of data whose metadata do not fix them (with --gain)",
    )
    p.add_argument("--gain", type=positive, default=1.0, help="data x gain is in --units")
    p.add_argument("--highpass", type=nonnegative, default=0.1, help="high-pass corner [Hz]")
    p.add_argument("--lowpass", type=positive, help="low-pass corner [Hz] (default 0.4 x rate)")
    p.add_argument(
        "--frequency",
        choices=["peak", "mean"],
        default="peak",
        help="frequency of the e_L and eq 7 checks: smoothed spectrum peak, or 1/T_m",
    )
    p.add_argument(
        "--layer-depth",
        "--depth",
        dest="layer_depth",
        action=Renamed,
        type=nonnegative,
        help="layer depth H [m] for eq 3a under the soil's water table (--depth: old name)",
    )
    p.add_argument(
        "--threshold",
        choices=("paper", "effective_stress", "box"),
        default="paper",
        help="Gamma_L of the verdict: the paper's eq 1a/3a, effective_stress (mu sigma'_v/"
        "sigma_v), box (mu)",
    )
    p.add_argument("--full-response", action="store_true", help="remove the full response")
    p.add_argument(
        "--memory",
        type=size_bytes,
        help="memory budget, e.g. 2G (default: half the RAM, at most 4G): a file or trace "
        "whose processing would pass it (estimated from its header before reading) is refused "
        "in the report with the estimate",
    )
    p.add_argument("-o", "--output", required=True, help="records table (CSV)")
    p.add_argument("--components", help="per-component table (CSV)")
    p.add_argument(
        "--report", help="report of files that gave no record (default: <output>_report.csv)"
    )
    p.add_argument("--plots", help="folder for the figures (PNG)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=_run)


def _soils(args):
    import tomllib

    from seisliq.materials import Soil, get_soil

    soils = []
    if args.mu is not None or args.rho_g is not None:
        if args.mu is None or args.rho_g is None:
            raise ValueError("a custom soil needs both --mu and --rho-g")
        soils.append(Soil("custom", mu=args.mu, rho_g=args.rho_g))
    for name in args.soil or ([] if soils else ["clay"]):
        path = Path(name)
        if path.suffix == ".toml" and path.is_file():
            with open(path, "rb") as fh:
                spec = tomllib.load(fh)
            spec.setdefault("name", path.stem)
            try:
                soils.append(Soil(**spec))
            except TypeError as exc:
                raise ValueError(f"soil file {path}: {exc}") from None
        else:
            soils.append(get_soil(name))
    return soils


def _outputs(args) -> tuple[Path, Path, Path | None]:
    """The output paths, checked before any file is read (none may be an input)."""
    from seisliq._io import check_output
    from seisliq.records.reading import scan_paths

    files, _ = scan_paths(args.paths)
    inputs = [*files, *args.events, *args.inventory]
    out = check_output(args.output, "--output", inputs=inputs, create_folder=True)
    report = Path(args.report) if args.report else out.with_name(f"{out.stem}_report.csv")
    check_output(report, "--report", inputs=inputs, create_folder=True)
    components = None
    if args.components is not None:
        components = check_output(
            args.components, "--components", inputs=inputs, create_folder=True
        )
    names = {out.resolve(), report.resolve()} | ({components.resolve()} if components else set())
    if len(names) < 2 + (components is not None):
        raise ValueError("--output, --report and --components must be different files")
    if args.plots is not None:
        folder = Path(args.plots)
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"--plots {folder}: exists and is not a folder")
        check_output(folder / "gamma_distance.png", "--plots", create_folder=True)
    return out, report, components


def _run(args) -> int:
    from seisliq.records import Processing, UserUnits, process_records, write_csv

    soils = _soils(args)
    out, report, components = _outputs(args)
    processing = Processing(highpass_hz=args.highpass, lowpass_hz=args.lowpass)
    units = UserUnits(args.units, args.gain) if args.units else None
    result = process_records(
        args.paths,
        soils[0],
        catalogs=args.events,
        inventories=args.inventory,
        user_units=units,
        processing=processing,
        full_response=args.full_response,
        frequency=args.frequency,
        layer_depth=args.layer_depth,
        progress=not args.no_progress,
        threshold=args.threshold,
        memory=args.memory,
    )
    write_csv(result.records, out)
    write_csv(result.report, report)
    if components is not None:
        write_csv(result.components, components)
    if args.plots:
        _plots(result.records, soils, Path(args.plots))
    n_problem = int((result.report["status"] != "metadata").sum())
    print(
        f"{result.files_in} file(s): {len(result.records)} record(s) in {out}; "
        f"{n_problem} problem(s) and {len(result.report) - n_problem} metadata file(s) "
        f"in {report}",
        file=sys.stdout,
    )
    return 0


def _plots(table, soils, folder: Path) -> None:
    from seisliq.plot import records as rplot

    folder.mkdir(parents=True, exist_ok=True)
    figures = {
        "gamma_distance.png": rplot.gamma_distance(table, soils),
        "frequency_distance.png": rplot.frequency_distance(table),
        "energy_magnitude_distance.png": rplot.energy_magnitude_distance(table, soils),
    }
    for name, fig in figures.items():
        rplot.save(fig, folder / name)
