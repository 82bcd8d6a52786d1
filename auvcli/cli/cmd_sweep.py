"""``auvcli sweep``: trim, model, design and closed-loop behaviour across a grid of speeds."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import typer

import auvcli.cli.app as cli
from auvcli.config.sections.design import design_spec

SpeedsOpt = typer.Option(None, "--speeds", help="START:STOP[:STEP] (default step 0.1; STOP included when on the "
                                                 "grid: 0.5:2.0 ends at 2.0) or a comma list, m/s; "
                                                 "default: [sweep] speeds of the config.")
OutOpt = cli.out_folder_option("reports/sweep")
ConfigsOpt = typer.Option(None, "--config", help="Scenario config (TOML). Default: auvcli.toml in the current folder "
                                                  "if it exists, else the shipped paper config. Repeat it to sweep "
                                                  "several vehicles, each on its own scenario: each config names its "
                                                  "vehicle ([vehicle] model or file).")


@dataclasses.dataclass(frozen=True)
class _Options:
    """The command's options other than the vehicle, its folder and the output mode (one per vehicle)."""

    speeds: Any
    config: Any
    force: Any
    formats: Any
    dpi: Any
    self_contained: Any
    workers: Any
    scheduler: Any
    chunk_size: Any
    timeout_s: Any


@cli.app.command("sweep")
def sweep_cmd(
    speeds: str = SpeedsOpt,
    config: list[Path] | None = ConfigsOpt,
    vehicle: str | None = cli.VehicleOpt,
    out: Path = OutOpt,
    json_out: bool = cli.JsonOpt,
    force: bool = cli.ForceOpt,
    formats: str = cli.FormatOpt,
    dpi: float = cli.DpiOpt,
    self_contained: bool = cli.SelfContainedOpt,
    workers: int = typer.Option(None, "--workers", help="Fly the speeds on a local Dask cluster of N worker "
                                                        "processes (needs auvcli[dask]; same outputs)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Fly the speeds on the Dask cluster at ADDRESS, e.g. "
                                                            "tcp://host:8786 (needs auvcli[dask])."),
    chunk_size: int = typer.Option(None, "--chunk-size", help="Speeds per chunk of work (default: all in one "
                                                              "in-process, 8 chunks on Dask; same outputs)."),
    timeout_s: float = typer.Option(10.0, "--timeout-s", help="Seconds to wait for the Dask scheduler and a "
                                                              "first worker."),
) -> None:
    """Sweep the operating envelope: one row per speed in sweep.csv, plots and index.html.
    --vehicle A,B sweeps each vehicle into --out/A, --out/B on the config; --config A.toml --config B.toml each
    vehicle on its own config; both print the feasible speed ranges and write --out/index.html with them side
    by side."""
    from auvcli.cli.per_vehicle import check_distinct, folder_name, run_each, vehicle_list

    configs = list(config or [])
    opts = _Options(speeds=speeds, config=configs[0] if configs else None, force=force, formats=formats, dpi=dpi,
                    self_contained=self_contained,
                    workers=workers, scheduler=scheduler, chunk_size=chunk_size, timeout_s=timeout_s)
    if len(configs) > 1:
        items = [(folder, lambda o, c=c, f=folder: _sweep_one(vehicle=None, out=o, json_out=json_out, emit=not json_out,
                                                    opts=dataclasses.replace(opts, config=c),
                                                    folder_shown=out / f))
                 for folder, c in _per_vehicle_configs(configs, vehicle)]
    else:
        names = vehicle_list(vehicle)
        if len(names) == 1:
            _sweep_one(vehicle=vehicle, out=out, json_out=json_out, emit=True, opts=opts)
            return
        check_distinct([(v, cli.get_config(configs[0] if configs else None, v).vehicle.file) for v in names])
        items = [(folder_name(v), lambda o, v=v: _sweep_one(vehicle=v, out=o, json_out=json_out, emit=not json_out,
                                                            opts=opts, folder_shown=out / folder_name(v)))
                 for v in names]
    fmts, dpi_v = cli.figure_options(formats, dpi)
    from auvcli.report import vehicles_report as VR

    done = run_each(items, out, force=force, command="sweep", option="--config" if len(configs) > 1 else "--vehicle",
                    page=lambda od, vs: VR.write(od, "sweep", vs, formats=fmts, self_contained=self_contained,
                                                 **({} if dpi_v is None else {"dpi": dpi_v})))
    _side_by_side(done, json_out, out)


