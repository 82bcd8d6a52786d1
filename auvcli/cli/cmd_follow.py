"""``auvcli follow``: fly a 3-D waypoint mission with LOS/ALOS guidance, SMC vs PID, and write the report.

The mission: ``--mission FILE``, else the config's ``[mission]``, else ``missions/example.toml``
next to the config, else the shipped one (:func:`auvcli.config.sections.mission.resolve_mission`);
the file used is named on stderr, on stdout, on the page, in the provenance and in the logs.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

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
    emit_json,
    figure_options,
    get_config,
    out_folder_option,
)
from auvcli.mission.spec import MAX_SEEDS, check_laws, parse_seeds

OutOpt = out_folder_option("reports/mission")
MissionOpt = typer.Option(None, "--mission", help="Mission file (TOML with [mission]), relative to the current "
                                                  "folder; default: the config's [mission], else "
                                                  "missions/example.toml next to the config, else the shipped one.")


@dataclasses.dataclass(frozen=True)
class _Options:
    """The command's options other than the vehicle, its folder and the output mode (one per vehicle)."""

    mission: Any
    config: Any
    seeds: Any
    guidance: Any
    laws: Any
    ideal_sensors: Any
    force: Any
    fmts: Any
    dpi_v: Any
    self_contained: Any


@app.command("follow")
def follow_cmd(
    mission: Path = MissionOpt,
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    out: Path = OutOpt,
    seeds: str = typer.Option(None, "--seeds", help=f"Current seeds to fly in one batch: A:B (A, A+1, ..., B-1; "
                                                    f"B excluded) or a,b,c; at most {MAX_SEEDS} (default: the "
                                                    "mission's seed)."),
    guidance: str = typer.Option(None, "--guidance", help="los, alos or both (default: the mission's)."),
    laws: str = typer.Option("smc,pid", "--laws",
                             help="Autopilots, comma list of smc, ismc, sta, pid (each once), or all; "
                                  "yaw/depth (e.g. sta/ismc) flies one law per plane; your own law: FILE.py:Name "
                                  "or module:Name (its plane; smc on the other)."),
    ideal_sensors: bool = typer.Option(False, "--ideal-sensors", help="Fly on the true state and current "
                                                                       "(default: the config's [sensors])."),
    force: bool = ForceOpt,
    json_out: bool = JsonOpt,
    formats: str = FormatOpt,
    dpi: float = DpiOpt,
    self_contained: bool = SelfContainedOpt,
) -> None:
    """Fly the mission with the sliding-mode and the PID autopilots on the 6-DOF model in its current;
    write metrics, figures and Foxglove MCAP logs to --out. A run that does not finish within
    duration_limit_s is reported (finish_reason, one warning line), exit 0; a diverging run exits 3.
    --vehicle A,B flies each vehicle into --out/A, --out/B, prints them side by side and writes --out/index.html
    with them side by side."""
    fmts, dpi_v = figure_options(formats, dpi)
    from auvcli.cli.per_vehicle import folder_name, run_each, vehicle_list

    names = vehicle_list(vehicle)
    opts = _Options(mission=mission, config=config, seeds=seeds, guidance=guidance, laws=laws,
                    ideal_sensors=ideal_sensors, force=force, fmts=fmts, dpi_v=dpi_v, self_contained=self_contained)
    if len(names) == 1:
        _follow_one(vehicle=vehicle, out=out, json_out=json_out, emit=True, opts=opts)
        return
    from auvcli.cli.per_vehicle import check_distinct
    from auvcli.report import vehicles_report as VR

    check_distinct([(v, get_config(config, v).vehicle.file) for v in names])  # before any work
    items = [(folder_name(v), lambda o, v=v: _follow_one(vehicle=v, out=o, json_out=json_out, emit=not json_out,
                                                         opts=opts, folder_shown=out / folder_name(v))) for v in names]
    done = run_each(items, out, force=force, command="follow", page=lambda od, vs: VR.write(
        od, "follow", vs, formats=fmts, self_contained=self_contained, **({} if dpi_v is None else {"dpi": dpi_v})))
    _side_by_side(done, json_out, out)


def _side_by_side(done: list, json_out: bool, out: Path) -> None:
    """The laws of every vehicle side by side (stdout), or the JSON of every vehicle."""
    from auvcli.cli.per_vehicle import table
    from auvcli.output.serialize import json_safe
    from auvcli.report import vehicles_report as VR

    rows = VR.rows("follow", done)
    if json_out:
        emit_json(json_safe({"vehicles": {v.folder: v.result.summary() for v in done}, "side_by_side": rows,
                             "vehicle": [v.model for v in done], "index_html": str(out / "index.html")}))
        return
    from auvcli.report.names import law_title

    for r in rows:
        r["run"] = f"{r['vehicle']} · {law_title(r['law'])}"
    typer.echo("vehicles side by side (mean over each law's runs)")
    for line in table(rows, (("run", "vehicle · law", ""), *((k, h, f) for k, h, _, f in VR.COLUMNS["follow"]))):
        typer.echo(line)
    typer.echo(f"wrote {out}/index.html (the vehicles side by side), the track and error figures, side_by_side.csv")


