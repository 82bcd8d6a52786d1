"""``auvcli follow``: fly a 3-D waypoint mission with LOS/ALOS guidance, SMC vs PID, and write the report."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, ForceOpt, JsonOpt, app, check_choice, emit_json, get_config, out_folder_option
from auvcli.errors import UsageError

OutOpt = out_folder_option("reports/mission")
#: Missions of one call are held in memory at full rate (errors, fins): 32 seeds x 2 guidance laws
#: of the 3000 s example is ~150 MB.
MAX_SEEDS = 32
MissionOpt = typer.Option(None, "--mission", help="Mission file (TOML with [mission]); default the shipped "
                                                  "configs/missions/example.toml.")


def _seeds(text: str) -> list[int]:
    """``A:B`` (B exclusive) or a comma list of current seeds."""
    try:
        if ":" in text:
            a, b = (int(x) for x in text.split(":", 1))
            seeds = list(range(a, b))
        else:
            seeds = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"--seeds: value {text!r} not allowed: use A:B (B exclusive) or a comma list of "
                         "integers") from None
    if not seeds or len(seeds) > MAX_SEEDS or min(seeds) < 0:
        raise UsageError(f"--seeds: value {text!r} not allowed: 1 to {MAX_SEEDS} seeds, each >= 0")
    return seeds


@app.command("follow")
def follow_cmd(
    mission: Path = MissionOpt,
    config: Path = ConfigOpt,
    out: Path = OutOpt,
    seeds: str = typer.Option(None, "--seeds", help="Current seeds to fly in one batch, A:B or a,b,c "
                                                    "(default: the mission's seed)."),
    guidance: str = typer.Option(None, "--guidance", help="los, alos or both (default: the mission's)."),
    laws: str = typer.Option("smc,pid", "--laws", help="Autopilots, comma list of smc, pid."),
    force: bool = ForceOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Fly the mission with the sliding-mode and the PID autopilots on the 6-DOF model in its current;
    write metrics, figures and Foxglove MCAP logs to --out."""
    from auvcli.config.sections.mission import load_mission
    from auvcli.mission.report import write
    from auvcli.mission.run import LAWS, run_follow
    from auvcli.output import OutputDir, json_safe
    from auvcli.resources import configs_dir

    path = mission if mission is not None else configs_dir() / "missions" / "example.toml"
    spec = load_mission(path)
    law_list = [check_choice(x.strip(), "--laws", LAWS) for x in laws.split(",") if x.strip()]
    if not law_list:
        raise UsageError("--laws: value '' not allowed: choose from smc, pid")
    kinds = [spec.guidance.kind]
    if guidance is not None:
        g = check_choice(guidance, "--guidance", ("los", "alos", "both"))
        kinds = ["alos", "los"] if g == "both" else [g]
    seed_list = _seeds(seeds) if seeds is not None else [spec.current.seed]
    missions = [dataclasses.replace(spec, guidance=dataclasses.replace(spec.guidance, kind=k),
                                    current=dataclasses.replace(spec.current, seed=s))
                for s in seed_list for k in kinds]
    cfg = get_config(config)
    from auvcli import guards

    guards.check(guards.mission_estimate(missions, len(law_list)), cfg.section("limits"), where=f"{path}: ",
                 lower="a larger dt_s / record_every_s in [mission.autopilot], a shorter duration_limit_s, a "
                       "larger [mission.current] sample_dt_s, or fewer --seeds / --laws")
    params = cfg.vehicle.load()
    result = run_follow(params, missions, laws=law_list)
    with OutputDir(out, force=force, command="follow") as od:
        mcaps = write(od, result, cfg, fin_limit=float(params.fin_limit), mission_file=str(path))
    if json_out:
        emit_json(json_safe(result.record()))
        return
    met = result.metrics
    typer.echo(f"mission {path}: {len(spec.waypoints) - 1} legs, {spec.leg_lengths.sum() / 1000:.3g} km, "
               f"{len(missions)} mission(s) x {len(law_list)} law(s); metrics after {spec.transient:g} s")
    typer.echo(f"{'run':<28} {'finish s':>9} {'y_e RMS m':>10} {'y_e max m':>10} {'z_e RMS m':>10} "
               f"{'rudder TV':>10} {'stern TV':>9}")
    from auvcli.mission.figures import run_label

    for i in range(len(result)):
        ft = met.finish_time[i]
        typer.echo(f"{run_label(result, i):<28} {('-' if ft != ft else f'{ft:.1f}'):>9} "
                   f"{met.cross_track_rms[i]:10.3g} {met.cross_track_max[i]:10.3g} {met.vertical_track_rms[i]:10.3g} "
                   f"{met.fin_total_variation[i, 0]:10.3g} {met.fin_total_variation[i, 1]:9.3g}")
    typer.echo(f"wrote {out}/index.html, metrics.csv, metrics.json, {', '.join(mcaps)}")
