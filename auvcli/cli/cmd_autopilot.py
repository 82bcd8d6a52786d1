"""``auvcli autopilot``: the coupled yaw + depth autopilot study (beyond the paper), report to --out."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import typer

import auvcli.cli.app as cli

OutOpt = cli.out_folder_option("reports/autopilot")


def _shipped(laws: str) -> tuple[str, ...]:
    """The shipped laws of ``--laws`` (those of ``[autopilot] switching``; ``all``: every one)."""
    from auvcli.config.sections.autopilot import AUTOPILOT_LAWS
    from auvcli.control.laws import check, expand

    return tuple(check(x, "--laws", AUTOPILOT_LAWS) for x in expand(laws, AUTOPILOT_LAWS))


@cli.app.command("autopilot")
def autopilot_cmd(
    config: Path = cli.ConfigOpt,
    vehicle: str | None = cli.VehicleOpt,
    out: Path = OutOpt,
    force: bool = cli.ForceOpt,
    json_out: bool = cli.JsonOpt,
    formats: str = cli.FormatOpt,
    dpi: float = cli.DpiOpt,
    self_contained: bool = cli.SelfContainedOpt,
    ideal_sensors: bool = typer.Option(False, "--ideal-sensors", help="Fly on the true state and current "
                                                                       "(default: the config's [sensors])."),
    laws: str = typer.Option(None, "--laws", help="Laws flown, comma list of tanh, sign, ismc, sta (both planes) "
                                                  "or all, and your own FILE.py:Name or module:Name (its plane; "
                                                  "tanh on the other); default: [autopilot] switching."),
) -> None:
    """Fly the [autopilot] manoeuvres with the yaw ([design]) and depth ([design.dive]) sliding-mode
    laws together on the 6-DOF model: combined steps, cross-coupling, currents, feasible speeds.

    Exit 1 when a check fails (the report is still written), 2 for a bad config, 3 when infeasible.
    """
    fmts, dpi_v = cli.figure_options(formats, dpi)
    dpi_kw = {} if dpi_v is None else {"dpi": dpi_v}
    from auvcli import guards
    from auvcli.autopilot.checks import study_checks
    from auvcli.autopilot.study import design_autopilot, feasible_speeds, run_study, variants_of
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.errors import CheckFailed
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report.autopilot import write
    from auvcli.report.names import cell

    cfg = cli.get_config(config, vehicle)
    from auvcli.config.sections.sensors import autopilot_with_sensors

    spec = autopilot_with_sensors(cfg, ideal_sensors)
    users: dict = {}
    if laws is not None:  # the runs' laws instead of [autopilot] switching
        from auvcli.control.user_laws import split_laws

        names, users = split_laws(laws, _shipped)
        spec = dataclasses.replace(spec, switching=tuple(names))
    else:  # [autopilot] switching may name your own laws
        from auvcli.control.user_laws import config_laws

        names, users = config_laws(spec.switching, getattr(cfg, "path", None), "autopilot.switching")
        spec = dataclasses.replace(spec, switching=names)
    cli.note_laws(users)  # the laws' files are inputs in use: checked by the --out check, named on success
    OutputDir(out, force=force, command="autopilot").precheck()  # refuse a bad --out before any work
    runs = len(spec.speeds) * len(spec.switching) * len(variants_of(spec)) + len(spec.feasibility_speeds)
    guards.check(guards.simulation_estimate(spec, runs, trace=True), cfg.section("limits"),
                 where=f"{cfg.display_path}: ",
                 lower="fewer speeds_mps / switching / study_currents_ned_mps, or a larger dt_s / shorter "
                       "duration_s in [autopilot]")
    params = cfg.vehicle.load()
    yaw_spec = design_spec(cfg, command="autopilot")
    spec = dataclasses.replace(spec, law_tuning=cfg.section("design").tuning)  # ismc / sta entries of switching

    def dive_at(u: float):
        return dive_design_spec(cfg, u)

    design = design_autopilot(params, spec.speeds, yaw_spec, dive_at)
    with OutputDir(out, force=force, command="autopilot") as od:
        study = run_study(params, design, spec, users=users)
        feas = feasible_speeds(params, spec.feasibility_speeds, yaw_spec, dive_at, spec)
        checks = study_checks(study)
        summ = write(od, study, feas, checks, cfg, formats=fmts, self_contained=self_contained, **dpi_kw)
    if json_out:
        cli.emit_json(json_safe(summ))
    else:
        mine = "".join(f"; {n}: your {u.plane} law in its runs" for n, u in users.items())
        typer.echo(f"{cfg.vehicle.title}: coupled autopilot ({design.dive.plane} depth law, [design] yaw law{mine}) at "
                   f"{', '.join(f'{u:g}' for u in design.speed)} m/s")
        w = max(6, *(len(f"{u:g}") for u in design.speed))  # 0.75001 is wider than "speed"
        lw = max(5, *(len(sw) for sw in spec.switching))  # a user's law's name is longer
        typer.echo(f"{'speed':>{w}} {'law':<{lw}} {'depth settle s':>14} {'depth err m':>12} {'heading settle s':>16} "
                   f"{'heading err deg':>15}")
        cols = (("depth_settling_time_s", 14, ".1f"), ("depth_error_final_m", 12, ".3g"),
                ("heading_settling_time_s", 16, ".1f"), ("heading_error_final_deg", 15, ".3g"))
        for u in design.speed:
            for sw in spec.switching:  # "-": never settled (as the follow table's unfinished run)
                typer.echo(f"{u:{w}g} {sw:<{lw}} " + " ".join(cell(study.value(u, sw, "combined", k), n, f)
                                                          for k, n, f in cols))
        zb, hb = spec.bands if spec.sensors is not None else (spec.depth_band, spec.heading_band)
        typer.echo(f"settling bands: depth {zb:.3g} m, heading {math.degrees(hb):.3g} deg"
                   + (" (configured + 3 x the sensors' bias std: the true error includes the navigation error)"
                      if spec.sensors is not None else " (true signals)"))
        typer.echo(f"feasible depth-design speeds ({feas.sensors} sensors): {feas.range_text()}")
        typer.echo(f"checks: {'all pass' if checks.all_passed else 'FAIL'}; wrote {out}/index.html")
    if not checks.all_passed:
        bad = checks.table[~checks.table["passed"]].iloc[0]
        raise CheckFailed(f"autopilot check failed: {bad['check']} at {bad['speed_mps']:g} m/s "
                          f"({bad['switching']}): {bad['value']:.3g}, target {bad['target']}")