def _follow_one(*, vehicle, out, json_out, emit, opts: _Options, folder_shown: Path | None = None) -> tuple:
    """One vehicle's ``follow`` (the single-vehicle command): ``(vehicle section, FollowResult, config shown)``;
    prints when ``emit`` (naming its folder ``folder_shown``, default ``out``)."""
    (mission, config, seeds, guidance, laws,
     ideal_sensors, force, fmts, dpi_v, self_contained) = dataclasses.astuple(opts)
    from auvcli.cli.app import check_file_option, note_file, note_laws
    from auvcli.config.sections.mission import resolve_mission
    from auvcli.errors import InfeasibleError
    from auvcli.mission.run import LAWS, cruise_speed, run_follow
    from auvcli.mission.spec import mission_batch
    from auvcli.output.folder import OutputDir
    from auvcli.output.serialize import json_safe
    from auvcli.report.mission_report import notices, write
    from auvcli.resources import display_path
    from auvcli.simulate.loop import SimulationDiverged

    check_file_option(mission, "--mission")
    from auvcli.control.user_laws import split_laws

    law_list, users = split_laws(laws, lambda x: check_laws(x, LAWS))  # your own: FILE.py:Name, module:Name
    note_laws(users)  # inputs in use, named on success
    g = None if guidance is None else check_choice(guidance, "--guidance", ("los", "alos", "both"))
    seed_list = parse_seeds(seeds) if seeds is not None else None
    cfg = get_config(config, vehicle)
    spec, path, why = resolve_mission(cfg, mission)
    shown = display_path(path)
    note_file("mission", path, why)  # announced when the command succeeds
    kinds = [spec.guidance.kind] if g is None else (["alos", "los"] if g == "both" else [g])
    missions = mission_batch(spec, kinds, seed_list or [spec.current.seed])
    OutputDir(out, force=force, command="follow").precheck()  # refuse a bad --out before any work
    from auvcli import guards

    est = guards.with_report(guards.mission_estimate(missions, len(law_list)), rows=len(missions) * len(law_list),
                             figures=6, formats=fmts, dpi=dpi_v)
    guards.check(est, cfg.section("limits"), where=f"{shown}: ",
                 lower="a larger dt_s / record_every_s in [mission.autopilot], a shorter duration_limit_s, a "
                       "larger [mission.current] sample_dt_s, fewer --seeds / --laws, or fewer --format / a "
                       "lower --dpi")
    params = cfg.vehicle.load()
    if spec.propeller is not None:
        try:  # the cruise trim of propeller_rpm, refused here naming the file
            cruise_speed(params, spec)
        except InfeasibleError as exc:
            raise InfeasibleError(f"{shown}: mission.{exc}") from None
    try:
        result = run_follow(params, missions, laws=law_list, on_divergence="raise",  # as simulate: exit 3
                            sensors=None if ideal_sensors else cfg.section("sensors"), users=users)
    except SimulationDiverged as exc:
        raise SimulationDiverged(f"{exc} (mission {shown})") from None
    with OutputDir(out, force=force, command="follow") as od:
        mcaps = write(od, result, cfg, fin_limit=float(params.fin_limit), mission_file=shown, formats=fmts,
                      self_contained=self_contained, **({} if dpi_v is None else {"dpi": dpi_v}))
    for line in notices(result, shown):  # an unfinished mission is a result (exit 0), said on stderr
        od.notice(line)
    if json_out or not emit:
        if emit:
            emit_json(json_safe(result.summary()))
        return cfg.vehicle, result, str(cfg.display_path)
    met = result.metrics
    typer.echo(f"{cfg.vehicle.title}: mission {shown}: {len(spec.waypoints) - 1} legs, "
               f"{spec.leg_lengths.sum() / 1000:.3g} km, "
               f"{len(missions)} mission(s) x {len(law_list)} law(s); metrics after {spec.transient:g} s")
    typer.echo(f"{'run':<28} {'finish s':>9} {'y_e RMS m':>10} {'y_e max m':>10} {'z_e RMS m':>10} "
               f"{'rud TV rad':>10} {'stn TV rad':>10}")
    from auvcli.report.mission_figures import run_label

    for i in range(len(result)):
        ft = met.finish_time[i]
        typer.echo(f"{run_label(result, i):<28} {('-' if ft != ft else f'{ft:.1f}'):>9} "
                   f"{met.cross_track_rms[i]:10.3g} {met.cross_track_max[i]:10.3g} {met.vertical_track_rms[i]:10.3g} "
                   f"{met.fin_total_variation[i, 0]:10.3g} {met.fin_total_variation[i, 1]:10.3g}")
    from auvcli.report.mission_report import law_lines

    for line in law_lines(result):  # the laws side by side
        typer.echo(line)
    from auvcli.mission.boundary import design_lines

    for line in design_lines(result.designs):  # phi of each sliding-mode plane and its rule's terms
        typer.echo(line)
    typer.echo(f"wrote {folder_shown or out}/index.html, metrics.csv, laws.csv, metrics.json, {', '.join(mcaps)}, "
               "the figures and provenance.json")
    return cfg.vehicle, result, str(cfg.display_path)
