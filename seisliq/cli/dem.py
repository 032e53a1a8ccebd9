"""``seisliq dem``: prepare, run and show 2D DEM scenes (paper section 5)."""

from __future__ import annotations

import argparse
import sys

from ._dem_args import budgeted, memory_option


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "dem",
        help="2D DEM of a shaken, partly immersed granular bed with an intruder (section 5)",
        description="Run the DEM scenes of the paper's section 5 (dem/*.toml).",
    )
    sub = p.add_subparsers(dest="dem_command", metavar="ACTION")

    run = sub.add_parser("run", help="prepare (or reuse) a settled state and shake it")
    run.add_argument("scene", help="scene TOML file, e.g. dem/saturated.toml")
    run.add_argument("-o", "--output", required=True, help="netCDF output (time series)")
    run.add_argument("--summary", help="JSON summary output")
    run.add_argument("--gamma", type=float, help="override shaking.gamma (Γ = Aω²/g)")
    run.add_argument("--freq", type=float, help="override shaking.frequency [Hz]")
    run.add_argument("--duration", type=float, help="override shaking.duration [s]")
    run.add_argument(
        "--state",
        help="settled-state .npz: reused when it is this scene's, written when absent "
        "(any other file there is an error, never overwritten)",
    )
    run.add_argument("--threads", type=int, help="override numerics.threads")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    memory_option(run)
    run.set_defaults(handler=budgeted(_run))

    prep = sub.add_parser("prepare", help="deposit and settle a scene, save the settled state")
    prep.add_argument("scene")
    prep.add_argument(
        "-o", "--output", required=True, help="settled-state .npz (absent, or this scene's)"
    )
    memory_option(prep)
    prep.set_defaults(handler=budgeted(_prepare))

    show = sub.add_parser("show", help="plot Σ2(t) and a Fig-3-style velocity snapshot")
    show.add_argument("result", help="netCDF written by 'seisliq dem run'")
    show.add_argument("-o", "--output", help="PNG (default: RESULT with .png)")
    show.add_argument("--snapshot", type=int, default=-1, help="snapshot index (default last)")
    show.set_defaults(handler=_show)

    from . import dem_phase  # sweep / phase / onset / calibrate (issue 4)

    dem_phase.register(sub)
    p.set_defaults(handler=lambda args: (p.print_help(), 0)[1])


def _load(args):
    from seisliq.dem.scene import load_scene

    scene = load_scene(args.scene)
    shaking = {}
    for key, name in (("gamma", "gamma"), ("freq", "frequency"), ("duration", "duration")):
        value = getattr(args, key, None)
        if value is not None:
            shaking[name] = value
    changes = {"shaking": shaking} if shaking else {}
    if getattr(args, "threads", None) is not None:  # --threads 0 is refused, not ignored
        changes["numerics"] = {"threads": args.threads}
    return scene.replace(**changes) if changes else scene


def _log(msg: str) -> None:
    print(msg, file=sys.stderr)


def _check_outputs(args: argparse.Namespace, *outputs: tuple[str, str]) -> None:
    """The output paths can be written and are neither the scene file nor the state file:
    checked before any work (a finished simulation is never lost to a bad path)."""
    from pathlib import Path

    from seisliq.dem.output import check_output_path

    inputs = {Path(args.scene).resolve(): "the scene file"}
    if getattr(args, "state", None):
        inputs[Path(args.state).resolve()] = "the --state file"
    for path, what in outputs:
        if path is None:
            continue
        check_output_path(path, what)
        clash = inputs.get(Path(path).resolve())
        if clash:
            raise ValueError(f"{what}: {path} is {clash}; give another output path")


def _run(args: argparse.Namespace) -> int:
    from seisliq.dem.engine import DEMGuardError
    from seisliq.dem.observe import run, summarize
    from seisliq.dem.output import write_json, write_netcdf
    from seisliq.dem.prepare import check_state_path, prepare

    scene = _load(args)
    _check_outputs(args, (args.output, "-o/--output"), (args.summary, "--summary"))
    if args.state:
        check_state_path(args.state, scene, "--state")
    try:
        engine = prepare(scene, cache=args.state, log=_log)
        ds = run(scene, engine, progress=not args.no_progress)
    except DEMGuardError as exc:
        print(f"seisliq dem: run stopped by the guard: {exc}", file=sys.stderr)
        return 3
    write_netcdf(ds, args.output)
    summary = summarize(ds, scene)
    if args.summary:
        write_json(summary, args.summary)
    fluid = ""
    why = f" ({summary['regime_reason']})" if summary.get("regime_reason") else ""
    if "fluid_grain_ratio" in summary:
        fluid = (
            f", water/grain velocity ratio = {summary['fluid_grain_ratio']:.3g} "
            f"(f/f_c = {scene.shaking.frequency / summary['f_c']:.3g})"
        )
    _log(
        f"{scene.name}: Γ = {scene.shaking.gamma:g}, f = {scene.shaking.frequency:g} Hz: "
        f"Σ2_final = {summary['sigma2_final']}, regime = {summary['regime']}{why}{fluid}, "
        f"{summary['particle_steps_per_s']:.3g} particle-steps/s"
    )
    return 0


def _prepare(args: argparse.Namespace) -> int:
    from seisliq.dem.engine import DEMGuardError
    from seisliq.dem.prepare import check_state_path, prepare, save_state

    scene = _load(args)
    _check_outputs(args, (args.output, "-o/--output"))
    check_state_path(args.output, scene, "-o/--output")
    try:
        engine = prepare(scene, log=_log)
    except DEMGuardError as exc:
        print(f"seisliq dem: preparation stopped by the guard: {exc}", file=sys.stderr)
        return 3
    save_state(engine, scene, args.output)
    _log(f"settled state written to {args.output}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from pathlib import Path

    import xarray as xr

    from seisliq._io import atomic_write
    from seisliq.dem.output import check_output_path
    from seisliq.plot.dem import plot_run, snapshot_index

    path = Path(args.result)
    if not path.is_file():
        raise ValueError(f"result file not found: {path}")
    out = Path(args.output) if args.output else path.with_suffix(".png")
    check_output_path(out, "-o/--output")
    if out.resolve() == path.resolve():
        raise ValueError(f"-o/--output: {out} is the result file; give another output path")
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    snapshot_index(ds, args.snapshot, "--snapshot")
    fig = plot_run(ds, snapshot=args.snapshot)

    atomic_write(out, lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    _log(f"figure written to {out}")
    return 0
