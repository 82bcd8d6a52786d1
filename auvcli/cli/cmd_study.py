"""``auvcli study``: a grid or random search over design inputs, with its Pareto front."""

from __future__ import annotations

import math
from pathlib import Path

import typer

import auvcli.cli.app as cli
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.study import study_section
from auvcli.errors import ConfigError, UsageError

OutOpt = cli.out_folder_option("reports/study")
MAX_CHUNK_SIZE = 100_000


@cli.app.command("study")
def study_cmd(
    config: Path = cli.ConfigOpt,
    vehicle: str | None = cli.VehicleOpt,
    out: Path = OutOpt,
    force: bool = cli.ForceOpt,
    workers: int = typer.Option(None, "--workers", help="Run on a local Dask cluster of N worker processes "
                                                        "(needs auvcli[dask]; the outputs do not depend on it)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Run on the Dask cluster at ADDRESS, e.g. "
                                                            "tcp://host:8786 (needs auvcli[dask])."),
    chunk_size: int = typer.Option(None, "--chunk-size", help="Design points per chunk of work (default 16; the "
                                                              "outputs do not depend on it)."),
    timeout_s: float = typer.Option(10.0, "--timeout-s", help="Seconds to wait for the Dask scheduler and a "
                                                              "first worker."),
    json_out: bool = cli.JsonOpt,
    formats: str = cli.FormatOpt,
    dpi: float = cli.DpiOpt,
    self_contained: bool = cli.SelfContainedOpt,
) -> None:
    """Design and fly every point of the [study] grid or random search (poles, eta, phi, speed); write
    study.csv, pareto.csv (settling time vs rudder total variation vs Monte Carlo success), study.json,
    pareto.png and index.html to --out."""
    fmts, dpi_v = cli.figure_options(formats, dpi)
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from auvcli.distributed import Executor, check_executor
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report.study_report import write
    from auvcli.study.run import run_study

    if chunk_size is not None and not 1 <= chunk_size <= MAX_CHUNK_SIZE:
        raise UsageError(f"--chunk-size: value {chunk_size} not allowed: must be 1 .. {MAX_CHUNK_SIZE}")
    check_executor(workers, scheduler, timeout_s)
    cfg = cli.get_config(config, vehicle)
    cfile = None if cfg.path is None else str(cfg.path)
    study = study_section(cfg)  # refused without a [study] (the paper config: a one-point study)
    OutputDir(out, force=force, command="study").precheck()  # refuse a bad --out before any work
    design = design_spec(cfg)
    if design.model.not_sweepable:
        raise ConfigError(cfile, "design.model", f"value {design.model.name!r} cannot be used by a study: "
                                                 f"{design.model.not_sweepable}; use numeric or analytic")
    from auvcli import guards

    guards.check(guards.simulation_estimate(cfg.section("simulation"), study.n_points * (1 + study.mc_samples)),
                 cfg.section("limits"), where=f"{cfg.display_path}: ",
                 lower="fewer points or mc_samples in [study], or a larger dt_s / shorter duration_s in [simulation]")
    console = Console(stderr=True)
    # Only on a terminal; transient, so the bar is gone before any error line.
    progress = Progress(TextColumn("[bold]study[/]"), BarColumn(), TextColumn("{task.completed}/{task.total} points"),
                        TimeElapsedColumn(), console=console, transient=True, disable=not console.is_terminal)
    with OutputDir(out, force=force, command="study") as od, progress:
        task = progress.add_task("study", total=study.n_points)
        result = run_study(cfg.vehicle.load(), study, design, cfg.section("simulation"), cfg.section("montecarlo"),
                           executor=Executor(chunk_size, workers, scheduler, timeout_s=timeout_s),
                           on_progress=lambda done, total: progress.update(task, completed=done, total=total),
                           law=cfg.section("design").law, tuning=cfg.section("design").tuning)
        summary = result.summary()
        write(od, result, summary, cfg, formats=fmts, self_contained=self_contained,
              **({} if dpi_v is None else {"dpi": dpi_v}))
    if json_out:
        cli.emit_json(json_safe({**summary, "out": str(out), "front": result.front().to_dict(orient="records")}))
        return
    from auvcli.report.names import count

    typer.echo(f"{cfg.vehicle.title}: design study ({study.mode}): {count(len(result), 'point')}, "
               f"{summary['n_feasible']} feasible "
               f"(designed, flown and settled), {summary['n_front']} on the Pareto front; Monte Carlo "
               f"{count(study.mc_samples, 'sample')} per point")
    typer.echo(f"{'point':>5} {'poles 1/s':>16} {'eta':>7} {'phi':>6} {'u0 m/s':>6} {'settle s':>8} "
               f"{'rud TV rad':>10} {'MC ok':>6}")
    for r in result.front().itertuples(index=False):
        mc = "-" if not math.isfinite(r.mc_success_rate) else f"{100 * r.mc_success_rate:.0f}%"
        typer.echo(f"{r.point:>5} {f'{r.pole2:.3g}, {r.pole3:.3g}':>16} {r.eta:7.3g} {r.phi:6.3g} "
                   f"{r.speed_mps:6.3g} {r.settling_time_s:8.1f} {r.rudder_total_variation_rad:10.3g} {mc:>6}")
    typer.echo(f"wrote {out}/study.csv, pareto.csv, study.json, pareto.png and index.html")
