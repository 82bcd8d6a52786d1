"""``auvcli plot LOG.mcap``: the time-series table and the figure set of one run, re-drawn from its log."""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import DpiOpt, ForceOpt, JsonOpt, app, emit_json, figure_options, note_file, out_folder_option

LogArg = typer.Argument(..., help="An auvcli MCAP log: simulate --out (FOLDER/run.mcap or FILE.mcap), follow's "
                                  "<law>.mcap, reproduce-paper's logs/*.mcap.", show_default=False)
PlotFormatOpt = typer.Option("png", "--format", help="Figure formats, comma-separated: png, svg, pdf (e.g. png,svg).")
OutOpt = out_folder_option("reports/plot")
AnimationOpt = typer.Option(None, "--animation", help="Also write track3d.gif (or .mp4, with ffmpeg): the 3-D "
                                                     "track, animated (a few seconds more).")
ShowOpt = typer.Option(False, "--plot", help="Also show the figures in windows when a display exists (else one "
                                             "note; the files are written either way).")


@app.command("plot")
def plot_cmd(
    log: Path = LogArg,
    out: Path = OutOpt,
    formats: str = PlotFormatOpt,
    dpi: float = DpiOpt,
    show: bool = ShowOpt,
    animation: str = AnimationOpt,
    force: bool = ForceOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Write LOG's time series as <name>.csv (units in the column names; sigma is in the sliding surface's
    units, sat and leg are dimensionless) and its figures (positions, attitude, velocities, actuators,
    references) to --out, as simulate --out FOLDER does for a new run."""
    fmts, dpi_v = figure_options(formats, dpi)
    from auvcli.errors import note
    from auvcli.logs.read import read_log
    from auvcli.output.folder import OutputDir
    from auvcli.output.paths import note_input
    from auvcli.report.run_figures import DPI, show_figures, write_run_plots

    anim = None
    if animation is not None:
        from auvcli.report.run_animation import check_animation, write_animation

        anim = check_animation(animation)
    run = read_log(log)  # a missing file or a file that is no auvcli log: one line, before anything is written
    if anim is not None and not run.has("x", "y", "z"):
        from auvcli.errors import UsageError

        raise UsageError(f"--animation: {log} has no positions (the linear yaw model); nothing to animate")
    note_input(log)  # the output never replaces the log (nor a folder holding it)
    with OutputDir(out, force=force, command="plot") as od:
        files = write_run_plots(od, run, log.stem, formats=fmts, dpi=DPI if dpi_v is None else dpi_v)
        if anim is not None:
            files.append(write_animation(od, run, "track3d", anim))
    note_file("log", log, f"a {run.kind} log")
    if show:
        reason = show_figures(run)
        if reason:
            note(reason)
    if json_out:
        emit_json({"log": str(log), "kind": run.kind, "out": str(out), "files": files})
        return
    typer.echo(f"{log}: {run.kind} log, {len(run.t)} samples over {run.t[-1]:g} s")
    typer.echo(f"wrote {out}/: {', '.join(files)}")