def _per_vehicle_configs(configs: list[Path], vehicle: str | None) -> list[tuple[str, Path]]:
    """``--config A --config B``: (report folder = the vehicle's registered name, config) per config, checked
    before any work: each config names its vehicle, each vehicle once, no ``--vehicle``."""
    from auvcli.errors import UsageError

    if vehicle is not None:
        raise UsageError("--vehicle: not allowed with two or more --config: each config names its vehicle "
                         "([vehicle] model or file)")
    from auvcli.cli.per_vehicle import check_distinct

    models = []
    for c in configs:
        cfg = cli.get_config(c)
        table = cfg.raw.get("vehicle") or {}
        if "model" not in table and "file" not in table:
            raise UsageError(f"--config: {cfg.display_path} names no vehicle: with two or more --config each config "
                             'names its vehicle in [vehicle] (model = "remus100", or file = "vehicles/...toml")')
        models.append((str(cfg.display_path), cfg.vehicle))
    check_distinct([(shown, v.file) for shown, v in models], "--config")
    names = [v.model for _, v in models]  # the folder: the model's name, or its file's stem where two share a model
    folders = [v.model if names.count(v.model) == 1 else v.file.stem for _, v in models]
    if len(set(folders)) != len(folders):
        raise UsageError("--config: the configs' vehicle files of one model need distinct file names (each names "
                         "its report folder): " + ", ".join(str(v.file.name) for _, v in models))
    return list(zip(folders, configs, strict=True))


def _side_by_side(done: list, json_out: bool, out: Path) -> None:
    """The feasible speed range of every vehicle side by side (stdout), or the JSON of every vehicle."""
    from auvcli.cli.per_vehicle import table
    from auvcli.output.serialize import json_safe
    from auvcli.report import vehicles_report as VR

    rows = VR.rows("sweep", done)
    if json_out:
        cli.emit_json(json_safe({"vehicles": {v.folder: v.result.summary() for v in done}, "side_by_side": rows,
                                 "vehicle": [v.model for v in done], "index_html": str(out / "index.html")}))
        return
    typer.echo("vehicles side by side: feasible speed range on the grid")
    for line in table(rows, (("vehicle", "vehicle", ""), *((k, h, f) for k, h, _, f in VR.COLUMNS["sweep"]))):
        typer.echo(line)
    typer.echo(f"wrote {out}/index.html (the vehicles side by side), the feasible-speeds figure, side_by_side.csv")


