"""``auvcli montecarlo``: robustness of the nominal design over random vehicles and environments."""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import typer

from auvcli.cli.app import (
    ConfigOpt,
    DpiOpt,
    ForceOpt,
    FormatOpt,
    JsonOpt,
    SelfContainedOpt,
    VehicleOpt,
    app,
    check_choice,
    check_speed,
    emit_json,
    figure_options,
    get_config,
    out_folder_option,
)
from auvcli.config.sections.design import design_spec
from auvcli.errors import UsageError
from auvcli.montecarlo.spec import MAX_SAMPLES, check_mode, check_overrides  # noqa: F401

OutOpt = out_folder_option("reports/montecarlo")


@app.command("montecarlo")
def montecarlo_cmd(
    ctx: typer.Context,
    samples: int = typer.Option(None, "--samples", help="Number of random samples (default: [montecarlo] samples)."),
    seed: int = typer.Option(None, "--seed", help="Random seed (default: [montecarlo] seed)."),
    speed: float = typer.Option(None, "--speed", help="Design and trim speed, m/s (default: [montecarlo] speed_mps)."),
    switching: str = typer.Option(None, "--switching", help="--autopilot yaw: the law whose worst samples worst.csv "
                                  "lists, tanh or sign (default: the config's)."),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    out: Path = OutOpt,
    force: bool = ForceOpt,
    threads: int = typer.Option(1, "--threads", help="Threads of the compiled kernel (1 is fastest on a busy "
                                                     "machine; the numbers do not depend on it)."),
    workers: int = typer.Option(None, "--workers", help="Run on a local Dask cluster of N worker processes "
                                                        "(needs auvcli[dask]; the numbers do not depend on it)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Run on the Dask cluster at ADDRESS, e.g. "
                                                            "tcp://host:8786 (needs auvcli[dask])."),
    chunk_size: int = typer.Option(None, "--chunk-size", help="Samples per chunk of work (default 1024; the "
                                                              "numbers do not depend on it)."),
    timeout_s: float = typer.Option(10.0, "--timeout-s", help="Seconds to wait for the Dask scheduler and a "
                                                              "first worker."),
    json_out: bool = JsonOpt,
    autopilot: str = typer.Option("yaw", "--autopilot", help="yaw (the yaw law alone, [simulation] manoeuvre) | "
                                  "coupled (yaw + depth laws together, [autopilot] manoeuvre)."),
    formats: str = FormatOpt,
    dpi: float = DpiOpt,
    self_contained: bool = SelfContainedOpt,
    ideal_sensors: bool = typer.Option(False, "--ideal-sensors", help="--autopilot coupled only: fly on the true "
                                                                       "state and current (default: [sensors])."),
    laws: str = typer.Option(None, "--laws", help="Your own laws, FILE.py:Name or module:Name (comma list), flown "
                                                  "after the shipped ones on the same samples (yaw: yaw-plane "
                                                  "laws; coupled: its plane, tanh on the other)."),
) -> None:
    """Draw random vehicles (derivatives, mass, inertia), currents and initial heading errors; fly the
    [simulation] manoeuvre with sign, tanh and a linear baseline (then your own yaw laws of --laws); write
    the report to --out.

    With --autopilot coupled: fly the [autopilot] combined manoeuvre with the yaw and depth laws
    together (the laws of [autopilot] switching: sign, tanh, ismc, sta) on the [sensors] (the true
    signals with --ideal-sensors), heading and depth success, both channels' chattering metrics."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from auvcli.distributed import Executor, check_executor
    from auvcli.montecarlo.chunks import MAX_CHUNK_SIZE, run_montecarlo_chunked
    from auvcli.montecarlo.run import LAWS
    from auvcli.montecarlo.stream import ResultsTable, reduce_streamed
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report.montecarlo_report import write

    fmts, dpi_v = figure_options(formats, dpi)
    cfg = get_config(config, vehicle)
    OutputDir(out, force=force, command="montecarlo").precheck()  # refuse a bad --out before any work
    spec = cfg.section("montecarlo")
    changes = check_overrides(samples=samples, seed=seed, name="--")
    if speed is not None:
        changes["speed"] = check_speed(speed)
    if switching is not None:
        changes["switching"] = check_choice(switching, "--switching", ("tanh", "sign"))
    spec = dataclasses.replace(spec, **changes)
    if chunk_size is not None and not 1 <= chunk_size <= MAX_CHUNK_SIZE:
        raise UsageError(f"--chunk-size: value {chunk_size} not allowed: must be 1 .. {MAX_CHUNK_SIZE}")
    check_executor(workers, scheduler, timeout_s)
    check_choice(autopilot, "--autopilot", ("yaw", "coupled"))
    check_mode(autopilot, switching=switching, ideal_sensors=ideal_sensors, name="--")
    _yaw_only_options(ctx, autopilot)
    from auvcli.vehicle.plant import numba_threads

    with numba_threads(threads):  # --threads checked before any work (not inside the first chunk)
        pass
    users = _user_laws(laws, autopilot)
    if autopilot == "yaw":  # (coupled: after the config's own laws are added)
        from auvcli.cli.app import note_laws

        note_laws(users)  # the laws' files are inputs in use, named on success
    from auvcli import guards

    if autopilot == "coupled":
        guards.check(guards.simulation_estimate(cfg.section("autopilot"), 2 * spec.samples),
                     cfg.section("limits"), where=f"{cfg.display_path}: ",
                     lower="fewer --samples, or a larger dt_s / shorter duration_s in [autopilot]")
        _coupled(cfg, spec, out, force, json_out, Executor(chunk_size, workers, scheduler, timeout_s=timeout_s),
                 ideal_sensors, users, threads)
        return
    runs = (len(LAWS) + len(users)) * spec.samples
    est = guards.with_report(guards.simulation_estimate(cfg.section("simulation"), runs),
                             rows=runs, figures=2, formats=fmts, dpi=dpi_v)
    limits = cfg.section("limits")  # the hint names what lowers the estimate past its limit (results.csv: rows
    guards.check(est, limits, where=f"{cfg.display_path}: ",  # of ~1.7 kB per sample and law, whatever dt_s)
                 lower="fewer --samples" + (", fewer --format / a lower --dpi" if guards.figures_matter(est) else "")
                       + (", or a larger dt_s / shorter duration_s in [simulation]" if est.steps > limits.max_steps
                          else ""))

    console = Console(stderr=True)
    progress = Progress(TextColumn("[bold]montecarlo[/] {task.description:<9}"), BarColumn(),
                        TextColumn("{task.completed}/{task.total} runs"), TimeElapsedColumn(),
                        console=console, transient=True, disable=not console.is_terminal)
    with OutputDir(out, force=force, command="montecarlo") as od, progress:
        task = progress.add_task("design", total=runs)

        def on_progress(stage: str, done: int, total: int) -> None:
            progress.update(task, completed=done, total=total, description=stage)

        # results.csv written chunk by chunk as the chunks come; only the summary's columns are kept
        table = ResultsTable(od.file("results.csv"))
        result = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg, command="montecarlo"), spec,
                                        cfg.section("simulation"),
                                        on_progress=on_progress, threads=threads,
                                        executor=Executor(chunk_size, workers, scheduler, timeout_s=timeout_s),
                                        reduce=functools.partial(reduce_streamed, table=table), users=users)
        summary = result.summary()
        progress.update(task, description="report")
        write(od, result, summary, cfg, formats=fmts, self_contained=self_contained, results_written=True,
              **({} if dpi_v is None else {"dpi": dpi_v}))
    if json_out:
        emit_json(json_safe(summary))
        return
    _print_yaw(result, summary, spec, out, cfg.vehicle.title)


def _print_yaw(result, summary: dict, spec, out: Path, vehicle: str) -> None:
    """The yaw Monte Carlo's text summary: success and median metrics per law."""
    from auvcli.report import names as N

    laws = ", ".join(summary["laws"])
    typer.echo(f"{vehicle}: Monte Carlo: {len(result)} samples at {spec.speed:g} m/s, seed {spec.seed}; "
               f"laws {laws} on the "
               f"same samples, designed on the nominal model; worst.csv lists the worst samples of "
               f"{spec.switching} (--switching)")
    typer.echo(f"success: |final heading error| <= {math.degrees(spec.heading_tolerance):g} deg and saturated "
               f"< {100 * spec.max_saturation_fraction:g} % of the run")
    cols = (("settling_time_s", "settling", "settling_time", ".1f"),
            ("overshoot_deg", "overshoot", "overshoot", ".3g"),
            ("rudder_total_variation_rad", "rudder TV", "rudder_tv", ".3g"),
            ("control_energy", "energy", "control_energy", ".3g"))
    lw = max(8, *(len(law) + 1 for law in summary["laws"]))  # a user's law's name is longer
    typer.echo(f"{'law':<{lw}} {'success':>8} " + " ".join(f"{h:>10}" for _, h, _, _ in cols))
    for law in summary["laws"]:
        s = summary["laws"][law]
        m = s["metrics"]
        typer.echo(f"{law:<{lw}} {100 * s['success_rate']:7.1f}% "
                   + " ".join(f"{_med(m, k, f):>10}" for k, _, _, f in cols))
    typer.echo("medians over the samples; " + ", ".join(f"{h} = {N.text(q)}" for _, h, q, _ in cols))
    typer.echo(f"wrote {out}/index.html (it links every file of the folder: results.csv, worst.csv, the figures)")


def _med(m: dict, key: str, fmt: str) -> str:
    v = m[key]["median"]
    return "-" if v is None else format(v, fmt)


def _yaw_only_options(ctx: typer.Context, autopilot: str) -> None:
    """Refuse --format, --dpi and --self-contained given with --autopilot coupled: its report has no
    figures, so they would be ignored silently (one line, exit 2)."""
    if autopilot != "coupled":
        return
    given_by_user = {"COMMANDLINE", "ENVIRONMENT", "PROMPT"}  # ParameterSource names other than the defaults
    given = [opt for name, opt in (("formats", "--format"), ("dpi", "--dpi"), ("self_contained", "--self-contained"))
             if getattr(ctx.get_parameter_source(name), "name", None) in given_by_user]
    if given:
        raise UsageError(f"{', '.join(given)}: not allowed with --autopilot coupled (its report is index.html, "
                         "results.csv and summary.json, without figures); "
                         f"drop {'it' if len(given) == 1 else 'them'}")


def _user_laws(laws: str | None, autopilot: str) -> dict:
    """The users' laws of ``--laws`` (Name -> UserLaw); the yaw Monte Carlo refuses a depth-plane one."""
    from auvcli.montecarlo.users import montecarlo_users

    return montecarlo_users(laws, autopilot)