def _sweep_one(*, vehicle, out, json_out, emit, opts: _Options, folder_shown: Path | None = None) -> tuple:
    """One vehicle's ``sweep`` (the single-vehicle command): ``(vehicle section, SweepResult, config shown)``;
    prints when ``emit`` (naming its folder ``folder_shown``, default ``out``)."""
    (speeds, config, force, formats, dpi,
     self_contained, workers, scheduler, chunk_size, timeout_s) = dataclasses.astuple(opts)
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.distributed import Executor, check_executor
    from auvcli.errors import UsageError
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report.names import cell, count
    from auvcli.speedgrid import format_speed, parse_speed_grid
    from auvcli.vehicle.models import compile_model

    fmts, dpi_v = cli.figure_options(formats, dpi)
    if chunk_size is not None and not 1 <= chunk_size <= 100_000:
        raise UsageError(f"--chunk-size: value {chunk_size} not allowed: must be 1 .. 100000")
    check_executor(workers, scheduler, timeout_s)
    grid = parse_speed_grid(speeds) if speeds is not None else None
    cfg = cli.get_config(config, vehicle)
    OutputDir(out, force=force, command="sweep").precheck()  # refuse a bad --out before any work
    sec = cfg.section("sweep")
    name, file = "--speeds", None
    if grid is None:
        name, file = "sweep.speeds", str(cfg.path)
        grid = parse_speed_grid(sec.speeds, name=name, file=file)
    from auvcli import guards

    est = guards.with_report(guards.simulation_estimate(cfg.section("simulation"), 2 * len(grid)),
                             rows=2 * len(grid), figures=6, formats=fmts, dpi=dpi_v)
    guards.check(est, cfg.section("limits"), where=f"{cfg.display_path}: ",
                 lower="fewer --speeds, fewer --format / a lower --dpi, or a larger dt_s / shorter "
                       "duration_s in [simulation]")
    params = cfg.vehicle.load()
    model = compile_model(params)
    design = design_spec(cfg, command="sweep")
    from auvcli.sweep.outputs import write_report, write_tables
    from auvcli.sweep.run import STAGES, run_sweep
    from auvcli.sweep.schedule import schedule_skip_reason
    from auvcli.sweep.validate import check_sweep

    cfile = None if cfg.path is None else str(cfg.path)
    sched_trim = check_sweep(design, sec.schedule, grid, params, model, name=name, file=file,
                             config_file=cfile)  # before any work or output folder
    steps = (*STAGES, "schedule", "report")
    console = Console(stderr=True)
    # Only on a terminal: a redirected stderr gets no bar (and no stray newline before an
    # error line); transient, so the bar is gone before any error message is printed.
    progress = Progress(TextColumn("[bold]sweep[/] {task.description:<10}"), BarColumn(),
                        TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                        console=console, transient=True, disable=not console.is_terminal)
    with OutputDir(out, force=force, command="sweep") as od, progress:
        task = progress.add_task("trim", total=len(steps))

        def stage_done(name: str) -> None:
            i = steps.index(name)
            progress.update(task, completed=i + 1, description=steps[min(i + 1, len(steps) - 1)])

        result = run_sweep(params, grid, design, cfg.section("simulation"), sec, model=model, on_stage=stage_done,
                           executor=Executor(chunk_size, workers, scheduler, timeout_s=timeout_s),
                           dive=lambda u: dive_design_spec(cfg, u))
        dpi_kw = {} if dpi_v is None else {"dpi": dpi_v}
        sched = write_tables(od, cfg, result, params=params, model=model, schedule_trim=sched_trim)
        stage_done("schedule")
        write_report(od, cfg, result, sched, params=params, formats=fmts, self_contained=self_contained, **dpi_kw)
        stage_done("report")
    df = result.to_pandas()
    skip = schedule_skip_reason(result) if sched is None else ""
    if json_out or not emit:
        if not emit:
            return cfg.vehicle, result, str(cfg.display_path)
        cli.emit_json(json_safe({**result.summary(), "out": str(out),
                                 "schedule": {"skipped": skip} if sched is None else sched.summary(),
                                 "rows": df.to_dict(orient="records")}))
        return cfg.vehicle, result, str(cfg.display_path)
    typer.echo(f"{cfg.vehicle.title}: sweep over {count(len(result), 'speed')} "
               f"({format_speed(result.speed.min())} .. "
               f"{format_speed(result.speed.max())} m/s), "
               f"{int(result.feasible.sum())} feasible; manoeuvre: the config's [simulation] section")
    # gains of u = -K x in rad per state unit: K_v rad per m/s, K_r rad per rad/s; the switching gain in rad
    typer.echo(f"{'u0 m/s':>7} {'rpm':>6} {'K_v s/m':>9} {'K_r s':>9} {'gain rad':>8} {'settle s':>8}  "
               "feasible / reason")
    for r in df.itertuples(index=False):
        st = "-" if not math.isfinite(r.settling_time_s) else f"{r.settling_time_s:.1f}"
        flag = "yes" if r.feasible else f"NO: {r.reason}"
        typer.echo(f"{format_speed(r.speed_mps):>7} {cell(r.propeller_rpm, 6, '.0f')} {cell(r.K_v, 9, '.4f')} "
                   f"{cell(r.K_r, 9, '.4f')} {cell(r.switching_gain, 8, '.4f')} {st:>8}  {flag}")
    typer.echo(sched.text() if sched is not None else skip)
    shown = folder_shown or out
    typer.echo(f"wrote {shown}/sweep.csv, {shown}/index.html and the figures")
    return cfg.vehicle, result, str(cfg.display_path)