def _coupled(cfg, spec, out: Path, force: bool, json_out: bool, executor, ideal_sensors: bool = False,
             users: dict | None = None, threads: int = 1) -> None:
    """``--autopilot coupled``: the coupled-autopilot Monte Carlo (results.csv, summary.json, index.html)."""
    from auvcli.autopilot.montecarlo import run_coupled_montecarlo, with_user_laws
    from auvcli.cli.app import note_laws
    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.config.sections.sensors import autopilot_with_sensors
    from auvcli.montecarlo.stream import ResultsTable, reduce_streamed
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report import layout as L
    from auvcli.report.autopilot_html import montecarlo_page
    from auvcli.report.names import vehicle_fields

    man = dataclasses.replace(autopilot_with_sensors(cfg, ideal_sensors),
                              law_tuning=cfg.section("design").tuning)  # ismc / sta
    man, users = with_user_laws(man, getattr(cfg, "path", None), users)  # your own laws: the config's, --laws
    note_laws(users)  # before the folder: the laws' files are inputs in use, named on success
    with OutputDir(out, force=force, command="montecarlo") as od:
        table = ResultsTable(od.file("results.csv"))  # written chunk by chunk as the chunks come
        result = run_coupled_montecarlo(cfg.vehicle.load(), design_spec(cfg, command="montecarlo"),
                                        lambda u: dive_design_spec(cfg, u),
                                        spec, man, executor=executor, users=users, threads=threads,
                                        reduce=functools.partial(reduce_streamed, table=table))
        summary = {**result.summary(), **vehicle_fields(cfg)}
        od.write_json("summary.json", json_safe(summary))
        od.write_provenance(cfg, seed=result.samples.seed, extra={"autopilot": "coupled", "loop": summary["loop"]})
        od.write_text("index.html", montecarlo_page(result, files=L.folder_files(od.tmp), out=od.path,
                                                      vehicle=cfg.vehicle.title))
    if json_out:
        emit_json(json_safe(summary))
        return
    typer.echo(f"{cfg.vehicle.title}: Monte Carlo (coupled autopilot): {len(result)} samples at {spec.speed:g} m/s, "
               f"seed {spec.seed}")
    lw = max(6, *(len(law) for law in summary["laws"]))  # a user's law's name is longer
    typer.echo(f"{'law':<{lw}} {'heading ok':>10} {'depth ok':>9} {'both':>7} {'rud TV rad':>10} {'stn TV rad':>10}")
    for law in summary["laws"]:
        s = summary["laws"][law]
        m = s["median"]
        typer.echo(f"{law:<{lw}} {100 * s['heading_success_rate']:9.1f}% {100 * s['depth_success_rate']:8.1f}% "
                   f"{100 * s['success_rate']:6.1f}% {m['heading_rudder_total_variation_rad'] or 0:10.3g} "
                   f"{m['stern_plane_total_variation_rad'] or 0:10.3g}")
    typer.echo(f"wrote {out}/index.html, results.csv, summary.json")
